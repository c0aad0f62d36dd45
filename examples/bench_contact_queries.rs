//! The exact body–scene distance at poses a clearance from contact, the query that dominates
//! the full-shape method with fine meshes, printed as JSON (a measurement, not a test).
//! Run with `cargo run --release --example bench_contact_queries [-- --poses N --runs R]`.
//!
//! Scene: one pillar 0.4 × 0.4 × 3 m with 14 × 14 quads per face (2352 triangles) and the
//! box body 0.7 × 0.3 × 0.2 m with 64 × 64 quads per face (49 152 triangles) of
//! `bench_full_shape`, its long axis vertical, in three families of poses: a face, an edge
//! or a corner toward the pillar's face x = 0.2, each tilted by a small random rotation
//! (1e-3..1e-2 rad) and moved along x so that the distance is the clearance 0.05 plus
//! 0..1e-3 (what the projections' Newton steps meet). Per family: the exact queries'
//! median microseconds (best of `--runs` passes over all poses), queries whose answer was
//! exact, and the mean distance. When `../shared/meshes` (or `VARMOTION_MESHES`) has the
//! Stanford bunny (holes filled, ~70k triangles, scaled to 0.7 m), a fourth family puts it
//! at the clearance in random orientations. Deterministic poses; for small differences between builds
//! count instructions instead (`valgrind --tool=callgrind`), this machine's seconds are
//! noisy.

#[path = "common/shared_meshes.rs"]
mod shared_meshes;

use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use varmotion::kinematics::Body;
use varmotion::obstacles::Scene;
use varmotion::shapes::box_mesh;

const CLEARANCE: f64 = 0.05;

/// Body poses (rotation, translation: body → world).
type Poses = Vec<(Matrix3<f64>, Vector3<f64>)>;

/// A small deterministic generator (xorshift) in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn rotation(axis: [f64; 3], angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::from(axis)), angle).into_inner()
}

/// Poses of one family: `base` then a random small tilt, placed at the clearance + 0..1e-3.
fn poses(scene: &Scene, body: &Body, base: Matrix3<f64>, count: usize, rng: &mut Rng) -> Poses {
    (0..count)
        .map(|_| {
            let axis = [rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5];
            let tilt = 1e-3 * (10f64).powf(rng.next());
            let r = rotation(axis, tilt) * base;
            let mut t = Vector3::new(1.0, 0.2 * (rng.next() - 0.5), 0.5 * (rng.next() - 0.5));
            // Two Newton steps along x put the distance at the target (the pillar face is
            // flat, so the first is exact up to rounding).
            let target = CLEARANCE + 1e-3 * rng.next();
            for _ in 0..2 {
                let d = scene.body_distance(body, &r, &t, f64::INFINITY).distance;
                t.x += target - d;
            }
            (r, t)
        })
        .collect()
}

/// The Stanford bunny scaled to 0.7 m, if the shared meshes are there.
fn bunny() -> Option<Body> {
    let (v, t) = shared_meshes::bunny(0.7)?;
    Body::from_mesh(&v, &t).ok()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let count = arg("--poses", 100);
    let runs = arg("--runs", 3).max(1);
    let (bv, bt) = box_mesh([0.35, 0.15, 0.1], [0.0; 3], 64);
    let body = Body::from_mesh(&bv, &bt).expect("body");
    let (pv, pt) = box_mesh([0.2, 0.2, 1.5], [0.0; 3], 14);
    let mut scene = Scene::new();
    scene.add_obstacle(&pv, &pt).expect("pillar");
    // Body x (long) → world z; body z → world −x: the body's +z face looks at the pillar.
    let upright = Matrix3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    let families = [
        ("face", upright),
        ("edge", rotation([0.0, 0.0, 1.0], 0.5) * upright),
        (
            "corner",
            rotation([0.0, 1.0, 0.0], 0.35) * rotation([0.0, 0.0, 1.0], 0.5) * upright,
        ),
    ];
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut sets: Vec<(&str, &Body, Poses)> = Vec::new();
    for (name, base) in families {
        sets.push((name, &body, poses(&scene, &body, base, count, &mut rng)));
    }
    let bunny = bunny();
    if let Some(b) = bunny.as_ref() {
        // Random orientations (tilts of up to π about random axes).
        let ps = (0..count)
            .flat_map(|_| {
                let axis = [rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5];
                let base = rotation(axis, std::f64::consts::PI * rng.next());
                poses(&scene, b, base, 1, &mut rng)
            })
            .collect();
        sets.push(("bunny", b, ps));
    }
    let mut out = Vec::new();
    for (name, body, ps) in sets {
        let mut best: Option<Vec<f64>> = None;
        let (mut exact, mut sum) = (0usize, 0.0);
        for _ in 0..runs {
            let mut micros = Vec::with_capacity(ps.len());
            exact = 0;
            sum = 0.0;
            for (r, t) in &ps {
                let start = Instant::now();
                let d = scene.body_distance(body, r, t, CLEARANCE + 0.01);
                micros.push(start.elapsed().as_secs_f64() * 1e6);
                if d.exact {
                    exact += 1;
                    sum += d.distance;
                }
            }
            micros.sort_by(f64::total_cmp);
            if best
                .as_ref()
                .is_none_or(|b| micros[micros.len() / 2] < b[b.len() / 2])
            {
                best = Some(micros);
            }
        }
        let m = best.expect("one run");
        out.push(format!(
            "  \"{name}\": {{\"poses\": {}, \"exact\": {exact}, \"mean_distance\": {:.6}, \
             \"median_us\": {:.1}, \"p90_us\": {:.1}}}",
            ps.len(),
            sum / exact.max(1) as f64,
            m[m.len() / 2],
            m[m.len() * 9 / 10],
        ));
    }
    println!(
        "{{\n  \"body_triangles\": {}, \"obstacle_triangles\": {},\n{}\n}}",
        bt.len(),
        pt.len(),
        out.join(",\n")
    );
}
