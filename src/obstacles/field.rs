//! Grid fields of the obstacle scene (thesis sect. 6.1, Alg. 6 step 2): the obstacles' signed
//! distance field on a uniform grid, and the geodesic distance in free space from a source
//! point with gradient back-tracing to an obstacle-avoiding polyline.
//!
//! # The grid
//!
//! [`DistanceField::build`] sizes a uniform grid from the bounding box of the scene's
//! obstacles and of caller-given points (the keys), enlarged by a margin (clearance + radius)
//! plus two cells on every side. `resolution` is the number of cells along the longest axis;
//! the cell is a cube of side `h`. At most 256 cells per axis are accepted
//! ([`ErrorKind::Limit`] above; so at most 257³ nodes, 8 bytes each).
//!
//! # The signed distance field and its error bound
//!
//! Every node holds the exact signed point–scene distance `f` of [`Scene::point_distance`]
//! (computed per node on all cores — fast enough that Tsai's footpoint sweeping is not needed:
//! 0.17–0.19 s for 129 × 129 × 126 nodes on five boxes with 2 cores, 0.03 s for 64 cells,
//! `examples/bench_field.rs`), truncated at a cap `c ≥ clearance + radius + 4h`: the node value is
//! `min(f, c)`. Between nodes the field is trilinearly interpolated ([`DistanceField::value`],
//! with the gradient of the interpolant in [`DistanceField::value_and_gradient`]).
//!
//! **Bound.** `f` is 1-Lipschitz (each obstacle's signed distance is, and so is their
//! minimum), hence so is `g = min(f, c)`. At a point `p` of a cell the interpolant is the convex
//! combination `I(p) = Σ wᵢ g(cᵢ)` over the cell's corners with the trilinear weights, so
//!
//! `|I(p) − g(p)| ≤ Σ wᵢ |cᵢ − p| ≤ (Σ wᵢ |cᵢ − p|²)^½ = (Σₖ tₖ(1 − tₖ))^½ h ≤ (√3/2) h`,
//!
//! (Jensen, and per axis the weights `1 − t, t` at offsets `t h, (1 − t) h`): half the cell
//! diagonal, [`DistanceField::error_bound`]. Since `g ≤ f`, the interpolated value **never
//! exceeds the exact distance by more than the bound**: `I(p) ≤ f(p) + (√3/2) h` everywhere,
//! and `I(p) ≥ f(p) − (√3/2) h` wherever `f < c − (√3/2) h` (no corner truncated: the field
//! is exact there). Outside the grid the larger of the value at the nearest grid point minus
//! the distance to it (Lipschitz) and the distance to the obstacles' bounding box is returned,
//! which keeps the upper bound.
//!
//! [`DistanceField::body_bound`] is the fast conservative path for posed bodies: the field at
//! the body's bounding-volume spheres, descended only near the threshold.
//!
//! # Geodesic distance in free space
//!
//! [`GeodesicField::compute`] solves the eikonal equation `|∇T| = 1`, `T(source) = 0` on the
//! nodes by Zhao's fast sweeping (Godunov upwind update, 8 alternating sweep orders, repeated
//! until no value changes by more than `1e-12·h`; with locking, so a node is revisited only
//! after a neighbour changed: 0.32–0.34 s for the 128-cell grid above), with nodes **blocked** (`T = ∞`) where the
//! exact node distance is `< clearance + radius`. The nodes within two cells of the source
//! start with their exact Euclidean distance. In free space the scheme is first-order: for a
//! point source its error grows like `h·log(R/h)` at distance `R`. Measured in an empty box
//! (all grid nodes, 32, 64 and 128 cells): the scheme never underestimates the Euclidean
//! distance, and overestimates it by at most `0.5 h` at `R < 4h`, `1.2 h` at `R < 16h`,
//! `1.9 h` at `R < 64h` and `2.5 h` at `R < 256h` (about `0.35 h` more per doubling of `R/h`).
//! The stated sweeping error is [`GeodesicField::sweeping_error`]
//! `= h·(1 + 0.4·log₂(1 + R/h))` (tested in `tests/fields.rs`).
//!
//! [`GeodesicField::path`] back-traces from a target to the source: steepest discrete descent
//! of `T` over the 26 neighbours (`T` strictly decreases along it, so it ends at the source),
//! then string pulling (a node is skipped when the straight segment past it is safe: the
//! interpolated field at samples `s = h/4` apart is `≥ clearance + radius + s/2`), then
//! resampling by arc length. **Guarantee:** when source and target have exact distance
//! `≥ clearance + radius`, every point of the returned polyline has exact distance
//! `≥ clearance + radius − (√3/2) h` (node segments join free nodes at most a cell diagonal
//! apart; pulled segments by the bound above). An unreachable target (blocked, or in a free
//! region not connected to the source) is [`ErrorKind::Infeasible`]. [`initial_curve`] does
//! this for a sequence of keys as in Alg. 6 step 2.
//!
//! [`DistanceField::decide`] is the fast path with the exact engine where the field cannot
//! decide a comparison with a threshold (within the bound of it).

use super::geom::V3;
use super::scene::Scene;
use crate::error::{Error, ErrorKind, Result, try_vec};

/// Largest accepted number of cells along one axis (private: the C header must not see it;
/// public as [`DistanceField::max_cells_per_axis`]).
const MAX_CELLS: usize = 256;

