//! Solving and motion handles.

use std::mem::offset_of;

use super::config::{
    VM_METHOD_AUTO, VM_METHOD_CMD, VM_METHOD_ENCLOSING_BALL, VM_METHOD_FULL_SHAPE, VM_METHOD_VMD,
    vm_config, vm_progress,
};
use super::scene::vm_scene;
use super::{
    copy_poses, copy_to_buffer, guard, guard_void, handle, new_handle, null_error, slice_arg,
    vm_body, vm_status, write_out, write_sized,
};
use crate::error::{Error, ErrorKind};
use crate::motion::{Motion, smooth};
use crate::obstacles::{MethodRan, Scene, SceneMethod, SceneOptions, solve_in_scene};
use crate::optimize::EnergyKind;

/// A rigid pose mapping body coordinates to world coordinates:
/// `x_world = R(rotation) · x_body + translation`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct vm_pose {
    /// Unit quaternion (w, x, y, z). Inputs are normalised when their norm is within 1e-6 of 1
    /// and rejected otherwise; q and −q are the same rotation.
    pub rotation: [f64; 4],
    /// Translation (world units).
    pub translation: [f64; 3],
}

/// A computed motion. Immutable; a `const vm_motion *` may be shared by concurrent readers.
pub struct vm_motion {
    pub(crate) inner: Motion,
    pub(crate) method: i32,
    pub(crate) energy: i32,
    pub(crate) scheme: i32,
    pub(crate) certified: bool,
    pub(crate) min_clearance: f64,
    pub(crate) obstacle: ObstacleInfo,
}

/// What the obstacle handling of a solve measured (see `vm_report`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ObstacleInfo {
    pub(crate) energy_unconstrained: f64,
    pub(crate) certified_clearance: f64,
    pub(crate) distance_seconds: f64,
    pub(crate) blend_radius: f64,
    pub(crate) enclosing_radius: f64,
    pub(crate) geodesic_intervals: u32,
    pub(crate) start: i32,
    pub(crate) planner_samples: u32,
}

impl ObstacleInfo {
    /// A solve without obstacles.
    pub(crate) fn free(energy: f64) -> Self {
        ObstacleInfo {
            energy_unconstrained: energy,
            certified_clearance: f64::INFINITY,
            distance_seconds: 0.0,
            blend_radius: 0.0,
            enclosing_radius: 0.0,
            geodesic_intervals: 0,
            start: VM_START_SCHEME,
            planner_samples: 0,
        }
    }
}

