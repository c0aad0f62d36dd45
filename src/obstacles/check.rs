//! Checks of key poses and of computed motions against a scene, and the solve in a scene
//! ([`solve_in_scene`]): key validation ([`check_keys`]), the method (unconstrained, or the
//! enclosing-ball method of [`super::ball`]), and the distance of the result to the
//! obstacles at the output poses and at evenly spaced samples of the motion's interpolant
//! between them ([`motion_clearance`]); far from the origin all of it in a local frame
//! ([`super::frame`]).

use std::time::Instant;

use nalgebra::{Quaternion, UnitQuaternion};

use super::certify::{Certificate, CertifyBudget, certify_motion};
use super::frame::LocalFrame;
use super::geom::V3;
use super::scene::Scene;
use crate::error::{Error, ErrorKind, Result};
use crate::kinematics::Body;
use crate::motion::discretize::{Key, validate_keys};
use crate::motion::{Motion, SolveOptions, solve};
use crate::optimize::IterationInfo;

/// Sub-intervals into which [`solve_in_scene`] divides every interval between consecutive
/// output poses (it samples the `SUBSTEPS − 1` interior points).
pub const CLEARANCE_SUBSTEPS: usize = 10;

fn rotation(q: &[f64; 4]) -> nalgebra::Matrix3<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// Rejects a negative or non-finite clearance.
pub(crate) fn check_clearance(clearance: f64) -> Result<()> {
    if !(clearance >= 0.0) || !clearance.is_finite() {
        return Err(Error::invalid(format!(
            "clearance = {clearance} must be finite and non-negative",
            clearance = crate::error::num(clearance)
        )));
    }
    Ok(())
}

/// Rejects key poses closer to an obstacle than `clearance` (or penetrating one) with
/// [`ErrorKind::KeyCollision`], naming the key, the obstacle and the signed distance. A key
/// at exactly the clearance (touching when it is 0) passes; [`solve_in_scene`] then refuses
/// it with [`ErrorKind::Infeasible`] whatever the method, since no motion leaving it can be
/// certified.
pub fn check_keys(scene: &Scene, body: &Body, keys: &[Key], clearance: f64) -> Result<()> {
    check_key_distances(scene, body, keys, clearance).map(|_| ())
}

/// [`check_keys`], also returning the first key at exactly the clearance (its index and
/// distance), if any.
fn check_key_distances(
    scene: &Scene,
    body: &Body,
    keys: &[Key],
    clearance: f64,
) -> Result<Option<(usize, super::scene::BodyDistance)>> {
    check_clearance(clearance)?;
    // Cut off just above the clearance, so that a key exactly at it is measured exactly.
    let cutoff = f64::from_bits(clearance.to_bits() + 1);
    let mut at = None;
    for (i, k) in keys.iter().enumerate() {
        let r = k.quaternion.to_rotation_matrix().into_inner();
        let d = scene.body_distance(body, &r, &k.translation, cutoff);
        if d.exact && d.distance == clearance && at.is_none() {
            at = Some((i, d));
        }
        if d.distance < clearance {
            let id = d.obstacle.map_or(u32::MAX, |o| o);
            let message = if d.distance < 0.0 {
                format!(
                    "key {i} penetrates obstacle {id}: signed distance {} (a point of the body or \
                     the obstacle lies {} deep inside the other; clearance {clearance})",
                    d.distance,
                    -d.distance,
                    clearance = crate::error::num(clearance)
                )
            } else if d.distance == 0.0 {
                format!(
                    "key {i} touches obstacle {id} (distance 0), closer than the clearance \
                     {clearance}",
                    clearance = crate::error::num(clearance)
                )
            } else {
                format!(
                    "key {i} is {} from obstacle {id}, closer than the clearance {clearance}",
                    d.distance,
                    clearance = crate::error::num(clearance)
                )
            };
            return Err(Error::new(ErrorKind::KeyCollision, message));
        }
    }
    Ok(at)
}

