//! Variational motion design in the presence of obstacles II (VMDPO II, thesis sect. 6.3,
//! Alg. 8): the barrier manifold `M_B ⊂ R¹³` over the rigid poses `M⁶ ⊂ R¹²`.
//!
//! A pose `A = (a₀, a₁, a₂, a₃)` (principal frame: `a₀` the barycenter, `aⱼ` the rotated
//! principal axes) has the offset distance `s(A) = d(A) − δ`, with `d` the exact signed
//! body–scene distance ([`Scene::body_distance`]) and `δ` the clearance (sect. 6.3.1 with the
//! obstacles replaced by their δ-offsets). With the blend profile `f_ρ` of
//! [`super::barrier`] (a quarter circle: `f(0) = ρ`, infinite slope, `f(ρ) = f′(ρ) = 0`) the
//! barrier manifold is `{(A, f_ρ(s(A))) : s ≥ 0}` joined with the cylinder `s = 0, h ≥ ρ`.
//!
//! **Tangent spaces (sect. 6.3.2).** Far from the obstacles (`s ≥ ρ`): the six velocity
//! fields of `M⁶` with a zero 13th coordinate. In the blend (`0 ≤ s < ρ`), with the closest
//! point `p_f` on the body, the contact normal `n_c` (out of the obstacle) and `t₁, t₂ ⊥ n_c`:
//! the five gliding motions — rotations about the lines through `p_f` along `t₁, t₂, n_c`
//! (Plücker coordinates `(g, p_f × g)`) and translations along `t₁, t₂` (eqs. 6.3, 6.4),
//! mapped to `R¹²` by eq. 6.1 `(c̄ + c × a₀, c × a₁, c × a₂, c × a₃)` with 13th coordinate 0
//! (eq. 6.5) — and `T₆ = (τ₁ n_c, 0, 0, 0, τ₂)` with `(τ₁, τ₂)` the unit tangent of the
//! profile (eq. 6.8, valid on the cylinder).
//!
//! **Projection (sect. 6.3.3).** Drop the 13th coordinate, project onto `M⁶` (the weighted
//! closest rotation), recompute `d`; then the closest point `(s*, h*)` of the profile curve to
//! `(s, h)` and a translation along `n_c` to offset `s*` (Newton steps on the exact distance;
//! the thesis' "translate the body out of the obstacle along the common normal").
//!
//! **Admissible steps.** A node may not jump through an obstacle and consecutive nodes may
//! not straddle one: between two poses `A, B` (barycenter interpolated linearly, rotation by
//! the geodesic) every body point at the fraction `u` is at most `u·L` from its place at `A`
//! and `(1 − u)·L` from its place at `B`, `L = |b₀ − a₀| + θ·r` (`θ` the relative rotation
//! angle, `r` the body's bounding radius about its barycenter: the arc of the rotation), and
//! the signed distance is 1-Lipschitz under such displacements, so on a piece with end
//! distances `d₀, d₁` it is at least `(d₀ + d₁ − piece length)/2`; the segment is accepted
//! when bisection proves it above `δ − η`, `η = max(δ/2, 0.02 r)`.
//!
//! **Fast path.** Every distance first asks the grid field ([`DistanceField::body_decides`],
//! about 1 µs a pose); the exact engine runs only for poses the field cannot decide, and the
//! node-move and edge checks, which need lower bounds only, ask it with a tolerance of a
//! tenth of `η` ([`Scene::body_distance_within`]). Each node's last measurements (at its
//! current pose and at the latest trial pose) are remembered between the optimiser's batch
//! hooks, so the tangent bases and the edge checks after an accepted step reuse the
//! projection's queries, and the projection seeds its exact queries with an upper bound
//! from them: the node's last closest pair carried to the new pose (and, for the push out
//! along the normal, the pair just measured carried along the push). The field is exact up
//! to the clearance plus 1.5 body radii (and four cells); started from VMDPO I by
//! [`super::solve_in_scene`], VMDPO II reuses the field of the barycenter path's geodesic
//! starts, built with that cap on VMDPO I's grid, instead of building a second one. The field
//! only proves distances above a threshold, where the outcome (no contact frame, height 0)
//! is the exact engine's too; its lower bounds also start the segment checks' bisection, so
//! another grid can change the motion only where a check ends differently (not seen: the
//! benchmark's 15 jittered key sets give bitwise the same motions with either grid).
//!
//! **Schedule.** Blend radius from `0.25 r` to `1e-6 r` (÷10 per round, the last step
//! larger where a round would land within 5× of the end), rounds ending when
//! the energy drops by less than `1e-6` over 5 iterations (the last one too) or when the
//! line search has backtracked to steps `s` with `s ‖t‖²` below that fraction of the energy
//! ([`OptimOptions::energy_tolerance`](crate::optimize::OptimOptions::energy_tolerance)),
//! the line search starting at most 8 times the last accepted step
//! ([`OptimOptions::step_memory`](crate::optimize::OptimOptions::step_memory)) and, in a
//! round's first iteration, at most twice the step the previous round's first iteration
//! accepted ([`OptimOptions::first_step`](crate::optimize::OptimOptions::first_step)), and a
//! clearance pad of `1e-3 r` from the first round (poses gliding at exactly the clearance
//! cannot be certified between them); where the certificate still fails, the clearance is
//! padded by twice the shortfall and the rounds run again from the first blend radius (and,
//! when that rerun ends more than 5% above the first pass's energy, once more with 1.25× the
//! padding, the lower certified result kept).
//!
//! **Threads.** The per-node work of every batch hook and the certificate's stretches run
//! on [`distance_threads`] threads; every item is computed the same way on any thread, so
//! the motion is bitwise the same for any count. Measured with
//! `examples/bench_full_shape.rs` (300 poses, a box among four pillars): 0.24 s with
//! 12-triangle meshes; 1.55–1.58 s on one thread and 0.95–0.99 s on two with a 49 152-triangle
//! body and 9408 obstacle triangles (the 70k-triangle bunny: 1.63–1.70 s / 1.00–1.03 s),
//! 2026-12-21, whole solve; see the README.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use nalgebra::UnitQuaternion;

use super::barrier::{BarrierStats, closest_on_profile, complete_frame, profile};
use super::field::DistanceField;
use super::geom::V3;
use super::scene::Scene;
use crate::kinematics::Body;
use crate::kinematics::pose::Pose;
use crate::optimize::manifold::ProjectionFailure;
use crate::optimize::{Manifold, RigidManifold};

/// The barrier manifold `M_B ⊂ R¹³` (see the [module docs](self)).
pub struct BarrierPoses<'a> {
    scene: &'a Scene,
    body: &'a Body,
    field: Option<&'a DistanceField>,
    rigid: RigidManifold,
    metric: [f64; 13],
    clearance: f64,
    /// The caller's clearance δ ≤ `clearance` (the manifold's may be padded): every node of
    /// a polygon on the manifold, keys included, keeps at least δ.
    base_clearance: f64,
    rho: f64,
    radius: f64,
    slack: f64,
    tunnel: f64,
    exact_queries: AtomicUsize,
    field_decisions: AtomicUsize,
    distance_nanos: AtomicU64,
    /// Wall-clock nanoseconds in the batch hooks: tangent bases, projections, edges.
    hook_nanos: [AtomicU64; 3],
    /// Exact queries made in the batch hooks.
    hook_queries: [AtomicUsize; 3],
    /// Per node: the last measurement at its current pose and at its latest trial pose.
    measured: std::sync::RwLock<Vec<[Option<Measured>; 2]>>,
    /// Nanoseconds per item of the last call of each batch hook and of
    /// [`Self::place_all`] (`u64::MAX`: not measured yet, so the first call runs in parallel).
    hook_item_nanos: [AtomicU64; 4],
    threads: usize,
}