/// What a solve did (a growing struct: set `struct_size = sizeof(vm_report)` before the call;
/// the library writes the fields that fit and sets `struct_size` to the bytes written).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct vm_report {
    /// Size of this struct in bytes, set by the caller; on return the bytes written.
    pub struct_size: u32,
    /// The method that ran (`VM_METHOD_CMD`, `VM_METHOD_VMD` or `VM_METHOD_ENCLOSING_BALL`;
    /// never `VM_METHOD_AUTO`: with auto, the method auto chose).
    pub method: i32,
    /// The energy (`VM_ENERGY_*`) minimised and in which the energies below are measured.
    pub energy: i32,
    /// The CMD curve scheme used for the start (`VM_SCHEME_*`); -1 for `vm_smooth_motion`,
    /// whose start is the input motion.
    pub curve_scheme: i32,
    /// Optimiser iterations performed (0 for CMD).
    pub iterations: u32,
    /// 1 when the optimiser met its tolerance or the rounding floor `residual_floor` (always 1
    /// for CMD, which has nothing to converge).
    pub converged: i32,
    /// Discrete energy of the CMD start, per unit mass (VMD then first replaces the barycenter
    /// path by its exact optimum, so the optimiser's first progress report may be lower).
    pub energy_initial: f64,
    /// Discrete energy of the returned motion, per unit mass.
    pub energy_final: f64,
    /// Energy of the unconstrained (affine, non-rigid) minimiser through the keys: a lower
    /// bound for every rigid motion with the same discretisation.
    pub energy_affine: f64,
    /// Final relative tangential residual `‖T v‖_Q / ‖X‖_Q` (0 for CMD).
    pub residual: f64,
    /// Smallest signed distance between the body and the obstacles found at the checked poses:
    /// every output pose and the `VM_CLEARANCE_SUBSTEPS − 1` evenly spaced interior points of
    /// `vm_motion_sample` between consecutive output poses (exact at the smallest of them; see
    /// `vm_scene_distance`). `INFINITY` without obstacles. Nothing is measured between the
    /// checked poses.
    pub min_clearance: f64,
    /// 1 when the body is proven to keep the clearance over the whole motion that
    /// `vm_motion_sample` evaluates, between the output poses too (conservative advancement
    /// with a rigorous bound on how far body points move along the interpolant; for the
    /// enclosing-ball method also the ball's certificate): vacuously 1 without obstacles. 0
    /// only for an unconstrained motion (explicit `VM_METHOD_CMD`/`VM_METHOD_VMD`, or auto when
    /// the obstacle method could not run) that keeps the clearance at every checked pose but
    /// could neither be proven nor refuted between them within the certificate's budget.
    pub certified: i32,
    /// Control intervals in which CMD's affine curve still came near the medial axis of the
    /// rigid poses (the closest rotation nearly ambiguous, e.g. adjacent keys almost opposite)
    /// after `medial_axis_refinements`, so that their samples were replaced by the geodesic of
    /// the principal-frame rotations (C⁰ at the interval's ends).
    pub medial_axis_fallbacks: u32,
    /// Wall-clock seconds spent in `vm_solve`.
    pub seconds: f64,
    /// Step halvings done by the Armijo guard.
    pub backtracks: u32,
    /// 1 when every key pose is reproduced exactly by its output pose: always for VMD except
    /// with the smoothing energy (soft keys: 0), for CMD when the scheme interpolates (0 for
    /// B-splines, whose keys are control points), for `vm_smooth_motion` (its keys are the
    /// fixed poses).
    pub keys_interpolated: i32,
    /// Estimated rounding floor of the relative residual (0 when not estimated). The optimiser
    /// also reports convergence when the residual reaches this floor, below which no
    /// floating-point motion can resolve it.
    pub residual_floor: f64,
    /// Rotation keys CMD inserted (each the geodesic midpoint of a control interval's end
    /// rotations, at the interval's parameter midpoint) where its affine curve came near the
    /// medial axis; the barycenter path is not affected. Refinement keeps the scheme's
    /// smoothness; intervals it did not clear after 4 rounds are `medial_axis_fallbacks`.
    pub medial_axis_refinements: u32,
    /// Padding, always 0 (keeps `sizeof(vm_report)` equal to the bytes a full write covers).
    pub reserved: u32,
    /// Energy of the unconstrained motion through the same keys with the same settings (VMD,
    /// or CMD when CMD was asked for), for comparison with `energy_final`: equal to it when
    /// the unconstrained motion was returned.
    pub energy_unconstrained: f64,
    /// Certified lower bound of the body–scene distance over the whole motion that
    /// `vm_motion_sample` evaluates, between the output poses too: `INFINITY` without
    /// obstacles, `-INFINITY` when not certified (`certified = 0`). The enclosing-ball
    /// method certifies its ball (radius `enclosing_radius` about the barycenter) and reports
    /// the ball's bound, which is below the body's true distance (so at most
    /// `min_clearance`). It is typically the clearance itself (the certificate's distance
    /// queries stop once the clearance is proven) and, being computed as the barycenter's
    /// bound minus the radius, may fall below the clearance by rounding.
    pub certified_clearance: f64,
    /// Seconds of `seconds` spent in distance work: key and clearance checks, the obstacle
    /// method's distance queries, its grid and geodesic initial curve.
    pub distance_seconds: f64,
    /// The last blend radius of the barrier surface (world units; 0 when no barrier
    /// iteration ran).
    pub blend_radius: f64,
    /// Radius of the enclosing ball about the barycenter (enclosing-ball method; 0 otherwise).
    pub enclosing_radius: f64,
    /// Key intervals whose barycenter path started from a geodesic in free space (Alg. 6
    /// step 2) because the unconstrained path came too close there.
    pub geodesic_intervals: u32,
    /// Padding, always 0.
    pub reserved2: u32,
    /// Where the last optimisation started (`VM_START_*`): the curve scheme (CMD: VMD and the
    /// unconstrained motions), the enclosing-ball path's geodesic start, or for the full-shape
    /// method the enclosing-ball motion or the narrow-passage planner's paths.
    pub start: i32,
    /// Samples the narrow-passage planner drew over all key intervals (0 when it did not run).
    pub planner_samples: u32,
    /// Nodes of the polygon that was optimised: the pose count, or fewer when the sample count
    /// asks for more steps per key interval than the energy's discrete system resolves in
    /// double precision (E2, tension and smoothing: 2048; E3: 192; E1: no limit). The output
    /// poses are then samples of `vm_motion_sample`'s interpolant through the optimised
    /// polygon, and the energies are those of the optimised polygon. CMD evaluates its scheme
    /// at every output time (then `energy_affine` is computed on the resolvable layout).
    pub optimised_nodes: u32,
    /// Padding, always 0.
    pub reserved3: u32,
}

