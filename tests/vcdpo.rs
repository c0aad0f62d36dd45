//! VCDPO (Alg. 6): energy-minimizing point paths among obstacles, checked against an
//! independent point–box distance, the discrete Euler–Lagrange (KKT) conditions of the
//! constrained minimiser, and the planar case of sect. 6.1.

mod common;

use common::box_mesh;
use varmotion::ErrorKind;
use varmotion::obstacles::Scene;
use varmotion::obstacles::vcdpo::{
    PathInitializer, PathOptions, PointCurve, curve_among_obstacles,
};
use varmotion::optimize::{EnergyKind, EnergyOperator};

/// Axis-aligned boxes: (half extents, center).
type Boxes = Vec<([f64; 3], [f64; 3])>;

/// Independent distance from `p` to the union of boxes (negative inside one).
fn box_distance(boxes: &Boxes, p: &[f64; 3]) -> f64 {
    boxes
        .iter()
        .map(|(h, c)| {
            let q: Vec<f64> = (0..3).map(|k| (p[k] - c[k]).abs() - h[k]).collect();
            let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
            let inside = q.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0);
            outside + inside
        })
        .fold(f64::INFINITY, f64::min)
}

fn scene_of(boxes: &Boxes) -> Scene {
    let mut s = Scene::new();
    for (h, c) in boxes {
        let (v, t) = box_mesh(h[0], h[1], h[2], *c);
        s.add_obstacle(&v, &t).unwrap();
    }
    s
}

/// Pillars across the straight path between the keys.
fn pillars() -> Boxes {
    (0..3)
        .map(|k| {
            (
                [0.2, 1.0, 2.0],
                [-1.5 + 1.5 * k as f64, 0.05 * k as f64, 0.0],
            )
        })
        .collect()
}

fn plan(scene: &Scene, pts: &[[f64; 3]], clearance: f64, samples: usize) -> PointCurve {
    let opts = PathOptions {
        clearance,
        ..Default::default()
    };
    curve_among_obstacles(
        scene,
        pts,
        None,
        EnergyKind::E2,
        false,
        Some(samples),
        &opts,
        &mut |_, _| true,
    )
    .unwrap()
}

/// The natural cubic spline through the points (independent: second derivatives by a dense
/// solve), sampled at `per_interval − 1` interior points of every interval.
fn spline_samples(c: &PointCurve, per_interval: usize) -> Vec<[f64; 3]> {
    let u = &c.times;
    let m = u.len();
    let h: Vec<f64> = u.windows(2).map(|w| w[1] - w[0]).collect();
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut b = nalgebra::DMatrix::<f64>::zeros(m, 3);
    a[(0, 0)] = 1.0;
    a[(m - 1, m - 1)] = 1.0;
    for i in 1..m - 1 {
        a[(i, i - 1)] = h[i - 1];
        a[(i, i)] = 2.0 * (h[i - 1] + h[i]);
        a[(i, i + 1)] = h[i];
        for k in 0..3 {
            let y = |j: usize| c.points[j][k];
            b[(i, k)] = 6.0 * ((y(i + 1) - y(i)) / h[i] - (y(i) - y(i - 1)) / h[i - 1]);
        }
    }
    let sec = a.lu().solve(&b).unwrap();
    let mut out = Vec::new();
    for i in 0..m - 1 {
        for s in 1..per_interval {
            let t = s as f64 / per_interval as f64;
            let (aa, bb) = (1.0 - t, t);
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[k] = aa * c.points[i][k]
                    + bb * c.points[i + 1][k]
                    + ((aa * aa * aa - aa) * sec[(i, k)] + (bb * bb * bb - bb) * sec[(i + 1, k)])
                        * h[i]
                        * h[i]
                        / 6.0;
            }
            out.push(p);
        }
    }
    out
}

