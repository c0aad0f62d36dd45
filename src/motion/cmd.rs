//! CMD (Alg. 2) for every curve scheme, with the medial-axis check of sect. 3.3: refinement by
//! inserted rotation keys, and the geodesic fallback when refinement does not help.
//!
//! The scheme runs separately on the translations (3 numbers per key) and on the rotation
//! parts (9 per key); a linear scheme treats every coordinate alike, so this is the scheme on
//! the 12-vectors (Lemma 8), and it lets the medial-axis refinement insert rotation keys
//! without touching the barycenter path, which therefore always is the Euclidean curve of the
//! scheme through (or controlled by) the key barycenters.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use super::discretize::{Key, NodeLayout};
use super::{
    MedialAxisPolicy, SUDDEN_STEP_MIN_ANGLE, SUDDEN_STEP_RATIO, rotation_angle, slerp_shortest,
};
use crate::curves::{Curve, Scheme};
use crate::error::{Result, try_vec};
use crate::kinematics::pose::{MEDIAL_AXIS_MARGIN, dist2_vec12, fit_rotation_bounded};

/// Rounds of medial-axis refinement (each inserts a rotation key in the middle of every
/// flagged control interval) before the geodesic fallback.
pub const MAX_REFINEMENT_ROUNDS: usize = 4;

/// Relative distance (in the body metric) within which a CMD sample at a key's time counts as
/// the key itself.
const KEY_MATCH_TOLERANCE: f64 = 1e-9;

/// What CMD produced.
#[derive(Debug, Clone)]
pub struct CmdOutput {
    /// The rigid poses at the nodes, 12 numbers each (principal frame). Key nodes where the
    /// scheme reproduces the key hold the key exactly.
    pub x: Vec<f64>,
    /// For every key: whether the scheme's sample at its node is the key.
    pub key_matched: Vec<bool>,
    /// Rotation keys inserted by the refinement.
    pub refinements: usize,
    /// Control intervals whose samples were replaced by the rotation geodesic.
    pub fallbacks: usize,
}

