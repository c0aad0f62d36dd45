//! Motion design: CMD (Alg. 2), VMD (Alg. 5), motion smoothing (Remark 4.7) and the motion
//! that a solve returns.

pub mod cmd;
pub mod discretize;
pub mod smooth;

use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::curves::{CubicSpline, Scheme};
use crate::error::{Error, Result, try_vec};
use crate::kinematics::pose::{MEDIAL_AXIS_MARGIN, fit_rotation_bounded};
use crate::kinematics::{Body, Pose};
use crate::optimize::{
    EnergyKind, EnergyOperator, IterationInfo, OptimOptions, RotationManifold,
    minimize_with_targets, unconstrained_minimizer_with_targets,
};

pub use cmd::MAX_REFINEMENT_ROUNDS;
pub use discretize::{
    DEFAULT_STEPS_PER_INTERVAL, MAX_COORDINATE, MAX_SAMPLE_COUNT, QUATERNION_NORM_TOLERANCE,
};
pub use smooth::smooth;

/// How the motion is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// CMD (Alg. 2): the curve scheme applied to the keys' affine maps, projected onto the
    /// rigid poses. Fast; does not minimise the energy.
    Cmd,
    /// VMD (Alg. 5): CMD as the start, then the projected-gradient optimiser.
    Vmd,
}

/// What CMD does where its affine curve comes near the medial axis of the rigid poses
/// (sect. 3.3: the closest rotation nearly ambiguous).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MedialAxisPolicy {
    /// Insert rotation keys (the geodesic midpoint of the flagged control interval's end
    /// rotations, at its parameter midpoint) for up to [`MAX_REFINEMENT_ROUNDS`] rounds, then
    /// fall back to the geodesic where that did not help. Keeps the scheme's smoothness where
    /// refinement succeeds.
    #[default]
    Refine,
    /// Replace the flagged control intervals by the geodesic of their end rotations at once.
    Geodesic,
    /// Do nothing (diagnostics: the raw projection, which may jump).
    Ignore,
}

/// Options of [`solve`].
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// The energy VMD minimises (and in which CMD's energy is reported).
    pub energy: EnergyKind,
    /// Closed motion: back at key 0 at the last key time.
    pub cyclic: bool,
    /// CMD or VMD.
    pub method: Method,
    /// The CMD curve scheme (also VMD's start).
    pub scheme: Scheme,
    /// What CMD does near the medial axis.
    pub medial_axis: MedialAxisPolicy,
    /// Total number of output poses (`None`: 50 per key interval, + 1 for open motions; for
    /// the subdivision scheme the points of its rounds, `2^rounds` steps per key interval).
    pub sample_count: Option<usize>,
    /// Optimiser settings.
    pub optim: OptimOptions,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            energy: EnergyKind::E2,
            cyclic: false,
            method: Method::Vmd,
            scheme: Scheme::Cubic,
            medial_axis: MedialAxisPolicy::Refine,
            sample_count: None,
            optim: OptimOptions::default(),
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, Default)]
pub struct SolveReport {
    /// The method that ran.
    pub method: Option<Method>,
    /// Optimiser iterations (0 for CMD).
    pub iterations: usize,
    /// Whether the optimiser met its tolerance (CMD: true, nothing to converge).
    pub converged: bool,
    /// Discrete energy of the start (CMD; for smoothing the input motion), per unit mass.
    pub energy_initial: f64,
    /// Discrete energy of the result, per unit mass.
    pub energy_final: f64,
    /// Energy of the unconstrained affine minimiser with the same fixed poses and data (a
    /// lower bound).
    pub energy_affine: f64,
    /// Final relative tangential residual `‖T v‖_Q / ‖X‖_Q` (0 for CMD).
    pub residual: f64,
    /// Estimated rounding floor of the relative residual (0 if never estimated): the
    /// optimiser counts reaching it as convergence, since no floating-point polygon can do
    /// much better.
    pub residual_floor: f64,
    /// Rotation keys CMD inserted where its affine curve came near the medial axis.
    pub medial_axis_refinements: usize,
    /// Control intervals where refinement did not clear the medial axis and the CMD samples
    /// were replaced by the geodesic (slerp) of the principal-frame rotations.
    pub medial_axis_fallbacks: usize,
    /// Whether every key pose is reproduced exactly by its output pose (false for
    /// approximating CMD schemes and for smoothing energies, which move the keys).
    pub keys_interpolated: bool,
    /// Armijo step halvings.
    pub backtracks: usize,
    /// Nodes of the polygon that was optimised: the pose count, or fewer where the sample
    /// count asks for more steps per key interval than the energy's discrete system resolves
    /// in double precision ([`discretize::max_steps_per_interval`]); the output poses are then
    /// samples of the optimised polygon's C² interpolant, and the energies are those of the
    /// optimised polygon.
    pub optimised_nodes: usize,
    /// Wall-clock seconds of the solve.
    pub seconds: f64,
    /// Energy after each optimiser iteration (rotation part + translation part).
    pub energies: Vec<f64>,
}

