//! VMDPO I (Alg. 7, the enclosing-ball method) and the automatic method, checked with an
//! independent distance computation: parry's GJK distance between the convex hulls of the
//! posed body box and each obstacle box (every mesh here is a box, so the hulls are the
//! solids; GJK reports 0 for overlapping solids).

mod common;

use common::{box_mesh, quat, rot};
use nalgebra::Vector3;
use parry3d_f64::math::{Pose as PPose, Vector as PVec};
use parry3d_f64::shape::ConvexPolyhedron;
use varmotion::ErrorKind;
use varmotion::kinematics::Body;
use varmotion::motion::{Motion, SolveOptions, solve};
use varmotion::obstacles::{
    CLEARANCE_SUBSTEPS, MethodRan, Scene, SceneMethod, SceneOptions, SceneReport, motion_clearance,
    solve_in_scene,
};
use varmotion::optimize::IterationInfo;

type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

fn hull(points: impl Iterator<Item = Vector3<f64>>) -> ConvexPolyhedron {
    let p: Vec<PVec> = points.map(|v| PVec::new(v.x, v.y, v.z)).collect();
    ConvexPolyhedron::from_convex_hull(&p).expect("hull")
}

/// Independent body–obstacles distance (0 when overlapping) at a user pose.
fn gjk_distance(body: &Mesh, obstacles: &[ConvexPolyhedron], q: &[f64; 4], t: &[f64; 3]) -> f64 {
    let r = rot(q);
    let tv = Vector3::from(*t);
    let b = hull(body.0.iter().map(|v| r * Vector3::from(*v) + tv));
    let id = PPose::identity();
    obstacles
        .iter()
        .map(|o| {
            parry3d_f64::query::distance(&id, &b, &id, o)
                .unwrap()
                .distance
        })
        .fold(f64::INFINITY, f64::min)
}

struct Setup {
    body_mesh: Mesh,
    body: Body,
    scene: Scene,
    hulls: Vec<ConvexPolyhedron>,
    q: Vec<[f64; 4]>,
    t: Vec<[f64; 3]>,
}

fn setup(obstacles: &[Mesh], q: Vec<[f64; 4]>, t: Vec<[f64; 3]>) -> Setup {
    let body_mesh = box_mesh(0.35, 0.15, 0.1, [0.0; 3]);
    let body = Body::from_mesh(&body_mesh.0, &body_mesh.1).unwrap();
    let mut scene = Scene::new();
    let mut hulls = Vec::new();
    for o in obstacles {
        scene.add_obstacle(&o.0, &o.1).unwrap();
        hulls.push(hull(o.0.iter().map(|v| Vector3::from(*v))));
    }
    Setup {
        body_mesh,
        body,
        scene,
        hulls,
        q,
        t,
    }
}

/// A row of pillars along x between the keys; the unconstrained motion passes through them.
fn pillars() -> Setup {
    let mut obs = Vec::new();
    for k in 0..4 {
        obs.push(box_mesh(
            0.2,
            0.2,
            1.5,
            [-1.5 + 1.0 * k as f64, 0.1 * (k % 2) as f64, 0.0],
        ));
    }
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
    setup(&obs, q, t)
}

impl Setup {
    /// `solve_in_scene` through the setup's keys with `method` and `clearance`.
    fn solve(
        &self,
        opts: &SolveOptions,
        method: SceneMethod,
        clearance: f64,
        progress: &mut dyn FnMut(&IterationInfo) -> bool,
    ) -> varmotion::Result<(Motion, SceneReport)> {
        solve_in_scene(
            &self.body,
            &self.scene,
            &self.q,
            &self.t,
            None,
            opts,
            &options(method, clearance),
            progress,
        )
    }

    /// [`Setup::solve`] without progress reports.
    fn run(
        &self,
        opts: &SolveOptions,
        method: SceneMethod,
        clearance: f64,
    ) -> varmotion::Result<(Motion, SceneReport)> {
        self.solve(opts, method, clearance, &mut |_| true)
    }
}

