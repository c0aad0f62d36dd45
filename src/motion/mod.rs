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
    let mut affine = try_vec(n * 12, 0.0, "affine samples")?;
    let mut margins = try_vec(n, 0.0, "sample margins")?;
    let mut fallback = vec![false; lay.key_nodes.len()];
    for i in 0..n {
        let iv = lay.interval[i];
        let buf = &mut affine[i * 12..(i + 1) * 12];
        spline.eval_in(iv, lay.times[i], buf);
        let (pose, margin) = project_vec12(buf, &w);
        margins[i] = margin;
        if !(margin >= MEDIAL_AXIS_MARGIN) {
            fallback[iv] = true;
        }
        x[i * 12..(i + 1) * 12].copy_from_slice(&pose.to_vec12());
    }
    // The affine curve may dip towards the medial axis between samples: certify every step
    // between consecutive samples (the margin is Lipschitz in the affine map) or find the dip.
    let medial = MedialCheck::new(&spline, &w);
    for i in 0..n {
        let iv = lay.interval[i];
        if fallback[iv] {
            continue;
        }
        let (ub, bb, mb) = if i + 1 < n && lay.interval[i + 1] == iv {
            (
                lay.times[i + 1],
                affine[(i + 1) * 12..(i + 2) * 12].to_vec(),
                margins[i + 1],
            )
        } else {
            // The step to the next key (or, cyclic, back to key 0 at the period's end).
            let next = &keys[(iv + 1) % nk];
            (key_times[iv + 1], next.pose.to_vec12().to_vec(), 1.0)
        };
        let a = &affine[i * 12..(i + 1) * 12];
        if !medial.clear(iv, lay.times[i], a, margins[i], ub, &bb, mb, 12) {
            fallback[iv] = true;
        }
    }
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        x[kn * 12..(kn + 1) * 12].copy_from_slice(&keys[k].pose.to_vec12());
    }
    // The symptom of passing near the axis (thesis 5.3: "a rather sudden movement"): one step
    // turning far more than the interval's mean step.
    for (iv, fb) in fallback.iter_mut().enumerate() {
        if *fb {
            continue;
        }
        let (mut max, mut sum, mut count) = (0.0f64, 0.0, 0usize);
        for i in 0..n {
            if lay.interval[i] != iv {
                continue;
            }
            let j = if i + 1 < n { i + 1 } else { 0 };
            let ra = Matrix3::from_column_slice(&x[i * 12 + 3..(i + 1) * 12]);
            let rb = Matrix3::from_column_slice(&x[j * 12 + 3..(j + 1) * 12]);
            let angle = rotation_angle(&(ra.transpose() * rb));
            max = max.max(angle);
            sum += angle;
            count += 1;
        }
        let mean = sum / count.max(1) as f64;
        if max > SUDDEN_STEP_MIN_ANGLE && max > SUDDEN_STEP_RATIO * mean {
            *fb = true;
        }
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

/// Certifies that a CMD spline segment stays at least [`MEDIAL_AXIS_MARGIN`] away from the
/// medial axis between two samples.
///
/// The normalised margin of an affine map `A` is `(σ2 + sgn(det)·σ3) / (w_min + w_mid)` for the
/// singular values σ of `A·diag(w)`; singular values are 1-Lipschitz, so the margin changes
/// by at most `lip · ‖ΔA‖_F` with `lip = 2 w_max / (w_min + w_mid)`. A step whose end margins
/// exceed the threshold by more than that (with slack for the arc being longer than its
/// chord) is clear; otherwise it is bisected.
struct MedialCheck<'a> {
    spline: &'a CubicSpline,
    w: [f64; 3],
    lip: f64,
}

impl<'a> MedialCheck<'a> {
    fn new(spline: &'a CubicSpline, w: &[f64; 3]) -> Self {
        let mut ws = *w;
        ws.sort_by(f64::total_cmp);
        MedialCheck {
            spline,
            w: *w,
            lip: 2.0 * ws[2] / (ws[0] + ws[1]),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn clear(
        &self,
        iv: usize,
        ua: f64,
        a: &[f64],
        ma: f64,
        ub: f64,
        b: &[f64],
        mb: f64,
        depth: u32,
    ) -> bool {
        if !(ma >= MEDIAL_AXIS_MARGIN) || !(mb >= MEDIAL_AXIS_MARGIN) {
            return false;
        }
        let chord = (3..12).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
        if ma.min(mb) - 1.5 * self.lip * chord >= MEDIAL_AXIS_MARGIN {
            return true;
        }
        if depth == 0 {
            return false;
        }
        let um = 0.5 * (ua + ub);
        let mut mid = [0.0; 12];
        self.spline.eval_in(iv, um, &mut mid);
        let (_, mm) = project_vec12(&mid, &self.w);
        self.clear(iv, ua, a, ma, um, &mid, mm, depth - 1)
            && self.clear(iv, um, &mid, mm, ub, b, mb, depth - 1)
    }
}

/// A CMD key interval whose largest angular step between consecutive samples exceeds this
/// multiple of its mean step (and [`SUDDEN_STEP_MIN_ANGLE`]) counts as passing near the
/// medial axis.
const SUDDEN_STEP_RATIO: f64 = 4.0;
/// Angular steps below this (radians) are never "sudden".
const SUDDEN_STEP_MIN_ANGLE: f64 = 0.1;

/// Rotation angle of a rotation matrix, stable near 0 and π.
fn rotation_angle(r: &Matrix3<f64>) -> f64 {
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
    /// Sets the wall-clock time reported for the solve (callers that do more work around
    /// [`solve`], such as checking the motion against obstacles, report their total).
    pub fn set_seconds(&mut self, seconds: f64) {
        self.report.seconds = seconds;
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