/// `vm_report.start`: the optimisation started from the curve scheme's motion (CMD).
pub const VM_START_SCHEME: i32 = 0;
/// `vm_report.start`: the enclosing-ball method's barycenter path started from geodesics in
/// free space (thesis Alg. 6 step 2).
pub const VM_START_GEODESIC: i32 = 1;
/// `vm_report.start`: the full-shape method started from the enclosing-ball motion (Alg. 8).
pub const VM_START_ENCLOSING_BALL: i32 = 2;
/// `vm_report.start`: the full-shape method started from the narrow-passage planner: for each
/// key interval a certified collision-free path found by bidirectional RRT-Connect in SE(3)
/// with passage gates, because the enclosing ball could not pass.
pub const VM_START_SAMPLING: i32 = 3;

const REPORT_FIELDS: &[usize] = &[
    offset_of!(vm_report, method) + 4,
    offset_of!(vm_report, energy) + 4,
    offset_of!(vm_report, curve_scheme) + 4,
    offset_of!(vm_report, iterations) + 4,
    offset_of!(vm_report, converged) + 4,
    offset_of!(vm_report, energy_initial) + 8,
    offset_of!(vm_report, energy_final) + 8,
    offset_of!(vm_report, energy_affine) + 8,
    offset_of!(vm_report, residual) + 8,
    offset_of!(vm_report, min_clearance) + 8,
    offset_of!(vm_report, certified) + 4,
    offset_of!(vm_report, medial_axis_fallbacks) + 4,
    offset_of!(vm_report, seconds) + 8,
    offset_of!(vm_report, backtracks) + 4,
    offset_of!(vm_report, keys_interpolated) + 4,
    offset_of!(vm_report, residual_floor) + 8,
    offset_of!(vm_report, medial_axis_refinements) + 4,
    offset_of!(vm_report, reserved) + 4,
    offset_of!(vm_report, energy_unconstrained) + 8,
    offset_of!(vm_report, certified_clearance) + 8,
    offset_of!(vm_report, distance_seconds) + 8,
    offset_of!(vm_report, blend_radius) + 8,
    offset_of!(vm_report, enclosing_radius) + 8,
    offset_of!(vm_report, geodesic_intervals) + 4,
    offset_of!(vm_report, reserved2) + 4,
    offset_of!(vm_report, start) + 4,
    offset_of!(vm_report, planner_samples) + 4,
    offset_of!(vm_report, optimised_nodes) + 4,
    offset_of!(vm_report, reserved3) + 4,
];

pub(crate) fn energy_id(kind: EnergyKind) -> i32 {
    match kind {
        EnergyKind::E1 => super::config::VM_ENERGY_E1,
        EnergyKind::E2 => super::config::VM_ENERGY_E2,
        EnergyKind::Tension(_) => super::config::VM_ENERGY_TENSION,
        EnergyKind::E3 => super::config::VM_ENERGY_E3,
        EnergyKind::Smoothing(_) => super::config::VM_ENERGY_SMOOTHING,
    }
}

