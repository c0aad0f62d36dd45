//! Schweikert's interpolating splines in tension \[Sch66\] with non-uniform knots, natural
//! (open) or periodic (cyclic), for vector-valued data.
//!
//! On every knot interval the curve solves `x'''' = σ² x''`, so with `z_i = x''(u_i)`,
//! `h = u_{i+1} − u_i`, `a = (u − u_i)/h` and `s = σh`:
//!
//! `x(u) = (1−a) y_i + a y_{i+1} + h² (z_i G(1−a, s) + z_{i+1} G(a, s))`,
//! `G(a, s) = (sinh(a s)/sinh(s) − a) / s²` (→ `(a³ − a)/6` as `s → 0`: the cubic spline).
//!
//! C¹ continuity at the knots gives the symmetric tridiagonal system
//! `h_{i−1} f1(s_{i−1}) z_{i−1} + (h_{i−1} f2(s_{i−1}) + h_i f2(s_i)) z_i + h_i f1(s_i) z_{i+1}
//! = δ_i − δ_{i−1}` with chord slopes `δ_i`, `f1(s) = (sinh s − s)/(s² sinh s)` (→ 1/6) and
//! `f2(s) = (s cosh s − sinh s)/(s² sinh s)` (→ 1/3). Every function is evaluated without
//! cancellation (series below s = 1, exponential forms above) and without overflow.

use super::cubic::{solve_cyclic_tridiagonal, solve_tridiagonal};
use super::{Curve, check_input, interval, wrap};
use crate::error::{Result, try_vec};

/// Below this `s = σh` the series forms are used.
const SERIES_LIMIT: f64 = 1.0;
/// Terms of the series (s < 1: the last term is below 1e-40 relative).
const SERIES_TERMS: usize = 14;

/// `s / sinh(s)`, stable for all `s ≥ 0`.
fn s_over_sinh(s: f64) -> f64 {
    if s == 0.0 {
        1.0
    } else if s < 20.0 {
        s / s.sinh()
    } else {
        // 2 s e^{−s} / (1 − e^{−2s})
        2.0 * s * (-s).exp() / (-(-2.0 * s).exp_m1())
    }
}

/// `Σ_{k≥1} c_k s^{2k−2} / (2k+1)!` for the coefficient sequence `c`.
fn series(s: f64, c: impl Fn(usize) -> f64) -> f64 {
    let s2 = s * s;
    let mut term = 1.0 / 6.0; // s^0 / 3!
    let mut sum = 0.0;
    for k in 1..=SERIES_TERMS {
        sum += c(k) * term;
        term *= s2 / ((2 * k + 2) as f64 * (2 * k + 3) as f64);
    }
    sum
}

/// `f1(s) = (sinh s − s) / (s² sinh s)`.
pub(crate) fn f1(s: f64) -> f64 {
    if s < SERIES_LIMIT {
        s_over_sinh(s) * series(s, |_| 1.0)
    } else {
        (1.0 - s_over_sinh(s)) / (s * s)
    }
}

/// `f2(s) = (s cosh s − sinh s) / (s² sinh s) = coth(s)/s − 1/s²`.
pub(crate) fn f2(s: f64) -> f64 {
    if s < SERIES_LIMIT {
        s_over_sinh(s) * series(s, |k| 2.0 * k as f64)
    } else {
        (1.0 / s.tanh()) / s - 1.0 / (s * s)
    }
}

/// `G(a, s) = (sinh(a s)/sinh(s) − a) / s²` for `a ∈ [0, 1]`.
pub(crate) fn g(a: f64, s: f64) -> f64 {
    if s < SERIES_LIMIT {
        // (sinh(as) − a sinh s) / (s² sinh s) = (s/sinh s) Σ_k (a^{2k+1} − a) s^{2k−2}/(2k+1)!
        let a2 = a * a;
        let mut pow = a * a2; // a^{2k+1} for k = 1
        let mut coeffs = [0.0; SERIES_TERMS + 1];
        for c in coeffs.iter_mut().skip(1) {
            *c = pow - a;
            pow *= a2;
        }
        s_over_sinh(s) * series(s, |k| coeffs[k])
    } else {
        // sinh(as)/sinh(s) = e^{(a−1)s} (1 − e^{−2as}) / (1 − e^{−2s})
        let ratio = ((a - 1.0) * s).exp() * (-(-2.0 * a * s).exp_m1()) / (-(-2.0 * s).exp_m1());
        (ratio - a) / (s * s)
    }
}

