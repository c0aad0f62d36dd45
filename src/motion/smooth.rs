//! Motion smoothing (thesis Remark 4.7, sect. 5.2 and Fig. 5.4): a dense, possibly noisy
//! motion is the start of the optimiser; the poses marked fixed stay exactly in place and the
//! others move to lower the energy, for a given number of iterations or until convergence.
//!
//! With E1, E2, tension or E3 the result tends (as iterations grow) to the spline of that
//! energy through the fixed poses, sampled at the input times. With the smoothing energy
//! (eq. 4.29) every input pose also pulls its node back by `μ ‖x_i − p_i‖²`: the result tends
//! to the smoothing spline of the whole input motion.

use std::time::Instant;

use super::discretize;
use super::{Method, Motion, SolveOptions, SolveReport, metric12, quat_wxyz};
use crate::error::{Error, Result, try_vec};
use crate::kinematics::Body;
use crate::optimize::{
    EnergyKind, EnergyOperator, IterationInfo, unconstrained_minimizer_with_targets,
};

/// Smooths the motion through `quaternions` (w-first) and `translations` at `times` (open: one
/// per pose, strictly increasing; cyclic: one more, when the motion is back at pose 0; `None`:
/// chord length in the body metric). `fixed[i]` holds pose `i` exactly. Uses `opts.energy`,
/// `opts.cyclic` and `opts.optim` (its iteration limit and tolerance); the CMD scheme, method
/// and sample count do not apply. The barycenter path decouples (Thm. 6) and is solved
/// exactly; the iterations move the rotations.
pub fn smooth(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    fixed: &[bool],
    opts: &SolveOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<Motion> {
    let start = Instant::now();
    super::validate_energy(opts.energy)?;
    let n = quaternions.len();
    let min = if opts.energy == EnergyKind::E3 { 4 } else { 3 };
    if n < min {
        return Err(Error::invalid(format!(
            "count = {n}: smoothing this motion needs at least {min} poses"
        )));
    }
    if n > discretize::MAX_SAMPLE_COUNT {
        return Err(Error::new(
            crate::error::ErrorKind::Limit,
            format!(
                "count = {n} exceeds the limit of {} poses",
                discretize::MAX_SAMPLE_COUNT
            ),
        ));
    }
    let poses = discretize::validate_poses(body, quaternions, translations, "pose")?;
    if fixed.len() != n {
        return Err(Error::invalid(format!(
            "the fixed mask has {} entries for {n} poses (mask length must equal count)",
            fixed.len()
        )));
    }
    let nfixed = fixed.iter().filter(|&&f| f).count();
    let needed = opts.energy.required_fixed(opts.cyclic);
    if nfixed < needed {
        return Err(Error::invalid(format!(
            "{nfixed} fixed poses are too few: smoothing {} motion with this energy needs at \
             least {needed} (with fewer, the energy has motions of zero energy through them and \
             no unique minimiser; or use the smoothing energy, which needs none)",
            if opts.cyclic { "a cyclic" } else { "an open" }
        )));
    }
    // Without a data term the free poses between fixed ones form a chain whose discrete
    // system the energy resolves only up to a length (see
    // `discretize::max_steps_per_interval`): refuse longer chains rather than return an
    // inaccurate motion or a failed factorisation.
    if !opts.energy.has_data() {
        let cap = discretize::max_steps_per_interval(opts.energy);
        let idx: Vec<usize> = (0..n).filter(|&i| fixed[i]).collect();
        let mut chains: Vec<(usize, usize, usize)> =
            idx.windows(2).map(|w| (w[1] - w[0], w[0], w[1])).collect();
        let (first, last) = (idx[0], idx[idx.len() - 1]);
        if opts.cyclic {
            chains.push((n - last + first, last, first));
        } else {
            chains.push((first + 1, 0, first));
            chains.push((n - last, last, n - 1));
        }
        if let Some(&(steps, a, b)) = chains.iter().find(|c| c.0 > cap) {
            return Err(Error::new(
                crate::error::ErrorKind::Limit,
                format!(
                    "{} free poses between poses {a} and {b}: this energy's discrete system \
                     resolves chains of at most {} free poses in double precision; fix more \
                     poses (or use the smoothing energy, whose data term holds every pose)",
                    steps - 1,
                    cap - 1
                ),
            ));
        }
    }
    let node_times = discretize::key_times(body, &poses, times, opts.cyclic)?;
    // Unit time inside, as in `solve` (energies reported in the caller's units).
    let (t0, span, unit_times) = discretize::unit_times(&node_times)?;
    let (energy, energy_scale) = super::energy_in_unit_time(opts.energy, span);
    let w = body.weights();
    let g12 = metric12(&w);
    let mut x = try_vec(n * 12, 0.0, "motion nodes")?;
    for (i, p) in poses.iter().enumerate() {
        x[i * 12..(i + 1) * 12].copy_from_slice(&p.pose.to_vec12());
    }
    let mut op = EnergyOperator::new(&unit_times, opts.cyclic, energy)?;
    let targets = if let EnergyKind::Smoothing(mu) = energy {
        let all: Vec<usize> = (0..n).collect();
        op.add_data(&all, mu)?;
        Some(x.clone())
    } else {
        None
    };
    let energy_initial =
        super::caller_energy(op.objective(&x, &g12, targets.as_deref()), energy_scale);
    let mut report = SolveReport {
        method: Some(Method::Vmd),
        energy_initial,
        keys_interpolated: true,
        ..Default::default()
    };
    {
        let mut p = x.clone();
        unconstrained_minimizer_with_targets(&op, targets.as_deref(), fixed, &mut p, 12)?;
        report.energy_affine =
            super::caller_energy(op.objective(&p, &g12, targets.as_deref()), energy_scale);
    }
    super::optimize_into_report(
        &op,
        fixed,
        targets.as_deref(),
        None,
        &mut x,
        &w,
        &opts.optim,
        energy_scale,
        progress,
        &mut report,
    )?;

    let key_nodes: Vec<usize> = (0..n).filter(|&i| fixed[i]).collect();
    let exact: Vec<Option<usize>> = (0..n).map(|i| fixed[i].then_some(i)).collect();
    let user: Vec<([f64; 4], [f64; 3])> = poses
        .iter()
        .map(|p| (quat_wxyz(&p.quaternion), p.translation.into()))
        .collect();
    // Fixed nodes hold the input exactly (the optimiser never moves them).
    for (i, p) in poses.iter().enumerate() {
        if fixed[i] {
            x[i * 12..(i + 1) * 12].copy_from_slice(&p.pose.to_vec12());
        }
    }
    let knots = unit_times.clone();
    let mut m = Motion::from_nodes(
        body,
        opts.cyclic,
        (t0, span),
        knots,
        &x,
        None,
        node_times,
        key_nodes,
        &exact,
        &user,
        report,
    )?;
    m.report.seconds = start.elapsed().as_secs_f64();
    Ok(m)
}
