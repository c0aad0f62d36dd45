//! The local frame of a solve far from the origin (issue 17 item 3).
//!
//! # Why
//!
//! The tangent basis of the rigid poses `M⁶` ([`crate::optimize::RigidManifold`]) spans the
//! rotations about the **world origin**, `(e_l × a₀, e_l × a₁, e_l × a₂, e_l × a₃)`: their
//! translation part has the lever arm `|a₀|`, the barycenter's distance from the origin.
//! VMDPO II uses that basis wherever a pose is farther than the blend radius from the
//! obstacles, so its banded Sobolev system `Tᵀ Q T` mixes columns of norm ~1 (translations,
//! gliding motions) with columns of norm ~`|a₀|`; its condition grows like `|a₀|²`, and with
//! the energy operator's own conditioning the banded Cholesky met a negative pivot from
//! `|a₀| ≈ 3e4` on ("banded system is not positive definite", `VM_ERR_INTERNAL`; a plank by
//! a box with a 170° turn, measured). Rotating about the barycenter instead (a basis of the
//! same tangent space) made the error disappear at 1e4…1e8 — the cause — and exposed the
//! next one: the barrier projections of both obstacle methods aim a rounding slack of
//! `1e-12 ×` the body's (or the scene's) size above the offset surface, while distances
//! computed at world coordinates round at `~ε |a₀|`: from 1e5 on, "cannot be placed outside
//! the clearance offset (offset distance −2e-13)" (`VM_ERR_INFEASIBLE`) for VMDPO I and II.
//!
//! # What
//!
//! So [`super::solve_in_scene`] solves far from the origin in a local frame: when the
//! centre `c` of the key barycenters' bounding box is farther than [`SHIFT_RATIO`] times the
//! problem's extent `E` (the box's largest side plus the body's diameter) from the origin in
//! some coordinate, the keys and the scene are moved by `−ref` (`ref_j` is `c_j` with its
//! two lowest bits cleared in the coordinates where `|c_j| > 8E`, 0 in the others), the solve
//! runs there, and the motion is moved back. Nearer to the
//! origin nothing changes (bitwise: the shipped scenes are centred at the origin). Moving the
//! scene (`Scene::translated`) rebuilds it from the moved vertices when it has at most 50k
//! triangles, so that an exact translate of a problem is bitwise the same local problem;
//! larger scenes copy the prepared geometry of every obstacle whose vertices all move
//! exactly — as vertices of about the magnitude of `ref` do (Sterbenz) — and rebuild the
//! others (measured for 328k triangles on this busy two-core host: copied in 0.08–0.2 s,
//! rebuilt in 1.0–2.5 s).
//!
//! # The certificate of the moved-back motion
//!
//! The motion returned is a new [`Motion`] through the world nodes `W_i`: the local nodes
//! plus `ref` (rounded), the keys exactly the caller's. Its nodes minus `ref` are computed
//! again, `L'_i = W_i − ref`, and every one of these subtractions is checked to be exact (the
//! exact rounding error from Knuth's TwoSum is 0; by Sterbenz's lemma it is whenever `W_i`
//! lies within a factor 2 of `ref`). Then the spline through the `L'_i` plus
//! `ref` **is** the spline through the `W_i` (same knots, a spline reproduces constants), the
//! rotation parts are the same numbers, and the two evaluations of [`Motion::sample`] differ
//! only by rounding at world magnitude: the translation `a·W_i + b·W_{i+1} + …` with
//! `a + b = 1` up to `2ε` is about 10 roundings of numbers of size `|ref| + |L|` (the second
//! derivatives are the same numbers in both frames: their right-hand sides are differences
//! of the nodes, exact in both), and the user-frame conversion `a₀ − R s` two more. The local
//! motion through the `L'_i` is certified in the moved scene against the clearance plus
//! `s = ` [`WORLD_ROUNDING`]` · (|ref|_∞ + max |L'| + r) + e_v` (`e_v` the largest rounding
//! error of a moved vertex, 0 for an exact translate; the signed distance is 1-Lipschitz in
//! displacements of the body and of the obstacles' vertices), so the body at every time of
//! the world motion keeps the clearance; the certified bound reported is the local one
//! minus `s`. For the enclosing-ball method its ball certificate is moved the same way. When a
//! subtraction is not exact (a motion that wandered farther than about `|ref|/2` from `ref`)
//! the world motion is certified in the world scene instead, with the certificate's own
//! rounding slack. The distances at the checked poses (`min_clearance`) are those measured in
//! the local frame.