/// Nodes along a grid row that one far query may settle (see `DistanceField::build`).
const ROW_SKIP: usize = 8;

/// The obstacles' signed distance field on a uniform grid (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct DistanceField {
    origin: V3,
    h: f64,
    n: [usize; 3],
    cap: f64,
    margin: f64,
    values: Vec<f64>,
    /// Bounding box of the obstacles (empty: lo > hi).
    obstacles_lo: V3,
    obstacles_hi: V3,
}

impl DistanceField {
    /// Largest accepted `resolution` (cells along one axis): 256, so at most 257³ nodes.
    pub const fn max_cells_per_axis() -> usize {
        MAX_CELLS
    }

    /// Builds the field of `scene` on a grid covering the obstacles and the points `include`
    /// (e.g. the keys) plus `clearance + radius` and two cells, with `resolution` cells along
    /// the longest axis (64 is a good default).
    ///
    /// Errors: [`ErrorKind::InvalidArgument`] for a negative or non-finite clearance or
    /// radius, non-finite `include` points, `resolution < 4`, or nothing to cover (empty
    /// scene and no points); [`ErrorKind::Limit`] for `resolution > 256` or when the grid
    /// cannot be allocated.
    pub fn build(
        scene: &Scene,
        clearance: f64,
        radius: f64,
        resolution: usize,
        include: &[V3],
    ) -> Result<DistanceField> {
        Self::build_capped(scene, clearance, radius, resolution, include, 0.0)
    }

    /// [`build`](Self::build) with the cap raised to at least `cap_margin + 4h`: the same
    /// grid (origin, cell, nodes and margin depend only on the other arguments) and the same
    /// node values wherever the exact distance is below `clearance + radius + 4h`, exact up to
    /// the higher cap — so one field serves the enclosing ball (blocking at its margin) and
    /// the full shape (deciding poses up to about a body radius farther).
    pub(crate) fn build_capped(
        scene: &Scene,
        clearance: f64,
        radius: f64,
        resolution: usize,
        include: &[V3],
        cap_margin: f64,
    ) -> Result<DistanceField> {
        if !(clearance >= 0.0 && clearance.is_finite()) {
            return Err(Error::invalid(format!(
                "distance field: clearance {clearance} must be finite and ≥ 0",
                clearance = crate::error::num(clearance)
            )));
        }
        if !(radius >= 0.0 && radius.is_finite()) {
            return Err(Error::invalid(format!(
                "distance field: radius {radius} must be finite and ≥ 0",
                radius = crate::error::num(radius)
            )));
        }
        if resolution < 4 {
            return Err(Error::invalid(format!(
                "distance field: resolution {resolution} must be ≥ 4 cells"
            )));
        }
        if resolution > MAX_CELLS {
            return Err(Error::new(
                ErrorKind::Limit,
                format!(
                    "distance field: resolution {resolution} exceeds {MAX_CELLS} \
                     cells per axis"
                ),
            ));
        }
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for (i, p) in include.iter().enumerate() {
            if !p.iter().all(|x| x.is_finite()) {
                return Err(Error::invalid(format!(
                    "distance field: point {i} is not finite"
                )));
            }
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let mut obstacles_lo = V3::repeat(f64::INFINITY);
        let mut obstacles_hi = V3::repeat(f64::NEG_INFINITY);
        for id in 0..scene.len() {
            if let Some(o) = scene.obstacle(id as u32) {
                let (a, b) = o.aabb();
                obstacles_lo = obstacles_lo.inf(&a);
                obstacles_hi = obstacles_hi.sup(&b);
            }
        }
        lo = lo.inf(&obstacles_lo);
        hi = hi.sup(&obstacles_hi);
        if !(lo[0] <= hi[0]) {
            return Err(Error::invalid(
                "distance field: empty scene and no points to cover",
            ));
        }
        let margin = clearance + radius;
        lo -= V3::repeat(margin);
        hi += V3::repeat(margin);
        let ext = hi - lo;
        // Two padding cells on each side: resolution − 4 cells span the longest extent.
        let mut h = ext.max() / (resolution - 4) as f64;
        if !(h > 0.0) || !h.is_finite() {
            // A single point with zero margin: any positive size will do.
            h = if h.is_finite() && lo.amax() > 0.0 {
                1e-3 * lo.amax()
            } else {
                1e-3
            };
        }
        let origin = lo - V3::repeat(2.0 * h);
        let mut n = [0usize; 3];
        for k in 0..3 {
            let cells = ((ext[k] / h).ceil() as usize + 4).clamp(1, resolution);
            n[k] = cells + 1;
        }
        let total = n[0] * n[1] * n[2];
        let mut values = try_vec(total, 0.0f64, "distance field nodes")?;
        let cap = margin.max(cap_margin) + 4.0 * h;
        // Slabs of nodes on `distance_threads()` threads (the calling one included); every
        // node is computed the same way on any thread.
        let threads = super::full_shape::distance_threads();
        let slab = n[0] * n[1];
        let slabs_per = n[2].div_ceil(threads);
        let fill = |chunk_id: usize, chunk: &mut [f64]| {
            let k0 = chunk_id * slabs_per;
            // Along a row of nodes the distance is 1-Lipschitz: a node `m` cells past
            // one whose distance is at least `cap + m·h` is at least `cap` away, so
            // it stores `cap` without a query. Each query asks up to `cap + 8h`.
            let reach = cap + ROW_SKIP as f64 * h;
            let mut known = 0usize;
            for (off, v) in chunk.iter_mut().enumerate() {
                let i = off % n[0];
                if i != 0 && known > 0 {
                    known -= 1;
                    *v = cap;
                    continue;
                }
                let j = (off / n[0]) % n[1];
                let k = k0 + off / slab;
                let p = origin + V3::new(i as f64, j as f64, k as f64) * h;
                let d = scene.point_distance(&p, reach);
                *v = if d.exact { d.distance.min(cap) } else { cap };
                // `d.distance` is exact, or a lower bound `≥ reach` when not.
                known = if d.distance >= cap {
                    (((d.distance - cap) / h).floor().max(0.0) as usize).min(ROW_SKIP)
                } else {
                    0
                };
            }
        };
        let mut chunks = values.chunks_mut(slab * slabs_per).enumerate();
        let first = chunks.next();
        std::thread::scope(|s| {
            let fill = &fill;
            for (chunk_id, chunk) in chunks {
                s.spawn(move || fill(chunk_id, chunk));
            }
            if let Some((chunk_id, chunk)) = first {
                fill(chunk_id, chunk);
            }
        });
        Ok(DistanceField {
            origin,
            h,
            n,
            cap,
            margin,
            values,
            obstacles_lo,
            obstacles_hi,
        })
    }

    /// The grid's first node (its smallest corner).
    pub fn origin(&self) -> V3 {
        self.origin
    }
    /// Cell side `h`.
    pub fn cell_size(&self) -> f64 {
        self.h
    }
    /// Nodes per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.n
    }
    /// The largest corner of the grid.
    pub fn upper(&self) -> V3 {
        self.origin
            + V3::new(
                (self.n[0] - 1) as f64,
                (self.n[1] - 1) as f64,
                (self.n[2] - 1) as f64,
            ) * self.h
    }
    /// Node values are `min(exact distance, cap)`; interpolated values are exact to the
    /// bound only where the exact distance is `< cap − error_bound()`.
    pub fn cap(&self) -> f64 {
        self.cap
    }
    /// `clearance + radius` the grid was built for.
    pub fn margin(&self) -> f64 {
        self.margin
    }
    /// Half the cell diagonal, `(√3/2) h`: `value(p) ≤ exact(p) + error_bound()` everywhere,
    /// and `value(p) ≥ exact(p) − error_bound()` where the field is not truncated.
    pub fn error_bound(&self) -> f64 {
        0.5 * 3f64.sqrt() * self.h
    }
    /// The stored value at node `(i, j, k)` (`min(exact, cap)`), `None` outside the grid.
    pub fn node(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        (i < self.n[0] && j < self.n[1] && k < self.n[2]).then(|| self.values[self.idx(i, j, k)])
    }
    /// World position of node `(i, j, k)`.
    pub fn node_position(&self, i: usize, j: usize, k: usize) -> V3 {
        self.origin + V3::new(i as f64, j as f64, k as f64) * self.h
    }