fn options(method: SceneMethod, clearance: f64) -> SceneOptions {
    SceneOptions {
        method,
        clearance,
        ..Default::default()
    }
}

/// Smallest independent distance over the output poses and `substeps − 1` samples of the
/// interpolant between consecutive poses.
fn independent_clearance(s: &Setup, m: &Motion, substeps: usize) -> (f64, f64) {
    let mut at_poses = f64::INFINITY;
    for (q, t) in m.quaternions().iter().zip(m.translations()) {
        at_poses = at_poses.min(gjk_distance(&s.body_mesh, &s.hulls, q, t));
    }
    let mut between = f64::INFINITY;
    let times = m.times();
    for w in times.windows(2) {
        for k in 1..substeps {
            let u = w[0] + (w[1] - w[0]) * k as f64 / substeps as f64;
            let (q, t) = m.sample(u).unwrap();
            between = between.min(gjk_distance(&s.body_mesh, &s.hulls, &q, &t));
        }
    }
    (at_poses, between)
}

#[test]
fn enclosing_ball_avoids_pillars_and_interpolates_the_keys() {
    let s = pillars();
    let delta = 0.05;
    let opts = SolveOptions {
        sample_count: Some(300),
        ..Default::default()
    };
    // The unconstrained VMD motion collides with the pillars.
    let free = solve(&s.body, &s.q, &s.t, None, &opts, &mut |_| true).unwrap();
    let (free_poses, _) = independent_clearance(&s, &free, 2);
    assert!(free_poses == 0.0, "the unconstrained motion must collide");

    let mut radii = Vec::new();
    let (m, r) = s
        .solve(&opts, SceneMethod::EnclosingBall, delta, &mut |info| {
            radii.push(info.blend_radius);
            true
        })
        .unwrap();
    assert_eq!(r.method, MethodRan::EnclosingBall);
    assert_eq!(m.pose_count(), 300);
    // Independent checks at the poses and at 10 sub-steps between them.
    let (at_poses, between) = independent_clearance(&s, &m, 10);
    assert!(at_poses >= delta - 1e-9, "{at_poses}");
    assert!(between >= delta - 1e-9, "{between}");
    // The report's smallest distance is the engine's, over the same samples.
    assert!((r.clearance.min_distance - at_poses.min(between)).abs() < 1e-9);
    // The certificate is a lower bound of every sampled distance.
    assert!(r.certified);
    assert!(r.certified_distance >= delta - 1e-12);
    assert!(r.certified_distance <= at_poses.min(between) + 1e-12);
    // Keys interpolated exactly.
    assert!(m.report().keys_interpolated);
    for (k, &i) in m.key_indices().iter().enumerate() {
        for c in 0..3 {
            assert!((m.translations()[i][c] - s.t[k][c]).abs() < 1e-12);
        }
        assert!(common::angle_between(&m.quaternions()[i], &s.q[k]) < 1e-9);
    }
    // E2 next to the unconstrained one: the unconstrained VMD energy is reported and is a
    // lower bound; the obstacle costs energy.
    let ball = r.ball.as_ref().unwrap();
    assert!(
        (r.energy_unconstrained - free.report().energy_final).abs()
            <= 1e-9 * free.report().energy_final,
        "{} vs {}",
        r.energy_unconstrained,
        free.report().energy_final
    );
    assert!(m.report().energy_final > r.energy_unconstrained);
    assert!(ball.path.geodesic_intervals >= 1);
    // The blend radius shrinks over the path's iterations, then 0 for the rotations.
    let path_radii: Vec<f64> = radii.iter().copied().filter(|&x| x > 0.0).collect();
    assert!(path_radii.windows(2).all(|w| w[1] <= w[0]));
    assert!(path_radii.first().unwrap() / path_radii.last().unwrap() > 1e4);
    assert_eq!(*radii.last().unwrap(), 0.0);
    eprintln!(
        "pillars: E2 unconstrained {:.6}, enclosing ball {:.6}; clearance at poses {:.4}, \
         between {:.4}, certified {:.4}; {} path iterations in {} rounds, {:.3} s ({:.3} s \
         distance work)",
        r.energy_unconstrained,
        m.report().energy_final,
        at_poses,
        between,
        r.certified_distance,
        ball.path.iterations,
        ball.path.rounds,
        m.report().seconds,
        r.distance_seconds
    );
}