/// Offset distance of a pose with the contact frame when below the cut-off.
#[derive(Debug, Clone, Copy)]
struct Contact {
    s: f64,
    /// (contact normal, closest point on the body), world.
    frame: Option<(V3, V3)>,
    /// The lower bound of the distance the query returned (the exact distance with a frame).
    d: f64,
}

/// The last distance query at a node's pose, remembered between the batch hooks: a trial
/// step's projection measures every node at its new pose, and when the step is accepted the
/// next tangent bases, edge checks and node-move checks ask about the same poses.
#[derive(Debug, Clone, Copy)]
struct Measured {
    /// The pose (12 numbers), compared bit for bit.
    key: [f64; 12],
    contact: Contact,
}

impl Measured {
    fn of(&self, x: &[f64]) -> Option<&Contact> {
        (self.key[..] == x[..12]).then_some(&self.contact)
    }
}

fn pose_of(x: &[f64]) -> Pose {
    Pose::from_vec12_unchecked(&x[..12])
}

impl<'a> BarrierPoses<'a> {
    /// The barrier manifold with blend radius `rho > 0` against the `clearance`-offset of the
    /// scene for `body`; `field` (optional, built with at least this clearance + the body's
    /// radius as margin) decides far poses without exact queries.
    pub fn new(
        scene: &'a Scene,
        body: &'a Body,
        field: Option<&'a DistanceField>,
        clearance: f64,
        base_clearance: f64,
        rho: f64,
    ) -> Self {
        let w = body.weights();
        let mut metric = [1.0; 13];
        metric[..12].copy_from_slice(&crate::motion::metric12(&w));
        let radius = body.mass_properties().bounding_radius;
        BarrierPoses {
            scene,
            body,
            field,
            rigid: RigidManifold::new(w),
            metric,
            clearance,
            base_clearance: base_clearance.min(clearance),
            rho,
            radius,
            slack: 1e-12 * (radius + clearance).max(1e-300),
            tunnel: (0.5 * clearance).max(0.02 * radius),
            exact_queries: AtomicUsize::new(0),
            field_decisions: AtomicUsize::new(0),
            distance_nanos: AtomicU64::new(0),
            hook_nanos: Default::default(),
            hook_queries: Default::default(),
            hook_item_nanos: [const { AtomicU64::new(u64::MAX) }; 4],
            measured: Default::default(),
            threads: distance_threads(),
        }
    }

