//! Discrete spline energies as quadratic forms (thesis sect. 4.2.5).
//!
//! A motion is a polygon of nodes `x_0 .. x_{n-1}` at parameters `u_0 < … < u_{n-1}` (cyclic:
//! plus the period's end `u_n`, where the motion is back at `x_0`). Derivatives become divided
//! differences with the correct non-uniform weights and integrals become sums over the dual
//! cells, so every energy is `E(X) = Σ_{i,j} D_ij ⟨x_i, x_j⟩_G`, with `D` a sparse symmetric
//! (banded, cyclically banded for cyclic motions) matrix over the nodes and `G` the per-node
//! metric. `Q = D ⊗ G` in the thesis' notation.

use crate::error::{Error, Result};

/// Which functional to discretise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyKind {
    /// `E1 = ∫ ‖ẋ‖²` (geodesics).
    E1,
    /// `E2 = ∫ ‖ẍ‖²` (cubic splines).
    E2,
    /// `Et = E2 + w·E1` (splines in tension), `w ≥ 0` in 1/time².
    Tension(f64),
}

/// The sparse symmetric node matrix `D` of a discrete energy.
#[derive(Debug, Clone)]
pub struct EnergyOperator {
    n: usize,
    cyclic: bool,
    row_ptr: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    /// Half-bandwidth in node steps along the polygon (cyclically for cyclic motions).
    reach: usize,
    /// The stencil terms `w ‖Σ_k c_k x_{i_k}‖²` themselves: energies evaluated as sums of
    /// squares avoid the cancellation of `Σ D_ij ⟨x_i, x_j⟩`. Term `t` spans
    /// `term_ptr[t]..term_ptr[t+1]` of `term_idx`/`term_coef`.
    term_ptr: Vec<usize>,
    term_idx: Vec<usize>,
    term_coef: Vec<f64>,
    term_w: Vec<f64>,
}

impl EnergyOperator {
    /// Discretises `kind` on nodes at `times` (open: `n` nodes; cyclic: `n + 1` parameters,
    /// the last one the end of the period).
    pub fn new(times: &[f64], cyclic: bool, kind: EnergyKind) -> Result<EnergyOperator> {
        let n = if cyclic {
            times.len().saturating_sub(1)
        } else {
            times.len()
        };
        if n < 2 || (cyclic && n < 3) {
            return Err(Error::internal("energy: too few nodes"));
        }
        let h = |j: usize| -> f64 {
            // Step from node j to node j+1 (cyclic: j+1 mod n, using the period's end).
            times[j + 1] - times[j]
        };
        let mut trip: Vec<(usize, usize, f64)> = Vec::with_capacity(9 * n);
        let mut term_ptr = vec![0usize];
        let mut term_idx = Vec::with_capacity(3 * n);
        let mut term_coef = Vec::with_capacity(3 * n);
        let mut term_w = Vec::with_capacity(n);
        let mut add_term = |w: f64, stencil: &[(usize, f64)]| {
            for &(a, ca) in stencil {
                for &(b, cb) in stencil {
                    trip.push((a, b, w * ca * cb));
                }
                term_idx.push(a);
                term_coef.push(ca);
            }
            term_w.push(w);
            term_ptr.push(term_idx.len());
        };
        let edges = if cyclic { n } else { n - 1 };
        let (w1, with2) = match kind {
            EnergyKind::E1 => (1.0, false),
            EnergyKind::E2 => (0.0, true),
            EnergyKind::Tension(w) => (w, true),
        };
        if w1 > 0.0 {
            for j in 0..edges {
                let hj = h(j);
                let jp = (j + 1) % n;
                // ∫ ‖ẋ‖² over [u_j, u_j+1] with ẋ = Δx / h.
                add_term(1.0 / hj * w1, &[(j, -1.0), (jp, 1.0)]);
            }
        }
        if with2 {
            let (first, last) = if cyclic { (0, n) } else { (1, n - 1) };
            for j in first..last {
                let jm = (j + n - 1) % n;
                let jp = (j + 1) % n;
                let hm = h(if j == 0 { n - 1 } else { j - 1 });
                let hp = h(j);
                let s = hm + hp;
                let a = 2.0 / (hm * s);
                let c = 2.0 / (hp * s);
                // ẍ(u_j) ≈ a x_{j-1} − (a + c) x_j + c x_{j+1}, dual cell (h_- + h_+)/2.
                add_term(0.5 * s, &[(jm, a), (j, -(a + c)), (jp, c)]);
            }
        }
        trip.sort_unstable_by_key(|&(a, b, _)| (a, b));
        let mut row_ptr = vec![0usize; n + 1];
        let mut cols = Vec::with_capacity(trip.len());
        let mut vals = Vec::with_capacity(trip.len());
        let mut k = 0;
        while k < trip.len() {
            let (a, b, mut v) = trip[k];
            k += 1;
            while k < trip.len() && trip[k].0 == a && trip[k].1 == b {
                v += trip[k].2;
                k += 1;
            }
            cols.push(b);
            vals.push(v);
            row_ptr[a + 1] = cols.len();
        }
        for i in 0..n {
            if row_ptr[i + 1] < row_ptr[i] {
                row_ptr[i + 1] = row_ptr[i];
            }
        }
        let reach = if with2 { 2 } else { 1 };
        Ok(EnergyOperator {
            n,
            cyclic,
            row_ptr,
            cols,
            vals,
            reach,
            term_ptr,
            term_idx,
            term_coef,
            term_w,
        })
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.n
    }

