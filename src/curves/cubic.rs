//! C² interpolating cubic splines with non-uniform knots, natural (open) or periodic (cyclic),
//! for vector-valued data of any dimension.

use super::Curve;
use crate::error::{Error, Result, try_vec};

/// A C² cubic spline through values `y_i ∈ R^dim` at strictly increasing knots `u_i`.
///
/// Open splines are natural (zero second derivative at both ends). Periodic splines take the
/// period's end `u_N` as one extra knot at which the curve returns to `y_0`.
///
/// Internally the spline is built and evaluated in the parameter `s = u · scale` for a power
/// of two `scale` (exact), 1 unless the knots span less than 2⁻⁶⁴ or more than 2⁶⁴: so that
/// the squared knot spacings and the second derivatives neither overflow nor underflow for
/// any time unit (a span of 1e-200 or 1e200 evaluates like one of 1).
#[derive(Debug, Clone)]
pub struct CubicSpline {
    dim: usize,
    knots: Vec<f64>,
    /// `knots · scale`.
    sknots: Vec<f64>,
    scale: f64,
    /// Values at the knots, `dim` per knot; for periodic splines the first value is repeated
    /// at the end.
    values: Vec<f64>,
    /// Second derivatives at the knots, same layout as `values`.
    second: Vec<f64>,
    periodic: bool,
}

impl CubicSpline {
    /// Natural spline through `values` (`dim` numbers per knot) at `knots`.
    pub fn natural(knots: &[f64], values: &[f64], dim: usize) -> Result<CubicSpline> {
        Self::build(knots, values, dim, false)
    }

    /// Periodic spline: `knots` has one entry more than there are values; the curve is back at
    /// `values[0..dim]` at the last knot.
    pub fn periodic(knots: &[f64], values: &[f64], dim: usize) -> Result<CubicSpline> {
        Self::build(knots, values, dim, true)
    }

    fn build(knots: &[f64], values: &[f64], dim: usize, periodic: bool) -> Result<CubicSpline> {
        let m = values.len() / dim;
        let expected = if periodic { m + 1 } else { m };
        if dim == 0 || !values.len().is_multiple_of(dim) || knots.len() != expected || m < 2 {
            return Err(Error::internal(format!(
                "spline: {} knots for {} values of dimension {dim}",
                knots.len(),
                values.len()
            )));
        }
        let n = knots.len();
        let scale = parameter_scale(knots[n - 1] - knots[0]);
        let sknots: Vec<f64> = knots.iter().map(|k| k * scale).collect();
        let knots_given = knots;
        let knots = &sknots[..];
        let mut vals = try_vec(n * dim, 0.0, "spline values")?;
        vals[..m * dim].copy_from_slice(values);
        if periodic {
            vals.copy_within(0..dim, m * dim);
        }
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let mut second = try_vec(n * dim, 0.0, "spline coefficients")?;
        if periodic {
            // Unknowns M_0..M_{m-1} (M_m = M_0); row i: h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i
            // + h_i M_{i+1} = 6 (Δ_i − Δ_{i-1}), indices mod m.
            let hm = |i: usize| h[(i + m - 1) % m];
            let diag: Vec<f64> = (0..m).map(|i| 2.0 * (hm(i) + h[i])).collect();
            let off: Vec<f64> = (0..m).map(|i| h[i]).collect(); // coupling i, i+1 (mod m)
            let mut rhs = try_vec(m * dim, 0.0, "spline system")?;
            for i in 0..m {
                let ip = (i + 1) % m;
                let im = (i + m - 1) % m;
                for d in 0..dim {
                    let yi = vals[i * dim + d];
                    let yp = vals[ip * dim + d];
                    let ym = vals[im * dim + d];
                    rhs[i * dim + d] = 6.0 * ((yp - yi) / h[i] - (yi - ym) / hm(i));
                }
            }
            let sol = solve_cyclic_tridiagonal(&diag, &off, &rhs, dim)?;
            second[..m * dim].copy_from_slice(&sol);
            second.copy_within(0..dim, m * dim);
        } else if n > 2 {
            let k = n - 2; // interior unknowns M_1..M_{n-2}
            let diag: Vec<f64> = (1..n - 1).map(|i| 2.0 * (h[i - 1] + h[i])).collect();
            let off: Vec<f64> = (1..n - 1).map(|i| h[i]).collect();
            let mut rhs = try_vec(k * dim, 0.0, "spline system")?;
            for i in 1..n - 1 {
                for d in 0..dim {
                    let yi = vals[i * dim + d];
                    rhs[(i - 1) * dim + d] = 6.0
                        * ((vals[(i + 1) * dim + d] - yi) / h[i]
                            - (yi - vals[(i - 1) * dim + d]) / h[i - 1]);
                }
            }
            let sol = solve_tridiagonal(&diag, &off, &rhs, dim);
            second[dim..(n - 1) * dim].copy_from_slice(&sol);
        }
        Ok(CubicSpline {
            dim,
            knots: knots_given.to_vec(),
            sknots,
            scale,
            values: vals,
            second,
            periodic,
        })
    }

