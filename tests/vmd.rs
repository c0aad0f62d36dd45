//! Variational motion design checked against the thesis (ch. 5) and geometry.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{Matrix3, Vector3};
use varmotion::curves::{KnotKind, Scheme};
use varmotion::kinematics::Body;
use varmotion::motion::{MedialAxisPolicy, Method, Motion, SolveOptions, solve};
use varmotion::optimize::{EnergyKind, StepRule};

fn run(
    body: &Body,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
) -> Motion {
    solve(body, q, t, times, opts, &mut |_| true).expect("solve")
}

fn vmd(energy: EnergyKind, cyclic: bool) -> SolveOptions {
    let mut o = SolveOptions {
        energy,
        cyclic,
        ..Default::default()
    };
    o.optim.tolerance = 1e-10;
    o.optim.max_iterations = 1000;
    o
}

fn cmd(cyclic: bool) -> SolveOptions {
    let mut o = vmd(EnergyKind::E2, cyclic);
    o.method = Method::Cmd;
    o
}

fn check_keys_and_rotations(m: &Motion, q: &[[f64; 4]], t: &[[f64; 3]]) {
    for (k, &i) in m.key_indices().iter().enumerate() {
        let dt = (Vector3::from(m.translations()[i]) - Vector3::from(t[k])).norm();
        assert!(dt <= 1e-9, "key {k}: translation error {dt:e}");
        let da = angle_between(&m.quaternions()[i], &q[k]);
        assert!(da <= 1e-9, "key {k}: rotation error {da:e} rad");
    }
    let qs = m.quaternions();
    for (i, qi) in qs.iter().enumerate() {
        let n: f64 = qi.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert!((n - 1.0).abs() <= 1e-12, "pose {i}: |q| = {n}");
        let r = rot(qi);
        let e = (r.transpose() * r - Matrix3::identity()).abs().max();
        assert!(e <= 1e-12, "pose {i}: RᵀR − I = {e:e}");
        assert!((r.determinant() - 1.0).abs() <= 1e-12);
        if i > 0 {
            let d: f64 = (0..4).map(|j| qs[i - 1][j] * qi[j]).sum();
            assert!(d >= 0.0, "poses {} and {i} are not sign-continuous", i - 1);
        }
    }
}

#[test]
fn five_keys_with_a_170_degree_pair_vmd_beats_cmd_and_converges() {
    let body = l_body();
    let (q, t) = five_keys();
    // The pair really is 170° apart.
    assert!((angle_between(&q[2], &q[3]).to_degrees() - 170.0).abs() < 1e-9);
    let c = run(&body, &q, &t, None, &cmd(false));
    let v = run(&body, &q, &t, None, &vmd(EnergyKind::E2, false));
    check_keys_and_rotations(&c, &q, &t);
    check_keys_and_rotations(&v, &q, &t);
    let r = v.report();
    assert!(
        r.converged,
        "VMD did not converge: residual {:e}",
        r.residual
    );
    assert!(r.residual <= 1e-10);
    assert!(
        r.energy_final < c.report().energy_final,
        "VMD {} vs CMD {}",
        r.energy_final,
        c.report().energy_final
    );
    assert!((r.energy_initial - c.report().energy_final).abs() <= 1e-9 * r.energy_initial);
    assert!(
        r.energy_final >= r.energy_affine,
        "rigid energy below the affine lower bound"
    );
    // The energy never increases over the iterations (up to rounding of its evaluation).
    for w in r.energies.windows(2) {
        assert!(
            w[1] <= w[0] * (1.0 + 1e-14),
            "energy increased: {} -> {}",
            w[0],
            w[1]
        );
    }
    assert_eq!(v.pose_count(), 4 * 50 + 1);
}