    /// The distance at `p` compared with `threshold`, from the field where it decides and from
    /// the exact engine where it cannot (near the threshold): returns `(distance, exact)`.
    /// With `b = error_bound()` and `I` the interpolated value, `exact(p) ≥ I − b` always
    /// holds (truncation only lowers node values), and `exact(p) ≤ I + b` inside the grid
    /// wherever `I + b < threshold ≤ margin()` (a truncated corner would make `I` exceed
    /// `cap − √3 h > threshold + b`). So when `I − b ≥ threshold`, or `p` is in the grid and
    /// `I + b < threshold`, the field value is returned (`exact = false`): the comparison of
    /// the exact distance with `threshold` is the same as `I`'s. Otherwise the exact signed
    /// distance of [`Scene::point_distance`] is returned (`exact = true`).
    pub fn decide(&self, scene: &Scene, p: &V3, threshold: f64) -> (f64, bool) {
        let v = self.value(p);
        let b = self.error_bound();
        let (lo, hi) = (self.origin, self.upper());
        let inside = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
        if v - b >= threshold || (inside && threshold <= self.margin && v + b < threshold) {
            (v, false)
        } else {
            (scene.point_distance(p, f64::INFINITY).distance, true)
        }
    }

    #[inline]
    fn idx(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// Trilinearly interpolated signed distance at `p`.
    pub fn value(&self, p: &V3) -> f64 {
        // The value part of `value_and_gradient`, operation for operation (bitwise equal).
        let up = self.upper();
        let q = p.sup(&self.origin).inf(&up);
        let out = (p - q).norm();
        let (cell, t) = self.cell_of(&q);
        let (i, j, k) = (cell[0], cell[1], cell[2]);
        let c = |a: usize, b: usize, d: usize| self.values[self.idx(i + a, j + b, k + d)];
        let [tx, ty, tz] = t;
        let l = |a: f64, b: f64, s: f64| a + (b - a) * s;
        let x00 = l(c(0, 0, 0), c(1, 0, 0), tx);
        let x10 = l(c(0, 1, 0), c(1, 1, 0), tx);
        let x01 = l(c(0, 0, 1), c(1, 0, 1), tx);
        let x11 = l(c(0, 1, 1), c(1, 1, 1), tx);
        let v = l(l(x00, x10, ty), l(x01, x11, ty), tz);
        if out > 0.0 {
            let c = p.sup(&self.obstacles_lo).inf(&self.obstacles_hi);
            let box_distance = (p - c).norm();
            if box_distance > v - out && box_distance.is_finite() {
                return box_distance;
            }
        }
        v - out
    }

    /// The cell of a point `q` inside the grid and its local coordinates in `[0, 1]³`.
    #[inline]
    fn cell_of(&self, q: &V3) -> ([usize; 3], [f64; 3]) {
        let mut cell = [0usize; 3];
        let mut t = [0.0f64; 3];
        for k in 0..3 {
            let x = (q[k] - self.origin[k]) / self.h;
            // `as` truncates toward zero (floor for x ≥ 0) and maps NaN to 0; `f64::floor`
            // is a libm call on baseline x86-64 and took 7% of the full-shape method.
            let c = (x.max(0.0) as usize).min(self.n[k] - 2);
            cell[k] = c;
            t[k] = (x - c as f64).clamp(0.0, 1.0);
        }
        (cell, t)
    }

    /// Trilinearly interpolated signed distance at `p` and the gradient of the interpolant
    /// (one-sided at cell faces). Outside the grid: the larger of the value at the closest grid
    /// point minus the distance to it (with the gradient there plus the outward direction) and
    /// the distance to the obstacles' bounding box (with its gradient) — both lower bounds of
    /// the exact distance up to [`error_bound`](Self::error_bound).
    pub fn value_and_gradient(&self, p: &V3) -> (f64, V3) {
        let up = self.upper();
        let q = p.sup(&self.origin).inf(&up);
        let out = (p - q).norm();
        let (cell, t) = self.cell_of(&q);
        let (i, j, k) = (cell[0], cell[1], cell[2]);
        let c = |a: usize, b: usize, d: usize| self.values[self.idx(i + a, j + b, k + d)];
        let (c000, c100, c010, c110) = (c(0, 0, 0), c(1, 0, 0), c(0, 1, 0), c(1, 1, 0));
        let (c001, c101, c011, c111) = (c(0, 0, 1), c(1, 0, 1), c(0, 1, 1), c(1, 1, 1));
        let [tx, ty, tz] = t;
        let l = |a: f64, b: f64, s: f64| a + (b - a) * s;
        let x00 = l(c000, c100, tx);
        let x10 = l(c010, c110, tx);
        let x01 = l(c001, c101, tx);
        let x11 = l(c011, c111, tx);
        let y0 = l(x00, x10, ty);
        let y1 = l(x01, x11, ty);
        let v = l(y0, y1, tz);
        let dx = l(
            l(c100 - c000, c110 - c010, ty),
            l(c101 - c001, c111 - c011, ty),
            tz,
        );
        let dy = l(x10 - x00, x11 - x01, tz);
        let dz = y1 - y0;
        let mut g = V3::new(dx, dy, dz) / self.h;
        if out > 0.0 {
            g -= (p - q) / out;
            // Farther out the obstacles' bounding box gives the better lower bound.
            let c = p.sup(&self.obstacles_lo).inf(&self.obstacles_hi);
            let box_distance = (p - c).norm();
            if box_distance > v - out && box_distance.is_finite() {
                return (box_distance, (p - c) / box_distance);
            }
        }
        (v - out, g)
    }
}

/// A conservative lower bound of the body–scene distance from the field
/// ([`DistanceField::body_bound`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldBound {
    /// When the solids are apart, a lower bound of their distance; when they overlap,
    /// negative. `−∞` when an obstacle component may lie inside the body (one of its vertices
    /// is within the body's bounding sphere).
    pub lower: f64,
    /// True when the field proves `distance ≥ threshold` (then `lower ≥ threshold`); false
    /// when it cannot (the body is within the field's resolution of the threshold, or an
    /// obstacle component may lie inside the body's bounding sphere): use the exact engine.
    pub decided: bool,
    /// Field evaluations made.
    pub lookups: usize,
}

