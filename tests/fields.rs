//! Distance fields and geodesic paths (thesis sect. 6.1, Alg. 6 step 2): the interpolation
//! bound against the exact point distance, first-order geodesic distances, obstacle-avoiding
//! back-traced paths, the choice of the shorter way around (Fig. 6.4), and unreachable targets.

mod common;

use common::{Rng, box_mesh};
use nalgebra::Vector3;
use varmotion::error::ErrorKind;
use varmotion::obstacles::{DistanceField, GeodesicField, Scene, initial_curve};

type V3 = Vector3<f64>;

fn scene_of(boxes: &[([f64; 3], [f64; 3])]) -> Scene {
    let mut s = Scene::new();
    for (half, c) in boxes {
        let (v, t) = box_mesh(half[0], half[1], half[2], *c);
        s.add_obstacle(&v, &t).unwrap();
    }
    s
}

/// Checks every segment of `path` at 10 sub-steps with the exact distance; returns the
/// smallest distance seen.
fn min_exact_distance(scene: &Scene, path: &[V3]) -> f64 {
    let mut m = f64::INFINITY;
    for w in path.windows(2) {
        for s in 0..=10 {
            let p = w[0] + (w[1] - w[0]) * (s as f64 / 10.0);
            m = m.min(scene.point_distance(&p, f64::INFINITY).distance);
        }
    }
    m
}