/// Designs a motion through `key_count` key poses.
///
/// - `body`: the moving body (shared, read only).
/// - `scene`: obstacles, or NULL (an empty scene is the same as NULL). With obstacles, every
///   key pose must keep the configured clearance (`vm_config_set_clearance`, default 0: no
///   overlap) from every obstacle, else `VM_ERR_KEY_COLLISION` naming the key, the obstacle
///   and the signed distance. A key at exactly the clearance (touching when it is 0) is valid,
///   but no motion leaving it can be certified: every method returns `VM_ERR_INFEASIBLE`
///   naming it. Far from the origin (the keys' centre farther than 8 times their extent) the
///   solve runs in a local frame about the keys, and the motion returned is certified for its
///   world coordinates. Then the configured method runs:
///   - `VM_METHOD_AUTO`: the unconstrained VMD motion when it keeps the clearance at every
///     output pose and at `VM_CLEARANCE_SUBSTEPS − 1` points of `vm_motion_sample` between
///     consecutive poses and is certified between them; otherwise the enclosing-ball method
///     refined by the full-shape method (as `VM_METHOD_FULL_SHAPE` below; the certified
///     enclosing-ball motion when the refinement fails for any reason but a cancellation);
///     if the ball is infeasible (a passage narrower than the ball), the full-shape method from
///     the narrow-passage planner (below); if that fails too, the unconstrained motion when
///     it was clear at the checked poses and not refuted, with `certified = 0`;
///   - `VM_METHOD_CMD` / `VM_METHOD_VMD`: that motion, or `VM_ERR_INFEASIBLE` when it comes
///     closer than the clearance at a checked pose or provably between poses;
///   - `VM_METHOD_ENCLOSING_BALL` (thesis Alg. 7): the barycenter path keeps the radius of the
///     ball about the barycenter enclosing the body (`enclosing_radius`) plus the clearance —
///     computed on a barrier surface from geodesic starts (Alg. 6) — and the rotations are
///     VMD's. Conservative: openings narrower than the ball cannot be passed
///     (`VM_ERR_INFEASIBLE`, as for a key whose ball comes closer than the clearance to an
///     obstacle);
///   - `VM_METHOD_FULL_SHAPE` (thesis Alg. 8): the enclosing-ball motion optimised on the
///     barrier manifold over the rigid poses (the body's exact distance, gliding motions
///     along the contact), then certified between poses; the enclosing-ball motion is
///     returned (and named in the report) when the result is not lower in energy or cannot
///     be certified. Where the enclosing ball is infeasible it starts from the narrow-passage
///     planner instead: per key interval a certified collision-free path found by
///     bidirectional RRT-Connect in SE(3) with passage gates (at most 5000 samples per
///     interval, else `VM_ERR_INFEASIBLE` saying so); `start = VM_START_SAMPLING` and
///     `planner_samples` in the report.
///
///   The report gives the method that ran, `min_clearance` over the checked poses, the
///   certificate (`certified`, `certified_clearance`), the unconstrained energy and the time
///   spent in distance work.
/// - `keys`: `key_count ≥ 2` poses (body → world). Quaternions must have norm 1 within 1e-6.
/// - `key_times`: NULL for chord-length times in the body metric starting at 0 (then
///   consecutive keys must differ), or strictly increasing times: `key_count` of them for open
///   motions, `key_count + 1` for cyclic ones (the last is when the motion is back at key 0).
///   Any magnitude works (the motion is computed in local time `(t − t0) / span`, so epoch
///   seconds give the motion that the same times relative to the first key give), as long as
///   the output times can be told apart in double precision: `VM_ERR_INVALID_ARGUMENT`
///   (naming the key interval and the spacing of doubles there) when a key interval holds
///   more output poses than distinct doubles lie between its times (e.g. epoch times 1e-5 s
///   apart with the default 50 poses per interval, or adjacent doubles).
/// - `config`: the settings (shared, read only; its progress callback runs on this thread).
/// - `out_motion`: receives a new motion owned by the caller (release with `vm_motion_free`);
///   NULL on failure.
///
/// The output has exactly the configured number of poses, keys included at their times,
/// shared out over the key intervals in proportion to their lengths in the body metric (also
/// when times are given; the subdivision scheme with the default count: its points). CMD
/// evaluates the configured curve scheme at the output times; where its affine curve passes
/// near the medial axis of the rigid poses (a closest rotation nearly ambiguous, e.g. adjacent
/// keys nearly half a turn apart) it inserts rotation keys (`medial_axis_refinements`) and,
/// where that does not help, falls back to the geodesic of the rotations
/// (`medial_axis_fallbacks`). VMD starts from CMD and interpolates the keys whatever the
/// scheme (the smoothing energy makes them soft). Not converging within the iteration limit is
/// `VM_OK` with `converged = 0` in the report.
///
/// Threads: with obstacles, the full-shape method's per-pose distance work and the
/// certificate run on worker threads started and joined inside this call — as many as the
/// environment variable `VARMOTION_THREADS` says (a positive integer), else the available
/// cores, at most 8. The result is bitwise the same for any count; `VARMOTION_THREADS=1`
/// keeps the call on the calling thread.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (fewer than 2 keys, non-finite
/// value, quaternion norm off, times not increasing, equal consecutive keys with NULL times,
/// sample count too small, fewer keys than a clamped B-spline's degree + 1 or than E3 needs
/// (3, open), a ν count other than 0, 1 or `key_count`, a smoothing weight too small for the
/// motion: its system numerically singular), `VM_ERR_KEY_COLLISION` (a key
/// closer than the clearance to an obstacle or overlapping it), `VM_ERR_INFEASIBLE` (see the
/// methods above; the message says where and how close), `VM_ERR_CANCELLED`,
/// `VM_ERR_LIMIT`, `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_solve(
    body: *const vm_body,
    scene: *const vm_scene,
    keys: *const vm_pose,
    key_times: *const f64,
    key_count: usize,
    config: *const vm_config,
    out_motion: *mut *mut vm_motion,
) -> vm_status {
    let build = || {
        // SAFETY: live handles or NULL (contract).
        let b = unsafe { handle(body, "body")? };
        // SAFETY: as above.
        let cfg = unsafe { handle(config, "config")? };
        if key_count == 0 {
            return Err(Error::invalid(
                "key_count is 0: a motion needs at least 2 key poses",
            ));
        }
        // SAFETY: the caller guarantees key_count poses.
        let k = unsafe { slice_arg(keys, key_count, "keys")? };
        let times = if key_times.is_null() {
            None
        } else {
            let nt = if cfg.options.cyclic {
                key_count
                    .checked_add(1)
                    .ok_or_else(|| Error::invalid("key_count too large"))?
            } else {
                key_count
            };
            // SAFETY: the caller guarantees nt doubles (documented above).
            Some(unsafe { slice_arg(key_times, nt, "key_times")? })
        };
        let scene = if scene.is_null() {
            None
        } else {
            // SAFETY: live handle (contract).
            Some(unsafe { handle(scene, "scene")? })
        };
        let q: Vec<[f64; 4]> = k.iter().map(|p| p.rotation).collect();
        let t: Vec<[f64; 3]> = k.iter().map(|p| p.translation).collect();
        solve_keys(&b.inner, scene.map(|s| &s.scene), &q, &t, times, cfg)
    };
    // SAFETY: `out_motion` is NULL or writable (header contract).
    unsafe { new_handle(out_motion, "out_motion", build) }
}