#[test]
fn far_obstacles_leave_the_unconstrained_motion_unchanged() {
    let mut s = pillars();
    // Move the pillars far below the motion.
    let mut obs = Vec::new();
    for k in 0..4 {
        obs.push(box_mesh(0.2, 0.2, 1.5, [-1.5 + k as f64, 0.0, -10.0]));
    }
    s = setup(&obs, s.q, s.t);
    let opts = SolveOptions::default();
    let free = solve(&s.body, &s.q, &s.t, None, &opts, &mut |_| true).unwrap();
    for method in [SceneMethod::EnclosingBall, SceneMethod::Auto] {
        let (m, r) = s.run(&opts, method, 0.1).unwrap();
        for (a, b) in m.translations().iter().zip(free.translations()) {
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() <= 1e-9, "{method:?}");
            }
        }
        for (a, b) in m.quaternions().iter().zip(free.quaternions()) {
            assert!(common::angle_between(a, b) <= 1e-9, "{method:?}");
        }
        let expected = if method == SceneMethod::Auto {
            MethodRan::Vmd
        } else {
            MethodRan::EnclosingBall
        };
        assert_eq!(r.method, expected);
        assert!((m.report().energy_final - free.report().energy_final).abs() < 1e-9);
    }
}

/// Where the unconstrained motion collides, auto runs the enclosing ball and refines its
/// motion by the full-shape method: certified, clear by the independent check, and not
/// higher in energy than the enclosing ball alone.
#[test]
fn auto_runs_the_obstacle_method_only_when_needed() {
    let s = pillars();
    let run = |method| s.run(&SolveOptions::default(), method, 0.02).unwrap();
    let (m, r) = run(SceneMethod::Auto);
    let (mb, rb) = run(SceneMethod::EnclosingBall);
    assert_eq!(r.method, MethodRan::FullShape);
    assert!(r.ball.is_some() && r.full_shape.is_some());
    assert!(r.certified && rb.certified);
    assert!(
        m.report().energy_final <= mb.report().energy_final,
        "auto {} > enclosing ball {}",
        m.report().energy_final,
        mb.report().energy_final
    );
    let (at_poses, between) = independent_clearance(&s, &m, 10);
    assert!(at_poses.min(between) >= 0.02 - 1e-9);
    assert!(r.clearance.min_distance >= 0.02);
}

/// Fig. 6.4: with two ways around an obstacle the initial curve takes the shorter geodesic,
/// and the result stays on that side.
#[test]
fn the_shorter_way_around_is_taken() {
    // A long block across the straight path, reaching farther to +y than to −y.
    let block = box_mesh(0.4, 2.0, 3.0, [0.0, 1.0, 0.0]);
    let q = vec![[1.0, 0.0, 0.0, 0.0]; 3];
    let t = vec![[-3.0, 0.0, 0.0], [-2.0, 0.2, 0.0], [3.0, 0.0, 0.0]];
    let s = setup(&[block], q, t);
    let (m, r) = s
        .run(&SolveOptions::default(), SceneMethod::EnclosingBall, 0.05)
        .unwrap();
    // The block spans y ∈ [−1, 3]: around −y is shorter.
    let crossing = m
        .translations()
        .iter()
        .min_by(|a, b| a[0].abs().total_cmp(&b[0].abs()))
        .unwrap();
    eprintln!("crossing x = 0 at y = {:.3}", crossing[1]);
    assert!(crossing[1] < -1.0, "went the long way: y = {}", crossing[1]);
    let (at_poses, between) = independent_clearance(&s, &m, 10);
    assert!(at_poses.min(between) >= 0.05 - 1e-9);
    assert!(r.certified);
}