impl DistanceField {
    /// The fast conservative path for a posed body (`x ↦ R x + t`, user body frame): the
    /// body's bounding-volume hierarchy is descended with the field evaluated at node sphere
    /// centers; a node whose value minus the field's [`error_bound`](Self::error_bound) minus
    /// the node's radius is `≥ threshold` is done, others are split. Since the exact signed
    /// distance `f` is 1-Lipschitz and `f ≥ value − error_bound` everywhere, every surface
    /// point (mesh bodies; the points of point bodies) keeps at least the bound of the node
    /// covering it, so the bound is below the distance of apart solids and negative when a
    /// surface point is inside an obstacle (overlapping solids, or the body inside one). An
    /// obstacle inside the body is not seen by surface points: when a vertex of an obstacle
    /// component lies in the body's bounding sphere the bound is `−∞` and not decided. Cost:
    /// one lookup when the body's sphere is far, a few dozen when near (see
    /// `examples/bench_obstacles.rs`).
    pub fn body_bound(
        &self,
        scene: &Scene,
        body: &crate::kinematics::Body,
        r: &nalgebra::Matrix3<f64>,
        t: &V3,
        threshold: f64,
    ) -> FieldBound {
        self.descend(scene, body, r, t, threshold, false)
    }

    /// [`body_bound`](Self::body_bound) when it decides: `Some(lower)` with
    /// `lower ≥ threshold` when the field proves the body at least `threshold` from the
    /// scene, else `None` — found faster, as the descent stops at the first node it cannot
    /// decide (a fine body mesh near an obstacle has thousands of nodes below the threshold;
    /// the full descent for the bound of an undecided pose took 60% of the full-shape method
    /// with a 49k-triangle body).
    pub fn body_decides(
        &self,
        scene: &Scene,
        body: &crate::kinematics::Body,
        r: &nalgebra::Matrix3<f64>,
        t: &V3,
        threshold: f64,
    ) -> Option<f64> {
        let b = self.descend(scene, body, r, t, threshold, true);
        b.decided.then_some(b.lower)
    }

