//! Variational curve design in the presence of obstacles (VCDPO, thesis sect. 6.1, Alg. 6):
//! energy-minimizing point paths through key points that keep a clearance from the scene.
//!
//! # Algorithm
//!
//! 1. The unconstrained discrete minimiser (a banded solve) is the start. When every node
//!    keeps the clearance and the C² cubic interpolant through the nodes is certified to keep
//!    it too (below), it is the answer (`initializer = Unconstrained`, no barrier iteration):
//!    far from obstacles VCDPO is exactly the unconstrained spline.
//! 2. Otherwise the key intervals whose unconstrained piece comes closer than the clearance
//!    start from the geodesic in free space (Alg. 6 step 2: [`GeodesicField`] by fast
//!    sweeping on a [`DistanceField`] grid with blocked nodes, back-traced from the next key,
//!    string-pulled and resampled to the interval's nodes); the others keep the unconstrained
//!    piece. The initial curve thereby fixes the combinatorial type (Fig. 6.4): it goes the
//!    shorter way around each obstacle.
//! 3. The curve is lifted onto the barrier surface [`BarrierPoints`] with the largest blend
//!    radius `ρ₀` and optimised there by Alg. 4 ([`minimize`]); `ρ` is halved after each round
//!    of at most [`ROUND_ITERATIONS`] iterations until it is below [`RHO_END`] of the scene
//!    scale, where a last round runs to the caller's tolerance (steps 4–6).
//! 4. Between the nodes the C² cubic interpolant is checked by conservative advancement with
//!    the exact point distance (1-Lipschitz) and a bound on the cubic's displacement from its
//!    Taylor coefficients; where it fails, the last round is repeated with the clearance
//!    padded by twice the deficit (at most [`PAD_ROUNDS`] times).
//!
//! The result's nodes keep `distance ≥ clearance` (the projection aims 1e-12 of the scale
//! above it) and, when `certified`, so does the whole interpolant.

use std::time::Instant;

use super::barrier::{BarrierPoints, BarrierStats};
use super::field::{DistanceField, GeodesicField};
use super::geom::V3;
use super::scene::Scene;
use crate::curves::CubicSpline;
use crate::error::{Error, ErrorKind, Result, try_vec};
use crate::optimize::{EnergyOperator, IterationInfo, OptimOptions, minimize};

/// Iteration limit of each intermediate blend-radius round.
pub const ROUND_ITERATIONS: usize = 12;
/// Factor by which the blend radius shrinks after each round.
pub const RHO_FACTOR: f64 = 0.1;
/// A next blend radius within this factor of the last one is the last one: a round at,
/// say, `2.5 ρ_end` followed by one at `ρ_end` costs a round for nothing (measured on the
/// full-shape benchmark, 0.25 r … 1e-6 r: 70 → 65 iterations, the same E2 to 7 digits over
/// 5 jittered key sets; VMDPO I's rounds end exactly at its last radius and do not change).
pub(crate) const RHO_SNAP: f64 = 5.0;
/// Relative energy decrease over 5 iterations at which the last round stops: its points in
/// contact sit in a bend of radius `RHO_END · scale`, where the tangential residual stalls
/// (about 1e-6) while the energy no longer changes in its 12th digit.
pub const FINAL_ENERGY_TOLERANCE: f64 = 1e-12;
/// The last blend radius, relative to the scene scale.
pub const RHO_END: f64 = 1e-9;
/// The first blend radius, relative to the scene scale.
pub const RHO_START: f64 = 0.1;
/// How many times the clearance is padded when the interpolant is not certified.
pub const PAD_ROUNDS: usize = 3;
/// Largest deficit repaired by padding, relative to the clearance or the mean node spacing
/// (whichever is larger).
pub const MAX_PAD: f64 = 0.1;
/// Default cells along the longest axis of the grid for geodesic initial curves.
pub const DEFAULT_FIELD_RESOLUTION: usize = 64;
/// Largest bisection depth of the interpolant certification per node interval.
const CERTIFY_DEPTH: usize = 24;
/// Most point queries the certification spends on one node interval (a piece that glides
/// along the clearance offset could otherwise bisect to depth 24 all along: 2^24 queries).
const CERTIFY_QUERIES: usize = 4096;

/// How the optimised curve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PathInitializer {
    /// The unconstrained spline kept the clearance: nothing to optimise.
    #[default]
    Unconstrained,
    /// Geodesics in free space for the colliding key intervals, the spline elsewhere.
    Geodesic,
}

