//! Discrete spline energies as quadratic forms (thesis sect. 4.2.5).
//!
//! A motion is a polygon of nodes `x_0 .. x_{n-1}` at parameters `u_0 < … < u_{n-1}` (cyclic:
//! plus the period's end `u_n`, where the motion is back at `x_0`). Derivatives become divided
//! differences with the correct non-uniform weights and integrals become sums over the dual
//! cells, so every energy is `E(X) = Σ_{i,j} D_ij ⟨x_i, x_j⟩_G`, with `D` a sparse symmetric
//! (banded, cyclically banded for cyclic motions) matrix over the nodes and `G` the per-node
//! metric. `Q = D ⊗ G` in the thesis' notation.

use crate::error::{Error, ErrorKind, Result, num, try_vec};

/// Which functional to discretise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EnergyKind {
    /// `E1 = ∫ ‖ẋ‖²` (geodesics).
    E1,
    /// `E2 = ∫ ‖ẍ‖²` (cubic splines).
    E2,
    /// `Et = E2 + w·E1` (splines in tension), `w ≥ 0` in 1/time².
    Tension(f64),
    /// `E3 = ∫ ‖x⃛‖²` (quintic C⁴ splines).
    E3,
    /// Smoothing splines (eq. 4.29 with λ = 1): `∫ ‖ẍ‖² + μ Σ_i ‖x(u_i) − p_i‖²`, `μ > 0` in
    /// 1/time³. The operator built by [`EnergyOperator::new`] holds the E2 part; the data
    /// term is added with [`EnergyOperator::add_data`].
    Smoothing(f64),
}

impl EnergyKind {
    /// Whether the energy has a data term (soft keys).
    pub fn has_data(&self) -> bool {
        matches!(self, EnergyKind::Smoothing(_))
    }

    /// The number of fixed nodes an open polygon needs for a unique minimiser (the dimension
    /// of the null space of the differential part: constants for E1 and tension with w > 0,
    /// linear motions for E2, quadratic ones for E3). Cyclic polygons need one; energies with
    /// a data term none.
    pub fn required_fixed(&self, cyclic: bool) -> usize {
        match self {
            EnergyKind::Smoothing(_) => 0,
            _ if cyclic => 1,
            EnergyKind::E1 => 1,
            EnergyKind::Tension(w) if *w > 0.0 => 1,
            EnergyKind::E2 | EnergyKind::Tension(_) => 2,
            EnergyKind::E3 => 3,
        }
    }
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
    /// Data weights `μ_i` per node (empty: no data term). The matrix above includes them on
    /// its diagonal.
    data: Vec<f64>,
    /// The stencil terms `w ‖Σ c_k x_{i_k}‖²` the matrix is assembled from: energies are
    /// evaluated as these sums of squares, which is far better conditioned than `Xᵀ D X`
    /// (whose entries grow like `h^{−2k+1}` for k-th differences).
    terms: Vec<Term>,
}

/// Assembles the sparse rows of `Σ_terms w c cᵀ` in O(n): every entry of row `i` lies within
/// `reach` steps along the polygon, so each row is a band of `2·reach + 1` slots (for cyclic
/// polygons too short for distinct slots, a map merges the duplicates instead).
#[allow(clippy::type_complexity)]
fn assemble(
    n: usize,
    cyclic: bool,
    reach: usize,
    terms: &[Term],
) -> Result<(Vec<usize>, Vec<usize>, Vec<f64>)> {
    let width = 2 * reach + 1;
    let mut row_ptr = vec![0usize; n + 1];
    if cyclic && n <= 2 * reach {
        let mut map = std::collections::BTreeMap::<(usize, usize), f64>::new();
        for t in terms {
            for a in 0..t.len {
                for b in 0..t.len {
                    *map.entry((t.idx[a], t.idx[b])).or_insert(0.0) += t.w * t.c[a] * t.c[b];
                }
            }
        }
        let mut cols = Vec::with_capacity(map.len());
        let mut vals = Vec::with_capacity(map.len());
        for (&(a, b), &v) in &map {
            cols.push(b);
            vals.push(v);
            row_ptr[a + 1] = cols.len();
        }
        for i in 0..n {
            row_ptr[i + 1] = row_ptr[i + 1].max(row_ptr[i]);
        }
        return Ok((row_ptr, cols, vals));
    }
    let offset = |a: usize, b: usize| -> usize {
        // Slot of column b in row a: its signed distance along the polygon, shifted by reach.
        if cyclic {
            let d = (b + n - a) % n;
            if d <= reach { reach + d } else { reach + d - n }
        } else {
            reach + b - a
        }
    };
    let mut band = try_vec(n * width, 0.0, "energy matrix")?;
    let mut used = try_vec(n * width, false, "energy matrix")?;
    for t in terms {
        for a in 0..t.len {
            let (i, ca) = (t.idx[a], t.w * t.c[a]);
            for b in 0..t.len {
                let k = i * width + offset(i, t.idx[b]);
                band[k] += ca * t.c[b];
                used[k] = true;
            }
        }
    }
    let nnz = used.iter().filter(|&&u| u).count();
    let mut cols = try_vec(nnz, 0usize, "energy matrix")?;
    let mut vals = try_vec(nnz, 0.0, "energy matrix")?;
    let mut k = 0;
    for i in 0..n {
        for slot in 0..width {
            if used[i * width + slot] {
                let j = (i + n + slot - reach) % n;
                cols[k] = j;
                vals[k] = band[i * width + slot];
                k += 1;
            }
        }
        row_ptr[i + 1] = k;
    }
    Ok((row_ptr, cols, vals))
}