    /// The distance work done so far.
    pub fn stats(&self) -> BarrierStats {
        BarrierStats {
            exact_queries: self.exact_queries.load(Ordering::Relaxed),
            field_decisions: self.field_decisions.load(Ordering::Relaxed),
            distance_seconds: self.distance_nanos.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }

    /// Wall-clock seconds in the batch hooks so far: (tangent bases, projections with node
    /// moves, polygon edges).
    pub fn hook_seconds(&self) -> (f64, f64, f64) {
        let s = |k: usize| self.hook_nanos[k].load(Ordering::Relaxed) as f64 * 1e-9;
        (s(0), s(1), s(2))
    }

    /// Exact queries in the batch hooks so far: (tangent bases, projections, edges).
    pub fn hook_queries(&self) -> (usize, usize, usize) {
        let q = |k: usize| self.hook_queries[k].load(Ordering::Relaxed);
        (q(0), q(1), q(2))
    }

    fn add_hook_time(&self, hook: usize, start: (Instant, usize)) {
        let ns = start.0.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        self.hook_nanos[hook].fetch_add(ns, Ordering::Relaxed);
        let q = self.exact_queries.load(Ordering::Relaxed) - start.1;
        self.hook_queries[hook].fetch_add(q, Ordering::Relaxed);
    }

    fn hook_start(&self) -> (Instant, usize) {
        self.flush();
        (Instant::now(), self.exact_queries.load(Ordering::Relaxed))
    }

    /// Moves this thread's tally of distance work into the shared counters. Every public
    /// entry point and every worker thread of [`Self::split`] ends with it, so the shared
    /// counters are touched once per batch, not once per query (two threads updating them
    /// per query made the cache line bounce between the cores).
    fn flush(&self) {
        let t = TALLY.with(|c| c.replace(Tally::default()));
        if t.exact > 0 {
            self.exact_queries.fetch_add(t.exact, Ordering::Relaxed);
        }
        if t.field > 0 {
            self.field_decisions.fetch_add(t.field, Ordering::Relaxed);
        }
        if t.nanos > 0 {
            self.distance_nanos.fetch_add(t.nanos, Ordering::Relaxed);
        }
    }

    /// Runs `f(indices)` over the items `0..count` on `self.threads` threads (the calling one
    /// included), which take [`GRAIN`] consecutive items at a time until none are left; the
    /// results of all calls in no particular order (each carries its items). Inline, one
    /// call on one thread, when there are few items or when the last call of the same
    /// `hook` predicts less than [`PARALLEL_MIN_NANOS`] of work (coarse meshes: starting a
    /// thread costs more than it saves). Every item is computed the same way either way.
    fn split<R: Send>(
        &self,
        hook: usize,
        count: usize,
        f: impl Fn(&[usize]) -> R + Sync,
    ) -> Vec<R> {
        let per_item = self.hook_item_nanos[hook].load(Ordering::Relaxed);
        let predicted = per_item.saturating_mul(count as u64);
        let threads = if predicted < PARALLEL_MIN_NANOS {
            1
        } else {
            self.threads.min(count / MIN_ITEMS_PER_THREAD).max(1)
        };
        let start = Instant::now();
        let out = if threads <= 1 {
            let all: Vec<usize> = (0..count).collect();
            let r = f(&all);
            self.flush();
            vec![r]
        } else {
            // Dynamic: each thread takes the next few items (a few nodes in contact cost
            // more than all the others; a fixed deal left one thread waiting).
            let next = AtomicUsize::new(0);
            let work = || {
                let mut outs = Vec::new();
                loop {
                    let k = next.fetch_add(GRAIN, Ordering::Relaxed);
                    if k >= count {
                        break;
                    }
                    let items: Vec<usize> = (k..(k + GRAIN).min(count)).collect();
                    outs.push(f(&items));
                }
                self.flush();
                outs
            };
            std::thread::scope(|sc| {
                let work = &work;
                let handles: Vec<_> = (1..threads).map(|_| sc.spawn(work)).collect();
                let mut out = work();
                for h in handles {
                    out.extend(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
                }
                out
            })
        };
        // Work per item, as if on one thread.
        let ns = start.elapsed().as_nanos().min(u64::MAX as u128) as u64;
        let work = ns.saturating_mul(threads as u64) / (count.max(1) as u64);
        self.hook_item_nanos[hook].store(work, Ordering::Relaxed);
        out
    }

    /// The remembered measurement of node `i` at pose `x` (12 numbers), if any.
    fn known(cache: &[[Option<Measured>; 2]], i: usize, x: &[f64]) -> Option<Measured> {
        cache
            .get(i)?
            .iter()
            .flatten()
            .find(|m| m.of(x).is_some())
            .copied()
    }

    fn cache(&self) -> std::sync::RwLockReadGuard<'_, Vec<[Option<Measured>; 2]>> {
        self.measured.read().unwrap_or_else(|e| e.into_inner())
    }

    /// The blend radius.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// Lower bound of the distance when it is at least `threshold` (field), else the exact
    /// distance with the contact frame. Returns `(distance, frame)`. `seed`, when given, is
    /// an upper bound of the distance believed valid (the distance of two surface points at
    /// this pose): the exact query starts from it and prunes everything farther from the
    /// first node pair on (measured on the 49k-triangle box: projections −12%; a query near
    /// contact with a tight seed costs about half of one with a loose cut-off); should the
    /// seed be too small after all, the query is repeated without it, so the distance never
    /// depends on the seed (only which of equally near pairs is reported may).
    fn distance(&self, pose: &Pose, threshold: f64, seed: Option<f64>) -> (f64, Option<(V3, V3)>) {
        let start = Instant::now();
        let (r, t) = pose.to_user(self.body);
        if let Some(lower) = self.field_lower(&r, &t, threshold, start) {
            return (lower, None);
        }
        let mut d = match seed {
            Some(u) if u < threshold => self.scene.body_distance(self.body, &r, &t, u),
            _ => self.scene.body_distance(self.body, &r, &t, threshold),
        };
        if !d.exact && d.distance < threshold {
            d = self.scene.body_distance(self.body, &r, &t, threshold);
        }
        tally(true, start);
        if !d.exact {
            return (d.distance, None);
        }
        let n = d.normal.try_normalize(0.0);
        (d.distance, n.map(|n| (n, d.point_on_body)))
    }

    /// A lower bound of the distance that is at least `threshold` when the field decides,
    /// else within [`EDGE_TOLERANCE`] of the tunnelling allowance below the exact distance
    /// ([`Scene::body_distance_within`]).
    fn lower_bound(&self, pose: &Pose, threshold: f64) -> f64 {
        let start = Instant::now();
        let (r, t) = pose.to_user(self.body);
        if let Some(lower) = self.field_lower(&r, &t, threshold, start) {
            return lower;
        }
        let tol = EDGE_TOLERANCE * self.tunnel;
        let d = self
            .scene
            .body_distance_within(self.body, &r, &t, threshold, tol);
        tally(true, start);
        d.distance - tol
    }

    /// The field's lower bound of the distance of the user pose `(r, t)` when it proves it
    /// at least `threshold` (counted as a field decision started at `start`).
    fn field_lower(
        &self,
        r: &nalgebra::Matrix3<f64>,
        t: &V3,
        threshold: f64,
        start: Instant,
    ) -> Option<f64> {
        let lower = self
            .field?
            .body_decides(self.scene, self.body, r, t, threshold)?;
        tally(false, start);
        Some(lower)
    }

    fn contact(&self, pose: &Pose, cutoff: f64, seed: Option<f64>) -> Contact {
        let (d, frame) = self.distance(pose, self.clearance + cutoff, seed);
        match frame {
            Some(f) => Contact {
                s: d - self.clearance,
                frame: Some(f),
                d,
            },
            None => Contact {
                s: (d - self.clearance).max(cutoff),
                frame: None,
                d,
            },
        }
    }

    /// The offset distance `s = d − clearance` of a 12-vector pose (exact below `rho`).
    pub fn offset_distance(&self, x: &[f64]) -> f64 {
        let s = self.contact(&pose_of(x), self.rho, None).s;
        self.flush();
        s
    }

    /// Lifts a rigid pose (12 numbers) onto the manifold: its 13th coordinate.
    pub fn lift(&self, x: &[f64]) -> f64 {
        let h = profile(self.rho, self.contact(&pose_of(x), self.rho, None).s);
        self.flush();
        h
    }

    /// Places a polygon (13 numbers per node) on the manifold, as a round starts: the `fixed`
    /// nodes lifted ([`Self::lift`]), the others projected ([`Manifold::project`]), on the
    /// distance threads (every node the same on any thread). On failure, the first failing
    /// node with its projection failure.
    pub(crate) fn place_all(
        &self,
        x: &mut [f64],
        fixed: &[bool],
    ) -> Result<(), (usize, ProjectionFailure)> {
        let n = x.len() / 13;
        let src: &[f64] = x;
        let parts = self.split(3, n, |mine| {
            let mut res = Vec::with_capacity(mine.len());
            for &i in mine {
                let y = &src[13 * i..13 * i + 13];
                let mut o = [0.0; 13];
                o.copy_from_slice(y);
                let r = if fixed[i] {
                    o[12] = profile(self.rho, self.contact(&pose_of(y), self.rho, None).s);
                    Ok(())
                } else {
                    self.project_inner(y, &mut o, None).map(|_| ())
                };
                res.push((i, r.map(|()| o)));
            }
            res
        });
        let mut placed: Vec<Option<Result<[f64; 13], ProjectionFailure>>> = vec![None; n];
        for (i, r) in parts.into_iter().flatten() {
            placed[i] = Some(r);
        }
        for (i, r) in placed.into_iter().enumerate() {
            match r {
                Some(Ok(o)) => x[13 * i..13 * i + 13].copy_from_slice(&o),
                Some(Err(f)) => return Err((i, f)),
                None => {}
            }
        }
        Ok(())
    }

    /// Whether the body moving from pose `a` to pose `b` (12-vectors; barycenter linear,
    /// rotation geodesic) keeps the distance above `clearance − η` (see the module docs).
    pub fn segment_clear(&self, a: &[f64], b: &[f64]) -> bool {
        let ok = self.segment_clear_inner(a, b, None, None);
        self.flush();
        ok
    }

    /// [`Self::segment_clear`] with lower bounds of the end distances when known.
    fn segment_clear_inner(&self, a: &[f64], b: &[f64], da: Option<f64>, db: Option<f64>) -> bool {
        let pa = pose_of(a);
        let pb = pose_of(b);
        let qa = crate::motion::quat_from_matrix(&pa.rotation);
        let qb = crate::motion::quat_from_matrix(&pb.rotation);
        let floor = self.clearance - self.tunnel;
        // Every body point moves at most `u·len` from its place at `a` (and `(1 − u)·len` from
        // its place at `b`) at the fraction `u`: translation plus the arc of the rotation.
        let len = (pb.translation - pa.translation).norm() + qa.angle_to(&qb) * self.radius;
        let at = |u: f64| -> Pose {
            let q = qa.slerp(&qb, u);
            Pose {
                rotation: q.to_rotation_matrix().into_inner(),
                translation: pa.translation + (pb.translation - pa.translation) * u,
            }
        };
        // So on a piece with end distances d0, d1 the distance is at least
        // (d0 + d1 − piece length) / 2. Both ends of the whole segment keep the base clearance
        // δ (they are nodes of a polygon on the manifold): short segments need no query.
        if self.base_clearance - 0.5 * len >= floor {
            return true;
        }
        let dist = |u: f64, reach: f64| self.lower_bound(&at(u), reach);
        let d0 = da.unwrap_or_else(|| dist(0.0, floor + len));
        let d1 = db.unwrap_or_else(|| dist(1.0, floor + len));
        let mut stack = vec![(0.0f64, d0, 1.0f64, d1, 0u32)];
        while let Some((u0, d0, u1, d1, depth)) = stack.pop() {
            let piece = len * (u1 - u0);
            if 0.5 * (d0 + d1 - piece) >= floor {
                continue;
            }
            if d0 < floor || d1 < floor || depth >= 12 {
                return false;
            }
            let mid = 0.5 * (u0 + u1);
            let dm = dist(mid, floor + 0.5 * piece);
            stack.push((mid, dm, u1, d1, depth + 1));
            stack.push((u0, d0, mid, dm, depth + 1));
        }
        true
    }

    /// The tangent basis at `x`, from the remembered measurement `known` at that pose when
    /// given (taken with a cut-off at least `rho`: a frame farther than `rho` counts as
    /// none, as a fresh query with cut-off `rho` would report).
    fn tangent_basis_inner(&self, x: &[f64], basis: &mut [f64], known: Option<&Contact>) {
        basis[..78].fill(0.0);
        let c = match known {
            Some(k) if k.frame.is_some() && k.d - self.clearance < self.rho => *k,
            Some(k) => Contact {
                s: (k.d - self.clearance).max(self.rho),
                frame: None,
                d: k.d,
            },
            None => self.contact(&pose_of(x), self.rho, None),
        };
        let Some((n, p)) = c.frame else {
            let mut b12 = [0.0; 72];
            self.rigid.tangent_basis(&x[..12], &mut b12);
            for l in 0..6 {
                basis[l * 13..l * 13 + 12].copy_from_slice(&b12[l * 12..(l + 1) * 12]);
            }
            return;
        };
        let (t1, t2) = complete_frame(&n);
        // Velocity fields (c, c̄): rotations about the lines through p along t1, t2, n and the
        // translations along t1, t2 (eqs. 6.3, 6.4).
        let fields: [(V3, V3); 5] = [
            (t1, p.cross(&t1)),
            (t2, p.cross(&t2)),
            (n, p.cross(&n)),
            (V3::zeros(), t1),
            (V3::zeros(), t2),
        ];
        for (l, (cv, cbar)) in fields.iter().enumerate() {
            let row = &mut basis[l * 13..(l + 1) * 13];
            let v0 = cbar + cross(cv, &x[0..3]);
            row[0..3].copy_from_slice(v0.as_slice());
            for k in 1..4 {
                let v = cross(cv, &x[3 * k..3 * k + 3]);
                row[3 * k..3 * k + 3].copy_from_slice(v.as_slice());
            }
        }
        let (tau1, tau2) = super::barrier::profile_tangent(self.rho, c.s.max(0.0), x[12]);
        let row = &mut basis[5 * 13..6 * 13];
        row[0..3].copy_from_slice((n * tau1).as_slice());
        row[12] = tau2;
    }

    /// An upper bound of the distance at pose `to` from the contact `c` measured at pose
    /// `from`: the distance of its two closest points with the body's point carried along
    /// (both stay surface points), plus a rounding margin. `None` unless `c` is apart.
    fn seed(&self, c: &Contact, from: &Pose, to: &Pose) -> Option<f64> {
        let (n, pb) = c.frame?;
        if !(c.d > 0.0) {
            return None;
        }
        let po = pb - n * c.d;
        let local = from.rotation.tr_mul(&(pb - from.translation));
        let u = (to.rotation * local + to.translation - po).norm();
        Some(u + SEED_MARGIN * (u + self.radius))
    }

    /// The projection of `y` (13 numbers) onto the manifold, with the measurement of the
    /// node's previous pose when known (`hint`: it seeds the first exact query).
    fn project_inner(
        &self,
        y: &[f64],
        out: &mut [f64],
        hint: Option<&Measured>,
    ) -> Result<Measured, ProjectionFailure> {
        let mut a = [0.0; 12];
        self.rigid.project(&y[..12], &mut a)?;
        let z = y[12];
        let reach = self.rho + z.abs();
        let mut pose = pose_of(&a);
        let seed = hint.and_then(|m| self.seed(&m.contact, &pose_of(&m.key), &pose));
        let c = self.contact(&pose, reach, seed);
        let Some((mut n, _)) = c.frame else {
            if c.s < reach {
                return Err(ProjectionFailure { margin: c.s });
            }
            out[..12].copy_from_slice(&a);
            out[12] = 0.0;
            return Ok(Measured { key: a, contact: c });
        };
        let mut last = c;
        let (target, z_new) = closest_on_profile(self.rho, c.s, z);
        let mut s = c.s;
        // Aim a rounding slack above the target, so that the result keeps s ≥ 0 exactly.
        let aim = target + self.slack;
        for _ in 0..8 {
            if (s - aim).abs() <= self.slack {
                break;
            }
            let before = pose;
            pose.translation += n * (aim - s);
            let seed = self.seed(&last, &before, &pose);
            let q = self.contact(&pose, target + self.rho, seed);
            last = q;
            s = q.s;
            match q.frame {
                Some((m, _)) => n = m,
                None => break,
            }
        }
        if !(s >= 0.0) || !pose.translation.iter().all(|v| v.is_finite()) {
            return Err(ProjectionFailure { margin: s });
        }
        let v = pose.to_vec12();
        out[..12].copy_from_slice(&v);
        out[12] = if target > 0.0 {
            profile(self.rho, s)
        } else {
            z_new.max(profile(self.rho, s))
        };
        Ok(Measured {
            key: v,
            contact: last,
        })
    }
}

#[inline]
fn cross(a: &V3, b: &[f64]) -> V3 {
    a.cross(&V3::new(b[0], b[1], b[2]))
}

impl Manifold for BarrierPoses<'_> {
    fn ambient_dim(&self) -> usize {
        13
    }
    fn tangent_dim(&self) -> usize {
        6
    }
    fn metric(&self) -> &[f64] {
        &self.metric
    }
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]) {
        self.tangent_basis_inner(x, basis, None);
        self.flush();
    }
    fn project(&self, y: &[f64], out: &mut [f64]) -> Result<(), ProjectionFailure> {
        let r = self.project_inner(y, out, None).map(|_| ());
        self.flush();
        r
    }
    fn admissible_move(&self, from: &[f64], to: &[f64]) -> bool {
        self.segment_clear(&from[..12], &to[..12])
    }
    fn admissible_polygon(&self, x: &[f64], cyclic: bool) -> bool {
        let start = self.hook_start();
        let n = x.len() / 13;
        let edges = if cyclic { n } else { n.saturating_sub(1) };
        // One failed edge decides: the other threads stop early too.
        let failed = AtomicBool::new(false);
        let cache = self.cache();
        let ok = self
            .split(2, edges, |mine| {
                mine.iter().all(|&i| {
                    if failed.load(Ordering::Relaxed) {
                        return false;
                    }
                    let j = (i + 1) % n;
                    let (a, b) = (&x[13 * i..13 * i + 12], &x[13 * j..13 * j + 12]);
                    let da = Self::known(&cache, i, a).map(|m| m.contact.d);
                    let db = Self::known(&cache, j, b).map(|m| m.contact.d);
                    let ok = self.segment_clear_inner(a, b, da, db);
                    if !ok {
                        failed.store(true, Ordering::Relaxed);
                    }
                    ok
                })
            })
            .into_iter()
            .all(|ok| ok);
        drop(cache);
        self.add_hook_time(2, start);
        ok
    }
    fn tangent_bases(&self, x: &[f64], free: &[usize], bases: &mut [f64]) {
        const B: usize = 6 * 13;
        let start = self.hook_start();
        let cache = self.cache();
        let parts = self.split(0, free.len(), |mine| {
            let mut out = vec![0.0; mine.len() * B];
            for (slot, &k) in mine.iter().enumerate() {
                let i = free[k];
                let xi = &x[13 * i..13 * i + 13];
                let known = Self::known(&cache, i, xi).map(|m| m.contact);
                self.tangent_basis_inner(xi, &mut out[slot * B..(slot + 1) * B], known.as_ref());
            }
            (mine.to_vec(), out)
        });
        drop(cache);
        for (mine, out) in parts {
            for (slot, &k) in mine.iter().enumerate() {
                bases[k * B..(k + 1) * B].copy_from_slice(&out[slot * B..(slot + 1) * B]);
            }
        }
        self.add_hook_time(0, start);
    }
    fn project_step(&self, x: &[f64], t: &[f64], s: f64, free: &[usize], out: &mut [f64]) -> bool {
        let start = self.hook_start();
        let failed = AtomicBool::new(false);
        let cache = self.cache();
        let parts = self.split(1, free.len(), |mine| {
            let mut res = Vec::with_capacity(mine.len() * 13);
            let mut seen = Vec::with_capacity(mine.len());
            for &k in mine {
                if failed.load(Ordering::Relaxed) {
                    return None;
                }
                let i = free[k];
                let mut y = [0.0; 13];
                for c in 0..13 {
                    y[c] = x[13 * i + c] + s * t[13 * i + c];
                }
                let mut o = [0.0; 13];
                let from = &x[13 * i..13 * i + 12];
                let old = Self::known(&cache, i, from);
                let ok = match self.project_inner(&y, &mut o, old.as_ref()) {
                    Ok(m) => {
                        let d_from = old.map(|m| m.contact.d);
                        let ok =
                            self.segment_clear_inner(from, &o[..12], d_from, Some(m.contact.d));
                        seen.push([Some(m), old]);
                        ok
                    }
                    Err(_) => false,
                };
                if !ok {
                    failed.store(true, Ordering::Relaxed);
                    return None;
                }
                res.extend_from_slice(&o);
            }
            Some((mine.to_vec(), res, seen))
        });
        drop(cache);
        self.add_hook_time(1, start);
        let mut results = Vec::with_capacity(parts.len());
        for p in parts {
            let Some(p) = p else { return false };
            results.push(p);
        }
        let mut cache = self.measured.write().unwrap_or_else(|e| e.into_inner());
        let n = x.len() / 13;
        if cache.len() != n {
            *cache = vec![[None, None]; n];
        }
        for (mine, res, seen) in results {
            for (slot, &k) in mine.iter().enumerate() {
                let i = free[k];
                out[13 * i..13 * i + 13].copy_from_slice(&res[13 * slot..13 * slot + 13]);
                // Keep the measurement at the current pose and add the new one.
                cache[i] = seen[slot];
            }
        }
        true
    }
}