/// Settings of the obstacle-avoiding point path.
#[derive(Debug, Clone, Copy)]
pub struct PathOptions {
    /// Distance to keep from every obstacle (≥ 0).
    pub clearance: f64,
    /// Iteration limit and tolerance of the last round (earlier rounds stop at
    /// [`ROUND_ITERATIONS`] or a relative residual of `1e-6`).
    pub optim: OptimOptions,
    /// Cells along the longest axis of the geodesic grid (4–256).
    pub field_resolution: usize,
}

impl Default for PathOptions {
    fn default() -> Self {
        PathOptions {
            clearance: 0.0,
            optim: OptimOptions::default(),
            field_resolution: DEFAULT_FIELD_RESOLUTION,
        }
    }
}

/// What an obstacle-avoiding path computation did.
#[derive(Debug, Clone, Default)]
pub struct PathReport {
    /// How the curve started.
    pub initializer: PathInitializer,
    /// Key intervals started from a geodesic.
    pub geodesic_intervals: usize,
    /// Blend-radius rounds run (0 when the unconstrained spline was kept).
    pub rounds: usize,
    /// Optimiser iterations over all rounds.
    pub iterations: usize,
    /// Whether the last round met its tolerance (true when nothing was optimised).
    pub converged: bool,
    /// The last blend radius (0 when nothing was optimised).
    pub blend_radius: f64,
    /// Clearance padding added for the interpolant (0 if none was needed).
    pub padding: f64,
    /// Energy of the unconstrained discrete minimiser (a lower bound), unit time.
    pub energy_unconstrained: f64,
    /// Energy of the result (3-D part), unit time.
    pub energy_final: f64,
    /// Smallest exact point–scene distance over the nodes.
    pub min_node_distance: f64,
    /// Whether the cubic interpolant through the nodes keeps the clearance everywhere.
    pub certified: bool,
    /// A certified lower bound of the point–scene distance along the interpolant (`−∞` when
    /// not certified; `+∞` without obstacles).
    pub certified_distance: f64,
    /// Exact point-distance queries, in the optimiser and the checks.
    pub exact_queries: usize,
    /// Points decided by the distance field.
    pub field_decisions: usize,
    /// Seconds of distance work (queries, the grid, the geodesics).
    pub distance_seconds: f64,
    /// Seconds in total.
    pub seconds: f64,
}

/// The problem: nodes at `times` (cyclic: with the period's end appended), `fixed` nodes
/// (the keys) held, energy `op` (unit time).
pub(crate) struct PathProblem<'a> {
    pub scene: &'a Scene,
    pub op: &'a EnergyOperator,
    pub fixed: &'a [bool],
    pub times: &'a [f64],
    pub key_nodes: &'a [usize],
    pub cyclic: bool,
    /// The grid's cap is raised to at least this plus four cells
    /// ([`DistanceField::build_capped`]; 0: the default cap), so that a later stage can
    /// reuse the field (the full shape: the clearance plus 1.5 body radii).
    pub field_cap_margin: f64,
}

/// Smallest exact distance of the nodes, with a cut-off.
fn node_distances(scene: &Scene, x: &[f64], cutoff: f64, report: &mut PathReport) -> Vec<f64> {
    let start = Instant::now();
    let out = x
        .chunks_exact(3)
        .map(|p| {
            report.exact_queries += 1;
            scene
                .point_distance(&V3::new(p[0], p[1], p[2]), cutoff)
                .distance
        })
        .collect();
    report.distance_seconds += start.elapsed().as_secs_f64();
    out
}

/// Outcome of certifying a point path's interpolant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathCertificate {
    /// Whether the whole interpolant keeps `clearance`.
    pub certified: bool,
    /// Certified lower bound of the distance (valid when `certified`).
    pub lower_bound: f64,
    /// The largest shortfall `clearance − bound` over the pieces that failed (0 if none).
    pub deficit: f64,
    /// A sample found below the clearance (refutes).
    pub violated: bool,
    /// Exact queries made.
    pub queries: usize,
}