fn length(path: &[V3]) -> f64 {
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

#[test]
fn interpolated_field_is_within_half_cell_diagonal_of_exact() {
    let scene = scene_of(&[
        ([0.5, 0.3, 0.4], [0.0, 0.0, 0.0]),
        ([0.2, 0.6, 0.2], [1.2, 0.3, -0.2]),
        ([0.3, 0.3, 0.3], [-0.9, 0.8, 0.5]),
    ]);
    let field = DistanceField::build(&scene, 0.1, 0.2, 48, &[]).unwrap();
    let bound = field.error_bound();
    assert!((bound - 0.5 * 3f64.sqrt() * field.cell_size()).abs() < 1e-15);
    let (lo, hi) = (field.origin(), field.upper());
    let mut rng = Rng(7);
    let mut worst_above: f64 = f64::NEG_INFINITY;
    let mut worst_below: f64 = f64::NEG_INFINITY;
    let mut exact_region = 0;
    for _ in 0..20000 {
        let p = V3::new(
            rng.range(lo[0] - 0.3, hi[0] + 0.3),
            rng.range(lo[1] - 0.3, hi[1] + 0.3),
            rng.range(lo[2] - 0.3, hi[2] + 0.3),
        );
        let exact = scene.point_distance(&p, f64::INFINITY).distance;
        let (v, g) = field.value_and_gradient(&p);
        assert!(g.iter().all(|x| x.is_finite()));
        worst_above = worst_above.max(v - exact);
        assert!(
            v <= exact + bound + 1e-12,
            "field {v} exceeds exact {exact} by more than {bound} at {p:?}"
        );
        let inside_grid = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
        if inside_grid && exact < field.cap() - bound {
            exact_region += 1;
            worst_below = worst_below.max(exact - v);
            assert!(
                v >= exact - bound - 1e-12,
                "field {v} below exact {exact} by more than {bound} at {p:?}"
            );
        }
    }
    assert!(
        exact_region > 2000,
        "{exact_region} samples where the field is exact"
    );
    eprintln!(
        "h = {:.4}, bound = {bound:.4}, worst over = {worst_above:.4}, worst under = \
         {worst_below:.4}",
        field.cell_size()
    );
    // The gradient of the interpolant agrees with the exact gradient away from the surface
    // and the medial axis: check a point in front of a face.
    let (_, g) = field.value_and_gradient(&V3::new(0.0, 0.0, 0.7));
    assert!((g - V3::new(0.0, 0.0, 1.0)).norm() < 0.05, "{g:?}");
}

#[test]
fn geodesic_distance_in_an_empty_box_is_euclidean_to_first_order() {
    // The box is far away from the region of interest, so it only sets the grid.
    let scene = scene_of(&[([0.1, 0.1, 0.1], [5.0, 5.0, 5.0])]);
    let source = V3::new(0.3, 0.2, 0.1);
    let field = DistanceField::build(&scene, 0.0, 0.0, 64, &[V3::zeros()]).unwrap();
    let geo = GeodesicField::compute(&field, &source).unwrap();
    let h = field.cell_size();
    assert!((geo.sweeping_error(&source) - h).abs() < 1e-15);
    let mut rng = Rng(3);
    let mut worst_over: f64 = 0.0;
    let mut worst_under: f64 = 0.0;
    for _ in 0..20000 {
        let (lo, hi) = (field.origin(), field.upper());
        let p = V3::new(
            rng.range(lo[0], hi[0]),
            rng.range(lo[1], hi[1]),
            rng.range(lo[2], hi[2]),
        );
        if scene.point_distance(&p, f64::INFINITY).distance < 0.5 {
            continue;
        }
        let e = (p - source).norm();
        let d = geo.distance(&p);
        worst_over = worst_over.max(d - e);
        worst_under = worst_under.max(e - d);
        let err = geo.sweeping_error(&p);
        assert!(
            d >= e - 1e-9 && d <= e + err,
            "geodesic {d} vs euclidean {e}, allowed {err}, h = {h}"
        );
    }
    eprintln!(
        "h = {h:.4}: overestimate ≤ {:.3} h, underestimate ≤ {:.2e}, {} rounds",
        worst_over / h,
        worst_under,
        geo.rounds()
    );
    assert!(worst_under < 1e-9);
    // 64 cells: R/h up to ~60 here, the stated error there is ≈ 3.4 h.
    assert!(worst_over < 2.5 * h);
}

#[test]
fn path_goes_around_a_wall() {
    // A wall in the plane x = 0 between source and target.
    let scene = scene_of(&[([0.05, 1.0, 1.0], [0.0, 0.0, 0.0])]);
    let (clearance, radius) = (0.05, 0.1);
    let source = V3::new(-1.0, 0.0, 0.0);
    let target = V3::new(1.0, 0.1, 0.0);
    let field = DistanceField::build(&scene, clearance, radius, 64, &[source, target]).unwrap();
    let geo = GeodesicField::compute(&field, &source).unwrap();
    let path = geo.path(&target, 100).unwrap();
    assert_eq!(path.len(), 100);
    assert!((path[0] - source).norm() < 1e-12);
    assert!((path[99] - target).norm() < 1e-12);
    let straight = (target - source).norm();
    let len = length(&path);
    let m = min_exact_distance(&scene, &path);
    let need = clearance + radius - field.error_bound();
    eprintln!(
        "wall: straight {straight:.3}, path {len:.3}, geodesic {:.3}, min distance {m:.4} \
         (need ≥ {need:.4})",
        geo.distance(&target)
    );
    assert!(
        len > straight + 0.5,
        "path length {len} vs straight {straight}"
    );
    assert!(m >= need, "path comes within {m} of the wall, need {need}");
    // The shortest way around a 2×2 wall from these points is about 2·√(1.15² + 1) ≈ 3.05.
    let ideal = 2.0 * (1.0f64 + 1.15 * 1.15).sqrt();
    assert!(
        len < ideal + 0.3,
        "path {len} much longer than the way around {ideal}"
    );
}

#[test]
fn path_takes_the_shorter_way_around_fig_6_4() {
    // A flat plate (thin in z, wide in y) between source and target, off-centre in y: its
    // edge at y = +0.4 is much closer than the one at y = −1.6, and it spans z fully, so the
    // two ways around are over its +y edge (short) and its −y edge (long).
    let scene = scene_of(&[([0.1, 1.0, 2.0], [0.0, -0.6, 0.0])]);
    let (clearance, radius) = (0.05, 0.05);
    let source = V3::new(-1.0, 0.0, 0.0);
    let target = V3::new(1.0, 0.0, 0.0);
    let field = DistanceField::build(&scene, clearance, radius, 64, &[source, target]).unwrap();
    let geo = GeodesicField::compute(&field, &source).unwrap();
    let path = geo.path(&target, 80).unwrap();
    let max_y = path.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
    let min_y = path.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    let m = min_exact_distance(&scene, &path);
    eprintln!(
        "Fig. 6.4: path y in [{min_y:.3}, {max_y:.3}] -> goes around the +y edge (shorter); \
         length {:.3}, min distance {m:.4}",
        length(&path)
    );
    // The shorter way: over the +y edge (y = 0.4 + margin), never on the −y side.
    assert!(max_y > 0.4 + clearance + radius - field.error_bound());
    assert!(min_y > -0.1);
    assert!(m >= clearance + radius - field.error_bound());
    // Lengths of the two ways (straight legs to the plate's edge corners, 0.2 across): over
    // the +y edge ≈ 2·|(0.9, 0.5)| + 0.2 ≈ 2.26, under the −y edge ≈ 2·|(0.9, 1.7)| + 0.2 ≈
    // 4.05 (margins add a little to both). The path is the short one.
    let short = 2.0 * (0.81f64 + 0.25).sqrt() + 0.2;
    let long = 2.0 * (0.81f64 + 1.7 * 1.7).sqrt() + 0.2;
    assert!(length(&path) < short + 0.2 && length(&path) < long - 1.0);
}

#[test]
fn enclosed_and_blocked_targets_are_infeasible() {
    // A closed room of six slabs around the origin; the source is outside.
    let w = 0.05;
    let s = 0.5;
    let scene = scene_of(&[
        ([w, s + w, s + w], [-s, 0.0, 0.0]),
        ([w, s + w, s + w], [s, 0.0, 0.0]),
        ([s + w, w, s + w], [0.0, -s, 0.0]),
        ([s + w, w, s + w], [0.0, s, 0.0]),
        ([s + w, s + w, w], [0.0, 0.0, -s]),
        ([s + w, s + w, w], [0.0, 0.0, s]),
    ]);
    let source = V3::new(1.5, 0.0, 0.0);
    let field = DistanceField::build(&scene, 0.02, 0.03, 48, &[source]).unwrap();
    let geo = GeodesicField::compute(&field, &source).unwrap();
    let err = geo.path(&V3::zeros(), 10).unwrap_err();
    assert_eq!(err.kind, ErrorKind::Infeasible);
    assert!(err.message.contains("unreachable"), "{}", err.message);
    // A target inside a wall is blocked.
    let err = geo.path(&V3::new(s, 0.0, 0.0), 10).unwrap_err();
    assert_eq!(err.kind, ErrorKind::Infeasible);
    assert!(err.message.contains("blocked"), "{}", err.message);
    // A source inside the room cannot reach the outside either.
    let inner = GeodesicField::compute(&field, &V3::new(0.1, 0.0, 0.0)).unwrap();
    assert_eq!(
        inner.path(&source, 10).unwrap_err().kind,
        ErrorKind::Infeasible
    );
    // But it reaches points in the room, staying away from the walls.
    let p = inner.path(&V3::new(-0.2, 0.2, 0.1), 20).unwrap();
    assert!(min_exact_distance(&scene, &p) >= 0.05 - field.error_bound());
}

#[test]
fn argument_errors_and_limits() {
    let scene = scene_of(&[([0.5, 0.5, 0.5], [0.0, 0.0, 0.0])]);
    let e = DistanceField::build(&scene, 0.1, 0.0, 257, &[]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Limit);
    assert_eq!(
        DistanceField::build(&scene, -0.1, 0.0, 32, &[])
            .unwrap_err()
            .kind,
        ErrorKind::InvalidArgument
    );
    assert_eq!(
        DistanceField::build(&scene, f64::NAN, 0.0, 32, &[])
            .unwrap_err()
            .kind,
        ErrorKind::InvalidArgument
    );
    assert_eq!(
        DistanceField::build(&scene, 0.1, 0.0, 3, &[])
            .unwrap_err()
            .kind,
        ErrorKind::InvalidArgument
    );
    assert_eq!(
        DistanceField::build(&Scene::new(), 0.1, 0.0, 32, &[])
            .unwrap_err()
            .kind,
        ErrorKind::InvalidArgument
    );
    let field = DistanceField::build(&scene, 0.1, 0.0, 32, &[]).unwrap();
    // Source inside the obstacle.
    assert_eq!(
        GeodesicField::compute(&field, &V3::zeros())
            .unwrap_err()
            .kind,
        ErrorKind::Infeasible
    );
    // Source outside the grid.
    assert_eq!(
        GeodesicField::compute(&field, &V3::new(9.0, 0.0, 0.0))
            .unwrap_err()
            .kind,
        ErrorKind::InvalidArgument
    );
    let geo = GeodesicField::compute(&field, &V3::new(0.65, 0.0, 0.0)).unwrap();
    assert_eq!(
        geo.path(&V3::new(-0.65, 0.0, 0.0), 1).unwrap_err().kind,
        ErrorKind::InvalidArgument
    );
    // The grid covers the box plus the margin plus two cells, with 32 cells on the longest
    // axis.
    let d = field.dims();
    assert!(d.iter().all(|&n| n <= 33), "{d:?}");
    assert!(field.origin()[0] <= -0.6 - 2.0 * field.cell_size() + 1e-12);
}

#[test]
fn initial_curve_through_keys_alg6_step2() {
    // Two walls; four keys alternating sides: every segment must go around a wall.
    let scene = scene_of(&[
        ([0.05, 0.8, 0.8], [0.0, 0.0, 0.0]),
        ([0.05, 0.8, 0.8], [1.5, 0.0, 0.0]),
    ]);
    let (clearance, radius) = (0.05, 0.05);
    let keys = [
        V3::new(-0.8, 0.0, 0.0),
        V3::new(0.75, 0.1, 0.0),
        V3::new(2.3, -0.1, 0.0),
        V3::new(0.75, -0.2, 0.1),
    ];
    let field = DistanceField::build(&scene, clearance, radius, 64, &keys).unwrap();
    let segs = initial_curve(&field, &keys, 40).unwrap();
    assert_eq!(segs.len(), 3);
    let need = clearance + radius - field.error_bound();
    for (i, s) in segs.iter().enumerate() {
        assert_eq!(s.len(), 40);
        assert!(
            (s[0] - keys[i]).norm() < 1e-12,
            "segment {i} starts at key {i}"
        );
        assert!(
            (s[39] - keys[i + 1]).norm() < 1e-12,
            "segment {i} ends at key {}",
            i + 1
        );
        let straight = (keys[i + 1] - keys[i]).norm();
        assert!(length(s) > straight + 0.3, "segment {i} goes around a wall");
        let m = min_exact_distance(&scene, s);
        assert!(m >= need, "segment {i}: distance {m} < {need}");
    }
    assert_eq!(
        initial_curve(&field, &keys[..1], 10).unwrap_err().kind,
        ErrorKind::InvalidArgument
    );
    // A key inside a wall is named.
    let bad = [keys[0], V3::new(0.0, 0.0, 0.0), keys[1]];
    let e = initial_curve(&field, &bad, 10).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible);
    assert!(e.message.contains("key 1"), "{}", e.message);
}

