//! Certification benchmarks printed as JSON (targets, not tests). Run with
//! `cargo run --release --example bench_certify` (add `-- --quick` for a short run).
//!
//! For 300-pose motions near obstacles: milliseconds per `certify_motion` (best of a few
//! runs), distance queries (total and per knot interval), and tightness — the certified lower
//! bound against the minimum over a dense sampling of the interpolant (`dense` sub-steps per
//! interval, exact queries; an upper bound on the true minimum) — for step fractions
//! f = 1, 0.5, 0.25.
//!
//! Cases: a box among six pillars (meshes built in code; CMD and VMD motions), a box through
//! a gap between two pillars (~3 cm to spare on each side), and, when the
//! meshes in `../shared/meshes/` (or `VARMOTION_MESHES`) are present, the Stanford bunny
//! (0.6 m) weaving between three fandisks (0.6 m).

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};
use varmotion::obstacles::{CertifyBudget, Scene, certify_motion};

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

fn box_mesh(a: f64, b: f64, c: f64, center: [f64; 3]) -> Mesh {
    varmotion::shapes::box_mesh([a, b, c], center, 1)
}

/// An OBJ file through the library's reader (`None` when absent or unreadable).
fn read_obj(path: &Path) -> Option<Mesh> {
    let m = varmotion::io::read_mesh(path).ok()?;
    Some((m.vertices, m.triangles))
}

/// Centers the mesh's box at `center` and scales its largest extent to `size`.
fn placed(mut m: Mesh, size: f64, center: [f64; 3]) -> Mesh {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.0 {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let extent = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    for p in &mut m.0 {
        for i in 0..3 {
            p[i] = (p[i] - 0.5 * (lo[i] + hi[i])) * size / extent + center[i];
        }
    }
    m
}

fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let q =
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
    [q.w, q.i, q.j, q.k]
}

