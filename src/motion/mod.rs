//! Motion design: CMD (Alg. 2), VMD (Alg. 5) and the motion that a solve returns.

pub mod discretize;

use std::time::Instant;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::curves::CubicSpline;
use crate::error::{Error, Result, try_vec};
use crate::kinematics::pose::{MEDIAL_AXIS_MARGIN, fit_rotation_bounded, project_vec12};
use crate::kinematics::{Body, Pose};
use crate::optimize::{
    EnergyKind, EnergyOperator, IterationInfo, OptimOptions, RotationManifold, minimize,
    unconstrained_minimizer,
};

pub use discretize::{DEFAULT_STEPS_PER_INTERVAL, MAX_SAMPLE_COUNT, QUATERNION_NORM_TOLERANCE};

/// How the motion is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// CMD (Alg. 2): the C² cubic spline through the keys' affine maps, projected onto the
    /// rigid poses. Fast; does not minimise the energy.
    Cmd,
    /// VMD (Alg. 5): CMD as the start, then the projected-gradient optimiser.
    Vmd,
}

/// Options of [`solve`].
#[derive(Debug, Clone, Copy)]
pub struct SolveOptions {
    /// The energy VMD minimises (and in which CMD's energy is reported).
    pub energy: EnergyKind,
    /// Closed motion: back at key 0 at the last key time.
    pub cyclic: bool,
    /// CMD or VMD.
    pub method: Method,
    /// Total number of output poses (`None`: 50 per key interval, + 1 for open motions).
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
    /// Discrete energy of the CMD start, per unit mass.
    pub energy_initial: f64,
    /// Discrete energy of the result, per unit mass.
    pub energy_final: f64,
    /// Energy of the unconstrained affine minimiser through the keys (a lower bound).
    pub energy_affine: f64,
    /// Final relative tangential residual `‖T v‖_Q / ‖X‖_Q` (0 for CMD).
    pub residual: f64,
    /// Estimated rounding floor of the relative residual (0 if never estimated): the
    /// optimiser counts reaching it as convergence, since no floating-point polygon can do
    /// much better.
    pub residual_floor: f64,
    /// Key intervals where a CMD sample came within the medial-axis margin and the start was
    /// replaced by the geodesic (slerp) of the principal-frame rotations.
    pub medial_axis_fallbacks: usize,
    /// Armijo step halvings.
    pub backtracks: usize,
    /// Wall-clock seconds of the solve.
    pub seconds: f64,
    /// Energy after each optimiser iteration (rotation part + translation part).
    pub energies: Vec<f64>,
}

/// A computed motion: the node poses with their times, and the C² interpolant through them.
#[derive(Debug, Clone)]
pub struct Motion {
    body: Body,
    cyclic: bool,
    /// Node parameters; cyclic motions append the period's end.
    times: Vec<f64>,
    /// Nodes in the principal frame.
    poses: Vec<Pose>,
    /// User-frame rotations (sign-continuous, w-first) and translations.
    quaternions: Vec<[f64; 4]>,
    translations: Vec<[f64; 3]>,
    key_nodes: Vec<usize>,
    spline: CubicSpline,
    report: SolveReport,
}