/// Certifies that the C² cubic spline through the nodes `x` (3 numbers each) at `times`
/// (natural, or periodic with the period's end appended) keeps `clearance` from the scene:
/// on every piece `[τa, τb]` of a node interval, `d(p(τa)) − sup |p(τ) − p(τa)| ≥ clearance`
/// with the sup bounded by `|p′(τa)| δ + |p″(τa)/2| δ² + |p‴/6| δ³` (`δ = τb − τa`; the cubic's
/// Taylor expansion) and `d` 1-Lipschitz; pieces that fail are bisected up to depth 24.
pub fn certify_point_path(
    scene: &Scene,
    x: &[f64],
    times: &[f64],
    cyclic: bool,
    clearance: f64,
) -> Result<PathCertificate> {
    let mut cert = PathCertificate {
        certified: true,
        lower_bound: f64::INFINITY,
        deficit: 0.0,
        violated: false,
        queries: 0,
    };
    if scene.is_empty() {
        return Ok(cert);
    }
    let spline = if cyclic {
        CubicSpline::periodic(times, x, 3)?
    } else {
        CubicSpline::natural(times, x, 3)?
    };
    for i in 0..spline.interval_count() {
        let (u0, u1) = spline.interval(i);
        let c: Vec<[f64; 4]> = (0..3).map(|k| spline.taylor(i, k)).collect();
        let eval = |tau: f64| -> (V3, f64, f64, f64) {
            let mut p = V3::zeros();
            let mut v = V3::zeros();
            let mut a = V3::zeros();
            let mut j = V3::zeros();
            for k in 0..3 {
                let [c0, c1, c2, c3] = c[k];
                p[k] = c0 + tau * (c1 + tau * (c2 + tau * c3));
                v[k] = c1 + tau * (2.0 * c2 + 3.0 * tau * c3);
                a[k] = c2 + 3.0 * c3 * tau;
                j[k] = c3;
            }
            (p, v.norm(), a.norm(), j.norm())
        };
        let interval_start = cert.queries;
        let mut stack = vec![(0.0, u1 - u0, 0usize)];
        while let Some((ta, tb, depth)) = stack.pop() {
            let (p, v, a, j) = eval(ta);
            let dl = tb - ta;
            // Rounding slack of evaluating the cubic.
            let slack = 1e-14 * (1.0 + p.amax()) + f64::EPSILON * (v * dl + a * dl * dl);
            let bound = v * dl + a * dl * dl + j * dl * dl * dl + slack;
            cert.queries += 1;
            let d = scene.point_distance(&p, clearance + bound).distance;
            if !(d.is_finite() && bound.is_finite()) {
                // Fail closed: a non-finite distance or bound proves nothing, and bisecting
                // it would never end.
                cert.certified = false;
                cert.deficit = f64::INFINITY;
                break;
            }
            if d < clearance {
                cert.violated = true;
                cert.certified = false;
                cert.deficit = cert.deficit.max(clearance - d);
                continue;
            }
            if d - bound >= clearance {
                cert.lower_bound = cert.lower_bound.min(d - bound);
                continue;
            }
            if depth >= CERTIFY_DEPTH || cert.queries - interval_start >= CERTIFY_QUERIES {
                // Undecided within the bisection depth or the interval's query budget.
                cert.certified = false;
                cert.deficit = cert.deficit.max(clearance - (d - bound));
                continue;
            }
            let mid = 0.5 * (ta + tb);
            stack.push((mid, tb, depth + 1));
            stack.push((ta, mid, depth + 1));
        }
    }
    if !cert.certified {
        cert.lower_bound = f64::NEG_INFINITY;
    }
    Ok(cert)
}

/// The optimiser settings of one blend-radius round of a barrier method (VCDPO, VMDPO II):
/// intermediate rounds stop at [`ROUND_ITERATIONS`] or a relative residual of 1e-6; the last
/// one runs to the caller's limits, also stopping at [`FINAL_ENERGY_TOLERANCE`].
pub(crate) fn round_options(optim: &OptimOptions, last: bool) -> OptimOptions {
    if last {
        OptimOptions {
            energy_tolerance: optim.energy_tolerance.max(FINAL_ENERGY_TOLERANCE),
            ..*optim
        }
    } else {
        OptimOptions {
            max_iterations: ROUND_ITERATIONS.min(optim.max_iterations),
            tolerance: optim.tolerance.max(1e-6),
            ..*optim
        }
    }
}

/// The next blend radius: [`RHO_FACTOR`] times `rho`, snapped to `end` once it is within
/// [`RHO_SNAP`] of it.
pub(crate) fn next_blend_radius(rho: f64, end: f64) -> f64 {
    let next = rho * RHO_FACTOR;
    if next <= end * RHO_SNAP { end } else { next }
}

/// Length scale of a node set: the diagonal of its bounding box (at least `floor`).
fn scale_of(x: &[f64], floor: f64) -> f64 {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for p in x.chunks_exact(3) {
        let v = V3::new(p[0], p[1], p[2]);
        lo = lo.inf(&v);
        hi = hi.sup(&v);
    }
    (hi - lo).norm().max(floor)
}

