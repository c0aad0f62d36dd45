//! Obstacle-method benchmarks printed as JSON (targets, not tests). Run with
//! `cargo run --release --example bench_obstacles`.
//!
//! Scene (issue 4's benchmark): a 5120-triangle body (an ellipsoidal icosphere, 0.5 × 0.3 ×
//! 0.2 m) among 20 obstacles of 1280 triangles each (icospheres of radius 0.25–0.4 m, bumped)
//! scattered over a 6 × 3 × 2 m region between four keys. Reported:
//!
//! - `fast_path`: `DistanceField::body_bound` per pose (128-cell grid) at random poses within
//!   1 m of the obstacles and far away, the fraction it decides, its error bound, and the
//!   exact `Scene::body_distance` per pose for comparison;
//! - `field_build`: the 128-cell grid;
//! - `enclosing_ball`: VMDPO I end to end (`solve_in_scene`, 300 output poses, clearance
//!   0.05 m) with the time split into distance work (queries, grid, geodesics, checks and the
//!   certificate) and the rest (optimisation, CMD, projection);
//! - `point_path`: VCDPO for a point through the same scene.
//!
//! Every time is the best of 3 runs (median for per-pose numbers over 2000 poses).

use std::time::Instant;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;
use varmotion::motion::SolveOptions;
use varmotion::obstacles::vcdpo::{PathOptions, curve_among_obstacles};
use varmotion::obstacles::{DistanceField, Scene, SceneMethod, SceneOptions, solve_in_scene};
use varmotion::optimize::EnergyKind;

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// Icosphere with `4^k · 20` triangles, scaled per axis and bumped.
fn icosphere(k: u32, scale: [f64; 3], center: [f64; 3], bump: f64) -> Mesh {
    varmotion::shapes::icosphere(scale, center, k, |d| {
        1.0 + bump * (3.0 * d.x).sin() * (2.0 * d.y).cos()
    })
}

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    fn rotation(&mut self) -> Matrix3<f64> {
        let axis = Vector3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        );
        UnitQuaternion::from_scaled_axis(axis.normalize() * self.range(0.0, 3.1))
            .to_rotation_matrix()
            .into_inner()
    }
}

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t0 = Instant::now();
        let r = f();
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("one run"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let (bv, bt) = icosphere(4, [0.5, 0.3, 0.2], [0.0; 3], 0.0);
    let body = Body::from_mesh(&bv, &bt).expect("body");
    let mut rng = Rng(5);
    let mut scene = Scene::new();
    let mut centers = Vec::new();
    while centers.len() < 20 {
        let c = Vector3::new(
            rng.range(-2.5, 2.5),
            rng.range(-1.5, 1.5),
            rng.range(-1.0, 1.0),
        );
        let r = rng.range(0.25, 0.4);
        if centers
            .iter()
            .any(|(d, s): &(Vector3<f64>, f64)| (d - c).norm() < r + s + 0.3)
        {
            continue;
        }
        let (v, t) = icosphere(3, [r, r, r], c.into(), 0.1);
        scene.add_obstacle(&v, &t).expect("obstacle");
        centers.push((c, r));
    }
    let clearance = 0.05;
    let radius = body.mass_properties().bounding_radius;

    // The 128-cell field and the fast path.
    let (build_s, field) = best_of(3, || {
        DistanceField::build(&scene, clearance, radius, 128, &[]).expect("field")
    });
    let mut near = Vec::new();
    let mut far = Vec::new();
    while near.len() < 2000 {
        let r = rng.rotation();
        let t = Vector3::new(
            rng.range(-3.0, 3.0),
            rng.range(-2.0, 2.0),
            rng.range(-1.5, 1.5),
        );
        let d = scene.body_distance(&body, &r, &t, 1.0).distance;
        if d > 0.0 && d < 1.0 {
            near.push((r, t));
        }
    }
    for _ in 0..2000 {
        let r = rng.rotation();
        far.push((r, Vector3::new(rng.range(-3.0, 3.0), 0.0, 4.0)));
    }
    let per_pose = |poses: &[(Matrix3<f64>, Vector3<f64>)], exact: bool| -> (f64, f64) {
        let mut times = Vec::new();
        let mut decided = 0usize;
        for (r, t) in poses {
            let t0 = Instant::now();
            if exact {
                std::hint::black_box(scene.body_distance(&body, r, t, f64::INFINITY));
            } else {
                let b = field.body_bound(&scene, &body, r, t, clearance);
                decided += b.decided as usize;
            }
            times.push(t0.elapsed().as_secs_f64() * 1e6);
        }
        (median(times), decided as f64 / poses.len() as f64)
    };
    let (fast_near, dec_near) = per_pose(&near, false);
    let (fast_far, dec_far) = per_pose(&far, false);
    let (exact_near, _) = per_pose(&near, true);
    let (exact_far, _) = per_pose(&far, true);

    // VMDPO I end to end.
    let q = [
        UnitQuaternion::identity(),
        UnitQuaternion::from_euler_angles(0.3, 1.0, 0.2),
        UnitQuaternion::from_euler_angles(1.2, -0.4, 0.8),
        UnitQuaternion::from_euler_angles(0.0, 0.3, 2.0),
    ];
    let quats: Vec<[f64; 4]> = q.iter().map(|u| [u.w, u.i, u.j, u.k]).collect();
    let trans = vec![
        [-4.0, 0.0, 0.0],
        [-1.2, 2.3, 0.3],
        [1.2, -2.3, -0.3],
        [4.0, 0.0, 0.0],
    ];
    let opts = SolveOptions {
        sample_count: Some(300),
        ..Default::default()
    };
    let so = SceneOptions {
        method: SceneMethod::EnclosingBall,
        clearance,
        ..Default::default()
    };
    let (ball_s, (m, r)) = best_of(3, || {
        solve_in_scene(&body, &scene, &quats, &trans, None, &opts, &so, &mut |_| {
            true
        })
        .expect("enclosing ball")
    });
    let ball = r.ball.as_ref().expect("ball report");

    // VCDPO for a point.
    let pts = [
        [-4.0, 0.0, 0.0],
        [-1.2, 2.3, 0.3],
        [1.2, -2.3, -0.3],
        [4.0, 0.0, 0.0],
    ];
    let popts = PathOptions {
        clearance,
        ..Default::default()
    };
    let (path_s, path) = best_of(3, || {
        curve_among_obstacles(
            &scene,
            &pts,
            None,
            EnergyKind::E2,
            false,
            Some(300),
            &popts,
            &mut |_, _| true,
        )
        .expect("point path")
    });

    if std::env::var("BENCH_DEBUG").is_ok() {
        let mut last = (0.0, 0usize);
        let mut rounds = Vec::new();
        curve_among_obstacles(
            &scene,
            &pts,
            None,
            EnergyKind::E2,
            false,
            Some(300),
            &popts,
            &mut |_info, rho| {
                if rho != last.0 {
                    rounds.push((last.0, last.1));
                    last = (rho, 0);
                }
                last.1 += 1;
                true
            },
        )
        .expect("point path");
        rounds.push(last);
        eprintln!("rounds (rho, iterates): {rounds:?}");
    }
    println!("{{");
    println!(
        "  \"scene\": {{\"body_triangles\": {}, \"obstacles\": 20, \"obstacle_triangles\": {}}},",
        bt.len(),
        scene.obstacle(0).map_or(0, |o| o.triangle_count())
    );
    println!(
        "  \"field_build\": {{\"cells\": 128, \"dims\": {:?}, \"seconds\": {build_s:.4}, \"error_bound\": {:.5}}},",
        field.dims(),
        field.error_bound()
    );
    println!(
        "  \"fast_path\": {{\"near_us_per_pose\": {fast_near:.2}, \"near_decided\": {dec_near:.3}, \
         \"far_us_per_pose\": {fast_far:.2}, \"far_decided\": {dec_far:.3}, \
         \"exact_near_us_per_pose\": {exact_near:.1}, \"exact_far_us_per_pose\": {exact_far:.1}, \
         \"threshold\": {clearance}}},"
    );
    println!(
        "  \"enclosing_ball\": {{\"poses\": {}, \"seconds\": {ball_s:.4}, \"distance_seconds\": {:.4}, \
         \"other_seconds\": {:.4}, \"path_iterations\": {}, \"path_rounds\": {}, \
         \"geodesic_intervals\": {}, \"exact_point_queries\": {}, \"e2_unconstrained\": {:.6}, \
         \"e2\": {:.6}, \"min_clearance\": {:.4}, \"certified\": {}, \"certified_clearance\": {:.4}}},",
        m.pose_count(),
        r.distance_seconds,
        m.report().seconds - r.distance_seconds,
        ball.path.iterations,
        ball.path.rounds,
        ball.path.geodesic_intervals,
        ball.path.exact_queries,
        r.energy_unconstrained,
        m.report().energy_final,
        r.clearance.min_distance,
        r.certified,
        r.certified_distance
    );
    println!(
        "  \"point_path\": {{\"points\": {}, \"seconds\": {path_s:.4}, \"distance_seconds\": {:.4}, \
         \"iterations\": {}, \"rounds\": {}, \"e2_unconstrained\": {:.6}, \"e2\": {:.6}, \
         \"certified\": {}}}",
        path.points.len(),
        path.report.distance_seconds,
        path.report.iterations,
        path.report.rounds,
        path.report.energy_unconstrained,
        path.report.energy_final,
        path.report.certified
    );
    println!("}}");
}