/// Runs CMD with `scheme` through `keys` at `key_times` (cyclic: one more) on the nodes of
/// `lay`. `chords`: metric distances of consecutive keys; `w`: the metric's column weights.
#[allow(clippy::too_many_arguments)]
pub fn cmd(
    keys: &[Key],
    key_times: &[f64],
    chords: &[f64],
    lay: &NodeLayout,
    scheme: &Scheme,
    cyclic: bool,
    policy: MedialAxisPolicy,
    w: &[f64; 3],
) -> Result<CmdOutput> {
    let nk = keys.len();
    let n = lay.count;
    let params = scheme.parameters(key_times, chords);
    let nu = scheme.key_nu(nk);
    let mut tv = try_vec(nk * 3, 0.0, "key translations")?;
    let mut rv = try_vec(nk * 9, 0.0, "key rotations")?;
    for (k, key) in keys.iter().enumerate() {
        let v = key.pose.to_vec12();
        tv[k * 3..(k + 1) * 3].copy_from_slice(&v[..3]);
        rv[k * 9..(k + 1) * 9].copy_from_slice(&v[3..]);
    }
    let trans = scheme.build(&params, &tv, 3, cyclic, &nu)?;
    let mut x = try_vec(n * 12, 0.0, "motion nodes")?;
    let mut affine = try_vec(n * 12, 0.0, "affine samples")?;
    let mut margins = try_vec(n, 0.0, "sample margins")?;
    for i in 0..n {
        trans.eval(lay.times[i], &mut affine[i * 12..i * 12 + 3]);
    }
    let (mut rot_params, mut rot_vals, mut rot_nu) = (params, rv, nu);
    let mut refinements = 0;
    let mut fallbacks = 0;
    let max_rounds = match policy {
        MedialAxisPolicy::Refine => MAX_REFINEMENT_ROUNDS,
        MedialAxisPolicy::Geodesic | MedialAxisPolicy::Ignore => 0,
    };
    for round in 0..=max_rounds {
        let rot = scheme.build(&rot_params, &rot_vals, 9, cyclic, &rot_nu)?;
        for i in 0..n {
            let a = &mut affine[i * 12..(i + 1) * 12];
            rot.eval(lay.times[i], &mut a[3..]);
            let fit =
                fit_rotation_bounded(&Matrix3::from_column_slice(&a[3..]), w, MEDIAL_AXIS_MARGIN);
            margins[i] = fit.margin;
            x[i * 12..i * 12 + 3].copy_from_slice(&a[..3]);
            x[i * 12 + 3..(i + 1) * 12].copy_from_slice(fit.rotation.as_slice());
        }
        if policy == MedialAxisPolicy::Ignore {
            break;
        }
        let flagged = flagged_steps(&*rot, lay, &affine, &margins, &x, cyclic, w);
        if flagged.is_empty() {
            break;
        }
        // The control intervals of the rotation curve that hold the flagged steps.
        let mut ivs: Vec<usize> = flagged
            .iter()
            .map(|&u| crate::curves::interval(&rot_params, u))
            .collect();
        ivs.sort_unstable();
        ivs.dedup();
        let nr = rot_vals.len() / 9;
        if round < max_rounds {
            // Insert the geodesic midpoint of the rotations at the parameter midpoint.
            for &j in ivs.iter().rev() {
                let qa = quat_of(&rot_vals[j * 9..(j + 1) * 9]);
                let qb = quat_of(&rot_vals[((j + 1) % nr) * 9..((j + 1) % nr + 1) * 9]);
                let mid = slerp_shortest(&qa, &qb, 0.5)
                    .to_rotation_matrix()
                    .into_inner();
                let pm = 0.5 * (rot_params[j] + rot_params[j + 1]);
                rot_params.insert(j + 1, pm);
                rot_nu.insert(j + 1, 0.0);
                let at = (j + 1) * 9;
                rot_vals.splice(at..at, mid.as_slice().iter().copied());
            }
            refinements += ivs.len();
            continue;
        }
        // Refinement did not clear these intervals: replace their interior samples by the
        // geodesic between the curve's rotations at the interval ends.
        fallbacks = ivs.len();
        for &j in &ivs {
            let (pa, pb) = (rot_params[j], rot_params[j + 1]);
            let end_rotation = |u: f64| {
                let mut r = [0.0; 9];
                rot.eval(u, &mut r);
                let fit =
                    fit_rotation_bounded(&Matrix3::from_column_slice(&r), w, MEDIAL_AXIS_MARGIN);
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    fit.rotation,
                ))
            };
            let (qa, qb) = (end_rotation(pa), end_rotation(pb));
            for i in 0..n {
                let t = lay.times[i];
                if !(t > pa && t < pb) {
                    continue;
                }
                let q = slerp_shortest(&qa, &qb, (t - pa) / (pb - pa));
                let r = q.to_rotation_matrix().into_inner();
                x[i * 12 + 3..(i + 1) * 12].copy_from_slice(r.as_slice());
            }
        }
    }
    // Keys the scheme reproduces are set exactly.
    let mut key_matched = vec![false; nk];
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        let v = keys[k].pose.to_vec12();
        let scale = dist2_vec12(&v, &[0.0; 12], w).sqrt();
        let d = dist2_vec12(&affine[kn * 12..(kn + 1) * 12], &v, w).sqrt();
        if d <= KEY_MATCH_TOLERANCE * scale {
            x[kn * 12..(kn + 1) * 12].copy_from_slice(&v);
            key_matched[k] = true;
        }
    }
    Ok(CmdOutput {
        x,
        key_matched,
        refinements,
        fallbacks,
    })
}

fn quat_of(r: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_column_slice(r),
    ))
}