/// Relative rounding margin of a seeded exact query's upper bound ([`BarrierPoses::seed`]):
/// far above the rounding of carrying a point between poses, far below any distance that
/// matters, and cheap (the query explores pairs up to the seed).
const SEED_MARGIN: f64 = 1e-9;

/// Distance tolerance of the node-move and edge checks relative to their tunnelling
/// allowance `η` (they only need lower bounds, see [`Scene::body_distance_within`]).
const EDGE_TOLERANCE: f64 = 0.1;

/// Distance work of one thread not yet added to the shared counters of a [`BarrierPoses`].
#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    exact: usize,
    field: usize,
    nanos: u64,
}

thread_local! {
    static TALLY: std::cell::Cell<Tally> = const {
        std::cell::Cell::new(Tally { exact: 0, field: 0, nanos: 0 })
    };
}

/// Counts one distance query (exact or decided by the field) started at `start`.
fn tally(exact: bool, start: Instant) {
    let ns = start.elapsed().as_nanos().min(u64::MAX as u128) as u64;
    TALLY.with(|c| {
        let mut t = c.get();
        if exact {
            t.exact += 1;
        } else {
            t.field += 1;
        }
        t.nanos = t.nanos.saturating_add(ns);
        c.set(t);
    });
}

/// Free nodes (or edges) per thread below which the work stays on one thread.
const MIN_ITEMS_PER_THREAD: usize = 16;
/// Items a thread of a batch takes at a time.
const GRAIN: usize = 2;
/// Predicted work of a batch below which it stays on one thread (starting and joining a
/// thread costs some 20–50 µs here).
const PARALLEL_MIN_NANOS: u64 = 400_000;

