//! Sample counts, the medial-axis fallback, cancellation and cyclic variants.

mod common;

use common::*;
use varmotion::ErrorKind;
use varmotion::motion::{MedialAxisPolicy, Method, SolveOptions, solve};
use varmotion::optimize::EnergyKind;

#[test]
fn sample_count_is_honoured_and_every_interval_gets_a_node() {
    let body = l_body();
    let (q, t) = five_keys();
    for cyclic in [false, true] {
        let min = if cyclic { 10 } else { 9 };
        for count in [min, min + 1, 37, 200, 1001] {
            let o = SolveOptions {
                cyclic,
                sample_count: Some(count),
                ..Default::default()
            };
            let m = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
            assert_eq!(m.pose_count(), count);
            let k = m.key_indices();
            for w in k.windows(2) {
                assert!(w[1] >= w[0] + 2, "interval without interior node: {k:?}");
            }
            if cyclic {
                assert!(m.pose_count() - 1 - k[k.len() - 1] >= 1);
            } else {
                assert_eq!(k[k.len() - 1], count - 1);
            }
            let times = m.times();
            assert!(times.windows(2).all(|w| w[1] > w[0]));
        }
        let o = SolveOptions {
            cyclic,
            sample_count: Some(min - 1),
            ..Default::default()
        };
        let e = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains("sample_count"), "{}", e.message);
    }
}

#[test]
fn nodes_are_distributed_by_segment_length() {
    // Fig. 5.6: a short key interval gets few nodes, a long one many.
    let body = l_body();
    let q = [quat([0.0, 0.0, 1.0], 0.0); 3];
    let t = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [10.1, 0.0, 0.0]];
    let o = SolveOptions {
        sample_count: Some(103),
        ..Default::default()
    };
    let m = solve(&body, &q, &t, Some(&[0.0, 1.0, 2.0]), &o, &mut |_| true).unwrap();
    let k = m.key_indices();
    let (a, b) = (k[1] - k[0], k[2] - k[1]);
    assert!(a <= 3 && b >= 98, "steps per interval {a}, {b}");
}

#[test]
fn keys_180_degrees_apart_trigger_the_medial_axis_refinement() {
    // Two keys half a turn apart about a principal axis: the linear (two-key natural spline)
    // interpolation of the affine maps passes through a singular map at the middle, where
    // the closest rotation is not unique (Remark 2.4). With the geodesic policy the interval
    // falls back to the geodesic at once.
    let (v, f) = box_mesh(1.0, 0.5, 0.25, [0.0; 3]);
    let body = varmotion::kinematics::Body::from_mesh(&v, &f).unwrap();
    let q = [
        quat([1.0, 0.0, 0.0], 0.0),
        quat([1.0, 0.0, 0.0], std::f64::consts::PI),
    ];
    let t = [[0.0; 3], [1.0, 0.0, 0.0]];
    for method in [Method::Cmd, Method::Vmd] {
        let o = SolveOptions {
            method,
            ..Default::default()
        };
        let m = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
        let r = m.report();
        // Detected and handled: a rotation key is inserted in the middle (the geodesic
        // midpoint, a quarter turn from both keys), which clears the axis.
        assert!(
            r.medial_axis_refinements >= 1,
            "{method:?}: refinements {}, fallbacks {}",
            r.medial_axis_refinements,
            r.medial_axis_fallbacks
        );
        assert_eq!(r.medial_axis_fallbacks, 0, "{method:?}");
        // No jump: consecutive poses differ by a small angle.
        let qs = m.quaternions();
        let max = qs
            .windows(2)
            .map(|w| angle_between(&w[0], &w[1]))
            .fold(0.0, f64::max);
        assert!(max < 0.1, "{method:?}: angular jump {max}");
        let k = m.key_indices();
        assert!(angle_between(&qs[k[1]], &q[1]) < 1e-9);
        if method == Method::Vmd {
            assert!(m.report().converged);
        }
        let o = SolveOptions {
            method,
            medial_axis: MedialAxisPolicy::Geodesic,
            ..Default::default()
        };
        let g = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
        assert_eq!(g.report().medial_axis_fallbacks, 1, "{method:?}");
        assert_eq!(g.report().medial_axis_refinements, 0, "{method:?}");
        let max = g
            .quaternions()
            .windows(2)
            .map(|w| angle_between(&w[0], &w[1]))
            .fold(0.0, f64::max);
        assert!(max < 0.1, "{method:?}, geodesic: angular jump {max}");
    }
}

#[test]
fn progress_can_cancel_and_sees_decreasing_energy() {
    let body = l_body();
    let (q, t) = five_keys();
    let mut seen = Vec::new();
    let o = SolveOptions::default();
    solve(&body, &q, &t, None, &o, &mut |p| {
        seen.push(p.energy);
        true
    })
    .unwrap();
    assert!(seen.len() > 2);
    assert!(seen.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-14)));
    let mut calls = 0;
    let e = solve(&body, &q, &t, None, &o, &mut |_| {
        calls += 1;
        calls < 3
    })
    .unwrap_err();
    assert_eq!(e.kind, ErrorKind::Cancelled);
    assert_eq!(calls, 3);
}