    fn descend(
        &self,
        scene: &Scene,
        body: &crate::kinematics::Body,
        r: &nalgebra::Matrix3<f64>,
        t: &V3,
        threshold: f64,
        stop_undecided: bool,
    ) -> FieldBound {
        use super::shape::BodyShape;
        let b = self.error_bound();
        let nodes = match body.shape() {
            BodyShape::Mesh(m) => &m.nodes,
            BodyShape::Points(p) => &p.nodes,
        };
        let mut out = FieldBound {
            lower: f64::INFINITY,
            decided: true,
            lookups: 0,
        };
        if scene.is_empty() || nodes.is_empty() {
            return out;
        }
        let props = body.mass_properties();
        let center = r * props.barycenter + t;
        let radius = props.bounding_radius;
        let inside = scene
            .component_vertices()
            .any(|v| (v - center).norm() <= radius);
        if inside && stop_undecided {
            out.lower = f64::NEG_INFINITY;
            out.decided = false;
            return out;
        }
        let mut stack = [0u32; 128];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &nodes[stack[top] as usize];
            let p = r * node.center + t;
            out.lookups += 1;
            let v = self.value(&p) - b - node.radius;
            if v >= threshold || node.is_leaf() || top + 2 > stack.len() {
                out.lower = out.lower.min(v);
                if v < threshold {
                    out.decided = false;
                    if stop_undecided {
                        return out;
                    }
                }
                continue;
            }
            stack[top] = node.index;
            stack[top + 1] = node.index + 1;
            top += 2;
        }
        if inside {
            out.lower = f64::NEG_INFINITY;
            out.decided = false;
        }
        out
    }
}

/// Geodesic distance in free space from a source point on a [`DistanceField`]'s grid (see
/// the [module docs](self)).
#[derive(Debug, Clone)]
pub struct GeodesicField<'a> {
    field: &'a DistanceField,
    source: V3,
    threshold: f64,
    t: Vec<f64>,
    is_source: Vec<bool>,
    rounds: usize,
}

const UNREACHED: f64 = f64::INFINITY;