/// Solves through the keys with `cfg` (the body of `vm_solve`, shared with
/// `vm_scene_file_solve`): the motion handle's contents with the report's obstacle fields.
pub(crate) fn solve_keys(
    body: &crate::kinematics::Body,
    scene: Option<&Scene>,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
    times: Option<&[f64]>,
    cfg: &vm_config,
) -> Result<vm_motion, Error> {
    let mut progress = progress_adapter(cfg);
    let scene_opts = SceneOptions {
        method: match cfg.method {
            VM_METHOD_AUTO => SceneMethod::Auto,
            VM_METHOD_ENCLOSING_BALL => SceneMethod::EnclosingBall,
            VM_METHOD_FULL_SHAPE => SceneMethod::FullShape,
            _ => SceneMethod::Unconstrained,
        },
        clearance: cfg.clearance,
        ..Default::default()
    };
    let empty = Scene::new();
    let s = scene.unwrap_or(&empty);
    let (motion, r) = solve_in_scene(
        body,
        s,
        q,
        t,
        times,
        &cfg.options,
        &scene_opts,
        &mut progress,
    )?;
    let method = match r.method {
        MethodRan::Cmd => VM_METHOD_CMD,
        MethodRan::Vmd => VM_METHOD_VMD,
        MethodRan::EnclosingBall => VM_METHOD_ENCLOSING_BALL,
        MethodRan::FullShape => VM_METHOD_FULL_SHAPE,
    };
    let mut obstacle = ObstacleInfo::free(motion.report().energy_final);
    obstacle.energy_unconstrained = r.energy_unconstrained;
    obstacle.certified_clearance = r.certified_distance;
    obstacle.distance_seconds = r.distance_seconds;
    if let Some(ball) = &r.ball {
        obstacle.blend_radius = ball.path.blend_radius;
        obstacle.enclosing_radius = ball.radius;
        obstacle.geodesic_intervals = ball.path.geodesic_intervals.min(u32::MAX as usize) as u32;
        if ball.path.geodesic_intervals > 0 {
            obstacle.start = VM_START_GEODESIC;
        }
    }
    if let (Some(fs), MethodRan::FullShape) = (&r.full_shape, r.method) {
        obstacle.blend_radius = fs.blend_radius;
        obstacle.start = if r.planner.is_some() {
            VM_START_SAMPLING
        } else {
            VM_START_ENCLOSING_BALL
        };
    }
    if let Some(p) = &r.planner {
        obstacle.planner_samples = p.samples.min(u32::MAX as usize) as u32;
    }
    Ok(vm_motion {
        method,
        energy: energy_id(cfg.options.energy),
        scheme: cfg.scheme,
        certified: r.certified,
        min_clearance: r.clearance.min_distance,
        obstacle,
        inner: motion,
    })
}

