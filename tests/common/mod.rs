//! Shared fixtures for the integration tests: meshes built in code, key poses, and an
//! independent reference implementation of the pieces the tests compare against.
#![allow(dead_code)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;

/// A closed box mesh `[-a, a] × [-b, b] × [-c, c]` shifted by `center`, outward oriented.
pub fn box_mesh(a: f64, b: f64, c: f64, center: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    for i in 0..8 {
        let x = if i & 1 == 0 { -a } else { a };
        let y = if i & 2 == 0 { -b } else { b };
        let z = if i & 4 == 0 { -c } else { c };
        v.push([x + center[0], y + center[1], z + center[2]]);
    }
    let t = vec![
        [0, 2, 1],
        [1, 2, 3], // z-
        [4, 5, 6],
        [5, 7, 6], // z+
        [0, 1, 4],
        [1, 5, 4], // y-
        [2, 6, 3],
        [3, 6, 7], // y+
        [0, 4, 2],
        [2, 4, 6], // x-
        [1, 3, 5],
        [3, 7, 5], // x+
    ];
    (v, t)
}

/// An L-shaped body (two boxes as weighted points) with three distinct principal moments.
pub fn l_body() -> Body {
    let mut pts = Vec::new();
    for i in 0..6 {
        for j in 0..3 {
            for k in 0..2 {
                pts.push([i as f64 * 0.4, j as f64 * 0.2, k as f64 * 0.3]);
            }
        }
    }
    for i in 0..2 {
        for j in 0..6 {
            pts.push([i as f64 * 0.3, 0.6 + j as f64 * 0.3, 0.15]);
        }
    }
    Body::from_points(&pts, None).unwrap()
}

/// Unit quaternion (w, x, y, z) of a rotation by `angle` about `axis`.
pub fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let q =
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
    [q.w, q.i, q.j, q.k]
}

/// Rotation matrix of a w-first quaternion.
pub fn rot(q: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// Angle between two rotations given as quaternions.
pub fn angle_between(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let d: f64 = (0..4).map(|i| a[i] * b[i]).sum::<f64>().abs().min(1.0);
    2.0 * d.acos()
}

/// Five keys with large rotations; keys 2 and 3 are 170° apart.
pub fn five_keys() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([1.0, 0.2, 0.0], 1.2),
        quat([0.3, 1.0, 0.2], 0.7),
        // 170° from the previous key about a tilted axis.
        {
            let a = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                quat([0.3, 1.0, 0.2], 0.7)[0],
                quat([0.3, 1.0, 0.2], 0.7)[1],
                quat([0.3, 1.0, 0.2], 0.7)[2],
                quat([0.3, 1.0, 0.2], 0.7)[3],
            ));
            let r = UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(Vector3::new(0.2, 0.1, 1.0)),
                170f64.to_radians(),
            );
            let c = r * a;
            [c.w, c.i, c.j, c.k]
        },
        quat([0.0, 1.0, 1.0], 2.0),
    ];
    let t = vec![
        [0.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [4.0, 0.0, 1.0],
        [5.0, 2.0, 1.5],
        [7.0, 1.0, 0.0],
    ];
    (q, t)
}
