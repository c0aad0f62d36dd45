//! Smoothing splines (eq. 4.29) in VMD, and motion smoothing (Remark 4.7, Fig. 5.4).
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use varmotion::ErrorKind;
use varmotion::kinematics::Body;
use varmotion::motion::{Motion, SolveOptions, smooth, solve};
use varmotion::optimize::EnergyKind;

fn vmd(energy: EnergyKind) -> SolveOptions {
    let mut o = SolveOptions {
        energy,
        sample_count: Some(161),
        ..Default::default()
    };
    o.optim.tolerance = 1e-10;
    o.optim.max_iterations = 2000;
    o
}

fn barycenters(body: &Body, m: &Motion) -> Vec<Vector3<f64>> {
    m.quaternions()
        .iter()
        .zip(m.translations())
        .map(|(q, t)| barycenter_world(body, q, t))
        .collect()
}

fn max_pose_distance(a: &Motion, b: &Motion) -> (f64, f64) {
    let rot = a
        .quaternions()
        .iter()
        .zip(b.quaternions())
        .map(|(x, y)| angle_between(x, y))
        .fold(0.0, f64::max);
    let tr = a
        .translations()
        .iter()
        .zip(b.translations())
        .map(|(x, y)| (Vector3::from(*x) - Vector3::from(*y)).norm())
        .fold(0.0, f64::max);
    (rot, tr)
}

