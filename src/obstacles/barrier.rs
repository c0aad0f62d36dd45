//! The barrier surface of point paths among obstacles (thesis sect. 6.1, Alg. 6 steps 3–6).
//!
//! A point `x ∈ R³` keeps distance `c` (the clearance) from the obstacles when its offset
//! distance `s(x) = d(x) − c` is `≥ 0`, with `d` the exact signed point–scene distance
//! ([`Scene::point_distance`]). The barrier surface `M_ρ ⊂ R⁴` over the free space is
//!
//! - the plane `z = 0` where `s ≥ ρ`,
//! - the graph `z = f_ρ(s)` of the blend profile where `0 ≤ s ≤ ρ`,
//! - the cylinder `s = 0, z ≥ ρ` over the offset surface.
//!
//! The profile is the quarter circle of radius `ρ` about `(s, z) = (ρ, ρ)`:
//! `f_ρ(s) = ρ − √(ρ² − (ρ − s)²)`, so `f(0) = ρ` with infinite slope, `f(ρ) = f′(ρ) = 0`
//! (the conditions of sect. 6.1 and Fig. 6.9). In the half-plane `(s, z)` the surface's
//! cross-section is the curve `Γ_ρ`: the ray `z = 0, s ≥ ρ`, the arc, the ray `s = 0, z ≥ ρ`.
//!
//! **Tangent space** at `(x, z)`: with `n = ∇d(x)` (unit) and `t₁, t₂ ⊥ n`, the vectors
//! `(t₁, 0)`, `(t₂, 0)` (gliding along the level set of `d`) and `(τ₁ n, τ₂)` for the unit
//! tangent `(τ₁, τ₂)` of `Γ_ρ` at `(s, z)` — the representation of eq. 6.8, valid on the
//! cylinder too (`τ = (0, 1)`). Where `s ≥ ρ` the basis is `e₁, e₂, e₃` with `z`-part 0.
//!
//! **Projection** of `(y, z)`: the closest point `(s*, z*)` of `Γ_ρ` to `(s(y), z)` in the
//! half-plane, then `y` moved along `n` until its offset distance is `s*` (Newton steps on the
//! exact distance, since level sets of `d` are only locally parallel). The result always has
//! `s ≥ 0` (it aims a rounding slack above the target, see [`BarrierPoints::project`]);
//! a point that cannot be placed is refused and the optimiser shortens its step.
//!
//! As `ρ → 0` the surface tends to the free space with the obstacles' offset as a wall, and
//! `z ≤ ρ` wherever the energy pushes a path against it (the energy lowers `z` on the cylinder,
//! and on the arc `z ≤ ρ`): the 3-D part of the minimiser on `M_ρ` tends to the constrained
//! minimiser (sect. 6.1).

use std::cell::Cell;

use super::field::DistanceField;
use super::geom::V3;
use super::scene::Scene;
use crate::optimize::Manifold;
use crate::optimize::manifold::ProjectionFailure;

/// The blend profile `f_ρ(s)` for `0 ≤ s ≤ ρ` (clamped outside).
pub fn profile(rho: f64, s: f64) -> f64 {
    if s <= 0.0 {
        rho
    } else if s >= rho {
        0.0
    } else {
        let u = rho - s;
        rho - (rho * rho - u * u).max(0.0).sqrt()
    }
}

/// The closest point of `Γ_ρ` to `(s, z)` in the `(s, z)` half-plane.
pub fn closest_on_profile(rho: f64, s: f64, z: f64) -> (f64, f64) {
    let d2 = |a: (f64, f64)| (a.0 - s).powi(2) + (a.1 - z).powi(2);
    let ray_plane = (s.max(rho), 0.0);
    let ray_wall = (0.0, z.max(rho));
    let mut best = if d2(ray_plane) <= d2(ray_wall) {
        ray_plane
    } else {
        ray_wall
    };
    // The arc: points C + ρ(cos θ, sin θ), θ ∈ [π, 3π/2], C = (ρ, ρ).
    let (dx, dy) = (s - rho, z - rho);
    let len = (dx * dx + dy * dy).sqrt();
    if dx < 0.0 && dy < 0.0 && len > 0.0 {
        let arc = (rho + rho * dx / len, rho + rho * dy / len);
        if d2(arc) < d2(best) {
            best = arc;
        }
    }
    best
}

