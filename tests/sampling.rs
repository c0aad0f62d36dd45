//! The shape-aware initial motion for narrow passages (`varmotion::obstacles::sampling`),
//! checked independently: parry's GJK distance between the convex posed body box and convex
//! boxes that make up every obstacle solid (the room's shell as six slabs), at 10 sub-steps
//! of every interval between consecutive output poses (barycenter linear, rotation slerp).

mod common;

use common::{box_mesh, merge, reversed};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose as PPose, Vector as PVec};
use parry3d_f64::shape::ConvexPolyhedron;
use varmotion::ErrorKind;
use varmotion::kinematics::Body;
use varmotion::obstacles::sampling::{
    SampledPath, SamplingOptions, UserPose, connect_keys, connect_keys_with_field,
    edge_displacement_bound, edge_pose,
};
use varmotion::obstacles::{DistanceField, Scene};

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// An axis-aligned box from its corners.
fn aabox(lo: [f64; 3], hi: [f64; 3]) -> Mesh {
    box_mesh(
        0.5 * (hi[0] - lo[0]),
        0.5 * (hi[1] - lo[1]),
        0.5 * (hi[2] - lo[2]),
        [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ],
    )
}

fn hull(points: impl Iterator<Item = Vector3<f64>>) -> ConvexPolyhedron {
    let p: Vec<PVec> = points.map(|v| PVec::new(v.x, v.y, v.z)).collect();
    ConvexPolyhedron::from_convex_hull(&p).expect("hull")
}

/// The body: a long thin box `0.7 × 0.3 × 0.2`, off the body frame's origin so that the
/// barycenter and the origin differ.
const BODY_CENTER: [f64; 3] = [0.3, -0.2, 0.1];

fn body_mesh() -> Mesh {
    box_mesh(0.35, 0.15, 0.1, BODY_CENTER)
}

struct World {
    body_mesh: Mesh,
    body: Body,
    scene: Scene,
    /// Convex pieces whose union is the obstacles' solid (for the independent check).
    pieces: Vec<ConvexPolyhedron>,
}

/// A closed room (inner `[-1.5, 1.5] × [-1, 1]²`, walls 0.2 thick) as one shell obstacle, plus
/// `walls` (boxes, each one obstacle).
fn world(walls: &[([f64; 3], [f64; 3])]) -> World {
    let body_mesh = body_mesh();
    let body = Body::from_mesh(&body_mesh.0, &body_mesh.1).unwrap();
    let (lo, hi) = ([-1.5, -1.0, -1.0], [1.5, 1.0, 1.0]);
    let w = 0.2;
    let outer = aabox(
        [lo[0] - w, lo[1] - w, lo[2] - w],
        [hi[0] + w, hi[1] + w, hi[2] + w],
    );
    let inner = aabox(lo, hi);
    let shell = merge(&[outer, reversed(&inner)]);
    let mut scene = Scene::new();
    scene.add_obstacle(&shell.0, &shell.1).unwrap();
    let mut boxes = Vec::new();
    for k in 0..3 {
        let mut a_lo = [lo[0] - w, lo[1] - w, lo[2] - w];
        let mut a_hi = [hi[0] + w, hi[1] + w, hi[2] + w];
        a_hi[k] = lo[k];
        boxes.push((a_lo, a_hi));
        a_lo[k] = hi[k];
        a_hi[k] = hi[k] + w;
        boxes.push((a_lo, a_hi));
    }
    for &(l, h) in walls {
        let m = aabox(l, h);
        scene.add_obstacle(&m.0, &m.1).unwrap();
        boxes.push((l, h));
    }
    let pieces = boxes
        .iter()
        .map(|(l, h)| hull(aabox(*l, *h).0.iter().map(|v| Vector3::from(*v))))
        .collect();
    World {
        body_mesh,
        body,
        scene,
        pieces,
    }
}

/// A wall `x ∈ [-0.1, 0.1]` across the room with the opening `|y| < hy, |z| < hz`, as four
/// boxes reaching into the room's walls.
fn wall_with_opening(hy: f64, hz: f64) -> Vec<([f64; 3], [f64; 3])> {
    let (x0, x1, e) = (-0.1, 0.1, 1.1);
    vec![
        ([x0, -e, hz], [x1, e, e]),
        ([x0, -e, -e], [x1, e, -hz]),
        ([x0, -e, -hz], [x1, -hy, hz]),
        ([x0, hy, -hz], [x1, e, hz]),
    ]
}

