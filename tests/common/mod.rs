//! Shared fixtures for the integration tests: meshes built in code, key poses, and an
//! independent reference implementation of the pieces the tests compare against.
#![allow(dead_code)]

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use varmotion::kinematics::Body;

/// A closed box mesh `[-a, a] × [-b, b] × [-c, c]` shifted by `center`, outward oriented.
pub fn box_mesh(a: f64, b: f64, c: f64, center: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    for i in 0..8 {
        let x = if i & 1 == 0 { -a } else { a };
        let y = if i & 2 == 0 { -b } else { b };
        let z = if i & 4 == 0 { -c } else { c };
        v.push([x + center[0], y + center[1], z + center[2]]);
    }
    let t = vec![
        [0, 2, 1],
        [1, 2, 3], // z-
        [4, 5, 6],
        [5, 7, 6], // z+
        [0, 1, 4],
        [1, 5, 4], // y-
        [2, 6, 3],
        [3, 6, 7], // y+
        [0, 4, 2],
        [2, 4, 6], // x-
        [1, 3, 5],
        [3, 7, 5], // x+
    ];
    (v, t)
}

/// An L-shaped body (two boxes as weighted points) with three distinct principal moments.
pub fn l_body() -> Body {
    let mut pts = Vec::new();
    for i in 0..6 {
        for j in 0..3 {
            for k in 0..2 {
                pts.push([i as f64 * 0.4, j as f64 * 0.2, k as f64 * 0.3]);
            }
        }
    }
    for i in 0..2 {
        for j in 0..6 {
            pts.push([i as f64 * 0.3, 0.6 + j as f64 * 0.3, 0.15]);
        }
    }
    Body::from_points(&pts, None).unwrap()
}

/// Unit quaternion (w, x, y, z) of a rotation by `angle` about `axis`.
pub fn quat(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let q =
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle);
    [q.w, q.i, q.j, q.k]
}

/// Rotation matrix of a w-first quaternion.
pub fn rot(q: &[f64; 4]) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        .to_rotation_matrix()
        .into_inner()
}

/// Angle between two rotations given as quaternions (stable for tiny angles).
pub fn angle_between(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let qa = nalgebra::Quaternion::new(a[0], a[1], a[2], a[3]);
    let qb = nalgebra::Quaternion::new(b[0], b[1], b[2], b[3]);
    let r = qa.conjugate() * qb;
    2.0 * r.imag().norm().atan2(r.w.abs())
}

/// Five keys with large rotations; keys 2 and 3 are 170° apart.
pub fn five_keys() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([1.0, 0.2, 0.0], 1.2),
        quat([0.3, 1.0, 0.2], 0.7),
        // 170° from the previous key about a tilted axis.
        {
            let a = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                quat([0.3, 1.0, 0.2], 0.7)[0],
                quat([0.3, 1.0, 0.2], 0.7)[1],
                quat([0.3, 1.0, 0.2], 0.7)[2],
                quat([0.3, 1.0, 0.2], 0.7)[3],
            ));
            let r = UnitQuaternion::from_axis_angle(
                &nalgebra::Unit::new_normalize(Vector3::new(0.2, 0.1, 1.0)),
                170f64.to_radians(),
            );
            let c = r * a;
            [c.w, c.i, c.j, c.k]
        },
        quat([0.0, 1.0, 1.0], 2.0),
    ];
    let t = vec![
        [0.0, 0.0, 0.0],
        [2.0, 1.0, 0.0],
        [4.0, 0.0, 1.0],
        [5.0, 2.0, 1.5],
        [7.0, 1.0, 0.0],
    ];
    (q, t)
}

/// World position of the body's barycenter for a user pose.
pub fn barycenter_world(body: &Body, q: &[f64; 4], t: &[f64; 3]) -> Vector3<f64> {
    rot(q) * body.mass_properties().barycenter + Vector3::from(*t)
}

/// Independent dense assembly of the discrete E2 (or E1 with `e1 = true`) node matrix on
/// nodes `u` (cyclic: `u` has one more entry, the period's end): the energy is
/// `Σ_j w_j ‖D2_j x‖²` with the non-uniform three-point second difference
/// `D2_j x = 2/(h₋+h₊) ((x_{j+1}−x_j)/h₊ − (x_j−x_{j−1})/h₋)` and `w_j = (h₋+h₊)/2`.
pub fn dense_energy_matrix(u: &[f64], cyclic: bool, e1: bool) -> nalgebra::DMatrix<f64> {
    let n = if cyclic { u.len() - 1 } else { u.len() };
    let mut d = nalgebra::DMatrix::<f64>::zeros(n, n);
    let step = |j: usize| u[j + 1] - u[j];
    if e1 {
        let edges = if cyclic { n } else { n - 1 };
        for j in 0..edges {
            let (a, b) = (j, (j + 1) % n);
            let w = 1.0 / step(j);
            d[(a, a)] += w;
            d[(b, b)] += w;
            d[(a, b)] -= w;
            d[(b, a)] -= w;
        }
        return d;
    }
    let range: Vec<usize> = if cyclic {
        (0..n).collect()
    } else {
        (1..n - 1).collect()
    };
    for j in range {
        let jm = (j + n - 1) % n;
        let jp = (j + 1) % n;
        let hm = step(if j == 0 { n - 1 } else { j - 1 });
        let hp = step(j);
        let s = hm + hp;
        let c = [
            (jm, 2.0 / (hm * s)),
            (j, -2.0 / (hm * s) - 2.0 / (hp * s)),
            (jp, 2.0 / (hp * s)),
        ];
        for &(a, ca) in &c {
            for &(b, cb) in &c {
                d[(a, b)] += 0.5 * s * ca * cb;
            }
        }
    }
    d
}