#[test]
fn error_paths() {
    let s = pillars();
    let opts = SolveOptions::default();
    let run = |s: &Setup, t: &[[f64; 3]], so: SceneOptions| match solve_in_scene(
        &s.body,
        &s.scene,
        &s.q,
        t,
        None,
        &opts,
        &so,
        &mut |_| true,
    ) {
        Ok((_, r)) => Err(format!("solved with {:?}", r.method)),
        Err(e) => Ok(e),
    };
    // A key inside a pillar, a key within the margin.
    let mut t = s.t.clone();
    t[1] = [-1.5, 0.0, 0.0];
    let e = run(&s, &t, options(SceneMethod::EnclosingBall, 0.0)).unwrap();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    assert!(e.message.contains("key 1"), "{}", e.message);
    let mut t = s.t.clone();
    t[1] = [-1.5, 0.62, 0.0];
    let e = run(&s, &t, options(SceneMethod::Auto, 0.3)).unwrap();
    assert_eq!(e.kind, ErrorKind::KeyCollision, "{}", e.message);
    // Clear for the body but not for its enclosing ball (radius 0.39): the ball method
    // cannot interpolate the key. Move key 1 towards pillar 0 until the body is just clear.
    let mut y = 0.2;
    loop {
        t[1] = [-1.5, y, 0.0];
        let d = s
            .scene
            .body_distance(&s.body, &rot(&s.q[1]), &Vector3::from(t[1]), f64::INFINITY)
            .distance;
        if d > 0.01 {
            break;
        }
        y += 0.01;
    }
    let radius = s.body.mass_properties().bounding_radius;
    assert!(
        y - 0.2 < radius,
        "the test needs the ball to reach the pillar"
    );
    let e = run(&s, &t, options(SceneMethod::EnclosingBall, 0.0)).unwrap();
    assert_eq!(e.kind, ErrorKind::Infeasible, "{}", e.message);
    assert!(e.message.contains("key 1"), "{}", e.message);
    // Clearance negative or NaN.
    for c in [-0.1, f64::NAN, f64::INFINITY] {
        let e = run(&s, &s.t, options(SceneMethod::Auto, c)).unwrap();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
    }
    // An obstacle enclosing the whole scene: every key is inside it.
    let big = box_mesh(20.0, 20.0, 20.0, [0.0; 3]);
    let s2 = setup(&[big], s.q.clone(), s.t.clone());
    let e = run(&s2, &s2.t, options(SceneMethod::Auto, 0.0)).unwrap();
    assert_eq!(e.kind, ErrorKind::KeyCollision);
    // Key 0 inside a closed shell (a box with a cavity): no path, said so.
    let outer = box_mesh(1.0, 1.0, 1.0, s.t[0]);
    let inner = common::reversed(&box_mesh(0.85, 0.85, 0.85, s.t[0]));
    let shell = common::merge(&[outer, inner]);
    let s3 = setup(&[shell], s.q.clone(), s.t.clone());
    let e = run(&s3, &s3.t, options(SceneMethod::EnclosingBall, 0.0)).unwrap();
    assert_eq!(e.kind, ErrorKind::Infeasible, "{}", e.message);
    assert!(e.message.contains("no path"), "{}", e.message);
    // Auto then tries the narrow-passage planner, which gives up within its stated budget.
    let e = run(&s3, &s3.t, options(SceneMethod::Auto, 0.0)).unwrap();
    assert_eq!(e.kind, ErrorKind::Infeasible, "{}", e.message);
    assert!(
        e.message.contains("budget") && e.message.contains("5000"),
        "{}",
        e.message
    );
}