fn rot(q: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// Dense minimum over `substeps` per knot interval (exact queries).
fn dense_min(scene: &Scene, motion: &Motion, substeps: usize) -> f64 {
    let mut t: Vec<f64> = motion.times().to_vec();
    if let Some(e) = motion.period_end() {
        t.push(e);
    }
    let mut best = f64::INFINITY;
    for w in t.windows(2) {
        for k in 0..substeps {
            let s = w[0] + (w[1] - w[0]) * k as f64 / substeps as f64;
            let (q, tr) = motion.sample(s).unwrap();
            let d = scene.body_distance(motion.body(), &rot(&q), &Vector3::from(tr), best);
            if d.exact {
                best = best.min(d.distance);
            }
        }
    }
    let last = *t.last().unwrap();
    let (q, tr) = motion.sample(last).unwrap();
    best.min(
        scene
            .body_distance(motion.body(), &rot(&q), &Vector3::from(tr), best)
            .distance,
    )
}

fn case(
    name: &str,
    scene: &Scene,
    motion: &Motion,
    clearance: f64,
    dense: usize,
    reps: usize,
) -> String {
    let start = Instant::now();
    let truth = dense_min(scene, motion, dense);
    let dense_ms = start.elapsed().as_secs_f64() * 1e3;
    let intervals = motion.pose_count() - usize::from(!motion.cyclic());
    let mut rows = Vec::new();
    for f in [1.0, 0.5, 0.25] {
        let budget = CertifyBudget {
            step_fraction: f,
            ..Default::default()
        };
        let mut best = f64::INFINITY;
        let mut c = None;
        for _ in 0..reps {
            let t = Instant::now();
            let r = certify_motion(scene, motion, clearance, &budget).unwrap();
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            c = Some(r);
        }
        let c = c.unwrap();
        rows.push(format!(
            "{{\"step_fraction\": {f}, \"certified\": {}, \"ms\": {best:.3}, \"queries\": {}, \
             \"queries_per_interval\": {:.3}, \"lower_bound\": {:.6}, \"min_sampled\": {:.6}, \
             \"tightness\": {:.4}, \"failed_intervals\": {}}}",
            c.certified,
            c.distance_queries,
            c.distance_queries as f64 / intervals as f64,
            c.min_distance_lower_bound,
            c.min_sampled_distance,
            (c.min_distance_lower_bound - clearance) / (truth - clearance),
            c.failed.len()
        ));
    }
    format!(
        "\"{name}\": {{\"poses\": {}, \"intervals\": {intervals}, \"body_triangles\": {}, \
         \"clearance\": {clearance}, \"dense_min\": {truth:.6}, \"dense_substeps\": {dense}, \
         \"dense_ms\": {dense_ms:.1},\n    \"runs\": [\n      {}\n    ]}}",
        motion.pose_count(),
        match motion.body().shape() {
            varmotion::obstacles::BodyShape::Mesh(m) => m.triangle_count(),
            varmotion::obstacles::BodyShape::Points(p) => p.point_count(),
        },
        rows.join(",\n      ")
    )
}

fn solve_motion(body: &Body, q: &[[f64; 4]], t: &[[f64; 3]], method: Method) -> Motion {
    let opts = SolveOptions {
        method,
        sample_count: Some(300),
        ..Default::default()
    };
    solve(body, q, t, None, &opts, &mut |_| true).unwrap()
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (dense, reps) = if quick { (10, 1) } else { (50, 5) };
    let mut parts = Vec::new();

    // A box weaving between two rows of pillars, turning as it goes.
    let bm = box_mesh(0.25, 0.12, 0.06, [0.0; 3]);
    let body = Body::from_mesh(&bm.0, &bm.1).unwrap();
    let mut scene = Scene::new();
    for i in 0..3 {
        for j in 0..2 {
            let p = box_mesh(
                0.15,
                0.15,
                2.0,
                [1.0 + 1.2 * i as f64, -0.55 + 1.1 * j as f64, 0.0],
            );
            scene.add_obstacle(&p.0, &p.1).unwrap();
        }
    }
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([0.0, 0.0, 1.0], 0.8),
        quat([0.2, 0.1, 1.0], 1.6),
        quat([0.0, 0.3, 1.0], 2.4),
        quat([0.0, 0.0, 1.0], 3.0),
    ];
    let t = vec![
        [0.0, 0.0, 0.0],
        [1.6, 0.0, 0.1],
        [2.8, 0.05, -0.1],
        [4.0, -0.05, 0.0],
        [5.0, 0.0, 0.0],
    ];
    for method in [Method::Cmd, Method::Vmd] {
        let m = solve_motion(&body, &q, &t, method);
        let name = format!("box_among_pillars_{method:?}").to_lowercase();
        parts.push(case(&name, &scene, &m, 0.0, dense, reps));
        parts.push(case(
            &format!("{name}_clearance_0.02"),
            &scene,
            &m,
            0.02,
            dense,
            reps,
        ));
    }

    // Through a gap between two pillars, a few centimetres to spare on each side.
    let mut scene = Scene::new();
    for y in [-0.30, 0.30] {
        let p = box_mesh(0.15, 0.15, 2.0, [2.5, y, 0.0]);
        scene.add_obstacle(&p.0, &p.1).unwrap();
    }
    let q: Vec<[f64; 4]> = (0..5)
        .map(|k| quat([1.0, 0.0, 0.0], 0.05 * (k % 2) as f64))
        .collect();
    let t: Vec<[f64; 3]> = (0..5).map(|k| [1.25 * k as f64, 0.0, 0.0]).collect();
    let m = solve_motion(&body, &q, &t, Method::Vmd);
    parts.push(case("box_through_gap_vmd", &scene, &m, 0.0, dense, reps));
    parts.push(case(
        "box_through_gap_vmd_clearance_0.02",
        &scene,
        &m,
        0.02,
        dense,
        reps,
    ));

    // The bunny weaving between fandisks.
    let dir = std::env::var_os("VARMOTION_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    match (
        read_obj(&dir.join("stanford_bunny_holes_filled.obj")),
        read_obj(&dir.join("fandisk.obj")),
    ) {
        (Some(b), Some(f)) => {
            let b = placed(b, 0.6, [0.0; 3]);
            let body = Body::from_mesh(&b.0, &b.1).unwrap();
            let mut scene = Scene::new();
            for (k, y) in [0.75, -0.75, 0.75].iter().enumerate() {
                let o = placed(f.clone(), 0.6, [1.2 * (k + 1) as f64, *y, 0.0]);
                scene.add_obstacle(&o.0, &o.1).unwrap();
            }
            let q: Vec<[f64; 4]> = (0..5)
                .map(|k| quat([0.1, 0.2, 1.0], 0.7 * k as f64))
                .collect();
            let t: Vec<[f64; 3]> = (0..5)
                .map(|k| [1.2 * k as f64, if k % 2 == 1 { -0.1 } else { 0.1 }, 0.0])
                .collect();
            for (k, (qq, tt)) in q.iter().zip(&t).enumerate() {
                let d = scene.body_distance(&body, &rot(qq), &Vector3::from(*tt), f64::INFINITY);
                assert!(d.distance > 0.0, "bunny key {k} collides ({})", d.distance);
            }
            let m = solve_motion(&body, &q, &t, Method::Vmd);
            parts.push(case(
                "bunny_among_fandisks_vmd",
                &scene,
                &m,
                0.0,
                dense,
                reps,
            ));
        }
        _ => parts.push("\"bunny_among_fandisks_vmd\": \"skipped: meshes not found\"".into()),
    }
    println!("{{\n  {}\n}}", parts.join(",\n  "));
}