/// One term `w ‖Σ_k c_k x_{idx_k}‖²` of a discrete energy.
#[derive(Debug, Clone, Copy)]
struct Term {
    w: f64,
    len: usize,
    idx: [usize; 4],
    c: [f64; 4],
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
        let min = match (kind, cyclic) {
            (EnergyKind::E3, _) => 4,
            (_, true) => 3,
            _ => 2,
        };
        if n < min {
            return Err(Error::internal(format!(
                "energy: {n} nodes are too few (need {min})"
            )));
        }
        let h = |j: usize| -> f64 {
            // Step from node j to node j+1 (cyclic: j+1 mod n, using the period's end).
            times[j + 1] - times[j]
        };
        let mut terms: Vec<Term> = Vec::new();
        terms
            .try_reserve_exact(2 * n)
            .map_err(|_| Error::new(ErrorKind::Limit, "cannot allocate the energy's terms"))?;
        let mut add_term = |w: f64, stencil: &[(usize, f64)]| {
            let mut t = Term {
                w,
                len: stencil.len(),
                idx: [0; 4],
                c: [0.0; 4],
            };
            for (k, &(i, c)) in stencil.iter().enumerate() {
                t.idx[k] = i;
                t.c[k] = c;
            }
            terms.push(t);
        };
        let edges = if cyclic { n } else { n - 1 };
        let (w1, with2, with3) = match kind {
            EnergyKind::E1 => (1.0, false, false),
            EnergyKind::E2 | EnergyKind::Smoothing(_) => (0.0, true, false),
            EnergyKind::Tension(w) => (w, true, false),
            EnergyKind::E3 => (0.0, false, true),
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
        if with3 {
            // x⃛ ≈ 3! · f[x_j, x_{j+1}, x_{j+2}, x_{j+3}] (Newton's divided difference on the
            // node parameters), over the cell (u_{j+3} − u_j)/3.
            let last = if cyclic { n } else { n - 3 };
            for j in 0..last {
                let mut u = [0.0; 4];
                let mut idx = [0usize; 4];
                u[0] = times[j];
                idx[0] = j;
                for k in 1..4 {
                    // Unwrapped parameters along the cycle.
                    u[k] = u[k - 1] + h((j + k - 1) % n);
                    idx[k] = (j + k) % n;
                }
                let mut stencil = [(0usize, 0.0); 4];
                for k in 0..4 {
                    let mut den = 1.0;
                    for l in 0..4 {
                        if l != k {
                            den *= u[k] - u[l];
                        }
                    }
                    stencil[k] = (idx[k], 6.0 / den);
                }
                add_term((u[3] - u[0]) / 3.0, &stencil);
            }
        }
        let reach = if with3 {
            3
        } else if with2 {
            2
        } else {
            1
        };
        let (row_ptr, cols, vals) = assemble(n, cyclic, reach, &terms)?;
        Ok(EnergyOperator {
            n,
            cyclic,
            row_ptr,
            cols,
            vals,
            reach,
            data: Vec::new(),
            terms,
        })
    }