/// Parameters (midpoints of node steps) where the CMD curve passes near the medial axis: a
/// sample below the margin, a dip below it between two samples, or a sudden step.
fn flagged_steps(
    rot: &dyn Curve,
    lay: &NodeLayout,
    affine: &[f64],
    margins: &[f64],
    x: &[f64],
    cyclic: bool,
    w: &[f64; 3],
) -> Vec<f64> {
    let n = lay.count;
    let steps = if cyclic { n } else { n - 1 };
    let medial = MedialCheck::new(rot, w);
    let mut out = Vec::new();
    let end = |i: usize| -> (f64, &[f64], f64) {
        if i < n {
            (lay.times[i], &affine[i * 12 + 3..(i + 1) * 12], margins[i])
        } else {
            // The period's end: the curve is back at node 0.
            (lay.times[n], &affine[3..12], margins[0])
        }
    };
    for i in 0..steps {
        let (ua, a, ma) = end(i);
        let (ub, b, mb) = end(i + 1);
        if !medial.clear(ua, a, ma, ub, b, mb, 12) {
            out.push(0.5 * (ua + ub));
        }
    }
    // The symptom of passing near the axis (thesis 5.3: "a rather sudden movement"): one step
    // of a key interval turning far more than the interval's mean step.
    let intervals = lay.key_nodes.len() - usize::from(!cyclic);
    let mut stats = vec![(0.0f64, 0.0f64, 0usize, 0usize); intervals];
    for i in 0..steps {
        let j = (i + 1) % n;
        let ra = Matrix3::from_column_slice(&x[i * 12 + 3..(i + 1) * 12]);
        let rb = Matrix3::from_column_slice(&x[j * 12 + 3..(j + 1) * 12]);
        let angle = rotation_angle(&(ra.transpose() * rb));
        let s = &mut stats[lay.interval[i]];
        if angle > s.0 {
            s.0 = angle;
            s.3 = i;
        }
        s.1 += angle;
        s.2 += 1;
    }
    for &(max, sum, count, at) in &stats {
        let mean = sum / count.max(1) as f64;
        if max > SUDDEN_STEP_MIN_ANGLE && max > SUDDEN_STEP_RATIO * mean {
            let (ua, _, _) = end(at);
            let (ub, _, _) = end(at + 1);
            out.push(0.5 * (ua + ub));
        }
    }
    out
}

/// Certifies that the rotation part of a CMD curve stays at least [`MEDIAL_AXIS_MARGIN`] away
/// from the medial axis between two samples.
///
/// The normalised margin of a linear map `A` is `(σ2 + sgn(det)·σ3) / (w_min + w_mid)` for the
/// singular values σ of `A·diag(w)`; singular values are 1-Lipschitz, so the margin changes
/// by at most `lip · ‖ΔA‖_F` with `lip = 2 w_max / (w_min + w_mid)`. A step whose end margins
/// exceed the threshold by more than that (with slack for the arc being longer than its
/// chord) is clear; otherwise it is bisected.
struct MedialCheck<'a> {
    rot: &'a dyn Curve,
    w: [f64; 3],
    lip: f64,
}

impl<'a> MedialCheck<'a> {
    fn new(rot: &'a dyn Curve, w: &[f64; 3]) -> Self {
        let mut ws = *w;
        ws.sort_by(f64::total_cmp);
        MedialCheck {
            rot,
            w: *w,
            lip: 2.0 * ws[2] / (ws[0] + ws[1]),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn clear(&self, ua: f64, a: &[f64], ma: f64, ub: f64, b: &[f64], mb: f64, depth: u32) -> bool {
        if !(ma >= MEDIAL_AXIS_MARGIN) || !(mb >= MEDIAL_AXIS_MARGIN) {
            return false;
        }
        let chord = (0..9).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
        if ma.min(mb) - 1.5 * self.lip * chord >= MEDIAL_AXIS_MARGIN {
            return true;
        }
        if depth == 0 {
            return false;
        }
        let um = 0.5 * (ua + ub);
        let mut mid = [0.0; 9];
        self.rot.eval(um, &mut mid);
        let mm = fit_rotation_bounded(
            &Matrix3::from_column_slice(&mid),
            &self.w,
            MEDIAL_AXIS_MARGIN,
        )
        .margin;
        self.clear(ua, a, ma, um, &mid, mm, depth - 1)
            && self.clear(um, &mid, mm, ub, b, mb, depth - 1)
    }
}