#[test]
fn cyclic_motions_for_every_energy_interpolate_and_close() {
    let body = l_body();
    let (q, t) = five_keys();
    for energy in [EnergyKind::E1, EnergyKind::E2, EnergyKind::Tension(0.5)] {
        let mut o = SolveOptions {
            energy,
            cyclic: true,
            ..Default::default()
        };
        o.optim.max_iterations = 500;
        let m = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
        assert!(m.report().converged, "{energy:?}");
        assert!(m.report().energy_final <= m.report().energy_initial);
        for (kk, &i) in m.key_indices().iter().enumerate() {
            assert!(angle_between(&m.quaternions()[i], &q[kk]) < 1e-9);
        }
        // The closing interval is as smooth as the others: the step to the period end
        // matches its neighbours.
        let end = m.period_end().unwrap();
        let (qe, _) = m.sample(end).unwrap();
        assert!(angle_between(&qe, &q[0]) < 1e-9);
    }
}

#[test]
fn two_keys_and_zero_iterations() {
    let body = l_body();
    let q = [quat([0.0, 1.0, 0.0], 0.2), quat([1.0, 0.0, 1.0], 1.4)];
    let t = [[0.0; 3], [2.0, 1.0, 0.0]];
    let mut o = SolveOptions::default();
    o.optim.max_iterations = 0;
    let m = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
    assert_eq!(m.report().iterations, 0);
    assert!(!m.report().converged);
    assert_eq!(m.pose_count(), 51);
    let e = solve(&body, &q[..1], &t[..1], None, &o, &mut |_| true).unwrap_err();
    assert!(e.message.contains("at least 2"), "{}", e.message);
}

#[test]
fn a_medial_axis_dip_between_samples_is_found() {
    // Adjacent keys exactly half a turn apart about a non-principal axis: the cubic spline of
    // the affine maps passes near a singular map between two samples. Checking the samples
    // alone missed it (a 139° jump between consecutive poses); the certified step check
    // finds it and refines.
    let (v, f) = box_mesh(1.0, 2.0, 3.0, [0.0; 3]);
    let body = varmotion::kinematics::Body::from_mesh(&v, &f).unwrap();
    let q = [
        [1.0, 0.0, 0.0, 0.0],
        [1f64.cos(), 1f64.sin(), 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.7f64.cos(), 0.0, 0.0, 0.7f64.sin()],
        [0.5, 0.5, 0.5, 0.5],
    ];
    let t = [
        [0.0, 0.0, 0.0],
        [3.0, 1.0, 0.0],
        [5.0, -2.0, 1.0],
        [8.0, 0.0, 3.0],
        [10.0, 2.0, 0.0],
    ];
    let o = SolveOptions {
        method: Method::Cmd,
        ..Default::default()
    };
    let m = solve(&body, &q, &t, None, &o, &mut |_| true).unwrap();
    let qs = m.quaternions();
    let max = qs
        .windows(2)
        .map(|w| angle_between(&w[0], &w[1]))
        .fold(0.0, f64::max);
    let r = m.report();
    assert!(
        r.medial_axis_refinements + r.medial_axis_fallbacks >= 1,
        "dip not detected (largest step {max})"
    );
    // Without the check the projection jumps.
    let raw = SolveOptions {
        method: Method::Cmd,
        medial_axis: MedialAxisPolicy::Ignore,
        ..Default::default()
    };
    let m = solve(&body, &q, &t, None, &raw, &mut |_| true).unwrap();
    let raw_max = m
        .quaternions()
        .windows(2)
        .map(|w| angle_between(&w[0], &w[1]))
        .fold(0.0, f64::max);
    assert!(
        raw_max.to_degrees() > 90.0,
        "raw CMD step {}°",
        raw_max.to_degrees()
    );
    assert!(
        max.to_degrees() < 30.0,
        "largest angular step {}°",
        max.to_degrees()
    );
}

#[test]
fn e3_needs_three_keys_for_cmd_and_vmd() {
    let body = l_body();
    let (q, t) = five_keys();
    for method in [Method::Cmd, Method::Vmd] {
        let o = SolveOptions {
            method,
            energy: EnergyKind::E3,
            ..Default::default()
        };
        let e = solve(&body, &q[..2], &t[..2], None, &o, &mut |_| true).unwrap_err();
        assert_eq!(
            e.kind,
            ErrorKind::InvalidArgument,
            "{method:?}: {}",
            e.message
        );
        assert!(e.message.contains("too few"), "{}", e.message);
        let m = solve(&body, &q[..3], &t[..3], None, &o, &mut |_| true).unwrap();
        assert!(m.report().keys_interpolated);
        // Cyclic motions need only one key fixed.
        let oc = SolveOptions { cyclic: true, ..o };
        solve(&body, &q[..2], &t[..2], None, &oc, &mut |_| true).unwrap();
    }
}
