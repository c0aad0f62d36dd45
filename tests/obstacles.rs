//! The obstacle scene and the distance engine against independent brute-force computations:
//! parry's triangle–triangle distance (GJK) over all triangle pairs, and parry's oriented
//! point containment for overlaps.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Pose as PPose, Vector as PVec};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags, Triangle};
use varmotion::ErrorKind;
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};
use varmotion::obstacles::{
    BodyDistance, Scene, SceneMethod, SceneOptions, SceneReport, check_keys, solve_in_scene,
};

fn pv(p: &Vector3<f64>) -> PVec {
    PVec::new(p.x, p.y, p.z)
}

/// World triangles of a mesh under `x ↦ R x + t`.
fn posed_triangles(mesh: &Mesh, r: &Matrix3<f64>, t: &Vector3<f64>) -> Vec<[Vector3<f64>; 3]> {
    mesh.1
        .iter()
        .map(|f| {
            let p = |i: u32| r * Vector3::from(mesh.0[i as usize]) + t;
            [p(f[0]), p(f[1]), p(f[2])]
        })
        .collect()
}

/// Brute force: the smallest parry triangle–triangle distance over all pairs.
fn brute_surface_distance(a: &[[Vector3<f64>; 3]], b: &[[Vector3<f64>; 3]]) -> f64 {
    let id = PPose::identity();
    let tb: Vec<Triangle> = b
        .iter()
        .map(|t| Triangle::new(pv(&t[0]), pv(&t[1]), pv(&t[2])))
        .collect();
    let mut best = f64::INFINITY;
    for t in a {
        let ta = Triangle::new(pv(&t[0]), pv(&t[1]), pv(&t[2]));
        for u in &tb {
            let d = parry3d_f64::query::distance(&id, &ta, &id, u)
                .unwrap()
                .distance;
            best = best.min(d);
        }
    }
    best
}

/// Parry's oriented (pseudo-normal) mesh of `mesh` posed by `x ↦ R x + t`.
fn oriented(mesh: &Mesh, r: &Matrix3<f64>, t: &Vector3<f64>) -> TriMesh {
    let v = mesh
        .0
        .iter()
        .map(|p| pv(&(r * Vector3::from(*p) + t)))
        .collect();
    TriMesh::with_flags(v, mesh.1.clone(), TriMeshFlags::ORIENTED).unwrap()
}

/// Unsigned distance from `p` to the mesh surface (parry signs it for oriented meshes).
fn unsigned(tm: &TriMesh, p: PVec) -> f64 {
    tm.distance_to_point(&PPose::identity(), p, false).abs()
}

fn scene_of(meshes: &[&Mesh]) -> Scene {
    let mut s = Scene::new();
    for m in meshes {
        s.add_obstacle(&m.0, &m.1).unwrap();
    }
    s
}

fn query(scene: &Scene, body: &Body, q: &[f64; 4], t: &Vector3<f64>) -> BodyDistance {
    scene.body_distance(body, &rot(q), t, f64::INFINITY)
}

/// Brute-force overlap test of two posed meshes: some triangle pair intersects (parry
/// distance 0) or a vertex of one lies inside the other (parry's oriented containment).
fn brute_overlap(body: &Mesh, r: &Matrix3<f64>, t: &Vector3<f64>, obstacle: &Mesh) -> (f64, bool) {
    let a = posed_triangles(body, r, t);
    let b = posed_triangles(obstacle, &Matrix3::identity(), &Vector3::zeros());
    let surf = brute_surface_distance(&a, &b);
    let id = PPose::identity();
    let nested = oriented(obstacle, &Matrix3::identity(), &Vector3::zeros())
        .contains_point(&id, pv(&a[0][0]))
        || oriented(body, r, t).contains_point(&id, pv(&b[0][0]));
    (surf, surf <= 0.0 || nested)
}