    /// Whether the polygon is closed.
    pub fn cyclic(&self) -> bool {
        self.cyclic
    }

    /// Largest node distance (along the polygon) of a non-zero entry.
    pub fn reach(&self) -> usize {
        self.reach
    }

    /// The non-zero entries `(j, D_ij)` of row `i`.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        self.cols[r.clone()]
            .iter()
            .copied()
            .zip(self.vals[r].iter().copied())
    }

    /// `Y = D X` node-wise for `dim` components per node.
    pub fn apply(&self, x: &[f64], dim: usize, y: &mut [f64]) {
        for i in 0..self.n {
            let yi = &mut y[i * dim..(i + 1) * dim];
            yi.fill(0.0);
            for (j, d) in self.row(i) {
                let xj = &x[j * dim..(j + 1) * dim];
                for k in 0..dim {
                    yi[k] += d * xj[k];
                }
            }
        }
    }

    /// The bilinear form `Σ D_ij ⟨x_i, y_j⟩_G = Σ_t w_t ⟨S_t x, S_t y⟩_G` with diagonal
    /// metric `g` (length `dim`), evaluated term by term.
    pub fn bilinear(&self, x: &[f64], y: &[f64], g: &[f64]) -> f64 {
        self.bilinear_with_magnitude(x, y, g).0
    }

    /// [`bilinear`](Self::bilinear) together with the magnitude
    /// `Σ_t w_t Σ_k g_k (Σ|c||x_k|)(Σ|c||y_k|)`, from which callers bound its rounding error.
    pub fn bilinear_with_magnitude(&self, x: &[f64], y: &[f64], g: &[f64]) -> (f64, f64) {
        let dim = g.len();
        let mut total = 0.0;
        let mut mag = 0.0;
        let mut sx = [0.0f64; 16];
        let mut sy = [0.0f64; 16];
        let mut ax = [0.0f64; 16];
        let mut ay = [0.0f64; 16];
        for chunk in (0..dim).step_by(16) {
            let d = (dim - chunk).min(16);
            for t in 0..self.term_w.len() {
                sx[..d].fill(0.0);
                sy[..d].fill(0.0);
                ax[..d].fill(0.0);
                ay[..d].fill(0.0);
                for e in self.term_ptr[t]..self.term_ptr[t + 1] {
                    let (i, c) = (self.term_idx[e], self.term_coef[e]);
                    let xi = &x[i * dim + chunk..i * dim + chunk + d];
                    let yi = &y[i * dim + chunk..i * dim + chunk + d];
                    for k in 0..d {
                        sx[k] += c * xi[k];
                        sy[k] += c * yi[k];
                        ax[k] += c.abs() * xi[k].abs();
                        ay[k] += c.abs() * yi[k].abs();
                    }
                }
                let w = self.term_w[t];
                for k in 0..d {
                    total += w * g[chunk + k] * sx[k] * sy[k];
                    mag += w * g[chunk + k] * ax[k] * ay[k];
                }
            }
        }
        (total, mag)
    }

    /// The energy `E(X) = Σ D_ij ⟨x_i, x_j⟩_G`.
    pub fn energy(&self, x: &[f64], g: &[f64]) -> f64 {
        self.bilinear(x, x, g)
    }
}