#[test]
fn the_170_degree_pair_is_detected_in_cmd_and_spread_by_vmd() {
    // CMD's affine curve passes near the medial axis between the keys 170° apart and would
    // make "a rather sudden movement" (thesis 5.3); it is detected and handled (a rotation key
    // is inserted, or the interval falls back to the geodesic). VMD distributes the turn: the
    // ratio of the largest to the mean angular step between consecutive poses in that key
    // interval is at most 3, and below the raw CMD's.
    let body = l_body();
    let (q, t) = five_keys();
    let ratio = |m: &Motion| {
        let k = m.key_indices();
        let qs = m.quaternions();
        let steps: Vec<f64> = (k[2]..k[3])
            .map(|i| angle_between(&qs[i], &qs[i + 1]))
            .collect();
        let max = steps.iter().cloned().fold(0.0, f64::max);
        let mean = steps.iter().sum::<f64>() / steps.len() as f64;
        max / mean
    };
    let detected =
        |m: &Motion| m.report().medial_axis_refinements + m.report().medial_axis_fallbacks;
    let mut raw = cmd(false);
    raw.medial_axis = MedialAxisPolicy::Ignore;
    let r = run(&body, &q, &t, None, &raw);
    let c = run(&body, &q, &t, None, &cmd(false));
    assert!(detected(&c) >= 1);
    let v = run(&body, &q, &t, None, &vmd(EnergyKind::E2, false));
    assert!(detected(&v) >= 1);
    assert!(v.report().converged);
    let (rr, rc, rv) = (ratio(&r), ratio(&c), ratio(&v));
    eprintln!("max/mean angular step: raw CMD {rr:.2}, CMD {rc:.2}, VMD {rv:.2}");
    assert!(rv <= 3.0, "VMD max/mean angular step {rv}");
    assert!(rv < rr, "VMD {rv} not below raw CMD {rr}");
    assert!(rv < rc, "VMD {rv} not below CMD {rc}");
    assert!(v.report().energy_final < c.report().energy_final);
    // Every scheme detects and handles it (none jumps by more than 30° between poses).
    for scheme in all_schemes() {
        let mut o = cmd(false);
        o.scheme = scheme.clone();
        let m = run(&body, &q, &t, None, &o);
        let max = m
            .quaternions()
            .windows(2)
            .map(|w| angle_between(&w[0], &w[1]))
            .fold(0.0, f64::max);
        eprintln!(
            "{scheme:?}: refinements {}, fallbacks {}, largest step {:.1}°",
            m.report().medial_axis_refinements,
            m.report().medial_axis_fallbacks,
            max.to_degrees()
        );
        assert!(
            max.to_degrees() < 30.0,
            "{scheme:?}: step {}°",
            max.to_degrees()
        );
    }
}

/// One instance of every CMD scheme.
fn all_schemes() -> Vec<Scheme> {
    vec![
        Scheme::Cubic,
        Scheme::BSpline {
            degree: 1,
            knots: KnotKind::Uniform,
        },
        Scheme::BSpline {
            degree: 2,
            knots: KnotKind::ChordLength,
        },
        Scheme::BSpline {
            degree: 3,
            knots: KnotKind::Uniform,
        },
        Scheme::BSpline {
            degree: 4,
            knots: KnotKind::ChordLength,
        },
        Scheme::Tension { tension: 2.0 },
        Scheme::Nu {
            nu: vec![0.0, 5.0, 20.0, 1.0, 0.0],
        },
        Scheme::Subdivision { rounds: 5 },
    ]
}

/// Barycenter path of a motion (world coordinates), 3 numbers per pose.
fn barycenters(body: &Body, m: &Motion) -> Vec<f64> {
    let mut out = Vec::new();
    for (q, t) in m.quaternions().iter().zip(m.translations()) {
        out.extend_from_slice(barycenter_world(body, q, t).as_slice());
    }
    out
}