#[test]
fn pillars_path_keeps_the_clearance_and_is_a_constrained_minimiser() {
    let boxes = pillars();
    let scene = scene_of(&boxes);
    let pts = [[-4.0, 0.0, 0.0], [0.0, 1.5, 0.3], [4.0, 0.0, 0.0]];
    let c = 0.2;
    let curve = plan(&scene, &pts, c, 301);
    let r = &curve.report;
    assert_eq!(r.initializer, PathInitializer::Geodesic);
    assert!(r.certified);
    // Keys exactly, clearance at every point and along the spline (independent distance).
    for (k, &i) in curve.key_indices.iter().enumerate() {
        assert_eq!(curve.points[i], pts[k]);
    }
    for p in &curve.points {
        assert!(box_distance(&boxes, p) >= c - 1e-9);
    }
    for p in spline_samples(&curve, 100) {
        let d = box_distance(&boxes, &p);
        assert!(d >= c - 1e-9, "spline at {p:?}: {d}");
    }
    // The unconstrained spline is a lower bound and collides.
    assert!(r.energy_final > r.energy_unconstrained);
    // KKT of the discrete problem: the gradient Q x of the energy vanishes at free points
    // away from the obstacles (the path is a discrete cubic spline there, Thm. 4 in R³) and
    // is a non-negative multiple of the outward normal at the points in contact (the energy
    // would pull them into the obstacle).
    let op = EnergyOperator::new(&curve.times, false, EnergyKind::E2).unwrap();
    let n = curve.points.len();
    let x: Vec<f64> = curve.points.iter().flatten().copied().collect();
    let mut g = vec![0.0; n * 3];
    op.apply(&x, 3, &mut g);
    let gscale = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let fixed: Vec<bool> = (0..n).map(|i| curve.key_indices.contains(&i)).collect();
    let dist: Vec<f64> = curve
        .points
        .iter()
        .map(|p| box_distance(&boxes, p))
        .collect();
    let (mut free_checked, mut contact_checked) = (0, 0);
    for i in 2..n - 2 {
        if fixed[i] {
            continue;
        }
        let gi = nalgebra::Vector3::new(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
        let near = (i - 2..=i + 2).any(|j| dist[j] < c + 0.02);
        if !near {
            assert!(
                gi.norm() <= 1e-5 * gscale,
                "free point {i}: |grad| {}",
                gi.norm()
            );
            free_checked += 1;
        } else if dist[i] < c + r.padding + 2.0 * r.blend_radius {
            // Outward normal by central differences of the independent distance.
            let p = curve.points[i];
            let e = 1e-6;
            let nrm = nalgebra::Vector3::from_fn(|k, _| {
                let (mut a, mut b) = (p, p);
                a[k] += e;
                b[k] -= e;
                (box_distance(&boxes, &a) - box_distance(&boxes, &b)) / (2.0 * e)
            })
            .normalize();
            let along = gi.dot(&nrm);
            let tangential = (gi - nrm * along).norm();
            // Descent (−grad) presses into the obstacle, the constraint holds it.
            assert!(
                along >= -1e-6 * gscale,
                "contact point {i} pulled outward: {along}"
            );
            assert!(
                tangential <= 1e-2 * gi.norm().max(1e-6 * gscale),
                "contact point {i}: tangential gradient {tangential} vs {}",
                gi.norm()
            );
            contact_checked += 1;
        }
    }
    eprintln!(
        "pillars path: E2 {:.6} (unconstrained {:.6}); {} rounds, {} iterations, {} exact \
         queries, {:.3} s ({:.3} s distance); KKT checked at {free_checked} free and \
         {contact_checked} contact points",
        r.energy_final,
        r.energy_unconstrained,
        r.rounds,
        r.iterations,
        r.exact_queries,
        r.seconds,
        r.distance_seconds
    );
    assert!(free_checked > 50 && contact_checked > 0);
}

/// Sect. 6.1 starts in the plane: polygonal obstacles, points in z = 0. As prisms symmetric
/// about the plane, the optimal path stays in it.
#[test]
fn planar_path_among_polygons_stays_in_the_plane() {
    let boxes: Boxes = vec![
        ([0.5, 0.8, 5.0], [-1.0, 0.2, 0.0]),
        ([0.4, 0.4, 5.0], [1.2, -0.3, 0.0]),
    ];
    let scene = scene_of(&boxes);
    let pts = [[-3.0, 0.0, 0.0], [0.1, 1.6, 0.0], [3.0, 0.0, 0.0]];
    let curve = plan(&scene, &pts, 0.1, 201);
    assert!(curve.report.certified);
    for p in &curve.points {
        assert!(p[2].abs() < 1e-9, "left the plane: z = {}", p[2]);
        assert!(box_distance(&boxes, p) >= 0.1 - 1e-9);
    }
}

#[test]
fn free_points_give_the_unconstrained_spline() {
    let boxes: Boxes = vec![([0.5, 0.5, 0.5], [0.0, 0.0, 20.0])];
    let scene = scene_of(&boxes);
    let pts = [[-3.0, 0.0, 0.0], [0.1, 1.6, 0.0], [3.0, 0.0, 0.0]];
    let curve = plan(&scene, &pts, 0.1, 101);
    let free = plan(&Scene::new(), &pts, 0.1, 101);
    assert_eq!(curve.report.initializer, PathInitializer::Unconstrained);
    assert_eq!(curve.report.iterations, 0);
    assert_eq!(curve.points, free.points);
}

#[test]
fn errors_name_the_point() {
    let scene = scene_of(&pillars());
    let opts = PathOptions {
        clearance: 0.2,
        ..Default::default()
    };
    let run = |pts: &[[f64; 3]], energy: EnergyKind, o: &PathOptions| {
        curve_among_obstacles(&scene, pts, None, energy, false, None, o, &mut |_, _| true)
            .map(|_| ())
            .unwrap_err()
    };
    let e = run(&[[-4.0, 0.0, 0.0], [0.0, 0.0, 0.0]], EnergyKind::E2, &opts);
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(e.message.contains("point 1") && e.message.contains("obstacle 1"));
    let e = run(&[[-4.0, 0.0, 0.0], [0.0, 1.1, 0.0]], EnergyKind::E2, &opts);
    assert_eq!(e.kind, ErrorKind::KeyCollision, "{}", e.message);
    let e = run(
        &[[-4.0, 0.0, 0.0], [f64::NAN, 1.1, 0.0]],
        EnergyKind::E2,
        &opts,
    );
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let e = run(
        &[[-4.0, 0.0, 0.0], [4.0, 0.0, 0.0]],
        EnergyKind::Smoothing(1.0),
        &opts,
    );
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let bad = PathOptions {
        clearance: -1.0,
        ..opts
    };
    let e = run(&[[-4.0, 0.0, 0.0], [4.0, 0.0, 0.0]], EnergyKind::E2, &bad);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
}

#[test]
fn interpolant_is_the_certified_spline_through_the_points() {
    let boxes = pillars();
    let scene = scene_of(&boxes);
    let pts = [[-4.0, 0.0, 0.0], [0.0, 1.5, 0.3], [4.0, 0.0, 0.0]];
    let clearance = 0.2;
    let curve = plan(&scene, &pts, clearance, 151);
    assert!(curve.report.certified);
    let spline = curve.interpolant().unwrap();
    assert_eq!(
        spline.time_range(),
        (curve.times[0], curve.times[curve.times.len() - 1])
    );
    // Every point at its time, the keys exactly.
    for (p, &t) in curve.points.iter().zip(&curve.times) {
        assert_eq!(spline.sample(t).unwrap(), *p);
    }
    for (k, &i) in curve.key_indices.iter().enumerate() {
        assert_eq!(spline.sample(curve.times[i]).unwrap(), pts[k]);
    }
    // Between the points: the independent natural spline, which keeps the clearance.
    let per = 10;
    let expected = spline_samples(&curve, per);
    let mut k = 0;
    for w in curve.times.windows(2) {
        for s in 1..per {
            let t = w[0] + (w[1] - w[0]) * (s as f64 / per as f64);
            let p = spline.sample(t).unwrap();
            for c in 0..3 {
                assert!(
                    (p[c] - expected[k][c]).abs() < 1e-9,
                    "{p:?} vs {:?}",
                    expected[k]
                );
            }
            assert!(box_distance(&boxes, &p) >= clearance - 1e-9);
            k += 1;
        }
    }
    // Open paths reject times outside their range.
    let (t0, t1) = spline.time_range();
    for t in [t0 - 1e-6, t1 + 1e-6, f64::NAN] {
        let e = spline.sample(t).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument, "{t}");
    }
}