/// The optimiser's progress callback calling the config's C callback (if any).
pub(crate) fn progress_adapter(
    cfg: &vm_config,
) -> impl FnMut(&crate::optimize::IterationInfo) -> bool + '_ {
    let max_iterations = cfg.options.optim.max_iterations.min(u32::MAX as usize) as u32;
    move |info: &crate::optimize::IterationInfo| -> bool {
        match cfg.progress {
            None => true,
            Some(cb) => {
                let p = vm_progress {
                    struct_size: std::mem::size_of::<vm_progress>() as u32,
                    iteration: info.iteration.min(u32::MAX as usize) as u32,
                    max_iterations,
                    reserved: 0,
                    energy: info.energy,
                    residual: info.residual,
                    blend_radius: info.blend_radius,
                };
                // SAFETY: the callback and user_data were supplied by the caller, who
                // guarantees they are valid to call on this thread (header contract).
                unsafe { cb(cfg.user_data, &p) == 0 }
            }
        }
    }
}

/// Smooths a dense (e.g. noisy) motion (thesis Remark 4.7, Fig. 5.4): the poses marked in
/// `fixed_mask` stay exactly in place, the others are moved by the optimiser to lower the
/// configured energy, for the configured number of iterations or until the configured
/// tolerance is met (`vm_config_set_iterations`). The barycenter path decouples (Thm. 6) and is
/// set to its exact optimum; the iterations move the rotations.
///
/// - `body`: the moving body (shared, read only).
/// - `poses`: `count` poses (body → world), quaternions of norm 1 within 1e-6, at least 3 (4
///   for E3).
/// - `times`: NULL for chord-length times in the body metric starting at 0, or strictly
///   increasing times: `count` of them for open motions, `count + 1` for cyclic ones (the last
///   is when the motion is back at pose 0).
/// - `fixed_mask`, `mask_len`: `mask_len = count` bytes, 1 to hold pose i fixed, 0 to let it
///   move (other values are `VM_ERR_INVALID_ARGUMENT`); or NULL with `mask_len = 0` for no
///   fixed pose. Open motions need at least 2 fixed poses with E2 (3 with E3, 1 with E1 or
///   tension w > 0), cyclic ones 1; with `VM_ENERGY_SMOOTHING` (every pose becomes a soft key
///   with weight μ) none.
/// - `config`: energy, cyclic flag, iteration limit and tolerance, step rule and progress
///   callback (shared, read only); method, curve scheme and sample count do not apply.
/// - `out_motion`: receives a new motion owned by the caller (release with `vm_motion_free`)
///   with the `count` smoothed poses at the input times; NULL on failure. Its keys
///   (`vm_motion_key_indices`) are the fixed poses, reproduced exactly as given. The report
///   names `VM_METHOD_VMD`, curve scheme -1, and `energy_initial` is the input's energy.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (too few poses or fixed poses,
/// `mask_len` not `count`, a mask value other than 0/1, non-finite value, quaternion norm
/// off, times not increasing or of the wrong count, equal consecutive poses with NULL times,
/// a smoothing weight too small for the motion: its system numerically singular),
/// `VM_ERR_CANCELLED`, `VM_ERR_LIMIT` (more than `VM_MAX_SAMPLE_COUNT` poses; or, with an
/// energy without data term, more than 2047 free poses in a row for E2 and tension, 191 for
/// E3: their discrete system is not resolved in double precision, so fix more poses or use
/// the smoothing energy), `VM_ERR_INTERNAL`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn vm_smooth_motion(
    body: *const vm_body,
    poses: *const vm_pose,
    times: *const f64,
    count: usize,
    fixed_mask: *const u8,
    mask_len: usize,
    config: *const vm_config,
    out_motion: *mut *mut vm_motion,
) -> vm_status {
    let build = || {
        // SAFETY: live handles or NULL (contract).
        let b = unsafe { handle(body, "body")? };
        // SAFETY: as above.
        let cfg = unsafe { handle(config, "config")? };
        if count > crate::motion::MAX_SAMPLE_COUNT {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "count = {count} exceeds the limit of {} poses",
                    crate::motion::MAX_SAMPLE_COUNT
                ),
            ));
        }
        // SAFETY: the caller guarantees `count` poses.
        let p = unsafe { slice_arg(poses, count, "poses")? };
        let fixed: Vec<bool> = if mask_len == 0 && fixed_mask.is_null() {
            vec![false; count]
        } else {
            if mask_len != count {
                return Err(Error::invalid(format!(
                    "mask_len = {mask_len} but count = {count}: the fixed mask needs one entry \
                     per pose"
                )));
            }
            // SAFETY: the caller guarantees `mask_len` bytes at `fixed_mask`.
            let mask = unsafe { slice_arg(fixed_mask, mask_len, "fixed_mask")? };
            let mut out = Vec::with_capacity(count);
            for (i, &v) in mask.iter().enumerate() {
                match v {
                    0 => out.push(false),
                    1 => out.push(true),
                    _ => {
                        return Err(Error::invalid(format!(
                            "fixed_mask[{i}] = {v}: use 0 (free) or 1 (fixed)"
                        )));
                    }
                }
            }
            out
        };
        let t = if times.is_null() {
            None
        } else {
            let nt = if cfg.options.cyclic {
                count
                    .checked_add(1)
                    .ok_or_else(|| Error::invalid("count too large"))?
            } else {
                count
            };
            // SAFETY: the caller guarantees nt doubles (documented above).
            Some(unsafe { slice_arg(times, nt, "times")? })
        };
        let q: Vec<[f64; 4]> = p.iter().map(|x| x.rotation).collect();
        let tr: Vec<[f64; 3]> = p.iter().map(|x| x.translation).collect();
        let mut progress = progress_adapter(cfg);
        let motion = smooth(&b.inner, &q, &tr, t, &fixed, &cfg.options, &mut progress)?;
        Ok(vm_motion {
            method: VM_METHOD_VMD,
            energy: energy_id(cfg.options.energy),
            scheme: -1,
            certified: true,
            min_clearance: f64::INFINITY,
            obstacle: ObstacleInfo::free(motion.report().energy_final),
            inner: motion,
        })
    };
    // SAFETY: `out_motion` is NULL or writable (header contract).
    unsafe { new_handle(out_motion, "out_motion", build) }
}

