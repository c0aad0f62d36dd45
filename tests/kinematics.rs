//! Chapter 2: bodies, the metric, and the projection onto rigid poses (Alg. 1).
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{Matrix3, Rotation3, Vector3};
use varmotion::ErrorKind;
use varmotion::kinematics::{Body, fit_rotation};

#[test]
fn box_mesh_mass_properties_match_closed_form() {
    let (a, b, c) = (0.9, 0.5, 0.2);
    let center = [3.0, -2.0, 7.0];
    let (v, f) = box_mesh(a, b, c, center);
    let body = Body::from_mesh(&v, &f).unwrap();
    let p = body.mass_properties();
    let vol = 8.0 * a * b * c;
    assert!((p.mass - vol).abs() <= 1e-12 * vol);
    assert!((p.barycenter - Vector3::from(center)).norm() <= 1e-12);
    // J = ∫ x xᵀ: m a²/3 along each axis, ascending.
    let expect = [vol * c * c / 3.0, vol * b * b / 3.0, vol * a * a / 3.0];
    for j in 0..3 {
        assert!(
            (p.second_moments[j] - expect[j]).abs() <= 1e-12 * expect[2],
            "λ{j}"
        );
        assert!((p.metric_weights[j] - expect[j] / vol).abs() <= 1e-12);
    }
    let tr: f64 = expect.iter().sum();
    for j in 0..3 {
        assert!((p.principal_inertia[j] - (tr - expect[j])).abs() <= 1e-12 * tr);
    }
    // Principal axes: z, y, x (ascending moments), right-handed.
    let e = p.principal_frame;
    assert!(e.column(0).dot(&Vector3::z()).abs() > 1.0 - 1e-12);
    assert!(e.column(2).dot(&Vector3::x()).abs() > 1.0 - 1e-12);
    assert!((e.determinant() - 1.0).abs() < 1e-12);
    assert!((p.bounding_radius - (a * a + b * b + c * c).sqrt()).abs() <= 1e-12);
}

#[test]
fn inward_mesh_gives_the_same_solid_and_bad_meshes_are_rejected() {
    let (v, f) = box_mesh(1.0, 0.5, 0.25, [0.0; 3]);
    let flipped: Vec<[u32; 3]> = f.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let a = Body::from_mesh(&v, &f).unwrap();
    let b = Body::from_mesh(&v, &flipped).unwrap();
    assert!((a.mass_properties().mass - b.mass_properties().mass).abs() < 1e-12);
    // Open: one triangle dropped.
    let e = Body::from_mesh(&v, &f[1..]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    assert!(e.message.contains("open"), "{}", e.message);
    // Inconsistent: one triangle flipped.
    let mut g = f.clone();
    g[3] = [g[3][0], g[3][2], g[3][1]];
    let e = Body::from_mesh(&v, &g).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidMesh);
    // Index out of range, NaN vertex.
    let mut g = f.clone();
    g[0][1] = 8;
    assert!(
        Body::from_mesh(&v, &g)
            .unwrap_err()
            .message
            .contains("out of range")
    );
    let mut w = v.clone();
    w[2][1] = f64::NAN;
    assert!(
        Body::from_mesh(&w, &f)
            .unwrap_err()
            .message
            .contains("vertex 2")
    );
    // Zero volume: all vertices in a plane.
    let flat: Vec<[f64; 3]> = v.iter().map(|p| [p[0], p[1], 0.0]).collect();
    assert_eq!(
        Body::from_mesh(&flat, &f).unwrap_err().kind,
        ErrorKind::InvalidMesh
    );
}

#[test]
fn point_bodies_validate_their_input() {
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let b = Body::from_points(&pts, Some(&[1.0, 2.0, 3.0, 4.0])).unwrap();
    let s = b.mass_properties().barycenter;
    assert!((s - Vector3::new(0.2, 0.3, 0.4)).norm() < 1e-15);
    assert_eq!(b.mass_properties().mass, 10.0);
    assert!(Body::from_points(&pts[..3], None).is_err());
    let coplanar = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    assert!(
        Body::from_points(&coplanar, None)
            .unwrap_err()
            .message
            .contains("coplanar")
    );
    assert!(Body::from_points(&pts, Some(&[1.0, -1.0, 1.0, 1.0])).is_err());
    assert!(Body::from_points(&pts, Some(&[0.0; 4])).is_err());
}

#[test]
fn thin_bodies_get_a_floored_metric() {
    let (v, f) = box_mesh(1.0, 1e-5, 1e-5, [0.0; 3]);
    let b = Body::from_mesh(&v, &f).unwrap();
    let w = b.weights();
    assert!((w[0] / w[2] - 1e-4).abs() < 1e-12, "{w:?}");
    assert!(b.mass_properties().second_moments[0] < 1e-9 * b.mass_properties().second_moments[2]);
}

