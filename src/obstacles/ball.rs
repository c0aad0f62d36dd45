//! Variational motion design in the presence of obstacles I (VMDPO I, thesis sect. 6.2,
//! Alg. 7): the enclosing-ball method.
//!
//! The body lies in the ball `B_e` of radius `r` (the body's bounding radius: the largest
//! distance from its barycenter to a vertex or sample point) about its barycenter. When the
//! barycenter keeps distance `r + δ` from every obstacle, the body keeps `δ` whatever its
//! rotation, so the motion splits (Lemma 8, Thm. 6):
//!
//! 1. the barycenter path is the VCDPO path ([`super::vcdpo`]) through the key barycenters
//!    with clearance `r + δ`, on the motion's own node layout and energy;
//! 2. the rotations are VMD's on `M³` (Alg. 5 step 3), exactly as without obstacles.
//!
//! The energy of the unconstrained VMD motion is the rotation part plus the unconstrained
//! barycenter spline's energy, so it is reported without a second solve.
//!
//! **Certificate.** The C² cubic interpolant of the output barycenters — the translation
//! part of what [`Motion::sample`] evaluates — is certified to keep `r + δ`
//! ([`certify_point_path`]); the sampled body then keeps `δ` at every time, not only at the
//! output poses.
//!
//! The method is conservative: it cannot pass openings narrower than the ball, and a key
//! whose ball comes closer than `δ` to an obstacle cannot be interpolated
//! ([`ErrorKind::Infeasible`], naming the key).

use std::time::Instant;

use super::field::DistanceField;
use super::geom::V3;
use super::scene::Scene;
use super::vcdpo::{PathOptions, PathProblem, PathReport, certify_point_path, optimize_path};
use crate::error::{Error, ErrorKind, Result, try_vec};
use crate::kinematics::Body;
use crate::motion::{Motion, SolveOptions, optimize_into_report, prepare};
use crate::optimize::IterationInfo;

/// What the enclosing-ball method did.
#[derive(Debug, Clone, Default)]
pub struct BallReport {
    /// The enclosing ball's radius.
    pub radius: f64,
    /// The barycenter path's computation (energies in unit time).
    pub path: PathReport,
    /// Energy of the unconstrained VMD motion through the same keys (caller's time unit).
    pub energy_unconstrained: f64,
    /// Whether the output barycenters' interpolant keeps `radius + clearance`.
    pub certified: bool,
    /// Certified lower bound of the body–scene distance over the sampled motion
    /// (barycenter bound minus the radius; `−∞` when not certified).
    pub certified_distance: f64,
    /// Seconds in the rotation optimisation.
    pub rotation_seconds: f64,
}

/// Smallest distance from a key's enclosing ball to the scene, rejecting keys whose ball
/// comes closer than `clearance`.
fn check_ball_keys(scene: &Scene, centers: &[V3], radius: f64, clearance: f64) -> Result<()> {
    for (i, c) in centers.iter().enumerate() {
        let d = scene.point_distance(c, radius + clearance);
        if d.exact && d.distance < radius + clearance {
            let id = d.obstacle.map_or(u32::MAX, |o| o);
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "enclosing ball: key {i}'s barycenter is {} from obstacle {id}, but the \
                     ball about it (radius {radius}) needs {} with clearance {clearance}; the \
                     enclosing-ball method cannot interpolate this key (the automatic and the \
                     full-shape method start from the narrow-passage planner instead)",
                    d.distance,
                    radius + clearance,
                    clearance = crate::error::num(clearance),
                    radius = crate::error::num(radius)
                ),
            ));
        }
    }
    Ok(())
}

/// VMDPO I: the motion through the keys whose enclosing ball keeps `clearance` from the
/// scene (see the [module docs](self)). `progress` receives every iteration of the path (with
/// its blend radius) and then of the rotations (blend radius 0). Keys are assumed validated
/// against the scene ([`super::check_keys`]).
#[allow(clippy::too_many_arguments)]
pub fn enclosing_ball_motion(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    path_opts: &PathOptions,
    progress: &mut dyn FnMut(&IterationInfo, f64) -> bool,
) -> Result<(Motion, BallReport)> {
    enclosing_ball_with_field(
        body,
        scene,
        quaternions,
        translations,
        times,
        opts,
        path_opts,
        0.0,
        progress,
    )
    .map(|(m, r, _)| (m, r))
}