/// The same wall as [`wall_with_opening`] as one closed genus-1 mesh (a slab with a square
/// hole `|y|, |z| < h`).
fn wall_mesh(h: f64) -> Mesh {
    let (x0, x1, e) = (-0.1, 0.1, 1.1);
    let ring = |s: f64| [[-s, -s], [s, -s], [s, s], [-s, s]];
    let mut v = Vec::new();
    for x in [x0, x1] {
        for s in [e, h] {
            for p in ring(s) {
                v.push([x, p[0], p[1]]);
            }
        }
    }
    // Outer front 0..4, inner front 4..8, outer back 8..12, inner back 12..16.
    let (o, i, ob, ib) = (0u32, 4u32, 8u32, 12u32);
    let mut t = Vec::new();
    let mut quad = |a: u32, b: u32, c: u32, d: u32| {
        t.push([a, b, c]);
        t.push([a, c, d]);
    };
    for k in 0..4u32 {
        let n = (k + 1) % 4;
        quad(o + k, o + n, i + n, i + k);
        quad(ob + k, ib + k, ib + n, ob + n);
        quad(o + n, o + k, ob + k, ob + n);
        quad(i + k, i + n, ib + n, ib + k);
    }
    (v, t)
}

/// Independent body–obstacles distance (0 when overlapping) at a user pose.
fn gjk_distance(w: &World, p: &UserPose) -> f64 {
    let r = p.0.to_rotation_matrix();
    let b = hull(w.body_mesh.0.iter().map(|v| r * Vector3::from(*v) + p.1));
    let id = PPose::identity();
    w.pieces
        .iter()
        .map(|o| {
            parry3d_f64::query::distance(&id, &b, &id, o)
                .unwrap()
                .distance
        })
        .fold(f64::INFINITY, f64::min)
}

/// The edge interpolation, written out independently: barycenter linear, rotation slerp.
fn between(body: &Body, a: &UserPose, b: &UserPose, s: f64) -> UserPose {
    let bc = body.mass_properties().barycenter;
    let ca = a.0 * bc + a.1;
    let cb = b.0 * bc + b.1;
    let qb = if a.0.coords.dot(&b.0.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-b.0.into_inner())
    } else {
        b.0
    };
    let q = if a.0.angle_to(&qb) < 1e-12 {
        a.0
    } else {
        a.0.slerp(&qb, s)
    };
    (q, ca + (cb - ca) * s - q * bc)
}

/// Smallest independent distance over the path at 10 sub-steps per interval.
fn min_distance(w: &World, path: &SampledPath) -> f64 {
    let mut min = f64::INFINITY;
    for e in path.poses.windows(2) {
        for j in 0..=10 {
            let p = between(&w.body, &e[0], &e[1], j as f64 / 10.0);
            min = min.min(gjk_distance(w, &p));
        }
    }
    min
}

fn pose(axis: [f64; 3], angle: f64, barycenter: [f64; 3], body: &Body) -> UserPose {
    let q = UnitQuaternion::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle);
    let bc = body.mass_properties().barycenter;
    (q, Vector3::from(barycenter) - q * bc)
}

/// Window `0.5 × 0.5`; keys on both sides with the long axis across the window (along y).
fn window_case() -> (World, UserPose, UserPose) {
    let w = world(&wall_with_opening(0.25, 0.25));
    let a = pose(
        [0.0, 0.0, 1.0],
        90f64.to_radians(),
        [-0.9, 0.3, -0.2],
        &w.body,
    );
    let b = pose(
        [0.0, 1.0, 1.0],
        90f64.to_radians(),
        [0.9, -0.3, 0.3],
        &w.body,
    );
    (w, a, b)
}