/// Threads for the per-node distance work of VMDPO II: [`set_distance_threads`] when set,
/// else `VARMOTION_THREADS` when it is a positive integer, else the available parallelism
/// (at most 8). Every node's result is
/// computed the same way on any thread, so the motion is bitwise identical for any count.
pub fn distance_threads() -> usize {
    let forced = THREADS_OVERRIDE.load(Ordering::Relaxed);
    if forced > 0 {
        return forced.min(8);
    }
    std::env::var("VARMOTION_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .min(8)
}

static THREADS_OVERRIDE: AtomicUsize = AtomicUsize::new(0);

/// Overrides [`distance_threads`] for the whole process (`None`: back to the environment /
/// available parallelism) — for benchmarks and tests comparing thread counts.
pub fn set_distance_threads(threads: Option<usize>) {
    THREADS_OVERRIDE.store(threads.unwrap_or(0), Ordering::Relaxed);
}

/// First blend radius relative to the body's bounding radius.
const RHO_START_BODY: f64 = 0.25;
/// Last blend radius relative to the body's bounding radius (small enough that the 13th
/// coordinate's pull on contact poses, O(ρ/h³), is negligible: on the pillars scene the
/// energy after the round at 1e-6 differs from the one after 1e-9 by 3e-6 relative).
const RHO_END_BODY: f64 = 1e-6;
/// Step fraction of the certificate of the result ([`super::certify::CertifyBudget`]): the
/// poses in contact keep only the pad above the clearance, and the conservative advancement
/// along them needs about `1/f` queries per pad of displacement; with 0.8 instead of the
/// default 0.5 the certificate of the 49k-triangle benchmark takes 0.78 s instead of 1.33 s,
/// and the certified bound is at least `δ + 0.2 (min − δ)` instead of `δ + 0.5 (min − δ)`.
const CERTIFY_STEP_FRACTION: f64 = 0.8;

/// Clearance pad of all rounds relative to the body's bounding radius (see
/// [`full_shape_motion`]).
const INITIAL_PAD_BODY: f64 = 1e-3;
/// A round stops once its energy dropped by at most this fraction over the optimiser's
/// window of 5 iterations (or after [`super::vcdpo::ROUND_ITERATIONS`]) — intermediate
/// rounds only track the shrinking barrier.
const ROUND_ENERGY_TOLERANCE: f64 = 1e-6;
/// The same for the last round. With a sharp barrier the tangential residual of the poses
/// in contact cannot be resolved (it stays near 0.2–1e-2), and the energy creeps down for
/// hundreds of iterations — by 1e-9 per iteration, or by 2e-7 (measured on pillars.json with
/// another tie-breaking of equal distances: 200 iterations to the limit for 3e-5 of E2, then
/// a padded rerun, 0.6 s instead of 0.3 s). At 1e-6 the benchmark cases, pillars.json and
/// window.json end at the same E2 to 7 digits as at 1e-8.
const FINAL_ENERGY_TOLERANCE: f64 = 1e-6;

/// A padded rerun that ends above this multiple of the refuted first pass's energy is kept
/// while the rerun is tried once more from the first pass with [`RETRY_PAD_FACTOR`] times its
/// padding; the lower-energy certified motion is returned. Where the interpolant sags between
/// coarse poses the rerun's outcome depends chaotically on the padding: `window.json` with
/// keys moved by 1e-6, 40 seeds, mean E2 0.4912 → 0.4851 (worst 0.564 → 0.523; unmoved keys
/// 0.628 → 0.489) for 9% more iterations; pillars.json (reruns within 1% of the first pass),
/// the cyclic and the 300-pose benchmarks unchanged.
const RETRY_ENERGY_RATIO: f64 = 1.05;
const RETRY_PAD_FACTOR: f64 = 1.25;

/// A round's line search starts at no more than this multiple of the step the previous
/// round's first iteration accepted. The first iteration of every round after the first
/// accepts a small step (the sharper barrier bends the contact poses' tangent steps off at
/// once: 2e-3, 2e-4, 2e-4, 3e-5 on the 49k-triangle benchmark); halving down from s = 1 took
/// 10–16 trial projections of every node there, a third of a round's work. The accepted
/// steps, hence the motion, are the same as long as the first accepted step is at most this
/// multiple of the previous one's (a search from 1 halves through the same powers of two);
/// benchmark, 5 jittered key sets: the same E2, 15% less time.
const FIRST_STEP_GROWTH: f64 = 2.0;

/// The optimiser options of a round of VMDPO II.
fn round_options(
    optim: &crate::optimize::OptimOptions,
    last: bool,
) -> crate::optimize::OptimOptions {
    let mut o = super::vcdpo::round_options(optim, last);
    o.energy_tolerance = optim.energy_tolerance.max(if last {
        FINAL_ENERGY_TOLERANCE
    } else {
        ROUND_ENERGY_TOLERANCE
    });
    o.step_memory = true;
    o
}

/// Where VMDPO II starts.
#[derive(Debug, Clone, Copy)]
pub enum FullShapeStart<'a> {
    /// A motion through the same keys with the same options (VMDPO I's).
    Motion(&'a crate::motion::Motion),
    /// One collision-free path of user poses (body → world) per key interval, from key `i`
    /// to key `i + 1` inclusive (e.g. from a sampling planner), resampled onto the nodes
    /// evenly in the body metric.
    Paths(&'a [Vec<(UnitQuaternion<f64>, nalgebra::Vector3<f64>)>]),
}

/// `count` principal-frame poses evenly spaced in the body metric along the path's edges as
/// the sampling planner certified them ([`super::sampling::edge_pose`]: barycenter linear,
/// rotation by the shortest slerp about it).
fn resample_path(
    body: &Body,
    path: &[(UnitQuaternion<f64>, nalgebra::Vector3<f64>)],
    count: usize,
) -> crate::error::Result<Vec<Pose>> {
    if path.len() < 2 || count < 2 {
        return Err(crate::error::Error::internal(
            "full shape: a start path needs two poses",
        ));
    }
    let w = body.weights();
    let pr: Vec<Pose> = path
        .iter()
        .map(|(q, t)| Pose::from_user(body, q, t))
        .collect();
    let mut cum = vec![0.0];
    for win in pr.windows(2) {
        let d =
            crate::kinematics::pose::dist2_vec12(&win[0].to_vec12(), &win[1].to_vec12(), &w).sqrt();
        cum.push(cum[cum.len() - 1] + d);
    }
    let mut out = Vec::with_capacity(count);
    for (seg, u) in super::geom::arc_length_samples(&cum, count) {
        // The certified edge curve of the planner: barycenter linear, shortest slerp.
        let (q, t) = super::sampling::edge_pose(body, &path[seg], &path[seg + 1], u);
        out.push(Pose::from_user(body, &q, &t));
    }
    Ok(out)
}

/// What VMDPO II did.
#[derive(Debug, Clone, Default)]
pub struct FullShapeReport {
    /// Blend-radius rounds (with padding rounds).
    pub rounds: usize,
    /// Optimiser iterations over all rounds.
    pub iterations: usize,
    /// Whether the last round met its tolerance.
    pub converged: bool,
    /// The last blend radius.
    pub blend_radius: f64,
    /// Clearance padding the last round used so that the motion between poses is certified.
    pub padding: f64,
    /// Energy of the start motion (caller's time unit).
    pub energy_start: f64,
    /// The full-body certificate of the result.
    pub certificate: Option<super::certify::Certificate>,
    /// Distance work inside the optimiser.
    pub stats: BarrierStats,
    /// Where the time went.
    pub timing: FullShapeTiming,
    /// Seconds in total.
    pub seconds: f64,
}

/// Wall-clock seconds of VMDPO II's parts (over all rounds).
#[derive(Debug, Clone, Copy, Default)]
pub struct FullShapeTiming {
    /// The distance field (grid) build (0 when VMDPO I's field was reused).
    pub field: f64,
    /// Inside the optimiser, everything included.
    pub optimizer: f64,
    /// Of `optimizer`: the tangent bases (contact frames at the nodes).
    pub tangent_bases: f64,
    /// Of `optimizer`: projections of trial steps with their node-move checks.
    pub projection: f64,
    /// Of `optimizer`: the polygon-edge checks of trial steps. The rest of `optimizer` is
    /// linear algebra: the banded system, energies, the step rule.
    pub edges: f64,
    /// The certificates of the results.
    pub certificate: f64,
    /// Exact distance queries in the tangent bases, projections and edges.
    pub queries: [usize; 3],
}

/// VMDPO II (Alg. 8): optimises `start` (a motion through the same keys with the same
/// options, e.g. VMDPO I's) on the barrier manifold with shrinking blend radius, keeping
/// `clearance`; the result is certified between poses ([`super::certify::certify_motion`]),
/// with a pad of `1e-3 r` from the start and, where the interpolant still sags, the clearance
/// padded by twice the deficit and the rounds run again (at most three times). Errors: [`ErrorKind::Infeasible`](crate::ErrorKind::Infeasible) when no certified motion was found (the message
/// gives the best certified bound), [`ErrorKind::Unsupported`](crate::ErrorKind::Unsupported) for the smoothing energy,
/// [`ErrorKind::Cancelled`](crate::ErrorKind::Cancelled).
#[allow(clippy::too_many_arguments)]
pub fn full_shape_motion(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &crate::motion::SolveOptions,
    clearance: f64,
    start: FullShapeStart,
    progress: &mut dyn FnMut(&crate::optimize::IterationInfo) -> bool,
) -> crate::error::Result<(crate::motion::Motion, FullShapeReport)> {
    full_shape_with_field(
        body,
        scene,
        quaternions,
        translations,
        times,
        opts,
        clearance,
        start,
        None,
        progress,
    )
}

/// The margin (clearance + radius) up to which VMDPO II wants its distance field exact
/// (plus four cells): the clearance, the body's bounding radius and twice the first blend
/// radius, so that the field decides the poses of the first round.
pub(crate) fn field_cap_margin(clearance: f64, body_radius: f64) -> f64 {
    clearance + field_radius(body_radius)
}

/// The `radius` argument of VMDPO II's own [`DistanceField::build`]: the body's bounding
/// radius plus twice the first blend radius.
fn field_radius(body_radius: f64) -> f64 {
    body_radius + 2.0 * (RHO_START_BODY * body_radius)
}

/// [`full_shape_motion`] with the distance field `shared` when given (VMDPO I's, built over
/// the same keys with a margin of at least `clearance` + the body's radius and its cap raised
/// to [`field_cap_margin`]); else it builds its own. The field only decides distance
/// comparisons conservatively, so any such field gives a valid motion.
#[allow(clippy::too_many_arguments)]
pub(crate) fn full_shape_with_field(
    body: &Body,
    scene: &Scene,
    quaternions: &[[f64; 4]],
    translations: &[[f64; 3]],
    times: Option<&[f64]>,
    opts: &crate::motion::SolveOptions,
    clearance: f64,
    start: FullShapeStart,
    shared: Option<&DistanceField>,
    progress: &mut dyn FnMut(&crate::optimize::IterationInfo) -> bool,
) -> crate::error::Result<(crate::motion::Motion, FullShapeReport)> {
    use crate::error::{Error, ErrorKind, try_vec};
    use crate::optimize::{IterationInfo, minimize};
    let t_start = Instant::now();
    let mut prep = crate::motion::prepare(body, quaternions, translations, times, opts)?;
    if prep.soft {
        return Err(Error::new(
            ErrorKind::Unsupported,
            "the smoothing energy has soft keys; the obstacle methods interpolate the keys",
        ));
    }
    prep.fix_keys();
    let n = prep.lay.count;
    match start {
        FullShapeStart::Motion(start_motion) => {
            if start_motion.pose_count() == n {
                for (i, p) in start_motion.principal_poses().iter().enumerate() {
                    if !prep.fixed[i] {
                        prep.x[12 * i..12 * i + 12].copy_from_slice(&p.to_vec12());
                    }
                }
            } else {
                // Output poses resampled from a coarser optimised polygon: start from that.
                let spline = start_motion.spline();
                if spline.knot_count() - usize::from(opts.cyclic) != n {
                    return Err(Error::internal(
                        "full shape: the start motion has another node layout",
                    ));
                }
                for i in 0..n {
                    if !prep.fixed[i] {
                        prep.x[12 * i..12 * i + 12].copy_from_slice(spline.knot_value(i));
                    }
                }
            }
        }
        FullShapeStart::Paths(paths) => {
            let nkeys = prep.lay.key_nodes.len();
            let intervals = if opts.cyclic { nkeys } else { nkeys - 1 };
            if paths.len() != intervals {
                return Err(Error::internal(
                    "full shape: one start path per key interval",
                ));
            }
            for (iv, path) in paths.iter().enumerate() {
                let a = prep.lay.key_nodes[iv];
                let b = if iv + 1 < nkeys {
                    prep.lay.key_nodes[iv + 1]
                } else {
                    n
                };
                let poses = resample_path(body, path, b - a + 1)?;
                for (k, node) in (a + 1..b).enumerate() {
                    prep.x[12 * node..12 * node + 12].copy_from_slice(&poses[k + 1].to_vec12());
                }
            }
        }
    }
    let scale = prep.energy_scale;
    let g12 = crate::motion::metric12(&prep.w);
    let mut report = FullShapeReport {
        energy_start: crate::motion::caller_energy(prep.op.objective(&prep.x, &g12, None), scale),
        ..Default::default()
    };
    let radius = body.mass_properties().bounding_radius;
    let rho_start = RHO_START_BODY * radius;
    let rho_end = RHO_END_BODY * radius;
    let centers: Vec<V3> = prep
        .lay
        .key_nodes
        .iter()
        .map(|&k| V3::new(prep.x[12 * k], prep.x[12 * k + 1], prep.x[12 * k + 2]))
        .collect();
    let t_field = Instant::now();
    let own;
    let field = match shared {
        Some(f) if f.margin() >= clearance + radius => f,
        _ => {
            own = DistanceField::build(
                scene,
                clearance,
                field_radius(radius),
                super::vcdpo::DEFAULT_FIELD_RESOLUTION,
                &centers,
            )?;
            &own
        }
    };
    report.timing.field = t_field.elapsed().as_secs_f64();
    report.stats.distance_seconds += report.timing.field;
    let mut x13 = try_vec(n * 13, 0.0, "barrier motion")?;
    for i in 0..n {
        x13[13 * i..13 * i + 12].copy_from_slice(&prep.x[12 * i..12 * i + 12]);
    }
    let mut rho = rho_start;
    // Poses gliding along an obstacle at exactly the clearance cannot be certified between
    // them (the certificate's lower bound is below the end values on every interval), so the
    // rounds keep a small pad from the start; padding only after the last round moves the
    // contact poses off their optimum and costs many more iterations.
    let mut c = clearance + INITIAL_PAD_BODY * radius;
    report.padding = c - clearance;
    let mut pads = 0;
    // The first refuted pass (its nodes and energy) and the padding of its rerun; a rerun
    // that ends far above it is kept while one other padding is tried from the same nodes.
    let mut first: Option<(Vec<f64>, f64, f64)> = None;
    // The kept rerun: its motion, certificate and padding.
    let mut kept: Option<(crate::motion::Motion, super::certify::Certificate, f64)> = None;
    // The step the previous round's first iteration accepted (none in a schedule's first
    // round): the next round starts its search at twice that, not at s = 1.
    let mut first_step: Option<f64> = None;
    let (motion, cert) = loop {
        let last = rho <= rho_end;
        let manifold = BarrierPoses::new(scene, body, Some(field), c, clearance, rho);
        manifold
            .place_all(&mut x13, &prep.fixed)
            .map_err(|(i, f)| {
                Error::new(
                    ErrorKind::Infeasible,
                    format!(
                        "full shape: pose {i} of the start motion cannot be placed outside the \
                     clearance offset (offset distance {})",
                        f.margin
                    ),
                )
            })?;
        if rho == rho_start {
            first_step = None;
        }
        let round_opts = crate::optimize::OptimOptions {
            first_step: first_step.map(|s| FIRST_STEP_GROWTH * s),
            ..round_options(&opts.optim, last)
        };
        let done = report.iterations;
        let mut cb = |info: &IterationInfo| {
            progress(&IterationInfo {
                iteration: done + info.iteration,
                energy: crate::motion::caller_energy(info.energy, scale),
                blend_radius: rho,
                ..*info
            })
        };
        let t_opt = Instant::now();
        let r = minimize(
            &manifold,
            &prep.op,
            &prep.fixed,
            &mut x13,
            &round_opts,
            &mut cb,
        )?;
        report.timing.optimizer += t_opt.elapsed().as_secs_f64();
        let (tb, pr, ed) = manifold.hook_seconds();
        report.timing.tangent_bases += tb;
        report.timing.projection += pr;
        report.timing.edges += ed;
        let (qb, qp, qe) = manifold.hook_queries();
        for (k, q) in [qb, qp, qe].into_iter().enumerate() {
            report.timing.queries[k] += q;
        }
        let st = manifold.stats();
        report.stats.exact_queries += st.exact_queries;
        report.stats.field_decisions += st.field_decisions;
        report.stats.distance_seconds += st.distance_seconds;
        first_step = r.first_step.or(first_step);
        report.iterations += r.iterations;
        report.rounds += 1;
        report.converged = r.converged;
        report.blend_radius = rho;
        if !last {
            rho = super::vcdpo::next_blend_radius(rho, rho_end);
            continue;
        }
        let mut attempt = prep.clone();
        for i in 0..n {
            if !attempt.fixed[i] {
                attempt.x[12 * i..12 * i + 12].copy_from_slice(&x13[13 * i..13 * i + 12]);
            }
        }
        attempt.report.energy_final =
            crate::motion::caller_energy(attempt.op.objective(&attempt.x, &g12, None), scale);
        attempt.report.iterations = report.iterations;
        attempt.report.converged = report.converged;
        let m = attempt.finish(body, opts.cyclic)?;
        let t_cert = Instant::now();
        let cert = super::certify::certify_motion(
            scene,
            &m,
            clearance,
            &super::certify::CertifyBudget {
                step_fraction: CERTIFY_STEP_FRACTION,
                ..Default::default()
            },
        )?;
        let cert_seconds = t_cert.elapsed().as_secs_f64();
        report.timing.certificate += cert_seconds;
        report.stats.distance_seconds += cert_seconds;
        let energy = m.report().energy_final;
        if cert.certified {
            if let (Some((x_first, e_first, c_rerun)), None) = (&first, &kept)
                && energy > RETRY_ENERGY_RATIO * e_first
            {
                kept = Some((m, cert, c - clearance));
                x13.copy_from_slice(x_first);
                c = clearance + (c_rerun - clearance) * RETRY_PAD_FACTOR;
                report.padding = c - clearance;
                rho = rho_start;
                continue;
            }
            match kept.take() {
                Some((km, kc, kp)) if km.report().energy_final <= energy => {
                    report.padding = kp;
                    break (km, kc);
                }
                _ => break (m, cert),
            }
        }
        if let Some((km, kc, kp)) = kept.take() {
            report.padding = kp;
            break (km, kc);
        }
        if pads >= 3 {
            break (m, cert);
        }
        // Pad by twice the sampled shortfall (and a little more where the certificate could
        // not decide); a large shortfall is not a sag between poses but a real failure.
        let deficit = 0.6 * (clearance - cert.min_sampled_distance).max(0.0) + 5e-4 * radius;
        if deficit > 0.1 * radius {
            break (m, cert);
        }
        pads += 1;
        c += 2.0 * deficit + 1e-9 * radius;
        report.padding = c - clearance;
        if first.is_none() {
            first = Some((x13.clone(), energy, c));
        }
        // And run the schedule again from the first blend radius: projecting the contact
        // poses out by the pad kinks the polygon (E2 up 4x on the pillars scene), which the
        // last round's sharp barrier smooths only slowly and not back below the start; the
        // wide barrier of the first rounds does (measured: 0.169 repeating the last round,
        // 0.153 restarting, enclosing ball 0.157).
        rho = rho_start;
    };
    if !cert.certified {
        return Err(Error::new(
            ErrorKind::Infeasible,
            format!(
                "full shape: the optimised motion could not be certified to keep the clearance \
                 {clearance} between its poses (smallest sampled distance {}, {} failed \
                 intervals after {pads} paddings); no motion is returned",
                cert.min_sampled_distance,
                cert.failed.len(),
                clearance = crate::error::num(clearance)
            ),
        ));
    }
    report.certificate = Some(cert);
    report.seconds = t_start.elapsed().as_secs_f64();
    let mut motion = motion;
    motion.set_seconds(report.seconds);
    Ok((motion, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::geom::test_rng;
    use crate::shapes::box_mesh;

    /// A fine box body facing a fine pillar (the parallel faces make many near-minimal
    /// triangle pairs, where a wrong seed would show).
    fn setup() -> (Body, Scene) {
        let (bv, bt) = box_mesh([0.35, 0.15, 0.1], [0.0; 3], 8);
        let body = Body::from_mesh(&bv, &bt).expect("body");
        let (pv, pt) = box_mesh([0.2, 0.2, 1.5], [0.0; 3], 6);
        let mut scene = Scene::new();
        scene.add_obstacle(&pv, &pt).expect("pillar");
        (body, scene)
    }

    fn random_pose(rnd: &mut impl FnMut() -> f64, body: &Body, scene: &Scene) -> Pose {
        loop {
            let axis = nalgebra::Vector3::new(rnd(), rnd(), rnd());
            let q = UnitQuaternion::from_scaled_axis(axis * 0.4);
            let t = nalgebra::Vector3::new(0.55 + 0.05 * rnd(), 0.3 * rnd(), 0.5 * rnd());
            let pose = Pose::from_user(body, &q, &t);
            let (r, tu) = pose.to_user(body);
            let d = scene.body_distance(body, &r, &tu, f64::INFINITY);
            if d.distance > 1e-3 && d.distance < 0.1 {
                return pose;
            }
        }
    }

    #[test]
    fn seeds_bound_the_distance_and_never_change_it() {
        let (body, scene) = setup();
        let m = BarrierPoses::new(&scene, &body, None, 0.0, 0.0, 0.05);
        let mut rnd = test_rng(0x2545_f491_4f6c_dd1d);
        let mut seeded = 0;
        for _ in 0..60 {
            let from = random_pose(&mut rnd, &body, &scene);
            let c = m.contact(&from, 0.2, None);
            // A nearby pose: a small step of translation and rotation.
            let mut to = from;
            to.translation += nalgebra::Vector3::new(rnd(), rnd(), rnd()) * 0.01;
            let turn = UnitQuaternion::from_scaled_axis(
                nalgebra::Vector3::new(rnd(), rnd(), rnd()) * 0.02,
            );
            to.rotation = turn.to_rotation_matrix().into_inner() * to.rotation;
            let exact = m.distance(&to, 1.0, None);
            let seed = m
                .seed(&c, &from, &to)
                .expect("an apart contact gives a seed");
            assert!(
                seed >= exact.0,
                "seed {seed} below the distance {}",
                exact.0
            );
            // With the seed, too small a seed and none: the same distance.
            for s in [Some(seed), Some(0.5 * exact.0), None] {
                let d = m.distance(&to, 1.0, s);
                assert_eq!(d.0, exact.0, "seed {s:?}");
                assert!(d.1.is_some(), "a measured pair below the threshold");
            }
            seeded += 1;
        }
        assert_eq!(seeded, 60);
    }
}