/// Unit tangent `(τ₁, τ₂)` of `Γ_ρ` at its point `(s, z)`.
pub(crate) fn profile_tangent(rho: f64, s: f64, z: f64) -> (f64, f64) {
    if s >= rho || z <= 0.0 {
        (1.0, 0.0)
    } else if s <= 0.0 || z >= rho {
        (0.0, 1.0)
    } else {
        // Perpendicular to P − C, oriented towards increasing s.
        let (dx, dy) = (s - rho, z - rho);
        let len = (dx * dx + dy * dy).sqrt();
        let (t1, t2) = (-dy / len, dx / len);
        if t1 < 0.0 { (-t1, -t2) } else { (t1, t2) }
    }
}

/// Two unit vectors completing the unit `n` to an orthonormal frame.
pub(crate) fn complete_frame(n: &V3) -> (V3, V3) {
    let a = if n.x.abs() < 0.6 {
        V3::x()
    } else if n.y.abs() < 0.6 {
        V3::y()
    } else {
        V3::z()
    };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// Counters of the distance work done through a barrier manifold ([`BarrierPoints`], and
/// [`super::full_shape::BarrierPoses`], whose `exact_queries` are body distances).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BarrierStats {
    /// Exact point–scene distance queries.
    pub exact_queries: usize,
    /// Points decided by the distance field alone (far from every obstacle).
    pub field_decisions: usize,
    /// Seconds spent in distance work: exact queries ([`BarrierPoints`] does not time its
    /// field lookups, which cost less than reading the clock; the full shape times both).
    pub distance_seconds: f64,
}

/// The barrier surface `M_ρ ⊂ R⁴` for points keeping `clearance` from the scene (see the
/// [module docs](self)). Ambient coordinates `(x, y, z, h)`, Euclidean metric.
pub struct BarrierPoints<'a> {
    scene: &'a Scene,
    field: Option<&'a DistanceField>,
    clearance: f64,
    rho: f64,
    /// Absolute rounding slack of the offset distance (relative to the scene scale).
    slack: f64,
    /// How far below the clearance a node's straight move may pass (see `admissible_move`).
    tunnel: f64,
    stats: Cell<BarrierStats>,
}

/// Offset distance of a point, with the unit gradient when it is below the cut-off.
#[derive(Debug, Clone, Copy)]
struct Offset {
    s: f64,
    n: Option<V3>,
}

const METRIC4: [f64; 4] = [1.0; 4];

impl<'a> BarrierPoints<'a> {
    /// The barrier surface with blend radius `rho > 0` against the `clearance`-offset of the
    /// scene; `field` (optional) decides far points without exact queries; `scale` is the
    /// problem's length scale (for the rounding slack).
    pub fn new(
        scene: &'a Scene,
        field: Option<&'a DistanceField>,
        clearance: f64,
        rho: f64,
        scale: f64,
    ) -> Self {
        BarrierPoints {
            scene,
            field,
            clearance,
            rho,
            slack: 1e-12 * scale.max(clearance).max(1e-300),
            tunnel: (0.5 * clearance).max(1e-3 * scale).max(1e-300),
            stats: Cell::new(BarrierStats::default()),
        }
    }

    /// The blend radius.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The distance work done so far.
    pub fn stats(&self) -> BarrierStats {
        self.stats.get()
    }