/// VMDPO II (Alg. 8) from VMDPO I: lower energy (Figs. 6.11, 6.12), keys interpolated, the
/// clearance kept at the poses and between them (independent GJK), certified.
#[test]
fn full_shape_lowers_the_enclosing_ball_energy() {
    let s = pillars();
    let delta = 0.05;
    // The cyclic motion is longer: more poses keep the sag between them small.
    for (cyclic, samples) in [(false, 200), (true, 400)] {
        let opts = SolveOptions {
            sample_count: Some(samples),
            cyclic,
            ..Default::default()
        };
        let run = |method| s.run(&opts, method, delta).unwrap();
        let (mb, rb) = run(SceneMethod::EnclosingBall);
        let mut radii = Vec::new();
        let (mf, rf) = s
            .solve(&opts, SceneMethod::FullShape, delta, &mut |info| {
                radii.push(info.blend_radius);
                true
            })
            .unwrap();
        let fs = rf.full_shape.as_ref().expect("full shape ran");
        assert_eq!(rf.method, MethodRan::FullShape, "cyclic {cyclic}: {fs:?}");
        let (eb, ef) = (mb.report().energy_final, mf.report().energy_final);
        assert!(
            ef <= eb,
            "cyclic {cyclic}: E2 full shape {ef} > enclosing ball {eb}"
        );
        assert!(ef >= rb.energy_unconstrained * (1.0 - 1e-9));
        assert!(rf.certified);
        let (at_poses, between) = independent_clearance(&s, &mf, 10);
        assert!(
            at_poses.min(between) >= delta - 1e-9,
            "{at_poses} {between}"
        );
        for (k, &i) in mf.key_indices().iter().enumerate() {
            for c in 0..3 {
                assert!((mf.translations()[i][c] - s.t[k][c]).abs() < 1e-12);
            }
            assert!(common::angle_between(&mf.quaternions()[i], &s.q[k]) < 1e-9);
        }
        eprintln!(
            "cyclic {cyclic}: E2 unconstrained {:.4}, enclosing ball {eb:.4}, full shape {ef:.4}; \
             clearance {:.4}; {} iterations in {} rounds, {} exact / {} field queries, {:.2} s \
             ({:.2} s distance)",
            rb.energy_unconstrained,
            at_poses.min(between),
            fs.iterations,
            fs.rounds,
            fs.stats.exact_queries,
            fs.stats.field_decisions,
            fs.seconds,
            fs.stats.distance_seconds
        );
        let path_radii: Vec<f64> = radii.iter().copied().filter(|&x| x > 0.0).collect();
        assert!(path_radii.len() > 10);
    }
}

/// The progress callback sees the blend radius and the energy of every iteration of the
/// obstacle methods, and cancelling stops at once (no further call, no motion).
#[test]
fn obstacle_methods_report_progress_and_cancel_within_an_iteration() {
    let s = pillars();
    let opts = SolveOptions {
        sample_count: Some(120),
        ..Default::default()
    };
    for (method, stop_at) in [
        (SceneMethod::EnclosingBall, 3usize),
        (SceneMethod::EnclosingBall, 40),
        (SceneMethod::FullShape, 200),
    ] {
        let mut calls = Vec::new();
        let r = s.solve(&opts, method, 0.05, &mut |info| {
            calls.push((info.energy, info.blend_radius));
            calls.len() < stop_at
        });
        let e = r.map(|_| ()).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Cancelled, "{method:?}: {}", e.message);
        assert_eq!(calls.len(), stop_at, "{method:?}: called after cancelling");
        assert!(calls.iter().all(|(e, r)| e.is_finite() && *r >= 0.0));
        assert!(calls.iter().any(|(_, r)| *r > 0.0));
    }
}