/// A computed motion: the output poses with their times, and the C² interpolant through them.
///
/// The interpolant runs in local time `u = (t − t0) / span ∈ [0, 1]` (`t0` the first key
/// time, `span` the motion's duration), so that neither its knots nor its evaluation depend
/// on the magnitude of the caller's times: key times stamped in epoch seconds give the motion
/// that the same times relative to the first key give.
#[derive(Debug, Clone)]
pub struct Motion {
    body: Body,
    cyclic: bool,
    /// Output times in the caller's unit; cyclic motions append the period's end.
    times: Vec<f64>,
    /// Output poses in the principal frame.
    poses: Vec<Pose>,
    /// User-frame rotations (sign-continuous, w-first) and translations.
    quaternions: Vec<[f64; 4]>,
    translations: Vec<[f64; 3]>,
    key_nodes: Vec<usize>,
    /// First key time and duration: `t = t0 + span·u`.
    t0: f64,
    span: f64,
    /// The interpolant's knots in local time (cyclic: with the period's end, 1).
    knots: Vec<f64>,
    /// The output poses' local times when they are samples of the interpolant rather than
    /// its knots (cyclic: with the period's end).
    resampled: Option<Vec<f64>>,
    spline: CubicSpline,
    report: SolveReport,
}

/// Checks the energy's parameters.
pub(crate) fn validate_energy(energy: EnergyKind) -> Result<()> {
    match energy {
        EnergyKind::Tension(w) if !(w >= 0.0) || !w.is_finite() => Err(Error::invalid(format!(
            "tension weight {w} must be finite and non-negative",
            w = crate::error::num(w)
        ))),
        EnergyKind::Smoothing(mu) if !(mu > 0.0) || !mu.is_finite() => {
            Err(Error::invalid(format!(
                "smoothing weight {mu} must be finite and positive",
                mu = crate::error::num(mu)
            )))
        }
        _ => Ok(()),
    }
}