    fn offset(&self, p: &V3, cutoff: f64) -> Offset {
        let mut st = self.stats.get();
        let limit = self.clearance + cutoff;
        if let Some(f) = self.field
            && f.value(p) - f.error_bound() >= limit
        {
            // Not timed: reading the clock twice costs more than the lookup (the clock took
            // 17% of VMDPO I's barrier rounds on the full-shape benchmark).
            st.field_decisions += 1;
            self.stats.set(st);
            return Offset { s: cutoff, n: None };
        }
        let start = std::time::Instant::now();
        st.exact_queries += 1;
        let d = self.scene.point_distance(p, limit);
        st.distance_seconds += start.elapsed().as_secs_f64();
        self.stats.set(st);
        if !d.exact {
            return Offset {
                s: cutoff.max(d.distance - self.clearance),
                n: None,
            };
        }
        let n = d.gradient.try_normalize(0.0);
        Offset {
            s: d.distance - self.clearance,
            n,
        }
    }

    /// Lifts a 3-D point onto the surface: `(p, f_ρ(s(p)))` (`s` clamped at 0).
    pub fn lift(&self, p: &V3) -> f64 {
        let o = self.offset(p, self.rho);
        profile(self.rho, o.s)
    }

    /// Offset distance `s = d − clearance` of a point (exact where below `rho`).
    pub fn offset_distance(&self, p: &V3) -> f64 {
        self.offset(p, self.rho).s
    }
}

impl Manifold for BarrierPoints<'_> {
    fn ambient_dim(&self) -> usize {
        4
    }
    fn tangent_dim(&self) -> usize {
        3
    }
    fn metric(&self) -> &[f64] {
        &METRIC4
    }
    fn tangent_basis(&self, x: &[f64], basis: &mut [f64]) {
        basis[..12].fill(0.0);
        let p = V3::new(x[0], x[1], x[2]);
        let o = self.offset(&p, self.rho);
        match o.n {
            Some(n) => {
                let (t1, t2) = complete_frame(&n);
                let (tau1, tau2) = profile_tangent(self.rho, o.s.max(0.0), x[3]);
                for k in 0..3 {
                    basis[k] = t1[k];
                    basis[4 + k] = t2[k];
                    basis[8 + k] = tau1 * n[k];
                }
                basis[11] = tau2;
            }
            _ => {
                basis[0] = 1.0;
                basis[5] = 1.0;
                basis[10] = 1.0;
            }
        }
    }
    fn project(&self, y: &[f64], out: &mut [f64]) -> Result<(), ProjectionFailure> {
        let mut p = V3::new(y[0], y[1], y[2]);
        let z = y[3];
        let reach = self.rho + z.abs();
        let o = self.offset(&p, reach);
        let Some(mut n) = o.n else {
            if o.s < reach {
                // Exactly on a surface point without a usable normal.
                return Err(ProjectionFailure { margin: o.s });
            }
            // Farther than ρ + |z| from the offset: the plane is closest.
            out[..3].copy_from_slice(&y[..3]);
            out[3] = 0.0;
            return Ok(());
        };
        let (target, z_new) = closest_on_profile(self.rho, o.s, z);
        let mut s = o.s;
        // Newton steps along the gradient until the offset distance is the target.
        // Aim a rounding slack above the target, so that the result keeps s ≥ 0 exactly.
        let aim = target + self.slack;
        for _ in 0..8 {
            if (s - aim).abs() <= self.slack {
                break;
            }
            p += n * (aim - s);
            let q = self.offset(&p, target + self.rho);
            s = q.s;
            match q.n {
                Some(m) => n = m,
                None => break,
            }
        }
        if !(s >= 0.0) || !p.iter().all(|v| v.is_finite()) {
            return Err(ProjectionFailure { margin: s });
        }
        // On the graph part keep the point exactly on it; on the cylinder keep the height.
        let z_out = if target > 0.0 {
            profile(self.rho, s)
        } else {
            z_new.max(profile(self.rho, s))
        };
        out[..3].copy_from_slice(p.as_slice());
        out[3] = z_out;
        Ok(())
    }
    /// The straight segment between the two points must not pass through an obstacle (see
    /// [`BarrierPoints::segment_clear`]).
    fn admissible_move(&self, from: &[f64], to: &[f64]) -> bool {
        self.segment_clear(from, to)
    }
    /// Every edge of the polygon must be clear too: nodes on both sides of a thin obstacle
    /// would otherwise join through it.
    fn admissible_polygon(&self, x: &[f64], cyclic: bool) -> bool {
        let n = x.len() / 4;
        let edges = if cyclic { n } else { n.saturating_sub(1) };
        (0..edges).all(|i| {
            let j = (i + 1) % n;
            self.segment_clear(&x[4 * i..4 * i + 4], &x[4 * j..4 * j + 4])
        })
    }
}