/// Checks one pose against the brute force; returns the engine's signed distance.
///
/// Apart (surfaces more than 1e-9 apart, not nested): the distance agrees to 1e-9 and the
/// closest points and normal are consistent. Overlapping: the value is negative, the body's
/// point lies `−d` inside the obstacle (or the obstacle's point `−d` inside the body) with
/// its partner on the other surface, and translating the body by less than `−d` in any
/// direction leaves the solids overlapping (`−d` is a lower bound on the penetration depth).
fn check_pose(
    body_mesh: &Mesh,
    body: &Body,
    obstacle: &Mesh,
    scene: &Scene,
    q: &[f64; 4],
    t: &Vector3<f64>,
    rng: &mut Rng,
) -> f64 {
    let r = rot(q);
    let d = query(scene, body, q, t);
    assert!(d.exact);
    let (surf, overlap) = brute_overlap(body_mesh, &r, t, obstacle);
    let gap = (d.point_on_body - d.point_on_obstacle).norm();
    assert!(
        (gap - d.distance.abs()).abs() <= 1e-9,
        "{gap} vs {}",
        d.distance
    );
    assert!((d.normal.norm() - 1.0).abs() < 1e-12);
    if !overlap {
        if surf > 1e-9 {
            assert!(
                (d.distance - surf).abs() <= 1e-9,
                "apart: engine {} vs brute force {surf}",
                d.distance
            );
            let n = (d.point_on_body - d.point_on_obstacle) / d.distance;
            assert!((n - d.normal).norm() < 1e-9);
        }
        return d.distance;
    }
    assert!(
        d.distance < 0.0,
        "overlap (surface distance {surf}) but the engine says {}",
        d.distance
    );
    let id = PPose::identity();
    let body_tm = oriented(body_mesh, &r, t);
    let obs_tm = oriented(obstacle, &Matrix3::identity(), &Vector3::zeros());
    let depth = -d.distance;
    // One of the two points is a witness inside the other solid, the other its closest
    // surface point there.
    let on_obstacle_surface = unsigned(&obs_tm, pv(&d.point_on_obstacle));
    let on_body_surface = unsigned(&body_tm, pv(&d.point_on_body));
    let body_witness = obs_tm.contains_point(&id, pv(&d.point_on_body))
        && on_obstacle_surface < 1e-9
        && (unsigned(&obs_tm, pv(&d.point_on_body)) - depth).abs() < 1e-9;
    let obstacle_witness = body_tm.contains_point(&id, pv(&d.point_on_obstacle))
        && on_body_surface < 1e-9
        && (unsigned(&body_tm, pv(&d.point_on_obstacle)) - depth).abs() < 1e-9;
    assert!(
        body_witness || obstacle_witness,
        "depth {depth}: neither point is a witness at that depth"
    );
    // Lower bound: a translation shorter than the depth cannot separate the solids.
    for k in 0..3 {
        let dir = if k == 0 { d.normal } else { rng.direction() };
        let moved = t + dir * (0.98 * depth);
        assert!(
            brute_overlap(body_mesh, &r, &moved, obstacle).1,
            "translating by {} < depth {depth} separated the solids",
            0.98 * depth
        );
    }
    d.distance
}

#[test]
fn random_poses_agree_with_brute_force() {
    let sphere = icosphere(0.6, [0.0, 0.0, 0.0], 2, |_| 1.0);
    let star = icosphere(0.5, [0.1, -0.2, 0.05], 2, |d| {
        1.0 + 0.35 * (3.0 * d.x).sin() * (2.0 * d.y).cos() + 0.2 * (5.0 * d.z).sin()
    });
    let ring = torus(1.0, 0.3, [0.0, 0.0, 0.0], 24, 12);
    let slab = box_mesh(0.9, 0.4, 0.25, [0.2, 0.1, -0.1]);
    let cases: Vec<(&str, &Mesh, &Mesh)> = vec![
        ("star vs ring", &star, &ring),
        ("slab vs star", &slab, &star),
        ("sphere vs ring", &sphere, &ring),
        ("ring vs slab", &ring, &slab),
    ];
    let mut rng = Rng(7);
    for (name, bm, om) in cases {
        let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
        let scene = scene_of(&[om]);
        let (mut neg, mut pos) = (0, 0);
        for _ in 0..50 {
            let q = rng.quaternion();
            let t = rng.direction() * rng.range(0.0, 2.5);
            let d = check_pose(bm, &body, om, &scene, &q, &t, &mut rng);
            if d < 0.0 {
                neg += 1;
            } else {
                pos += 1;
            }
        }
        eprintln!("{name}: {neg} overlapping, {pos} apart");
        assert!(neg > 5 && pos > 5, "{name}: {neg} overlapping, {pos} apart");
    }
}

