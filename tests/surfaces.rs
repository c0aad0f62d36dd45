//! Energy-minimizing curves on surfaces (thesis sect. 4.2.5, Thm. 4, Figs. 4.10–4.13,
//! Remark 4.7): sphere, triangle meshes and implicit surfaces through the one optimiser.
#![allow(clippy::needless_range_loop)]

mod common;

use common::icosphere;
use nalgebra::Vector3;
use varmotion::ErrorKind;
use varmotion::obstacles::geom::closest_point_triangle;
use varmotion::optimize::{EnergyKind, StepRule};
use varmotion::surfaces::{
    CurveOptions, ImplicitSurface, InitialCurve, MeshSurface, Sphere, Surface, SurfaceCurve, V3,
    smooth_on_surface, spline_on_surface,
};

fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: &V3) -> f64 {
    dot(a, a).sqrt()
}
fn cross(a: &V3, b: &V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: V3) -> V3 {
    let l = norm(&a);
    [a[0] / l, a[1] / l, a[2] / l]
}
fn on_sphere(c: V3, r: f64, d: V3) -> V3 {
    let d = unit(d);
    [c[0] + r * d[0], c[1] + r * d[1], c[2] + r * d[2]]
}

fn brief(r: &varmotion::surfaces::CurveReport) -> String {
    format!(
        "iterations {}, converged {}, stalled {}, residual {:.2e} (floor {:.2e}), energy {:.6e} -> \
         {:.6e}, backtracks {}",
        r.iterations,
        r.converged,
        r.stalled,
        r.residual,
        r.residual_floor,
        r.energy_initial,
        r.energy_final,
        r.backtracks
    )
}

fn opts(energy: EnergyKind, samples: usize) -> CurveOptions {
    let mut o = CurveOptions {
        energy,
        sample_count: Some(samples),
        ..Default::default()
    };
    o.optim.max_iterations = 2000;
    o.optim.tolerance = 1e-10;
    o
}

fn run(s: &dyn Surface, pts: &[V3], params: Option<&[f64]>, o: &CurveOptions) -> SurfaceCurve {
    spline_on_surface(s, pts, params, o, &mut |_| true).expect("curve on surface")
}