#[test]
fn theorem_6_barycenter_is_the_discrete_e2_minimiser_and_tends_to_the_cubic_spline() {
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2];
    let key_bc: Vec<f64> = q
        .iter()
        .zip(&t)
        .flat_map(|(q, t)| barycenter_world(&body, q, t).as_slice().to_vec())
        .collect();
    let mut errs = Vec::new();
    for per in [25usize, 50, 100] {
        let mut o = vmd(EnergyKind::E2, false);
        o.sample_count = Some(per * 4 + 1);
        let m = run(&body, &q, &t, Some(&times), &o);
        let bc = barycenters(&body, &m);
        // Independent dense discrete minimiser with the key barycenters fixed.
        let n = m.pose_count();
        let mut fixed = vec![false; n];
        for &k in m.key_indices() {
            fixed[k] = true;
        }
        let d = dense_energy_matrix(m.times(), false, false);
        let reference = dense_minimizer(&d, &fixed, &bc, 3);
        let scale = bc.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let dev = bc
            .iter()
            .zip(&reference)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            dev <= 1e-9 * scale,
            "{per}/interval: barycenter vs dense minimiser {dev:e}"
        );
        // Distance to the natural cubic spline through the key barycenters.
        let mut e = 0.0f64;
        for (i, &ti) in m.times().iter().enumerate() {
            let s = reference_spline(&times, &key_bc, 3, false, ti);
            for k in 0..3 {
                e = e.max((bc[i * 3 + k] - s[k]).abs());
            }
        }
        errs.push(e / scale);
    }
    assert!(
        errs[1] <= 1e-3,
        "relative deviation from the spline at 50/interval: {:e}",
        errs[1]
    );
    let order1 = (errs[0] / errs[1]).log2();
    let order2 = (errs[1] / errs[2]).log2();
    assert!(
        order1 > 1.7 && order2 > 1.7,
        "convergence orders {order1}, {order2} ({errs:?})"
    );
}

#[test]
fn theorem_6_cyclic_barycenter_tends_to_the_periodic_spline() {
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2, 5.5];
    let key_bc: Vec<f64> = q
        .iter()
        .zip(&t)
        .flat_map(|(q, t)| barycenter_world(&body, q, t).as_slice().to_vec())
        .collect();
    let mut errs = Vec::new();
    for per in [25usize, 50] {
        let mut o = vmd(EnergyKind::E2, true);
        o.sample_count = Some(per * 5);
        let m = run(&body, &q, &t, Some(&times), &o);
        check_keys_and_rotations(&m, &q, &t);
        assert!(m.report().converged);
        let bc = barycenters(&body, &m);
        let mut u = m.times().to_vec();
        u.push(times[5]);
        let mut fixed = vec![false; m.pose_count()];
        for &k in m.key_indices() {
            fixed[k] = true;
        }
        let reference = dense_minimizer(&dense_energy_matrix(&u, true, false), &fixed, &bc, 3);
        let scale = bc.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let dev = bc
            .iter()
            .zip(&reference)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            dev <= 1e-9 * scale,
            "cyclic barycenter vs dense minimiser {dev:e}"
        );
        let mut e = 0.0f64;
        for (i, &ti) in m.times().iter().enumerate() {
            let s = reference_spline(&times, &key_bc, 3, true, ti);
            for k in 0..3 {
                e = e.max((bc[i * 3 + k] - s[k]).abs());
            }
        }
        errs.push(e / scale);
    }
    assert!(errs[1] <= 1e-3, "{errs:?}");
    assert!((errs[0] / errs[1]).log2() > 1.7, "{errs:?}");
}