/// Writes the number of output poses to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_pose_count(
    motion: *const vm_motion,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, m.inner.pose_count(), "out_count") }
    })
}

/// Copies the output poses into `out` (room for `capacity` poses). Rotations are unit
/// quaternions (w, x, y, z) to 1e-12, sign-continuous (consecutive dot products ≥ 0); key
/// poses are reproduced as given (normalised, sign adjusted for continuity).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_poses(
    motion: *const vm_motion,
    out: *mut vm_pose,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        let (q, t) = (m.inner.quaternions(), m.inner.translations());
        // SAFETY: the caller guarantees `capacity` writable poses.
        unsafe { copy_poses(out, capacity, q, t, "poses") }
    })
}

/// Copies the output poses' times into `out` (room for `capacity` doubles). Cyclic motions
/// exclude the closing time (see `vm_motion_time_range`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_times(
    motion: *const vm_motion,
    out: *mut f64,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        let t = m.inner.times();
        // SAFETY: the caller guarantees `capacity` writable doubles.
        unsafe { copy_to_buffer(out, capacity, t.len(), "times", |i| t[i]) }
    })
}

/// Writes the number of key poses of the motion (as passed to `vm_solve`) to `*out_count`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_key_count(
    motion: *const vm_motion,
    out_count: *mut usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        // SAFETY: out_count is NULL or writable (contract).
        unsafe { write_out(out_count, m.inner.key_indices().len(), "out_count") }
    })
}

/// Copies the index of every key pose among the output poses into `out` (room for
/// `capacity` entries; query the count with `vm_motion_key_count`).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_BUFFER_TOO_SMALL` (nothing written).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_key_indices(
    motion: *const vm_motion,
    out: *mut usize,
    capacity: usize,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        let k = m.inner.key_indices();
        // SAFETY: the caller guarantees `capacity` writable entries.
        unsafe { copy_to_buffer(out, capacity, k.len(), "key indices", |i| k[i]) }
    })
}