#[test]
fn decide_uses_the_exact_engine_only_near_the_threshold() {
    let scene = scene_of(&[
        ([0.5, 0.3, 0.4], [0.0, 0.0, 0.0]),
        ([0.2, 0.6, 0.2], [1.2, 0.3, -0.2]),
    ]);
    let field = DistanceField::build(&scene, 0.1, 0.1, 32, &[]).unwrap();
    let thr = 0.2;
    let (lo, hi) = (field.origin(), field.upper());
    let mut rng = Rng(11);
    let (mut fast, mut exact_calls) = (0, 0);
    for _ in 0..5000 {
        let p = V3::new(
            rng.range(lo[0] - 0.2, hi[0] + 0.2),
            rng.range(lo[1] - 0.2, hi[1] + 0.2),
            rng.range(lo[2] - 0.2, hi[2] + 0.2),
        );
        let exact = scene.point_distance(&p, f64::INFINITY).distance;
        let (d, was_exact) = field.decide(&scene, &p, thr);
        assert_eq!(
            d >= thr,
            exact >= thr,
            "decision differs at {p:?}: {d} vs {exact}"
        );
        if was_exact {
            exact_calls += 1;
            assert_eq!(d, exact);
        } else {
            fast += 1;
        }
    }
    eprintln!("decide: {fast} by the field, {exact_calls} by the exact engine");
    // 32 cells: the undecided band 2·bound ≈ 0.14 wide around the threshold.
    assert!(fast > 3 * exact_calls);
}

