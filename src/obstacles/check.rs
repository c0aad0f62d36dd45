//! Checks of key poses and of computed motions against a scene.
//!
//! Obstacle-avoiding methods are not built yet: a solve in a scene validates the keys
//! ([`check_keys`]), computes the unconstrained motion, and measures its distance to the
//! obstacles at the output poses and at evenly spaced samples of the motion's interpolant
//! between them ([`motion_clearance`]). Nothing is certified between those samples.

use std::time::Instant;

use nalgebra::{Quaternion, UnitQuaternion};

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

fn check_clearance(clearance: f64) -> Result<()> {
    if !(clearance >= 0.0) || !clearance.is_finite() {
        return Err(Error::invalid(format!(
            "clearance = {clearance} must be finite and non-negative"
        )));
    }
    Ok(())
}

/// Rejects key poses closer to an obstacle than `clearance` (or penetrating one) with
/// [`ErrorKind::KeyCollision`], naming the key, the obstacle and the signed distance.
pub fn check_keys(scene: &Scene, body: &Body, keys: &[Key], clearance: f64) -> Result<()> {
    check_clearance(clearance)?;
    for (i, k) in keys.iter().enumerate() {
        let r = k.quaternion.to_rotation_matrix().into_inner();
        let d = scene.body_distance(body, &r, &k.translation, clearance);
        if d.distance < clearance {
            let id = d.obstacle.map_or(u32::MAX, |o| o);
            let message = if d.distance < 0.0 {
                format!(
                    "key {i} penetrates obstacle {id}: signed distance {} (a point of the body or \
                     the obstacle lies {} deep inside the other; clearance {clearance})",
                    d.distance, -d.distance
                )
            } else if d.distance == 0.0 {
                format!(
                    "key {i} touches obstacle {id} (distance 0), closer than the clearance \
                     {clearance}"
                )
            } else {
                format!(
                    "key {i} is {} from obstacle {id}, closer than the clearance {clearance}",
                    d.distance
                )
            };
            return Err(Error::new(ErrorKind::KeyCollision, message));
        }
    }
    Ok(())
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
pub fn motion_clearance(
    scene: &Scene,
    motion: &Motion,
    substeps: usize,
) -> Result<MotionClearance> {
    let body = motion.body();
    let mut out = MotionClearance {
        min_distance: f64::INFINITY,
        time: motion.times()[0],
        obstacle: None,
        poses_checked: 0,
    };
    if scene.is_empty() {
        return Ok(out);
    }
    let visit = |q: &[f64; 4], t: &[f64; 3], time: f64, out: &mut MotionClearance| {
        let d = scene.body_distance(body, &rotation(q), &V3::from(*t), out.min_distance);
        out.poses_checked += 1;
        if d.exact && d.distance < out.min_distance {
            out.min_distance = d.distance;
            out.time = time;
            out.obstacle = d.obstacle;
        }
    };
    let times = motion.times();
    for (i, (q, t)) in motion
        .quaternions()
        .iter()
        .zip(motion.translations())
        .enumerate()
    {
        visit(q, t, times[i], &mut out);
    }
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
            visit(&q, &t, time, &mut out);
        }
    }
    Ok(out)
}

/// What [`solve_in_scene`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneReport {
    /// The smallest distance over the checked poses ([`motion_clearance`] with
    /// [`CLEARANCE_SUBSTEPS`]).
    pub clearance: MotionClearance,
    /// Always false so far: nothing is proven between the checked poses.
    pub certified: bool,
}

/// Solves in a scene while obstacle-avoiding methods are not built: validates the keys
/// against the scene with the `clearance` margin ([`check_keys`]), computes the unconstrained
/// motion with `opts` ([`solve`]) and returns it when it keeps at least `clearance` at every
/// checked pose ([`motion_clearance`]); otherwise [`ErrorKind::Unsupported`] with the
/// smallest distance found. The motion's reported seconds include the checks.
#[allow(clippy::too_many_arguments)]
pub fn solve_in_scene(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &SolveOptions,
    clearance: f64,
    progress: &mut dyn FnMut(&IterationInfo) -> bool,
) -> Result<(Motion, SceneReport)> {
    let start = Instant::now();
    check_clearance(clearance)?;
    if !scene.is_empty() {
        let keys = validate_keys(body, quaternions, translations)?;
        check_keys(scene, body, &keys, clearance)?;
    }
    let mut motion = solve(body, quaternions, translations, times, opts, progress)?;
    let c = motion_clearance(scene, &motion, CLEARANCE_SUBSTEPS)?;
    if c.min_distance < clearance {
        let id = c.obstacle.map_or(u32::MAX, |o| o);
        return Err(Error::new(
            ErrorKind::Unsupported,
            format!(
                "the unconstrained motion comes to signed distance {} from obstacle {id} at \
                 t = {} (clearance {clearance}); avoiding obstacles needs the obstacle methods \
                 (enclosing ball, full shape), which are not built yet",
                c.min_distance, c.time
            ),
        ));
    }
    motion.set_seconds(start.elapsed().as_secs_f64());
    Ok((
        motion,
        SceneReport {
            clearance: c,
            certified: scene.is_empty(),
        },
    ))
}