impl<'a> GeodesicField<'a> {
    /// Geodesic distances from `source` on the grid of `field`, nodes blocked where the
    /// distance is `< field.margin()` (the clearance + radius it was built for).
    ///
    /// Errors: [`ErrorKind::InvalidArgument`] for a non-finite source or one outside the
    /// grid; [`ErrorKind::Infeasible`] when the source is blocked (its interpolated distance
    /// `< margin − error_bound`, or no free node in its cell neighbourhood);
    /// [`ErrorKind::Limit`] when the arrays cannot be allocated.
    pub fn compute(field: &'a DistanceField, source: &V3) -> Result<GeodesicField<'a>> {
        let (lo, hi) = (field.origin, field.upper());
        if !source.iter().all(|x| x.is_finite())
            || (0..3).any(|k| source[k] < lo[k] || source[k] > hi[k])
        {
            return Err(Error::invalid(format!(
                "geodesic: source ({}, {}, {}) is not finite or lies outside the grid",
                source[0], source[1], source[2]
            )));
        }
        let threshold = field.margin;
        let v = field.value(source);
        if v < threshold - field.error_bound() {
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "geodesic: source ({}, {}, {}) is blocked: distance {v:.6} < clearance + \
                     radius {threshold}",
                    source[0], source[1], source[2]
                ),
            ));
        }
        let total = field.values.len();
        let mut t = try_vec(total, UNREACHED, "geodesic nodes")?;
        let mut is_source = try_vec(total, false, "geodesic source flags")?;
        let blocked: Vec<bool> = field.values.iter().map(|&d| d < threshold).collect();
        let h = field.h;
        let n = field.n;
        // Exact initialisation within two cells of the source.
        let x = (source - field.origin) / h;
        let mut any = false;
        for k in
            (x[2].floor() as isize - 1).max(0)..=(x[2].ceil() as isize + 1).min(n[2] as isize - 1)
        {
            for j in (x[1].floor() as isize - 1).max(0)
                ..=(x[1].ceil() as isize + 1).min(n[1] as isize - 1)
            {
                for i in (x[0].floor() as isize - 1).max(0)
                    ..=(x[0].ceil() as isize + 1).min(n[0] as isize - 1)
                {
                    let (i, j, k) = (i as usize, j as usize, k as usize);
                    let id = field.idx(i, j, k);
                    let d = (field.node_position(i, j, k) - source).norm();
                    if blocked[id] || d > 2.0 * h {
                        continue;
                    }
                    t[id] = d;
                    is_source[id] = true;
                    any = true;
                }
            }
        }
        if !any {
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "geodesic: source ({}, {}, {}) has no free grid node within two cells",
                    source[0], source[1], source[2]
                ),
            ));
        }
        let rounds = sweep(&mut t, &blocked, &is_source, n, h);
        Ok(GeodesicField {
            field,
            source: *source,
            threshold,
            t,
            is_source,
            rounds,
        })
    }

    /// The source point.
    pub fn source(&self) -> V3 {
        self.source
    }
    /// Rounds of 8 sweeps the solver ran until convergence.
    pub fn rounds(&self) -> usize {
        self.rounds
    }
    /// Stated first-order sweeping error at `p` in free space (no obstacle in the way):
    /// `h·(1 + 0.4·log₂(1 + R/h))` with `R = |p − source|` (see the [module docs](self)); the
    /// geodesic value lies in `[R − 1e-9, R + sweeping_error(p)]` there.
    pub fn sweeping_error(&self, p: &V3) -> f64 {
        let h = self.field.h;
        let r = (p - self.source).norm();
        h * (1.0 + 0.4 * (1.0 + r / h).log2())
    }
    /// Geodesic distance at node `(i, j, k)`: `+∞` for blocked or unreachable nodes, `None`
    /// outside the grid.
    pub fn node(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        let n = self.field.n;
        (i < n[0] && j < n[1] && k < n[2]).then(|| self.t[self.field.idx(i, j, k)])
    }

    /// Geodesic distance at `p`: the smallest over the corners `c` of `p`'s cell of
    /// `T(c) + |p − c|` (`+∞` when no corner is reachable or `p` is outside the grid).
    pub fn distance(&self, p: &V3) -> f64 {
        self.entry(p).map(|(_, d)| d).unwrap_or(f64::INFINITY)
    }

    fn entry(&self, p: &V3) -> Option<(usize, f64)> {
        let f = self.field;
        let (lo, hi) = (f.origin, f.upper());
        if !p.iter().all(|x| x.is_finite()) || (0..3).any(|k| p[k] < lo[k] || p[k] > hi[k]) {
            return None;
        }
        let mut cell = [0usize; 3];
        for k in 0..3 {
            let x = (p[k] - f.origin[k]) / f.h;
            cell[k] = (x.floor().max(0.0) as usize).min(f.n[k] - 2);
        }
        let mut best: Option<(usize, f64)> = None;
        for c in 0..8 {
            let (i, j, k) = (
                cell[0] + (c & 1),
                cell[1] + ((c >> 1) & 1),
                cell[2] + (c >> 2),
            );
            let id = f.idx(i, j, k);
            let d = self.t[id] + (f.node_position(i, j, k) - p).norm();
            if d.is_finite() && best.is_none_or(|b| d < b.1) {
                best = Some((id, d));
            }
        }
        best
    }

    /// An obstacle-avoiding polyline of `points` points (≥ 2) from the source to `target`,
    /// evenly spaced by arc length (Alg. 6 step 2): back-tracing, string pulling and
    /// resampling as in the [module docs](self), with the guarantee stated there.
    ///
    /// Errors: [`ErrorKind::InvalidArgument`] for `points < 2` or a non-finite target or one
    /// outside the grid; [`ErrorKind::Infeasible`] when the target is blocked (within
    /// clearance + radius of an obstacle) or not reachable from the source in free space.
    pub fn path(&self, target: &V3, points: usize) -> Result<Vec<V3>> {
        if points < 2 {
            return Err(Error::invalid(format!(
                "geodesic path: {points} points requested, need ≥ 2"
            )));
        }
        let f = self.field;
        let (lo, hi) = (f.origin, f.upper());
        if !target.iter().all(|x| x.is_finite())
            || (0..3).any(|k| target[k] < lo[k] || target[k] > hi[k])
        {
            return Err(Error::invalid(format!(
                "geodesic path: target ({}, {}, {}) is not finite or lies outside the grid",
                target[0], target[1], target[2]
            )));
        }
        let v = f.value(target);
        if v < self.threshold - f.error_bound() {
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "geodesic path: target ({}, {}, {}) is blocked: distance {v:.6} < \
                     clearance + radius {}",
                    target[0], target[1], target[2], self.threshold
                ),
            ));
        }
        let Some((start, _)) = self.entry(target) else {
            return Err(Error::new(
                ErrorKind::Infeasible,
                format!(
                    "geodesic path: target ({}, {}, {}) is unreachable from the source \
                     ({}, {}, {}) in free space (clearance + radius {}): it lies in a free \
                     region enclosed by obstacles",
                    target[0],
                    target[1],
                    target[2],
                    self.source[0],
                    self.source[1],
                    self.source[2],
                    self.threshold
                ),
            ));
        };
        // Steepest discrete descent over the 26 neighbours.
        let n = f.n;
        let pos = |id: usize| {
            let i = id % n[0];
            let j = (id / n[0]) % n[1];
            let k = id / (n[0] * n[1]);
            f.node_position(i, j, k)
        };
        let mut poly = vec![*target];
        let mut cur = start;
        let limit = self.t.len();
        while !self.is_source[cur] {
            poly.push(pos(cur));
            if poly.len() > limit {
                return Err(Error::internal("geodesic path: back-tracing did not end"));
            }
            let (i, j, k) = (cur % n[0], (cur / n[0]) % n[1], cur / (n[0] * n[1]));
            let tc = self.t[cur];
            let mut best: Option<(usize, f64)> = None;
            for dk in -1isize..=1 {
                for dj in -1isize..=1 {
                    for di in -1isize..=1 {
                        if di == 0 && dj == 0 && dk == 0 {
                            continue;
                        }
                        let (a, b, c) = (i as isize + di, j as isize + dj, k as isize + dk);
                        if a < 0
                            || b < 0
                            || c < 0
                            || a >= n[0] as isize
                            || b >= n[1] as isize
                            || c >= n[2] as isize
                        {
                            continue;
                        }
                        let id = f.idx(a as usize, b as usize, c as usize);
                        let tn = self.t[id];
                        if !(tn < tc) {
                            continue;
                        }
                        let len = ((di * di + dj * dj + dk * dk) as f64).sqrt() * f.h;
                        let slope = (tn - tc) / len;
                        if best.is_none_or(|bb| slope < bb.1) {
                            best = Some((id, slope));
                        }
                    }
                }
            }
            match best {
                Some((id, _)) => cur = id,
                None => {
                    return Err(Error::internal(
                        "geodesic path: a reached node has no lower neighbour",
                    ));
                }
            }
        }
        poly.push(pos(cur));
        poly.push(self.source);
        poly.reverse();
        let pulled = self.pull(&poly);
        Ok(resample(&pulled, points))
    }

    /// Whether the straight segment `a → b` keeps the guarantee (interpolated field at
    /// samples `s = h/4` apart `≥ threshold + s/2`).
    fn segment_safe(&self, a: &V3, b: &V3) -> bool {
        let f = self.field;
        let len = (b - a).norm();
        let m = ((len / (0.25 * f.h)).ceil() as usize).max(1);
        let s = len / m as f64;
        (0..=m).all(|i| {
            let p = a + (b - a) * (i as f64 / m as f64);
            f.value(&p) >= self.threshold + 0.5 * s
        })
    }

    /// Greedy string pulling: from each kept point, jump to the farthest later point reachable
    /// by a safe segment (scanning forward until the first unsafe one).
    fn pull(&self, poly: &[V3]) -> Vec<V3> {
        let mut out = vec![poly[0]];
        let mut i = 0;
        while i + 1 < poly.len() {
            let mut j = i + 1;
            while j + 1 < poly.len() && self.segment_safe(&poly[i], &poly[j + 1]) {
                j += 1;
            }
            out.push(poly[j]);
            i = j;
        }
        out
    }
}