/// The fast path for posed bodies: a lower bound of the exact distance of apart solids and
/// negative for overlapping ones;
/// `decided` only when the exact distance keeps the threshold; one lookup far away; an
/// obstacle inside the body's bounding sphere is never decided by the field.
#[test]
fn body_bound_is_a_lower_bound_and_decides_only_when_safe() {
    let scene = scene_of(&[
        ([0.5, 0.5, 0.5], [0.0, 0.0, 0.0]),
        ([0.3, 1.0, 0.2], [2.0, 0.5, 0.0]),
    ]);
    let (v, t) = common::icosphere(0.4, [0.0; 3], 3, |d| 1.0 + 0.5 * d.x * d.x);
    let body = varmotion::kinematics::Body::from_mesh(&v, &t).unwrap();
    let field = DistanceField::build(&scene, 0.1, 0.4, 64, &[]).unwrap();
    let mut rng = Rng(11);
    let (mut decided, mut undecided) = (0, 0);
    for _ in 0..400 {
        let q = rng.quaternion();
        let r = common::rot(&q);
        let t = Vector3::new(
            rng.range(-1.5, 3.5),
            rng.range(-2.0, 2.5),
            rng.range(-1.5, 1.5),
        );
        let threshold = rng.range(0.0, 0.3);
        let fb = field.body_bound(&scene, &body, &r, &t, threshold);
        // The early-exit variant decides exactly when the full descent does, with its bound.
        assert_eq!(
            field.body_decides(&scene, &body, &r, &t, threshold),
            fb.decided.then_some(fb.lower)
        );
        let exact = scene.body_distance(&body, &r, &t, f64::INFINITY).distance;
        if exact >= 0.0 {
            assert!(
                fb.lower <= exact + 1e-12,
                "bound {} > exact {exact}",
                fb.lower
            );
        } else {
            assert!(fb.lower < 0.0, "overlap with bound {}", fb.lower);
        }
        if fb.decided {
            assert!(exact >= threshold && fb.lower >= threshold);
            decided += 1;
        } else {
            undecided += 1;
        }
    }
    assert!(
        decided > 50 && undecided > 20,
        "{decided} decided, {undecided} not"
    );
    // Far from everything: the root sphere decides with one lookup.
    let far = field.body_bound(
        &scene,
        &body,
        &nalgebra::Matrix3::identity(),
        &Vector3::new(0.0, 0.0, 6.0),
        0.1,
    );
    assert!(far.decided && far.lookups == 1);
    // A small obstacle inside a big body's sphere: never decided by the field, although the
    // body surface is far from it.
    let small = scene_of(&[([0.05, 0.05, 0.05], [0.0, 0.0, 0.0])]);
    let (bv, bt) = common::icosphere(2.0, [0.0; 3], 2, |_| 1.0);
    let big = varmotion::kinematics::Body::from_mesh(&bv, &bt).unwrap();
    let f2 = DistanceField::build(&small, 0.0, 2.0, 32, &[]).unwrap();
    let fb = f2.body_bound(
        &small,
        &big,
        &nalgebra::Matrix3::identity(),
        &Vector3::zeros(),
        0.0,
    );
    assert!(!fb.decided && fb.lower == f64::NEG_INFINITY, "{fb:?}");
    assert!(
        small
            .body_distance(
                &big,
                &nalgebra::Matrix3::identity(),
                &Vector3::zeros(),
                f64::INFINITY
            )
            .distance
            < 0.0
    );
}

/// Every node holds `min(exact distance, cap)`, also the nodes the build settles without a
/// query (far along a row from a node known to be far).
#[test]
fn nodes_hold_the_capped_exact_distance() {
    let scene = scene_of(&[
        ([0.3, 0.3, 0.3], [-1.0, 0.0, 0.0]),
        ([0.2, 0.6, 0.2], [1.5, 0.5, 0.3]),
    ]);
    let field = DistanceField::build(&scene, 0.05, 0.1, 48, &[V3::new(4.0, 3.0, 2.0)]).unwrap();
    let [nx, ny, nz] = field.dims();
    let mut capped = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let p = field.node_position(i, j, k);
                let exact = scene.point_distance(&p, f64::INFINITY).distance;
                let expected = exact.min(field.cap());
                assert_eq!(field.node(i, j, k).unwrap(), expected, "node {i} {j} {k}");
                capped += (expected == field.cap()) as usize;
            }
        }
    }
    assert!(
        capped > nx * ny * nz / 2,
        "the test needs far nodes: {capped}"
    );
}