/// Writes the motion's time range: the first output time and, for open motions, the last
/// one; for cyclic motions the time at which the motion is back at its first pose (the end of
/// the period).
///
/// Returns `VM_OK`, `VM_ERR_NULL`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_time_range(
    motion: *const vm_motion,
    out_start: *mut f64,
    out_end: *mut f64,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        if out_start.is_null() {
            return Err(null_error("out_start"));
        }
        if out_end.is_null() {
            return Err(null_error("out_end"));
        }
        let t = m.inner.times();
        let end = m.inner.period_end().unwrap_or(t[t.len() - 1]);
        // SAFETY: both non-NULL and writable by contract.
        unsafe {
            out_start.write(t[0]);
            out_end.write(end);
        }
        Ok(())
    })
}

/// Evaluates the motion at time `t`: the C² interpolant through the output poses (CMD with
/// the natural, or for cyclic motions periodic, cubic spline through them, in local time),
/// which returns every output pose exactly at its time. When `vm_report.optimised_nodes` is
/// below the pose count, the spline runs through the optimised polygon's nodes and the output
/// poses are its samples. Open motions: `t` must lie in the time range; cyclic motions wrap
/// `t` modulo the period. The quaternion's sign follows the output pose at or before `t`.
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (t not finite or out of range).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_sample(
    motion: *const vm_motion,
    t: f64,
    out_pose: *mut vm_pose,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        if out_pose.is_null() {
            return Err(null_error("out_pose"));
        }
        let (q, tr) = m.inner.sample(t)?;
        // SAFETY: non-NULL, writable by contract.
        unsafe {
            out_pose.write(vm_pose {
                rotation: q,
                translation: tr,
            })
        };
        Ok(())
    })
}

/// Writes the solve's report into `*report` (set `report->struct_size` first).
///
/// Returns `VM_OK`, `VM_ERR_NULL`, `VM_ERR_INVALID_ARGUMENT` (`struct_size` < 4).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_report(
    motion: *const vm_motion,
    report: *mut vm_report,
) -> vm_status {
    guard(|| {
        // SAFETY: live handle or NULL.
        let m = unsafe { handle(motion, "motion")? };
        let r = m.inner.report();
        let out = vm_report {
            struct_size: 0,
            method: m.method,
            energy: m.energy,
            curve_scheme: m.scheme,
            iterations: r.iterations.min(u32::MAX as usize) as u32,
            converged: r.converged as i32,
            energy_initial: r.energy_initial,
            energy_final: r.energy_final,
            energy_affine: r.energy_affine,
            residual: r.residual,
            min_clearance: m.min_clearance,
            certified: m.certified as i32,
            medial_axis_fallbacks: r.medial_axis_fallbacks.min(u32::MAX as usize) as u32,
            seconds: r.seconds,
            backtracks: r.backtracks.min(u32::MAX as usize) as u32,
            keys_interpolated: r.keys_interpolated as i32,
            residual_floor: r.residual_floor,
            medial_axis_refinements: r.medial_axis_refinements.min(u32::MAX as usize) as u32,
            reserved: 0,
            energy_unconstrained: m.obstacle.energy_unconstrained,
            certified_clearance: m.obstacle.certified_clearance,
            distance_seconds: m.obstacle.distance_seconds,
            blend_radius: m.obstacle.blend_radius,
            enclosing_radius: m.obstacle.enclosing_radius,
            geodesic_intervals: m.obstacle.geodesic_intervals,
            reserved2: 0,
            start: m.obstacle.start,
            planner_samples: m.obstacle.planner_samples,
            optimised_nodes: r.optimised_nodes.min(u32::MAX as usize) as u32,
            reserved3: 0,
        };
        // SAFETY: `report` is valid for its declared struct_size (contract).
        unsafe { write_sized(report, &out, REPORT_FIELDS, "report") }
    })
}

/// Releases a motion (from `vm_solve` or `vm_smooth_motion`). NULL is a no-op.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn vm_motion_free(motion: *mut vm_motion) {
    guard_void(|| {
        if !motion.is_null() {
            // SAFETY: created by vm_solve or vm_smooth_motion and not freed before.
            drop(unsafe { Box::from_raw(motion) });
        }
    })
}
