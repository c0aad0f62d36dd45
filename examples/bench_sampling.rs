//! Benchmarks of the narrow-passage initialiser (`obstacles::sampling::connect_keys`) printed
//! as JSON (measurements, not tests). Run with
//! `cargo run --release --example bench_sampling`.
//!
//! Scenes (as in `tests/sampling.rs`): a closed room `3 × 2 × 2 m` (one shell obstacle)
//! divided by a wall 0.2 m thick with
//!
//! - `window`: a `0.5 × 0.5 m` opening (the wall as four boxes),
//! - `window_4800_triangle_body`: the same with the body's faces split into 20 × 20 quads,
//! - `tight_window`: a `0.38 × 0.38 m` opening (0.04 m play on the body's 0.3 m side),
//! - `tunnel`: the `0.5 × 0.5 m` opening in a wall 0.6 m thick,
//! - `window_one_mesh`: the `0.5 × 0.5 m` window's wall as one genus-1 mesh,
//! - `slot`: a `1.0 × 0.26 m` opening,
//! - `closed`: no opening (infeasible: the whole budget is spent),
//!
//! and a box body `0.7 × 0.3 × 0.2 m` (enclosing-ball radius 0.394 m, so the ball cannot pass
//! any of the openings) whose keys on both sides hold it across the opening. Each scene runs
//! with 20 seeds, with the default options (bridge-test gates) and — except the three window
//! variants — with uniform sampling only (`bridge_fraction = 0`, plain RRT-Connect), with a
//! budget of 20 000 samples (2 000 for `closed`). Reported per configuration: successes, and
//! over the runs the median and largest time (ms), samples drawn (the budget for failed
//! runs), exact distance queries, gates made and output poses (over the successful runs).
//! Optional arguments `<scene> [<sampler>]` run one configuration.

use std::time::Instant;