fn check_path(w: &World, path: &SampledPath, a: &UserPose, b: &UserPose, clearance: f64) {
    assert!(path.certified);
    assert!(path.min_clearance >= clearance, "{}", path.min_clearance);
    assert_eq!(path.poses.first(), Some(a));
    assert_eq!(path.poses.last(), Some(b));
    let d = min_distance(w, path);
    assert!(
        d >= clearance - 1e-9,
        "independent distance {d} below the clearance {clearance}"
    );
    // The certified bound is a lower bound on what GJK measures.
    assert!(
        path.min_clearance <= d + 1e-9,
        "{} > {d}",
        path.min_clearance
    );
}

#[test]
fn window_narrower_than_the_enclosing_ball_is_passed() {
    let (w, a, b) = window_case();
    let radius = w.body.mass_properties().bounding_radius;
    // The enclosing ball cannot pass: its radius exceeds half the window's smaller side.
    assert!(radius > 0.25, "{radius}");
    // The keys do not fit through directly: the straight edge collides.
    let direct = (0..=20)
        .map(|j| gjk_distance(&w, &between(&w.body, &a, &b, j as f64 / 20.0)))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(direct, 0.0);
    let opts = SamplingOptions::default();
    let path = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap();
    check_path(&w, &path, &a, &b, 0.0);
    assert!(path.samples_used > 0 && path.samples_used <= opts.max_samples);
    // The path goes through the window: some pose has its barycenter in the wall's slab.
    let bc = w.body.mass_properties().barycenter;
    assert!(path.poses.iter().any(|p| (p.0 * bc + p.1).x.abs() < 0.1));
}

#[test]
fn window_in_a_one_mesh_wall() {
    // The window's wall as a single genus-1 obstacle (the independent check still uses the
    // four boxes, the same solid).
    let mut w = world(&[]);
    let m = wall_mesh(0.25);
    w.scene.add_obstacle(&m.0, &m.1).unwrap();
    for (l, h) in wall_with_opening(0.25, 0.25) {
        w.pieces
            .push(hull(aabox(l, h).0.iter().map(|v| Vector3::from(*v))));
    }
    let (_, a, b) = window_case();
    let path = connect_keys(&w.scene, &w.body, &a, &b, &SamplingOptions::default()).unwrap();
    check_path(&w, &path, &a, &b, 0.0);
}

#[test]
fn window_with_the_field_bound() {
    let (w, a, b) = window_case();
    let bc = w.body.mass_properties().barycenter;
    let keys = [a.0 * bc + a.1, b.0 * bc + b.1];
    let field = DistanceField::build(&w.scene, 0.0, 0.0, 48, &keys).unwrap();
    let opts = SamplingOptions::default();
    let path = connect_keys_with_field(&w.scene, Some(&field), &w.body, &a, &b, &opts).unwrap();
    // (For this 12-triangle box the field rarely decides: its bound subtracts the radius of
    // the BVH leaf spheres, here up to 0.38. What matters is that the exact engine takes over
    // wherever it cannot, and the path is still certified.)
    check_path(&w, &path, &a, &b, 0.0);
    assert!(path.exact_queries <= path.distance_queries);
}

#[test]
fn edge_pose_and_displacement_bound() {
    // The interpolation matches the independent one, and no body vertex moves more than
    // L·|s' − s| between parameters (random pose pairs up to 180° apart, random parameters).
    let body = Body::from_mesh(&body_mesh().0, &body_mesh().1).unwrap();
    let verts = body_mesh().0;
    let mut rng = common::Rng(3);
    for _ in 0..200 {
        let qa = common::rot(&rng.quaternion());
        let qb = common::rot(&rng.quaternion());
        let to_q = |m: nalgebra::Matrix3<f64>| {
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(m))
        };
        let a = (to_q(qa), rng.direction() * rng.range(0.0, 2.0));
        let b = (to_q(qb), rng.direction() * rng.range(0.0, 2.0));
        let l = edge_displacement_bound(&body, &a, &b);
        let (s0, s1) = (rng.uniform(), rng.uniform());
        let (p0, p1) = (edge_pose(&body, &a, &b, s0), edge_pose(&body, &a, &b, s1));
        let r0 = between(&body, &a, &b, s0);
        assert!((p0.1 - r0.1).norm() < 1e-9 && p0.0.angle_to(&r0.0) < 1e-9);
        for v in &verts {
            let x = Vector3::from(*v);
            let d = ((p1.0 * x + p1.1) - (p0.0 * x + p0.1)).norm();
            assert!(
                d <= l * (s1 - s0).abs() + 1e-12,
                "{d} > {}",
                l * (s1 - s0).abs()
            );
        }
    }
}