/// Designs a motion through the key poses (`quaternions` w-first, body → world). `times`:
/// open motions `n` strictly increasing values, cyclic `n + 1`; `None`: chord length in the
/// body metric. `progress` is called once per optimiser iterate; `false` cancels.
///
/// CMD evaluates `opts.scheme` at the node times. VMD always interpolates the keys (they are
/// its fixed nodes, also when CMD's scheme is approximating), except with the smoothing
/// energy, whose keys are soft: every node is free and the keys enter through the data term.
pub fn solve(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<Motion> {
    let start = Instant::now();
    let optimise = opts.method == Method::Vmd;
    let mut prep = prepare_with(body, quaternions, translations, times, opts, optimise)?;
    if optimise {
        prep.fix_keys();
        optimize_into_report(
            &prep.op,
            &prep.fixed,
            prep.targets12.as_deref(),
            None,
            &mut prep.x,
            &prep.w,
            &opts.optim,
            prep.energy_scale,
            progress,
            &mut prep.report,
        )?;
        if prep.soft {
            prep.exact.iter_mut().for_each(|e| *e = false);
        }
    }
    let mut m = prep.finish(body, opts.cyclic)?;
    m.report.seconds = start.elapsed().as_secs_f64();
    Ok(m)
}

/// A solve set up up to CMD: validated keys, the node layout, the energy in unit time and
/// CMD's polygon (the start of every optimisation).
#[derive(Clone)]
pub(crate) struct Prepared {
    pub(crate) keys: Vec<discretize::Key>,
    pub(crate) t0: f64,
    pub(crate) span: f64,
    pub(crate) energy_scale: f64,
    /// The layout of the optimised polygon (the output's, unless that has more steps per key
    /// interval than the energy resolves).
    pub(crate) lay: discretize::NodeLayout,
    /// The output layout where it differs from `lay` (its poses are then samples of the
    /// interpolant through `lay`'s nodes).
    pub(crate) out: Option<discretize::NodeLayout>,
    /// Output times in the caller's unit (cyclic: with the period's end).
    pub(crate) out_times: Vec<f64>,
    pub(crate) w: [f64; 3],
    /// The polygon, 12 numbers per node (principal frame).
    pub(crate) x: Vec<f64>,
    /// Per key: whether its output pose is the key exactly.
    pub(crate) exact: Vec<bool>,
    pub(crate) op: EnergyOperator,
    pub(crate) fixed: Vec<bool>,
    pub(crate) soft: bool,
    pub(crate) targets12: Option<Vec<f64>>,
    pub(crate) report: SolveReport,
}

/// Validates the input, lays out the nodes and runs CMD (see [`solve`]) on the layout an
/// optimisation resolves (the obstacle methods optimise whatever `opts.method` says).
pub(crate) fn prepare(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
) -> Result<Prepared> {
    prepare_with(body, quaternions, translations, times, opts, true)
}

/// [`prepare`]; with `optimise = false` (CMD's own motion) the layout is the output's
/// whatever its size (nothing is solved on it but the affine bound, which then uses the
/// resolvable layout).
pub(crate) fn prepare_with(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    optimise: bool,
) -> Result<Prepared> {
    validate_energy(opts.energy)?;
    let keys = discretize::validate_keys(body, quaternions, translations)?;
    #[cfg(feature = "panic-test-hook")]
    crate::testing::maybe_panic();
    let nk = keys.len();
    opts.scheme.validate(nk, opts.cyclic)?;
    // Also CMD: its energy is evaluated (and bounded below by the affine minimiser).
    let needed = opts.energy.required_fixed(opts.cyclic);
    if nk < needed {
        return Err(Error::invalid(format!(
            "{nk} keys are too few for this energy: an open motion minimising it needs at \
             least {needed} keys (with fewer, motions of zero energy pass through them all)"
        )));
    }
    let user_times = discretize::key_times(body, &keys, times, opts.cyclic)?;
    // Work in unit time (the motion spans [0, 1]) so that energies neither overflow nor
    // underflow for any time unit; weights and scheme parameters with time units are
    // converted, and energies are reported in the caller's units.
    let (t0, span, key_times) = discretize::unit_times(&user_times)?;
    let (energy, energy_scale) = energy_in_unit_time(opts.energy, span);
    let scheme = scheme_in_unit_time(&opts.scheme, span);
    let chords = discretize::key_chords(body, &keys, opts.cyclic);
    let out_lay = match (&scheme, opts.sample_count) {
        (Scheme::Subdivision { rounds }, None) => {
            discretize::layout_uniform(&key_times, opts.cyclic, 1usize << rounds)?
        }
        _ => discretize::layout(&key_times, &chords, opts.cyclic, opts.sample_count)?,
    };
    // Refused before any work when the output times cannot be told apart.
    let out_times = discretize::user_node_times(&out_lay, &user_times, t0, span, opts.cyclic)?;
    // CMD evaluates its scheme at every output time; optimised polygons have at most the
    // steps per key interval that the energy's discrete system resolves.
    let coarse = discretize::coarsened(&out_lay, &key_times, opts.cyclic, energy);
    let (lay, out) = match coarse {
        Some(c) if optimise => (c, Some(out_lay)),
        _ => (out_lay, None),
    };
    let n = lay.count;
    let w = body.weights();

    let c = cmd::cmd(
        &keys,
        &key_times,
        &chords,
        &lay,
        &scheme,
        opts.cyclic,
        opts.medial_axis,
        &w,
    )?;
    let x = c.x;
    let exact: Vec<bool> = c.key_matched;

    let mut op = EnergyOperator::new(&lay.times, opts.cyclic, energy)?;
    let soft = energy.has_data();
    let mut targets12: Option<Vec<f64>> = None;
    if let EnergyKind::Smoothing(mu) = energy {
        op.add_data(&lay.key_nodes, mu)?;
        let mut p = try_vec(n * 12, 0.0, "data targets")?;
        for (k, &kn) in lay.key_nodes.iter().enumerate() {
            p[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
        }
        targets12 = Some(p);
    }
    let g12 = metric12(&w);
    let mut fixed = vec![false; n];
    if !soft {
        for &kn in &lay.key_nodes {
            fixed[kn] = true;
        }
    }
    let energy_initial = caller_energy(op.objective(&x, &g12, targets12.as_deref()), energy_scale);
    let mut report = SolveReport {
        method: Some(opts.method),
        energy_initial,
        energy_final: energy_initial,
        medial_axis_refinements: c.refinements,
        medial_axis_fallbacks: c.fallbacks,
        converged: true,
        ..Default::default()
    };
    // Lower bound: the unconstrained (affine) minimiser through the keys.
    {
        let mut p = x.clone();
        for (k, &kn) in lay.key_nodes.iter().enumerate() {
            p[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
        }
        match discretize::coarsened(&lay, &key_times, opts.cyclic, energy) {
            // CMD at more steps than the energy's system resolves: the bound on the
            // resolvable layout.
            Some(c) => {
                let mut cop = EnergyOperator::new(&c.times, opts.cyclic, energy)?;
                let mut ct = None;
                if let EnergyKind::Smoothing(mu) = energy {
                    cop.add_data(&c.key_nodes, mu)?;
                    let mut t = try_vec(c.count * 12, 0.0, "data targets")?;
                    for (k, &kn) in c.key_nodes.iter().enumerate() {
                        t[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
                    }
                    ct = Some(t);
                }
                let mut cfixed = vec![false; c.count];
                let mut cp = try_vec(c.count * 12, 0.0, "affine minimiser")?;
                for (k, &kn) in c.key_nodes.iter().enumerate() {
                    cfixed[kn] = !soft;
                    cp[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
                }
                unconstrained_minimizer_with_targets(&cop, ct.as_deref(), &cfixed, &mut cp, 12)?;
                report.energy_affine =
                    caller_energy(cop.objective(&cp, &g12, ct.as_deref()), energy_scale);
            }
            None => {
                unconstrained_minimizer_with_targets(
                    &op,
                    targets12.as_deref(),
                    &fixed,
                    &mut p,
                    12,
                )?;
                report.energy_affine =
                    caller_energy(op.objective(&p, &g12, targets12.as_deref()), energy_scale);
            }
        }
    }
    report.optimised_nodes = n;
    Ok(Prepared {
        keys,
        t0,
        span,
        energy_scale,
        lay,
        out,
        out_times,
        w,
        x,
        exact,
        op,
        fixed,
        soft,
        targets12,
        report,
    })
}

impl Prepared {
    /// Puts the keys exactly at their nodes (VMD interpolates whatever CMD's scheme did
    /// there); no-op for soft keys.
    pub(crate) fn fix_keys(&mut self) {
        if self.soft {
            return;
        }
        for (k, &kn) in self.lay.key_nodes.iter().enumerate() {
            self.x[kn * 12..(kn + 1) * 12].copy_from_slice(&self.keys[k].pose.to_vec12());
            self.exact[k] = true;
        }
    }

    /// The motion of the polygon `self.x`.
    pub(crate) fn finish(self, body: &Body, cyclic: bool) -> Result<Motion> {
        let Prepared {
            keys,
            t0,
            span,
            lay,
            out,
            out_times,
            x,
            exact,
            mut report,
            ..
        } = self;
        let output = out.as_ref().unwrap_or(&lay);
        report.keys_interpolated = exact.iter().all(|&e| e);
        let mut exact_nodes = vec![None; output.count];
        for (k, &kn) in output.key_nodes.iter().enumerate() {
            if exact[k] {
                exact_nodes[kn] = Some(k);
            }
        }
        let user: Vec<([f64; 4], [f64; 3])> = keys
            .iter()
            .map(|k| (quat_wxyz(&k.quaternion), k.translation.into()))
            .collect();
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Error::internal(
                "the solve produced a non-finite pose; please report this input as a bug",
            ));
        }
        let resample = out.as_ref().map(|o| o.times.as_slice());
        Motion::from_nodes(
            body,
            cyclic,
            (t0, span),
            lay.times.clone(),
            &x,
            resample,
            out_times,
            output.key_nodes.clone(),
            &exact_nodes,
            &user,
            report,
        )
    }
}

/// An energy `e` of the unit-time motion in the caller's time unit, `e · scale`: 0 stays 0
/// when `scale` overflows to +∞ (a zero-energy motion over a time span of 1e-300).
pub(crate) fn caller_energy(e: f64, scale: f64) -> f64 {
    if e == 0.0 { 0.0 } else { e * scale }
}

/// The energy in unit time and the factor that converts its values back to the caller's
/// time unit: with `u = span·u'`, k-th derivatives scale by `span^{-k}`, so `∫‖x⁽ᵏ⁾‖² du`
/// scales by `span^{1−2k}`; weights in 1/time² (tension) and 1/time³ (smoothing) convert so
/// that the minimiser is the same.
///
/// A converted weight is capped at [`MAX_UNIT_WEIGHT`]: for long spans `w·span²` and
/// `μ·span³` overflow (an infinite weight made the system's entries infinite, an internal
/// error), and from far below the cap on the other terms are invisible in double precision,
/// so the minimiser is the cap's.
pub(crate) fn energy_in_unit_time(energy: EnergyKind, span: f64) -> (EnergyKind, f64) {
    match energy {
        EnergyKind::E1 => (EnergyKind::E1, 1.0 / span),
        EnergyKind::E2 => (EnergyKind::E2, span.powi(-3)),
        EnergyKind::Tension(w) => (
            EnergyKind::Tension(unit_weight(w, span * span)),
            span.powi(-3),
        ),
        EnergyKind::E3 => (EnergyKind::E3, span.powi(-5)),
        EnergyKind::Smoothing(mu) => (
            EnergyKind::Smoothing(unit_weight(mu, span.powi(3))),
            span.powi(-3),
        ),
    }
}

/// Largest tension or smoothing weight in unit time (see [`energy_in_unit_time`]): the
/// stencils of the other energy terms are at most about `n³ ≤ 10²⁰` for the
/// `MAX_SAMPLE_COUNT` poses, 80 orders of magnitude below.
pub(crate) const MAX_UNIT_WEIGHT: f64 = 1e100;

/// `weight · factor` capped at [`MAX_UNIT_WEIGHT`] (0 stays 0 when the factor overflows).
pub(crate) fn unit_weight(weight: f64, factor: f64) -> f64 {
    if weight == 0.0 {
        0.0
    } else {
        (weight * factor).min(MAX_UNIT_WEIGHT)
    }
}

/// A curve scheme in unit time: tension σ and ν (both in 1/time) scale with the span.
fn scheme_in_unit_time(scheme: &Scheme, span: f64) -> Scheme {
    match scheme {
        Scheme::Tension { tension } => Scheme::Tension {
            tension: tension * span,
        },
        Scheme::Nu { nu } => Scheme::Nu {
            nu: nu.iter().map(|v| v * span).collect(),
        },
        other => other.clone(),
    }
}

/// Runs [`optimize_split`] and records its outcome in `report`, with energies (reported and
/// passed to `progress`) converted back to the caller's time unit by `energy_scale`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn optimize_into_report(
    op: &EnergyOperator,
    fixed: &[bool],
    targets12: Option<&[f64]>,
    translations: Option<&[f64]>,
    x: &mut [f64],
    w: &[f64; 3],
    optim: &OptimOptions,
    energy_scale: f64,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
    report: &mut SolveReport,
) -> Result<()> {
    let mut scaled = |info: &IterationInfo| {
        progress(&IterationInfo {
            energy: caller_energy(info.energy, energy_scale),
            ..*info
        })
    };
    let (e_final, opt) =
        optimize_split(op, fixed, targets12, translations, x, w, optim, &mut scaled)?;
    report.iterations = opt.iterations;
    report.converged = opt.converged;
    report.residual = opt.residual;
    report.residual_floor = opt.residual_floor;
    report.backtracks = opt.backtracks;
    report.energies = opt
        .energies
        .iter()
        .map(|&e| caller_energy(e, energy_scale))
        .collect();
    report.energy_final = caller_energy(e_final, energy_scale);
    Ok(())
}

/// Summary of [`optimize_split`].
pub(crate) struct SplitReport {
    pub(crate) iterations: usize,
    pub(crate) converged: bool,
    pub(crate) residual: f64,
    pub(crate) residual_floor: f64,
    pub(crate) backtracks: usize,
    pub(crate) energies: Vec<f64>,
}

/// Minimises the energy over rigid polygons `x` (12 numbers per node) with `fixed` nodes held:
/// the barycenter path decouples (Thm. 6; with a data term too, since the metric and the data
/// term split into translation and rotation parts) and is the exact discrete minimiser, or
/// `translations` (3 numbers per node) when given (the obstacle-avoiding path of VMDPO I); the
/// rotations are optimised on M^3 (Alg. 5 step 3). Returns the final energy.
#[allow(clippy::too_many_arguments)]
pub(crate) fn optimize_split(
    op: &EnergyOperator,
    fixed: &[bool],
    targets12: Option<&[f64]>,
    translations: Option<&[f64]>,
    x: &mut [f64],
    w: &[f64; 3],
    optim: &OptimOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<(f64, SplitReport)> {
    let n = op.nodes();
    let split = |v: &[f64]| -> Result<(Vec<f64>, Vec<f64>)> {
        let mut t = try_vec(n * 3, 0.0, "translations")?;
        let mut r = try_vec(n * 9, 0.0, "rotations")?;
        for i in 0..n {
            t[i * 3..(i + 1) * 3].copy_from_slice(&v[i * 12..i * 12 + 3]);
            r[i * 9..(i + 1) * 9].copy_from_slice(&v[i * 12 + 3..(i + 1) * 12]);
        }
        Ok((t, r))
    };
    let (mut trans, mut rot) = split(x)?;
    let (pt, pr) = match targets12 {
        Some(p) => {
            let (a, b) = split(p)?;
            (Some(a), Some(b))
        }
        None => (None, None),
    };
    match translations {
        Some(path) if path.len() == n * 3 => trans.copy_from_slice(path),
        Some(_) => return Err(Error::internal("optimize_split: translation path size")),
        None => unconstrained_minimizer_with_targets(op, pt.as_deref(), fixed, &mut trans, 3)?,
    }
    let e_trans = op.objective(&trans, &[1.0; 3], pt.as_deref());
    let manifold = RotationManifold::new(*w);
    let mut cb = |info: &IterationInfo| {
        progress(&IterationInfo {
            energy: info.energy + e_trans,
            ..*info
        })
    };
    let or = minimize_with_targets(
        &manifold,
        op,
        pr.as_deref(),
        fixed,
        &mut rot,
        optim,
        &mut cb,
    )?;
    for i in 0..n {
        x[i * 12..i * 12 + 3].copy_from_slice(&trans[i * 3..(i + 1) * 3]);
        x[i * 12 + 3..(i + 1) * 12].copy_from_slice(&rot[i * 9..(i + 1) * 9]);
    }
    let g12 = metric12(w);
    let e = op.objective(x, &g12, targets12);
    Ok((
        e,
        SplitReport {
            iterations: or.iterations,
            converged: or.converged,
            residual: or.residual,
            residual_floor: or.residual_floor,
            backtracks: or.backtracks,
            energies: or.energies.iter().map(|e| e + e_trans).collect(),
        },
    ))
}

/// A CMD key interval whose largest angular step between consecutive samples exceeds this
/// multiple of its mean step (and [`SUDDEN_STEP_MIN_ANGLE`]) counts as passing near the
/// medial axis.
pub(crate) const SUDDEN_STEP_RATIO: f64 = 4.0;
/// Angular steps below this (radians) are never "sudden".
pub(crate) const SUDDEN_STEP_MIN_ANGLE: f64 = 0.1;

/// Rotation angle of a rotation matrix, stable near 0 and π.
pub(crate) fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let s = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
    .norm();
    let c = r.trace() - 1.0;
    s.atan2(c)
}

/// The 12-dimensional metric diagonal.
pub fn metric12(w: &[f64; 3]) -> [f64; 12] {
    let mut g = [1.0; 12];
    for j in 0..3 {
        g[3 + 3 * j..6 + 3 * j].fill(w[j]);
    }
    g
}

pub(crate) fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

pub(crate) fn slerp_shortest(
    a: &UnitQuaternion<f64>,
    b: &UnitQuaternion<f64>,
    t: f64,
) -> UnitQuaternion<f64> {
    let b = if a.coords.dot(&b.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-b.into_inner())
    } else {
        *b
    };
    // With dot ≥ 0 slerp only declines when a and b coincide: then the geodesic is constant.
    a.try_slerp(&b, t, 1e-12).unwrap_or(*a)
}

/// User-frame pose (w-first quaternion, translation) of a principal-frame pose.
fn user_pose(body: &Body, pose: &Pose) -> ([f64; 4], [f64; 3]) {
    let (r, t) = pose.to_user(body);
    let q = quat_from_matrix(&r);
    (quat_wxyz(&q), t.into())
}

pub(crate) fn quat_from_matrix(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    UnitQuaternion::new_normalize(q.into_inner())
}

impl Motion {
    /// Builds a motion from principal-frame nodes `x` (12 numbers each) at local `knots`
    /// (`u ∈ [0, 1]`, cyclic: with the period's end; `frame = (t0, span)` maps them to the
    /// caller's time `t0 + span·u`). The output poses are the nodes, or with `resample` the
    /// interpolant through them at those local times (cyclic: with the period's end), at the
    /// caller's `times` (same length). Output poses with `exact[i] = Some(k)` are the user
    /// pose `user[k]` as given (normalised quaternion, sign adjusted for continuity).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_nodes(
        body: &Body,
        cyclic: bool,
        frame: (f64, f64),
        knots: Vec<f64>,
        x: &[f64],
        resample: Option<&[f64]>,
        times: Vec<f64>,
        key_nodes: Vec<usize>,
        exact: &[Option<usize>],
        user: &[([f64; 4], [f64; 3])],
        report: SolveReport,
    ) -> Result<Motion> {
        let interp = if cyclic {
            CubicSpline::periodic(&knots, x, 12)?
        } else {
            CubicSpline::natural(&knots, x, 12)?
        };
        let n = match resample {
            Some(r) => r.len() - usize::from(cyclic),
            None => x.len() / 12,
        };
        let mut poses = Vec::new();
        poses
            .try_reserve_exact(n)
            .map_err(|_| Error::new(crate::error::ErrorKind::Limit, "cannot allocate poses"))?;
        let w = body.weights();
        for i in 0..n {
            poses.push(match (resample, exact[i]) {
                (None, _) => Pose::from_vec12_unchecked(&x[i * 12..(i + 1) * 12]),
                (Some(_), Some(k)) => {
                    let (q, t) = user[k];
                    let q = UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                        q[0], q[1], q[2], q[3],
                    ));
                    Pose::from_user(body, &q, &Vector3::from(t))
                }
                (Some(r), None) => {
                    let mut buf = [0.0; 12];
                    interp.eval(r[i], &mut buf);
                    let a = Matrix3::from_column_slice(&buf[3..12]);
                    let fit = fit_rotation_bounded(&a, &w, MEDIAL_AXIS_MARGIN);
                    Pose {
                        rotation: fit.rotation,
                        translation: Vector3::new(buf[0], buf[1], buf[2]),
                    }
                }
            });
        }
        let mut quats = Vec::with_capacity(n);
        let mut trs = Vec::with_capacity(n);
        let mut prev: Option<[f64; 4]> = None;
        for i in 0..n {
            let (mut q, t) = match exact[i] {
                Some(k) => user[k],
                None => user_pose(body, &poses[i]),
            };
            if let Some(p) = prev {
                let dot: f64 = (0..4).map(|j| p[j] * q[j]).sum();
                if dot < 0.0 {
                    q.iter_mut().for_each(|c| *c = -*c);
                }
            }
            prev = Some(q);
            quats.push(q);
            trs.push(t);
        }
        if !quats
            .iter()
            .flatten()
            .chain(trs.iter().flatten())
            .all(|v| v.is_finite())
        {
            return Err(Error::internal(
                "the solve produced a non-finite output pose; please report this input as a bug",
            ));
        }
        Ok(Motion {
            body: body.clone(),
            cyclic,
            times,
            poses,
            quaternions: quats,
            translations: trs,
            key_nodes,
            t0: frame.0,
            span: frame.1,
            knots,
            resampled: resample.map(|r| r.to_vec()),
            spline: interp,
            report,
        })
    }

    /// Whether the motion is closed.
    pub fn cyclic(&self) -> bool {
        self.cyclic
    }
    /// Number of output poses.
    pub fn pose_count(&self) -> usize {
        self.poses.len()
    }
    /// Times of the output poses (cyclic: without the period's end).
    pub fn times(&self) -> &[f64] {
        &self.times[..self.poses.len()]
    }
    /// For cyclic motions the time at which the motion is back at its first pose.
    pub fn period_end(&self) -> Option<f64> {
        self.cyclic.then(|| self.times[self.poses.len()])
    }
    /// Output rotations, body → world, unit quaternions w-first, sign-continuous.
    pub fn quaternions(&self) -> &[[f64; 4]] {
        &self.quaternions
    }
    /// Output translations.
    pub fn translations(&self) -> &[[f64; 3]] {
        &self.translations
    }
    /// Output poses in the body's principal frame.
    pub fn principal_poses(&self) -> &[Pose] {
        &self.poses
    }
    /// Index of each key pose among the output poses.
    pub fn key_indices(&self) -> &[usize] {
        &self.key_nodes
    }
    /// The body the motion was designed for.
    pub fn body(&self) -> &Body {
        &self.body
    }
    /// What the solve did.
    pub fn report(&self) -> &SolveReport {
        &self.report
    }
    /// Sets the wall-clock time reported for the solve (callers that do more work around
    /// [`solve`], such as checking the motion against obstacles, report their total).
    pub fn set_seconds(&mut self, seconds: f64) {
        self.report.seconds = seconds;
    }

    /// Evaluates the motion's C² interpolant at time `t`: the natural or periodic cubic
    /// spline through the principal-frame 12-vectors of the optimised polygon (the output
    /// poses themselves, unless [`SolveReport::optimised_nodes`] is smaller than the pose
    /// count) in local time, projected onto the rigid poses. At an output time it returns that
    /// output pose. Open motions reject `t` outside `[t_0, t_last]`; cyclic motions wrap `t`
    /// modulo the period. The quaternion's sign follows the output pose at or before `t`.
    pub fn sample(&self, t: f64) -> Result<([f64; 4], [f64; 3])> {
        if !t.is_finite() {
            return Err(Error::invalid(format!(
                "t = {t} is not finite",
                t = crate::error::num(t)
            )));
        }
        let n = self.poses.len();
        let (t0, tend) = (self.times[0], self.times[self.times.len() - 1]);
        let t = if self.cyclic {
            crate::curves::wrap(t, t0, tend)
        } else if t < t0 || t > tend {
            return Err(Error::invalid(format!(
                "t = {t} is outside the motion's time range [{t0}, {tend}]",
                t = crate::error::num(t),
                t0 = crate::error::num(t0),
                tend = crate::error::num(tend)
            )));
        } else {
            t
        };
        let j = self.times.partition_point(|&k| k < t);
        if j < self.times.len() && self.times[j] == t {
            return Ok((self.quaternions[j % n], self.translations[j % n]));
        }
        let u = ((t - self.t0) / self.span).clamp(0.0, 1.0);
        self.sample_at(u, j.saturating_sub(1) % n)
    }

    /// [`Motion::sample`] at local time `u ∈ [0, 1]` (`t = t0 + span·u`), always the
    /// interpolant (also at knots); the quaternion's sign follows the output pose at or
    /// before `u`.
    pub(crate) fn sample_local(&self, u: f64) -> Result<([f64; 4], [f64; 3])> {
        if !u.is_finite() {
            return Err(Error::invalid(format!(
                "u = {u} is not finite",
                u = crate::error::num(u)
            )));
        }
        let u = u.clamp(0.0, 1.0);
        let t = self.user_time(u);
        let j = self.times.partition_point(|&k| k <= t).max(1) - 1;
        self.sample_at(u, j % self.poses.len())
    }

    fn sample_at(&self, u: f64, reference: usize) -> Result<([f64; 4], [f64; 3])> {
        let i = (self.knots.partition_point(|&k| k <= u).max(1) - 1).min(self.knots.len() - 2);
        let mut buf = [0.0; 12];
        self.spline.eval_in(i, u, &mut buf);
        let a = Matrix3::from_column_slice(&buf[3..12]);
        let fit = fit_rotation_bounded(&a, &self.body.weights(), MEDIAL_AXIS_MARGIN);
        let pose = Pose {
            rotation: fit.rotation,
            translation: Vector3::new(buf[0], buf[1], buf[2]),
        };
        let (mut q, tr) = user_pose(&self.body, &pose);
        let reference = self.quaternions[reference];
        let dot: f64 = (0..4).map(|j| reference[j] * q[j]).sum();
        if dot < 0.0 {
            q.iter_mut().for_each(|c| *c = -*c);
        }
        if !q.iter().chain(tr.iter()).all(|v| v.is_finite()) {
            return Err(Error::internal(format!(
                "the motion's interpolant is not finite at local time {u:e}; please report \
                 this input as a bug"
            )));
        }
        Ok((q, tr))
    }

    /// The barycenter path [`Motion::sample`] evaluates, as a point path for
    /// [`crate::obstacles::vcdpo::certify_point_path`]: the translation part of the
    /// interpolant's knot values (3 per knot; cyclic: without the period's end, which the knots
    /// keep) and the local knots. In the principal frame a pose's translation is the
    /// barycenter, and the projection onto the rigid poses does not move it.
    pub(crate) fn barycenter_path(&self) -> (Vec<f64>, &[f64]) {
        let n = self.knots.len() - usize::from(self.cyclic);
        let mut x = Vec::with_capacity(3 * n);
        for i in 0..n {
            x.extend_from_slice(&self.spline.knot_value(i)[..3]);
        }
        (x, &self.knots)
    }

    /// `(t0, span)`: the caller's time is `t0 + span·u` at local time `u`.
    pub(crate) fn time_frame(&self) -> (f64, f64) {
        (self.t0, self.span)
    }

    /// The output times in the caller's unit, cyclic motions with the period's end.
    pub(crate) fn output_times_with_end(&self) -> &[f64] {
        &self.times
    }

    /// The output poses' local times when they are samples of the interpolant between its
    /// knots (`SolveReport::optimised_nodes` below the pose count); `None` when they are the
    /// knots.
    pub(crate) fn resampled_times(&self) -> Option<&[f64]> {
        self.resampled.as_deref()
    }

    /// The caller's time of local time `u`: `t0 + span·u`, within the motion's time range.
    pub(crate) fn user_time(&self, u: f64) -> f64 {
        let (a, b) = (self.times[0], self.times[self.times.len() - 1]);
        (self.t0 + self.span * u).clamp(a, b)
    }

    /// The C² interpolant [`Motion::sample`] evaluates: the natural or periodic cubic
    /// spline through the principal-frame 12-vectors, knot `i` at [`Motion::node_times`]`[i]`.
    pub(crate) fn spline(&self) -> &CubicSpline {
        &self.spline
    }

    /// The spline's knots in local time `u ∈ [0, 1]` (cyclic: with the period's end); see
    /// [`Motion::user_time`].
    pub(crate) fn node_times(&self) -> &[f64] {
        &self.knots
    }
}

#[cfg(test)]
mod energy_scale_tests {
    use super::caller_energy;

    #[test]
    fn zero_energy_stays_zero_when_the_scale_overflows() {
        // E3 over 6.25e-301 s: scale span⁻⁵ = +∞ (the fuzz target's case was 0 · ∞ = NaN).
        let scale = 6.25e-301f64.powi(-5);
        assert_eq!(scale, f64::INFINITY);
        assert_eq!(caller_energy(0.0, scale), 0.0);
        assert_eq!(caller_energy(1e-40, scale), f64::INFINITY);
        assert_eq!(caller_energy(2.0, 3.0), 6.0);
    }
}