/// The initial obstacle-avoiding curve of Alg. 6 step 2 through `keys` (≥ 2 points): the
/// geodesic field is computed from every second key (`keys[1], keys[3], …`, 0-based) and the
/// neighbouring keys are back-traced to it, so every segment `keys[i] → keys[i+1]` has one
/// field. Returns one polyline per segment, from `keys[i]` to `keys[i+1]`, of
/// `points_per_segment` points (≥ 2), with the guarantee of [`GeodesicField::path`].
///
/// Errors as [`GeodesicField::compute`] and [`GeodesicField::path`], the message naming the
/// key index; fewer than 2 keys is [`ErrorKind::InvalidArgument`].
pub fn initial_curve(
    field: &DistanceField,
    keys: &[V3],
    points_per_segment: usize,
) -> Result<Vec<Vec<V3>>> {
    if keys.len() < 2 {
        return Err(Error::invalid(format!(
            "initial curve: {} keys given, need ≥ 2",
            keys.len()
        )));
    }
    let name = |e: Error, what: String| Error::new(e.kind, format!("{what}: {}", e.message));
    let mut segments: Vec<Vec<V3>> = vec![Vec::new(); keys.len() - 1];
    for src in (1..keys.len()).step_by(2) {
        let geo = GeodesicField::compute(field, &keys[src])
            .map_err(|e| name(e, format!("initial curve, key {src}")))?;
        // Segment src−1 → src: trace from keys[src−1], reverse to run from it.
        let mut back = geo
            .path(&keys[src - 1], points_per_segment)
            .map_err(|e| name(e, format!("initial curve, key {} to key {src}", src - 1)))?;
        back.reverse();
        segments[src - 1] = back;
        if src + 1 < keys.len() {
            segments[src] = geo
                .path(&keys[src + 1], points_per_segment)
                .map_err(|e| name(e, format!("initial curve, key {src} to key {}", src + 1)))?;
        }
    }
    Ok(segments)
}

/// `points` points evenly spaced by arc length along the polyline (endpoints kept).
fn resample(poly: &[V3], points: usize) -> Vec<V3> {
    if poly.len() == 1 {
        return vec![poly[0]; points];
    }
    let mut cum = vec![0.0];
    for w in poly.windows(2) {
        let last = *cum.last().unwrap_or(&0.0);
        cum.push(last + (w[1] - w[0]).norm());
    }
    let mut out: Vec<V3> = super::geom::arc_length_samples(&cum, points)
        .into_iter()
        .map(|(seg, u)| poly[seg] + (poly[seg + 1] - poly[seg]) * u)
        .collect();
    if let (Some(first), Some(last)) = (out.first_mut(), poly.first()) {
        *first = *last;
    }
    if let (Some(o), Some(p)) = (out.last_mut(), poly.last()) {
        *o = *p;
    }
    out
}