/// Distance from a point to an axis-aligned box (0 inside).
fn box_point_distance(l: &[f64; 3], h: &[f64; 3], p: &Vector3<f64>) -> f64 {
    let mut s = 0.0;
    for k in 0..3 {
        let d = (l[k] - p[k]).max(p[k] - h[k]).max(0.0);
        s += d * d;
    }
    s.sqrt()
}

#[test]
fn point_body_passes_the_window() {
    // A body of 7 × 3 × 3 sample points spanning the same box; checked independently by the
    // points' distances to the boxes making up the obstacles.
    let mut pts = Vec::new();
    for i in 0..7 {
        for j in 0..3 {
            for k in 0..3 {
                pts.push([
                    BODY_CENTER[0] - 0.35 + 0.7 * i as f64 / 6.0,
                    BODY_CENTER[1] - 0.15 + 0.15 * j as f64,
                    BODY_CENTER[2] - 0.1 + 0.1 * k as f64,
                ]);
            }
        }
    }
    let body = Body::from_points(&pts, None).unwrap();
    let w = world(&wall_with_opening(0.25, 0.25));
    let a = pose(
        [0.0, 0.0, 1.0],
        90f64.to_radians(),
        [-0.9, 0.3, -0.2],
        &body,
    );
    let b = pose([0.0, 1.0, 1.0], 90f64.to_radians(), [0.9, -0.3, 0.3], &body);
    let opts = SamplingOptions {
        clearance: 0.02,
        ..SamplingOptions::default()
    };
    let path = connect_keys(&w.scene, &body, &a, &b, &opts).unwrap();
    assert!(path.certified && path.min_clearance >= 0.02);
    let mut boxes: Vec<([f64; 3], [f64; 3])> = wall_with_opening(0.25, 0.25);
    let (lo, hi, t) = ([-1.5, -1.0, -1.0], [1.5, 1.0, 1.0], 0.2);
    for k in 0..3 {
        let mut l = [lo[0] - t, lo[1] - t, lo[2] - t];
        let mut h = [hi[0] + t, hi[1] + t, hi[2] + t];
        h[k] = lo[k];
        boxes.push((l, h));
        l[k] = hi[k];
        h[k] = hi[k] + t;
        boxes.push((l, h));
    }
    let mut min = f64::INFINITY;
    for e in path.poses.windows(2) {
        for j in 0..=10 {
            let p = between(&body, &e[0], &e[1], j as f64 / 10.0);
            for x in &pts {
                let y = p.0 * Vector3::from(*x) + p.1;
                for (l, h) in &boxes {
                    min = min.min(box_point_distance(l, h, &y));
                }
            }
        }
    }
    assert!(min >= 0.02 - 1e-9, "{min}");
}

#[test]
fn keys_closer_than_the_slack() {
    // Both keys 0.002 from the wall, less than the slack (0.01·r ≈ 0.0039); then with the
    // clearance 0.0015 (keys 0.0005 beyond it).
    let (w, _, _) = window_case();
    let x = 0.1 + 0.35 + 0.002;
    let a = pose([0.0, 0.0, 1.0], 0.0, [-x, 0.6, 0.6], &w.body);
    let b = pose([0.0, 0.0, 1.0], 0.0, [x, -0.6, -0.6], &w.body);
    let path = connect_keys(&w.scene, &w.body, &a, &b, &SamplingOptions::default()).unwrap();
    check_path(&w, &path, &a, &b, 0.0);
    let opts = SamplingOptions {
        clearance: 0.0015,
        ..SamplingOptions::default()
    };
    let path = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap();
    check_path(&w, &path, &a, &b, 0.0015);
}

#[test]
fn window_with_clearance() {
    let (w, a, b) = window_case();
    let opts = SamplingOptions {
        clearance: 0.03,
        seed: 7,
        ..SamplingOptions::default()
    };
    let path = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap();
    check_path(&w, &path, &a, &b, 0.03);
}

