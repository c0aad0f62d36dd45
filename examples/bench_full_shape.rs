//! VMDPO II (the full-shape barrier manifold) benchmark, printed as JSON (targets, not tests).
//! Run with `cargo run --release --example bench_full_shape [-- --poses N --runs R]`
//! (`--quick`: the coarse meshes only; `--fine`: the fine ones only; `--jitter N`: only the
//! mean and spread of E2, iterations and seconds over N runs with the keys moved by up to
//! 1e-6, coarse meshes or with `--fine` the fine ones, one thread; `--cyclic`: closed
//! motions through the same keys; `BENCH_DEBUG=1` prints every iteration — blend radius,
//! energy, residual, seconds — to stderr).
//!
//! Scene (issue 5's benchmark): a box body 0.7 × 0.3 × 0.2 m with every face split into
//! 64 × 64 quads (49 152 triangles) between four keys past a row of four pillars
//! 0.4 × 0.4 × 3 m with 14 × 14 quads per face (4 × 2352 = 9408 triangles), clearance
//! 0.05 m, 300 output poses, E2, open. The same scene with 12-triangle meshes is run for
//! comparison (the cost of the fine meshes is in the exact distances only), and — when
//! `../shared/meshes` (or `VARMOTION_MESHES`) holds it — the Stanford bunny (holes filled,
//! about 70k triangles) scaled to 0.7 m among the fine pillars, a non-convex body whose
//! contacts are not the box's edge-on-face ones.
//!
//! Reported per run: the whole solve (`solve_in_scene` with the full-shape method: the
//! enclosing-ball start, the barrier rounds, the certificate), the full-shape part, its
//! iterations and the time per iteration split into distance work inside the tangent bases,
//! the projections and node moves, the polygon edges, and the rest of the optimiser (linear
//! algebra: the banded system, energies, step rule), the certificate's seconds and distance
//! queries; on 1 and 2 distance threads, with the
//! check that both give bitwise the same motion. Best of `--runs` (default 2). Per case: the
//! speed-up of 2 threads over 1 for the whole solve and for the distance work the threads
//! share (the field, the batched tangent-basis / projection / edge hooks, the certificate;
//! the enclosing-ball start and the linear algebra stay on one thread).

#[path = "common/shared_meshes.rs"]
mod shared_meshes;

use std::time::Instant;

use varmotion::kinematics::Body;
use varmotion::motion::{Motion, SolveOptions};
use varmotion::obstacles::full_shape::set_distance_threads;
use varmotion::obstacles::{Scene, SceneMethod, SceneOptions, SceneReport, solve_in_scene};
use varmotion::shapes::box_mesh;

fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let (s, c) = (0.5 * angle).sin_cos();
    [c, s * axis[0] / n, s * axis[1] / n, s * axis[2] / n]
}

struct Case {
    body: Body,
    body_triangles: usize,
    scene: Scene,
    obstacle_triangles: usize,
}

fn case(body_div: u32, pillar_div: u32) -> Case {
    let (bv, bt) = box_mesh([0.35, 0.15, 0.1], [0.0; 3], body_div);
    with_body(bv, bt, pillar_div)
}

/// The Stanford bunny scaled to a longest extent of 0.7 m about the origin, when the shared
/// meshes are there.
fn bunny(pillar_div: u32) -> Option<Case> {
    let (v, t) = shared_meshes::bunny(0.7)?;
    Some(with_body(v, t, pillar_div))
}

fn with_body(bv: Vec<[f64; 3]>, bt: Vec<[u32; 3]>, pillar_div: u32) -> Case {
    let body = Body::from_mesh(&bv, &bt).expect("body");
    let mut scene = Scene::new();
    let mut obstacle_triangles = 0;
    for k in 0..4 {
        let c = [-1.5 + 1.0 * k as f64, 0.1 * (k % 2) as f64, 0.0];
        let (v, t) = box_mesh([0.2, 0.2, 1.5], c, pillar_div);
        obstacle_triangles += t.len();
        scene.add_obstacle(&v, &t).expect("pillar");
    }
    Case {
        body,
        body_triangles: bt.len(),
        scene,
        obstacle_triangles,
    }
}