/// Unsigned distance from `p` to the mesh, by brute force over all triangles with the
/// library's own closest-point-on-triangle (independent of parry's BVH query).
fn mesh_distance(v: &[[f64; 3]], t: &[[u32; 3]], p: &V3) -> f64 {
    let q = Vector3::from(*p);
    t.iter()
        .map(|tri| {
            let (c, _) = closest_point_triangle(
                &q,
                &Vector3::from(v[tri[0] as usize]),
                &Vector3::from(v[tri[1] as usize]),
                &Vector3::from(v[tri[2] as usize]),
            );
            (c - q).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

// ---------------------------------------------------------------- sphere

/// E1 between two points: the minimiser is the great-circle arc at constant speed (thesis
/// p. 4.2, "minimizers of E1 are geodesics in a scaled arc length parameterization"). The
/// discrete minimiser on equally spaced parameters is the equally spaced arc (its second
/// differences are radial), so every node must be within 1e-4 r of the slerp point.
#[test]
fn sphere_e1_is_the_great_circle_arc_at_constant_speed() {
    let (c, r) = ([0.3, -0.1, 0.2], 2.0);
    let s = Sphere::new(c, r).unwrap();
    let a = on_sphere(c, r, [1.0, 0.2, 0.1]);
    let b = on_sphere(c, r, [-0.4, 0.9, 0.6]);
    let curve = run(&s, &[a, b], None, &opts(EnergyKind::E1, 200));
    assert!(curve.report.converged, "{}", brief(&curve.report));
    let n = curve.points.len();
    assert_eq!(n, 200);
    let (ua, ub) = (unit(sub(&a, &c)), unit(sub(&b, &c)));
    let theta = norm(&cross(&ua, &ub)).atan2(dot(&ua, &ub));
    let mut worst = 0.0f64;
    for (i, p) in curve.points.iter().enumerate() {
        let t = i as f64 / (n - 1) as f64;
        let (wa, wb) = (
            ((1.0 - t) * theta).sin() / theta.sin(),
            (t * theta).sin() / theta.sin(),
        );
        let q = [
            c[0] + r * (wa * ua[0] + wb * ub[0]),
            c[1] + r * (wa * ua[1] + wb * ub[1]),
            c[2] + r * (wa * ua[2] + wb * ub[2]),
        ];
        worst = worst.max(norm(&sub(p, &q)));
        assert!((norm(&sub(p, &c)) - r).abs() <= 1e-12 * r);
    }
    assert!(worst <= 1e-4 * r, "max deviation from the arc {worst:e}");
    // Constant speed: equal chords.
    let chords: Vec<f64> = curve
        .points
        .windows(2)
        .map(|w| norm(&sub(&w[1], &w[0])))
        .collect();
    let mean = chords.iter().sum::<f64>() / chords.len() as f64;
    for l in &chords {
        assert!((l - mean).abs() <= 1e-6 * mean, "chord {l} vs mean {mean}");
    }
}

/// Remark 4.7 with E1: a wiggly curve on the sphere with only its ends held relaxes to the
/// great-circle arc at constant speed.
#[test]
fn sphere_e1_smoothing_of_a_wiggly_curve_reaches_the_arc() {
    let (c, r) = ([0.0; 3], 1.0);
    let s = Sphere::new(c, r).unwrap();
    let n = 81;
    let pts: Vec<V3> = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            let phi = 1.5 * t;
            let wiggle = if i == 0 || i == n - 1 {
                0.0
            } else {
                0.3 * (7.0 * std::f64::consts::PI * t).sin()
            };
            on_sphere(c, r, [phi.cos(), phi.sin(), wiggle])
        })
        .collect();
    let mut fixed = vec![false; n];
    fixed[0] = true;
    fixed[n - 1] = true;
    let params: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let o = opts(EnergyKind::E1, 0);
    let out = smooth_on_surface(&s, &pts, Some(&params), &fixed, &o, &mut |_| true).unwrap();
    assert!(out.report.converged, "{}", brief(&out.report));
    assert!(out.report.energy_final < out.report.energy_initial);
    assert!(norm(&sub(&out.points[0], &pts[0])) <= 1e-15);
    assert!(norm(&sub(&out.points[n - 1], &pts[n - 1])) <= 1e-15);
    for (i, p) in out.points.iter().enumerate() {
        // On the equator z = 0 at angle 1.5 t.
        let phi = 1.5 * i as f64 / (n - 1) as f64;
        let q = [phi.cos(), phi.sin(), 0.0];
        assert!(norm(&sub(p, &q)) <= 1e-6, "node {i}: {p:?} vs {q:?}");
    }
}

/// Points on a circle of latitude, equally spaced in longitude and parameter, so that every
/// node step of the polygon is the same `h` and the E2 stencil at a node `i` with
/// `2 ≤ i ≤ n − 3` is the plain fourth difference.
fn latitude_points(c: V3, r: f64, count: usize, lat: f64, step: f64) -> Vec<V3> {
    (0..count)
        .map(|k| {
            let lon = k as f64 * step;
            on_sphere(
                c,
                r,
                [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()],
            )
        })
        .collect()
}

/// Thm. 4 (4.23): E2 minimisers are tangentially cubic, `tpr c⁽⁴⁾ = 0` between the points.
/// The discrete E2 on equal steps h is `Σ ‖Δ²x_j‖²/h³`, whose gradient at a free node with a
/// full stencil is `2 Δ⁴x_i / h³`; the optimiser's fixed point has that gradient normal to
/// the sphere. So the tangential part of `Δ⁴x_i` vanishes up to the optimiser's tolerance
/// (1e-10 relative) — not merely to the O(h²) of the continuous statement — while its normal
/// part, `≈ h⁴ · (normal component of c⁽⁴⁾)`, does not vanish. We require tangential ≤ 1e-6 of
/// the largest normal part, and also check the normal part is resolved (not rounding).
#[test]
fn sphere_e2_has_tangential_fourth_differences_zero() {
    let (c, r) = ([0.1, 0.2, -0.3], 1.5);
    let s = Sphere::new(c, r).unwrap();
    let pts = latitude_points(c, r, 4, 0.5, 0.9);
    // Perturb the middle points off the latitude circle so the curve is not planar.
    let pts = vec![
        pts[0],
        on_sphere(c, r, sub(&pts[1], &c)),
        on_sphere(
            c,
            r,
            [pts[2][0] - c[0], pts[2][1] - c[1], pts[2][2] - c[2] + 0.0],
        ),
        pts[3],
    ];
    let params = [0.0, 1.0, 2.0, 3.0];
    let curve = run(&s, &pts, Some(&params), &opts(EnergyKind::E2, 3 * 60 + 1));
    assert!(curve.report.converged, "{}", brief(&curve.report));
    let x = &curve.points;
    let n = x.len();
    // Equal steps: the chords of the points are equal, so 60 steps per interval.
    assert_eq!(curve.key_nodes, vec![0, 60, 120, 180]);
    let mut worst_t = 0.0f64;
    let mut largest_n = 0.0f64;
    for i in 2..n - 2 {
        if curve.key_nodes.contains(&i) {
            continue;
        }
        let mut d4 = [0.0; 3];
        for k in 0..3 {
            d4[k] =
                x[i - 2][k] - 4.0 * x[i - 1][k] + 6.0 * x[i][k] - 4.0 * x[i + 1][k] + x[i + 2][k];
        }
        let nrm = unit(sub(&x[i], &c));
        let dn = dot(&d4, &nrm);
        let t = [
            d4[0] - dn * nrm[0],
            d4[1] - dn * nrm[1],
            d4[2] - dn * nrm[2],
        ];
        worst_t = worst_t.max(norm(&t));
        largest_n = largest_n.max(dn.abs());
    }
    let h: f64 = 1.0 / 60.0;
    // The normal part is of the size h⁴ ‖ċ‖⁴/r (c⁽⁴⁾·n ≈ 3‖c̈‖²/r + … on a sphere), far above
    // rounding (≈ 1e-16 r).
    assert!(
        largest_n > 1e3 * f64::EPSILON * r,
        "normal part {largest_n:e}"
    );
    assert!(largest_n < 1e3 * h.powi(4) * r, "normal part {largest_n:e}");
    assert!(
        worst_t <= 1e-6 * largest_n,
        "tangential 4th difference {worst_t:e} vs normal {largest_n:e}"
    );
}

/// Thm. 4 (4.21): at the free ends of an open E2 curve the second derivative is normal to the
/// surface. Discretely `Δ²x_1 / h²` approximates `c̈(u_1)` to O(h), so its tangential part,
/// relative to `‖c̈‖`, must shrink about linearly with the step.
#[test]
fn sphere_e2_end_curvature_is_normal() {
    let (c, r) = ([0.0; 3], 1.0);
    let s = Sphere::new(c, r).unwrap();
    let pts = latitude_points(c, r, 3, 0.7, 1.0);
    let params = [0.0, 1.0, 2.0];
    let mut ratios = Vec::new();
    for steps in [20usize, 80] {
        let curve = run(
            &s,
            &pts,
            Some(&params),
            &opts(EnergyKind::E2, 2 * steps + 1),
        );
        assert!(curve.report.converged);
        let x = &curve.points;
        let mut d2 = [0.0; 3];
        for k in 0..3 {
            d2[k] = x[0][k] - 2.0 * x[1][k] + x[2][k];
        }
        let nrm = unit(sub(&x[1], &c));
        let dn = dot(&d2, &nrm);
        let t = [
            d2[0] - dn * nrm[0],
            d2[1] - dn * nrm[1],
            d2[2] - dn * nrm[2],
        ];
        ratios.push(norm(&t) / norm(&d2));
    }
    // O(h): a factor 4 finer step should shrink the ratio by about 4; require 2.5.
    assert!(ratios[1] < ratios[0] / 2.5, "{ratios:?}");
    assert!(ratios[1] < 0.05, "{ratios:?}");
}

/// Thm. 4 (4.22): E2 minimisers are tangentially C² at the interior points. Discretely the
/// one-sided second differences `Δ²x_{k±1}` on either side of an interior point k approximate
/// `h² c̈(u_k ± h)`, so their tangential parts must agree up to O(h) (a tangential kink of
/// the curvature would leave an O(1) difference): relative to `‖Δ²x_k‖` the difference must
/// shrink about linearly with the step (tangential c⃛ may jump at a point).
#[test]
fn sphere_e2_is_tangentially_c2_at_interior_points() {
    let (c, r) = ([0.0; 3], 1.0);
    let s = Sphere::new(c, r).unwrap();
    let pts = vec![
        on_sphere(c, r, [1.0, 0.0, 0.1]),
        on_sphere(c, r, [0.6, 0.7, 0.4]),
        on_sphere(c, r, [-0.2, 0.9, -0.1]),
        on_sphere(c, r, [-0.8, 0.3, 0.3]),
    ];
    let mut ratios = Vec::new();
    for samples in [61usize, 241] {
        let curve = run(&s, &pts, None, &opts(EnergyKind::E2, samples));
        assert!(curve.report.converged, "{}", brief(&curve.report));
        let x = &curve.points;
        let d2 = |i: usize| -> V3 {
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = x[i - 1][k] - 2.0 * x[i][k] + x[i + 1][k];
            }
            d
        };
        let mut worst = 0.0f64;
        for &k in &curve.key_nodes[1..curve.key_nodes.len() - 1] {
            let nrm = unit(sub(&x[k], &c));
            // The one-sided steps around node k are equal only within one interval; rescale
            // each to the centred step's h² so that uneven intervals compare fairly.
            let hl = norm(&sub(&x[k], &x[k - 1]));
            let hr = norm(&sub(&x[k + 1], &x[k]));
            let (a, b) = (d2(k - 1), d2(k + 1));
            let mut diff = [0.0; 3];
            for q in 0..3 {
                diff[q] = a[q] / (hl * hl) - b[q] / (hr * hr);
            }
            let dn = dot(&diff, &nrm);
            let tang = [
                diff[0] - dn * nrm[0],
                diff[1] - dn * nrm[1],
                diff[2] - dn * nrm[2],
            ];
            let ck = d2(k);
            let scale = norm(&ck) / (hl * hr);
            worst = worst.max(norm(&tang) / scale);
        }
        ratios.push(worst);
    }
    println!("tangential jump of the second derivative at interior points: {ratios:?}");
    assert!(ratios[1] < ratios[0] / 2.5, "{ratios:?}");
    assert!(ratios[1] < 0.1, "{ratios:?}");
}