#[test]
fn theorem_7_e1_gives_a_straight_barycenter_at_constant_speed() {
    let body = l_body();
    let q = [quat([0.0, 0.0, 1.0], 0.3), quat([1.0, 1.0, 0.0], 2.5)];
    let t = [[0.0, 0.0, 0.0], [3.0, -1.0, 2.0]];
    let m = run(&body, &q, &t, None, &vmd(EnergyKind::E1, false));
    check_keys_and_rotations(&m, &q, &t);
    assert!(m.report().converged);
    let bc = barycenters(&body, &m);
    let n = m.pose_count();
    let a = Vector3::new(bc[0], bc[1], bc[2]);
    let b = Vector3::new(bc[3 * n - 3], bc[3 * n - 2], bc[3 * n - 1]);
    let len = (b - a).norm();
    let (t0, t1) = (m.times()[0], m.times()[n - 1]);
    for (i, &ti) in m.times().iter().enumerate() {
        let p = Vector3::new(bc[3 * i], bc[3 * i + 1], bc[3 * i + 2]);
        let expect = a + (b - a) * ((ti - t0) / (t1 - t0));
        assert!(
            (p - expect).norm() <= 1e-9 * len,
            "pose {i}: off the line at constant speed by {:e}",
            (p - expect).norm()
        );
    }
    // The rotation part is a geodesic in the metric: constant speed ‖Ȧ‖ (Thm. 7).
    let w = body.weights();
    let poses = m.principal_poses();
    let speeds: Vec<f64> = poses
        .windows(2)
        .map(|p| {
            let d = p[1].rotation - p[0].rotation;
            (0..3)
                .map(|j| w[j] * d.column(j).norm_squared())
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    let spread = speeds.iter().fold(0.0f64, |a, &s| a.max((s - mean).abs()));
    assert!(
        spread <= 1e-6 * mean,
        "rotation speed varies by {:e} of {mean:e}",
        spread
    );
}

/// Euler–Lagrange residual `T_iᵀ G (D X)_i` of a principal-frame polygon at each free node,
/// assembled independently from the dense energy matrix.
fn euler_lagrange(body: &Body, m: &Motion, d: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let w = body.weights();
    let poses = m.principal_poses();
    let n = poses.len();
    let keys: Vec<usize> = m.key_indices().to_vec();
    let mut out = Vec::new();
    for i in 0..n {
        if keys.contains(&i) {
            continue;
        }
        let mut f = Vector3::zeros(); // force: Σ_j D_ij a0_j
        let mut cols = [Vector3::zeros(); 3];
        for j in 0..n {
            let dij = d[(i, j)];
            if dij == 0.0 {
                continue;
            }
            f += dij * poses[j].translation;
            for k in 0..3 {
                cols[k] += dij * poses[j].rotation.column(k).into_owned();
            }
        }
        // Moment about the origin of the force system (eq. 2.12): a0 × f + Σ w_k a_k × g_k.
        let mut mom = poses[i].translation.cross(&f);
        for k in 0..3 {
            mom += w[k] * poses[i].rotation.column(k).cross(&cols[k]);
        }
        out.extend_from_slice(f.as_slice());
        out.extend_from_slice(mom.as_slice());
    }
    out
}

#[test]
fn theorem_6_balanced_force_system_at_free_nodes() {
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2];
    let v = run(&body, &q, &t, Some(&times), &vmd(EnergyKind::E2, false));
    let c = run(&body, &q, &t, Some(&times), &cmd(false));
    assert!(v.report().converged);
    let d = dense_energy_matrix(v.times(), false, false);
    let rv = euler_lagrange(&body, &v, &d);
    let rc = euler_lagrange(&body, &c, &d);
    let max = |r: &[f64]| r.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    assert!(
        max(&rv) <= 1e-6 * max(&rc),
        "residual {:e} vs CMD's {:e}",
        max(&rv),
        max(&rc)
    );
}

/// Applies the rigid map (R, p) on the left to user poses.
fn transform_keys(
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
) -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let rq = nalgebra::UnitQuaternion::from_matrix(r);
    let qs = q
        .iter()
        .map(|qi| {
            let u = rq
                * nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    qi[0], qi[1], qi[2], qi[3],
                ));
            [u.w, u.i, u.j, u.k]
        })
        .collect();
    let ts = t
        .iter()
        .map(|ti| (r * Vector3::from(*ti) + p).into())
        .collect();
    (qs, ts)
}

/// World positions of body points (given in the body frame) along a motion.
fn point_paths(m: &Motion, pts: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    for (q, t) in m.quaternions().iter().zip(m.translations()) {
        for p in pts {
            out.push(rot(q) * p + Vector3::from(*t));
        }
    }
    out
}

