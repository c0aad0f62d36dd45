//! Nielson's ν-splines (thesis Fig. 3.11): the C¹ piecewise cubic interpolant minimising
//! `∫‖ẍ‖² + Σ_i ν_i ‖ẋ(u_i)‖²`. Its second derivative jumps by `ν_i ẋ(u_i)` at knot `i`, so it is
//! curvature continuous (G²) but only C¹ in the parameter. ν = 0 everywhere gives the natural
//! (or periodic) cubic spline; ν → ∞ drives the knot tangents to zero and the curve onto the
//! polygon of the values.
//!
//! In cubic Hermite form with knot tangents `m_i`, `∫ẍ² = Σ_i (4/h_i)(a_i² + a_i b_i + b_i²)`
//! with `a_i = m_i − δ_i`, `b_i = m_{i+1} − δ_i` and chord slopes `δ_i`, and the minimiser solves
//! the symmetric tridiagonal system
//! `(2/h_{i−1}) m_{i−1} + (4/h_{i−1} + 4/h_i + ν_i) m_i + (2/h_i) m_{i+1} = 6 (δ_{i−1}/h_{i−1} + δ_i/h_i)`
//! (open ends: the terms of the missing interval are absent).

use super::cubic::{solve_cyclic_tridiagonal, solve_tridiagonal};
use super::{Curve, check_input, interval, wrap};
use crate::error::{Error, Result, try_vec};

/// A ν-spline through values `y_i ∈ R^dim` at strictly increasing knots.
#[derive(Debug, Clone)]
pub struct NuSpline {
    dim: usize,
    knots: Vec<f64>,
    /// Values at the knots (periodic: the first repeated at the end).
    values: Vec<f64>,
    /// Tangents `ẋ(u_i)`, same layout.
    tangents: Vec<f64>,
    periodic: bool,
}

impl NuSpline {
    /// The ν-spline with `nu[i] ≥ 0` at knot `i` (one per value) through `values` (`dim` per
    /// knot) at `knots` (periodic: one more knot, the end of the period). A ν above
    /// [`SATURATED_TENSION`](super::SATURATED_TENSION) (also +∞) is taken as that value: a zero
    /// tangent at the knot to rounding.
    pub fn new(
        nu: &[f64],
        knots: &[f64],
        values: &[f64],
        dim: usize,
        periodic: bool,
    ) -> Result<NuSpline> {
        let m = check_input("ν-spline", knots, values, dim, periodic)?;
        if nu.len() != m || !nu.iter().all(|&v| v >= 0.0) {
            return Err(Error::internal(format!(
                "ν-spline: {} ν values for {m} knots, or a negative or NaN one",
                nu.len()
            )));
        }
        let nu: Vec<f64> = nu
            .iter()
            .map(|&v| v.min(super::SATURATED_TENSION))
            .collect();
        let n = knots.len();
        let mut vals = try_vec(n * dim, 0.0, "spline values")?;
        vals[..m * dim].copy_from_slice(values);
        if periodic {
            vals.copy_within(0..dim, m * dim);
        }
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let slope = |i: usize, c: usize| (vals[(i + 1) * dim + c] - vals[i * dim + c]) / h[i];
        let mut tangents = try_vec(n * dim, 0.0, "spline tangents")?;
        let mut rhs = try_vec(m * dim, 0.0, "spline system")?;
        if periodic {
            let diag: Vec<f64> = (0..m)
                .map(|i| 4.0 / h[(i + m - 1) % m] + 4.0 / h[i] + nu[i])
                .collect();
            let off: Vec<f64> = (0..m).map(|i| 2.0 / h[i]).collect();
            for i in 0..m {
                let im = (i + m - 1) % m;
                for c in 0..dim {
                    rhs[i * dim + c] = 6.0 * (slope(im, c) / h[im] + slope(i, c) / h[i]);
                }
            }
            let sol = solve_cyclic_tridiagonal(&diag, &off, &rhs, dim)?;
            tangents[..m * dim].copy_from_slice(&sol);
            tangents.copy_within(0..dim, m * dim);
        } else {
            let mut diag = vec![0.0; m];
            for i in 0..m {
                diag[i] = nu[i];
                if i > 0 {
                    diag[i] += 4.0 / h[i - 1];
                }
                if i + 1 < m {
                    diag[i] += 4.0 / h[i];
                }
                for c in 0..dim {
                    let mut r = 0.0;
                    if i > 0 {
                        r += slope(i - 1, c) / h[i - 1];
                    }
                    if i + 1 < m {
                        r += slope(i, c) / h[i];
                    }
                    rhs[i * dim + c] = 6.0 * r;
                }
            }
            let off: Vec<f64> = (0..m - 1).map(|i| 2.0 / h[i]).collect();
            let sol = solve_tridiagonal(&diag, &off, &rhs, dim);
            tangents.copy_from_slice(&sol);
        }
        Ok(NuSpline {
            dim,
            knots: knots.to_vec(),
            values: vals,
            tangents,
            periodic,
        })
    }
}

impl Curve for NuSpline {
    fn dim(&self) -> usize {
        self.dim
    }

    fn eval(&self, u: f64, out: &mut [f64]) {
        let (u0, u1) = (self.knots[0], self.knots[self.knots.len() - 1]);
        let u = if self.periodic { wrap(u, u0, u1) } else { u };
        let i = interval(&self.knots, u);
        let d = self.dim;
        let h = self.knots[i + 1] - self.knots[i];
        let t = (u - self.knots[i]) / h;
        let t2 = t * t;
        let t3 = t2 * t;
        // Cubic Hermite basis.
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = (t3 - 2.0 * t2 + t) * h;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = (t3 - t2) * h;
        for k in 0..d {
            out[k] = h00 * self.values[i * d + k]
                + h10 * self.tangents[i * d + k]
                + h01 * self.values[(i + 1) * d + k]
                + h11 * self.tangents[(i + 1) * d + k];
        }
    }
}