/// Replaces the nodes of every key interval whose unconstrained nodes (`dist`) come closer
/// than `c` by the geodesic in free space on `field` between its keys; returns the number of
/// such intervals. The geodesic fields (one per source key) are computed first, on up to
/// [`super::full_shape::distance_threads`] threads (each the same on any thread); errors are
/// reported in the order of the intervals, as when computed one after the other.
#[allow(clippy::too_many_arguments)]
fn geodesic_starts(
    field: &DistanceField,
    keys: &[V3],
    key_nodes: &[usize],
    dist: &[f64],
    c: f64,
    n: usize,
    cyclic: bool,
    x: &mut [f64],
) -> Result<usize> {
    let nkeys = keys.len();
    let intervals = if cyclic { nkeys } else { nkeys - 1 };
    // The colliding intervals with their (source, from) keys: the geodesic from the
    // interval's first key when it is computed already, else from its second key.
    let mut planned = vec![false; nkeys];
    let mut plan = Vec::new();
    for iv in 0..intervals {
        let (a, b) = (
            key_nodes[iv],
            if iv + 1 < nkeys { key_nodes[iv + 1] } else { n },
        );
        if !(a..=b).any(|node| dist[node % n] < c) {
            continue;
        }
        let target = (iv + 1) % nkeys;
        let (source, from) = if planned[iv] {
            (iv, target)
        } else {
            (target, iv)
        };
        planned[source] = true;
        plan.push((iv, a, b, target, source, from));
    }
    let sources: Vec<usize> = (0..nkeys).filter(|&k| planned[k]).collect();
    let compute = |k: usize| GeodesicField::compute(field, &keys[k]);
    let threads = super::full_shape::distance_threads()
        .min(sources.len())
        .max(1);
    let mut computed: Vec<Option<Result<GeodesicField>>> = (0..nkeys).map(|_| None).collect();
    if threads <= 1 {
        for &k in &sources {
            computed[k] = Some(compute(k));
        }
    } else {
        // Thread `t` computes the sources `t, t + threads, …` of the list.
        let parts: Vec<Vec<(usize, Result<GeodesicField>)>> = std::thread::scope(|sc| {
            let compute = &compute;
            let sources = &sources;
            let mine = move |t: usize| -> Vec<(usize, Result<GeodesicField>)> {
                sources
                    .iter()
                    .skip(t)
                    .step_by(threads)
                    .map(|&k| (k, compute(k)))
                    .collect()
            };
            let handles: Vec<_> = (1..threads).map(|t| sc.spawn(move || mine(t))).collect();
            let mut parts = vec![mine(0)];
            for h in handles {
                parts.push(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
            }
            parts
        });
        for (k, g) in parts.into_iter().flatten() {
            computed[k] = Some(g);
        }
    }
    let mut geodesics: Vec<Option<GeodesicField>> = (0..nkeys).map(|_| None).collect();
    let mut out = x.to_vec();
    for &(iv, a, b, target, source, from) in &plan {
        if let Some(g) = computed[source].take() {
            geodesics[source] = Some(g.map_err(|e| {
                Error::new(
                    e.kind,
                    format!("initial curve from key {source}: {}", e.message),
                )
            })?);
        }
        let geo = geodesics[source]
            .as_ref()
            .ok_or_else(|| Error::internal("initial curve: a geodesic was not computed"))?;
        let mut path = geo.path(&keys[from], b - a + 1).map_err(|e| {
            Error::new(
                e.kind,
                format!(
                    "no path between key {iv} and key {target} keeps the clearance {c}: {}",
                    e.message,
                    c = crate::error::num(c)
                ),
            )
        })?;
        if source == target {
            path.reverse();
        }
        for (k, node) in (a + 1..b).enumerate() {
            let p = path[k + 1];
            out[3 * node..3 * node + 3].copy_from_slice(p.as_slice());
        }
    }
    let count = plan.len();
    x.copy_from_slice(&out);
    Ok(count)
}

/// Computes the obstacle-avoiding path: `x` (3 numbers per node) holds the key points at the
/// fixed nodes on entry (other nodes are overwritten) and the result on return. Returns the
/// report and the distance field of the geodesic starts (`None` when the unconstrained
/// spline was kept), built with `problem.field_cap_margin`.
pub(crate) fn optimize_path(
    problem: &PathProblem,
    opts: &PathOptions,
    x: &mut [f64],
    progress: &mut dyn FnMut(&IterationInfo, f64) -> bool,
) -> Result<(PathReport, Option<DistanceField>)> {
    let start = Instant::now();
    let PathProblem {
        scene,
        op,
        fixed,
        times,
        key_nodes,
        cyclic,
        field_cap_margin,
    } = *problem;
    let n = op.nodes();
    let c = opts.clearance;
    let mut report = PathReport {
        converged: true,
        ..Default::default()
    };
    crate::optimize::unconstrained_minimizer(op, fixed, x, 3)?;
    report.energy_unconstrained = op.energy(x, &[1.0; 3]);
    report.energy_final = report.energy_unconstrained;
    if scene.is_empty() {
        report.min_node_distance = f64::INFINITY;
        report.certified = true;
        report.certified_distance = f64::INFINITY;
        report.seconds = start.elapsed().as_secs_f64();
        return Ok((report, None));
    }
    let keys: Vec<V3> = key_nodes
        .iter()
        .map(|&k| V3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]))
        .collect();
    let scale = scale_of(x, c.max(1e-300));
    let dist = node_distances(scene, x, f64::INFINITY, &mut report);
    let clear_nodes = dist.iter().all(|&d| d >= c);
    if clear_nodes {
        let t0 = Instant::now();
        let cert = certify_point_path(scene, x, times, cyclic, c)?;
        report.exact_queries += cert.queries;
        report.distance_seconds += t0.elapsed().as_secs_f64();
        if cert.certified {
            report.min_node_distance = dist.iter().copied().fold(f64::INFINITY, f64::min);
            report.certified = true;
            report.certified_distance = cert.lower_bound;
            report.seconds = start.elapsed().as_secs_f64();
            return Ok((report, None));
        }
    }

    // Step 2: geodesic starts for the key intervals that collide. The grid blocks nodes
    // closer than `c + pad` with `pad ≥` its error bound, so the traced curves keep `c`
    // exactly and need no projection; if that closes a passage (or blocks a key), the grid
    // is rebuilt without the pad (the barrier projection then places the few points within
    // the error bound).
    report.initializer = PathInitializer::Geodesic;
    let t_field = Instant::now();
    let unit = {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for k in &keys {
            lo = lo.inf(k);
            hi = hi.sup(k);
        }
        for id in 0..scene.len() {
            if let Some(o) = scene.obstacle(id as u32) {
                let (a, b) = o.aabb();
                lo = lo.inf(&a);
                hi = hi.sup(&b);
            }
        }
        ((hi - lo).max() + 2.0 * c) / (opts.field_resolution.max(5) - 4) as f64
    };
    let mut starts = None;
    let mut last_err = None;
    for pad in [1.2 * unit, 0.0] {
        let field = DistanceField::build_capped(
            scene,
            c,
            pad,
            opts.field_resolution,
            &keys,
            field_cap_margin,
        )?;
        let pad_ok = pad >= field.error_bound() || pad == 0.0;
        if !pad_ok {
            continue;
        }
        match geodesic_starts(&field, &keys, key_nodes, &dist, c, n, cyclic, x) {
            Ok(count) => {
                report.geodesic_intervals = count;
                starts = Some(field);
                break;
            }
            Err(e) if e.kind == ErrorKind::Infeasible => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    let Some(field) = starts else {
        return Err(last_err.unwrap_or_else(|| Error::internal("no geodesic start")));
    };
    report.distance_seconds += t_field.elapsed().as_secs_f64();

    // Steps 3–6: the barrier surface with shrinking blend radius.
    let mut x4 = try_vec(n * 4, 0.0, "barrier path")?;
    for i in 0..n {
        x4[4 * i..4 * i + 3].copy_from_slice(&x[3 * i..3 * i + 3]);
    }
    let rho_end = RHO_END * scale;
    let mut rho = RHO_START * scale;
    let mut clearance = c;
    let mut stats = BarrierStats::default();
    let mut pad_rounds = 0;
    loop {
        let last = rho <= rho_end;
        debug_assert!(rho >= rho_end);
        let manifold = BarrierPoints::new(scene, Some(&field), clearance, rho, scale);
        // Onto this round's surface: fixed nodes lifted, free ones projected.
        for i in 0..n {
            let y: [f64; 4] = x4[4 * i..4 * i + 4].try_into().expect("4 numbers");
            let out = &mut x4[4 * i..4 * i + 4];
            if fixed[i] {
                out[3] = manifold.lift(&V3::new(y[0], y[1], y[2]));
            } else {
                use crate::optimize::Manifold;
                manifold.project(&y, out).map_err(|f| {
                    Error::new(
                        ErrorKind::Infeasible,
                        format!(
                            "node {i} of the initial curve cannot be placed outside the \
                             obstacles' clearance offset (offset distance {})",
                            f.margin
                        ),
                    )
                })?;
            }
        }
        let round_opts = round_options(&opts.optim, last);
        let done = report.iterations;
        let mut cb = |info: &IterationInfo| {
            progress(
                &IterationInfo {
                    iteration: done + info.iteration,
                    ..*info
                },
                rho,
            )
        };
        let r = minimize(&manifold, op, fixed, &mut x4, &round_opts, &mut cb)?;
        let s = manifold.stats();
        stats.exact_queries += s.exact_queries;
        stats.field_decisions += s.field_decisions;
        stats.distance_seconds += s.distance_seconds;
        report.iterations += r.iterations;
        report.rounds += 1;
        report.converged = r.converged;
        report.blend_radius = rho;
        if !last {
            rho = next_blend_radius(rho, rho_end);
            continue;
        }
        for i in 0..n {
            x[3 * i..3 * i + 3].copy_from_slice(&x4[4 * i..4 * i + 3]);
        }
        let t0 = Instant::now();
        let cert = certify_point_path(scene, x, times, cyclic, c)?;
        report.exact_queries += cert.queries;
        report.distance_seconds += t0.elapsed().as_secs_f64();
        report.certified = cert.certified;
        report.certified_distance = cert.lower_bound;
        // Padding helps where the interpolant sags a little below the clearance between
        // nodes on the offset; a large deficit means the curve passes an obstacle.
        let spacing = x
            .chunks_exact(3)
            .zip(x.chunks_exact(3).skip(1))
            .map(|(a, b)| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .sum::<f64>()
            / (n.max(2) - 1) as f64;
        if cert.certified
            || pad_rounds >= PAD_ROUNDS
            || cert.deficit > MAX_PAD * c.max(spacing).max(scale * 1e-3)
        {
            break;
        }
        pad_rounds += 1;
        clearance += 2.0 * cert.deficit + 1e-9 * scale;
        report.padding = clearance - c;
    }
    report.exact_queries += stats.exact_queries;
    report.field_decisions += stats.field_decisions;
    report.distance_seconds += stats.distance_seconds;
    let dist = node_distances(scene, x, f64::INFINITY, &mut report);
    report.min_node_distance = dist.iter().copied().fold(f64::INFINITY, f64::min);
    report.energy_final = op.energy(x, &[1.0; 3]);
    report.seconds = start.elapsed().as_secs_f64();
    Ok((report, Some(field)))
}

/// An obstacle-avoiding point curve (see [`curve_among_obstacles`]).
#[derive(Debug, Clone)]
pub struct PointCurve {
    /// Node times (cyclic: without the period's end).
    pub times: Vec<f64>,
    /// For cyclic curves the time at which the curve is back at its first point.
    pub period_end: Option<f64>,
    /// Node points.
    pub points: Vec<[f64; 3]>,
    /// Index of every key point among the nodes.
    pub key_indices: Vec<usize>,
    /// What the computation did; energies in the caller's time unit.
    pub report: PathReport,
}

impl PointCurve {
    /// The C² cubic spline through the points at their times (natural; periodic for cyclic
    /// curves): the curve the certificate covers ([`PathReport::certified`]).
    ///
    /// Errors: [`ErrorKind::InvalidArgument`] for a curve whose fields were edited into
    /// something that has no spline (fewer than two points, times not increasing).
    pub fn interpolant(&self) -> Result<PathInterpolant> {
        let values: Vec<f64> = self.points.iter().flatten().copied().collect();
        let spline = match self.period_end {
            Some(end) => {
                let mut knots = self.times.clone();
                knots.push(end);
                CubicSpline::periodic(&knots, &values, 3)?
            }
            None => CubicSpline::natural(&self.times, &values, 3)?,
        };
        Ok(PathInterpolant {
            spline,
            cyclic: self.period_end.is_some(),
        })
    }
}

/// The C² interpolant of a [`PointCurve`] ([`PointCurve::interpolant`]).
#[derive(Debug, Clone)]
pub struct PathInterpolant {
    spline: CubicSpline,
    cyclic: bool,
}

impl PathInterpolant {
    /// The point at time `t`. Open curves reject `t` outside their time range; cyclic ones
    /// wrap `t` modulo the period. Hits every point of the curve at its time.
    pub fn sample(&self, t: f64) -> Result<[f64; 3]> {
        if !t.is_finite() {
            return Err(Error::invalid(format!(
                "t = {t} is not finite",
                t = crate::error::num(t)
            )));
        }
        let (t0, t1) = self.spline.range();
        if !self.cyclic && (t < t0 || t > t1) {
            return Err(Error::invalid(format!(
                "t = {t} is outside the path's time range [{t0}, {t1}]",
                t = crate::error::num(t),
                t0 = crate::error::num(t0),
                t1 = crate::error::num(t1)
            )));
        }
        let mut out = [0.0; 3];
        self.spline.eval(t, &mut out);
        Ok(out)
    }

    /// The time range: the first point's time and the last one's (cyclic: the period's end).
    pub fn time_range(&self) -> (f64, f64) {
        self.spline.range()
    }
}

/// VCDPO (Alg. 6): the polyline of `sample_count` nodes (default 50 steps per key interval)
/// through the key `points` at `times` (open: one per point, strictly increasing; cyclic: one
/// more, when the curve is back at point 0; `None`: chord length from 0) minimising `energy`
/// (E1, E2, tension or E3) among the scene's obstacles with `opts.clearance`. Returns the
/// nodes; the C² cubic spline through them is certified to keep the clearance when
/// `report.certified`.
///
/// Errors: [`ErrorKind::InvalidArgument`] (fewer points than the energy needs, non-finite or
/// too large coordinates, bad times, a negative or non-finite clearance, the smoothing
/// energy), [`ErrorKind::KeyCollision`] (a key point closer than the clearance, naming it and
/// the obstacle), [`ErrorKind::Infeasible`] (no path keeps the clearance between two keys),
/// [`ErrorKind::Cancelled`], [`ErrorKind::Limit`].
#[allow(clippy::too_many_arguments)]
pub fn curve_among_obstacles(
    scene: &Scene,
    points: &[[f64; 3]],
    times: Option<&[f64]>,
    energy: crate::optimize::EnergyKind,
    cyclic: bool,
    sample_count: Option<usize>,
    opts: &PathOptions,
    progress: &mut dyn FnMut(&IterationInfo, f64) -> bool,
) -> Result<PointCurve> {
    use crate::motion::discretize::{MAX_COORDINATE, layout, unit_times};
    use crate::optimize::EnergyKind;
    let start = Instant::now();
    let c = opts.clearance;
    super::check::check_clearance(c)?;
    crate::motion::validate_energy(energy)?;
    if let EnergyKind::Smoothing(_) = energy {
        return Err(Error::invalid(
            "the smoothing energy has soft keys; obstacle-avoiding curves interpolate their \
             points (use E1, E2, tension or E3)",
        ));
    }
    let nk = points.len();
    let needed = energy.required_fixed(cyclic).max(2);
    if nk < needed {
        return Err(Error::invalid(format!(
            "{nk} points are too few: this curve needs at least {needed}"
        )));
    }
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|v| v.is_finite() && v.abs() <= MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "points[{i}] = {p:?} is not finite or exceeds {MAX_COORDINATE:e} in magnitude"
            )));
        }
    }
    let keys: Vec<V3> = points.iter().map(|p| V3::from(*p)).collect();
    for (i, k) in keys.iter().enumerate() {
        let d = scene.point_distance(k, c);
        if d.exact && d.distance < c {
            let id = d.obstacle.map_or(u32::MAX, |o| o);
            return Err(Error::new(
                ErrorKind::KeyCollision,
                if d.distance < 0.0 {
                    format!("point {i} lies inside obstacle {id} ({} deep)", -d.distance)
                } else {
                    format!(
                        "point {i} is {} from obstacle {id}, closer than the clearance {c}",
                        d.distance,
                        c = crate::error::num(c)
                    )
                },
            ));
        }
    }
    let intervals = if cyclic { nk } else { nk - 1 };
    let chords: Vec<f64> = (0..intervals)
        .map(|i| (keys[(i + 1) % nk] - keys[i]).norm())
        .collect();
    let user_times: Vec<f64> = match times {
        Some(t) => {
            let expected = if cyclic { nk + 1 } else { nk };
            if t.len() != expected {
                return Err(Error::invalid(format!(
                    "{} times given for {nk} points; {} curves take {expected}",
                    t.len(),
                    if cyclic { "cyclic" } else { "open" }
                )));
            }
            for (i, w) in t.windows(2).enumerate() {
                if !(w[1] > w[0]) || !w[0].is_finite() || !w[1].is_finite() {
                    return Err(Error::invalid(format!(
                        "times must be finite and increase strictly: times[{i}] = {}, \
                         times[{}] = {}",
                        w[0],
                        i + 1,
                        w[1]
                    )));
                }
            }
            t.to_vec()
        }
        None => {
            let scale = chords.iter().fold(0.0f64, |a, &b| a.max(b));
            let mut out = vec![0.0];
            for (i, &ch) in chords.iter().enumerate() {
                if !(ch > 1e-12 * scale) {
                    return Err(Error::invalid(format!(
                        "points {i} and {} coincide: with times = NULL the time of an interval \
                         is its length, so give times to hold a point",
                        (i + 1) % nk
                    )));
                }
                out.push(out[i] + ch);
            }
            out
        }
    };
    let (t0, span, key_times) = unit_times(&user_times)?;
    let (energy_unit, energy_scale) = crate::motion::energy_in_unit_time(energy, span);
    let out = layout(&key_times, &chords, cyclic, sample_count)?;
    // Refused before any work when the node times cannot be told apart.
    let mut node_times =
        crate::motion::discretize::user_node_times(&out, &user_times, t0, span, cyclic)?;
    // More steps per key interval than the energy's system resolves: the capped polygon is
    // optimised and the output points are samples of its interpolant (certified below).
    let coarse = crate::motion::discretize::coarsened(&out, &key_times, cyclic, energy_unit);
    let resampled = coarse.is_some();
    let lay = coarse.unwrap_or_else(|| out.clone());
    let n = lay.count;
    let op = EnergyOperator::new(&lay.times, cyclic, energy_unit)?;
    let mut fixed = vec![false; n];
    let mut x = try_vec(n * 3, 0.0, "curve nodes")?;
    for (k, &kn) in lay.key_nodes.iter().enumerate() {
        fixed[kn] = true;
        x[3 * kn..3 * kn + 3].copy_from_slice(&points[k]);
    }
    let problem = PathProblem {
        scene,
        op: &op,
        fixed: &fixed,
        times: &lay.times,
        key_nodes: &lay.key_nodes,
        cyclic,
        field_cap_margin: 0.0,
    };
    let mut scaled = |info: &IterationInfo, rho: f64| {
        progress(
            &IterationInfo {
                energy: crate::motion::caller_energy(info.energy, energy_scale),
                ..*info
            },
            rho,
        )
    };
    let (mut report, _) = optimize_path(&problem, opts, &mut x, &mut scaled)?;
    report.energy_unconstrained =
        crate::motion::caller_energy(report.energy_unconstrained, energy_scale);
    report.energy_final = crate::motion::caller_energy(report.energy_final, energy_scale);
    let period_end = cyclic.then(|| user_times[user_times.len() - 1]);
    let nout = out.count;
    let mut pts = Vec::with_capacity(nout);
    if resampled {
        let spline = if cyclic {
            CubicSpline::periodic(&lay.times, &x, 3)?
        } else {
            CubicSpline::natural(&lay.times, &x, 3)?
        };
        for &u in &out.times[..nout] {
            let mut p = [0.0; 3];
            spline.eval(u, &mut p);
            pts.push(p);
        }
    } else {
        for i in 0..nout {
            pts.push([x[3 * i], x[3 * i + 1], x[3 * i + 2]]);
        }
    }
    // Keys exactly as given.
    for (k, &kn) in out.key_nodes.iter().enumerate() {
        pts[kn] = points[k];
    }
    if resampled && !scene.is_empty() {
        // The curve returned is the spline through the output points at their times
        // (`PointCurve::interpolant`): certify that one.
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        let cert = certify_point_path(scene, &flat, &node_times, cyclic, c)?;
        report.exact_queries += cert.queries;
        report.certified = cert.certified;
        report.certified_distance = if cert.certified {
            cert.lower_bound
        } else {
            f64::NEG_INFINITY
        };
        let dist = node_distances(scene, &flat, f64::INFINITY, &mut report);
        report.min_node_distance = dist.iter().copied().fold(f64::INFINITY, f64::min);
    }
    node_times.truncate(nout);
    report.seconds = start.elapsed().as_secs_f64();
    Ok(PointCurve {
        times: node_times,
        period_end,
        points: pts,
        key_indices: out.key_nodes,
        report,
    })
}