/// The answer of every method for key `i` at exactly the clearance from obstacle `id`
/// (found by [`check_keys`]'s queries): the key is valid (only keys closer than the
/// clearance are key collisions), but no motion leaving it can be shown to keep the
/// clearance — the certificate needs the body strictly farther than the clearance on a
/// neighbourhood of every time it advances from, the narrow-passage planner's edges
/// likewise, the enclosing ball about such a key reaches into the obstacle, and the
/// motion's own samples at the key's time round to either side of it (measured: a box
/// resting on a table, sampled at its key's time, −1.3e-16: VMD "refuted", while the
/// enclosing ball and the planner answered otherwise — three answers before).
pub(crate) fn key_at_clearance(i: usize, id: Option<u32>, clearance: f64) -> Error {
    let id = id.map_or(u32::MAX, |o| o);
    let what = if clearance == 0.0 {
        "touches".to_string()
    } else {
        format!(
            "is exactly the clearance {clearance} from",
            clearance = crate::error::num(clearance)
        )
    };
    Error::new(
        ErrorKind::Infeasible,
        format!(
            "key {i} {what} obstacle {id}: a valid key (only keys closer than the clearance \
             are key collisions), but no motion leaving it can be certified to keep the \
             clearance {clearance}, by any method (the certificate needs the body strictly \
             farther than the clearance around every time); move the key off the obstacle by \
             a small margin or lower the clearance",
            clearance = crate::error::num(clearance)
        ),
    )
}

/// The smallest distance found along a motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionClearance {
    /// Smallest signed body–scene distance over the checked poses (`+∞` without obstacles).
    pub min_distance: f64,
    /// Time of the pose where it occurs.
    pub time: f64,
    /// The obstacle there.
    pub obstacle: Option<u32>,
    /// Number of poses checked.
    pub poses_checked: usize,
}

/// Smallest signed distance between the moving body and the scene over the output poses of
/// `motion` and, between consecutive output poses (for cyclic motions also from the last one
/// to the period's end), the `substeps − 1` interior points `t_i + k (t_{i+1} − t_i) /
/// substeps` of [`Motion::sample`]. Exact at the smallest one (each pose is measured with the
/// running minimum as cut-off, so poses farther away cost little).
///
/// On [`super::full_shape::distance_threads`] threads: the output poses in one contiguous
/// part per thread, then the interior points in blocks of 64, each block
/// starting from the output poses' minimum; the parts' minima are merged in order, the first
/// pose attaining the smallest distance kept — the same result as one pass in order, on any
/// number of threads.
pub fn motion_clearance(
    scene: &Scene,
    motion: &Motion,
    substeps: usize,
) -> Result<MotionClearance> {
    let body = motion.body();
    let times = motion.times();
    let mut out = MotionClearance {
        min_distance: f64::INFINITY,
        time: times[0],
        obstacle: None,
        poses_checked: 0,
    };
    if scene.is_empty() {
        return Ok(out);
    }
    let mut poses: Vec<([f64; 4], [f64; 3], f64)> = motion
        .quaternions()
        .iter()
        .zip(motion.translations())
        .zip(times)
        .map(|((q, t), &time)| (*q, *t, time))
        .collect();
    let outputs = poses.len();
    let n = times.len();
    let intervals = if motion.cyclic() { n } else { n - 1 };
    for i in 0..intervals {
        let t0 = times[i];
        let t1 = if i + 1 < n {
            times[i + 1]
        } else {
            motion.period_end().unwrap_or(t0)
        };
        for k in 1..substeps {
            let time = t0 + (t1 - t0) * (k as f64 / substeps as f64);
            let (q, t) = motion.sample(time)?;
            poses.push((q, t, time));
        }
    }
    // One pass in order over `part`, the running minimum starting at `start`.
    let scan = |part: &[([f64; 4], [f64; 3], f64)], start: f64| {
        let mut m = MotionClearance {
            min_distance: start,
            time: times[0],
            obstacle: None,
            poses_checked: 0,
        };
        let mut found = false;
        for (q, t, time) in part {
            let d = scene.body_distance(body, &rotation(q), &V3::from(*t), m.min_distance);
            m.poses_checked += 1;
            if d.exact && d.distance < m.min_distance {
                m.min_distance = d.distance;
                m.time = *time;
                m.obstacle = d.obstacle;
                found = true;
            }
        }
        (m, found)
    };
    let threads = super::full_shape::distance_threads();
    let merge = |out: &mut MotionClearance, parts: Vec<(MotionClearance, bool)>| {
        for (m, found) in parts {
            out.poses_checked += m.poses_checked;
            if found && m.min_distance < out.min_distance {
                out.min_distance = m.min_distance;
                out.time = m.time;
                out.obstacle = m.obstacle;
            }
        }
    };
    let (first, rest) = poses.split_at(outputs);
    let per = first.len().div_ceil(threads).max(1);
    let parts = in_parts(first, per, threads, |p| scan(p, f64::INFINITY));
    merge(&mut out, parts);
    let start = out.min_distance;
    let block = if threads > 1 {
        CLEARANCE_BLOCK
    } else {
        rest.len().max(1)
    };
    let parts = in_parts(rest, block, threads, |p| scan(p, start));
    merge(&mut out, parts);
    Ok(out)
}