    /// Adds the data term `weight · Σ_{i ∈ nodes} ‖x_i − p_i‖²_G` (the targets `p_i` are given
    /// to [`objective`](Self::objective), [`linear_change`](Self::linear_change) and the solvers): `weight`
    /// joins the diagonal of the matrix, the targets make the linear term.
    pub fn add_data(&mut self, nodes: &[usize], weight: f64) -> Result<()> {
        if !(weight > 0.0) || !weight.is_finite() {
            return Err(Error::invalid(format!(
                "data weight {} must be finite and positive",
                num(weight)
            )));
        }
        if self.data.is_empty() {
            self.data = vec![0.0; self.n];
        }
        for &i in nodes {
            if i >= self.n {
                return Err(Error::internal("data node out of range"));
            }
            let r = self.row_ptr[i]..self.row_ptr[i + 1];
            let k = self.cols[r.clone()]
                .iter()
                .position(|&j| j == i)
                .ok_or_else(|| Error::internal("energy: diagonal entry missing"))?;
            self.vals[r.start + k] += weight;
            self.data[i] += weight;
        }
        Ok(())
    }

    /// Data weight `μ_i` of node `i` (0 without a data term there).
    #[inline]
    pub fn data_weight(&self, i: usize) -> f64 {
        if self.data.is_empty() {
            0.0
        } else {
            self.data[i]
        }
    }

    /// Whether the operator has a data term.
    pub fn has_data(&self) -> bool {
        !self.data.is_empty()
    }

    /// Number of nodes.
    #[inline]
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

    /// The bilinear form `Σ D_ij ⟨x_i, y_j⟩_G` with diagonal metric `g` (length `dim`).
    pub fn bilinear(&self, x: &[f64], y: &[f64], g: &[f64]) -> f64 {
        let dim = g.len();
        let mut total = 0.0;
        let mut acc = vec![0.0; dim];
        for i in 0..self.n {
            acc.fill(0.0);
            for (j, d) in self.row(i) {
                let yj = &y[j * dim..(j + 1) * dim];
                for k in 0..dim {
                    acc[k] += d * yj[k];
                }
            }
            let xi = &x[i * dim..(i + 1) * dim];
            for k in 0..dim {
                total += g[k] * xi[k] * acc[k];
            }
        }
        total
    }

    /// [`bilinear`](Self::bilinear) together with `Σ |D_ij| |⟨x_i, y_j⟩_G|`-style magnitude
    /// `Σ_i Σ_k g_k |x_ik| |(D y)_ik|`, from which callers bound the rounding error.
    pub fn bilinear_with_magnitude(&self, x: &[f64], y: &[f64], g: &[f64]) -> (f64, f64) {
        let dim = g.len();
        let mut total = 0.0;
        let mut mag = 0.0;
        let mut acc = vec![0.0; dim];
        for i in 0..self.n {
            acc.fill(0.0);
            let mut accabs = 0.0;
            for (j, d) in self.row(i) {
                let yj = &y[j * dim..(j + 1) * dim];
                for k in 0..dim {
                    acc[k] += d * yj[k];
                }
                accabs += d.abs();
            }
            let xi = &x[i * dim..(i + 1) * dim];
            let yi_mag: f64 = (0..dim).map(|k| y[i * dim + k].abs()).fold(0.0, f64::max);
            for k in 0..dim {
                total += g[k] * xi[k] * acc[k];
                mag += g[k] * xi[k].abs() * (acc[k].abs() + accabs * yi_mag);
            }
        }
        (total, mag)
    }

    /// The quadratic form `Σ D_ij ⟨x_i, x_j⟩_G` (with a data term: of the full matrix, data
    /// weights included; the Q-norm of the thesis), evaluated as a sum of squares.
    pub fn energy(&self, x: &[f64], g: &[f64]) -> f64 {
        let mut total = self.terms_energy(x, g);
        if self.has_data() {
            let dim = g.len();
            for i in 0..self.n {
                let mu = self.data[i];
                if mu > 0.0 {
                    for k in 0..dim {
                        total += mu * g[k] * x[i * dim + k] * x[i * dim + k];
                    }
                }
            }
        }
        total
    }