#[test]
fn frame_invariance_of_body_and_world() {
    let (v, f) = box_mesh(0.8, 0.3, 0.15, [0.1, 0.2, -0.1]);
    // A non-symmetric body: the box plus a second box, as one closed mesh each is simpler
    // with points; use the box mesh (three distinct moments) offset from its origin.
    let body = Body::from_mesh(&v, &f).unwrap();
    let (q, t) = five_keys();
    let o = vmd(EnergyKind::E2, false);
    let base = run(&body, &q, &t, None, &o);
    let pts: Vec<Vector3<f64>> = vec![
        Vector3::new(0.9, 0.5, 0.2),
        Vector3::new(-0.7, 0.1, 0.3),
        Vector3::new(0.0, -0.4, -0.5),
    ];
    let reference = point_paths(&base, &pts);

    // Another body frame: x' = F x + g. Keys become (R Fᵀ, t − R Fᵀ g).
    let fr = nalgebra::Rotation3::from_euler_angles(0.4, -1.1, 2.0).into_inner();
    let g = Vector3::new(1.5, -0.3, 0.7);
    let v2: Vec<[f64; 3]> = v
        .iter()
        .map(|x| (fr * Vector3::from(*x) + g).into())
        .collect();
    let body2 = Body::from_mesh(&v2, &f).unwrap();
    let mut q2 = Vec::new();
    let mut t2 = Vec::new();
    for (qi, ti) in q.iter().zip(&t) {
        let r = rot(qi) * fr.transpose();
        let u = nalgebra::UnitQuaternion::from_matrix(&r);
        q2.push([u.w, u.i, u.j, u.k]);
        t2.push((Vector3::from(*ti) - r * g).into());
    }
    let m2 = run(&body2, &q2, &t2, None, &o);
    let pts2: Vec<Vector3<f64>> = pts.iter().map(|p| fr * p + g).collect();
    let other = point_paths(&m2, &pts2);
    let scale = 10.0;
    let dev = reference
        .iter()
        .zip(&other)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).norm()));
    assert!(
        dev <= 1e-9 * scale,
        "body-frame change moved the world motion by {dev:e}"
    );

    // A rigid change of world coordinates moves the whole result rigidly.
    let wr = nalgebra::Rotation3::from_euler_angles(-0.7, 0.3, 1.2).into_inner();
    let wp = Vector3::new(-2.0, 5.0, 0.5);
    let (q3, t3) = transform_keys(&wr, &wp, &q, &t);
    let m3 = run(&body, &q3, &t3, None, &o);
    let moved: Vec<Vector3<f64>> = reference.iter().map(|x| wr * x + wp).collect();
    let dev = moved
        .iter()
        .zip(point_paths(&m3, &pts))
        .fold(0.0f64, |a, (x, y)| a.max((x - y).norm()));
    assert!(dev <= 1e-9 * scale, "world change: deviation {dev:e}");
}

#[test]
fn different_inertia_gives_different_rotations() {
    // Fig. 3.6: same keys, bodies with the same barycenter and axes but different moments.
    let (va, fa) = box_mesh(1.0, 0.5, 0.2, [0.0; 3]);
    let (vb, fb) = box_mesh(0.3, 1.0, 0.6, [0.0; 3]);
    let a = Body::from_mesh(&va, &fa).unwrap();
    let b = Body::from_mesh(&vb, &fb).unwrap();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.0, 3.0, 4.0];
    for o in [cmd(false), vmd(EnergyKind::E2, false)] {
        let ma = run(&a, &q, &t, Some(&times), &o);
        let mb = run(&b, &q, &t, Some(&times), &o);
        let max = ma
            .quaternions()
            .iter()
            .zip(mb.quaternions())
            .map(|(x, y)| angle_between(x, y))
            .fold(0.0, f64::max);
        assert!(
            max > 1e-2,
            "rotations coincide ({max}) for bodies of different inertia"
        );
    }
    // CMD with a linear scheme moves the barycenter of every body on the same cubic spline
    // through the key barycenters (Lemma 8), whatever the inertia.
    let key_bc: Vec<f64> = t.iter().flat_map(|p| p.to_vec()).collect();
    for body in [&a, &b] {
        let m = run(body, &q, &t, Some(&times), &cmd(false));
        for (i, &ti) in m.times().iter().enumerate() {
            let s = reference_spline(&times, &key_bc, 3, false, ti);
            let dev = (Vector3::from(m.translations()[i]) - Vector3::from_column_slice(&s)).norm();
            assert!(
                dev <= 1e-9,
                "pose {i}: CMD barycenter off the spline by {dev:e}"
            );
        }
    }
}

