//! The geometric projected-gradient optimiser (thesis Alg. 3 and 4).
//!
//! Minimises a discrete energy `F(X) = Σ D_ij ⟨x_i, x_j⟩_G` over polygons whose free nodes lie
//! on a manifold (see [`Manifold`]) and whose fixed nodes (the keys) stay put. Each iteration:
//!
//! 1. At the current polygon `X_c` take the block-diagonal tangent basis `T` and solve the
//!    block-banded system `(Tᵀ Q T) v = −Tᵀ Q X_c` (`Q = D ⊗ G`; the fixed nodes act as the
//!    linear term). `t = T v` is the Q-orthogonal projection of `p − X_c` onto the tangent
//!    space, where `p` is the unconstrained minimiser (a projected Sobolev gradient).
//! 2. Choose the step `s` from the planar development of the footpoint cone (Alg. 3), using
//!    `‖x − p‖²_Q = F(x) − F(p)` for all distances to `p`, guarded by Armijo backtracking.
//! 3. Project every node of `X_c + s t` onto the manifold.
//!
//! Convergence is declared when `‖t‖_Q ≤ tol · ‖X_c‖_Q` — a test on the tangential residual,
//! which bounds position errors linearly, not on the energy change.

use super::banded::BandedSpd;
use super::energy::EnergyOperator;
use super::manifold::Manifold;
use crate::error::{Error, ErrorKind, Result, try_vec};

/// Step-size strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepRule {
    /// Alg. 3: footpoint-cone development with Armijo backtracking as a guard.
    FootpointCone,
    /// Plain Armijo backtracking from `s = 1` (for comparison).
    Armijo,
}

/// Optimiser settings.
#[derive(Debug, Clone, Copy)]
pub struct OptimOptions {
    /// Iteration limit (0: evaluate the start only).
    pub max_iterations: usize,
    /// Relative tangential residual at which the iteration stops.
    pub tolerance: f64,
    /// Step-size rule.
    pub step_rule: StepRule,
    /// When positive, the iteration also stops (converged, `energy_converged`) once the
    /// energy decreased by at most this fraction of itself over the last 5 iterations, or
    /// once the line search has backtracked to a step `s` with `s ‖t‖²_Q` below this
    /// fraction of the energy (the steps `σ ≤ s` it could still accept decrease the energy by
    /// `(2σ − σ²) ‖t‖²_Q ≤ 2 s ‖t‖²_Q` in flat space, by about that on a manifold: at most
    /// twice the tolerance) — for constraint manifolds with sharp bends
    /// (barrier surfaces with a small blend radius), where the tangential residual of the
    /// points in contact cannot be resolved. 0: off.
    pub energy_tolerance: f64,
    /// The line search starts at no more than 8 times the previous accepted step. On
    /// barrier surfaces the footpoint-cone estimate (and `s = 1`) overshoots the contacts
    /// every iteration and is halved back several times; the step that worked last time is
    /// the better first guess. Off: every line search starts at the cone estimate.
    pub step_memory: bool,
    /// When set, the first iteration's line search starts at no more than this step (e.g.
    /// a multiple of [`OptimReport::first_step`] of a previous run on a similar problem).
    pub first_step: Option<f64>,
}

impl Default for OptimOptions {
    fn default() -> Self {
        OptimOptions {
            max_iterations: 200,
            tolerance: 1e-9,
            step_rule: StepRule::FootpointCone,
            energy_tolerance: 0.0,
            step_memory: false,
            first_step: None,
        }
    }
}

/// What one iteration reports to the progress callback.
#[derive(Debug, Clone, Copy)]
pub struct IterationInfo {
    /// Iterations completed so far.
    pub iteration: usize,
    /// Energy of the current polygon.
    pub energy: f64,
    /// `‖t‖_Q / ‖X‖_Q` at the current polygon.
    pub residual: f64,
    /// Blend radius of the barrier surface the iteration runs on (0 without obstacles and
    /// in the rotation part of the enclosing-ball method).
    pub blend_radius: f64,
}