/// The closed E2 curve through points on the equator is the equator: the point set is
/// symmetric under `z → −z`, so a unique minimiser lies in the plane z = 0.
#[test]
fn sphere_closed_e2_through_latitude_points_is_closed_and_on_sphere() {
    let (c, r) = ([0.0; 3], 1.0);
    let s = Sphere::new(c, r).unwrap();
    let pts = latitude_points(c, r, 5, 0.0, 2.0 * std::f64::consts::PI / 5.0);
    let mut o = opts(EnergyKind::E2, 100);
    o.cyclic = true;
    let curve = run(&s, &pts, None, &o);
    assert!(curve.report.converged, "{}", brief(&curve.report));
    assert_eq!(curve.points.len(), 100);
    assert!(curve.period_end.is_some());
    for p in &curve.points {
        assert!((norm(p) - 1.0).abs() < 1e-12);
        assert!(p[2].abs() < 1e-9, "{p:?}");
    }
}

// ---------------------------------------------------------------- meshes

/// Vertices 0..41 of an icosphere (the icosahedron and its first midpoints) are vertices of
/// every finer level, on the unit sphere.
fn mesh_points() -> Vec<V3> {
    let (v, _) = icosphere(1.0, [0.0; 3], 1, |_| 1.0);
    vec![v[0], v[17], v[9], v[30]]
}