impl BarrierPoints<'_> {
    /// Whether the straight segment between two points stays out of the obstacles: checked
    /// by conservative advancement on the exact distance (1-Lipschitz), which must stay
    /// `≥ clearance − η` along it with `η = max(clearance/2, 1e-3·scale)` — so a node sliding
    /// along the clearance offset passes, and one jumping across an obstacle thicker than
    /// `2η` does not.
    pub fn segment_clear(&self, from: &[f64], to: &[f64]) -> bool {
        let a = V3::new(from[0], from[1], from[2]);
        let b = V3::new(to[0], to[1], to[2]);
        let len = (b - a).norm();
        if len == 0.0 {
            return true;
        }
        let floor = self.clearance - self.tunnel;
        let dir = (b - a) / len;
        let mut u = 0.0;
        // The clock starts at the first exact query (field lookups are not timed, see
        // `offset`).
        let mut start = None;
        let mut st = self.stats.get();
        let mut ok = true;
        for _ in 0..10_000 {
            let p = a + dir * u;
            let reach = floor + (len - u);
            // Far points are decided by the field without a query.
            if let Some(f) = self.field
                && f.value(&p) - f.error_bound() >= reach
            {
                st.field_decisions += 1;
                break;
            }
            start.get_or_insert_with(std::time::Instant::now);
            st.exact_queries += 1;
            let d = self.scene.point_distance(&p, reach).distance;
            if d >= reach {
                break;
            }
            let step = d - floor;
            if !(step > 1e-3 * self.tunnel) {
                ok = false;
                break;
            }
            u += step;
            if u >= len {
                break;
            }
        }
        if let Some(start) = start {
            st.distance_seconds += start.elapsed().as_secs_f64();
        }
        self.stats.set(st);
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_meets_the_conditions_of_sect_6_1() {
        let rho = 0.3;
        assert_eq!(profile(rho, 0.0), rho);
        assert_eq!(profile(rho, rho), 0.0);
        // f'(ρ) = 0 and f'(0) = −∞, by difference quotients.
        let h = 1e-7;
        assert!(((profile(rho, rho) - profile(rho, rho - h)) / h).abs() < 1e-3);
        assert!((profile(rho, h) - profile(rho, 0.0)) / h < -100.0);
        // Decreasing in between.
        let mut last = rho;
        for k in 1..=100 {
            let v = profile(rho, rho * k as f64 / 100.0);
            assert!(v <= last);
            last = v;
        }
    }

    #[test]
    fn closest_point_on_profile_is_nearest_of_dense_samples() {
        let rho = 0.5;
        let mut samples = Vec::new();
        for k in 0..=2000 {
            let s = rho * k as f64 / 2000.0;
            samples.push((s, profile(rho, s)));
            samples.push((rho + 3.0 * k as f64 / 2000.0, 0.0));
            samples.push((0.0, rho + 3.0 * k as f64 / 2000.0));
        }
        for &(s, z) in &[
            (0.1, 0.1),
            (-0.2, 0.0),
            (-0.1, 0.9),
            (0.8, 0.2),
            (0.3, -0.1),
            (2.0, 1.5),
            (0.25, 0.25),
        ] {
            let c = closest_on_profile(rho, s, z);
            let dc = ((c.0 - s).powi(2) + (c.1 - z).powi(2)).sqrt();
            let best = samples
                .iter()
                .map(|a| ((a.0 - s).powi(2) + (a.1 - z).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            assert!(dc <= best + 1e-9, "({s}, {z}): {dc} vs {best}");
            assert!(dc >= best - 2e-3, "({s}, {z}): {dc} vs {best}");
        }
    }
}