fn run(c: &Case, poses: usize, threads: usize) -> (f64, Motion, SceneReport) {
    run_jittered(c, poses, threads, 0)
}

/// [`run`] with the key translations moved by up to 1e-6 (deterministic per `seed`; 0: not).
fn run_jittered(c: &Case, poses: usize, threads: usize, seed: u64) -> (f64, Motion, SceneReport) {
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.3, 1.0, 0.2], 1.2),
        quat([1.0, 0.0, 0.0], 2.0),
        quat([0.0, 0.0, 1.0], -0.5),
    ];
    let t = vec![
        [-3.0, -1.2, 0.0],
        [-0.5, 1.4, 0.3],
        [1.0, -1.3, -0.2],
        [3.0, 1.0, 0.0],
    ];
    let mut t = t;
    if seed > 0 {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        for p in t.iter_mut().flatten() {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            *p += 1e-6 * ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
        }
    }
    let opts = SolveOptions {
        sample_count: Some(poses),
        cyclic: std::env::args().any(|a| a == "--cyclic"),
        ..Default::default()
    };
    let so = SceneOptions {
        method: SceneMethod::FullShape,
        clearance: 0.05,
        ..Default::default()
    };
    set_distance_threads(Some(threads));
    let t0 = Instant::now();
    let debug = std::env::var("BENCH_DEBUG").is_ok();
    let (m, r) = solve_in_scene(&c.body, &c.scene, &q, &t, None, &opts, &so, &mut |i| {
        if debug {
            eprintln!(
                "it {} rho {:.2e} e {:.12} res {:.2e} t {:.3}",
                i.iteration,
                i.blend_radius,
                i.energy,
                i.residual,
                t0.elapsed().as_secs_f64()
            );
        }
        true
    })
    .expect("full shape");
    let secs = t0.elapsed().as_secs_f64();
    set_distance_threads(None);
    (secs, m, r)
}

fn json(name: &str, c: &Case, poses: usize, runs: usize) -> String {
    let mut out = Vec::new();
    let mut motions: Vec<Motion> = Vec::new();
    // (whole solve, distance work) seconds per thread count.
    let mut times: Vec<(f64, f64)> = Vec::new();
    for threads in [1, 2] {
        let mut best: Option<(f64, Motion, SceneReport)> = None;
        for _ in 0..runs {
            let r = run(c, poses, threads);
            if best.as_ref().is_none_or(|b| r.0 < b.0) {
                best = Some(r);
            }
        }
        let (secs, m, r) = best.expect("one run");
        let fs = r.full_shape.as_ref().expect("full shape ran");
        let st = &fs.stats;
        let it = fs.iterations.max(1) as f64;
        let ms = |s: f64| 1e3 * s / it;
        out.push(format!(
            "{{\"threads\": {threads}, \"seconds\": {secs:.3}, \"full_shape_seconds\": {:.3}, \
             \"iterations\": {}, \"rounds\": {}, \"e2_start\": {:.5}, \"e2\": {:.5}, \
             \"certified\": {}, \"certified_clearance\": {:.4}, \"exact_queries\": {}, \
             \"field_decisions\": {}, \"per_iteration_ms\": {{\"tangent_bases\": {:.2}, \
             \"projection\": {:.2}, \"edges\": {:.2}, \"linear_algebra\": {:.2}}}, \
             \"queries\": {{\"tangent_bases\": {}, \"projection\": {}, \"edges\": {}}}, \
             \"field_seconds\": {:.3}, \"certificate_seconds\": {:.3}, \
             \"certificate_queries\": {}}}",
            fs.seconds,
            fs.iterations,
            fs.rounds,
            fs.energy_start,
            m.report().energy_final,
            r.certified,
            r.certified_distance,
            st.exact_queries,
            st.field_decisions,
            ms(fs.timing.tangent_bases),
            ms(fs.timing.projection),
            ms(fs.timing.edges),
            ms(fs.timing.optimizer
                - fs.timing.tangent_bases
                - fs.timing.projection
                - fs.timing.edges),
            fs.timing.queries[0],
            fs.timing.queries[1],
            fs.timing.queries[2],
            fs.timing.field,
            fs.timing.certificate,
            r.certificate.as_ref().map_or(0, |c| c.distance_queries),
        ));
        // The work the distance threads share: the field, the batched hooks (tangent bases,
        // projections and node moves, edges) and the certificate.
        let t = &fs.timing;
        times.push((
            secs,
            t.field + t.tangent_bases + t.projection + t.edges + t.certificate,
        ));
        motions.push(m);
    }
    let same = motions[0].quaternions() == motions[1].quaternions()
        && motions[0].translations() == motions[1].translations();
    format!(
        "  \"{name}\": {{\"body_triangles\": {}, \"obstacle_triangles\": {}, \"poses\": {poses}, \
         \"bitwise_identical_1_2_threads\": {same}, \"speedup_2_threads\": {{\"whole_solve\": \
         {:.2}, \"distance_work\": {:.2}, \"distance_work_seconds\": [{:.3}, {:.3}]}},\n    \
         \"runs\": [\n      {}\n    ]}}",
        c.body_triangles,
        c.obstacle_triangles,
        times[0].0 / times[1].0,
        times[0].1 / times[1].1,
        times[0].1,
        times[1].1,
        out.join(",\n      ")
    )
}