/// Interior points per block of [`motion_clearance`] on more than one thread.
const CLEARANCE_BLOCK: usize = 64;

/// `f` of every block of `size` consecutive items of `items`, in order, on up to `threads`
/// threads (the calling one included) taking the next block as they finish one.
fn in_parts<T: Sync, R: Send>(
    items: &[T],
    size: usize,
    threads: usize,
    f: impl Fn(&[T]) -> R + Sync,
) -> Vec<R> {
    let blocks: Vec<&[T]> = items.chunks(size.max(1)).collect();
    let threads = threads.min(blocks.len()).max(1);
    if threads == 1 {
        return blocks.into_iter().map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut done = Vec::new();
        loop {
            let b = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(block) = blocks.get(b) else { break };
            done.push((b, f(block)));
        }
        done
    };
    let mut all = std::thread::scope(|sc| {
        let work = &work;
        let handles: Vec<_> = (1..threads).map(|_| sc.spawn(work)).collect();
        let mut all = work();
        for h in handles {
            all.extend(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        }
        all
    });
    all.sort_by_key(|(b, _)| *b);
    all.into_iter().map(|(_, r)| r).collect()
}

/// Which method [`solve_in_scene`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SceneMethod {
    /// The unconstrained motion (`SolveOptions::method`) when it keeps the clearance at the
    /// checked poses and is certified between them, else the enclosing-ball motion refined
    /// by the full-shape method (the refinement kept when certified and lower in energy; the
    /// certified enclosing-ball motion returned when the refinement fails for any reason but
    /// a cancellation, the reason in [`SceneReport::refinement_error`]); where the enclosing
    /// ball cannot pass, the full-shape method from the narrow-passage planner.
    #[default]
    Auto,
    /// The unconstrained motion (CMD or VMD, `SolveOptions::method`); a motion that comes
    /// closer than the clearance at a checked pose or between poses (refuted by the
    /// certificate) is [`ErrorKind::Infeasible`], never returned; one the certificate could
    /// neither prove nor refute within its budget is returned with `certified = false`.
    Unconstrained,
    /// VMDPO I ([`super::ball`]).
    EnclosingBall,
    /// VMDPO II ([`super::full_shape`]) started from VMDPO I; VMDPO I's motion is returned
    /// when VMDPO II does not lower its energy or finds no certified motion
    /// ([`ErrorKind::Infeasible`], in [`SceneReport::refinement_error`]); its other errors
    /// are returned.
    FullShape,
}

/// Obstacle settings of [`solve_in_scene`].
#[derive(Debug, Clone, Copy)]
pub struct SceneOptions {
    /// The method.
    pub method: SceneMethod,
    /// Distance δ ≥ 0 to keep from every obstacle.
    pub clearance: f64,
    /// Cells along the longest axis of the geodesic grid of the obstacle methods.
    pub field_resolution: usize,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            method: SceneMethod::Auto,
            clearance: 0.0,
            field_resolution: super::vcdpo::DEFAULT_FIELD_RESOLUTION,
        }
    }
}

/// The method that produced a motion in a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MethodRan {
    /// CMD (no obstacle came near, or CMD was asked for).
    Cmd,
    /// VMD without obstacle constraints (nothing came near).
    #[default]
    Vmd,
    /// VMDPO I.
    EnclosingBall,
    /// VMDPO II.
    FullShape,
}

/// What [`solve_in_scene`] measured.
#[derive(Debug, Clone)]
pub struct SceneReport {
    /// The method that ran.
    pub method: MethodRan,
    /// The smallest distance over the checked poses ([`motion_clearance`] with
    /// [`CLEARANCE_SUBSTEPS`]).
    pub clearance: MotionClearance,
    /// Whether the body is proven to keep the clearance over the whole sampled motion
    /// (between the poses too): vacuously without obstacles; by the full-body certificate
    /// ([`certify_motion`]) or, for the enclosing-ball method, also by its ball's.
    pub certified: bool,
    /// Certified lower bound of the body–scene distance over the sampled motion (`+∞`
    /// without obstacles, `−∞` when not certified).
    pub certified_distance: f64,
    /// Energy of the unconstrained motion through the same keys (the VMD motion's, for
    /// comparison; equal to the result's energy when the unconstrained motion was returned).
    pub energy_unconstrained: f64,
    /// The enclosing-ball method's report, when it ran.
    pub ball: Option<super::ball::BallReport>,
    /// The full-shape method's report, when it ran.
    pub full_shape: Option<super::full_shape::FullShapeReport>,
    /// What the narrow-passage initialiser (the sampling planner) did, when the full-shape
    /// method started from it because the enclosing ball could not pass.
    pub planner: Option<PlannerReport>,
    /// The full-body certificate of the returned motion ([`certify_motion`]; `None` without
    /// obstacles).
    pub certificate: Option<Certificate>,
    /// Seconds of distance work (key checks, clearance checks, the obstacle method's
    /// queries, grid and geodesics).
    pub distance_seconds: f64,
    /// Why the full-shape refinement of the enclosing-ball motion failed when the
    /// enclosing-ball motion was returned instead (auto: any error but a cancellation;
    /// full shape: no certified motion).
    pub refinement_error: Option<Error>,
    /// The local frame the solve ran in, far from the origin ([`super::frame`]).
    pub local_frame: Option<super::frame::LocalFrameReport>,
}