use std::time::Instant;

use super::certify::{Certificate, CertifyBudget, certify_motion};
use super::geom::V3;
use super::scene::{Scene, two_sum};
use crate::error::Result;
use crate::kinematics::Body;
use crate::motion::Motion;
use crate::motion::discretize::Key;

/// A solve moves to a local frame when the key barycenters' centre is farther from the
/// origin, in some coordinate, than this many times the problem's extent.
pub const SHIFT_RATIO: f64 = 8.0;

/// Relative rounding slack of evaluating the moved-back motion at world coordinates (about
/// 12 roundings of `ε/2 = 1.1e-16` each, `1.3e-15`, with a factor 75 to spare).
pub const WORLD_ROUNDING: f64 = 1e-13;

/// The local frame of a solve: positions are relative to `offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// The reference point `ref` (world).
    pub offset: [f64; 3],
    /// The problem's extent `E` (largest side of the key barycenters' box plus the body's
    /// diameter).
    pub extent: f64,
}

/// What the local frame did (in [`super::SceneReport::local_frame`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalFrameReport {
    /// The reference point subtracted from every position.
    pub offset: [f64; 3],
    /// The rounding slack `s` subtracted from the local certified bound (see the module
    /// docs); 0 when the motion was certified in the world scene.
    pub slack: f64,
    /// Largest rounding error of a moved obstacle vertex (0: the exact translate).
    pub vertex_error: f64,
    /// Whether the moved-back motion's nodes minus the offset were exact, so that it was
    /// certified in the local frame (else in the world scene).
    pub exact: bool,
    /// Seconds moving the scene.
    pub scene_seconds: f64,
}

impl LocalFrame {
    /// The frame for keys (validated, world) of `body`, or `None` near the origin.
    pub fn choose(body: &Body, keys: &[Key]) -> Option<LocalFrame> {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for k in keys {
            lo = lo.inf(&k.pose.translation);
            hi = hi.sup(&k.pose.translation);
        }
        let extent = (hi - lo).amax() + 2.0 * body.mass_properties().bounding_radius;
        let centre = (lo + hi) * 0.5;
        if !extent.is_finite() || !(centre.amax() > SHIFT_RATIO * extent) {
            return None;
        }
        let mut offset = [0.0; 3];
        for (j, o) in offset.iter_mut().enumerate() {
            let c = centre[j];
            // Only the coordinates that are far out: moving the others (a height of 1.5 in
            // UTM coordinates, say) would make their subtractions inexact for no gain.
            if !(c.abs() > SHIFT_RATIO * extent) {
                continue;
            }
            // Clear the two lowest bits: `ref` is then a multiple of the ulp of every number
            // up to 4 |c_j|, so nodes that far out still move back exactly.
            let g = ulp(c.abs()) * 4.0;
            *o = if g > 0.0 && g.is_finite() {
                (c / g).round() * g
            } else {
                c
            };
        }
        Some(LocalFrame { offset, extent })
    }

    fn v(&self) -> V3 {
        V3::from(self.offset)
    }

    /// The key translations moved into the frame (rounded).
    pub fn local_translations(&self, translations: &[[f64; 3]]) -> Vec<[f64; 3]> {
        translations
            .iter()
            .map(|t| std::array::from_fn(|j| t[j] - self.offset[j]))
            .collect()
    }