/// E2, iterations and seconds over `seeds` runs with jittered keys (one thread): the spread
/// the optimiser's sensitivity to rounding-level changes gives (a change of the distance
/// code that only reports other equally near pairs moves single runs by this much).
fn jitter_json(name: &str, c: &Case, poses: usize, seeds: u64) -> String {
    let mut e2 = Vec::new();
    let mut its = Vec::new();
    let mut secs = Vec::new();
    for seed in 1..=seeds {
        let (s, m, r) = run_jittered(c, poses, 1, seed);
        e2.push(m.report().energy_final);
        its.push(r.full_shape.as_ref().map_or(0, |f| f.iterations) as f64);
        secs.push(s);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (lo, hi) = e2
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    secs.sort_by(f64::total_cmp);
    format!(
        "  \"{name}_jitter\": {{\"seeds\": {seeds}, \"e2_mean\": {:.5}, \"e2_min\": {lo:.5}, \
         \"e2_max\": {hi:.5}, \"iterations_mean\": {:.1}, \"seconds_median\": {:.3}}}",
        mean(&e2),
        mean(&its),
        secs[secs.len() / 2],
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let poses = args
        .iter()
        .position(|a| a == "--poses")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let runs = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let quick = args.iter().any(|a| a == "--quick");
    let jitter: u64 = args
        .iter()
        .position(|a| a == "--jitter")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    if jitter > 0 {
        // Only the spread over jittered keys, on one thread.
        let fine = args.iter().any(|a| a == "--fine");
        let (name, c) = if fine {
            ("fine", case(64, 14))
        } else {
            ("coarse", case(1, 1))
        };
        println!("{{\n{}\n}}", jitter_json(name, &c, poses, jitter));
        return;
    }
    let fine_only = args.iter().any(|a| a == "--fine");
    let mut parts = Vec::new();
    if !fine_only {
        parts.push(json("coarse", &case(1, 1), poses, runs));
    }
    if !quick {
        parts.push(json("fine", &case(64, 14), poses, runs));
        match bunny(14) {
            Some(b) if !fine_only => parts.push(json("bunny", &b, poses, runs)),
            Some(_) => {}
            None => parts
                .push("  \"bunny\": \"skipped: stanford_bunny_holes_filled.obj not found\"".into()),
        }
    }
    println!("{{\n{}\n}}", parts.join(",\n"));
}