/// A narrow passage (issue 5): a closed room divided by a wall with a 0.8 × 0.8 window, a rod
/// whose enclosing ball (diameter 2.04) cannot pass but which fits through lengthwise. The
/// enclosing ball is infeasible; the automatic and full-shape methods start from the
/// sampling planner's certified paths and return a certified motion through the window.
#[test]
fn window_narrower_than_the_ball_is_passed_by_the_full_shape_method() {
    let mut obs: Vec<Mesh> = Vec::new();
    // The dividing wall x ∈ [−0.1, 0.1] with the window |y|, |z| < 0.4.
    for (half, c) in [
        ([0.1, 4.0, 1.8], [0.0, 0.0, 2.2]),
        ([0.1, 4.0, 1.8], [0.0, 0.0, -2.2]),
        ([0.1, 1.8, 0.4], [0.0, 2.2, 0.0]),
        ([0.1, 1.8, 0.4], [0.0, -2.2, 0.0]),
        // The room, inside [−4, 4]³.
        ([4.4, 4.4, 0.2], [0.0, 0.0, -4.2]),
        ([4.4, 4.4, 0.2], [0.0, 0.0, 4.2]),
        ([4.4, 0.2, 4.4], [0.0, -4.2, 0.0]),
        ([4.4, 0.2, 4.4], [0.0, 4.2, 0.0]),
        ([0.2, 4.4, 4.4], [-4.2, 0.0, 0.0]),
        ([0.2, 4.4, 4.4], [4.2, 0.0, 0.0]),
    ] {
        obs.push(box_mesh(half[0], half[1], half[2], c));
    }
    let q = vec![quat([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2); 2];
    let t = vec![[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let mut s = setup(&obs, q, t);
    s.body_mesh = box_mesh(1.0, 0.15, 0.15, [0.0; 3]);
    s.body = Body::from_mesh(&s.body_mesh.0, &s.body_mesh.1).unwrap();
    let radius = s.body.mass_properties().bounding_radius;
    assert!(
        radius > 0.4 + 0.1,
        "the ball must not fit through the window"
    );
    let delta = 0.02;
    let opts = SolveOptions {
        sample_count: Some(101),
        ..Default::default()
    };
    let run = |method| s.run(&opts, method, delta);
    let e = run(SceneMethod::EnclosingBall).map(|_| ()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Infeasible);
    let (m, r) = run(SceneMethod::Auto).unwrap();
    assert_eq!(r.method, MethodRan::FullShape);
    assert!(r.certified && r.certified_distance >= delta);
    let planner = r.planner.as_ref().expect("the planner ran");
    assert_eq!(planner.intervals, 1);
    let (at_poses, between) = independent_clearance(&s, &m, 10);
    assert!(
        at_poses.min(between) >= delta - 1e-9,
        "{at_poses} {between}"
    );
    // Through the window: the barycenter crosses the wall inside the opening, the rod
    // lengthwise (its long axis nearly along x there).
    let crossing = m
        .translations()
        .iter()
        .zip(m.quaternions())
        .min_by(|a, b| a.0[0].abs().total_cmp(&b.0[0].abs()))
        .unwrap();
    let c = Vector3::from(*crossing.0);
    assert!(c.y.abs() < 0.4 && c.z.abs() < 0.4, "crossed at {c:?}");
    let axis = rot(crossing.1) * Vector3::x();
    assert!(axis.x.abs() > 0.9, "rod axis {axis:?} at the window");
    for (k, &i) in m.key_indices().iter().enumerate() {
        for c in 0..3 {
            assert!((m.translations()[i][c] - s.t[k][c]).abs() < 1e-12);
        }
    }
    eprintln!(
        "window: E2 {:.4}, clearance {:.4} (certified {:.4}); planner {} samples, {} gates, \
         {:.3} s; full shape {} iterations, {:.2} s",
        m.report().energy_final,
        at_poses.min(between),
        r.certified_distance,
        planner.samples,
        planner.gates,
        planner.seconds,
        r.full_shape.as_ref().map_or(0, |f| f.iterations),
        r.full_shape.as_ref().map_or(0.0, |f| f.seconds)
    );
}

/// VMDPO II's per-node distance work runs on several threads; the motion is bitwise the same
/// for one and two threads (every node is computed the same way on any thread).
#[test]
fn full_shape_is_bitwise_identical_on_one_and_two_threads() {
    use varmotion::obstacles::full_shape::set_distance_threads;
    let s = pillars();
    let opts = SolveOptions {
        sample_count: Some(120),
        ..Default::default()
    };
    let run = |threads| {
        set_distance_threads(Some(threads));
        let r = s.run(&opts, SceneMethod::FullShape, 0.05).unwrap();
        set_distance_threads(None);
        r
    };
    let (a, ra) = run(1);
    let (b, rb) = run(2);
    assert_eq!(ra.method, MethodRan::FullShape);
    assert_eq!(a.quaternions(), b.quaternions());
    assert_eq!(a.translations(), b.translations());
    assert_eq!(
        a.report().energy_final.to_bits(),
        b.report().energy_final.to_bits()
    );
    // The clearance check splits its poses over the threads: the same minimum at the same
    // pose as one pass in order with the running minimum as cut-off.
    assert_eq!(ra.clearance, rb.clearance);
    let naive = {
        let mut poses: Vec<([f64; 4], [f64; 3], f64)> = a
            .quaternions()
            .iter()
            .zip(a.translations())
            .zip(a.times())
            .map(|((q, t), &time)| (*q, *t, time))
            .collect();
        for w in a.times().windows(2) {
            for k in 1..CLEARANCE_SUBSTEPS {
                let time = w[0] + (w[1] - w[0]) * (k as f64 / CLEARANCE_SUBSTEPS as f64);
                let (q, t) = a.sample(time).unwrap();
                poses.push((q, t, time));
            }
        }
        let (mut min, mut at, mut obstacle) = (f64::INFINITY, a.times()[0], None);
        for (q, t, time) in &poses {
            // The rotation as `motion_clearance` forms it.
            let r = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ))
            .to_rotation_matrix()
            .into_inner();
            let d = s.scene.body_distance(&s.body, &r, &Vector3::from(*t), min);
            if d.exact && d.distance < min {
                (min, at, obstacle) = (d.distance, *time, d.obstacle);
            }
        }
        (min, at, obstacle, poses.len())
    };
    for threads in [1, 2, 3] {
        set_distance_threads(Some(threads));
        let c = motion_clearance(&s.scene, &a, CLEARANCE_SUBSTEPS).unwrap();
        set_distance_threads(None);
        assert_eq!(
            (
                c.min_distance.to_bits(),
                c.time.to_bits(),
                c.obstacle,
                c.poses_checked
            ),
            (naive.0.to_bits(), naive.1.to_bits(), naive.2, naive.3),
            "{threads} threads"
        );
    }
    let (fa, fb) = (ra.full_shape.unwrap(), rb.full_shape.unwrap());
    assert_eq!(fa.iterations, fb.iterations);
    // The time split adds up: the hooks are parts of the optimiser, their exact queries
    // part of all exact queries.
    for f in [&fa, &fb] {
        let t = &f.timing;
        let hooks = t.tangent_bases + t.projection + t.edges;
        assert!(t.tangent_bases >= 0.0 && t.projection > 0.0 && t.edges >= 0.0);
        assert!(hooks <= t.optimizer * (1.0 + 1e-9), "{t:?}");
        assert!(
            t.optimizer + t.field + t.certificate <= f.seconds * (1.0 + 1e-9),
            "{t:?}"
        );
        assert!(
            t.queries.iter().sum::<usize>() <= f.stats.exact_queries,
            "{t:?}"
        );
    }
    eprintln!(
        "full shape 120 poses: 1 thread {:.2} s, 2 threads {:.2} s (speed-up {:.2})",
        fa.seconds,
        fb.seconds,
        fa.seconds / fb.seconds
    );
}