    /// The world motion of the local motion `local` (keys `world_keys`, validated), and the
    /// local motion through its nodes minus the offset when every such subtraction is exact
    /// (see the module docs).
    pub fn to_world(
        &self,
        body: &Body,
        local: &Motion,
        world_keys: &[Key],
        local_keys: &[Key],
    ) -> Result<(Motion, Option<Motion>)> {
        let n = local.pose_count();
        let key_nodes = local.key_indices().to_vec();
        // Keys the local motion outputs as given stay the caller's keys.
        let mut exact = vec![None; n];
        for (k, &kn) in key_nodes.iter().enumerate() {
            let lk = &local_keys[k];
            let q = crate::motion::quat_wxyz(&lk.quaternion);
            let t: [f64; 3] = lk.translation.into();
            let mq = local.quaternions()[kn];
            let same_q = mq == q || mq.iter().zip(&q).all(|(a, b)| *a == -*b);
            if same_q && local.translations()[kn] == t {
                exact[kn] = Some(k);
            }
        }
        let offset = self.v();
        let cyclic = local.cyclic();
        let knots = local.node_times().to_vec();
        let nk = knots.len() - usize::from(cyclic);
        let resample = local.resampled_times();
        let spline = local.spline();
        // The knot of every output key pose held as given (the world key replaces it there).
        let mut knot_key = vec![None; nk];
        for (i, e) in exact.iter().enumerate() {
            if let Some(k) = *e {
                let at = match resample {
                    None => Some(i),
                    Some(r) => knots.iter().position(|&u| u == r[i]),
                };
                if let Some(j) = at.filter(|&j| j < nk) {
                    knot_key[j] = Some(k);
                }
            }
        }
        let mut world_x = Vec::with_capacity(12 * nk);
        let mut local_x = Vec::with_capacity(12 * nk);
        let mut all_exact = true;
        for i in 0..nk {
            let node = match resample {
                None => local.principal_poses()[i].to_vec12(),
                Some(_) => {
                    let mut v = [0.0; 12];
                    v.copy_from_slice(spline.knot_value(i));
                    v
                }
            };
            let mut w = match knot_key[i] {
                Some(k) => world_keys[k].pose.to_vec12(),
                None => node,
            };
            if knot_key[i].is_none() {
                for j in 0..3 {
                    w[j] += offset[j];
                }
            }
            let mut l = w;
            for j in 0..3 {
                let (s, e) = two_sum(w[j], -offset[j]);
                l[j] = s;
                all_exact &= e == 0.0;
            }
            world_x.extend_from_slice(&w);
            local_x.extend_from_slice(&l);
        }
        let frame = local.time_frame();
        let times = local.output_times_with_end().to_vec();
        let user = |keys: &[Key]| -> Vec<([f64; 4], [f64; 3])> {
            keys.iter()
                .map(|k| {
                    (
                        crate::motion::quat_wxyz(&k.quaternion),
                        k.translation.into(),
                    )
                })
                .collect()
        };
        let report = local.report().clone();
        let world = Motion::from_nodes(
            body,
            cyclic,
            frame,
            knots.clone(),
            &world_x,
            resample,
            times.clone(),
            key_nodes.clone(),
            &exact,
            &user(world_keys),
            report.clone(),
        )?;
        let snapped = if all_exact {
            Some(Motion::from_nodes(
                body,
                cyclic,
                frame,
                knots,
                &local_x,
                resample,
                times,
                key_nodes,
                &exact,
                &user(local_keys),
                report,
            )?)
        } else {
            None
        };
        Ok((world, snapped))
    }

    /// The slack `s` of the module docs for the local motion `m` and the scene's vertex
    /// error.
    pub fn slack(&self, body: &Body, m: &Motion, vertex_error: f64) -> f64 {
        let local = m
            .principal_poses()
            .iter()
            .map(|p| p.translation.amax())
            .fold(0.0, f64::max);
        let r = body.mass_properties().bounding_radius;
        WORLD_ROUNDING * (self.v().amax() + local + r) + vertex_error
    }
}

/// The spacing of the doubles at `x ≥ 0` (the distance to the next larger one).
fn ulp(x: f64) -> f64 {
    if !x.is_finite() {
        return f64::NAN;
    }
    let next = f64::from_bits(x.to_bits() + 1);
    next - x
}

/// The certificate of the moved-back motion (module docs): `snapped` certified in the moved
/// scene `local_scene` against `clearance + slack`, bounds lowered by `slack`; or, when
/// `snapped` is `None`, `world` in `world_scene` against `clearance`. Returns the
/// certificate and the seconds spent.
pub(crate) fn certify_moved_back(
    local_scene: &Scene,
    world_scene: &Scene,
    snapped: Option<&Motion>,
    world: &Motion,
    clearance: f64,
    slack: f64,
) -> Result<(Certificate, f64)> {
    let t = Instant::now();
    let cert = match snapped {
        Some(m) => lowered(
            certify_motion(local_scene, m, clearance + slack, &CertifyBudget::default())?,
            slack,
        ),
        None => certify_motion(world_scene, world, clearance, &CertifyBudget::default())?,
    };
    Ok((cert, t.elapsed().as_secs_f64()))
}

/// A certificate against `clearance + slack` restated against `clearance`: its lower bounds
/// lowered by `slack`.
fn lowered(mut c: Certificate, slack: f64) -> Certificate {
    c.min_distance_lower_bound -= slack;
    for f in &mut c.failed {
        f.lower_bound -= slack;
    }
    c
}