/// [`enclosing_ball_motion`], also returning the distance field of the barycenter path's
/// geodesic starts (when it needed one), its cap raised to at least `field_cap_margin` plus
/// four cells (see [`DistanceField::build_capped`]) so that VMDPO II can reuse it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn enclosing_ball_with_field(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    path_opts: &PathOptions,
    field_cap_margin: f64,
    progress: &mut dyn FnMut(&IterationInfo, f64) -> bool,
) -> Result<(Motion, BallReport, Option<DistanceField>)> {
    let start = Instant::now();
    let mut prep = prepare(body, quaternions, translations, times, opts)?;
    if prep.soft {
        return Err(Error::new(
            ErrorKind::Unsupported,
            "the smoothing energy has soft keys; the obstacle methods interpolate the keys \
             (use E1, E2, tension or E3)",
        ));
    }
    prep.fix_keys();
    let radius = body.mass_properties().bounding_radius;
    let clearance = path_opts.clearance;
    let n = prep.lay.count;
    let mut trans = try_vec(n * 3, 0.0, "barycenter path")?;
    for i in 0..n {
        trans[3 * i..3 * i + 3].copy_from_slice(&prep.x[12 * i..12 * i + 3]);
    }
    let centers: Vec<V3> = prep
        .lay
        .key_nodes
        .iter()
        .map(|&k| V3::new(trans[3 * k], trans[3 * k + 1], trans[3 * k + 2]))
        .collect();
    check_ball_keys(scene, &centers, radius, clearance)?;
    let problem = PathProblem {
        scene,
        op: &prep.op,
        fixed: &prep.fixed,
        times: &prep.lay.times,
        key_nodes: &prep.lay.key_nodes,
        cyclic: opts.cyclic,
        field_cap_margin,
    };
    let scale = prep.energy_scale;
    let ball_opts = PathOptions {
        clearance: radius + clearance,
        ..*path_opts
    };
    let mut path_cb = |info: &IterationInfo, rho: f64| {
        progress(
            &IterationInfo {
                energy: crate::motion::caller_energy(info.energy, scale),
                ..*info
            },
            rho,
        )
    };
    let (path, field) = optimize_path(&problem, &ball_opts, &mut trans, &mut path_cb)?;
    if !path.certified {
        return Err(Error::new(
            ErrorKind::Infeasible,
            format!(
                "enclosing ball: the barycenter path found does not keep {} (ball radius \
                 {radius} + clearance {clearance}) between its nodes (smallest node distance \
                 {}); with more output poses (sample count {n}) the path may resolve the \
                 obstacles",
                radius + clearance,
                path.min_node_distance,
                clearance = crate::error::num(clearance),
                radius = crate::error::num(radius)
            ),
        ));
    }
    let done = path.iterations;
    let t_rot = Instant::now();
    let mut rot_cb = |info: &IterationInfo| {
        progress(
            &IterationInfo {
                iteration: done + info.iteration,
                ..*info
            },
            0.0,
        )
    };
    optimize_into_report(
        &prep.op,
        &prep.fixed,
        None,
        Some(&trans),
        &mut prep.x,
        &prep.w,
        &opts.optim,
        scale,
        &mut rot_cb,
        &mut prep.report,
    )?;
    let rotation_seconds = t_rot.elapsed().as_secs_f64();
    // The rotation part is the same as VMD's: swap in the unconstrained barycenter energy.
    let energy_unconstrained = prep.report.energy_final
        + crate::motion::caller_energy(path.energy_unconstrained - path.energy_final, scale);
    prep.report.iterations += path.iterations;
    prep.report.converged &= path.converged;
    let mut motion = prep.finish(body, opts.cyclic)?;
    // Certify the barycenter path `Motion::sample` evaluates.
    let (bary, knots) = motion.barycenter_path();
    let cert = certify_point_path(scene, &bary, knots, opts.cyclic, radius + clearance)?;
    motion.set_seconds(start.elapsed().as_secs_f64());
    Ok((
        motion,
        BallReport {
            radius,
            path,
            energy_unconstrained,
            certified: cert.certified,
            // lower_bound ≥ radius + clearance is what was proven; the subtraction may round
            // below the clearance.
            certified_distance: if cert.certified {
                (cert.lower_bound - radius).max(clearance)
            } else {
                f64::NEG_INFINITY
            },
            rotation_seconds,
        },
        field,
    ))
}