#[test]
fn each_energy_is_minimal_among_the_solutions_for_the_others() {
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2];
    let kinds = [
        EnergyKind::E1,
        EnergyKind::E2,
        EnergyKind::Tension(2.0),
        EnergyKind::E3,
    ];
    let motions: Vec<Motion> = kinds
        .iter()
        .map(|&k| run(&body, &q, &t, Some(&times), &vmd(k, false)))
        .collect();
    let w = body.weights();
    for (ki, &kind) in kinds.iter().enumerate() {
        // Independent evaluation of the energy of each motion on its own nodes.
        let u = motions[0].times();
        let (a, b) = match kind {
            EnergyKind::E1 => (0.0, 1.0),
            EnergyKind::E2 => (1.0, 0.0),
            EnergyKind::Tension(wt) => (1.0, wt),
            EnergyKind::E3 => (0.0, 0.0),
            EnergyKind::Smoothing(_) => unreachable!("not in this test"),
        };
        let g: Vec<f64> = (0..12)
            .map(|c| if c < 3 { 1.0 } else { w[(c - 3) / 3] })
            .collect();
        let energy = |m: &Motion| {
            let x: Vec<f64> = m
                .principal_poses()
                .iter()
                .flat_map(|p| p.to_vec12())
                .collect();
            stencil_energy(m.times(), false, a, b, &x, &g)
        };
        // E3's node matrix has entries ~h⁻⁵: evaluate it as its sum of squared third
        // differences, which does not cancel.
        let e3 = |m: &Motion| {
            let p = m.principal_poses();
            let mut e = 0.0;
            for (wj, ids, c) in e3_stencils(u, false) {
                let mut t = Vector3::zeros();
                let mut r = Matrix3::zeros();
                for k in 0..4 {
                    t += p[ids[k]].translation * c[k];
                    r += p[ids[k]].rotation * c[k];
                }
                let mut s = t.norm_squared();
                for k in 0..3 {
                    s += w[k] * r.column(k).norm_squared();
                }
                e += wj * s;
            }
            e
        };
        let energy = |m: &Motion| {
            if kind == EnergyKind::E3 {
                e3(m)
            } else {
                energy(m)
            }
        };
        let own = energy(&motions[ki]);
        assert!(
            (own - motions[ki].report().energy_final).abs() <= 1e-9 * own,
            "{kind:?}: {own} vs reported {}",
            motions[ki].report().energy_final
        );
        for (kj, m) in motions.iter().enumerate() {
            if kj != ki {
                assert!(
                    own < energy(m),
                    "{kind:?}: own {own} not below {}",
                    energy(m)
                );
            }
        }
    }
}

#[test]
fn footpoint_cone_and_armijo_reach_the_same_motion() {
    let body = l_body();
    let (q, t) = five_keys();
    let mut a = vmd(EnergyKind::E2, false);
    a.optim.step_rule = StepRule::Armijo;
    let c = run(&body, &q, &t, None, &vmd(EnergyKind::E2, false));
    let m = run(&body, &q, &t, None, &a);
    assert!(c.report().converged && m.report().converged);
    let dev = c
        .quaternions()
        .iter()
        .zip(m.quaternions())
        .map(|(x, y)| angle_between(x, y))
        .fold(0.0, f64::max);
    assert!(dev <= 1e-6, "the two step rules end {dev:e} rad apart");
}

#[test]
fn sample_hits_the_output_poses_and_wraps_for_cyclic_motions() {
    let body = l_body();
    let (q, t) = five_keys();
    for cyclic in [false, true] {
        let m = run(&body, &q, &t, None, &vmd(EnergyKind::E2, cyclic));
        for (i, &ti) in m.times().iter().enumerate() {
            let (sq, st) = m.sample(ti).unwrap();
            assert!(angle_between(&sq, &m.quaternions()[i]) <= 1e-9);
            assert!((Vector3::from(st) - Vector3::from(m.translations()[i])).norm() <= 1e-9);
        }
        let (t0, t1) = (m.times()[0], *m.times().last().unwrap());
        if cyclic {
            let period = m.period_end().unwrap() - t0;
            let (a, _) = m.sample(t0 + 0.3).unwrap();
            let (b, _) = m.sample(t0 + 0.3 + 2.0 * period).unwrap();
            assert!(angle_between(&a, &b) <= 1e-9);
            // Back at key 0 at the end of the period.
            let (e, et) = m.sample(m.period_end().unwrap()).unwrap();
            assert!(angle_between(&e, &q[0]) <= 1e-9);
            assert!((Vector3::from(et) - Vector3::from(t[0])).norm() <= 1e-9);
        } else {
            assert!(m.sample(t0 - 1e-3).is_err());
            assert!(m.sample(t1 + 1e-3).is_err());
        }
        assert!(m.sample(f64::NAN).is_err());
    }
}