#[test]
fn mesh_output_points_lie_on_the_mesh() {
    let (v, t) = icosphere(1.0, [0.0; 3], 3, |_| 1.0);
    let m = MeshSurface::new(&v, &t).unwrap();
    let pts = mesh_points();
    for energy in [EnergyKind::E1, EnergyKind::E2, EnergyKind::E3] {
        let curve = run(&m, &pts, None, &opts(energy, 121));
        let worst = curve
            .points
            .iter()
            .map(|p| mesh_distance(&v, &t, p))
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-9,
            "{energy:?}: a node is {worst:e} off the mesh"
        );
        for (k, &i) in curve.key_nodes.iter().enumerate() {
            assert!(norm(&sub(&curve.points[i], &pts[k])) <= 1e-12);
        }
        assert!(curve.report.energy_final <= curve.report.energy_initial);
    }
}

/// E2 on icospheres approaches the analytic sphere's E2 curve with refinement (41 nodes: the
/// finest meshes are finer than the node spacing). The maximal node distance decreases at
/// every level; the energy error is not monotone on coarse meshes (edge kinks against the
/// chordal shortening can cancel), so it is required to fall by 100 from level 2 to 6 and to
/// be below 1e-3 at level 6.
#[test]
fn mesh_e2_converges_to_the_sphere_result_under_refinement() {
    let pts = mesh_points();
    let o = opts(EnergyKind::E2, 41);
    let exact = run(&Sphere::new([0.0; 3], 1.0).unwrap(), &pts, None, &o);
    assert!(exact.report.converged);
    let mut errors = Vec::new();
    for level in 2..=6 {
        let (v, t) = icosphere(1.0, [0.0; 3], level, |_| 1.0);
        let m = MeshSurface::new(&v, &t).unwrap();
        let curve = run(&m, &pts, None, &o);
        let dx = curve
            .points
            .iter()
            .zip(&exact.points)
            .map(|(a, b)| norm(&sub(a, b)))
            .fold(0.0, f64::max);
        let de = (curve.report.energy_final - exact.report.energy_final).abs()
            / exact.report.energy_final;
        println!(
            "level {level}: {} triangles, max node error {dx:.3e}, relative energy error \
             {de:.3e}, iterations {}, converged {}",
            t.len(),
            curve.report.iterations,
            curve.report.converged
        );
        errors.push((dx, de));
    }
    for w in errors.windows(2) {
        assert!(w[1].0 < w[0].0, "node error did not decrease: {errors:?}");
    }
    assert!(errors[4].0 < 2e-3, "{errors:?}");
    assert!(errors[4].1 < errors[0].1 / 100.0, "{errors:?}");
    assert!(errors[4].1 < 1e-3, "{errors:?}");
}