    /// The curve's dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of knots (periodic splines: with the period's end).
    pub fn knot_count(&self) -> usize {
        self.knots.len()
    }

    /// The value at knot `i` (`dim` numbers).
    pub fn knot_value(&self, i: usize) -> &[f64] {
        &self.values[i * self.dim..(i + 1) * self.dim]
    }

    /// Parameter range `[u_0, u_last]`.
    pub fn range(&self) -> (f64, f64) {
        (self.knots[0], self.knots[self.knots.len() - 1])
    }

    /// Evaluates the spline at `u` into `out` (`dim` values). Outside the knot range an open
    /// spline continues with its end cubic; a periodic one wraps.
    pub fn eval(&self, u: f64, out: &mut [f64]) {
        let (u0, u1) = self.range();
        let u = if self.periodic {
            super::wrap(u, u0, u1)
        } else {
            u
        };
        let n = self.knots.len();
        let i = match self.knots.partition_point(|&k| k <= u) {
            0 => 0,
            p if p >= n => n - 2,
            p => p - 1,
        };
        self.eval_in(i, u, out);
    }

    /// Evaluates on knot interval `i` (`knots[i] ≤ u ≤ knots[i+1]`).
    pub fn eval_in(&self, i: usize, u: f64, out: &mut [f64]) {
        let d = self.dim;
        let u = u * self.scale;
        let h = self.sknots[i + 1] - self.sknots[i];
        let a = (self.sknots[i + 1] - u) / h;
        let b = (u - self.sknots[i]) / h;
        let ca = (a * a * a - a) * h * h / 6.0;
        let cb = (b * b * b - b) * h * h / 6.0;
        for k in 0..d {
            out[k] = a * self.values[i * d + k]
                + b * self.values[(i + 1) * d + k]
                + ca * self.second[i * d + k]
                + cb * self.second[(i + 1) * d + k];
        }
    }

    /// First derivative on knot interval `i` at `u` (the derivative of [`Self::eval_in`]'s
    /// cubic).
    pub(crate) fn derivative_in(&self, i: usize, u: f64, out: &mut [f64]) {
        let d = self.dim;
        let u = u * self.scale;
        let h = self.sknots[i + 1] - self.sknots[i];
        let a = (self.sknots[i + 1] - u) / h;
        let b = (u - self.sknots[i]) / h;
        let ca = -(3.0 * a * a - 1.0) * h / 6.0;
        let cb = (3.0 * b * b - 1.0) * h / 6.0;
        for k in 0..d {
            // d/du = scale · d/ds.
            out[k] = ((self.values[(i + 1) * d + k] - self.values[i * d + k]) / h
                + ca * self.second[i * d + k]
                + cb * self.second[(i + 1) * d + k])
                * self.scale;
        }
    }
}

impl CubicSpline {
    /// Number of knot intervals.
    pub(crate) fn interval_count(&self) -> usize {
        self.knots.len() - 1
    }

    /// Interval `i` in the internal parameter `s = u · scale` (see the type's docs; `u`
    /// itself for spans between 2⁻⁶⁴ and 2⁶⁴).
    pub(crate) fn interval(&self, i: usize) -> (f64, f64) {
        (self.sknots[i], self.sknots[i + 1])
    }

