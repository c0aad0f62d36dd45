//! Interpolating variational subdivision (Kobbelt 1996; thesis Fig. 3.4 and Remark 4.8).
//!
//! One round inserts a new point between every two consecutive points, at the midpoint of
//! their parameters, and places the new points so that the refined polygon minimises the
//! discrete E2 of [`crate::optimize::EnergyOperator`] (second divided differences with the
//! correct non-uniform weights) with the old points held fixed: one banded solve per round.
//! On uniform parameters this is Kobbelt's functional `Σ‖Δ²p‖²`. Old points never move, so the
//! scheme interpolates its control values.
//!
//! After `r` rounds every control interval holds `2^r` polygon steps. The curve is that
//! polygon, linear in the parameter between consecutive points.

use super::{Curve, check_input, interval, wrap};
use crate::error::{Error, ErrorKind, Result, try_vec};
use crate::optimize::{EnergyKind, EnergyOperator, unconstrained_minimizer};

/// Largest number of polygon points a subdivision curve builds.
pub const MAX_SUBDIVISION_POINTS: usize = 1 << 24;

/// The polygon of a variational subdivision after a number of rounds.
#[derive(Debug, Clone)]
pub struct SubdivisionCurve {
    dim: usize,
    /// Parameters of the points (periodic: one more, the period's end).
    times: Vec<f64>,
    /// Points, `dim` each (periodic: the first repeated at the end).
    points: Vec<f64>,
    periodic: bool,
}

impl SubdivisionCurve {
    /// Subdivides the polygon `values` (`dim` per point) at parameters `params` (periodic: one
    /// more, the end of the period) `rounds` times.
    pub fn new(
        rounds: u32,
        params: &[f64],
        values: &[f64],
        dim: usize,
        periodic: bool,
    ) -> Result<SubdivisionCurve> {
        let m = check_input("subdivision", params, values, dim, periodic)?;
        let intervals = if periodic { m } else { m - 1 };
        let steps = 1usize
            .checked_shl(rounds)
            .and_then(|s| s.checked_mul(intervals))
            .filter(|&s| s < MAX_SUBDIVISION_POINTS)
            .ok_or_else(|| {
                Error::new(
                    ErrorKind::Limit,
                    format!(
                        "{rounds} subdivision rounds on {intervals} intervals exceed \
                         {MAX_SUBDIVISION_POINTS} points"
                    ),
                )
            })?;
        let mut times = params.to_vec();
        let mut points = values.to_vec();
        for _ in 0..rounds {
            let k = times.len() - 1; // intervals of the current polygon
            let count = if periodic { 2 * k } else { 2 * k + 1 };
            let mut t2 = try_vec(2 * k + 1, 0.0, "subdivision parameters")?;
            let mut p2 = try_vec(count * dim, 0.0, "subdivision points")?;
            let mut fixed = vec![false; count];
            let cur = points.len() / dim;
            for i in 0..=k {
                t2[2 * i] = times[i];
                if i < k {
                    t2[2 * i + 1] = 0.5 * (times[i] + times[i + 1]);
                }
            }
            for i in 0..cur {
                p2[2 * i * dim..(2 * i + 1) * dim].copy_from_slice(&points[i * dim..(i + 1) * dim]);
                fixed[2 * i] = true;
            }
            let op = EnergyOperator::new(&t2, periodic, EnergyKind::E2)?;
            unconstrained_minimizer(&op, &fixed, &mut p2, dim)?;
            times = t2;
            points = p2;
        }
        debug_assert_eq!(times.len(), steps + 1);
        if periodic {
            points.extend_from_within(0..dim);
        }
        Ok(SubdivisionCurve {
            dim,
            times,
            points,
            periodic,
        })
    }

    /// Parameters of the polygon's points (periodic: with the period's end).
    pub fn parameters(&self) -> &[f64] {
        &self.times
    }

    /// The polygon's points, `dim` each (periodic: the first repeated at the end).
    pub fn points(&self) -> &[f64] {
        &self.points
    }
}

impl Curve for SubdivisionCurve {
    fn dim(&self) -> usize {
        self.dim
    }

    fn eval(&self, u: f64, out: &mut [f64]) {
        let (u0, u1) = (self.times[0], self.times[self.times.len() - 1]);
        let u = if self.periodic { wrap(u, u0, u1) } else { u };
        let i = interval(&self.times, u);
        let d = self.dim;
        let a = ((u - self.times[i]) / (self.times[i + 1] - self.times[i])).clamp(0.0, 1.0);
        for k in 0..d {
            let p = self.points[i * d + k];
            let q = self.points[(i + 1) * d + k];
            out[k] = if a == 0.0 { p } else { p + a * (q - p) };
        }
    }
}
