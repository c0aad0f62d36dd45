//! Distance-engine benchmarks printed as JSON (targets, not tests). Run with
//! `cargo run --release --example bench_distance` (add `-- --quick` for a short run).
//!
//! Needs the meshes in `../shared/meshes/` (or the directory in `VARMOTION_MESHES`); cases
//! whose files are absent are reported as skipped.
//!
//! - bunny (`stanford_bunny_holes_filled.obj`, scaled to 1.5 m) as the body against fandisk
//!   (`fandisk.obj`, scaled to 0.5 m) as the obstacle;
//! - the Franka gripper (`franka_gripper_open.obj`, as is: ~0.2 m) against the rocker arm
//!   (`rocker_arm.obj`, as is: ~1 m).
//!
//! For each pair: random rotations and directions, the body placed along the direction at a
//! target gap from touching (1e-4 m) to far (1 m), log-uniformly, found by bisection on the
//! distance itself; then every query is timed (best of a few repetitions) and the medians,
//! 90th percentiles and maxima are reported with the distribution of the distances. Also:
//! overlapping poses, far poses (culled by the bounding sphere), point queries, and parry's
//! own TriMesh–TriMesh `query::distance` on three poses for comparison.

use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;
use varmotion::obstacles::Scene;

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// A minimal OBJ reader: `v x y z` and `f i j k` lines (1-based, `i/...` forms accepted);
/// polygons are fanned into triangles.
fn read_obj(path: &Path) -> Option<Mesh> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).filter_map(|s| s.parse().ok()).collect();
                if c.len() == 3 {
                    v.push([c[0], c[1], c[2]]);
                }
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .filter_map(|s| s.split('/').next()?.parse::<i64>().ok())
                    .map(|i| if i < 0 { v.len() as i64 + i } else { i - 1 } as u32)
                    .collect();
                for k in 1..idx.len().saturating_sub(1) {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Some((v, f))
}