    /// Taylor coefficients of component `k` on interval `i` about its start, in the
    /// internal parameter of [`Self::interval`]: `y(s_i + τ) = c0 + c1 τ + c2 τ² + c3 τ³`
    /// for `0 ≤ τ ≤ s_{i+1} − s_i`.
    pub(crate) fn taylor(&self, i: usize, k: usize) -> [f64; 4] {
        let d = self.dim;
        let h = self.sknots[i + 1] - self.sknots[i];
        let (y0, y1) = (self.values[i * d + k], self.values[(i + 1) * d + k]);
        let (m0, m1) = (self.second[i * d + k], self.second[(i + 1) * d + k]);
        [
            y0,
            (y1 - y0) / h - h * (2.0 * m0 + m1) / 6.0,
            0.5 * m0,
            (m1 - m0) / (6.0 * h),
        ]
    }
}

impl Curve for CubicSpline {
    fn dim(&self) -> usize {
        self.dim
    }
    fn eval(&self, u: f64, out: &mut [f64]) {
        CubicSpline::eval(self, u, out)
    }
}

/// The power of two by which a spline's knots spanning `span` are scaled internally: 1 for
/// spans between 2⁻⁶⁴ and 2⁶⁴, else one that brings the span into [1, 2) (clamped to 2^±1000,
/// whose products with any knot stay exact or nearly so).
fn parameter_scale(span: f64) -> f64 {
    if !(span.is_finite() && span > 0.0) || (2f64.powi(-64)..=2f64.powi(64)).contains(&span) {
        return 1.0;
    }
    let e = (span.log2().floor() as i32).clamp(-1000, 1000);
    2f64.powi(-e)
}

/// Solves the symmetric tridiagonal system with diagonal `diag` and off-diagonal `off`
/// (`off[i]` couples unknowns i and i+1) for `dim` right-hand sides stored interleaved.
pub(crate) fn solve_tridiagonal(diag: &[f64], off: &[f64], rhs: &[f64], dim: usize) -> Vec<f64> {
    let k = diag.len();
    let mut c = vec![0.0; k];
    let mut x = rhs.to_vec();
    let mut beta = diag[0];
    for d in 0..dim {
        x[d] /= beta;
    }
    for i in 1..k {
        c[i] = off[i - 1] / beta;
        beta = diag[i] - off[i - 1] * c[i];
        for d in 0..dim {
            x[i * dim + d] = (x[i * dim + d] - off[i - 1] * x[(i - 1) * dim + d]) / beta;
        }
    }
    for i in (0..k - 1).rev() {
        for d in 0..dim {
            x[i * dim + d] -= c[i + 1] * x[(i + 1) * dim + d];
        }
    }
    x
}

/// Cyclic symmetric tridiagonal solve by Sherman–Morrison (`off[m-1]` couples m−1 and 0).
pub(crate) fn solve_cyclic_tridiagonal(
    diag: &[f64],
    off: &[f64],
    rhs: &[f64],
    dim: usize,
) -> Result<Vec<f64>> {
    let m = diag.len();
    if m == 2 {
        // Both couplings join the same pair.
        let a = diag[0];
        let b = off[0] + off[1];
        let c = diag[1];
        let det = a * c - b * b;
        let mut x = vec![0.0; 2 * dim];
        for d in 0..dim {
            x[d] = (c * rhs[d] - b * rhs[dim + d]) / det;
            x[dim + d] = (a * rhs[dim + d] - b * rhs[d]) / det;
        }
        return Ok(x);
    }
    let corner = off[m - 1];
    let gamma = -diag[0];
    let mut d2 = diag.to_vec();
    d2[0] -= gamma;
    d2[m - 1] -= corner * corner / gamma;
    let y = solve_tridiagonal(&d2, &off[..m - 1], rhs, dim);
    let mut uvec = vec![0.0; m];
    uvec[0] = gamma;
    uvec[m - 1] = corner;
    let z = solve_tridiagonal(&d2, &off[..m - 1], &uvec, 1);
    let denom = 1.0 + z[0] + corner * z[m - 1] / gamma;
    if denom == 0.0 || !denom.is_finite() {
        return Err(Error::internal("periodic spline system is singular"));
    }
    let mut x = y;
    for d in 0..dim {
        let fact = (x[d] + corner * x[(m - 1) * dim + d] / gamma) / denom;
        for i in 0..m {
            x[i * dim + d] -= fact * z[i];
        }
    }
    Ok(x)
}