#[test]
fn cyclic_interpolant_wraps_and_closes_smoothly() {
    let boxes: Boxes = vec![([0.4, 0.4, 2.0], [0.0, 0.0, 0.0])];
    let scene = scene_of(&boxes);
    let pts = [
        [-2.0, 0.0, 0.0],
        [0.0, 2.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, -2.0, 0.5],
    ];
    let opts = PathOptions {
        clearance: 0.1,
        ..Default::default()
    };
    let curve = curve_among_obstacles(
        &scene,
        &pts,
        None,
        EnergyKind::E2,
        true,
        Some(120),
        &opts,
        &mut |_, _| true,
    )
    .unwrap();
    let end = curve.period_end.expect("cyclic");
    let spline = curve.interpolant().unwrap();
    assert_eq!(spline.time_range(), (curve.times[0], end));
    let t0 = curve.times[0];
    let period = end - t0;
    // Back at the first point at the period's end; wrapping by whole periods.
    let first = spline.sample(end).unwrap();
    let close = |a: [f64; 3], b: [f64; 3], tol: f64| (0..3).all(|c| (a[c] - b[c]).abs() <= tol);
    assert!(close(first, curve.points[0], 1e-12), "{first:?}");
    for t in [t0 + 0.3 * period, t0 + 0.77 * period] {
        let a = spline.sample(t).unwrap();
        assert!(close(a, spline.sample(t + 2.0 * period).unwrap(), 1e-9));
        assert!(close(a, spline.sample(t - period).unwrap(), 1e-9));
    }
    // C¹ across the closing time: one-sided difference quotients agree.
    let h = 1e-5 * period;
    let (a, b, c) = (
        spline.sample(end - h).unwrap(),
        spline.sample(end).unwrap(),
        spline.sample(t0 + h).unwrap(),
    );
    for k in 0..3 {
        let (left, right) = ((b[k] - a[k]) / h, (c[k] - b[k]) / h);
        assert!(
            (left - right).abs() < 1e-3 * (1.0 + left.abs()),
            "{left} vs {right}"
        );
    }
    // Clearance along the closing interval too.
    let last = curve.times[curve.times.len() - 1];
    for s in 0..=20 {
        let t = last + (end - last) * (s as f64 / 20.0);
        assert!(box_distance(&boxes, &spline.sample(t).unwrap()) >= 0.1 - 1e-9);
    }
}
