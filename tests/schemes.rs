//! CMD curve schemes (thesis ch. 3): each scheme's barycenter path against an independent
//! implementation of the same Euclidean scheme, continuity orders by divided differences,
//! ν-spline and tension limits, subdivision layout, and VMD from approximating starts.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use nalgebra::{DMatrix, Vector3};
use varmotion::curves::{KnotKind, Scheme};
use varmotion::kinematics::Body;
use varmotion::motion::{Method, Motion, SolveOptions, solve};
use varmotion::optimize::EnergyKind;

fn run(
    body: &Body,
    q: &[[f64; 4]],
    t: &[[f64; 3]],
    times: Option<&[f64]>,
    o: &SolveOptions,
) -> Motion {
    solve(body, q, t, times, o, &mut |_| true).expect("solve")
}

fn cmd(scheme: Scheme, cyclic: bool, samples: Option<usize>) -> SolveOptions {
    SolveOptions {
        method: Method::Cmd,
        scheme,
        cyclic,
        sample_count: samples,
        ..Default::default()
    }
}

/// World barycenters of the output poses.
fn barycenters(body: &Body, m: &Motion) -> Vec<Vector3<f64>> {
    m.quaternions()
        .iter()
        .zip(m.translations())
        .map(|(q, t)| barycenter_world(body, q, t))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Independent Euclidean implementations (dense solves, other formulations than the library's)
// ---------------------------------------------------------------------------------------------

/// Cox–de Boor recursion for the B-spline basis function `N_{i,d}` on the knot function `tau`.
fn basis(tau: &dyn Fn(i64) -> f64, i: i64, d: usize, u: f64) -> f64 {
    if d == 0 {
        return if tau(i) <= u && u < tau(i + 1) {
            1.0
        } else {
            0.0
        };
    }
    let mut v = 0.0;
    let den1 = tau(i + d as i64) - tau(i);
    if den1 > 0.0 {
        v += (u - tau(i)) / den1 * basis(tau, i, d - 1, u);
    }
    let den2 = tau(i + d as i64 + 1) - tau(i + 1);
    if den2 > 0.0 {
        v += (tau(i + d as i64 + 1) - u) / den2 * basis(tau, i + 1, d - 1, u);
    }
    v
}

/// B-spline of degree `d` with control points `p` at control parameters `u` (open: clamped,
/// knots `d+1`-fold at the ends and averages of `d` consecutive parameters inside; cyclic:
/// `u` has one more entry, knots `τ_j = mean(u_{j−d} .. u_{j−1})` on the periodic extension).
fn reference_bspline(
    d: usize,
    u: &[f64],
    p: &[Vector3<f64>],
    cyclic: bool,
    t: f64,
) -> Vector3<f64> {
    let m = p.len();
    if cyclic {
        let period = u[m] - u[0];
        let ext = |k: i64| -> f64 {
            let q = k.div_euclid(m as i64);
            let r = k.rem_euclid(m as i64) as usize;
            u[r] + q as f64 * period
        };
        let tau = |j: i64| -> f64 { (j - d as i64..j).map(ext).sum::<f64>() / d as f64 };
        let mut s = Vector3::zeros();
        for i in -(3 * d as i64 + 3)..(m as i64 + 3 * d as i64 + 3) {
            let b = basis(&tau, i, d, t);
            if b != 0.0 {
                s += p[i.rem_euclid(m as i64) as usize] * b;
            }
        }
        s
    } else {
        let mut knots = vec![u[0]; d + 1];
        for j in 1..m - d {
            knots.push(u[j..j + d].iter().sum::<f64>() / d as f64);
        }
        knots.extend(std::iter::repeat_n(u[m - 1], d + 1));
        // Half-open basis: evaluate the end from the left.
        let tt = if t >= u[m - 1] {
            u[m - 1] - 1e-13 * (u[m - 1] - u[0])
        } else {
            t
        };
        let tau = |j: i64| knots[j as usize];
        let mut s = Vector3::zeros();
        for i in 0..m {
            s += p[i] * basis(&tau, i as i64, d, tt);
        }
        if t >= u[m - 1] { p[m - 1] } else { s }
    }
}

/// Spline in tension by a dense solve for `a + b τ + c sinh στ + d cosh στ` on each interval
/// (τ from the interval's start): interpolation, C¹ and C² at the knots, natural or periodic.
fn reference_tension(
    sigma: f64,
    u: &[f64],
    p: &[Vector3<f64>],
    cyclic: bool,
    t: f64,
) -> Vector3<f64> {
    let segs = u.len() - 1;
    let val = |i: usize| p[i % p.len()];
    let nu = 4 * segs;
    let mut a = DMatrix::<f64>::zeros(nu, nu);
    let mut b = DMatrix::<f64>::zeros(nu, 3);
    let mut row = 0;
    let f = |tau: f64| [1.0, tau, (sigma * tau).sinh(), (sigma * tau).cosh()];
    let f1 = |tau: f64| {
        [
            0.0,
            1.0,
            sigma * (sigma * tau).cosh(),
            sigma * (sigma * tau).sinh(),
        ]
    };
    let f2 = |tau: f64| {
        [
            0.0,
            0.0,
            sigma * sigma * (sigma * tau).sinh(),
            sigma * sigma * (sigma * tau).cosh(),
        ]
    };
    for s in 0..segs {
        let h = u[s + 1] - u[s];
        for (tau, v) in [(0.0, val(s)), (h, val(s + 1))] {
            let c = f(tau);
            for k in 0..4 {
                a[(row, 4 * s + k)] = c[k];
            }
            for k in 0..3 {
                b[(row, k)] = v[k];
            }
            row += 1;
        }
    }
    let joins: Vec<usize> = if cyclic {
        (0..segs).collect()
    } else {
        (0..segs - 1).collect()
    };
    for &s in &joins {
        let h = u[s + 1] - u[s];
        let next = (s + 1) % segs;
        for der in [&f1 as &dyn Fn(f64) -> [f64; 4], &f2] {
            let l = der(h);
            let r = der(0.0);
            for k in 0..4 {
                a[(row, 4 * s + k)] += l[k];
                a[(row, 4 * next + k)] -= r[k];
            }
            row += 1;
        }
    }
    if !cyclic {
        let r0 = f2(0.0);
        for k in 0..4 {
            a[(row, k)] = r0[k];
        }
        row += 1;
        let h = u[segs] - u[segs - 1];
        let r1 = f2(h);
        for k in 0..4 {
            a[(row, 4 * (segs - 1) + k)] = r1[k];
        }
        row += 1;
    }
    assert_eq!(row, nu);
    let c = a.lu().solve(&b).expect("tension solve");
    let s = (0..segs).find(|&s| t <= u[s + 1]).unwrap_or(segs - 1);
    let basis = f(t - u[s]);
    Vector3::from_fn(|k, _| (0..4).map(|j| basis[j] * c[(4 * s + j, k)]).sum())
}

/// ν-spline by a dense solve for the cubic coefficients of every interval: interpolation, C¹,
/// `ẍ(u_i+) − ẍ(u_i−) = ν_i ẋ(u_i)` inside, `ẍ(u_0) = ν_0 ẋ(u_0)` and `ẍ(u_N) = −ν_N ẋ(u_N)`
/// at open ends (the natural conditions of `∫ẍ² + Σ ν ẋ²`).
fn reference_nu(nu: &[f64], u: &[f64], p: &[Vector3<f64>], cyclic: bool, t: f64) -> Vector3<f64> {
    let segs = u.len() - 1;
    let m = p.len();
    let val = |i: usize| p[i % m];
    let nn = 4 * segs;
    let mut a = DMatrix::<f64>::zeros(nn, nn);
    let mut b = DMatrix::<f64>::zeros(nn, 3);
    let f = |x: f64| [1.0, x, x * x, x * x * x];
    let f1 = |x: f64| [0.0, 1.0, 2.0 * x, 3.0 * x * x];
    let f2 = |x: f64| [0.0, 0.0, 2.0, 6.0 * x];
    let mut row = 0;
    for s in 0..segs {
        let h = u[s + 1] - u[s];
        for (x, v) in [(0.0, val(s)), (h, val(s + 1))] {
            let c = f(x);
            for k in 0..4 {
                a[(row, 4 * s + k)] = c[k];
            }
            for k in 0..3 {
                b[(row, k)] = v[k];
            }
            row += 1;
        }
    }
    let joins: Vec<usize> = if cyclic {
        (0..segs).collect()
    } else {
        (0..segs - 1).collect()
    };
    for &s in &joins {
        let h = u[s + 1] - u[s];
        let next = (s + 1) % segs;
        let knot = (s + 1) % m;
        // C¹.
        let (l, r) = (f1(h), f1(0.0));
        for k in 0..4 {
            a[(row, 4 * s + k)] += l[k];
            a[(row, 4 * next + k)] -= r[k];
        }
        row += 1;
        // ẍ(+) − ẍ(−) − ν ẋ = 0 with ẋ from the right.
        let (l2, r2) = (f2(h), f2(0.0));
        for k in 0..4 {
            a[(row, 4 * next + k)] += r2[k] - nu[knot] * r[k];
            a[(row, 4 * s + k)] -= l2[k];
        }
        row += 1;
    }
    if !cyclic {
        let (c2, c1) = (f2(0.0), f1(0.0));
        for k in 0..4 {
            a[(row, k)] = c2[k] - nu[0] * c1[k];
        }
        row += 1;
        let h = u[segs] - u[segs - 1];
        let (c2, c1) = (f2(h), f1(h));
        for k in 0..4 {
            a[(row, 4 * (segs - 1) + k)] = c2[k] + nu[m - 1] * c1[k];
        }
        row += 1;
    }
    assert_eq!(row, nn);
    let c = a.lu().solve(&b).expect("nu solve");
    let s = (0..segs).find(|&s| t <= u[s + 1]).unwrap_or(segs - 1);
    let basis = f(t - u[s]);
    Vector3::from_fn(|k, _| (0..4).map(|j| basis[j] * c[(4 * s + j, k)]).sum())
}

/// Variational subdivision by dense solves of the discrete E2 minimiser per round
/// (`common::dense_energy_matrix`, `common::dense_minimizer`); returns the polygon's times and
/// points (cyclic: times with the period's end).
fn reference_subdivision(
    rounds: u32,
    u: &[f64],
    p: &[Vector3<f64>],
    cyclic: bool,
) -> (Vec<f64>, Vec<Vector3<f64>>) {
    let mut times = u.to_vec();
    let mut pts = p.to_vec();
    for _ in 0..rounds {
        let k = times.len() - 1;
        let mut t2 = Vec::new();
        for i in 0..k {
            t2.push(times[i]);
            t2.push(0.5 * (times[i] + times[i + 1]));
        }
        t2.push(times[k]);
        let count = if cyclic { 2 * k } else { 2 * k + 1 };
        let mut vals = vec![0.0; count * 3];
        let mut fixed = vec![false; count];
        for (i, q) in pts.iter().enumerate() {
            vals[2 * i * 3..2 * i * 3 + 3].copy_from_slice(q.as_slice());
            fixed[2 * i] = true;
        }
        let d = dense_energy_matrix(&t2, cyclic, false);
        let out = dense_minimizer(&d, &fixed, &vals, 3);
        pts = (0..count)
            .map(|i| Vector3::new(out[3 * i], out[3 * i + 1], out[3 * i + 2]))
            .collect();
        times = t2;
    }
    (times, pts)
}

fn polyline_eval(times: &[f64], pts: &[Vector3<f64>], t: f64) -> Vector3<f64> {
    let n = pts.len();
    let i = (0..times.len() - 1)
        .find(|&i| t <= times[i + 1])
        .unwrap_or(times.len() - 2);
    let a = (t - times[i]) / (times[i + 1] - times[i]);
    pts[i % n] * (1.0 - a) + pts[(i + 1) % n] * a
}

// ---------------------------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------------------------

/// Six keys that only translate (identity rotations).
fn translational_keys() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let t = vec![
        [0.0, 0.0, 0.0],
        [1.5, 1.0, 0.2],
        [2.5, -0.5, 1.0],
        [4.0, 0.5, 0.4],
        [5.0, 2.0, -0.5],
        [6.5, 1.0, 0.0],
    ];
    (vec![[1.0, 0.0, 0.0, 0.0]; t.len()], t)
}

/// Five keys with moderate rotations (no medial-axis trouble).
fn rotating_keys() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let q = vec![
        quat([0.0, 0.0, 1.0], 0.0),
        quat([1.0, 0.2, 0.0], 0.8),
        quat([0.3, 1.0, 0.2], 1.3),
        quat([0.2, 0.1, 1.0], 1.0),
        quat([0.0, 1.0, 1.0], 0.4),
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

/// Seven keys with moderate rotations: enough control points for interior knots of every
/// B-spline degree.
fn rotating_keys7() -> (Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let (mut q, mut t) = rotating_keys();
    q.push(quat([1.0, 0.0, 0.5], 0.9));
    q.push(quat([0.2, 1.0, 0.0], 0.2));
    t.push([8.0, -1.0, 0.5]);
    t.push([9.5, 0.0, 1.0]);
    (q, t)
}

fn every_scheme(nk: usize) -> Vec<Scheme> {
    let mut v = vec![Scheme::Cubic];
    for degree in 1..=4 {
        for knots in [KnotKind::Uniform, KnotKind::ChordLength] {
            v.push(Scheme::BSpline { degree, knots });
        }
    }
    v.push(Scheme::Tension { tension: 0.7 });
    v.push(Scheme::Tension { tension: 6.0 });
    v.push(Scheme::Nu {
        nu: (0..nk).map(|i| [0.0, 3.0, 12.0, 0.5][i % 4]).collect(),
    });
    v.push(Scheme::Nu { nu: vec![5.0] });
    v.push(Scheme::Subdivision { rounds: 1 });
    v.push(Scheme::Subdivision { rounds: 4 });
    v
}

/// Chord-length (or uniform) control parameters over the key times, computed from the key
/// barycenters (the metric chord of two keys with equal rotations is their distance).
fn bspline_params(
    knots: KnotKind,
    key_times: &[f64],
    centers: &[Vector3<f64>],
    cyclic: bool,
) -> Vec<f64> {
    let m = centers.len();
    let steps = if cyclic { m } else { m - 1 };
    let (t0, t1) = (key_times[0], key_times[key_times.len() - 1]);
    let chords: Vec<f64> = (0..steps)
        .map(|i| (centers[(i + 1) % m] - centers[i]).norm())
        .collect();
    let total: f64 = chords.iter().sum();
    let mut acc = 0.0;
    (0..=steps)
        .map(|i| {
            let f = match knots {
                KnotKind::Uniform => i as f64 / steps as f64,
                KnotKind::ChordLength => {
                    let v = acc / total;
                    if i < steps {
                        acc += chords[i];
                    }
                    v
                }
            };
            if i == steps { t1 } else { t0 + (t1 - t0) * f }
        })
        .collect()
}

fn reference_path(
    scheme: &Scheme,
    key_times: &[f64],
    centers: &[Vector3<f64>],
    cyclic: bool,
    times: &[f64],
) -> Vec<Vector3<f64>> {
    let m = centers.len();
    match scheme {
        Scheme::Cubic => {
            let y: Vec<f64> = centers.iter().flat_map(|c| c.iter().copied()).collect();
            times
                .iter()
                .map(|&t| {
                    Vector3::from_column_slice(&reference_spline(key_times, &y, 3, cyclic, t))
                })
                .collect()
        }
        Scheme::BSpline { degree, knots } => {
            let u = bspline_params(*knots, key_times, centers, cyclic);
            times
                .iter()
                .map(|&t| reference_bspline(*degree, &u, centers, cyclic, t))
                .collect()
        }
        Scheme::Tension { tension } => times
            .iter()
            .map(|&t| reference_tension(*tension, key_times, centers, cyclic, t))
            .collect(),
        Scheme::Nu { nu } => {
            let nu: Vec<f64> = if nu.len() == 1 {
                vec![nu[0]; m]
            } else {
                nu.clone()
            };
            times
                .iter()
                .map(|&t| reference_nu(&nu, key_times, centers, cyclic, t))
                .collect()
        }
        Scheme::Subdivision { rounds } => {
            let (pt, pp) = reference_subdivision(*rounds, key_times, centers, cyclic);
            times.iter().map(|&t| polyline_eval(&pt, &pp, t)).collect()
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[test]
fn translational_keys_barycenter_is_the_euclidean_curve_of_every_scheme() {
    let body = l_body();
    let (q, t) = translational_keys();
    let centers: Vec<Vector3<f64>> = q
        .iter()
        .zip(&t)
        .map(|(q, t)| barycenter_world(&body, q, t))
        .collect();
    for cyclic in [false, true] {
        let key_times: Vec<f64> = if cyclic {
            vec![0.0, 1.0, 1.8, 3.0, 4.1, 5.0, 6.2]
        } else {
            vec![0.0, 1.0, 1.8, 3.0, 4.1, 5.0]
        };
        for scheme in every_scheme(q.len()) {
            let m = run(
                &body,
                &q,
                &t,
                Some(&key_times),
                &cmd(scheme.clone(), cyclic, Some(157)),
            );
            let got = barycenters(&body, &m);
            let want = reference_path(&scheme, &key_times, &centers, cyclic, m.times());
            let err = got
                .iter()
                .zip(&want)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            assert!(
                err <= 1e-9,
                "{scheme:?} cyclic {cyclic}: barycenter off by {err:e}"
            );
            // The rotation stays the keys' (constant) rotation.
            for qi in m.quaternions() {
                assert!(angle_between(qi, &q[0]) <= 1e-12);
            }
            let interpolating = !matches!(scheme, Scheme::BSpline { .. });
            if interpolating {
                assert!(m.report().keys_interpolated, "{scheme:?}");
            }
            assert_eq!(
                m.report().medial_axis_refinements + m.report().medial_axis_fallbacks,
                0
            );
        }
    }
}

#[test]
fn rotating_keys_barycenter_is_the_same_euclidean_curve() {
    // Lemma 8: the barycenter path of CMD is the scheme applied to the key barycenters,
    // whatever the rotations do.
    let body = l_body();
    let (q, t) = rotating_keys();
    let centers: Vec<Vector3<f64>> = q
        .iter()
        .zip(&t)
        .map(|(q, t)| barycenter_world(&body, q, t))
        .collect();
    let key_times = [0.0, 1.2, 2.0, 3.1, 4.0];
    for scheme in every_scheme(q.len()) {
        // Chord-length parameters measure the full metric chords, rotations included: skip
        // them here (the translational test covers them).
        if matches!(
            scheme,
            Scheme::BSpline {
                knots: KnotKind::ChordLength,
                ..
            }
        ) {
            continue;
        }
        let m = run(
            &body,
            &q,
            &t,
            Some(&key_times),
            &cmd(scheme.clone(), false, Some(121)),
        );
        let got = barycenters(&body, &m);
        let want = reference_path(&scheme, &key_times, &centers, false, m.times());
        let err = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(err <= 1e-9, "{scheme:?}: barycenter off by {err:e}");
    }
}

/// The k-th divided differences (times k!) of the output poses' 12-vectors (principal frame).
fn divided_differences(m: &Motion, k: usize) -> Vec<[f64; 12]> {
    let u = m.times();
    let mut dd: Vec<[f64; 12]> = m.principal_poses().iter().map(|p| p.to_vec12()).collect();
    let n = dd.len();
    for level in 1..=k {
        dd = (0..n - level)
            .map(|i| {
                let mut out = [0.0; 12];
                for c in 0..12 {
                    out[c] = level as f64 * (dd[i + 1][c] - dd[i][c]) / (u[i + level] - u[i]);
                }
                out
            })
            .collect();
    }
    dd
}

/// Largest first (`order = 1`) or second (`order = 2`) difference of a sequence of 12-vectors.
fn max_difference(seq: &[[f64; 12]], order: usize) -> f64 {
    let mut best = 0.0f64;
    for i in order..seq.len() {
        for c in 0..12 {
            let d = if order == 1 {
                seq[i][c] - seq[i - 1][c]
            } else {
                seq[i][c] - 2.0 * seq[i - 1][c] + seq[i - 2][c]
            };
            best = best.max(d.abs());
        }
    }
    best
}

/// Checks that `make(samples)` is C^k but not C^(k+1), from two spacings h and h/2:
/// - C^k: `k!·x[u_i..u_{i+k}]` is a weighted mean of `x⁽ᵏ⁾` over the stencil, so where `x⁽ᵏ⁾` is
///   continuous (and piecewise smooth) consecutive k-th differences differ by O(h); a jump of
///   `x⁽ᵏ⁾` would make them differ by O(1);
/// - not C^(k+1): a jump of `x⁽ᵏ⁺¹⁾` at a break point turns the (k+1)-th differences into a
///   ramp whose second differences stay O(1), where smooth parts give O(h²).
fn check_order(name: &str, k: usize, base: usize, make: &dyn Fn(usize) -> Motion) {
    let (a, b) = (make(base), make(2 * base - 1));
    let (ja, jb) = (
        max_difference(&divided_differences(&a, k), 1),
        max_difference(&divided_differences(&b, k), 1),
    );
    let (ka, kb) = (
        max_difference(&divided_differences(&a, k + 1), 2),
        max_difference(&divided_differences(&b, k + 1), 2),
    );
    eprintln!(
        "{name}: D^{k} first differences {ja:.3e} -> {jb:.3e}; D^{} second differences \
         {ka:.3e} -> {kb:.3e}",
        k + 1
    );
    assert!(
        jb <= 0.65 * ja,
        "{name}: D^{k} jumps do not shrink ({ja:e} -> {jb:e}): not C^{k}"
    );
    assert!(
        kb >= 0.6 * ka,
        "{name}: D^{} kinks shrink like a smooth curve's ({ka:e} -> {kb:e}): smoother than C^{k}",
        k + 1
    );
}

#[test]
fn continuity_orders_by_divided_differences() {
    let body = l_body();
    let (q, t) = rotating_keys7();
    let times = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let cases: Vec<(Scheme, usize)> = vec![
        (Scheme::Cubic, 2),
        (Scheme::Tension { tension: 1.5 }, 2),
        (
            Scheme::BSpline {
                degree: 1,
                knots: KnotKind::Uniform,
            },
            0,
        ),
        (
            Scheme::BSpline {
                degree: 2,
                knots: KnotKind::Uniform,
            },
            1,
        ),
        (
            Scheme::BSpline {
                degree: 3,
                knots: KnotKind::ChordLength,
            },
            2,
        ),
        (
            Scheme::BSpline {
                degree: 4,
                knots: KnotKind::Uniform,
            },
            3,
        ),
        (Scheme::Nu { nu: vec![4.0] }, 1),
    ];
    for (scheme, k) in cases {
        let name = format!("{scheme:?}");
        check_order(&name, k, 401, &|n| {
            let m = run(
                &body,
                &q,
                &t,
                Some(&times),
                &cmd(scheme.clone(), false, Some(n)),
            );
            assert_eq!(
                m.report().medial_axis_refinements + m.report().medial_axis_fallbacks,
                0
            );
            m
        });
    }
    // VMD with E3: the counterpart of quintic C⁴ splines. With chord-length times (the
    // default) the nodes are nearly evenly spaced; where the spacing jumps at a key the
    // discrete E3 approaches C⁴ more slowly (D⁴ jumps shrink like h^0.6 instead of h).
    check_order("VMD E3", 4, 201, &|n| {
        let mut o = SolveOptions {
            energy: EnergyKind::E3,
            sample_count: Some(n),
            ..Default::default()
        };
        o.optim.max_iterations = 2000;
        let m = run(&body, &q, &t, None, &o);
        assert!(m.report().converged);
        m
    });
    // VMD with E2 for comparison: C².
    check_order("VMD E2", 2, 201, &|n| {
        let o = SolveOptions {
            sample_count: Some(n),
            ..Default::default()
        };
        let m = run(&body, &q, &t, Some(&times), &o);
        assert!(m.report().converged);
        m
    });
}

/// Largest distance of the barycenter path from the polygon of the key barycenters.
fn distance_to_key_polygon(body: &Body, m: &Motion, centers: &[Vector3<f64>]) -> f64 {
    let seg_dist = |p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>| {
        let ab = b - a;
        let s = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        (p - (a + ab * s)).norm()
    };
    barycenters(body, m)
        .iter()
        .map(|p| {
            centers
                .windows(2)
                .map(|w| seg_dist(p, &w[0], &w[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn nu_zero_is_the_cubic_spline_and_large_nu_or_tension_approach_the_polygon() {
    let body = l_body();
    let (q, t) = rotating_keys();
    let times = [0.0, 1.0, 2.5, 3.0, 4.2];
    let centers: Vec<Vector3<f64>> = q
        .iter()
        .zip(&t)
        .map(|(q, t)| barycenter_world(&body, q, t))
        .collect();
    for cyclic in [false, true] {
        let times: Vec<f64> = if cyclic {
            vec![0.0, 1.0, 2.5, 3.0, 4.2, 5.5]
        } else {
            times.to_vec()
        };
        let cubic = run(
            &body,
            &q,
            &t,
            Some(&times),
            &cmd(Scheme::Cubic, cyclic, Some(97)),
        );
        for zero in [
            Scheme::Nu { nu: vec![] },
            Scheme::Nu { nu: vec![0.0] },
            Scheme::Nu { nu: vec![0.0; 5] },
            Scheme::Tension { tension: 0.0 },
        ] {
            let m = run(
                &body,
                &q,
                &t,
                Some(&times),
                &cmd(zero.clone(), cyclic, Some(97)),
            );
            for (a, b) in m.principal_poses().iter().zip(cubic.principal_poses()) {
                let d = (a.to_vec12().iter().zip(b.to_vec12().iter()))
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(
                    d <= 1e-12,
                    "{zero:?} cyclic {cyclic}: differs from the cubic by {d:e}"
                );
            }
        }
    }
    // Fig. 3.11: ν = 0, 12, 25, 50, 99 and beyond pull the motion onto the key polygon.
    let mut last = f64::INFINITY;
    for nu in [0.0, 12.0, 25.0, 50.0, 99.0, 1e3, 1e5] {
        let m = run(
            &body,
            &q,
            &t,
            Some(&times),
            &cmd(Scheme::Nu { nu: vec![nu] }, false, Some(201)),
        );
        let d = distance_to_key_polygon(&body, &m, &centers);
        eprintln!("ν = {nu}: distance to the key polygon {d:.3e}");
        assert!(d < last, "ν = {nu}: {d} not below {last}");
        last = d;
    }
    assert!(last < 1e-3, "ν = 1e5 still {last} from the polygon");
    let mut last = f64::INFINITY;
    for sigma in [0.0, 2.0, 10.0, 100.0, 1e4] {
        let m = run(
            &body,
            &q,
            &t,
            Some(&times),
            &cmd(Scheme::Tension { tension: sigma }, false, Some(201)),
        );
        let d = distance_to_key_polygon(&body, &m, &centers);
        eprintln!("σ = {sigma}: distance to the key polygon {d:.3e}");
        assert!(d < last, "σ = {sigma}: {d} not below {last}");
        last = d;
    }
    assert!(last < 1e-3, "σ = 1e4 still {last} from the polygon");
}

#[test]
fn subdivision_outputs_its_points_by_default() {
    let body = l_body();
    let (q, t) = rotating_keys();
    for cyclic in [false, true] {
        for rounds in [1u32, 3, 6] {
            let o = cmd(Scheme::Subdivision { rounds }, cyclic, None);
            let m = run(&body, &q, &t, None, &o);
            let intervals = if cyclic { 5 } else { 4 };
            let steps = 1usize << rounds;
            assert_eq!(m.pose_count(), steps * intervals + usize::from(!cyclic));
            for (k, &i) in m.key_indices().iter().enumerate() {
                assert_eq!(i, k * steps);
                assert!(angle_between(&m.quaternions()[i], &q[k]) <= 1e-12);
                assert!((Vector3::from(m.translations()[i]) - Vector3::from(t[k])).norm() <= 1e-12);
            }
            assert!(m.report().keys_interpolated);
        }
    }
    // An explicit count samples the polygon.
    let m = run(
        &body,
        &q,
        &t,
        None,
        &cmd(Scheme::Subdivision { rounds: 3 }, false, Some(50)),
    );
    assert_eq!(m.pose_count(), 50);
}

#[test]
fn vmd_from_every_start_interpolates_and_reaches_the_same_motion() {
    // VMD always interpolates: also from an approximating B-spline start its keys are fixed
    // nodes, and every start converges to the same E2 minimiser here.
    let body = l_body();
    let (q, t) = rotating_keys7();
    let mut o = SolveOptions {
        sample_count: Some(241),
        ..Default::default()
    };
    o.optim.tolerance = 1e-10;
    o.optim.max_iterations = 1000;
    let reference = run(&body, &q, &t, None, &o);
    assert!(reference.report().converged);
    for scheme in every_scheme(q.len()) {
        let mut os = o.clone();
        os.scheme = scheme.clone();
        let m = run(&body, &q, &t, None, &os);
        let r = m.report();
        assert!(
            r.converged,
            "{scheme:?}: not converged, residual {:e}",
            r.residual
        );
        assert!(r.keys_interpolated, "{scheme:?}");
        for (k, &i) in m.key_indices().iter().enumerate() {
            assert!(
                angle_between(&m.quaternions()[i], &q[k]) <= 1e-9,
                "{scheme:?} key {k}"
            );
            assert!((Vector3::from(m.translations()[i]) - Vector3::from(t[k])).norm() <= 1e-9);
        }
        let e = (r.energy_final - reference.report().energy_final).abs();
        assert!(
            e <= 1e-8 * reference.report().energy_final,
            "{scheme:?}: energy differs by {e:e}"
        );
        let d = m
            .quaternions()
            .iter()
            .zip(reference.quaternions())
            .map(|(a, b)| angle_between(a, b))
            .fold(0.0, f64::max);
        assert!(d <= 1e-6, "{scheme:?}: rotations differ by {d:e} rad");
        // The CMD of an approximating scheme does not interpolate.
        let mut oc = os.clone();
        oc.method = Method::Cmd;
        let c = run(&body, &q, &t, None, &oc);
        let approximating = matches!(scheme, Scheme::BSpline { degree, .. } if degree > 1);
        if approximating {
            assert!(!c.report().keys_interpolated, "{scheme:?}");
        } else if !matches!(scheme, Scheme::BSpline { .. }) {
            assert!(c.report().keys_interpolated, "{scheme:?}");
        }
    }
}

#[test]
fn e3_barycenter_is_the_discrete_e3_minimiser() {
    // The barycenter decouples for E3 as for E2 (Thm. 6): its path is the discrete E3
    // minimiser through the key barycenters (independent dense solve). Few nodes: the E3
    // system's condition number grows like n⁶, and both solves carry errors of that size.
    let body = l_body();
    let (q, t) = rotating_keys();
    for cyclic in [false, true] {
        let mut o = SolveOptions {
            energy: EnergyKind::E3,
            cyclic,
            sample_count: Some(if cyclic { 40 } else { 41 }),
            ..Default::default()
        };
        o.optim.max_iterations = 1000;
        let m = run(&body, &q, &t, None, &o);
        assert!(m.report().converged);
        let mut u = m.times().to_vec();
        if cyclic {
            u.push(m.period_end().unwrap());
        }
        let d = dense_e3_matrix(&u, cyclic);
        let n = m.pose_count();
        let mut fixed = vec![false; n];
        let got: Vec<f64> = barycenters(&body, &m)
            .iter()
            .flat_map(|c| c.iter().copied())
            .collect();
        let mut vals = vec![0.0; n * 3];
        for &i in m.key_indices() {
            fixed[i] = true;
            vals[i * 3..i * 3 + 3].copy_from_slice(&got[i * 3..i * 3 + 3]);
        }
        let want = dense_minimizer(&d, &fixed, &vals, 3);
        let err = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-9, "cyclic {cyclic}: barycenter off by {err:e}");
    }
}

#[test]
fn small_and_degenerate_inputs_never_fail_internally() {
    // Every scheme, open and cyclic, with 2 and 3 keys, every energy, CMD and VMD: a motion
    // or an invalid-argument error, never an internal one.
    let body = l_body();
    let (q, t) = rotating_keys();
    let energies = [
        EnergyKind::E1,
        EnergyKind::E2,
        EnergyKind::Tension(1.0),
        EnergyKind::E3,
        EnergyKind::Smoothing(10.0),
    ];
    for nk in [2usize, 3] {
        for cyclic in [false, true] {
            for scheme in every_scheme(nk) {
                for energy in energies {
                    for method in [Method::Cmd, Method::Vmd] {
                        for samples in [None, Some(if cyclic { 2 * nk } else { 2 * nk - 1 })] {
                            let o = SolveOptions {
                                method,
                                energy,
                                cyclic,
                                scheme: scheme.clone(),
                                sample_count: samples,
                                ..Default::default()
                            };
                            match solve(&body, &q[..nk], &t[..nk], None, &o, &mut |_| true) {
                                Ok(m) => {
                                    for qi in m.quaternions() {
                                        let n: f64 = qi.iter().map(|c| c * c).sum::<f64>().sqrt();
                                        assert!((n - 1.0).abs() <= 1e-12);
                                    }
                                }
                                Err(e) => assert_eq!(
                                    e.kind,
                                    varmotion::ErrorKind::InvalidArgument,
                                    "{scheme:?} {energy:?} {method:?} cyclic {cyclic} keys {nk} \
                                     samples {samples:?}: {}",
                                    e.message
                                ),
                            }
                        }
                    }
                }
            }
        }
    }
}