#[test]
fn invalid_obstacles_name_their_id() {
    let mut scene = Scene::new();
    let (v, t) = box_mesh(1.0, 1.0, 1.0, [0.0; 3]);
    assert_eq!(scene.add_obstacle(&v, &t).unwrap(), 0);
    let e = scene.add_obstacle(&v, &t[1..]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(e.message.contains("obstacle 1"), "{}", e.message);
    assert_eq!(scene.len(), 1);
}

/// A box corner poking into a large slab: vertex–face contact, where the depth is exactly
/// the penetration depth (the shortest separating translation is along the face normal).
#[test]
fn vertex_face_depth_is_exact() {
    let bm = box_mesh(0.3, 0.2, 0.1, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let slab = box_mesh(10.0, 10.0, 5.0, [0.0, 0.0, -5.0]); // top face z = 0
    let scene = scene_of(&[&slab]);
    let mut rng = Rng(11);
    for _ in 0..40 {
        let q = rng.quaternion();
        let r = rot(&q);
        // Lowest and second-lowest corner heights of the rotated box about its center.
        let mut z: Vec<f64> = bm.0.iter().map(|v| (r * Vector3::from(*v)).z).collect();
        z.sort_by(f64::total_cmp);
        let depth = 0.5 * (z[1] - z[0]).min(0.05);
        let t = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), -z[0] - depth);
        let d = query(&scene, &body, &q, &t);
        assert!(
            (d.distance + depth).abs() < 1e-12,
            "{} vs -{depth}",
            d.distance
        );
        assert!((d.normal - Vector3::z()).norm() < 1e-12);
        assert!(d.point_on_obstacle.z.abs() < 1e-12);
        // Lifted by exactly that depth plus 1e-6 it is apart by 1e-6.
        let up = t + Vector3::z() * (depth + 1e-6);
        assert!((query(&scene, &body, &q, &up).distance - 1e-6).abs() < 1e-12);
    }
}

/// A body wholly inside an obstacle and an obstacle wholly inside the body: no surfaces meet,
/// and the value is negative (minus the deepest vertex or volume centroid).
#[test]
fn nested_solids_are_negative() {
    let star = icosphere(0.3, [0.0; 3], 1, |d| 1.0 + 0.3 * (3.0 * d.x).sin());
    let star_body = Body::from_mesh(&star.0, &star.1).unwrap();
    let big = icosphere(2.0, [0.5, 0.0, 0.0], 2, |_| 1.0);
    let around = scene_of(&[&big]);
    let pebble = icosphere(0.05, [0.02, 0.01, 0.0], 1, |_| 1.0);
    let inside = scene_of(&[&pebble]);
    let mut rng = Rng(3);
    for _ in 0..20 {
        let q = rng.quaternion();
        let t = rng.direction() * rng.range(0.0, 1.0);
        let d = query(&around, &star_body, &q, &t);
        // Independent: every body vertex lies inside the obstacle; the engine's depth is at
        // least the deepest vertex's (a witness) and at most the obstacle's inradius.
        let r = rot(&q);
        let tm = oriented(&big, &Matrix3::identity(), &Vector3::zeros());
        let id = PPose::identity();
        let mut deepest_vertex = f64::NEG_INFINITY;
        for v in &star.0 {
            let w = pv(&(r * Vector3::from(*v) + t));
            assert!(tm.contains_point(&id, w));
            deepest_vertex = deepest_vertex.max(unsigned(&tm, w));
        }
        assert!(d.distance < 0.0);
        assert!(
            -d.distance >= deepest_vertex - 1e-12,
            "{} vs {deepest_vertex}",
            d.distance
        );
        assert!(-d.distance <= 2.0);
        // The pebble inside the body (the body's pose keeps it inside: |t| small).
        let t_small = rng.direction() * 0.02;
        let d = query(&inside, &star_body, &q, &t_small);
        assert!(d.distance < 0.0, "obstacle inside the body: {}", d.distance);
    }
}