/// A spline in tension through values `y_i ∈ R^dim` at strictly increasing knots.
#[derive(Debug, Clone)]
pub struct TensionSpline {
    dim: usize,
    sigma: f64,
    knots: Vec<f64>,
    /// Values at the knots (periodic: the first repeated at the end).
    values: Vec<f64>,
    /// Second derivatives at the knots, same layout.
    second: Vec<f64>,
    periodic: bool,
}

impl TensionSpline {
    /// The spline with tension `sigma` ≥ 0 (1/parameter units) through `values` (`dim` per
    /// knot) at `knots` (periodic: one more knot, where the curve is back at the first value).
    /// A `sigma` above [`SATURATED_TENSION`](super::SATURATED_TENSION) (also +∞) is taken as
    /// that value: the polygon of the values to rounding.
    pub fn new(
        sigma: f64,
        knots: &[f64],
        values: &[f64],
        dim: usize,
        periodic: bool,
    ) -> Result<TensionSpline> {
        let m = check_input("spline in tension", knots, values, dim, periodic)?;
        let sigma = if sigma > super::SATURATED_TENSION {
            super::SATURATED_TENSION
        } else {
            sigma
        };
        let n = knots.len();
        let mut vals = try_vec(n * dim, 0.0, "spline values")?;
        vals[..m * dim].copy_from_slice(values);
        if periodic {
            vals.copy_within(0..dim, m * dim);
        }
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let e: Vec<f64> = h.iter().map(|&hi| hi * f1(sigma * hi)).collect();
        let dd: Vec<f64> = h.iter().map(|&hi| hi * f2(sigma * hi)).collect();
        let slope = |i: usize, c: usize| (vals[(i + 1) * dim + c] - vals[i * dim + c]) / h[i];
        let mut second = try_vec(n * dim, 0.0, "spline coefficients")?;
        if periodic {
            let diag: Vec<f64> = (0..m).map(|i| dd[(i + m - 1) % m] + dd[i]).collect();
            let off: Vec<f64> = e.clone(); // e[i] couples i and i+1 (mod m)
            let mut rhs = try_vec(m * dim, 0.0, "spline system")?;
            for i in 0..m {
                let im = (i + m - 1) % m;
                for c in 0..dim {
                    rhs[i * dim + c] = slope(i, c) - slope(im, c);
                }
            }
            let sol = solve_cyclic_tridiagonal(&diag, &off, &rhs, dim)?;
            second[..m * dim].copy_from_slice(&sol);
            second.copy_within(0..dim, m * dim);
        } else if n > 2 {
            let diag: Vec<f64> = (1..n - 1).map(|i| dd[i - 1] + dd[i]).collect();
            let off: Vec<f64> = (1..n - 1).map(|i| e[i]).collect();
            let mut rhs = try_vec((n - 2) * dim, 0.0, "spline system")?;
            for i in 1..n - 1 {
                for c in 0..dim {
                    rhs[(i - 1) * dim + c] = slope(i, c) - slope(i - 1, c);
                }
            }
            let sol = solve_tridiagonal(&diag, &off, &rhs, dim);
            second[dim..(n - 1) * dim].copy_from_slice(&sol);
        }
        Ok(TensionSpline {
            dim,
            sigma,
            knots: knots.to_vec(),
            values: vals,
            second,
            periodic,
        })
    }
}

impl Curve for TensionSpline {
    fn dim(&self) -> usize {
        self.dim
    }

    fn eval(&self, u: f64, out: &mut [f64]) {
        let (u0, u1) = (self.knots[0], self.knots[self.knots.len() - 1]);
        let u = if self.periodic { wrap(u, u0, u1) } else { u };
        let i = interval(&self.knots, u);
        let d = self.dim;
        let h = self.knots[i + 1] - self.knots[i];
        let a = ((u - self.knots[i]) / h).clamp(0.0, 1.0);
        let s = self.sigma * h;
        let ga = h * h * g(1.0 - a, s);
        let gb = h * h * g(a, s);
        for k in 0..d {
            out[k] = (1.0 - a) * self.values[i * d + k]
                + a * self.values[(i + 1) * d + k]
                + ga * self.second[i * d + k]
                + gb * self.second[(i + 1) * d + k];
        }
    }
}
