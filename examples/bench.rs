//! Benchmarks printed as JSON (targets, not tests). Run with
//! `cargo run --release --example bench` (add `-- --quick` for a short run).
//!
//! Measures: projection onto the rigid poses per pose; CMD and VMD (E2) through 38 keys with
//! ~1200 output poses; time per optimiser iteration for growing pose counts; iterations of the
//! footpoint-cone step rule (Alg. 3) versus plain Armijo; CMD time per output pose for every
//! curve scheme (the scheme evaluation with projection and medial-axis check alone, and the
//! whole `solve`); smoothing of a 10,000-pose noisy motion.

use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use varmotion::curves::{KnotKind, Scheme};
use varmotion::kinematics::{Body, fit_rotation_bounded};
use varmotion::motion::{MedialAxisPolicy, Method, SolveOptions, cmd, discretize, smooth, solve};
use varmotion::optimize::{EnergyKind, StepRule};

fn l_body() -> Body {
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
    Body::from_points(&pts, None).expect("body")
}

/// `n` key poses along a wandering path with large rotations between them.
fn keys(n: usize) -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let mut q = Vec::new();
    let mut t = Vec::new();
    let mut rot = UnitQuaternion::identity();
    for i in 0..n {
        let f = i as f64;
        let axis = Vector3::new((0.7 * f).sin(), (1.3 * f).cos(), 0.5 + (0.4 * f).sin());
        rot = UnitQuaternion::from_scaled_axis(
            axis.normalize() * (0.6 + 0.5 * (0.9 * f).sin().abs()),
        ) * rot;
        q.push([rot.w, rot.i, rot.j, rot.k]);
        t.push([3.0 * (0.45 * f).cos(), 2.5 * (0.6 * f).sin(), 0.35 * f]);
    }
    (q, t)
}