/// Designs a motion through the key poses (`quaternions` w-first, body → world). `times`:
/// open motions `n` strictly increasing values, cyclic `n + 1`; `None`: chord length in the
/// body metric. `progress` is called once per optimiser iterate; `false` cancels.
pub fn solve(
    body: &Body,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<Motion> {
    let start = Instant::now();
    if let EnergyKind::Tension(w) = opts.energy
        && (!(w >= 0.0) || !w.is_finite())
    {
        return Err(Error::invalid(format!(
            "tension weight {w} must be finite and non-negative"
        )));
    }
    let keys = discretize::validate_keys(body, quaternions, translations)?;
    let key_times = discretize::key_times(body, &keys, times, opts.cyclic)?;
    let chords = discretize::key_chords(body, &keys, opts.cyclic);
    let lay = discretize::layout(&key_times, &chords, opts.cyclic, opts.sample_count)?;
    let n = lay.count;
    let w = body.weights();

    // CMD: the spline through the keys' 12-vectors, sampled at the nodes and projected.
    let nk = keys.len();
    let mut key_vals = try_vec(nk * 12, 0.0, "key poses")?;
    for (i, k) in keys.iter().enumerate() {
        key_vals[i * 12..(i + 1) * 12].copy_from_slice(&k.pose.to_vec12());
    }
    let spline = if opts.cyclic {
        CubicSpline::periodic(&key_times, &key_vals, 12)?
    } else {
        CubicSpline::natural(&key_times, &key_vals, 12)?
    };
    let mut x = try_vec(n * 12, 0.0, "motion nodes")?;
    let mut fallback = vec![false; lay.key_nodes.len()];
    let mut buf = [0.0; 12];
    for i in 0..n {
        let iv = lay.interval[i];
        spline.eval_in(iv, lay.times[i], &mut buf);
        let (pose, margin) = project_vec12(&buf, &w);
        if !(margin >= MEDIAL_AXIS_MARGIN) {
            fallback[iv] = true;
        }
        x[i * 12..(i + 1) * 12].copy_from_slice(&pose.to_vec12());
    }
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        x[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
    }
    let mut fallbacks = 0;
    for (iv, &fb) in fallback.iter().enumerate() {
        if !fb {
            continue;
        }
        fallbacks += 1;
        let qa = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            keys[iv].pose.rotation,
        ));
        let qb = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            keys[(iv + 1) % nk].pose.rotation,
        ));
        let (t0, t1) = (key_times[iv], key_times[iv + 1]);
        for i in 0..n {
            if lay.interval[i] != iv || lay.key_nodes.contains(&i) {
                continue;
            }
            let tau = (lay.times[i] - t0) / (t1 - t0);
            let q = slerp_shortest(&qa, &qb, tau);
            let r = q.to_rotation_matrix().into_inner();
            x[i * 12 + 3..(i + 1) * 12].copy_from_slice(r.as_slice());
        }
    }

    let op = EnergyOperator::new(&lay.times, opts.cyclic, opts.energy)?;
    let g12 = metric12(&w);
    let mut fixed = vec![false; n];
    for &kn in &lay.key_nodes {
        fixed[kn] = true;
    }
    let energy_initial = op.energy(&x, &g12);
    let mut report = SolveReport {
        method: Some(opts.method),
        energy_initial,
        energy_final: energy_initial,
        medial_axis_fallbacks: fallbacks,
        converged: true,
        ..Default::default()
    };
    // Lower bound: the unconstrained (affine) minimiser through the keys.
    {
        let mut p = x.clone();
        unconstrained_minimizer(&op, &fixed, &mut p, 12)?;
        report.energy_affine = op.energy(&p, &g12);
    }

    if opts.method == Method::Vmd {
        // The barycenter decouples (Thm. 6): its path is the discrete minimiser through the
        // key barycenters. The rotations are a spline on M^3 (Alg. 5 step 3).
        let mut trans = try_vec(n * 3, 0.0, "translations")?;
        let mut rot = try_vec(n * 9, 0.0, "rotations")?;
        for i in 0..n {
            trans[i * 3..(i + 1) * 3].copy_from_slice(&x[i * 12..i * 12 + 3]);
            rot[i * 9..(i + 1) * 9].copy_from_slice(&x[i * 12 + 3..(i + 1) * 12]);
        }
        unconstrained_minimizer(&op, &fixed, &mut trans, 3)?;
        let e_trans = op.energy(&trans, &[1.0; 3]);
        let manifold = RotationManifold::new(w);
        let mut cb = |info: &IterationInfo| {
            progress(&IterationInfo {
                energy: info.energy + e_trans,
                ..*info
            })
        };
        let or = minimize(&manifold, &op, &fixed, &mut rot, &opts.optim, &mut cb)?;
        for i in 0..n {
            x[i * 12..i * 12 + 3].copy_from_slice(&trans[i * 3..(i + 1) * 3]);
            x[i * 12 + 3..(i + 1) * 12].copy_from_slice(&rot[i * 9..(i + 1) * 9]);
        }
        report.iterations = or.iterations;
        report.converged = or.converged;
        report.residual = or.residual;
        report.residual_floor = or.residual_floor;
        report.backtracks = or.backtracks;
        report.energies = or.energies.iter().map(|e| e + e_trans).collect();
        report.energy_final = op.energy(&x, &g12);
    }

    // Output poses; keys exactly as given.
    let mut poses = Vec::new();
    poses
        .try_reserve_exact(n)
        .map_err(|_| Error::new(crate::error::ErrorKind::Limit, "cannot allocate poses"))?;
    for i in 0..n {
        poses.push(Pose::from_vec12_unchecked(&x[i * 12..(i + 1) * 12]));
    }
    let mut quats = Vec::with_capacity(n);
    let mut trs = Vec::with_capacity(n);
    let mut key_of_node = vec![usize::MAX; n];
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        key_of_node[kn] = k;
    }
    let mut prev: Option<[f64; 4]> = None;
    for i in 0..n {
        let (mut q, t) = if key_of_node[i] != usize::MAX {
            let k = &keys[key_of_node[i]];
            (quat_wxyz(&k.quaternion), k.translation.into())
        } else {
            user_pose(body, &poses[i])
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
    let interp = if opts.cyclic {
        CubicSpline::periodic(&lay.times, &x, 12)?
    } else {
        CubicSpline::natural(&lay.times, &x, 12)?
    };
    report.seconds = start.elapsed().as_secs_f64();
    Ok(Motion {
        body: body.clone(),
        cyclic: opts.cyclic,
        times: lay.times,
        poses,
        quaternions: quats,
        translations: trs,
        key_nodes: lay.key_nodes,
        spline: interp,
        report,
    })
}

/// The 12-dimensional metric diagonal.
pub fn metric12(w: &[f64; 3]) -> [f64; 12] {
    let mut g = [1.0; 12];
    for j in 0..3 {
        g[3 + 3 * j..6 + 3 * j].fill(w[j]);
    }
    g
}

fn quat_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn slerp_shortest(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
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

fn quat_from_matrix(r: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    UnitQuaternion::new_normalize(q.into_inner())
}

impl Motion {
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

    /// Evaluates the C² interpolant through the output poses (CMD with the natural or
    /// periodic cubic spline through them) at time `t`. Open motions reject `t` outside
    /// `[t_0, t_last]`; cyclic motions wrap `t` modulo the period. The quaternion's sign
    /// follows the output pose at the start of the interval.
    pub fn sample(&self, t: f64) -> Result<([f64; 4], [f64; 3])> {
        if !t.is_finite() {
            return Err(Error::invalid(format!("t = {t} is not finite")));
        }
        let n = self.poses.len();
        let (t0, tend) = (self.times[0], self.times[self.times.len() - 1]);
        let mut u = t;
        if self.cyclic {
            u = t0 + (t - t0).rem_euclid(tend - t0);
            if u >= tend {
                u = t0;
            }
        } else if t < t0 || t > tend {
            return Err(Error::invalid(format!(
                "t = {t} is outside the motion's time range [{t0}, {tend}]"
            )));
        }
        let i = (self.times.partition_point(|&k| k <= u).max(1) - 1).min(self.times.len() - 2);
        let mut buf = [0.0; 12];
        self.spline.eval_in(i, u, &mut buf);
        let a = Matrix3::from_column_slice(&buf[3..12]);
        let fit = fit_rotation_bounded(&a, &self.body.weights(), MEDIAL_AXIS_MARGIN);
        let pose = Pose {
            rotation: fit.rotation,
            translation: Vector3::new(buf[0], buf[1], buf[2]),
        };
        let (mut q, tr) = user_pose(&self.body, &pose);
        let reference = self.quaternions[i % n];
        let dot: f64 = (0..4).map(|j| reference[j] * q[j]).sum();
        if dot < 0.0 {
            q.iter_mut().for_each(|c| *c = -*c);
        }
        Ok((q, tr))
    }
}