use nalgebra::{Unit, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;
use varmotion::obstacles::Scene;
use varmotion::obstacles::sampling::{SamplingOptions, UserPose, connect_keys};

/// Seeds per configuration.
const RUNS: u64 = 20;

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

fn aabox(lo: [f64; 3], hi: [f64; 3]) -> Mesh {
    let half = [
        0.5 * (hi[0] - lo[0]),
        0.5 * (hi[1] - lo[1]),
        0.5 * (hi[2] - lo[2]),
    ];
    let center = [
        0.5 * (hi[0] + lo[0]),
        0.5 * (hi[1] + lo[1]),
        0.5 * (hi[2] + lo[2]),
    ];
    varmotion::shapes::box_mesh(half, center, 1)
}

fn room(walls: &[([f64; 3], [f64; 3])]) -> Scene {
    let outer = aabox([-1.7, -1.2, -1.2], [1.7, 1.2, 1.2]);
    let inner = aabox([-1.5, -1.0, -1.0], [1.5, 1.0, 1.0]);
    let o = outer.0.len() as u32;
    let mut v = outer.0;
    v.extend(inner.0);
    let mut f = outer.1;
    f.extend(inner.1.iter().map(|t| [t[0] + o, t[2] + o, t[1] + o]));
    let mut scene = Scene::new();
    scene.add_obstacle(&v, &f).unwrap();
    for &(l, h) in walls {
        let m = aabox(l, h);
        scene.add_obstacle(&m.0, &m.1).unwrap();
    }
    scene
}

/// The window's wall as one closed genus-1 mesh (a slab with a square hole `|y|, |z| < h`).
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

/// The wall `|x| ≤ th` with the opening `|y| < hy, |z| < hz`, as four boxes.
fn opening(hy: f64, hz: f64, th: f64) -> Vec<([f64; 3], [f64; 3])> {
    let (x0, x1, e) = (-th, th, 1.1);
    vec![
        ([x0, -e, hz], [x1, e, e]),
        ([x0, -e, -e], [x1, e, -hz]),
        ([x0, -e, -hz], [x1, -hy, hz]),
        ([x0, hy, -hz], [x1, e, hz]),
    ]
}

fn pose(axis: [f64; 3], deg: f64, c: [f64; 3], body: &Body) -> UserPose {
    let q = UnitQuaternion::from_axis_angle(
        &Unit::new_normalize(Vector3::from(axis)),
        deg.to_radians(),
    );
    (q, Vector3::from(c) - q * body.mass_properties().barycenter)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// The box `[lo, hi]` with every face split into `n × n` quads (two triangles each).
fn fine_box(lo: [f64; 3], hi: [f64; 3], n: usize) -> Mesh {
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut t: Vec<[u32; 3]> = Vec::new();
    let mut idx = std::collections::HashMap::new();
    let mut id = |p: [i64; 3], v: &mut Vec<[f64; 3]>| -> u32 {
        *idx.entry(p).or_insert_with(|| {
            v.push([
                lo[0] + (hi[0] - lo[0]) * p[0] as f64 / n as f64,
                lo[1] + (hi[1] - lo[1]) * p[1] as f64 / n as f64,
                lo[2] + (hi[2] - lo[2]) * p[2] as f64 / n as f64,
            ]);
            (v.len() - 1) as u32
        })
    };
    let n_ = n as i64;
    for axis in 0..3 {
        for side in [0, n_] {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            for i in 0..n_ {
                for j in 0..n_ {
                    let mut q = [[0i64; 3]; 4];
                    for (k, (di, dj)) in [(0, 0), (1, 0), (1, 1), (0, 1)].into_iter().enumerate() {
                        q[k][axis] = side;
                        q[k][a] = i + di;
                        q[k][b] = j + dj;
                    }
                    let ids: Vec<u32> = q.iter().map(|p| id(*p, &mut v)).collect();
                    if side == 0 {
                        t.push([ids[0], ids[2], ids[1]]);
                        t.push([ids[0], ids[3], ids[2]]);
                    } else {
                        t.push([ids[0], ids[1], ids[2]]);
                        t.push([ids[0], ids[2], ids[3]]);
                    }
                }
            }
        }
    }
    (v, t)
}

fn main() {
    let (bv, bt) = aabox([-0.05, -0.35, -0.05], [0.65, -0.05, 0.15]);
    let body = Body::from_mesh(&bv, &bt).unwrap();
    let (fv, ft) = fine_box([-0.05, -0.35, -0.05], [0.65, -0.05, 0.15], 20);
    let fine = Body::from_mesh(&fv, &ft).unwrap();
    let window_keys = (
        pose([0.0, 0.0, 1.0], 90.0, [-0.9, 0.3, -0.2], &body),
        pose([0.0, 1.0, 1.0], 90.0, [0.9, -0.3, 0.3], &body),
    );
    let slot_keys = (
        pose([1.0, 0.0, 0.0], 90.0, [-0.9, 0.0, 0.4], &body),
        pose([1.0, 1.0, 0.0], 120.0, [0.9, 0.2, -0.4], &body),
    );
    let cases = [
        (
            "window",
            room(&opening(0.25, 0.25, 0.1)),
            window_keys,
            20_000,
        ),
        (
            "window_4800_triangle_body",
            room(&opening(0.25, 0.25, 0.1)),
            window_keys,
            20_000,
        ),
        (
            "tight_window",
            room(&opening(0.19, 0.19, 0.1)),
            window_keys,
            20_000,
        ),
        (
            "tunnel",
            room(&opening(0.25, 0.25, 0.3)),
            (
                pose([0.0, 0.0, 1.0], 90.0, [-1.0, 0.3, -0.2], &body),
                pose([0.0, 1.0, 1.0], 90.0, [1.0, -0.3, 0.3], &body),
            ),
            20_000,
        ),
        (
            "window_one_mesh",
            {
                let mut s = room(&[]);
                let m = wall_mesh(0.25);
                s.add_obstacle(&m.0, &m.1).unwrap();
                s
            },
            window_keys,
            20_000,
        ),
        ("slot", room(&opening(0.5, 0.13, 0.1)), slot_keys, 20_000),
        (
            "closed",
            room(&[([-0.1, -1.1, -1.1], [0.1, 1.1, 1.1])]),
            window_keys,
            2_000,
        ),
    ];
    // Optional filters: `-- <scene> [<sampler>]`.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut out = Vec::new();
    for (name, scene, (a, b), budget) in &cases {
        if args.first().is_some_and(|s| s != name) {
            continue;
        }
        let extra = matches!(
            *name,
            "window_4800_triangle_body" | "tight_window" | "tunnel"
        );
        let body = if *name == "window_4800_triangle_body" {
            &fine
        } else {
            &body
        };
        for (sampler, bridge) in [("gates", 0.5), ("uniform", 0.0)] {
            if args.get(1).is_some_and(|s| s != sampler) || (extra && bridge == 0.0) {
                continue;
            }
            let mut ms = Vec::new();
            let mut samples = Vec::new();
            let mut exact = Vec::new();
            let mut poses = Vec::new();
            let mut gates = Vec::new();
            let mut ok = 0;
            for seed in 0..RUNS {
                let opts = SamplingOptions {
                    max_samples: *budget,
                    seed,
                    bridge_fraction: bridge,
                    ..SamplingOptions::default()
                };
                let t0 = Instant::now();
                let r = connect_keys(scene, body, a, b, &opts);
                ms.push(t0.elapsed().as_secs_f64() * 1e3);
                match r {
                    Ok(p) => {
                        ok += 1;
                        samples.push(p.samples_used as f64);
                        exact.push(p.exact_queries as f64);
                        poses.push(p.poses.len() as f64);
                        gates.push(p.gates as f64);
                    }
                    Err(_) => samples.push(*budget as f64),
                }
            }
            let max = |v: &[f64]| v.iter().copied().fold(f64::NAN, f64::max);
            out.push(format!(
                "  {{\"scene\": \"{name}\", \"sampler\": \"{sampler}\", \"budget\": {budget}, \
                 \"runs\": {RUNS}, \"found\": {ok}, \"ms_median\": {:.1}, \"ms_max\": {:.1}, \
                 \"samples_median\": {}, \"samples_max\": {}, \"exact_queries_median\": {}, \
                 \"gates_median\": {}, \"poses_median\": {}}}",
                median(ms.clone()),
                max(&ms),
                median(samples.clone()),
                max(&samples),
                median(exact.clone()),
                median(gates.clone()),
                median(poses.clone()),
            ));
        }
    }
    println!("[\n{}\n]", out.join(",\n"));
}
