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
use varmotion::obstacles::{BodyDistance, Scene};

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

fn oriented(tris: &[[Vector3<f64>; 3]]) -> TriMesh {
    let mut v = Vec::new();
    let mut f = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        v.extend(t.iter().map(pv));
        let o = 3 * i as u32;
        f.push([o, o + 1, o + 2]);
    }
    // Triangle soup: merge duplicate vertices so that pseudo-normals see the topology.
    TriMesh::with_flags(
        v,
        f,
        TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
    )
    .unwrap()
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

/// Checks one pose against the brute force; returns the engine's signed distance.
fn check_pose(
    body_mesh: &Mesh,
    body: &Body,
    obstacle: &Mesh,
    scene: &Scene,
    q: &[f64; 4],
    t: &Vector3<f64>,
) -> f64 {
    let r = rot(q);
    let d = query(scene, body, q, t);
    assert!(d.exact);
    let a = posed_triangles(body_mesh, &r, t);
    let b = posed_triangles(obstacle, &Matrix3::identity(), &Vector3::zeros());
    let surf = brute_surface_distance(&a, &b);
    let body_tm = oriented(&a);
    let obs_tm = oriented(&b);
    let id = PPose::identity();
    let nested =
        obs_tm.contains_point(&id, pv(&a[0][0])) || body_tm.contains_point(&id, pv(&b[0][0]));
    if surf > 1e-9 && !nested {
        assert!(
            (d.distance - surf).abs() <= 1e-9,
            "apart: engine {} vs brute force {surf}",
            d.distance
        );
        let gap = (d.point_on_body - d.point_on_obstacle).norm();
        assert!((gap - d.distance).abs() <= 1e-9);
        assert!((d.normal.norm() - 1.0).abs() < 1e-12);
    } else if surf <= 0.0 || nested {
        assert!(d.distance <= 0.0, "overlap but engine says {}", d.distance);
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
        for _ in 0..60 {
            let q = rng.quaternion();
            let t = rng.direction() * rng.range(0.0, 2.5);
            let d = check_pose(bm, &body, om, &scene, &q, &t);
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