#[test]
fn smoothing_spline_barycenter_is_the_dense_smoothing_solve() {
    // Thm. 6 with a data term: the barycenter path minimises the discrete
    // ∫‖ẍ‖² + μ Σ‖x(t_i) − p_i‖² over the key barycenters p_i: (D + μ M) X = μ M P.
    let body = l_body();
    let (q, t) = five_keys();
    let times = [0.0, 1.0, 2.2, 3.0, 4.5];
    for cyclic in [false, true] {
        let times: Vec<f64> = if cyclic {
            vec![0.0, 1.0, 2.2, 3.0, 4.5, 5.5]
        } else {
            times.to_vec()
        };
        let mu = 30.0;
        let mut o = vmd(EnergyKind::Smoothing(mu));
        o.cyclic = cyclic;
        o.sample_count = Some(if cyclic { 160 } else { 161 });
        let m = solve(&body, &q, &t, Some(&times), &o, &mut |_| true).unwrap();
        let r = m.report();
        assert!(r.converged, "cyclic {cyclic}: residual {:e}", r.residual);
        assert!(!r.keys_interpolated);
        let mut u = m.times().to_vec();
        if cyclic {
            u.push(m.period_end().unwrap());
        }
        let mut d = dense_energy_matrix(&u, cyclic, false);
        let n = m.pose_count();
        let mut rhs = nalgebra::DMatrix::<f64>::zeros(n, 3);
        for (k, &i) in m.key_indices().iter().enumerate() {
            d[(i, i)] += mu;
            let p = barycenter_world(&body, &q[k], &t[k]);
            for c in 0..3 {
                rhs[(i, c)] = mu * p[c];
            }
        }
        let want = d.lu().solve(&rhs).unwrap();
        let got = barycenters(&body, &m);
        let err = (0..n)
            .map(|i| {
                (0..3)
                    .map(|c| (got[i][c] - want[(i, c)]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(err <= 1e-9, "cyclic {cyclic}: barycenter off by {err:e}");
        // The keys moved: the motion approximates them.
        let moved = m
            .key_indices()
            .iter()
            .enumerate()
            .map(|(k, &i)| angle_between(&m.quaternions()[i], &q[k]))
            .fold(0.0, f64::max);
        assert!(moved > 1e-4, "keys did not move ({moved})");
        // Its energy is below the interpolating E2 motion's, measured in the same energy.
        assert!(r.energy_final >= r.energy_affine * (1.0 - 1e-12));
    }
}

#[test]
fn smoothing_spline_tends_to_the_interpolating_spline_as_mu_grows() {
    let body = l_body();
    let (q, t) = five_keys();
    let e2 = solve(&body, &q, &t, None, &vmd(EnergyKind::E2), &mut |_| true).unwrap();
    let mut last = (f64::INFINITY, f64::INFINITY);
    for mu in [1e1, 1e3, 1e5, 1e7] {
        let m = solve(
            &body,
            &q,
            &t,
            None,
            &vmd(EnergyKind::Smoothing(mu)),
            &mut |_| true,
        )
        .unwrap();
        assert!(
            m.report().converged,
            "μ = {mu}: residual {:e}",
            m.report().residual
        );
        // A stiff data term once stalled the footpoint-cone step on a stale curvature
        // estimate (hundreds of iterations); the progress safeguard keeps it quick.
        assert!(
            m.report().iterations <= 40,
            "μ = {mu}: {} iterations",
            m.report().iterations
        );
        let (rot, tr) = max_pose_distance(&m, &e2);
        eprintln!(
            "μ = {mu:e}: {} iterations, max distance to the E2 spline {rot:.3e} rad, {tr:.3e}",
            m.report().iterations
        );
        assert!(
            rot < last.0 && tr < last.1,
            "μ = {mu}: not closer ({rot}, {tr}) vs {last:?}"
        );
        last = (rot, tr);
    }
    assert!(
        last.0 < 1e-4 && last.1 < 1e-4,
        "μ = 1e7: still {last:?} from the E2 spline"
    );
}

/// A smooth motion with seeded noise: rotation about a wandering axis and a curved path.
fn noisy_motion(n: usize, seed: u64) -> (Vec<[f64; 4]>, Vec<[f64; 3]>, Vec<f64>) {
    let mut s = seed;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut q = Vec::with_capacity(n);
    let mut t = Vec::with_capacity(n);
    let mut times = Vec::with_capacity(n);
    for i in 0..n {
        let u = i as f64 / (n - 1) as f64 * 4.0;
        let base = UnitQuaternion::from_scaled_axis(Vector3::new(
            0.6 * u,
            0.3 * (2.0 * u).sin(),
            0.8 * u.cos(),
        ));
        let noise = UnitQuaternion::from_scaled_axis(Vector3::new(rnd(), rnd(), rnd()) * 0.02);
        let r = noise * base;
        q.push([r.w, r.i, r.j, r.k]);
        t.push([
            2.0 * u + 0.01 * rnd(),
            (1.5 * u).sin() + 0.01 * rnd(),
            0.3 * u * u + 0.01 * rnd(),
        ]);
        times.push(u);
    }
    (q, t, times)
}

#[test]
fn motion_smoothing_lowers_e2_tenfold_and_keeps_fixed_poses_exactly() {
    let body = l_body();
    let n = 401;
    let (q, t, times) = noisy_motion(n, 7);
    let fixed: Vec<bool> = (0..n).map(|i| i % 50 == 0 || i == n - 1).collect();
    for iterations in [3usize, 200] {
        let mut o = SolveOptions {
            energy: EnergyKind::E2,
            ..Default::default()
        };
        o.optim.max_iterations = iterations;
        let m = smooth(&body, &q, &t, Some(&times), &fixed, &o, &mut |_| true).unwrap();
        let r = m.report();
        eprintln!(
            "{iterations} iterations: E2 {:.4e} -> {:.4e} ({:.0}x), converged {}",
            r.energy_initial,
            r.energy_final,
            r.energy_initial / r.energy_final,
            r.converged
        );
        assert!(
            r.energy_final * 10.0 <= r.energy_initial,
            "E2 dropped only {}x",
            r.energy_initial / r.energy_final
        );
        assert_eq!(m.pose_count(), n);
        assert_eq!(m.times(), &times[..]);
        let keys: Vec<usize> = (0..n).filter(|&i| fixed[i]).collect();
        assert_eq!(m.key_indices(), &keys[..]);
        for &i in &keys {
            // Exactly the input: the translation bit for bit, the quaternion up to its
            // normalisation (a unit input comes back to the last bit or its neighbour).
            assert_eq!(m.translations()[i], t[i], "pose {i}");
            let dq = (0..4)
                .map(|c| (m.quaternions()[i][c] - q[i][c]).abs())
                .fold(0.0, f64::max);
            assert!(
                dq <= 2.0 * f64::EPSILON,
                "pose {i}: quaternion moved by {dq:e}"
            );
        }
        // Unit, sign-continuous output.
        for w in m.quaternions().windows(2) {
            assert!((0..4).map(|c| w[0][c] * w[1][c]).sum::<f64>() >= 0.0);
        }
        if iterations == 200 {
            assert!(r.converged);
        }
    }
}

#[test]
fn smoothing_energy_needs_no_fixed_pose_and_stays_near_the_data() {
    let body = l_body();
    let n = 301;
    let (q, t, times) = noisy_motion(n, 11);
    let fixed = vec![false; n];
    let mut o = SolveOptions {
        energy: EnergyKind::Smoothing(1e4),
        ..Default::default()
    };
    o.optim.max_iterations = 500;
    let m = smooth(&body, &q, &t, Some(&times), &fixed, &o, &mut |_| true).unwrap();
    let r = m.report();
    assert!(r.converged);
    assert!(r.energy_final < r.energy_initial);
    // Its E2 part drops well below the noisy input's; it stays within the noise of the data.
    let mut o2 = o.clone();
    o2.energy = EnergyKind::E2;
    o2.optim.max_iterations = 0;
    let mut ends = vec![false; n];
    ends[0] = true;
    ends[n - 1] = true;
    let e2_in = smooth(&body, &q, &t, Some(&times), &ends, &o2, &mut |_| true)
        .unwrap()
        .report()
        .energy_initial;
    let qs: Vec<[f64; 4]> = m.quaternions().to_vec();
    let ts: Vec<[f64; 3]> = m.translations().to_vec();
    let e2_out = smooth(&body, &qs, &ts, Some(&times), &ends, &o2, &mut |_| true)
        .unwrap()
        .report()
        .energy_initial;
    eprintln!("smoothing energy: E2 of the input {e2_in:.4e}, of the result {e2_out:.4e}");
    assert!(e2_out * 10.0 <= e2_in);
    let d = (0..n)
        .map(|i| angle_between(&qs[i], &q[i]))
        .fold(0.0, f64::max);
    assert!(d < 0.1, "moved {d} rad from the data");
}

#[test]
fn cyclic_motion_smoothing() {
    let body = l_body();
    let n = 120;
    let mut q = Vec::new();
    let mut t = Vec::new();
    let mut s = 3u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    };
    for i in 0..n {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.02 * rnd(), 0.02 * rnd(), a));
        q.push([r.w, r.i, r.j, r.k]);
        t.push([3.0 * a.cos() + 0.02 * rnd(), 3.0 * a.sin(), 0.02 * rnd()]);
    }
    let times: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let fixed: Vec<bool> = (0..n).map(|i| i % 40 == 0).collect();
    let o = SolveOptions {
        cyclic: true,
        ..Default::default()
    };
    let m = smooth(&body, &q, &t, Some(&times), &fixed, &o, &mut |_| true).unwrap();
    assert!(m.cyclic());
    assert_eq!(m.period_end(), Some(1.0));
    let r = m.report();
    assert!(r.energy_final * 10.0 <= r.energy_initial);
    for i in (0..n).step_by(40) {
        assert_eq!(m.translations()[i], t[i]);
    }
}

#[test]
fn motion_smoothing_rejects_bad_input() {
    let body = l_body();
    let n = 30;
    let (q, t, times) = noisy_motion(n, 5);
    let fixed: Vec<bool> = (0..n).map(|i| i % 10 == 0).collect();
    let o = SolveOptions::default();
    let err =
        |q: &[[f64; 4]], t: &[[f64; 3]], times: Option<&[f64]>, f: &[bool], o: &SolveOptions| {
            smooth(&body, q, t, times, f, o, &mut |_| true).unwrap_err()
        };
    let e = err(&q, &t, Some(&times), &fixed[..n - 1], &o);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("mask"), "{}", e.message);
    let e = err(&q[..2], &t[..2], None, &fixed[..2], &o);
    assert!(e.message.contains("at least 3 poses"), "{}", e.message);
    let mut one = vec![false; n];
    one[4] = true;
    let e = err(&q, &t, Some(&times), &one, &o);
    assert!(e.message.contains("fixed poses"), "{}", e.message);
    let mut e3 = o.clone();
    e3.energy = EnergyKind::E3;
    let two: Vec<bool> = (0..n).map(|i| i == 0 || i == n - 1).collect();
    let e = err(&q, &t, Some(&times), &two, &e3);
    assert!(e.message.contains("at least 3"), "{}", e.message);
    let mut bad = q.clone();
    bad[7][0] += 0.1;
    let e = err(&bad, &t, Some(&times), &fixed, &o);
    assert!(e.message.contains("pose 7"), "{}", e.message);
    let mut sm = o.clone();
    sm.energy = EnergyKind::Smoothing(-1.0);
    let e = err(&q, &t, Some(&times), &fixed, &sm);
    assert!(e.message.contains("smoothing weight"), "{}", e.message);
    let mut tt = times.clone();
    tt[3] = tt[2];
    let e = err(&q, &t, Some(&tt), &fixed, &o);
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    // Cancellation.
    let e = smooth(&body, &q, &t, Some(&times), &fixed, &o, &mut |_| false).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Cancelled);
}