/// Centers the mesh's box at the origin and scales its largest extent to `size` (or keeps the
/// scale when `size` is `None`).
fn normalize(mut m: Mesh, size: Option<f64>) -> Mesh {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &m.0 {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let extent = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let s = size.map_or(1.0, |size| size / extent);
    for p in &mut m.0 {
        for i in 0..3 {
            p[i] = (p[i] - 0.5 * (lo[i] + hi[i])) * s;
        }
    }
    m
}

fn parry_mesh(m: &Mesh) -> parry3d_f64::shape::TriMesh {
    let v =
        m.0.iter()
            .map(|p| parry3d_f64::math::Vector::new(p[0], p[1], p[2]))
            .collect();
    parry3d_f64::shape::TriMesh::new(v, m.1.clone()).expect("parry mesh")
}

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn rotation(&mut self) -> Matrix3<f64> {
        let (u1, u2, u3) = (self.uniform(), self.uniform(), self.uniform());
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
            b * (tau * u3).cos(),
        ))
        .to_rotation_matrix()
        .into_inner()
    }
    fn direction(&mut self) -> Vector3<f64> {
        let z = 2.0 * self.uniform() - 1.0;
        let phi = std::f64::consts::TAU * self.uniform();
        let s = (1.0 - z * z).sqrt();
        Vector3::new(s * phi.cos(), s * phi.sin(), z)
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// Times `f` (best of `reps` runs) in microseconds.
fn time_us(reps: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let mut best = f64::INFINITY;
    let mut value = 0.0;
    for _ in 0..reps {
        let t = Instant::now();
        value = std::hint::black_box(f());
        best = best.min(t.elapsed().as_secs_f64() * 1e6);
    }
    (best, value)
}

/// The pose of the body along `dir` at signed distance ≈ `gap` from the scene (bisection on
/// the translation's length; the body starts at the origin, overlapping).
fn place(
    scene: &Scene,
    body: &Body,
    r: &Matrix3<f64>,
    dir: &Vector3<f64>,
    gap: f64,
) -> Vector3<f64> {
    let d = |s: f64| {
        scene
            .body_distance(body, r, &(dir * s), f64::INFINITY)
            .distance
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while d(hi) < gap {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if d(mid) < gap {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    dir * hi
}

fn json_stats(name: &str, v: &[f64]) -> String {
    let s = sorted(v.to_vec());
    format!(
        "\"{name}\": {{\"median\": {:.3}, \"p10\": {:.3}, \"p90\": {:.3}, \"max\": {:.3}}}",
        quantile(&s, 0.5),
        quantile(&s, 0.1),
        quantile(&s, 0.9),
        quantile(&s, 1.0)
    )
}

/// A body–obstacle pair of mesh files with their sizes (largest extent; `None`: as is).
struct Case {
    name: &'static str,
    body_file: &'static str,
    body_size: Option<f64>,
    obstacle_file: &'static str,
    obstacle_size: Option<f64>,
    target_us: f64,
}

fn pair_case(case: &Case, dir: &Path, poses: usize, reps: usize) -> String {
    let Case {
        name,
        body_file,
        body_size,
        obstacle_file,
        obstacle_size,
        target_us,
    } = *case;
    let (Some(bm), Some(om)) = (
        read_obj(&dir.join(body_file)),
        read_obj(&dir.join(obstacle_file)),
    ) else {
        return format!(
            "\"{name}\": {{\"skipped\": \"{} or {} not found in {}\"}}",
            body_file,
            obstacle_file,
            dir.display()
        );
    };
    let bm = normalize(bm, body_size);
    let om = normalize(om, obstacle_size);
    let t0 = Instant::now();
    let body = Body::from_mesh(&bm.0, &bm.1).expect("body mesh");
    let body_build = t0.elapsed().as_secs_f64();
    let mut scene = Scene::new();
    let t0 = Instant::now();
    scene.add_obstacle(&om.0, &om.1).expect("obstacle mesh");
    let obstacle_build = t0.elapsed().as_secs_f64();

    let mut rng = Rng(42);
    let mut times = Vec::new();
    let mut dists = Vec::new();
    for _ in 0..poses {
        let r = rng.rotation();
        let u = rng.direction();
        // Gap log-uniform in [1e-4, 1] m.
        let gap = 10f64.powf(-4.0 + 4.0 * rng.uniform());
        let t = place(&scene, &body, &r, &u, gap);
        let (us, d) = time_us(reps, || {
            scene.body_distance(&body, &r, &t, f64::INFINITY).distance
        });
        times.push(us);
        dists.push(d);
    }
    // Overlapping poses: the body pushed 1 mm to 5 cm past touching.
    let mut pen_times = Vec::new();
    let mut pen_dists = Vec::new();
    for _ in 0..(poses / 4).max(4) {
        let r = rng.rotation();
        let u = rng.direction();
        let t = place(&scene, &body, &r, &u, 0.0);
        let push = 10f64.powf(-3.0 + 1.7 * rng.uniform());
        let t = t - u * push;
        let (us, d) = time_us(reps.min(3), || {
            scene.body_distance(&body, &r, &t, f64::INFINITY).distance
        });
        pen_times.push(us);
        pen_dists.push(d);
    }
    // Far poses: bounding spheres apart (culled).
    let radius = body.mass_properties().bounding_radius;
    let mut far_times = Vec::new();
    for _ in 0..poses.min(200) {
        let r = rng.rotation();
        let t = rng.direction() * (radius + 5.0);
        let (us, _) = time_us(reps, || scene.body_distance(&body, &r, &t, 1.0).distance);
        far_times.push(us);
    }
    let ds = sorted(dists.clone());
    let med = quantile(&sorted(times.clone()), 0.5);
    // Query times by distance decade.
    let mut buckets = Vec::new();
    for (lo, hi) in [(0.0, 1e-3), (1e-3, 1e-2), (1e-2, 1e-1), (1e-1, 1e1)] {
        let tb: Vec<f64> = times
            .iter()
            .zip(&dists)
            .filter(|&(_, &d)| d >= lo && d < hi)
            .map(|(&t, _)| t)
            .collect();
        let s = sorted(tb);
        if s.is_empty() {
            continue;
        }
        buckets.push(format!(
            "{{\"distance_m\": [{lo:e}, {hi:e}], \"poses\": {}, \"median_us\": {:.3}, \"p90_us\": {:.3}}}",
            s.len(),
            quantile(&s, 0.5),
            quantile(&s, 0.9)
        ));
    }
    // parry's composite-composite TriMesh distance on a few of the same kind of poses, for
    // comparison (the engine's value must agree).
    let parry_body = parry_mesh(&bm);
    let parry_obstacle = parry_mesh(&om);
    let mut parry_us = Vec::new();
    let mut worst_gap: f64 = 0.0;
    for i in 0..3 {
        let r = rng.rotation();
        let u = rng.direction();
        let t = place(&scene, &body, &r, &u, 10f64.powi(-i - 1));
        let q = UnitQuaternion::from_matrix(&r);
        let pose = parry3d_f64::math::Pose::from_parts(
            parry3d_f64::math::Vector::new(t.x, t.y, t.z),
            parry3d_f64::glamx::DQuat::from_xyzw(q.i, q.j, q.k, q.w),
        );
        let start = Instant::now();
        let pd = parry3d_f64::query::distance(
            &pose,
            &parry_body,
            &parry3d_f64::math::Pose::identity(),
            &parry_obstacle,
        )
        .expect("parry distance")
        .distance;
        parry_us.push(start.elapsed().as_secs_f64() * 1e6);
        let ours = scene.body_distance(&body, &r, &t, f64::INFINITY).distance;
        worst_gap = worst_gap.max((pd - ours).abs());
    }
    format!(
        "\"{name}\": {{\"body_triangles\": {}, \"obstacle_triangles\": {}, \
         \"body_build_s\": {body_build:.4}, \"obstacle_build_s\": {obstacle_build:.4}, \
         \"poses\": {}, {}, \"target_median_us\": {target_us}, \"meets_target\": {}, \
         \"distance_m\": {{\"min\": {:.3e}, \"p10\": {:.3e}, \"median\": {:.3e}, \"p90\": {:.3e}, \"max\": {:.3e}}}, \
         \"overlapping\": {{\"poses\": {}, {}, \"signed_distance_median_m\": {:.3e}, \"all_negative\": {}}}, \
         \"far_culled\": {{\"poses\": {}, {}}}, \"by_distance\": [{}], \
         \"parry_trimesh_distance\": {{\"poses\": 3, \"median_us\": {:.0}, \"largest_difference_m\": {:.1e}}}}}",
        bm.1.len(),
        om.1.len(),
        times.len(),
        json_stats("query_us", &times),
        med <= target_us,
        quantile(&ds, 0.0),
        quantile(&ds, 0.1),
        quantile(&ds, 0.5),
        quantile(&ds, 0.9),
        quantile(&ds, 1.0),
        pen_times.len(),
        json_stats("query_us", &pen_times),
        quantile(&sorted(pen_dists.clone()), 0.5),
        pen_dists.iter().all(|&d| d < 0.0),
        far_times.len(),
        json_stats("query_us", &far_times),
        buckets.join(", "),
        quantile(&sorted(parry_us), 0.5),
        worst_gap,
    )
}

fn point_case(dir: &Path, poses: usize) -> String {
    let Some(om) = read_obj(&dir.join("fandisk.obj")) else {
        return "\"point_fandisk\": {\"skipped\": \"fandisk.obj not found\"}".into();
    };
    let om = normalize(om, Some(0.5));
    let mut scene = Scene::new();
    scene.add_obstacle(&om.0, &om.1).expect("obstacle");
    let mut rng = Rng(5);
    let mut times = Vec::new();
    for _ in 0..poses {
        let p = rng.direction() * (0.4 * rng.uniform());
        let (us, _) = time_us(5, || scene.point_distance(&p, f64::INFINITY).distance);
        times.push(us);
    }
    format!(
        "\"point_fandisk\": {{\"points\": {}, {}}}",
        times.len(),
        json_stats("query_us", &times)
    )
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let dir = std::env::var_os("VARMOTION_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    let (poses, reps) = if quick { (40, 3) } else { (400, 5) };
    let mut parts = vec![format!("\"meshes\": \"{}\"", dir.display())];
    let cases = [
        Case {
            name: "bunny_vs_fandisk",
            body_file: "stanford_bunny_holes_filled.obj",
            body_size: Some(1.5),
            obstacle_file: "fandisk.obj",
            obstacle_size: Some(0.5),
            target_us: 500.0,
        },
        Case {
            name: "gripper_vs_rocker_arm",
            body_file: "franka_gripper_open.obj",
            body_size: None,
            obstacle_file: "rocker_arm.obj",
            obstacle_size: None,
            target_us: 200.0,
        },
    ];
    for case in &cases {
        parts.push(pair_case(case, &dir, poses, reps));
    }
    parts.push(point_case(&dir, poses));
    println!("{{\n  {}\n}}", parts.join(",\n  "));
}