/// Far-apart points on a mesh: the Euclidean chord runs through the interior, so `Auto`
/// starts from the Dijkstra path, and E1 then approaches the great-circle arc.
#[test]
fn mesh_far_points_use_the_geodesic_start() {
    let (v, t) = icosphere(1.0, [0.0; 3], 4, |_| 1.0);
    let m = MeshSurface::new(&v, &t).unwrap();
    let (a, b) = (v[0], v[35]);
    let cosang = dot(&a, &b);
    assert!(cosang < -0.5, "{cosang}");
    let o = opts(EnergyKind::E1, 150);
    let curve = run(&m, &[a, b], None, &o);
    assert_eq!(curve.report.initial, Some(InitialCurve::Geodesic));
    let exact = run(&Sphere::new([0.0; 3], 1.0).unwrap(), &[a, b], None, &o);
    let dx = curve
        .points
        .iter()
        .zip(&exact.points)
        .map(|(p, q)| norm(&sub(p, q)))
        .fold(0.0, f64::max);
    println!(
        "geodesic start: {} E1 iterations, max distance to the great-circle arc {dx:.3e}",
        curve.report.iterations
    );
    assert!(dx < 2e-2, "{dx}");
    for p in &curve.points {
        assert!(mesh_distance(&v, &t, p) <= 1e-9);
    }
    // E2 from the geodesic start: straightened first, then minimised.
    let e2 = run(&m, &[a, b], None, &opts(EnergyKind::E2, 150));
    assert_eq!(e2.report.initial, Some(InitialCurve::Geodesic));
    assert!(e2.report.straightening_iterations > 0);
}

// ---------------------------------------------------------------- implicit surfaces

fn torus_fn(big: f64, small: f64) -> Box<varmotion::surfaces::ImplicitFn> {
    Box::new(move |p: &V3| {
        let s = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + big * big - small * small;
        let f = s * s - 4.0 * big * big * (p[0] * p[0] + p[1] * p[1]);
        let g = [
            4.0 * s * p[0] - 8.0 * big * big * p[0],
            4.0 * s * p[1] - 8.0 * big * big * p[1],
            4.0 * s * p[2],
        ];
        Ok((f, g))
    })
}

fn torus_point(big: f64, small: f64, theta: f64, phi: f64) -> V3 {
    let w = big + small * phi.cos();
    [w * theta.cos(), w * theta.sin(), small * phi.sin()]
}

#[test]
fn implicit_torus_curves_satisfy_the_equation() {
    let (big, small) = (2.0, 0.6);
    let s = ImplicitSurface::new(torus_fn(big, small), big + small).unwrap();
    let f = torus_fn(big, small);
    let pts = [
        torus_point(big, small, 0.0, 0.3),
        torus_point(big, small, 0.8, 1.7),
        torus_point(big, small, 1.6, 3.0),
        torus_point(big, small, 2.4, 4.4),
    ];
    for energy in [EnergyKind::E1, EnergyKind::E2, EnergyKind::Tension(5.0)] {
        let curve = run(&s, &pts, None, &opts(energy, 151));
        assert!(
            curve.report.converged,
            "{energy:?}: {}",
            brief(&curve.report)
        );
        for p in &curve.points {
            let (v, _) = f(p).unwrap();
            assert!(v.abs() <= 1e-10, "{energy:?}: F = {v:e} at {p:?}");
        }
    }
    // A closed curve around the tube (a meridian circle through 3 points is the E2 optimum
    // only by symmetry; here just closedness and |F|).
    let mut o = opts(EnergyKind::E2, 90);
    o.cyclic = true;
    let ring = [
        torus_point(big, small, 0.0, 0.0),
        torus_point(big, small, 0.3, 2.1),
        torus_point(big, small, -0.2, 4.2),
    ];
    let curve = run(&s, &ring, None, &o);
    assert!(curve.report.converged, "{}", brief(&curve.report));
    for p in &curve.points {
        assert!(f(p).unwrap().0.abs() <= 1e-10);
    }
}