/// Reference polar factor of `A W` by SVD (Lemma 5 with Remark 2.3's sign flip).
fn svd_rotation(a: &Matrix3<f64>, w: &[f64; 3]) -> Matrix3<f64> {
    let m = a * Matrix3::from_diagonal(&Vector3::from(*w));
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let mut d = Matrix3::identity();
    if (u * vt).determinant() < 0.0 {
        // Flip the direction of the smallest singular value.
        let k = (0..3)
            .min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))
            .unwrap();
        d[(k, k)] = -1.0;
    }
    u * d * vt
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn projection_matches_the_svd_polar_factor_and_is_orthonormal() {
    let mut seed = 7u64;
    let w = [0.05, 0.3, 1.7];
    let mut checked = 0;
    for _ in 0..2000 {
        let mut a = Matrix3::zeros();
        for x in a.iter_mut() {
            *x = lcg(&mut seed);
        }
        let fit = fit_rotation(&a, &w);
        let r = fit.rotation;
        assert!((r.transpose() * r - Matrix3::identity()).abs().max() <= 1e-12);
        assert!((r.determinant() - 1.0).abs() <= 1e-12);
        if fit.margin < 1e-3 {
            continue; // too close to the medial axis for a meaningful comparison
        }
        let reference = svd_rotation(&a, &w);
        let dev = (r - reference).abs().max();
        assert!(
            dev <= 1e-9 / fit.margin,
            "margin {}: deviation {dev:e}",
            fit.margin
        );
        checked += 1;
    }
    assert!(checked > 1500);
}

#[test]
fn projection_minimises_the_metric_distance() {
    let w = [0.2, 0.5, 1.1];
    let a = Rotation3::from_euler_angles(0.3, -0.4, 1.0).into_inner()
        * Matrix3::new(1.2, 0.1, -0.2, 0.0, 0.8, 0.3, 0.1, -0.1, 1.1);
    let r = fit_rotation(&a, &w).rotation;
    let dist = |q: &Matrix3<f64>| {
        (0..3)
            .map(|j| w[j] * (q.column(j) - a.column(j)).norm_squared())
            .sum::<f64>()
    };
    let d0 = dist(&r);
    for k in 0..200 {
        let axis = Vector3::new(
            (k as f64 * 0.37).sin(),
            (k as f64 * 0.91).cos(),
            (k as f64 * 0.13).sin(),
        );
        let pert = Rotation3::from_scaled_axis(axis * 1e-3).into_inner() * r;
        assert!(dist(&pert) >= d0, "a nearby rotation is closer");
    }
}

#[test]
fn margin_is_one_on_rotations_and_vanishes_on_the_medial_axis() {
    let w = [0.1, 0.4, 0.9];
    let r = Rotation3::from_euler_angles(1.0, 2.0, -0.5).into_inner();
    let fit = fit_rotation(&r, &w);
    assert!((fit.margin - 1.0).abs() < 1e-9, "{}", fit.margin);
    assert!((fit.rotation - r).abs().max() < 1e-12);
    // Midpoint of two rotations 180° apart about a principal axis: rank 1, non-unique.
    let half = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI).into_inner();
    let mid = (Matrix3::identity() + half) * 0.5;
    assert!(fit_rotation(&mid, &w).margin < 1e-9);
    // 170° apart: still unique, but the margin shrinks.
    let near = Rotation3::from_axis_angle(&Vector3::z_axis(), 170f64.to_radians()).into_inner();
    let m = fit_rotation(&((Matrix3::identity() + near) * 0.5), &w).margin;
    assert!(m > 0.0 && m < 0.5, "{m}");
    // A reflection's closest rotation is never a reflection.
    let refl = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert!((fit_rotation(&refl, &w).rotation.determinant() - 1.0).abs() < 1e-12);
}

#[test]
fn quaternion_keys_are_normalised_within_tolerance_only() {
    use varmotion::motion::{SolveOptions, solve};
    let body = l_body();
    let t = [[0.0; 3], [1.0, 0.0, 0.0]];
    let ok = [[1.0 + 5e-7, 0.0, 0.0, 0.0], quat([0.0, 0.0, 1.0], 1.0)];
    assert!(
        solve(&body, &ok, &t, None, &SolveOptions::default(), &mut |_| {
            true
        })
        .is_ok()
    );
    let bad = [[1.1, 0.0, 0.0, 0.0], quat([0.0, 0.0, 1.0], 1.0)];
    let e = solve(&body, &bad, &t, None, &SolveOptions::default(), &mut |_| {
        true
    })
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("key 0"), "{}", e.message);
}

#[test]
fn user_affine_projection_recovers_rigid_poses_in_any_body_frame() {
    let body = l_body();
    let r = Rotation3::from_euler_angles(0.3, 1.1, -0.4).into_inner();
    let t = Vector3::new(1.0, -2.0, 0.5);
    let mut affine = [0.0; 12];
    affine[..3].copy_from_slice(t.as_slice());
    affine[3..].copy_from_slice(r.as_slice());
    let (q, tt, margin) = body.project_user_affine(&affine);
    assert!((margin - 1.0).abs() < 1e-9);
    assert!((rot(&q) - r).abs().max() < 1e-12);
    assert!((Vector3::from(tt) - t).norm() < 1e-12);
    // Scaling about the barycenter keeps the barycenter's image fixed (Lemma 2).
    let s = body.mass_properties().barycenter;
    let a = r * 1.3;
    let c = r * s + t - a * s; // a·s + c = r·s + t
    let mut affine = [0.0; 12];
    affine[..3].copy_from_slice(c.as_slice());
    affine[3..].copy_from_slice(a.as_slice());
    let (q2, t2, _) = body.project_user_affine(&affine);
    assert!((rot(&q2) - r).abs().max() < 1e-12);
    assert!((Vector3::from(t2) - t).norm() < 1e-12);
}