#[test]
fn sampled_motion_is_c2() {
    // Second divided differences of the sampled barycenter and rotation vary continuously
    // across output poses: compare left and right second differences at node times.
    let body = l_body();
    let (q, t) = five_keys();
    let m = run(&body, &q, &t, None, &vmd(EnergyKind::E2, false));
    let h = 1e-4;
    let mut worst = 0.0f64;
    for &ti in &m.times()[5..m.pose_count() - 5] {
        let p = |s: f64| {
            let (qq, tt) = m.sample(s).unwrap();
            let r = rot(&qq);
            let mut v = Vector3::from(tt).as_slice().to_vec();
            v.extend_from_slice(r.as_slice());
            v
        };
        let (a, b, c, d, e) = (
            p(ti - 2.0 * h),
            p(ti - h),
            p(ti),
            p(ti + h),
            p(ti + 2.0 * h),
        );
        for k in 0..12 {
            let left = (a[k] - 2.0 * b[k] + c[k]) / (h * h);
            let right = (c[k] - 2.0 * d[k] + e[k]) / (h * h);
            worst = worst.max((left - right).abs());
        }
    }
    assert!(worst < 1e-2, "jump in the second derivative {worst}");
}

#[test]
fn identical_consecutive_keys_need_times() {
    let body = l_body();
    let q = [quat([1.0, 0.0, 0.0], 0.5); 3];
    let t = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let e = solve(
        &body,
        &q,
        &t,
        None,
        &vmd(EnergyKind::E2, false),
        &mut |_| true,
    )
    .unwrap_err();
    assert!(e.message.contains("keys 0 and 1"), "{}", e.message);
    // With times the body holds still, then moves.
    let m = run(
        &body,
        &q,
        &t,
        Some(&[0.0, 1.0, 2.0]),
        &vmd(EnergyKind::E2, false),
    );
    check_keys_and_rotations(&m, &q, &t);
    assert!(m.report().converged);
}

#[test]
fn thin_rod_and_flat_plate_give_finite_motions() {
    for dims in [(1.0, 1e-4, 1e-4), (1.0, 1.0, 1e-5)] {
        let (v, f) = box_mesh(dims.0, dims.1, dims.2, [0.0; 3]);
        let body = Body::from_mesh(&v, &f).unwrap();
        let w = body.weights();
        assert!(w.iter().all(|&x| x > 0.0 && x.is_finite()));
        let (q, t) = five_keys();
        let m = run(&body, &q, &t, None, &vmd(EnergyKind::E2, false));
        check_keys_and_rotations(&m, &q, &t);
        assert!(m.quaternions().iter().flatten().all(|c| c.is_finite()));
        assert!(m.report().energy_final.is_finite());
    }
}

/// The line search's step memory (used by the full-shape method) only changes the first
/// trial step: on VMD problems it converges to the same minimiser, keys interpolated.
#[test]
fn step_memory_reaches_the_same_minimiser() {
    let body = l_body();
    let (q, t) = five_keys();
    for (energy, cyclic) in [(EnergyKind::E2, false), (EnergyKind::E1, true)] {
        let plain = run(&body, &q, &t, None, &vmd(energy, cyclic));
        let mut o = vmd(energy, cyclic);
        o.optim.step_memory = true;
        let memory = run(&body, &q, &t, None, &o);
        assert!(plain.report().converged && memory.report().converged);
        check_keys_and_rotations(&memory, &q, &t);
        let (a, b) = (plain.report().energy_final, memory.report().energy_final);
        assert!(
            (a - b).abs() <= 1e-8 * a,
            "{energy:?} cyclic {cyclic}: {a} vs {b}"
        );
        for (x, y) in plain.translations().iter().zip(memory.translations()) {
            for c in 0..3 {
                assert!((x[c] - y[c]).abs() < 1e-5, "{energy:?}: {x:?} vs {y:?}");
            }
        }
    }
}