#[test]
fn same_seed_same_path_other_seed_other_path() {
    let (w, a, b) = window_case();
    let opts = SamplingOptions {
        seed: 11,
        ..SamplingOptions::default()
    };
    let p1 = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap();
    let p2 = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap();
    assert_eq!(p1, p2);
    let other = SamplingOptions { seed: 12, ..opts };
    let p3 = connect_keys(&w.scene, &w.body, &a, &b, &other).unwrap();
    assert_ne!(p1.poses, p3.poses);
    check_path(&w, &p3, &a, &b, 0.0);
}

#[test]
fn slot_is_passed() {
    // A slot 1.0 wide and 0.26 high: only the body's 0.2 side fits across its height; the
    // keys hold that side along y.
    let w = world(&wall_with_opening(0.5, 0.13));
    let radius = w.body.mass_properties().bounding_radius;
    assert!(radius > 0.13);
    let a = pose(
        [1.0, 0.0, 0.0],
        90f64.to_radians(),
        [-0.9, 0.0, 0.4],
        &w.body,
    );
    let b = pose(
        [1.0, 1.0, 0.0],
        120f64.to_radians(),
        [0.9, 0.2, -0.4],
        &w.body,
    );
    let path = connect_keys(&w.scene, &w.body, &a, &b, &SamplingOptions::default()).unwrap();
    check_path(&w, &path, &a, &b, 0.0);
}

#[test]
fn free_scene_takes_the_direct_edge() {
    let w = world(&[]);
    let a = pose([0.0, 0.0, 1.0], 0.3, [-0.8, 0.0, 0.0], &w.body);
    let b = pose([1.0, 0.0, 0.0], 1.0, [0.8, 0.1, 0.0], &w.body);
    let path = connect_keys(&w.scene, &w.body, &a, &b, &SamplingOptions::default()).unwrap();
    assert_eq!(path.samples_used, 0);
    assert_eq!(path.raw_poses, 2);
    check_path(&w, &path, &a, &b, 0.0);
}

#[test]
fn closed_wall_is_infeasible_within_the_budget() {
    let w = world(&[([-0.1, -1.1, -1.1], [0.1, 1.1, 1.1])]);
    let (_, a, b) = window_case();
    let opts = SamplingOptions {
        max_samples: 1500,
        ..SamplingOptions::default()
    };
    let e = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible);
    assert!(
        e.message.contains("budget of 1500 samples"),
        "{}",
        e.message
    );
    assert!(e.message.contains("1500 used"), "{}", e.message);
}

#[test]
fn key_enclosed_in_a_shell_is_infeasible() {
    // A hollow box around the first key (cavity 1.0 × 0.8 × 0.8, walls 0.1).
    let mut w = world(&[]);
    let c = [-0.9, 0.3, -0.2];
    let inner = box_mesh(0.5, 0.4, 0.4, c);
    let outer = box_mesh(0.6, 0.5, 0.5, c);
    let shell = merge(&[outer, reversed(&inner)]);
    w.scene.add_obstacle(&shell.0, &shell.1).unwrap();
    let (_, a, b) = window_case();
    let opts = SamplingOptions {
        max_samples: 1000,
        ..SamplingOptions::default()
    };
    let e = connect_keys(&w.scene, &w.body, &a, &b, &opts).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible, "{}", e.message);
    assert!(
        e.message.contains("budget of 1000 samples"),
        "{}",
        e.message
    );
}

#[test]
fn colliding_key_and_bad_options_are_rejected() {
    let (w, a, _) = window_case();
    let inside = pose([0.0, 0.0, 1.0], 0.0, [0.0, 0.8, 0.8], &w.body);
    let e = connect_keys(&w.scene, &w.body, &inside, &a, &SamplingOptions::default()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    // A key closer than the clearance.
    let near = pose(
        [0.0, 0.0, 1.0],
        0.0,
        [-0.1 - 0.35 - 0.01, 0.6, 0.6],
        &w.body,
    );
    let opts = SamplingOptions {
        clearance: 0.02,
        ..SamplingOptions::default()
    };
    let e = connect_keys(&w.scene, &w.body, &near, &a, &opts).unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    let bad = SamplingOptions {
        clearance: -1.0,
        ..SamplingOptions::default()
    };
    let e = connect_keys(&w.scene, &w.body, &a, &a, &bad).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
}