/// What the narrow-passage initialiser did (one planner run per key interval).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlannerReport {
    /// Key intervals planned (all of them).
    pub intervals: usize,
    /// Samples drawn over all intervals.
    pub samples: usize,
    /// Passage gates used.
    pub gates: usize,
    /// Distance queries (exact ones in `exact_queries`).
    pub distance_queries: usize,
    /// Exact body–scene distance queries.
    pub exact_queries: usize,
    /// Smallest certified clearance of the planned paths.
    pub min_clearance: f64,
    /// Seconds in the planner.
    pub seconds: f64,
}

/// Sample budget per key interval of the narrow-passage initialiser.
pub const PLANNER_SAMPLES: usize = 5000;

/// The full-shape method from certified sampling paths between consecutive keys
/// ([`super::sampling::connect_keys_with_field`]), for passages the enclosing ball cannot
/// pass; `ball_error` is the enclosing ball's reason, quoted when the planner fails too.
#[allow(clippy::too_many_arguments)]
fn narrow_passage_motion(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    clearance: f64,
    ball_error: &Error,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<(Motion, super::full_shape::FullShapeReport, PlannerReport)> {
    let t0 = Instant::now();
    let keys = validate_keys(body, quaternions, translations)?;
    let n = keys.len();
    let intervals = if opts.cyclic { n } else { n - 1 };
    let sopts = super::sampling::SamplingOptions {
        clearance,
        max_samples: PLANNER_SAMPLES,
        ..Default::default()
    };
    let mut planner = PlannerReport {
        intervals,
        min_clearance: f64::INFINITY,
        ..Default::default()
    };
    let mut paths = Vec::with_capacity(intervals);
    for i in 0..intervals {
        let a = (keys[i].quaternion, keys[i].translation);
        let b = (keys[(i + 1) % n].quaternion, keys[(i + 1) % n].translation);
        let p = super::sampling::connect_keys(scene, body, &a, &b, &sopts).map_err(|e| {
            // The keys passed validation: a planner that cannot start from one (its distance
            // bound not above the clearance) found no way, it did not find a key collision.
            let kind = if e.kind == ErrorKind::KeyCollision {
                ErrorKind::Infeasible
            } else {
                e.kind
            };
            Error::new(
                kind,
                format!(
                    "{}; the narrow-passage planner found no way from key {i} to key {} \
                     either: {}",
                    ball_error.message,
                    (i + 1) % n,
                    e.message
                ),
            )
        })?;
        planner.samples += p.samples_used;
        planner.gates += p.gates;
        planner.distance_queries += p.distance_queries;
        planner.exact_queries += p.exact_queries;
        planner.min_clearance = planner.min_clearance.min(p.min_clearance);
        paths.push(p.poses);
    }
    planner.seconds = t0.elapsed().as_secs_f64();
    let (m, r) = super::full_shape::full_shape_motion(
        body,
        scene,
        quaternions,
        translations,
        times,
        opts,
        clearance,
        super::full_shape::FullShapeStart::Paths(&paths),
        progress,
    )?;
    Ok((m, r, planner))
}

/// The smallest distance of an obstacle method's motion over the checked poses
/// ([`motion_clearance`]); the method keeps the clearance by construction, so a motion below
/// it there is a bug (`what` names the method in the message). Adds the time to `seconds`.
fn checked_clearance(
    scene: &Scene,
    motion: &Motion,
    clearance: f64,
    what: &str,
    seconds: &mut f64,
) -> Result<MotionClearance> {
    let t = Instant::now();
    let c = motion_clearance(scene, motion, CLEARANCE_SUBSTEPS)?;
    *seconds += t.elapsed().as_secs_f64();
    if c.min_distance < clearance {
        return Err(Error::internal(format!(
            "the {what} motion comes to distance {} at t = {} (clearance {clearance}); please \
             report this input as a bug",
            c.min_distance,
            c.time,
            clearance = crate::error::num(clearance)
        )));
    }
    Ok(c)
}

/// Records a certified full-shape motion in `report` (after [`checked_clearance`]).
fn record_full_shape(
    scene: &Scene,
    motion: &Motion,
    full: super::full_shape::FullShapeReport,
    clearance: f64,
    report: &mut SceneReport,
    seconds: &mut f64,
) -> Result<()> {
    *seconds += full.stats.distance_seconds;
    let c = checked_clearance(scene, motion, clearance, "certified full-shape", seconds)?;
    let cert = full
        .certificate
        .clone()
        .ok_or_else(|| Error::internal("full shape: a returned motion without certificate"))?;
    report.method = MethodRan::FullShape;
    report.clearance = c;
    report.certified = true;
    report.certified_distance = cert.min_distance_lower_bound;
    report.certificate = Some(cert);
    report.full_shape = Some(full);
    Ok(())
}

/// VMDPO II from VMDPO I's motion `m` (with VMDPO I's field): the certified full-shape motion
/// recorded in `report` when it is not higher in energy, `None` (its report recorded) when
/// it is.
#[allow(clippy::too_many_arguments)]
fn refine(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    vmd: &SolveOptions,
    clearance: f64,
    m: &Motion,
    field: Option<&super::field::DistanceField>,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
    report: &mut SceneReport,
    distance_seconds: &mut f64,
) -> Result<Option<Motion>> {
    #[cfg(feature = "panic-test-hook")]
    if let Some(e) = crate::testing::refinement_failure() {
        return Err(e);
    }
    let (fm, fr) = super::full_shape::full_shape_with_field(
        body,
        scene,
        quaternions,
        translations,
        times,
        vmd,
        clearance,
        super::full_shape::FullShapeStart::Motion(m),
        field,
        progress,
    )?;
    if fm.report().energy_final <= m.report().energy_final {
        record_full_shape(scene, &fm, fr, clearance, report, distance_seconds)?;
        Ok(Some(fm))
    } else {
        // Not better than the start: keep VMDPO I.
        *distance_seconds += fr.stats.distance_seconds;
        report.full_shape = Some(fr);
        Ok(None)
    }
}

/// The full-body certificate of VMDPO I's motion `m` in `report` (with `ball_distance`, the
/// bound of the ball's own certificate, `−∞` when it failed); returns whether it certified.
fn ball_full_body_certificate(
    scene: &Scene,
    m: &Motion,
    clearance: f64,
    ball_distance: f64,
    report: &mut SceneReport,
    seconds: &mut f64,
) -> Result<bool> {
    let t = Instant::now();
    let cert = certify_motion(scene, m, clearance, &CertifyBudget::default())?;
    *seconds += t.elapsed().as_secs_f64();
    report.certified_distance = if cert.certified {
        cert.min_distance_lower_bound.max(ball_distance)
    } else {
        ball_distance
    };
    let certified = cert.certified;
    report.certificate = Some(cert);
    Ok(certified)
}

/// Solves in a scene: validates the keys against the scene with the clearance margin
/// ([`check_keys`]) and runs `scene_opts.method` (see [`SceneMethod`]); the returned motion
/// keeps the clearance at every checked pose ([`motion_clearance`]) or an error says where it
/// does not. The motion's reported seconds include the checks. `progress` is called once per
/// optimiser iterate (with the blend radius for the obstacle methods); `false` cancels.
///
/// Far from the origin (the keys' centre farther than [`super::frame::SHIFT_RATIO`] times
/// the problem's extent) the solve runs in a local frame about the keys and the motion is
/// moved back, certified for its world coordinates ([`super::frame`]); nearer, in the
/// caller's coordinates.
#[allow(clippy::too_many_arguments)]
pub fn solve_in_scene(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    scene_opts: &SceneOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<(Motion, SceneReport)> {
    let start = Instant::now();
    check_clearance(scene_opts.clearance)?;
    let frame = if scene.is_empty() {
        None
    } else {
        let keys = validate_keys(body, quaternions, translations)?;
        LocalFrame::choose(body, &keys).map(|f| (f, keys))
    };
    let Some((frame, world_keys)) = frame else {
        return solve_in_frame(
            body,
            scene,
            quaternions,
            translations,
            times,
            opts,
            scene_opts,
            progress,
        );
    };
    let t = Instant::now();
    let (local_scene, vertex_error) = scene.translated(&V3::from(frame.offset))?;
    let scene_seconds = t.elapsed().as_secs_f64();
    let local_translations = frame.local_translations(translations);
    let local_keys = validate_keys(body, quaternions, &local_translations)?;
    let (local, mut report) = solve_in_frame(
        body,
        &local_scene,
        quaternions,
        &local_translations,
        times,
        opts,
        scene_opts,
        progress,
    )?;
    let (mut world, snapped) = frame.to_world(body, &local, &world_keys, &local_keys)?;
    let slack = match &snapped {
        Some(m) => frame.slack(body, m, vertex_error),
        None => 0.0,
    };
    let clearance = scene_opts.clearance;
    let (cert, seconds) = super::frame::certify_moved_back(
        &local_scene,
        scene,
        snapped.as_ref(),
        &world,
        clearance,
        slack,
    )?;
    report.distance_seconds += seconds;
    let mut certified = cert.certified;
    let mut bound = if cert.certified {
        cert.min_distance_lower_bound
    } else {
        f64::NEG_INFINITY
    };
    if report.method == MethodRan::EnclosingBall {
        // The ball's own certificate, moved back the same way.
        let t = Instant::now();
        let (m, s, sc) = match &snapped {
            Some(m) => (m, slack, &local_scene),
            None => (&world, 0.0, scene),
        };
        let radius = body.mass_properties().bounding_radius;
        let (bary, knots) = m.barycenter_path();
        let c =
            super::vcdpo::certify_point_path(sc, &bary, knots, m.cyclic(), radius + clearance + s)?;
        report.distance_seconds += t.elapsed().as_secs_f64();
        if c.certified {
            certified = true;
            bound = bound.max((c.lower_bound - radius - s).max(clearance));
        }
    }
    let obstacle_method = matches!(
        report.method,
        MethodRan::EnclosingBall | MethodRan::FullShape
    );
    if obstacle_method && !certified {
        return Err(Error::new(
            ErrorKind::Infeasible,
            format!(
                "the {} motion, found in a local frame about {:?} (the scene is far from the \
                 origin), keeps the clearance {clearance} there but could not be certified \
                 after moving it back to world coordinates (rounding allowance {slack:e}; \
                 certified bound {}); no motion is returned",
                method_name(report.method),
                frame.offset,
                cert.min_distance_lower_bound,
                clearance = crate::error::num(clearance)
            ),
        ));
    }
    report.certified = certified;
    report.certified_distance = bound;
    report.certificate = Some(cert);
    report.local_frame = Some(super::frame::LocalFrameReport {
        offset: frame.offset,
        slack,
        vertex_error,
        exact: snapped.is_some(),
        scene_seconds,
    });
    world.set_seconds(start.elapsed().as_secs_f64());
    Ok((world, report))
}

/// The method's name in messages.
fn method_name(m: MethodRan) -> &'static str {
    match m {
        MethodRan::Cmd => "CMD",
        MethodRan::Vmd => "VMD",
        MethodRan::EnclosingBall => "enclosing-ball",
        MethodRan::FullShape => "full-shape",
    }
}

/// [`solve_in_scene`] in the coordinates given.
#[allow(clippy::too_many_arguments)]
fn solve_in_frame(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    scene_opts: &SceneOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<(Motion, SceneReport)> {
    let start = Instant::now();
    let clearance = scene_opts.clearance;
    check_clearance(clearance)?;
    let mut distance_seconds = 0.0;
    if !scene.is_empty() {
        let t = Instant::now();
        let keys = validate_keys(body, quaternions, translations)?;
        let at = check_key_distances(scene, body, &keys, clearance)?;
        distance_seconds += t.elapsed().as_secs_f64();
        if let Some((i, d)) = at {
            return Err(key_at_clearance(i, d.obstacle, clearance));
        }
    }
    let unconstrained_kind = if opts.method == crate::motion::Method::Cmd {
        MethodRan::Cmd
    } else {
        MethodRan::Vmd
    };
    let mut report = SceneReport {
        method: unconstrained_kind,
        clearance: MotionClearance {
            min_distance: f64::INFINITY,
            time: 0.0,
            obstacle: None,
            poses_checked: 0,
        },
        certified: scene.is_empty(),
        certified_distance: if scene.is_empty() {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        },
        energy_unconstrained: f64::NAN,
        ball: None,
        full_shape: None,
        planner: None,
        certificate: None,
        distance_seconds: 0.0,
        refinement_error: None,
        local_frame: None,
    };
    let mut motion = None;
    let mut fallback = None;
    let obstacle_method = matches!(
        scene_opts.method,
        SceneMethod::EnclosingBall | SceneMethod::FullShape
    );
    if !obstacle_method || scene.is_empty() {
        let m = solve(body, quaternions, translations, times, opts, progress)?;
        let t = Instant::now();
        let c = motion_clearance(scene, &m, CLEARANCE_SUBSTEPS)?;
        distance_seconds += t.elapsed().as_secs_f64();
        report.energy_unconstrained = m.report().energy_final;
        report.clearance = c;
        let mut refuted = None;
        if c.min_distance >= clearance && !scene.is_empty() {
            // Between the samples too: the full-body certificate of the sampled motion.
            let t = Instant::now();
            let cert = certify_motion(scene, &m, clearance, &CertifyBudget::default())?;
            distance_seconds += t.elapsed().as_secs_f64();
            report.certified = cert.certified;
            report.certified_distance = if cert.certified {
                cert.min_distance_lower_bound
            } else {
                f64::NEG_INFINITY
            };
            report.certificate = Some(cert.clone());
            if cert.refuted {
                refuted = cert.failed.iter().find_map(|f| f.violation);
            }
        }
        let auto_wants_more = scene_opts.method == SceneMethod::Auto && !report.certified;
        if c.min_distance >= clearance && refuted.is_none() && !auto_wants_more {
            motion = Some(m);
        } else if auto_wants_more && c.min_distance >= clearance && refuted.is_none() {
            // Kept in case the obstacle method cannot do better.
            fallback = Some((m, report.clone()));
        } else if let (Some((time, d)), SceneMethod::Unconstrained) = (refuted, scene_opts.method) {
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "the unconstrained {} motion keeps the clearance {clearance} at the checked \
                     poses but comes to signed distance {d} between them at t = {time}; use the \
                     automatic or an obstacle method",
                    if unconstrained_kind == MethodRan::Cmd {
                        "CMD"
                    } else {
                        "VMD"
                    },
                    clearance = crate::error::num(clearance),
                    time = crate::error::num(time)
                ),
            ));
        } else if scene_opts.method == SceneMethod::Unconstrained && c.min_distance >= clearance {
            // Not refuted, not certified within the budget: returned, reported uncertified.
            motion = Some(m);
        } else if scene_opts.method == SceneMethod::Unconstrained {
            let id = c.obstacle.map_or(u32::MAX, |o| o);
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "the unconstrained {} motion comes to signed distance {} from obstacle {id} \
                     at t = {} (clearance {clearance}); use the automatic or an obstacle method",
                    if unconstrained_kind == MethodRan::Cmd {
                        "CMD"
                    } else {
                        "VMD"
                    },
                    c.min_distance,
                    c.time,
                    clearance = crate::error::num(clearance)
                ),
            ));
        }
    }
    let mut motion = match motion {
        Some(m) => m,
        None => {
            let path_opts = super::vcdpo::PathOptions {
                clearance,
                optim: opts.optim,
                field_resolution: scene_opts.field_resolution,
            };
            let mut cb = |info: &IterationInfo, rho: f64| {
                progress(&IterationInfo {
                    blend_radius: rho,
                    ..*info
                })
            };
            let vmd = crate::motion::SolveOptions {
                method: crate::motion::Method::Vmd,
                ..opts.clone()
            };
            // VMDPO II follows VMDPO I when asked for or by auto (see below): it reuses the
            // barycenter path's distance field, built with the cap VMDPO II wants.
            let wants_full = matches!(
                scene_opts.method,
                SceneMethod::FullShape | SceneMethod::Auto
            );
            let cap_margin = if wants_full {
                super::full_shape::field_cap_margin(
                    clearance,
                    body.mass_properties().bounding_radius,
                )
            } else {
                0.0
            };
            let ball_result = super::ball::enclosing_ball_with_field(
                body,
                scene,
                quaternions,
                translations,
                times,
                &vmd,
                &path_opts,
                cap_margin,
                &mut cb,
            );
            // The ball cannot pass (or cannot interpolate a key): a narrow passage. The
            // full-shape method then starts from the sampling planner's certified paths.
            let ball_result = match ball_result {
                Err(e)
                    if e.kind == ErrorKind::Infeasible
                        && matches!(
                            scene_opts.method,
                            SceneMethod::Auto | SceneMethod::FullShape
                        ) =>
                {
                    let r = narrow_passage_motion(
                        body,
                        scene,
                        quaternions,
                        translations,
                        times,
                        &vmd,
                        clearance,
                        &e,
                        progress,
                    );
                    match r {
                        Ok((mut fm, fr, planner)) => {
                            // The planner's time is distance work (it only queries distances).
                            distance_seconds += planner.seconds;
                            record_full_shape(
                                scene,
                                &fm,
                                fr,
                                clearance,
                                &mut report,
                                &mut distance_seconds,
                            )?;
                            report.planner = Some(planner);
                            report.distance_seconds = distance_seconds;
                            fm.set_seconds(start.elapsed().as_secs_f64());
                            return Ok((fm, report));
                        }
                        Err(e2) => Err(e2),
                    }
                }
                other => other,
            };
            let (m, ball, field) = match ball_result {
                Ok(r) => r,
                Err(e) if e.kind == ErrorKind::Infeasible && fallback.is_some() => {
                    // Auto: the unconstrained motion keeps the clearance at every checked pose
                    // and was not refuted between them; return it, uncertified.
                    let (mut m, mut r) = fallback.take().expect("checked");
                    r.distance_seconds = distance_seconds;
                    m.set_seconds(start.elapsed().as_secs_f64());
                    return Ok((m, r));
                }
                Err(e) => return Err(e),
            };
            distance_seconds += ball.path.distance_seconds;
            report.method = MethodRan::EnclosingBall;
            // The ball's certificate holds; the full-body one is usually tighter. It is made
            // now when the ball's failed, else only when VMDPO I's motion is returned (VMDPO
            // II's certificate replaces it in the report otherwise). The same for the check
            // of its clearance at the poses and between them (VMDPO II's motion gets its own).
            report.certified = true;
            report.certified_distance = ball.certified_distance;
            let pending = ball.certified;
            let check_ball = |seconds: &mut f64| {
                checked_clearance(scene, &m, clearance, "enclosing-ball", seconds)
            };
            let checked = !(pending && wants_full);
            if checked {
                let c = check_ball(&mut distance_seconds)?;
                report.clearance = c;
                if !pending
                    && !ball_full_body_certificate(
                        scene,
                        &m,
                        clearance,
                        ball.certified_distance,
                        &mut report,
                        &mut distance_seconds,
                    )?
                {
                    return Err(Error::new(
                        ErrorKind::Infeasible,
                        format!(
                            "the enclosing-ball motion keeps the clearance {clearance} at the \
                             checked poses (smallest distance {}) but could not be certified \
                             between them; more output poses may help",
                            c.min_distance,
                            clearance = crate::error::num(clearance)
                        ),
                    ));
                }
            }
            let ball_distance = ball.certified_distance;
            report.energy_unconstrained = ball.energy_unconstrained;
            report.ball = Some(ball);
            // VMDPO II from VMDPO I: asked for, or by auto, since the enclosing ball keeps the
            // whole bounding ball off the obstacles and leaves energy on the table (the
            // pillars: E2 14.3 -> 11.6). Kept only when certified and not higher in energy.
            let full = if wants_full {
                let refined = refine(
                    body,
                    scene,
                    quaternions,
                    translations,
                    times,
                    &vmd,
                    clearance,
                    &m,
                    field.as_ref(),
                    progress,
                    &mut report,
                    &mut distance_seconds,
                );
                match refined {
                    Ok(full) => full,
                    // The refinement failed; VMDPO I's motion is certified (or certified
                    // below) and returned instead: by auto whatever the reason but a
                    // cancellation (a numerical failure of VMDPO II included), by the
                    // full-shape method when VMDPO II found no certified motion (its
                    // documented fallback).
                    Err(e)
                        if e.kind != ErrorKind::Cancelled
                            && (scene_opts.method == SceneMethod::Auto
                                || e.kind == ErrorKind::Infeasible) =>
                    {
                        report.method = MethodRan::EnclosingBall;
                        report.certified = true;
                        report.certified_distance = ball_distance;
                        report.refinement_error = Some(e);
                        None
                    }
                    Err(e) => return Err(e),
                }
            } else {
                None
            };
            match full {
                Some(fm) => fm,
                None => {
                    if !checked {
                        report.clearance = check_ball(&mut distance_seconds)?;
                    }
                    if pending {
                        ball_full_body_certificate(
                            scene,
                            &m,
                            clearance,
                            ball_distance,
                            &mut report,
                            &mut distance_seconds,
                        )?;
                    }
                    m
                }
            }
        }
    };
    report.distance_seconds = distance_seconds;
    motion.set_seconds(start.elapsed().as_secs_f64());
    Ok((motion, report))
}