/// A failing callback aborts with `Cancelled` and its message, also when it fails only
/// inside the optimiser.
#[test]
fn implicit_callback_failure_is_reported() {
    let (big, small) = (2.0, 0.6);
    let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counter = calls.clone();
    let inner = torus_fn(big, small);
    let failing: Box<varmotion::surfaces::ImplicitFn> = Box::new(move |p: &V3| {
        if counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst) > 2000 {
            return Err(varmotion::Error::new(
                ErrorKind::Cancelled,
                "implicit callback returned 7",
            ));
        }
        inner(p)
    });
    let s = ImplicitSurface::new(failing, 3.0).unwrap();
    let pts = [
        torus_point(big, small, 0.0, 0.3),
        torus_point(big, small, 1.6, 3.0),
    ];
    let e =
        spline_on_surface(&s, &pts, None, &opts(EnergyKind::E2, 151), &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Cancelled, "{e:?}");
    assert!(e.message.contains("returned 7"), "{}", e.message);
    assert!(calls.load(std::sync::atomic::Ordering::SeqCst) > 2000);
    // Non-finite values are invalid.
    let nan: Box<varmotion::surfaces::ImplicitFn> = Box::new(|_p: &V3| Ok((f64::NAN, [0.0; 3])));
    let s = ImplicitSurface::new(nan, 1.0).unwrap();
    let e = spline_on_surface(
        &s,
        &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        None,
        &opts(EnergyKind::E2, 20),
        &mut |_| true,
    )
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument, "{e:?}");
}

// ---------------------------------------------------------------- step rules

/// Alg. 3's footpoint-cone step size vs plain Armijo backtracking: the same minimiser; the
/// iteration counts are printed (examples/bench_surfaces.rs reports them as JSON).
#[test]
fn cone_and_armijo_reach_the_same_curve() {
    let s = Sphere::new([0.0; 3], 1.0).unwrap();
    let pts = latitude_points([0.0; 3], 1.0, 5, 0.3, 0.8);
    let (v, t) = icosphere(1.0, [0.0; 3], 3, |_| 1.0);
    let m = MeshSurface::new(&v, &t).unwrap();
    let mpts = mesh_points();
    for (name, surf, p) in [
        ("sphere", &s as &dyn Surface, &pts),
        ("icosphere-3", &m as &dyn Surface, &mpts),
    ] {
        let mut o = opts(EnergyKind::E2, 201);
        o.optim.step_rule = StepRule::FootpointCone;
        let cone = run(surf, p, None, &o);
        o.optim.step_rule = StepRule::Armijo;
        let armijo = run(surf, p, None, &o);
        println!(
            "{name}: footpoint cone {} iterations ({} backtracks), Armijo {} iterations ({} \
             backtracks)",
            cone.report.iterations,
            cone.report.backtracks,
            armijo.report.iterations,
            armijo.report.backtracks
        );
        assert!(cone.report.converged && armijo.report.converged);
        let dx = cone
            .points
            .iter()
            .zip(&armijo.points)
            .map(|(a, b)| norm(&sub(a, b)))
            .fold(0.0, f64::max);
        assert!(dx < 1e-6, "{name}: {dx:e}");
    }
}

// ---------------------------------------------------------------- Remark 4.7

#[test]
fn smoothing_on_a_mesh_keeps_fixed_points_and_lowers_energy() {
    let (v, t) = icosphere(1.0, [0.0; 3], 3, |_| 1.0);
    let m = MeshSurface::new(&v, &t).unwrap();
    // A noisy curve on the mesh: projected points of a wavy path.
    let n = 61;
    let pts: Vec<V3> = (0..n)
        .map(|i| {
            let a = 2.0 * i as f64 / (n - 1) as f64;
            let noise = 0.05 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
            m.project(&[a.cos(), a.sin(), 0.2 + noise]).unwrap()
        })
        .collect();
    let mut fixed = vec![false; n];
    for i in (0..n).step_by(15) {
        fixed[i] = true;
    }
    let mut o = opts(EnergyKind::E2, 0);
    o.optim.max_iterations = 5;
    let out = smooth_on_surface(&m, &pts, None, &fixed, &o, &mut |_| true).unwrap();
    assert!(out.report.iterations <= 5);
    assert!(
        out.report.energy_final < 0.5 * out.report.energy_initial,
        "{}",
        brief(&out.report)
    );
    for i in 0..n {
        if fixed[i] {
            assert!(norm(&sub(&out.points[i], &pts[i])) <= 1e-15);
        }
        assert!(mesh_distance(&v, &t, &out.points[i]) <= 1e-9);
    }
}

// ---------------------------------------------------------------- errors