    /// `Σ_terms w ‖Σ c x‖²_G`: the differential part of the energy.
    fn terms_energy(&self, x: &[f64], g: &[f64]) -> f64 {
        let dim = g.len();
        let mut total = 0.0;
        let mut acc = [0.0f64; 16];
        for t in &self.terms {
            if dim <= 16 {
                let a = &mut acc[..dim];
                a.fill(0.0);
                for l in 0..t.len {
                    let xi = &x[t.idx[l] * dim..(t.idx[l] + 1) * dim];
                    for k in 0..dim {
                        a[k] += t.c[l] * xi[k];
                    }
                }
                let mut s = 0.0;
                for k in 0..dim {
                    s += g[k] * a[k] * a[k];
                }
                total += t.w * s;
            } else {
                for k in 0..dim {
                    let v: f64 = (0..t.len).map(|l| t.c[l] * x[t.idx[l] * dim + k]).sum();
                    total += t.w * g[k] * v * v;
                }
            }
        }
        total
    }

    /// The energy `F(X)`: the quadratic form, and with a data term
    /// `Σ (D − M)_ij ⟨x_i, x_j⟩_G + Σ μ_i ‖x_i − p_i‖²_G` (`M = diag μ`), evaluated without
    /// cancellation. `targets` holds `p_i` (`g.len()` numbers per node; read at data nodes only)
    /// and must be given when there is a data term.
    pub fn objective(&self, x: &[f64], g: &[f64], targets: Option<&[f64]>) -> f64 {
        let Some(p) = targets.filter(|_| self.has_data()) else {
            return self.energy(x, g);
        };
        let dim = g.len();
        let mut total = self.terms_energy(x, g);
        for i in 0..self.n {
            let mu = self.data[i];
            if mu > 0.0 {
                for k in 0..dim {
                    let e = x[i * dim + k] - p[i * dim + k];
                    total += mu * g[k] * e * e;
                }
            }
        }
        total
    }

    /// The linear term's contribution `−2 Σ μ_i ⟨p_i, y_i⟩_G` to `F(x + y) − F(x)` (0 without
    /// a data term), and its magnitude for rounding bounds.
    pub fn linear_change(&self, y: &[f64], g: &[f64], targets: Option<&[f64]>) -> (f64, f64) {
        let Some(p) = targets.filter(|_| self.has_data()) else {
            return (0.0, 0.0);
        };
        let dim = g.len();
        let (mut total, mut mag) = (0.0, 0.0);
        for i in 0..self.n {
            let mu = self.data[i];
            if mu == 0.0 {
                continue;
            }
            for k in 0..dim {
                let t = 2.0 * mu * g[k] * p[i * dim + k] * y[i * dim + k];
                total -= t;
                mag += t.abs();
            }
        }
        (total, mag)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assembled_matrix_matches_its_terms_for_every_size() {
        // XᵀDX from the assembled rows equals the sum of squared stencils, for polygons long
        // enough for band slots and for the short cyclic ones merged through the map.
        for kind in [
            EnergyKind::E1,
            EnergyKind::E2,
            EnergyKind::Tension(0.7),
            EnergyKind::E3,
        ] {
            for cyclic in [false, true] {
                for n in 4..12usize {
                    let count = if cyclic { n + 1 } else { n };
                    let times: Vec<f64> = (0..count)
                        .map(|i| i as f64 + 0.3 * ((i * 7) % 5) as f64 / 5.0)
                        .collect();
                    let op = EnergyOperator::new(&times, cyclic, kind).unwrap();
                    let x: Vec<f64> = (0..n * 2).map(|i| (i as f64 * 1.7).sin()).collect();
                    let g = [1.0, 0.5];
                    let (a, b) = (op.energy(&x, &g), op.bilinear(&x, &x, &g));
                    assert!(
                        (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                        "{kind:?} cyclic {cyclic} n {n}: {a} vs {b}"
                    );
                    // Symmetric rows (up to the order of summation).
                    for i in 0..n {
                        for (j, d) in op.row(i) {
                            let back = op.row(j).find(|&(k, _)| k == i).map(|(_, v)| v);
                            let back = back.expect("symmetric pattern");
                            assert!(
                                (back - d).abs() <= 1e-14 * d.abs(),
                                "{kind:?} {cyclic} {n}: ({i},{j}) {d} vs {back}"
                            );
                        }
                    }
                }
            }
        }
    }
}