/// Dense solve of the discrete minimiser with `fixed` nodes held at `values` (`dim` per node).
pub fn dense_minimizer(
    d: &nalgebra::DMatrix<f64>,
    fixed: &[bool],
    values: &[f64],
    dim: usize,
) -> Vec<f64> {
    let n = d.nrows();
    let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
    let nf = free.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(nf, nf);
    let mut b = nalgebra::DMatrix::<f64>::zeros(nf, dim);
    for (r, &i) in free.iter().enumerate() {
        for (c, &j) in free.iter().enumerate() {
            a[(r, c)] = d[(i, j)];
        }
        for j in 0..n {
            if fixed[j] {
                for k in 0..dim {
                    b[(r, k)] -= d[(i, j)] * values[j * dim + k];
                }
            }
        }
    }
    let x = a.lu().solve(&b).expect("dense solve");
    let mut out = values.to_vec();
    for (r, &i) in free.iter().enumerate() {
        for k in 0..dim {
            out[i * dim + k] = x[(r, k)];
        }
    }
    out
}

/// Independent natural (or periodic) cubic spline through `y` (`dim` per knot) at knots `u`,
/// evaluated at `t`, by a dense solve for the second derivatives.
pub fn reference_spline(u: &[f64], y: &[f64], dim: usize, cyclic: bool, t: f64) -> Vec<f64> {
    let m = if cyclic { u.len() - 1 } else { u.len() };
    let val = |i: usize, k: usize| y[(i % m) * dim + k];
    let h: Vec<f64> = u.windows(2).map(|w| w[1] - w[0]).collect();
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
    let mut b = nalgebra::DMatrix::<f64>::zeros(m, dim);
    for i in 0..m {
        if !cyclic && (i == 0 || i == m - 1) {
            a[(i, i)] = 1.0;
            continue;
        }
        let im = (i + m - 1) % m;
        let ip = (i + 1) % m;
        let hm = h[if i == 0 { m - 1 } else { i - 1 }];
        let hp = h[i];
        a[(i, im)] += hm;
        a[(i, i)] += 2.0 * (hm + hp);
        a[(i, ip)] += hp;
        for k in 0..dim {
            b[(i, k)] =
                6.0 * ((val(i + 1, k) - val(i, k)) / hp - (val(i, k) - val(im + m, k)) / hm);
        }
    }
    let mm = a.lu().solve(&b).expect("spline solve");
    let seg = (0..u.len() - 1)
        .find(|&i| t <= u[i + 1])
        .unwrap_or(u.len() - 2);
    let hh = u[seg + 1] - u[seg];
    let aa = (u[seg + 1] - t) / hh;
    let bb = (t - u[seg]) / hh;
    (0..dim)
        .map(|k| {
            aa * val(seg, k)
                + bb * val(seg + 1, k)
                + ((aa * aa * aa - aa) * mm[(seg % m, k)]
                    + (bb * bb * bb - bb) * mm[((seg + 1) % m, k)])
                    * hh
                    * hh
                    / 6.0
        })
        .collect()
}

/// Independent evaluation of the discrete energy `a·E2 + b·E1` of principal-frame node
/// vectors (`dim` numbers per node, metric diagonal `g`) on nodes `u` (cyclic: one more
/// entry), as a sum of squared divided differences (no cancellation).
pub fn stencil_energy(u: &[f64], cyclic: bool, a: f64, b: f64, x: &[f64], g: &[f64]) -> f64 {
    let dim = g.len();
    let n = if cyclic { u.len() - 1 } else { u.len() };
    let step = |j: usize| u[j + 1] - u[j];
    let mut e = 0.0;
    if b != 0.0 {
        let edges = if cyclic { n } else { n - 1 };
        for j in 0..edges {
            let jp = (j + 1) % n;
            let h = step(j);
            for k in 0..dim {
                let d = (x[jp * dim + k] - x[j * dim + k]) / h;
                e += b * h * g[k] * d * d;
            }
        }
    }
    if a != 0.0 {
        let range: Vec<usize> = if cyclic {
            (0..n).collect()
        } else {
            (1..n - 1).collect()
        };
        for j in range {
            let (jm, jp) = ((j + n - 1) % n, (j + 1) % n);
            let hm = step(if j == 0 { n - 1 } else { j - 1 });
            let hp = step(j);
            let s = hm + hp;
            for k in 0..dim {
                let d2 = 2.0 / s
                    * ((x[jp * dim + k] - x[j * dim + k]) / hp
                        - (x[j * dim + k] - x[jm * dim + k]) / hm);
                e += a * 0.5 * s * g[k] * d2 * d2;
            }
        }
    }
    e
}