/// A hollow obstacle (outer sphere outward, inner sphere inward: a cavity) and a
/// two-component obstacle, against the brute force.
#[test]
fn cavities_and_components() {
    let outer = icosphere(2.0, [0.0; 3], 2, |_| 1.0);
    let inner = reversed(&icosphere(1.6, [0.0; 3], 2, |_| 1.0));
    let shell = merge(&[outer, inner]);
    let pair = merge(&[
        box_mesh(0.3, 0.3, 0.3, [1.0, 0.0, 0.0]),
        box_mesh(0.2, 0.4, 0.3, [-1.0, 0.3, 0.0]),
    ]);
    let bm = box_mesh(0.3, 0.2, 0.15, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let mut rng = Rng(5);
    for (obstacle, centers) in [(&shell, [0.0, 0.0]), (&pair, [-1.0, 1.0])] {
        let scene = scene_of(&[obstacle]);
        let (mut neg, mut pos) = (0, 0);
        for i in 0..40 {
            let q = rng.quaternion();
            let reach = if centers[0] == 0.0 { 2.2 } else { 0.9 };
            let t =
                Vector3::new(centers[i % 2], 0.0, 0.0) + rng.direction() * rng.range(0.0, reach);
            if check_pose(&bm, &body, obstacle, &scene, &q, &t, &mut rng) < 0.0 {
                neg += 1;
            } else {
                pos += 1;
            }
        }
        assert!(neg > 3 && pos > 3, "{neg} overlapping, {pos} apart");
    }
    // In the middle of the cavity the body is apart from the shell: 1.6 minus its reach.
    let scene = scene_of(&[&shell]);
    let d = query(&scene, &body, &[1.0, 0.0, 0.0, 0.0], &Vector3::zeros());
    let reach = (0.3f64 * 0.3 + 0.2 * 0.2 + 0.15 * 0.15).sqrt();
    assert!(d.distance > 1.6 - reach - 0.05 && d.distance < 1.6 - reach + 1e-9);
}

/// An inward-oriented obstacle is the same solid as the outward one.
#[test]
fn orientation_does_not_change_the_solid() {
    let ring = torus(1.0, 0.3, [0.0; 3], 24, 12);
    let out = scene_of(&[&ring]);
    let inw = scene_of(&[&reversed(&ring)]);
    let bm = icosphere(0.4, [0.0; 3], 1, |d| 1.0 + 0.2 * d.y);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let body_inward = Body::from_mesh(&bm.0, &reversed(&bm).1).unwrap();
    let mut rng = Rng(9);
    for _ in 0..50 {
        let q = rng.quaternion();
        let t = rng.direction() * rng.range(0.0, 2.0);
        let a = query(&out, &body, &q, &t).distance;
        assert_eq!(a, query(&inw, &body, &q, &t).distance);
        assert_eq!(a, query(&out, &body_inward, &q, &t).distance);
    }
}

/// Culling and early stopping: the scene minimum equals the minimum of the per-obstacle
/// queries; with a cut-off the result is exact below it and a bound at least the cut-off
/// otherwise.
#[test]
fn culling_and_cutoffs_agree() {
    let mut rng = Rng(21);
    let mut obstacles = Vec::new();
    for i in 0..12 {
        let c = rng.direction() * rng.range(1.0, 6.0);
        obstacles.push(if i % 2 == 0 {
            icosphere(rng.range(0.2, 0.6), c.into(), 1, |_| 1.0)
        } else {
            box_mesh(0.3, 0.5, 0.2, c.into())
        });
    }
    let all: Vec<&Mesh> = obstacles.iter().collect();
    let scene = scene_of(&all);
    let singles: Vec<Scene> = obstacles.iter().map(|o| scene_of(&[o])).collect();
    let bm = torus(0.5, 0.15, [0.0; 3], 16, 8);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    for _ in 0..60 {
        let q = rng.quaternion();
        let t = rng.direction() * rng.range(0.0, 7.0);
        let d = query(&scene, &body, &q, &t);
        let (mut best, mut id) = (f64::INFINITY, 0);
        for (i, s) in singles.iter().enumerate() {
            let di = query(s, &body, &q, &t).distance;
            if di < best {
                best = di;
                id = i as u32;
            }
        }
        assert_eq!(d.distance, best);
        assert_eq!(d.obstacle, Some(id));
        for cut in [0.0, 0.1, 0.5, 2.0] {
            let c = scene.body_distance(&body, &rot(&q), &t, cut);
            if c.exact {
                assert_eq!(c.distance, best, "cut-off {cut}");
            } else {
                assert!(best >= cut && c.distance >= cut && c.distance <= best);
                assert_eq!(c.obstacle, None);
            }
            if best < cut {
                assert!(c.exact && c.distance == best);
            }
        }
    }
}

/// `body_distance_within`: the pair found is real (never below the exact distance), the
/// exact distance is at most `tol` below it, results within `tol` of contact and overlaps
/// are exact, and a cut-off result still bounds the distance from below up to `tol` — on
/// fine subdivided boxes with nearly parallel faces, where the pruning matters.
#[test]
fn distance_within_a_tolerance_brackets_the_exact_one() {
    let mut rng = Rng(5);
    let fine_body = varmotion::shapes::box_mesh([0.35, 0.15, 0.1], [0.0; 3], 16);
    let body = Body::from_mesh(&fine_body.0, &fine_body.1).unwrap();
    let pillar = varmotion::shapes::box_mesh([0.2, 0.2, 1.0], [0.0; 3], 6);
    let scene = scene_of(&[&pillar]);
    for k in 0..300 {
        // Mostly face to face, slightly tilted, at distances around the tolerances.
        let tilt = rng.range(0.0, 0.05);
        let axis = rng.direction();
        let q0 = nalgebra::UnitQuaternion::from_scaled_axis(axis * tilt);
        let q = [q0.w, q0.i, q0.j, q0.k];
        let gap = [0.0, 1e-4, 0.003, 0.02, 0.1][k % 5] * rng.range(0.5, 1.5) - 2e-4;
        let t = Vector3::new(0.2 + 0.1 + gap, rng.range(-0.3, 0.3), rng.range(-0.9, 0.9));
        let r = rot(&q);
        let exact = scene.body_distance(&body, &r, &t, f64::INFINITY);
        for tol in [1e-6, 1e-3, 1e-2] {
            let w = scene.body_distance_within(&body, &r, &t, f64::INFINITY, tol);
            assert!(w.exact);
            assert!(
                w.distance >= exact.distance - 1e-12 && w.distance - tol <= exact.distance,
                "tol {tol}: within {} exact {}",
                w.distance,
                exact.distance
            );
            if exact.distance <= 0.0 {
                assert_eq!(w.distance, exact.distance, "overlap must be exact");
            }
            let cut = 0.05;
            let c = scene.body_distance_within(&body, &r, &t, cut, tol);
            assert!(c.distance - tol <= exact.distance.max(-1e300));
            if !c.exact {
                assert!(
                    exact.distance >= cut - tol,
                    "{} < {cut} - {tol}",
                    exact.distance
                );
            }
        }
    }
}

/// A body made of points: the smallest signed distance of a point (negative inside).
#[test]
fn point_bodies_agree_with_brute_force() {
    let ring = torus(1.0, 0.3, [0.0; 3], 24, 12);
    let scene = scene_of(&[&ring]);
    let tm = oriented(&ring, &Matrix3::identity(), &Vector3::zeros());
    let id = PPose::identity();
    let mut rng = Rng(13);
    let points: Vec<[f64; 3]> = (0..40)
        .map(|_| (rng.direction() * rng.range(0.05, 0.4)).into())
        .collect();
    let body = Body::from_points(&points, None).unwrap();
    let (mut neg, mut pos) = (0, 0);
    for _ in 0..60 {
        let q = rng.quaternion();
        let t = rng.direction() * rng.range(0.0, 1.8);
        let r = rot(&q);
        let brute = points
            .iter()
            .map(|p| {
                let w = pv(&(r * Vector3::from(*p) + t));
                let d = unsigned(&tm, w);
                if tm.contains_point(&id, w) { -d } else { d }
            })
            .fold(f64::INFINITY, f64::min);
        let d = query(&scene, &body, &q, &t).distance;
        assert!((d - brute).abs() < 1e-9, "{d} vs {brute}");
        if d < 0.0 {
            neg += 1;
        } else {
            pos += 1;
        }
    }
    assert!(neg > 5 && pos > 5);
}

/// Point distances with gradients against parry's point projection.
#[test]
fn point_distance_agrees_with_brute_force() {
    let star = icosphere(0.8, [0.0; 3], 2, |d| 1.0 + 0.3 * (3.0 * d.x).sin() * d.y);
    let boxy = box_mesh(0.4, 0.4, 0.4, [2.0, 0.0, 0.0]);
    let scene = scene_of(&[&star, &boxy]);
    let tms: Vec<TriMesh> = [&star, &boxy]
        .iter()
        .map(|m| oriented(m, &Matrix3::identity(), &Vector3::zeros()))
        .collect();
    let id = PPose::identity();
    let mut rng = Rng(17);
    for _ in 0..300 {
        let p = Vector3::new(
            rng.range(-1.5, 3.0),
            rng.range(-1.5, 1.5),
            rng.range(-1.5, 1.5),
        );
        let brute = tms
            .iter()
            .map(|tm| {
                let d = unsigned(tm, pv(&p));
                if tm.contains_point(&id, pv(&p)) {
                    -d
                } else {
                    d
                }
            })
            .fold(f64::INFINITY, f64::min);
        let d = scene.point_distance(&p, f64::INFINITY);
        assert!(d.exact);
        assert!(
            (d.distance - brute).abs() < 1e-9,
            "{} vs {brute}",
            d.distance
        );
        assert!(((p - d.closest).norm() - d.distance.abs()).abs() < 1e-9);
        assert!((d.gradient.norm() - 1.0).abs() < 1e-12);
        // The gradient predicts the change along itself (first order).
        let h = 1e-6;
        let moved = scene.point_distance(&(p + d.gradient * h), f64::INFINITY);
        assert!((moved.distance - d.distance - h).abs() < 1e-8);
        let bounded = scene.point_distance(&p, 0.3);
        if brute < 0.3 {
            assert!(bounded.exact && bounded.distance == d.distance);
        } else {
            assert!(bounded.distance >= 0.3 && bounded.distance <= brute + 1e-12);
        }
    }
}

fn solve_in(
    body: &Body,
    scene: &Scene,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
    method: Method,
    clearance: f64,
) -> varmotion::Result<(Motion, SceneReport)> {
    let opts = SolveOptions {
        method,
        ..Default::default()
    };
    let scene_opts = SceneOptions {
        method: SceneMethod::Unconstrained,
        clearance,
        ..Default::default()
    };
    solve_in_scene(body, scene, q, t, None, &opts, &scene_opts, &mut |_| true)
}

/// Key validation: keys overlapping an obstacle, within the clearance, inside an obstacle
/// enclosing everything; the messages name the key, the obstacle and the distance.
#[test]
fn key_collisions_and_clearance() {
    let bm = box_mesh(0.3, 0.3, 0.3, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let q = vec![[1.0, 0.0, 0.0, 0.0]; 3];
    let t = vec![[-4.0, 0.0, 0.0], [0.0, -3.0, 0.0], [4.0, 0.0, 0.0]];
    // Key 1 overlaps obstacle 1 (obstacle 0 is far).
    let far = box_mesh(1.0, 1.0, 1.0, [0.0, 0.0, 40.0]);
    let on_key1 = box_mesh(0.5, 0.5, 0.5, [0.0, -2.5, 0.0]);
    let scene = scene_of(&[&far, &on_key1]);
    let e = solve_in(&body, &scene, &q, &t, Method::Vmd, 0.0).unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(
        e.message.contains("key 1 penetrates obstacle 1"),
        "{}",
        e.message
    );
    // The centroids of the body's top face lie 0.3 deep: the shortest separating translation.
    assert!(e.message.contains("signed distance -0.3"), "{}", e.message);
    // Within the clearance: a box 0.5 below key 1.
    let below = box_mesh(0.5, 0.5, 0.5, [0.0, -4.3, 0.0]);
    let scene = scene_of(&[&below]);
    let keys = varmotion::motion::discretize::validate_keys(&body, &q, &t).unwrap();
    assert!(check_keys(&scene, &body, &keys, 0.4).is_ok());
    let e = check_keys(&scene, &body, &keys, 0.6).unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(e.message.contains("key 1 is 0.49999") || e.message.contains("key 1 is 0.5"));
    assert!(
        e.message.contains("closer than the clearance 0.6"),
        "{}",
        e.message
    );
    // A key exactly touching (dyadic coordinates, no rounding): fine with clearance 0, not
    // with a positive one.
    let cube = box_mesh(0.25, 0.25, 0.25, [0.0; 3]);
    let cube_body = Body::from_mesh(&cube.0, &cube.1).unwrap();
    let touching = box_mesh(0.5, 0.5, 0.5, [0.0, -4.0, 0.0]); // top face y = -3.5
    let scene = scene_of(&[&touching]);
    let t_touch = vec![[-4.0, 0.0, 0.0], [0.0, -3.25, 0.0], [4.0, 0.0, 0.0]];
    let keys = varmotion::motion::discretize::validate_keys(&cube_body, &q, &t_touch).unwrap();
    let d = query(&scene, &cube_body, &q[1], &Vector3::from(t_touch[1]));
    assert_eq!(d.distance, 0.0);
    assert_eq!(d.normal, Vector3::y());
    assert!(check_keys(&scene, &cube_body, &keys, 0.0).is_ok());
    let e = check_keys(&scene, &cube_body, &keys, 1e-3).unwrap_err();
    assert!(
        e.message.contains("key 1 touches obstacle 0"),
        "{}",
        e.message
    );
    // An obstacle enclosing the whole scene: key 0 is inside it.
    let world = box_mesh(100.0, 100.0, 100.0, [0.0; 3]);
    let scene = scene_of(&[&world]);
    let e = solve_in(&body, &scene, &q, &t, Method::Cmd, 0.0).unwrap_err();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(
        e.message.contains("key 0 penetrates obstacle 0"),
        "{}",
        e.message
    );
    // Clearance values outside the domain.
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = solve_in(&body, &scene, &q, &t, Method::Cmd, bad).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
    }
}

/// The motion check measures the output poses and the sub-steps of the interpolant; its
/// minimum agrees with an independent evaluation, the certificate bounds it from below, and
/// the unconstrained method refuses a motion through an obstacle.
#[test]
fn motion_clearance_is_checked_between_poses() {
    let bm = box_mesh(0.3, 0.2, 0.1, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let (q, t) = five_keys();
    // A pillar near the path between keys 1 and 2, clear of all keys and of both motions
    // (about 0.5 away from them).
    let pillar = box_mesh(0.1, 0.1, 3.0, [3.0, 1.6, 0.0]);
    let scene = scene_of(&[&pillar]);
    for method in [Method::Cmd, Method::Vmd] {
        match solve_in(&body, &scene, &q, &t, method, 0.0) {
            Ok((motion, report)) => {
                // Certified between the poses, with a bound below every sampled distance.
                let c = report.clearance;
                assert!(report.certified, "{method:?}");
                assert!(report.certified_distance <= c.min_distance);
                assert!(report.certified_distance >= 0.0);
                assert_eq!(
                    c.poses_checked,
                    motion.pose_count() + 9 * (motion.pose_count() - 1)
                );
                // Independent minimum over the same poses.
                let times = motion.times();
                let mut best = f64::INFINITY;
                let mut poses = Vec::new();
                for i in 0..motion.pose_count() {
                    poses.push((motion.quaternions()[i], motion.translations()[i]));
                    if i + 1 < times.len() {
                        for k in 1..10 {
                            let s = times[i] + (times[i + 1] - times[i]) * k as f64 / 10.0;
                            poses.push(motion.sample(s).unwrap());
                        }
                    }
                }
                for (qq, tt) in &poses {
                    best = best.min(query(&scene, &body, qq, &Vector3::from(*tt)).distance);
                }
                // The same at the output poses given in the principal frame.
                for (i, p) in motion.principal_poses().iter().enumerate() {
                    let a = scene
                        .body_distance_principal(&body, p, f64::INFINITY)
                        .distance;
                    let b = query(
                        &scene,
                        &body,
                        &motion.quaternions()[i],
                        &Vector3::from(motion.translations()[i]),
                    )
                    .distance;
                    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
                }
                assert_eq!(c.min_distance, best);
                assert!(c.min_distance >= 0.0);
            }
            Err(e) => panic!("{method:?}: the motion passes the pillar: {}", e.message),
        }
    }
    // Cyclic: the closing interval (last pose back to the first) is checked too.
    let far = box_mesh(0.5, 0.5, 0.5, [3.0, 30.0, 0.0]);
    let scene_far = scene_of(&[&far]);
    let opts = SolveOptions {
        method: Method::Cmd,
        cyclic: true,
        ..Default::default()
    };
    let (m, r) = solve_in_scene(
        &body,
        &scene_far,
        &q,
        &t,
        None,
        &opts,
        &Default::default(),
        &mut |_| true,
    )
    .unwrap();
    assert_eq!(r.clearance.poses_checked, m.pose_count() * 10);
    assert!(r.clearance.min_distance > 20.0);
    // A wall across the whole path: the unconstrained method refuses, with the minimum
    // distance found.
    let wall = box_mesh(0.1, 20.0, 20.0, [3.0, 0.0, 0.0]);
    let scene = scene_of(&[&wall]);
    let e = solve_in(&body, &scene, &q, &t, Method::Vmd, 0.0).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible);
    assert!(e.message.contains("obstacle 0"), "{}", e.message);
    assert!(e.message.contains("signed distance -"), "{}", e.message);
    // Without obstacles nothing is measured and the motion equals the plain solve.
    let (m, r) = solve_in(&body, &Scene::new(), &q, &t, Method::Vmd, 0.5).unwrap();
    assert!(r.certified && r.clearance.min_distance == f64::INFINITY);
    let plain = solve(&body, &q, &t, None, &SolveOptions::default(), &mut |_| true).unwrap();
    assert_eq!(m.quaternions(), plain.quaternions());
    assert_eq!(m.translations(), plain.translations());
}