/// The five keys of the tests (`tests/common`): large rotations, keys 2 and 3 170° apart.
fn five_keys() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let q = |axis: [f64; 3], angle: f64| {
        let u = UnitQuaternion::from_scaled_axis(Vector3::from(axis).normalize() * angle);
        [u.w, u.i, u.j, u.k]
    };
    let k2 = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 1.0, 0.2).normalize() * 0.7);
    let k3 = UnitQuaternion::from_scaled_axis(
        Vector3::new(0.2, 0.1, 1.0).normalize() * 170f64.to_radians(),
    ) * k2;
    (
        vec![
            [1.0, 0.0, 0.0, 0.0],
            q([1.0, 0.2, 0.0], 1.2),
            [k2.w, k2.i, k2.j, k2.k],
            [k3.w, k3.i, k3.j, k3.k],
            q([0.0, 1.0, 1.0], 2.0),
        ],
        vec![
            [0.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [4.0, 0.0, 1.0],
            [5.0, 2.0, 1.5],
            [7.0, 1.0, 0.0],
        ],
    )
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let reps = if quick { 3 } else { 9 };
    let body = l_body();
    let w = body.weights();

    // Projection onto M^6 (the rotation part is the work): maps near rotations, as in the
    // optimiser, and general non-singular affine maps, as in CMD.
    let count = if quick { 100_000 } else { 1_000_000 };
    let mut near = Vec::with_capacity(count);
    let mut general = Vec::with_capacity(count);
    let mut seed = 1u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..count {
        let r = Rotation3::from_euler_angles(3.0 * rnd(), 1.5 * rnd(), 3.0 * rnd()).into_inner();
        let mut e = Matrix3::zeros();
        for x in e.iter_mut() {
            *x = 0.01 * rnd();
        }
        near.push(r + e);
        let mut g = Matrix3::zeros();
        for x in g.iter_mut() {
            *x = rnd();
        }
        general.push(g);
    }
    let time_proj = |set: &[Matrix3<f64>]| {
        let mut samples = Vec::new();
        for _ in 0..reps {
            let start = Instant::now();
            let mut acc = 0.0;
            for a in set {
                acc += fit_rotation_bounded(a, &w, 1e-6).rotation[(0, 0)];
            }
            std::hint::black_box(acc);
            samples.push(start.elapsed().as_secs_f64() * 1e9 / set.len() as f64);
        }
        median(samples)
    };
    let proj_near = time_proj(&near);
    let proj_general = time_proj(&general);

    // 38 keys, ~1200 poses (the thesis' teapot example size).
    let (q, t) = keys(38);
    let mut opts = SolveOptions {
        sample_count: Some(1185),
        ..Default::default()
    };
    opts.optim.tolerance = 1e-9;
    opts.optim.max_iterations = 500;
    let run = |o: &SolveOptions| {
        let mut secs = Vec::new();
        let mut last = None;
        for _ in 0..reps {
            let start = Instant::now();
            let m = solve(&body, &q, &t, None, o, &mut |_| true).expect("solve");
            secs.push(start.elapsed().as_secs_f64());
            last = Some(m);
        }
        (median(secs), last.expect("ran"))
    };
    let cmd_opts = SolveOptions {
        method: Method::Cmd,
        ..opts.clone()
    };
    let (cmd_s, _) = run(&cmd_opts);
    let (vmd_s, vmd_m) = run(&opts);
    let vr = vmd_m.report();
    let armijo_opts = {
        let mut o = opts.clone();
        o.optim.step_rule = StepRule::Armijo;
        o
    };
    let (arm_s, arm_m) = run(&armijo_opts);

    // The 5-key example with a 170° pair (tests/common): step rules compared.
    let five = five_keys();
    let count_iterations = |rule: StepRule| {
        let mut o = SolveOptions::default();
        o.optim.step_rule = rule;
        o.optim.max_iterations = 500;
        let m = solve(&body, &five.0, &five.1, None, &o, &mut |_| true).expect("solve");
        (
            m.report().iterations,
            m.report().converged,
            m.report().residual,
        )
    };
    let five_cone = count_iterations(StepRule::FootpointCone);
    let five_armijo = count_iterations(StepRule::Armijo);

    // Per-iteration cost against pose count (fixed 20 iterations, no early stop).
    let mut scaling = Vec::new();
    for &n in &[300usize, 1000, 3000, 10000] {
        let mut o = opts.clone();
        o.sample_count = Some(n);
        o.optim.tolerance = 0.0;
        o.optim.max_iterations = 20;
        let mut per = Vec::new();
        for _ in 0..reps.min(5) {
            let start = Instant::now();
            let m = solve(&body, &q, &t, None, &o, &mut |_| true).expect("solve");
            let it = m.report().iterations.max(1);
            let total = start.elapsed().as_secs_f64();
            // Subtract the CMD start (measured separately) to isolate the iterations.
            let mut c = o.clone();
            c.method = Method::Cmd;
            let s2 = Instant::now();
            let _ = solve(&body, &q, &t, None, &c, &mut |_| true).expect("cmd");
            let base = s2.elapsed().as_secs_f64();
            per.push(((total - base).max(0.0) / it as f64, it));
        }
        let it = per[0].1;
        let secs = median(per.iter().map(|p| p.0).collect());
        scaling.push((n, it, secs));
    }
    let base_per_pose = scaling[0].2 / scaling[0].0 as f64;

    // CMD per output pose for every scheme: 38 keys, 10,000 poses.
    let schemes: Vec<(&str, Scheme)> = vec![
        ("cubic", Scheme::Cubic),
        (
            "bspline1_uniform",
            Scheme::BSpline {
                degree: 1,
                knots: KnotKind::Uniform,
            },
        ),
        (
            "bspline2_uniform",
            Scheme::BSpline {
                degree: 2,
                knots: KnotKind::Uniform,
            },
        ),
        (
            "bspline3_uniform",
            Scheme::BSpline {
                degree: 3,
                knots: KnotKind::Uniform,
            },
        ),
        (
            "bspline3_chord",
            Scheme::BSpline {
                degree: 3,
                knots: KnotKind::ChordLength,
            },
        ),
        (
            "bspline4_uniform",
            Scheme::BSpline {
                degree: 4,
                knots: KnotKind::Uniform,
            },
        ),
        ("tension_sigma2", Scheme::Tension { tension: 2.0 }),
        ("nu_spline_nu10", Scheme::Nu { nu: vec![10.0] }),
        ("subdivision_r5", Scheme::Subdivision { rounds: 5 }),
    ];
    let cmd_poses = 10_000usize;
    let keys38 = discretize::validate_keys(&body, &q, &t).expect("keys");
    let key_times = discretize::key_times(&body, &keys38, None, false).expect("times");
    let chords = discretize::key_chords(&body, &keys38, false);
    let lay = discretize::layout(&key_times, &chords, false, Some(cmd_poses)).expect("layout");
    let mut scheme_rows = Vec::new();
    for (name, scheme) in &schemes {
        let mut eval = Vec::new();
        let mut refinements = 0;
        for _ in 0..reps {
            let start = Instant::now();
            let out = cmd::cmd(
                &keys38,
                &key_times,
                &chords,
                &lay,
                scheme,
                false,
                MedialAxisPolicy::Refine,
                &w,
            )
            .expect("cmd");
            eval.push(start.elapsed().as_secs_f64() * 1e9 / cmd_poses as f64);
            refinements = out.refinements + out.fallbacks;
        }
        let o = SolveOptions {
            method: Method::Cmd,
            scheme: scheme.clone(),
            sample_count: Some(cmd_poses),
            ..Default::default()
        };
        let mut whole = Vec::new();
        for _ in 0..reps {
            let start = Instant::now();
            let m = solve(&body, &q, &t, None, &o, &mut |_| true).expect("solve");
            whole.push(start.elapsed().as_secs_f64() * 1e9 / m.pose_count() as f64);
        }
        scheme_rows.push((*name, median(eval), median(whole), refinements));
    }

    // Smoothing a 10,000-pose noisy motion (fixed every 100th pose), E2.
    let (sq, st, stimes) = noisy_motion(10_000, 42);
    let fixed: Vec<bool> = (0..sq.len())
        .map(|i| i % 100 == 0 || i == sq.len() - 1)
        .collect();
    let mut smooth_rows = Vec::new();
    for iterations in [5usize, 200] {
        let mut o = SolveOptions::default();
        o.optim.max_iterations = iterations;
        let mut secs = Vec::new();
        let mut last = None;
        for _ in 0..reps.min(5) {
            let start = Instant::now();
            let m =
                smooth(&body, &sq, &st, Some(&stimes), &fixed, &o, &mut |_| true).expect("smooth");
            secs.push(start.elapsed().as_secs_f64());
            last = Some(m);
        }
        let m = last.expect("ran");
        let r = m.report();
        smooth_rows.push((
            iterations,
            median(secs),
            r.iterations,
            r.converged,
            r.energy_initial,
            r.energy_final,
        ));
    }
    let mut so = SolveOptions {
        energy: EnergyKind::Smoothing(1e3),
        ..Default::default()
    };
    so.optim.max_iterations = 200;
    let none = vec![false; sq.len()];
    let start = Instant::now();
    let sm = smooth(&body, &sq, &st, Some(&stimes), &none, &so, &mut |_| true).expect("smooth");
    let smoothing_energy_s = start.elapsed().as_secs_f64();

    println!("{{");
    println!("  \"machine_threads_used\": 1,");
    println!(
        "  \"projection_ns_per_pose\": {{ \"near_rotation\": {proj_near:.1}, \"general_affine\": {proj_general:.1} }},"
    );
    println!(
        "  \"keys38_poses1185\": {{ \"cmd_ms\": {:.3}, \"vmd_e2_ms\": {:.3}, \"vmd_iterations\": {}, \"vmd_converged\": {}, \"vmd_residual\": {:.3e}, \"energy_cmd\": {:.6}, \"energy_vmd\": {:.6}, \"energy_affine\": {:.6} }},",
        cmd_s * 1e3,
        vmd_s * 1e3,
        vr.iterations,
        vr.converged,
        vr.residual,
        vr.energy_initial,
        vr.energy_final,
        vr.energy_affine
    );
    println!(
        "  \"step_rule\": {{ \"footpoint_cone\": {{ \"iterations\": {}, \"ms\": {:.3}, \"converged\": {} }}, \"armijo\": {{ \"iterations\": {}, \"ms\": {:.3}, \"converged\": {} }} }},",
        vr.iterations,
        vmd_s * 1e3,
        vr.converged,
        arm_m.report().iterations,
        arm_s * 1e3,
        arm_m.report().converged
    );
    println!(
        "  \"five_keys_170deg_step_rule\": {{ \"footpoint_cone\": {{ \"iterations\": {}, \"converged\": {}, \"residual\": {:.2e} }}, \"armijo\": {{ \"iterations\": {}, \"converged\": {}, \"residual\": {:.2e} }} }},",
        five_cone.0, five_cone.1, five_cone.2, five_armijo.0, five_armijo.1, five_armijo.2
    );
    println!("  \"iteration_scaling\": [");
    for (i, (n, it, secs)) in scaling.iter().enumerate() {
        let sep = if i + 1 < scaling.len() { "," } else { "" };
        println!(
            "    {{ \"poses\": {n}, \"iterations\": {it}, \"ms_per_iteration\": {:.4}, \"relative_cost_per_pose\": {:.3} }}{sep}",
            secs * 1e3,
            secs / *n as f64 / base_per_pose
        );
    }
    println!("  ],");
    println!("  \"cmd_per_pose_38keys_10000poses\": [");
    for (i, (name, eval, whole, flagged)) in scheme_rows.iter().enumerate() {
        let sep = if i + 1 < scheme_rows.len() { "," } else { "" };
        println!(
            "    {{ \"scheme\": \"{name}\", \"scheme_and_projection_ns\": {eval:.1}, \"solve_ns\": {whole:.1}, \"medial_axis_refined_or_fallback\": {flagged} }}{sep}"
        );
    }
    println!("  ],");
    println!("  \"smooth_10000_noisy_poses_e2_fixed_every_100th\": [");
    for (limit, secs, it, conv, e0, e1) in &smooth_rows {
        println!(
            "    {{ \"max_iterations\": {limit}, \"ms\": {:.2}, \"iterations\": {it}, \"converged\": {conv}, \"energy_before\": {e0:.4e}, \"energy_after\": {e1:.4e}, \"drop\": {:.0} }},",
            secs * 1e3,
            e0 / e1
        );
    }
    let sr = sm.report();
    println!(
        "    {{ \"energy\": \"smoothing mu=1e3, no fixed pose\", \"ms\": {:.2}, \"iterations\": {}, \"converged\": {} }}",
        smoothing_energy_s * 1e3,
        sr.iterations,
        sr.converged
    );
    println!("  ]");
    println!("}}");
}

/// `n` poses of a smooth motion with seeded noise (rotation 0.02 rad, translation 0.01).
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
        let u = i as f64 / (n - 1) as f64 * 20.0;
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
            0.3 * u + 0.01 * rnd(),
        ]);
        times.push(u);
    }
    (q, t, times)
}