/// The terms `(w_j, nodes, coefficients)` of the discrete E3 on nodes `u` (cyclic: one more
/// entry, the period's end): `E3 = Σ_j w_j ‖Σ_k c_k x_{nodes_k}‖²` with the third divided
/// difference `3!·x[u_j, …, u_{j+3}]` computed independently by the recursion
/// `f[a..b] = (f[a+1..b] − f[a..b−1]) / (u_b − u_a)`, and `w_j = (u_{j+3} − u_j)/3`.
pub fn e3_stencils(u: &[f64], cyclic: bool) -> Vec<(f64, [usize; 4], [f64; 4])> {
    let n = if cyclic { u.len() - 1 } else { u.len() };
    let period = u[u.len() - 1] - u[0];
    let last = if cyclic { n } else { n - 3 };
    let mut out = Vec::new();
    for j in 0..last {
        let ts: Vec<f64> = (0..4)
            .map(|k| {
                let idx = j + k;
                if idx < n { u[idx] } else { u[idx - n] + period }
            })
            .collect();
        let ids: [usize; 4] = std::array::from_fn(|k| (j + k) % n);
        let mut coef = [0.0; 4];
        for (e, c) in coef.iter_mut().enumerate() {
            let mut f: Vec<f64> = (0..4).map(|k| if k == e { 1.0 } else { 0.0 }).collect();
            for level in 1..4 {
                f = (0..4 - level)
                    .map(|a| (f[a + 1] - f[a]) / (ts[a + level] - ts[a]))
                    .collect();
            }
            *c = 6.0 * f[0];
        }
        out.push(((ts[3] - ts[0]) / 3.0, ids, coef));
    }
    out
}

/// Independent dense assembly of the discrete E3 node matrix from [`e3_stencils`].
pub fn dense_e3_matrix(u: &[f64], cyclic: bool) -> nalgebra::DMatrix<f64> {
    let n = if cyclic { u.len() - 1 } else { u.len() };
    let mut d = nalgebra::DMatrix::<f64>::zeros(n, n);
    for (w, ids, coef) in e3_stencils(u, cyclic) {
        for a in 0..4 {
            for b in 0..4 {
                d[(ids[a], ids[b])] += w * coef[a] * coef[b];
            }
        }
    }
    d
}

/// A deterministic pseudo-random generator (SplitMix64) for reproducible test poses.
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
    /// A uniformly distributed unit quaternion (w, x, y, z) (Shoemake).
    pub fn quaternion(&mut self) -> [f64; 4] {
        let (u1, u2, u3) = (self.uniform(), self.uniform(), self.uniform());
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        [
            a * (tau * u2).sin(),
            a * (tau * u2).cos(),
            b * (tau * u3).sin(),
            b * (tau * u3).cos(),
        ]
    }
    /// A uniformly distributed unit vector.
    pub fn direction(&mut self) -> Vector3<f64> {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        Vector3::new(s * phi.cos(), s * phi.sin(), z)
    }
}

/// A closed, outward-oriented triangle mesh.
pub type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// An icosphere of `radius` about `center` (20·4^subdivisions triangles), outward oriented.
/// `bump(direction)` scales the radius per vertex (1.0 for a sphere; a star-shaped
/// non-convex body otherwise). The library's builder (`varmotion::shapes`), which computes
/// every vertex as these fixtures always did.
pub fn icosphere(
    radius: f64,
    center: [f64; 3],
    subdivisions: u32,
    bump: impl Fn(&Vector3<f64>) -> f64,
) -> Mesh {
    varmotion::shapes::icosphere([radius; 3], center, subdivisions, bump)
}

/// A torus about the z axis through `center` (major radius `big`, minor `small`), outward
/// oriented, with `nu × nv` quads split into triangles.
pub fn torus(big: f64, small: f64, center: [f64; 3], nu: u32, nv: u32) -> Mesh {
    varmotion::shapes::torus(big, small, center, nu, nv)
}

/// The union of meshes as one mesh (separate components).
pub fn merge(meshes: &[Mesh]) -> Mesh {
    varmotion::shapes::merge(meshes)
}

/// The mesh with every triangle reversed (inward oriented).
pub fn reversed(mesh: &Mesh) -> Mesh {
    (
        mesh.0.clone(),
        mesh.1.iter().map(|t| [t[0], t[2], t[1]]).collect(),
    )
}