/// Godunov upwind update of the 3-D eikonal equation with unit speed and spacing `h`.
#[inline]
fn godunov(mut a: f64, mut b: f64, mut c: f64, h: f64) -> f64 {
    if a > b {
        std::mem::swap(&mut a, &mut b);
    }
    if b > c {
        std::mem::swap(&mut b, &mut c);
    }
    if a > b {
        std::mem::swap(&mut a, &mut b);
    }
    if !(b - a < h) {
        return a + h;
    }
    let t2 = 0.5 * (a + b + (2.0 * h * h - (a - b) * (a - b)).sqrt());
    if t2 <= c {
        return t2;
    }
    let s = a + b + c;
    let disc = s * s - 3.0 * (a * a + b * b + c * c - h * h);
    (s + disc.max(0.0).sqrt()) / 3.0
}

/// Zhao's fast sweeping; returns the number of rounds (8 sweeps each). Works on a copy
/// padded with one layer of unreachable ghost nodes so the inner loop has no bounds tests,
/// and with locking (Bak, McLaughlin & Renzi 2010): a node is revisited only after one of its
/// neighbours decreased, which leaves the result unchanged (the update depends only on them).
fn sweep(t: &mut [f64], blocked: &[bool], fixed: &[bool], n: [usize; 3], h: f64) -> usize {
    let (nx, ny, nz) = (n[0], n[1], n[2]);
    let (px, py) = (nx + 2, ny + 2);
    let pidx = |i: usize, j: usize, k: usize| (i + 1) + px * ((j + 1) + py * (k + 1));
    let sz = px * py;
    let mut pt = vec![UNREACHED; px * py * (nz + 2)];
    // Nodes the sweeps update.
    let mut live = vec![false; px * py * (nz + 2)];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let id = i + nx * (j + ny * k);
                let q = pidx(i, j, k);
                pt[q] = t[id];
                live[q] = !blocked[id] && !fixed[id];
            }
        }
    }
    // Nodes to examine: initially every node next to a finite value.
    let mut dirty = live.clone();
    let tol = 1e-12 * h;
    let max_rounds = 4 * (nx + ny + nz);
    let mut rounds = max_rounds;
    for round in 1..=max_rounds {
        let mut changed = false;
        for dir in 0..8 {
            let rev = [dir & 1 != 0, dir & 2 != 0, dir & 4 != 0];
            for kk in 0..nz {
                let k = if rev[2] { nz - 1 - kk } else { kk };
                for jj in 0..ny {
                    let j = if rev[1] { ny - 1 - jj } else { jj };
                    let row = pidx(0, j, k);
                    for ii in 0..nx {
                        let q = row + if rev[0] { nx - 1 - ii } else { ii };
                        if !dirty[q] {
                            continue;
                        }
                        dirty[q] = false;
                        let a = pt[q - 1].min(pt[q + 1]);
                        let b = pt[q - px].min(pt[q + px]);
                        let c = pt[q - sz].min(pt[q + sz]);
                        if a == UNREACHED && b == UNREACHED && c == UNREACHED {
                            continue;
                        }
                        let v = godunov(a, b, c, h);
                        let old = pt[q];
                        if v < old {
                            pt[q] = v;
                            for nb in [q - 1, q + 1, q - px, q + px, q - sz, q + sz] {
                                dirty[nb] = live[nb];
                            }
                            if v < old - tol {
                                changed = true;
                            }
                        }
                    }
                }
            }
        }
        if !changed {
            rounds = round;
            break;
        }
    }
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                t[i + nx * (j + ny * k)] = pt[pidx(i, j, k)];
            }
        }
    }
    rounds
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::box_mesh;

    /// A raised cap keeps the grid and every node value below the default cap, and holds the
    /// capped exact distance up to the higher one (what lets VMDPO I and II share a field).
    #[test]
    fn a_raised_cap_keeps_the_grid_and_the_values_below_the_default_cap() {
        let mut scene = Scene::new();
        for c in [[-0.6, 0.0, 0.0], [0.7, 0.3, 0.1]] {
            let (v, t) = box_mesh([0.2, 0.3, 0.5], c, 6);
            scene.add_obstacle(&v, &t).expect("box");
        }
        let keys = [V3::new(-1.5, -0.4, 0.0), V3::new(1.6, 0.5, 0.2)];
        let (c, pad) = (0.35, 0.06);
        let plain = DistanceField::build(&scene, c, pad, 24, &keys).expect("plain");
        let raised = DistanceField::build_capped(&scene, c, pad, 24, &keys, 0.6).expect("raised");
        assert_eq!(plain.origin(), raised.origin());
        assert_eq!(plain.cell_size(), raised.cell_size());
        assert_eq!(plain.dims(), raised.dims());
        assert_eq!(plain.margin(), raised.margin());
        assert_eq!(plain.cap(), c + pad + 4.0 * plain.cell_size());
        assert_eq!(raised.cap(), 0.6 + 4.0 * raised.cell_size());
        let mut below = 0;
        let mut between = 0;
        for (a, b) in plain.values.iter().zip(&raised.values) {
            if *a < plain.cap() {
                assert_eq!(a.to_bits(), b.to_bits());
                below += 1;
            } else {
                assert!(*b >= plain.cap());
                between += usize::from(*b < raised.cap());
            }
        }
        // Every node against the exact distance without cut-off.
        let n = raised.dims();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let exact = scene
                        .point_distance(&raised.node_position(i, j, k), f64::INFINITY)
                        .distance;
                    assert_eq!(
                        raised.node(i, j, k).map(f64::to_bits),
                        Some(exact.min(raised.cap()).to_bits()),
                        "node {i} {j} {k}"
                    );
                }
            }
        }
        assert!(below > 100 && between > 100, "{below} {between}");
    }
}