/// Outcome of a minimisation.
#[derive(Debug, Clone, Default)]
pub struct OptimReport {
    /// Iterations performed (accepted steps).
    pub iterations: usize,
    /// Whether the residual reached the tolerance.
    pub converged: bool,
    /// Energy of the start polygon.
    pub energy_initial: f64,
    /// Energy of the result.
    pub energy_final: f64,
    /// Energy of the unconstrained minimiser with the same fixed nodes (a lower bound).
    pub energy_unconstrained: f64,
    /// Final relative tangential residual.
    pub residual: f64,
    /// Step halvings done by the Armijo guard in total.
    pub backtracks: usize,
    /// Energy after every iteration, starting with the initial one.
    pub energies: Vec<f64>,
    /// Residual at every evaluated iterate.
    pub residuals: Vec<f64>,
    /// Estimated rounding floor of the relative residual near the solution (0 when the
    /// iteration never came close enough to estimate it).
    pub residual_floor: f64,
    /// Set when the line search could not decrease the energy any more.
    pub stalled: bool,
    /// Set when convergence was declared by `OptimOptions::energy_tolerance`.
    pub energy_converged: bool,
    /// The step accepted in the first iteration (`None` when there was none).
    pub first_step: Option<f64>,
}

/// Minimises the energy of `x` (`n · D` numbers) over the manifold with the nodes where
/// `fixed[i]` is true held in place. `progress` is called once per iterate; returning `false`
/// cancels ([`ErrorKind::Cancelled`]).
pub fn minimize<M: Manifold + ?Sized>(
    manifold: &M,
    op: &EnergyOperator,
    fixed: &[bool],
    x: &mut [f64],
    opts: &OptimOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<OptimReport> {
    minimize_with_targets(manifold, op, None, fixed, x, opts, progress)
}

/// [`minimize`] for an energy with a data term (see [`EnergyOperator::add_data`]):
/// `F(X) = Xᵀ Q X + 2 qᵀ X + c` with `q = −M P`, `c = Pᵀ M P` for the data weights `M` and
/// the `targets` `P` (`n · D` numbers, read at data nodes). All distances stay Q-norms and
/// `‖x − p‖²_Q = F(x) − F(p)` for the unconstrained minimiser `p`.
pub fn minimize_with_targets<M: Manifold + ?Sized>(
    manifold: &M,
    op: &EnergyOperator,
    targets: Option<&[f64]>,
    fixed: &[bool],
    x: &mut [f64],
    opts: &OptimOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<OptimReport> {
    let n = op.nodes();
    let dd = manifold.ambient_dim();
    let m = manifold.tangent_dim();
    let g = manifold.metric().to_vec();
    if x.len() != n * dd || fixed.len() != n {
        return Err(Error::internal("minimize: size mismatch"));
    }
    let targets = targets.filter(|_| op.has_data());
    if op.has_data() && targets.is_none_or(|p| p.len() != n * dd) {
        return Err(Error::internal("minimize: data term without targets"));
    }
    let pat = FreePattern::new(op, fixed);
    let (free, fidx, nf, bw, border) = (&pat.free, &pat.fidx, pat.free.len(), pat.bw, pat.border);
    let mut report = OptimReport::default();
    let f0 = op.objective(x, &g, targets);
    report.energy_initial = f0;
    report.energy_final = f0;
    report.energies.push(f0);
    if nf == 0 {
        report.converged = true;
        report.energy_unconstrained = f0;
        return Ok(report);
    }
    let mut p = x.to_vec();
    unconstrained_minimizer_with(op, targets, &pat, &mut p, dd)?;
    let fp = op.objective(&p, &g, targets);
    report.energy_unconstrained = fp;
    drop(p);

    let nt = nf * m;
    let mut k_mat = BandedSpd::new(nt, (bw + 1) * m - 1, border * m)?;
    let mut basis = try_vec(nf * m * dd, 0.0, "tangent bases")?;
    let mut dx = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut v = try_vec(nt, 0.0, "optimiser workspace")?;
    let mut t = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut x_new = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut x_prev = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut diff = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut sum = try_vec(n * dd, 0.0, "optimiser workspace")?;
    let mut r = vec![0.0; nt];
    let mut best_x = x.to_vec();
    let mut best_residual = f64::INFINITY;
    let mut best_energy = f0;
    let mut stagnant = 0usize;
    let mut within_noise = false;
    let mut z = vec![0.0; nt];
    let mut z0 = vec![0.0; nt];
    let mut acc = vec![0.0; dd];
    let mut block = vec![0.0; m * m];
    let mut f_c = f0;
    let mut f_prev = f64::NAN;
    let mut have_prev = false;
    let mut last_kappa: Option<f64> = None;
    // Residual of the previous iterate and whether its step came from the cone estimate.
    let mut prev_residual = f64::INFINITY;
    let mut cone_step = false;
    let mut last_step: Option<f64> = None;

    'iterations: for iter in 0..=opts.max_iterations {
        // Gradient Q X + q and the tangent bases at the free nodes.
        op.apply(x, dd, &mut dx);
        if let Some(pt) = targets {
            for i in 0..n {
                let mu = op.data_weight(i);
                if mu != 0.0 {
                    for c in 0..dd {
                        dx[i * dd + c] -= mu * pt[i * dd + c];
                    }
                }
            }
        }
        manifold.tangent_bases(x, free, &mut basis);
        for (k, &i) in free.iter().enumerate() {
            let b = &basis[k * m * dd..(k + 1) * m * dd];
            for l in 0..m {
                let mut s = 0.0;
                for c in 0..dd {
                    s += b[l * dd + c] * g[c] * dx[i * dd + c];
                }
                v[k * m + l] = -s;
            }
        }
        // K = Tᵀ Q T.
        k_mat.clear();
        for (k, &i) in free.iter().enumerate() {
            for (j, d) in op.row(i) {
                let kj = fidx[j];
                if kj == usize::MAX || kj > k {
                    continue;
                }
                let bi = &basis[k * m * dd..(k + 1) * m * dd];
                let bj = &basis[kj * m * dd..(kj + 1) * m * dd];
                for a in 0..m {
                    for bb in 0..m {
                        let mut s = 0.0;
                        for c in 0..dd {
                            s += bi[a * dd + c] * g[c] * bj[bb * dd + c];
                        }
                        block[a * m + bb] = d * s;
                    }
                }
                for a in 0..m {
                    let lim = if kj == k { a + 1 } else { m };
                    for bb in 0..lim {
                        k_mat.add(k * m + a, kj * m + bb, block[a * m + bb]);
                    }
                }
            }
        }
        r.copy_from_slice(&v);
        factor_system(&mut k_mat, op)?;
        k_mat.solve_in_place(&mut v, 1);
        let tt: f64 = v.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>().max(0.0);
        let tnorm = tt.sqrt();
        // ‖X‖_Q, but not below the resolution of the energy itself: for (nearly) constant
        // rotations the energy is pure rounding and a residual relative to it meaningless.
        let (_, magnitude) = op.bilinear_with_magnitude(x, x, &g);
        let xnorm = f_c.max(64.0 * f64::EPSILON * magnitude).max(0.0).sqrt();
        let residual = if xnorm > 0.0 { tnorm / xnorm } else { tnorm };
        report.residual = residual;
        report.residuals.push(residual);
        // Once close, estimate the rounding floor: the residual produced by rounding errors of
        // the size made in evaluating `Tᵀ Q X` (one unit in the last place of every term,
        // with fixed pseudo-random signs). Below it the residual cannot be resolved, so
        // reaching it counts as convergence.
        let mut floor = 0.0;
        if residual <= 1e4 * opts.tolerance.max(1e-300) || xnorm == 0.0 {
            for (k, &i) in free.iter().enumerate() {
                acc.fill(0.0);
                for (j, d) in op.row(i) {
                    for c in 0..acc.len() {
                        acc[c] += d.abs() * x[j * dd + c].abs();
                    }
                }
                if let Some(pt) = targets {
                    let mu = op.data_weight(i);
                    for c in 0..acc.len() {
                        acc[c] += mu * pt[i * dd + c].abs();
                    }
                }
                let b = &basis[k * m * dd..(k + 1) * m * dd];
                for l in 0..m {
                    let mut s = 0.0;
                    for c in 0..acc.len() {
                        s += b[l * dd + c].abs() * g[c] * acc[c];
                    }
                    z[k * m + l] = f64::EPSILON * s * pseudo_sign(k * m + l);
                }
            }
            z0.copy_from_slice(&z);
            k_mat.solve_in_place(&mut z, 1);
            let ff: f64 = z.iter().zip(&z0).map(|(a, b)| a * b).sum::<f64>().max(0.0);
            floor = ff.sqrt();
            report.residual_floor = if xnorm > 0.0 { floor / xnorm } else { floor };
        }
        if residual < best_residual || !within_noise {
            if residual < best_residual {
                best_residual = residual;
                best_x.copy_from_slice(x);
                best_energy = f_c;
            }
            stagnant = 0;
        } else {
            // Steps the energy cannot verify any more, and the residual did not improve.
            stagnant += 1;
            if stagnant >= MAX_STAGNANT {
                // Steps accepted within the energy noise did not lower the residual: stop at
                // the best polygon seen.
                x.copy_from_slice(&best_x);
                f_c = best_energy;
                report.residual = best_residual;
                report.converged = best_residual <= opts.tolerance
                    || best_residual * xnorm <= FLOOR_FACTOR * floor;
                // Stalled within the energy's noise: converged in energy when asked for.
                let ne = report.energies.len();
                if !report.converged
                    && opts.energy_tolerance > 0.0
                    && ne > ENERGY_WINDOW
                    && report.energies[ne - 1 - ENERGY_WINDOW] - f_c
                        <= opts.energy_tolerance * f_c.abs()
                {
                    report.converged = true;
                    report.energy_converged = true;
                }
                report.stalled = true;
                break;
            }
        }
        let info = IterationInfo {
            iteration: iter,
            energy: f_c,
            residual,
            blend_radius: 0.0,
        };
        if !progress(&info) {
            return Err(Error::new(
                ErrorKind::Cancelled,
                format!("cancelled by the progress callback at iteration {iter}"),
            ));
        }
        if tnorm <= opts.tolerance * xnorm || tnorm <= FLOOR_FACTOR * floor || tt == 0.0 {
            report.converged = true;
            break;
        }
        let ne = report.energies.len();
        if opts.energy_tolerance > 0.0
            && ne > ENERGY_WINDOW
            && report.energies[ne - 1 - ENERGY_WINDOW] - f_c <= opts.energy_tolerance * f_c.abs()
        {
            report.converged = true;
            report.energy_converged = true;
            break;
        }
        if iter == opts.max_iterations {
            break;
        }
        // Tangent step t = T v (zero at fixed nodes).
        t.fill(0.0);
        for (k, &i) in free.iter().enumerate() {
            let b = &basis[k * m * dd..(k + 1) * m * dd];
            let ti = &mut t[i * dd..(i + 1) * dd];
            for l in 0..m {
                let vl = v[k * m + l];
                for c in 0..dd {
                    ti[c] += vl * b[l * dd + c];
                }
            }
        }
        // Energy noise of one projection round.
        let mut noise = 0.0;
        for &i in free {
            for c in 0..dd {
                noise += g[c] * x[i * dd + c].abs() * dx[i * dd + c].abs();
            }
        }
        noise *= 16.0 * f64::EPSILON;
        // Step size. Safeguard: a curvature estimate from a tiny previous step is dominated by
        // rounding and may be kept for many iterations; when a cone step did not even halve
        // the residual, drop it and take the Sobolev step s = 1 (exact for the quadratic part).
        let mut s = 1.0;
        let distrust = cone_step && residual > POOR_PROGRESS * prev_residual;
        prev_residual = residual;
        cone_step = false;
        if distrust {
            last_kappa = None;
        } else if opts.step_rule == StepRule::FootpointCone {
            let c2 = (f_c - fp).max(0.0);
            let kappa = if have_prev {
                for idx in 0..n * dd {
                    diff[idx] = x_prev[idx] - x[idx];
                }
                let a2 = op.energy(&diff, &g).max(0.0);
                let b2 = (f_prev - fp).max(0.0);
                let dt = op.bilinear(&diff, &t, &g);
                develop_curvature(a2, b2, c2, tt, dt).or(last_kappa)
            } else {
                last_kappa
            };
            if let Some(kappa) = kappa {
                last_kappa = Some(kappa);
                let nu = (c2 - tt).max(0.0).sqrt();
                let denom = ((kappa * tnorm).powi(2) + (kappa * nu - 1.0).powi(2)).sqrt();
                if denom > 0.0 && denom.is_finite() {
                    s = (1.0 / denom).clamp(1e-2, 1e2);
                    cone_step = true;
                }
            }
        }
        if opts.step_memory
            && let Some(last) = last_step
        {
            s = s.min(STEP_MEMORY_GROWTH * last);
        }
        if within_noise {
            s = s.min(1.0);
        }
        if last_step.is_none()
            && let Some(first) = opts.first_step
            && first > 0.0
        {
            s = s.min(first);
        }
        // Armijo-guarded step: F(x_+) ≤ F(x_c) − 1e-4 · s · ‖t‖².
        let mut accepted = false;
        for _ in 0..60 {
            // Every step the search could still accept decreases the energy by about
            // 2 s‖t‖² at most (exactly in flat space): once s‖t‖² is below the energy
            // tolerance, no step makes progress worth a trial projection.
            if opts.energy_tolerance > 0.0 && s * tt < opts.energy_tolerance * f_c.abs() {
                report.converged = true;
                report.energy_converged = true;
                break 'iterations;
            }
            x_new.copy_from_slice(x);
            if manifold.project_step(x, &t, s, free, &mut x_new) {
                // F(x_+) − F(x_c) = ⟨x_+ − x_c, x_+ + x_c⟩_Q, evaluated without the
                // cancellation of subtracting two nearly equal energies.
                for idx in 0..n * dd {
                    diff[idx] = x_new[idx] - x[idx];
                    sum[idx] = x_new[idx] + x[idx];
                }
                // The sufficient-decrease test holds up to the rounding error of evaluating
                // the change; below that level the energies cannot be told apart.
                let (quad, quad_mag) = op.bilinear_with_magnitude(&diff, &sum, &g);
                let (lin, lin_mag) = op.linear_change(&diff, &g, targets);
                let (change, magnitude) = (quad + lin, quad_mag + lin_mag);
                let decrease = -change;
                // Besides evaluation rounding, every projected coordinate carries a rounding
                // error that changes the energy by up to ~ε·Σ g |x| |(D X)|: decreases below
                // that cannot be certified, so they are accepted (the residual test then
                // watches progress, see `stagnant`).
                let rounding = 64.0 * f64::EPSILON * magnitude + noise;
                // The polygon check (its edges' distances on barrier surfaces) only for a
                // step the energy accepts: the order does not change which step is taken.
                if decrease >= 1e-4 * s * tt - rounding
                    && manifold.admissible_polygon(&x_new, op.cyclic())
                {
                    // Once the sufficient decrease is below the rounding level the energy no
                    // longer tells good steps from bad ones: from then on steps are capped at
                    // the flat-space optimum s = 1 and the residual is the merit function.
                    within_noise = within_noise || 1e-4 * s * tt <= rounding;
                    let f_new = f_c - decrease;
                    x_prev.copy_from_slice(x);
                    f_prev = f_c;
                    have_prev = true;
                    x.copy_from_slice(&x_new);
                    f_c = f_new;
                    if last_step.is_none() {
                        report.first_step = Some(s);
                    }
                    last_step = Some(s);
                    accepted = true;
                    break;
                }
            }
            s *= 0.5;
            report.backtracks += 1;
        }
        if !accepted {
            report.stalled = true;
            break;
        }
        report.iterations += 1;
        report.energies.push(f_c);
    }
    report.energy_final = f_c;
    Ok(report)
}

/// With `OptimOptions::step_memory`, the first trial step is at most this factor times the
/// last accepted one. With 2, a step cut down by one hard iteration recovers too slowly and
/// the energy test ends the round early (pillars scene, 300 poses: E2 11.675 instead of
/// 11.650 with 4 or 8; 8 needs the fewest exact distance queries).
const STEP_MEMORY_GROWTH: f64 = 8.0;

/// A footpoint-cone step that leaves more than this fraction of the residual is followed by a
/// plain Sobolev step (s = 1) with the curvature estimate dropped.
const POOR_PROGRESS: f64 = 0.5;

/// Iterations without a new smallest residual after which the iteration stops.
const MAX_STAGNANT: usize = 6;
/// Accepted iterations over which `OptimOptions::energy_tolerance` measures the decrease.
const ENERGY_WINDOW: usize = 5;

/// Convergence is declared when the residual is within this factor of the rounding floor.
const FLOOR_FACTOR: f64 = 1.0;

/// A fixed pseudo-random sign per coordinate (splitmix64 of the index), so that the floor
/// estimate is deterministic.
fn pseudo_sign(i: usize) -> f64 {
    let mut z = (i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    if z & 1 == 0 { 1.0 } else { -1.0 }
}

/// Curvature of the footpoint curve from the planar development of the triangles
/// `p x_c p_T` and `p x_c x_−` (Alg. 3). Inputs are squared Q-distances `a2 = ‖x_− − x_c‖²`,
/// `b2 = ‖x_− − p‖²`, `c2 = ‖x_c − p‖²`, `tt = ‖p_T − x_c‖²` and `dt = ⟨x_− − x_c, t⟩`.
/// Returns `None` when the points are too close to estimate it.
fn develop_curvature(a2: f64, b2: f64, c2: f64, tt: f64, dt: f64) -> Option<f64> {
    let c = c2.sqrt();
    let a = a2.sqrt();
    if !(c > 0.0) || !(a > 1e-7 * c) {
        return None;
    }
    let tau = tt.sqrt();
    let nu = (c2 - tt).max(0.0).sqrt();
    // x̃_c = (0,0), p̃_T = (τ, 0), p̃ = (τ, ν); x̃_− at distance a from x̃_c and b from p̃.
    let alpha = (a2 + c2 - b2) / (2.0 * c);
    let beta = (a2 - alpha * alpha).max(0.0).sqrt();
    let (ux, uy) = (tau / c, nu / c);
    let target = (a2 - 2.0 * dt + tt).max(0.0).sqrt();
    let mut best: Option<(f64, f64, f64)> = None;
    for sign in [1.0, -1.0] {
        let xi = alpha * ux - sign * beta * uy;
        let eta = alpha * uy + sign * beta * ux;
        let dist = ((xi - tau).powi(2) + eta * eta).sqrt();
        let err = (dist - target).abs();
        if best.is_none_or(|b| err < b.2) {
            best = Some((xi, eta, err));
        }
    }
    let (xi, eta, _) = best?;
    let r2 = xi * xi + eta * eta;
    if !(r2 > 0.0) {
        return None;
    }
    let kappa = 2.0 * eta / r2;
    kappa.is_finite().then_some(kappa)
}

/// Free nodes of a polygon and the sparsity of systems over them: a band of `bw` nodes in free
/// order plus, for cyclic polygons, `border` dense last nodes for the couplings that wrap.
struct FreePattern {
    free: Vec<usize>,
    fidx: Vec<usize>,
    bw: usize,
    border: usize,
}

impl FreePattern {
    fn new(op: &EnergyOperator, fixed: &[bool]) -> FreePattern {
        let n = op.nodes();
        let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
        let nf = free.len();
        let mut fidx = vec![usize::MAX; n];
        for (k, &i) in free.iter().enumerate() {
            fidx[i] = k;
        }
        let (mut bw, mut border) = (0usize, 0usize);
        for &i in &free {
            let fi = fidx[i];
            for (j, _) in op.row(i) {
                let fj = fidx[j];
                if fj == usize::MAX || fj > fi {
                    continue;
                }
                if op.cyclic() && i.abs_diff(j) > n / 2 {
                    border = border.max(nf - fi);
                } else {
                    bw = bw.max(fi - fj);
                }
            }
        }
        FreePattern {
            free,
            fidx,
            bw,
            border,
        }
    }
}

/// Replaces the free nodes of `x` (`dim` numbers per node) by the unconstrained minimiser of
/// the energy with the fixed nodes held: `D_ff X_f = −D_fk X_k`, one banded solve.
pub fn unconstrained_minimizer(
    op: &EnergyOperator,
    fixed: &[bool],
    x: &mut [f64],
    dim: usize,
) -> Result<()> {
    if x.len() != op.nodes() * dim || fixed.len() != op.nodes() {
        return Err(Error::internal("unconstrained_minimizer: size mismatch"));
    }
    unconstrained_minimizer_with_targets(op, None, fixed, x, dim)
}

/// [`unconstrained_minimizer`] for an energy with a data term: `Q_ff X_f = −Q_fk X_k + M_f P_f`
/// with the data weights `M` and the `targets` `P` (`n · dim` numbers, read at data nodes).
pub fn unconstrained_minimizer_with_targets(
    op: &EnergyOperator,
    targets: Option<&[f64]>,
    fixed: &[bool],
    x: &mut [f64],
    dim: usize,
) -> Result<()> {
    if x.len() != op.nodes() * dim || fixed.len() != op.nodes() {
        return Err(Error::internal("unconstrained_minimizer: size mismatch"));
    }
    let targets = targets.filter(|_| op.has_data());
    if op.has_data() && targets.is_none_or(|p| p.len() != op.nodes() * dim) {
        return Err(Error::internal(
            "unconstrained_minimizer: data term without targets",
        ));
    }
    let pat = FreePattern::new(op, fixed);
    unconstrained_minimizer_with(op, targets, &pat, x, dim)
}

/// Factorises a system of `op`'s energy. With a data term (the smoothing energy) the system
/// is positive definite only through the data weights: when they are tiny against the
/// energy's stencils (a small μ with many poses), rounding leaves it singular and the
/// factorisation meets a non-positive pivot. That is the input's doing, an invalid argument;
/// without a data term a failure stays an internal error.
fn factor_system(m: &mut BandedSpd, op: &EnergyOperator) -> Result<()> {
    m.factor().map_err(|e| {
        if op.has_data() && e.kind == ErrorKind::Internal {
            Error::invalid(format!(
                "the smoothing weight μ is too small for this motion: the smoothing energy's \
                 system is numerically singular with it ({}); use a larger μ or fewer poses",
                e.message
            ))
        } else {
            e
        }
    })
}

fn unconstrained_minimizer_with(
    op: &EnergyOperator,
    targets: Option<&[f64]>,
    pat: &FreePattern,
    x: &mut [f64],
    dim: usize,
) -> Result<()> {
    let nf = pat.free.len();
    if nf == 0 {
        return Ok(());
    }
    let mut dff = BandedSpd::new(nf, pat.bw, pat.border)?;
    let mut rhs = try_vec(nf * dim, 0.0, "optimiser right-hand side")?;
    for &i in &pat.free {
        let fi = pat.fidx[i];
        if let Some(pt) = targets {
            let mu = op.data_weight(i);
            for c in 0..dim {
                rhs[fi * dim + c] += mu * pt[i * dim + c];
            }
        }
        for (j, d) in op.row(i) {
            let fj = pat.fidx[j];
            if fj == usize::MAX {
                for c in 0..dim {
                    rhs[fi * dim + c] -= d * x[j * dim + c];
                }
            } else if fj <= fi {
                dff.add(fi, fj, d);
            }
        }
    }
    factor_system(&mut dff, op)?;
    dff.solve_in_place(&mut rhs, dim);
    for (k, &i) in pat.free.iter().enumerate() {
        x[i * dim..(i + 1) * dim].copy_from_slice(&rhs[k * dim..(k + 1) * dim]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::cell::Cell;

    use super::*;
    use crate::optimize::manifold::ProjectionFailure;
    use crate::optimize::{EnergyKind, Manifold};

    /// The real line (one number per node) with a trial step that moves `overshoot` times
    /// the requested step and refuses steps above `max_step`; counts the hook calls.
    struct Line {
        overshoot: f64,
        max_step: f64,
        steps: Cell<usize>,
        polygons: Cell<usize>,
    }

    impl Line {
        fn new(overshoot: f64, max_step: f64) -> Line {
            Line {
                overshoot,
                max_step,
                steps: Cell::new(0),
                polygons: Cell::new(0),
            }
        }
    }

    impl Manifold for Line {
        fn ambient_dim(&self) -> usize {
            1
        }
        fn tangent_dim(&self) -> usize {
            1
        }
        fn metric(&self) -> &[f64] {
            &[1.0]
        }
        fn tangent_basis(&self, _x: &[f64], basis: &mut [f64]) {
            basis[0] = 1.0;
        }
        fn project(
            &self,
            y: &[f64],
            out: &mut [f64],
        ) -> std::result::Result<(), ProjectionFailure> {
            out.copy_from_slice(y);
            Ok(())
        }
        fn admissible_polygon(&self, _x: &[f64], _cyclic: bool) -> bool {
            self.polygons.set(self.polygons.get() + 1);
            true
        }
        fn project_step(
            &self,
            x: &[f64],
            t: &[f64],
            s: f64,
            free: &[usize],
            out: &mut [f64],
        ) -> bool {
            self.steps.set(self.steps.get() + 1);
            if s > self.max_step {
                return false;
            }
            for &i in free {
                out[i] = x[i] + self.overshoot * s * t[i];
            }
            true
        }
    }

    /// Seven nodes on a line, the ends fixed, the inner ones off the E2 minimiser.
    fn problem() -> (EnergyOperator, Vec<bool>, Vec<f64>) {
        let times: Vec<f64> = (0..7).map(|i| i as f64).collect();
        let op = EnergyOperator::new(&times, false, EnergyKind::E2).expect("operator");
        let fixed = vec![true, false, false, false, false, false, true];
        let x = vec![0.0, 3.0, -1.0, 4.0, 0.5, 2.0, 6.0];
        (op, fixed, x)
    }

    fn run(line: &Line, opts: &OptimOptions) -> (OptimReport, Vec<f64>) {
        let (op, fixed, mut x) = problem();
        let r = minimize(line, &op, &fixed, &mut x, opts, &mut |_| true).expect("minimize");
        (r, x)
    }

    #[test]
    fn the_polygon_is_checked_only_for_steps_the_energy_accepts() {
        // A step moved 4x too far: s = 1 and 1/2 raise (or keep) the energy, 1/4 is the
        // flat-space optimum; one iteration, three trials.
        let line = Line::new(4.0, f64::INFINITY);
        let (r, _) = run(&line, &OptimOptions::default());
        assert!(r.converged, "{r:?}");
        assert!(r.iterations >= 1);
        assert!(line.steps.get() >= r.iterations + 2, "{}", line.steps.get());
        assert_eq!(line.polygons.get(), r.iterations);
        assert_eq!(r.first_step, Some(0.25));
    }

    #[test]
    fn first_step_caps_the_first_trial() {
        let plain = Line::new(1.0, f64::INFINITY);
        let (r, _) = run(&plain, &OptimOptions::default());
        assert_eq!(r.first_step, Some(1.0));
        let capped = Line::new(1.0, f64::INFINITY);
        let opts = OptimOptions {
            first_step: Some(0.25),
            ..Default::default()
        };
        let (r, x) = run(&capped, &opts);
        assert_eq!(r.first_step, Some(0.25));
        // Later iterations are not capped: it still reaches the straight line.
        assert!(r.converged, "{r:?}");
        for (i, v) in x.iter().enumerate() {
            assert!((v - i as f64).abs() < 1e-6, "node {i}: {v}");
        }
    }

    #[test]
    fn the_energy_tolerance_ends_a_search_whose_steps_cannot_make_progress() {
        // Only steps below 1e-9 are admissible: they change the energy by ~1e-9 of itself.
        let opts = OptimOptions {
            max_iterations: 3,
            energy_tolerance: 1e-6,
            ..Default::default()
        };
        let line = Line::new(1.0, 1e-9);
        let (r, _) = run(&line, &opts);
        assert_eq!(r.iterations, 0, "{r:?}");
        assert!(r.converged && r.energy_converged && !r.stalled, "{r:?}");
        assert_eq!(r.first_step, None);
        // It stops once s ‖t‖² < 1e-6 F, about 20 halvings, before reaching 1e-9 (30).
        assert!(line.steps.get() < 30, "{}", line.steps.get());
        // Without the tolerance the search goes on down to the admissible steps.
        let line = Line::new(1.0, 1e-9);
        let (r, _) = run(
            &line,
            &OptimOptions {
                energy_tolerance: 0.0,
                ..opts
            },
        );
        assert!(r.iterations >= 1, "{r:?}");
        assert!(r.first_step.is_some_and(|s| s <= 1e-9));
    }
}