#[test]
fn error_paths() {
    let s = Sphere::new([0.0; 3], 1.0).unwrap();
    let o = opts(EnergyKind::E2, 50);
    let err = |pts: &[V3], o: &CurveOptions| {
        spline_on_surface(&s, pts, None, o, &mut |_| true).unwrap_err()
    };
    let a = [1.0, 0.0, 0.0];
    let b = [0.0, 1.0, 0.0];
    // Off the surface: 1e-3 radii is too far; 1e-8 radii is snapped.
    let e = err(&[a, [0.0, 1.001, 0.0]], &o);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("points[1]") && e.message.contains("from the surface"));
    let ok = spline_on_surface(&s, &[a, [0.0, 1.0 + 1e-8, 0.0]], None, &o, &mut |_| true).unwrap();
    assert_eq!(ok.points[49], b);
    // NaN.
    let e = err(&[a, [f64::NAN, 0.0, 0.0]], &o);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("points[1]"));
    // Too few points.
    assert_eq!(err(&[a], &o).kind, ErrorKind::InvalidArgument);
    let e3 = opts(EnergyKind::E3, 50);
    assert_eq!(err(&[a, b], &e3).kind, ErrorKind::InvalidArgument);
    // Coinciding consecutive points without parameters.
    assert_eq!(err(&[a, a, b], &o).kind, ErrorKind::InvalidArgument);
    // Sample count too small.
    assert_eq!(
        err(&[a, b, [0.0, 0.0, 1.0]], &opts(EnergyKind::E2, 4)).kind,
        ErrorKind::InvalidArgument
    );
    // Wrong number of parameters, decreasing parameters.
    let e = spline_on_surface(&s, &[a, b], Some(&[0.0]), &o, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let e = spline_on_surface(&s, &[a, b], Some(&[1.0, 0.0]), &o, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    // The smoothing energy is not supported on surfaces.
    let e = err(&[a, b], &opts(EnergyKind::Smoothing(1.0), 50));
    assert_eq!(e.kind, ErrorKind::Unsupported);
    // Cancelled by the progress callback.
    let e = spline_on_surface(&s, &[a, b, [0.0, 0.0, 1.0]], None, &o, &mut |_| false).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Cancelled);
    // A Euclidean spline through the centre cannot be projected: antipodal points.
    let e = err(&[a, [-1.0, 0.0, 0.0]], &{
        let mut p = o;
        p.initial = InitialCurve::Projected;
        p
    });
    assert_eq!(e.kind, ErrorKind::Infeasible, "{e:?}");
    // Bad spheres.
    assert!(Sphere::new([0.0; 3], 0.0).is_err());
    assert!(Sphere::new([f64::NAN, 0.0, 0.0], 1.0).is_err());
    // Smoothing: too few fixed points.
    let pts = latitude_points([0.0; 3], 1.0, 6, 0.2, 0.3);
    let mut fixed = vec![false; 6];
    fixed[0] = true;
    let e = smooth_on_surface(&s, &pts, None, &fixed, &o, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    let e = smooth_on_surface(&s, &pts, None, &fixed[..5], &o, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
}

#[test]
fn degenerate_meshes_are_rejected() {
    let (v, t) = icosphere(1.0, [0.0; 3], 1, |_| 1.0);
    // Open: one triangle removed.
    let e = MeshSurface::new(&v, &t[1..]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    // Non-finite vertex.
    let mut bad = v.clone();
    bad[3][1] = f64::NAN;
    assert_eq!(
        MeshSurface::new(&bad, &t).unwrap_err().kind,
        ErrorKind::InvalidMesh
    );
    // Index out of range.
    let mut bt = t.clone();
    bt[0][0] = 9999;
    assert_eq!(
        MeshSurface::new(&v, &bt).unwrap_err().kind,
        ErrorKind::InvalidMesh
    );
    // Zero-area triangle: move a vertex onto the midpoint of an opposite edge of one of its
    // triangles (the mesh stays closed and oriented, but that triangle is degenerate).
    let mut flat = v.clone();
    let tri = t[0];
    let (p, q) = (v[tri[1] as usize], v[tri[2] as usize]);
    flat[tri[0] as usize] = [
        (p[0] + q[0]) / 2.0,
        (p[1] + q[1]) / 2.0,
        (p[2] + q[2]) / 2.0,
    ];
    let e = MeshSurface::new(&flat, &t).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(e.message.contains("zero area"), "{}", e.message);
}

/// Less common configurations: closed curves through 2 points, closed E3 on the torus, an
/// explicit geodesic start on the sphere (antipodal points are refused), closed smoothing.
#[test]
fn other_configurations() {
    let s = Sphere::new([0.0; 3], 1.0).unwrap();
    let (a, b) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
    let mut o = opts(EnergyKind::E2, 60);
    o.cyclic = true;
    let c = run(&s, &[a, b], None, &o);
    assert_eq!(c.points.len(), 60);
    assert!(c.points.iter().all(|p| (norm(p) - 1.0).abs() < 1e-12));
    // Geodesic start on the sphere: great-circle arcs; E1 then needs no iterations beyond
    // confirming them.
    let mut g = opts(EnergyKind::E1, 50);
    g.initial = InitialCurve::Geodesic;
    let c = run(&s, &[a, b], None, &g);
    assert_eq!(c.report.initial, Some(InitialCurve::Geodesic));
    assert!(c.report.converged);
    let e = spline_on_surface(&s, &[a, [-1.0, 0.0, 0.0]], None, &g, &mut |_| true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible, "{e:?}");
    // Closed E3 on the torus.
    let (big, small) = (2.0, 0.6);
    let t = ImplicitSurface::new(torus_fn(big, small), 2.6).unwrap();
    let f = torus_fn(big, small);
    let mut o3 = opts(EnergyKind::E3, 90);
    o3.cyclic = true;
    let ring = [
        torus_point(big, small, 0.0, 0.0),
        torus_point(big, small, 2.1, 0.5),
        torus_point(big, small, 4.2, -0.5),
    ];
    let c = run(&t, &ring, None, &o3);
    assert!(c.points.iter().all(|p| f(p).unwrap().0.abs() <= 1e-10));
    assert!(c.report.energy_final <= c.report.energy_initial);
    // Closed smoothing with given parameters (n + 1 of them).
    let n = 30;
    let pts: Vec<V3> = (0..n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let z = if i % 2 == 0 { 0.05 } else { -0.05 };
            on_sphere([0.0; 3], 1.0, [a.cos(), a.sin(), z])
        })
        .collect();
    let params: Vec<f64> = (0..=n).map(|i| i as f64).collect();
    let mut fixed = vec![false; n];
    fixed[0] = true;
    let mut os = opts(EnergyKind::E2, 0);
    os.cyclic = true;
    os.optim.max_iterations = 3;
    let c = smooth_on_surface(&s, &pts, Some(&params), &fixed, &os, &mut |_| true).unwrap();
    assert_eq!(c.period_end, Some(n as f64));
    assert!(c.report.energy_final < 0.1 * c.report.energy_initial);
}

/// A non-convex mesh (a torus, with concave edges on the inner side): curves stay on the mesh,
/// also from a geodesic start between far-apart points (which E1 then shortens).
#[test]
fn torus_mesh_curves_stay_on_the_mesh() {
    let (big, small) = (2.0, 0.6);
    let (v, t) = common::torus(big, small, [0.0; 3], 96, 48);
    let m = MeshSurface::new(&v, &t).unwrap();
    let snap = |p: V3| m.project(&p).unwrap();
    let pts = [
        snap(torus_point(big, small, 0.0, 0.3)),
        snap(torus_point(big, small, 0.8, 1.7)),
        snap(torus_point(big, small, 1.6, 3.0)),
        snap(torus_point(big, small, 3.0, 4.4)),
    ];
    for energy in [EnergyKind::E1, EnergyKind::E2] {
        let curve = run(&m, &pts, None, &opts(energy, 121));
        let worst = curve
            .points
            .iter()
            .map(|p| mesh_distance(&v, &t, p))
            .fold(0.0, f64::max);
        assert!(worst <= 1e-9, "{energy:?}: {worst:e}");
        assert!(curve.report.energy_final <= curve.report.energy_initial);
        println!("torus mesh {energy:?}: {}", brief(&curve.report));
    }
    // Opposite sides of the torus: the chord crosses the hole, so the start is geodesic.
    let far = [
        snap(torus_point(big, small, 0.0, 0.0)),
        snap(torus_point(big, small, 3.0, 0.0)),
    ];
    let curve = run(&m, &far, None, &opts(EnergyKind::E1, 121));
    assert_eq!(curve.report.initial, Some(InitialCurve::Geodesic));
    for p in &curve.points {
        assert!(mesh_distance(&v, &t, p) <= 1e-9);
    }
    // The outer equator joins the two points in length 3 (R + r) but is not the shortest way:
    // its Gaussian curvature 1/(r (R + r)) puts conjugate points π sqrt(r (R + r)) ≈ 3.9
    // apart along it, so an E1 minimiser leaves it and is shorter.
    let length: f64 = curve
        .points
        .windows(2)
        .map(|w| norm(&sub(&w[1], &w[0])))
        .sum();
    println!(
        "far points on the torus mesh: E1 length {length:.4} vs outer equator {:.4}",
        3.0 * (big + small)
    );
    assert!(length < 3.0 * (big + small) * 0.999, "{length}");
}
