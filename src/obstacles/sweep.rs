//! Swept-volume clearance of a stretch of a motion: the certificate's test for stretches
//! that glide along an obstacle ([`super::certify`]).
//!
//! # Why
//!
//! Conservative advancement bounds how far *any* body point moves and subtracts that from
//! the distance: a pose gliding along a face at the clearance plus a pad `p` can only advance
//! by a displacement of `f·p` per query, although it moves parallel to the face. On the
//! 49k-triangle benchmark (pad 4e-4 m, 3 cm of travel per output interval) the ~25 gliding
//! intervals took 150–580 queries each.
//!
//! # The bound
//!
//! On a sub-interval of one knot interval the certificate's interpolant moves a body point
//! `y` (body frame) to `W(u, y) = Σ_k b_k(u) (L_k y + o_k) + r(u, y)`: the Bernstein form of
//! the cubic affine part, with non-negative weights `b_k` summing to 1, and the projection
//! part `|r(u, y)| ≤ e` ([`super::certify`], module docs steps 1–3; `e` includes the
//! rounding slacks). So every pose of a body triangle `T` lies in `conv(P_T) ⊕ B(e)` with
//! `P_T = {L_k v + o_k : k = 0..3, v a corner of T}` (12 points): for `y ∈ T` each
//! `L_k y + o_k` is a convex combination of the images of the corners, and a convex
//! combination of those lies in the hull. A body BVH node's box maps into the union of four
//! world boxes (`L_k` applied to an oriented box), so the swept node lies in their bounding
//! box grown by `e`.
//!
//! For convex sets, any unit direction `n` gives `dist(A, B) ≥ min_B n·b − max_A n·a`.
//! The leaf pairs use the obstacle triangle's normal, the body triangle's normal under
//! `L_0` and the direction between the closest points of `L_0 T + o_0` and the obstacle
//! triangle, the largest of the three separations. When every pair of body and obstacle
//! triangles is so shown to be at least `target + e` apart (node pairs by their boxes), the
//! two **surfaces** stay at least `target` apart over the whole sub-interval.
//!
//! From surfaces to solids: where the closest rotation stays unique (Horn's gap positive on
//! the sub-interval, which the caller checks) the motion is continuous, so solids apart at
//! the start stay apart while their surfaces do not meet, and the distance between apart,
//! non-nested solids is the surface distance. The caller starts from a pose whose signed
//! distance is at least `target > 0`.

use nalgebra::Matrix3;

use super::bvh::{LEAF_SIZE, Node};
use super::geom::{V3, triangle_distance};
use super::scene::Scene;
use super::shape::{LeafTri, MeshShape};

/// The motion of the body over a sub-interval: body point `y` is always within `e` of
/// `conv{L_k y + o_k}` (see the module docs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sweep {
    pub l: [Matrix3<f64>; 4],
    pub o: [V3; 4],
    pub e: f64,
}

impl Sweep {
    /// Bounding box (lo, hi) of the images of `node`'s oriented box under the four maps.
    #[inline]
    fn node_box(&self, node: &Node) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for k in 0..4 {
            let c = self.l[k] * node.center + self.o[k];
            let m = self.l[k] * node.axes;
            for i in 0..3 {
                let h = m[(i, 0)].abs() * node.half[0]
                    + m[(i, 1)].abs() * node.half[1]
                    + m[(i, 2)].abs() * node.half[2];
                lo[i] = lo[i].min(c[i] - h);
                hi[i] = hi[i].max(c[i] + h);
            }
        }
        (lo, hi)
    }

    /// Lower bound on the distance between the swept `body` node and the obstacle node `obs`
    /// along the thinnest axis of either box (the normal of a planar patch of faces; the
    /// body's under the first map), the larger of the two.
    #[inline]
    fn thin_axis_bound(&self, body: &Node, obs: &Node) -> f64 {
        let c0 = self.l[0] * body.center + self.o[0];
        let (n, _) = thin_axis(obs, &c0);
        let from_obs = self.directional_bound(body, obs, &n);
        let k = thinnest(body);
        match (self.l[0] * body.axes.column(k)).try_normalize(0.0) {
            Some(m) => {
                let m = if m.dot(&(c0 - obs.center)) >= 0.0 {
                    m
                } else {
                    -m
                };
                from_obs.max(self.directional_bound(body, obs, &m))
            }
            None => from_obs,
        }
    }

    /// Separation along the unit direction `n` (pointing from `obs` to the body) between the
    /// swept `body` node and the obstacle node `obs`: the body box's centre height is a cubic
    /// (exact minimum), its half-extent along `n` at most `max_k Σ_j h_j |n · L_k a_j|`
    /// (convexity of the Bernstein weights); the obstacle box reaches
    /// `n · c + Σ_j h_j |n · a_j|`.
    #[inline]
    fn directional_bound(&self, body: &Node, obs: &Node, n: &V3) -> f64 {
        let mut heights = [0.0; 4];
        let mut spread: f64 = 0.0;
        for (m, h) in heights.iter_mut().enumerate() {
            *h = n.dot(&(self.l[m] * body.center + self.o[m]));
            // `n · L_m a_j = (L_mᵀ n) · a_j`.
            spread = spread.max(box_reach(body, &self.l[m].tr_mul(n)));
        }
        cubic_min(heights) - spread - (n.dot(&obs.center) + box_reach(obs, n))
    }
}

/// Lower bound on the distance between the box `[lo, hi]` (world axes) and `node`'s
/// oriented box: each box against the other's enclosing box in its own axes (the distance
/// between two boxes with the same axes), and the sphere.
#[inline]
fn box_node_bound(lo: &V3, hi: &V3, node: &Node) -> f64 {
    let c = (lo + hi) * 0.5;
    let h = (hi - lo) * 0.5;
    let d = c - node.center;
    let a = &node.axes;
    let (mut s_world, mut s_node, mut s_sphere) = (0.0, 0.0, 0.0);
    for i in 0..3 {
        // World axis i: the node's box spans Σ_j |a_ij| half_j.
        let ext = a[(i, 0)].abs() * node.half[0]
            + a[(i, 1)].abs() * node.half[1]
            + a[(i, 2)].abs() * node.half[2];
        let g = d[i].abs() - h[i];
        if g > 0.0 {
            s_sphere += g * g;
            let g2 = g - ext;
            if g2 > 0.0 {
                s_world += g2 * g2;
            }
        }
        // Node axis i: the box [lo, hi] spans Σ_j |a_ji| h_j.
        let col = a.column(i);
        let ext = col[0].abs() * h[0] + col[1].abs() * h[1] + col[2].abs() * h[2];
        let g = col.dot(&d).abs() - node.half[i] - ext;
        if g > 0.0 {
            s_node += g * g;
        }
    }
    let boxes: f64 = s_world.max(s_node);
    boxes.sqrt().max(s_sphere.sqrt() - node.radius)
}

/// Smallest value on `[0, 1]` of the cubic with Bernstein coefficients `y`: at an end or
/// where the derivative (a quadratic) vanishes.
#[inline]
fn cubic_min(y: [f64; 4]) -> f64 {
    let mut m = y[0].min(y[3]);
    if y[1].min(y[2]) >= m {
        // The hull of the control values: nothing below the ends.
        return m;
    }
    let (d0, d1, d2) = (y[1] - y[0], y[2] - y[1], y[3] - y[2]);
    // B'(t)/3 = a t² + b t + c.
    let a = d0 - 2.0 * d1 + d2;
    let b = 2.0 * (d1 - d0);
    let c = d0;
    let eval = |t: f64| {
        let s = 1.0 - t;
        y[0] * s * s * s + 3.0 * y[1] * t * s * s + 3.0 * y[2] * t * t * s + y[3] * t * t * t
    };
    let mut consider = |t: f64| {
        if t > 0.0 && t < 1.0 {
            m = m.min(eval(t));
        }
    };
    let scale = a.abs().max(b.abs()).max(c.abs());
    if a.abs() <= 1e-12 * scale {
        if b != 0.0 {
            consider(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // The stable pair of roots.
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            consider(q / a);
            if q != 0.0 {
                consider(c / q);
            }
        }
    }
    m
}

/// Lowest value of `n · W(u, v)` over the stretch for the corners `v` of a swept triangle
/// (`pts[3k + j]` = map `k` of corner `j`): exact for the cubic affine part (no hull of the
/// control points), so gliding parallel to a face loses nothing.
#[inline]
fn swept_low(pts: &[V3; 12], n: &V3) -> f64 {
    let mut m = f64::INFINITY;
    for j in 0..3 {
        m = m.min(cubic_min([
            n.dot(&pts[j]),
            n.dot(&pts[3 + j]),
            n.dot(&pts[6 + j]),
            n.dot(&pts[9 + j]),
        ]));
    }
    m
}

/// Whether the separation along the unit direction `n` between a swept triangle and the
/// points `b` (a lower bound on their distance) reaches `need`. The hull of the control
/// points decides first (its extent contains the exact one); the exact cubic extents only
/// on the side the hull comes closest.
#[inline]
fn separated(pts: &[V3; 12], b: &[V3], n: &V3, need: f64) -> bool {
    let (mut blo, mut bhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in b {
        let s = n.dot(p);
        blo = blo.min(s);
        bhi = bhi.max(s);
    }
    let (mut alo, mut ahi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in pts {
        let s = n.dot(p);
        alo = alo.min(s);
        ahi = ahi.max(s);
    }
    let (above, below) = (alo - bhi, blo - ahi);
    if above.max(below) >= need {
        return true;
    }
    if above >= below {
        swept_low(pts, n) - bhi >= need
    } else {
        blo + swept_low(pts, &-n) >= need
    }
}

/// A body triangle's swept hull points, its position under the first map and its normal
/// under the first map (unit, or zero).
struct SweptTri {
    pts: [V3; 12],
    first: [V3; 3],
    normal: V3,
}

/// The swept body triangles of one BVH leaf and their bounding box.
struct SweptLeaf {
    tris: [SweptTri; LEAF_SIZE],
    len: usize,
    lo: V3,
    hi: V3,
}

impl SweptLeaf {
    fn new(sw: &Sweep, leaves: &[LeafTri]) -> SweptLeaf {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        let tris = std::array::from_fn(|m| {
            let Some(lt) = leaves.get(m) else {
                return SweptTri {
                    pts: [V3::zeros(); 12],
                    first: [V3::zeros(); 3],
                    normal: V3::zeros(),
                };
            };
            let mut pts = [V3::zeros(); 12];
            for k in 0..4 {
                for j in 0..3 {
                    let p = sw.l[k] * lt.v[j] + sw.o[k];
                    lo = lo.inf(&p);
                    hi = hi.sup(&p);
                    pts[3 * k + j] = p;
                }
            }
            SweptTri {
                first: [pts[0], pts[1], pts[2]],
                normal: (sw.l[0] * lt.n)
                    .try_normalize(0.0)
                    .unwrap_or_else(V3::zeros),
                pts,
            }
        });
        let len = leaves.len().min(LEAF_SIZE);
        SweptLeaf { tris, len, lo, hi }
    }

    fn tris(&self) -> &[SweptTri] {
        &self.tris[..self.len]
    }

    /// Lower bound on the distance from these swept triangles to the obstacle node `obs`
    /// along its thinnest axis or, the larger, each triangle's normal (see
    /// [`Sweep::directional_bound`]; corners exact).
    #[inline]
    fn thin_axis_bound(&self, obs: &Node) -> f64 {
        let (n, k) = thin_axis(obs, &self.tris[0].first[0]);
        let low = self
            .tris()
            .iter()
            .map(|t| swept_low(&t.pts, &n))
            .fold(f64::INFINITY, f64::min);
        let from_obs = low - (n.dot(&obs.center) + obs.half[k]);
        // Each triangle along its own normal (under the first map), toward the node.
        let mut from_body = f64::INFINITY;
        for t in self.tris() {
            if t.normal == V3::zeros() {
                return from_obs;
            }
            let m = if t.normal.dot(&(t.first[0] - obs.center)) >= 0.0 {
                t.normal
            } else {
                -t.normal
            };
            let b = swept_low(&t.pts, &m) - (m.dot(&obs.center) + box_reach(obs, &m));
            from_body = from_body.min(b);
        }
        from_obs.max(from_body)
    }
}

/// Index of the smallest half-extent of `node`'s box.
#[inline]
fn thinnest(node: &Node) -> usize {
    if node.half[0] <= node.half[1] && node.half[0] <= node.half[2] {
        0
    } else if node.half[1] <= node.half[2] {
        1
    } else {
        2
    }
}

/// `Σ_j h_j |n · a_j|`: how far `node`'s box reaches along `n` from its centre.
#[inline]
fn box_reach(node: &Node, n: &V3) -> f64 {
    let a = node.axes.tr_mul(n);
    a[0].abs() * node.half[0] + a[1].abs() * node.half[1] + a[2].abs() * node.half[2]
}

/// The thinnest axis of `obs`'s box, pointing to `toward`, and its index.
#[inline]
fn thin_axis(obs: &Node, toward: &V3) -> (V3, usize) {
    let k = thinnest(obs);
    let axis: V3 = obs.axes.column(k).into_owned();
    if axis.dot(&(toward - obs.center)) >= 0.0 {
        (axis, k)
    } else {
        (-axis, k)
    }
}

/// Pieces a leaf pair's stretch may be split into (de Casteljau halvings, depth ≤ 4) when
/// no direction separates it whole: the closest direction turns as the body passes an
/// obstacle's edge.
const PAIR_SPLIT_DEPTH: u32 = 4;

/// Whether the swept triangle `t` is shown at least `need` from obstacle triangle `q`.
fn pair_clear(t: &SweptTri, q: &LeafTri, need: f64) -> bool {
    pair_clear_piece(&t.pts, &t.normal, q, need, PAIR_SPLIT_DEPTH)
}

/// [`pair_clear`] for the piece with control points `pts`: the body's and the obstacle's
/// face normals (gliding along a face), the direction between the closest points at
/// the piece's start; failing those, both halves. (The body's normal first: in the
/// 49k-triangle benchmark's gliding stretches it separates 87% of the pairs, the obstacle's
/// 3%.)
fn pair_clear_piece(pts: &[V3; 12], normal: &V3, q: &LeafTri, need: f64, depth: u32) -> bool {
    if *normal != V3::zeros() && separated(pts, &q.v, normal, need) {
        return true;
    }
    if q.n != V3::zeros() && separated(pts, &q.v, &q.n, need) {
        return true;
    }
    let first = [pts[0], pts[1], pts[2]];
    let closest = match triangle_distance(&first, normal, &q.v, &q.n, f64::INFINITY) {
        Some(r) if r.distance >= need => (r.p - r.q).try_normalize(0.0),
        // Closer than needed at the piece's start: refuted for this bound.
        _ => return false,
    };
    if let Some(n) = closest
        && separated(pts, &q.v, &n, need)
    {
        return true;
    }
    if depth == 0 {
        return false;
    }
    let (left, right) = split_half(pts);
    pair_clear_piece(&left, normal, q, need, depth - 1)
        && pair_clear_piece(&right, normal, q, need, depth - 1)
}

/// De Casteljau at `t = 1/2`: the control points of both halves of a swept triangle (per
/// corner `j`, the cubic with control points `pts[3k + j]`).
fn split_half(pts: &[V3; 12]) -> ([V3; 12], [V3; 12]) {
    let mut left = [V3::zeros(); 12];
    let mut right = [V3::zeros(); 12];
    for j in 0..3 {
        let (p0, p1, p2, p3) = (pts[j], pts[3 + j], pts[6 + j], pts[9 + j]);
        let p01 = (p0 + p1) * 0.5;
        let p12 = (p1 + p2) * 0.5;
        let p23 = (p2 + p3) * 0.5;
        let p012 = (p01 + p12) * 0.5;
        let p123 = (p12 + p23) * 0.5;
        let mid = (p012 + p123) * 0.5;
        left[j] = p0;
        left[3 + j] = p01;
        left[6 + j] = p012;
        left[9 + j] = mid;
        right[j] = mid;
        right[3 + j] = p123;
        right[6 + j] = p23;
        right[9 + j] = p3;
    }
    (left, right)
}

/// Whether the surfaces of `body` swept by `sw` stay at least `target` from every obstacle of
/// `scene` (module docs). `false` means not shown (the first pair that could not be
/// separated ends the search), not that they come closer.
pub(crate) fn sweep_clear(scene: &Scene, body: &MeshShape, sw: &Sweep, target: f64) -> bool {
    let need = target + sw.e;
    if !need.is_finite() {
        return false;
    }
    let (root_lo, root_hi) = sw.node_box(&body.nodes[0]);
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(64);
    let mut sub: Vec<u32> = Vec::with_capacity(64);
    for id in 0..scene.len() {
        let Some(obs) = scene.obstacle(id as u32) else {
            continue;
        };
        if box_node_bound(&root_lo, &root_hi, &obs.nodes[0]) >= need {
            continue;
        }
        pairs.clear();
        pairs.push((0, 0));
        while let Some((ia, ib)) = pairs.pop() {
            let a = &body.nodes[ia as usize];
            let b = &obs.nodes[ib as usize];
            if a.is_leaf() {
                let leaf = SweptLeaf::new(
                    sw,
                    &body.leaves[a.index as usize..(a.index + a.count) as usize],
                );
                if !leaf_clear(&leaf, obs, ib, need, &mut sub) {
                    return false;
                }
                continue;
            }
            // Split the body node unless the obstacle node is the larger inner node.
            let (lo, hi) = sw.node_box(a);
            let body_size = (hi - lo).norm() * 0.5;
            let children: [(u32, u32); 2] = if b.is_leaf() || body_size >= b.radius {
                [(a.index, ib), (a.index + 1, ib)]
            } else {
                [(ia, b.index), (ia, b.index + 1)]
            };
            for (ca, cb) in children {
                let (na, nb) = (&body.nodes[ca as usize], &obs.nodes[cb as usize]);
                let (lo, hi) = sw.node_box(na);
                if box_node_bound(&lo, &hi, nb) < need && sw.thin_axis_bound(na, nb) < need {
                    pairs.push((ca, cb));
                }
            }
        }
    }
    true
}

/// Descends `obs` from `root` against one swept body leaf.
fn leaf_clear(
    leaf: &SweptLeaf,
    obs: &MeshShape,
    root: u32,
    need: f64,
    stack: &mut Vec<u32>,
) -> bool {
    stack.clear();
    stack.push(root);
    while let Some(ni) = stack.pop() {
        let node = &obs.nodes[ni as usize];
        if box_node_bound(&leaf.lo, &leaf.hi, node) >= need || leaf.thin_axis_bound(node) >= need {
            continue;
        }
        if node.is_leaf() {
            for q in &obs.leaves[node.index as usize..(node.index + node.count) as usize] {
                for t in leaf.tris() {
                    if !pair_clear(t, q, need) {
                        return false;
                    }
                }
            }
            continue;
        }
        stack.push(node.index);
        stack.push(node.index + 1);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::obstacles::test_lcg as lcg;

    fn point(st: &mut u64, s: f64) -> V3 {
        V3::new(lcg(st) - 0.5, lcg(st) - 0.5, lcg(st) - 0.5) * s
    }

    /// Bernstein cubic at `t`.
    fn bern(y: [f64; 4], t: f64) -> f64 {
        let s = 1.0 - t;
        y[0] * s * s * s + 3.0 * y[1] * t * s * s + 3.0 * y[2] * t * t * s + y[3] * t * t * t
    }

    /// The cubic's minimum against dense sampling: never above a sample, and attained.
    #[test]
    fn cubic_min_is_the_minimum() {
        let mut st = 3u64;
        for case in 0..20000 {
            let mut y: [f64; 4] = std::array::from_fn(|_| 2.0 * lcg(&mut st) - 1.0);
            if case % 4 == 0 {
                // Nearly quadratic or linear: a ≈ 0.
                y[3] = 3.0 * y[2] - 3.0 * y[1] + y[0] + 1e-14 * (lcg(&mut st) - 0.5);
            }
            let m = cubic_min(y);
            let mut sampled = f64::INFINITY;
            for k in 0..=2000 {
                let v = bern(y, k as f64 / 2000.0);
                assert!(m <= v + 1e-12, "case {case}: {m} above {v}");
                sampled = sampled.min(v);
            }
            assert!(m >= sampled - 1e-6, "case {case}: {m} far below {sampled}");
        }
    }

    /// A random swept triangle: 12 control points around `c`.
    fn swept(st: &mut u64, c: &V3) -> [V3; 12] {
        std::array::from_fn(|_| c + point(st, 1.0))
    }

    /// The position of barycentric point `w` of the swept triangle at time `t`.
    fn at(pts: &[V3; 12], t: f64, w: [f64; 3]) -> V3 {
        let mut p = V3::zeros();
        for j in 0..3 {
            for i in 0..3 {
                p[i] += w[j] * bern([pts[j][i], pts[3 + j][i], pts[6 + j][i], pts[9 + j][i]], t);
            }
        }
        p
    }

    /// `separated` at the largest `need` it accepts never exceeds the distance between a
    /// sampled pose of the swept triangle and a point of the other triangle.
    #[test]
    fn separated_is_a_lower_bound() {
        let mut st = 7u64;
        for _ in 0..1500 {
            let off = point(&mut st, 4.0);
            let pts = swept(&mut st, &V3::zeros());
            let b: [V3; 3] = std::array::from_fn(|_| point(&mut st, 1.0) + off);
            let n = point(&mut st, 1.0).normalize();
            let (mut lo, mut hi) = (-10.0, 10.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if separated(&pts, &b, &n, mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if lo <= -10.0 + 1e-9 {
                continue;
            }
            for _ in 0..60 {
                let t = lcg(&mut st);
                let (u, v) = (lcg(&mut st), lcg(&mut st));
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let pa = at(&pts, t, [1.0 - u - v, u, v]);
                let (u, v) = (lcg(&mut st), lcg(&mut st));
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let pb = b[0] * (1.0 - u - v) + b[1] * u + b[2] * v;
                assert!(
                    lo <= (pa - pb).norm() + 1e-9,
                    "{lo} vs {}",
                    (pa - pb).norm()
                );
            }
        }
    }

    /// The halves' control points describe the same curves on `[0, 1/2]` and `[1/2, 1]`.
    #[test]
    fn split_half_reparametrises() {
        let mut st = 5u64;
        let pts = swept(&mut st, &V3::zeros());
        let (l, r) = split_half(&pts);
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            let w = [0.2, 0.3, 0.5];
            assert!((at(&l, t, w) - at(&pts, 0.5 * t, w)).norm() < 1e-14);
            assert!((at(&r, t, w) - at(&pts, 0.5 + 0.5 * t, w)).norm() < 1e-14);
        }
    }

    fn random_node(st: &mut u64, spread: f64) -> Node {
        let q = nalgebra::UnitQuaternion::from_scaled_axis(point(st, 6.0));
        let half = V3::new(lcg(st), lcg(st), lcg(st) * lcg(st) * lcg(st)) * 0.5;
        Node {
            center: point(st, spread),
            radius: half.norm(),
            half,
            axes: q.to_rotation_matrix().into_inner(),
            index: 0,
            count: 1,
        }
    }

    fn in_box(st: &mut u64, n: &Node) -> V3 {
        let l = V3::new(
            (2.0 * lcg(st) - 1.0) * n.half[0],
            (2.0 * lcg(st) - 1.0) * n.half[1],
            (2.0 * lcg(st) - 1.0) * n.half[2],
        );
        n.center + n.axes * l
    }

    /// The swept node's box and thin-axis bounds never exceed the distance between a body
    /// point of the node at a sampled time (`Σ b_k(t) (L_k y + o_k)`) and a point of the
    /// obstacle node (near-rigid maps, as the certificate's).
    #[test]
    fn swept_node_bounds_are_lower_bounds() {
        let mut st = 13u64;
        for _ in 0..1500 {
            let r0 = nalgebra::UnitQuaternion::from_scaled_axis(point(&mut st, 6.0));
            let l: [Matrix3<f64>; 4] = std::array::from_fn(|k| {
                let turn = nalgebra::UnitQuaternion::from_scaled_axis(point(&mut st, 0.3));
                (turn * r0).to_rotation_matrix().into_inner()
                    + Matrix3::from_fn(|_, _| 0.01 * (lcg(&mut st) - 0.5))
                    + Matrix3::identity() * (0.02 * k as f64)
            });
            let o: [V3; 4] = std::array::from_fn(|_| point(&mut st, 1.0));
            let sw = Sweep { l, o, e: 0.0 };
            let body = random_node(&mut st, 1.0);
            let obs = random_node(&mut st, 4.0);
            let (lo, hi) = sw.node_box(&body);
            let b = box_node_bound(&lo, &hi, &obs).max(sw.thin_axis_bound(&body, &obs));
            for _ in 0..40 {
                let y = in_box(&mut st, &body);
                let t = lcg(&mut st);
                let mut pa = V3::zeros();
                for i in 0..3 {
                    let c: [f64; 4] = std::array::from_fn(|k| (l[k] * y + o[k])[i]);
                    pa[i] = bern(c, t);
                }
                assert!(
                    pa.iter()
                        .zip(lo.iter().zip(hi.iter()))
                        .all(|(p, (a, b))| *a - 1e-12 <= *p && *p <= *b + 1e-12)
                );
                let pb = in_box(&mut st, &obs);
                assert!(b <= (pa - pb).norm() + 1e-9, "{b} vs {}", (pa - pb).norm());
            }
        }
    }

    /// The box–node bound never exceeds the distance between points of the two boxes.
    #[test]
    fn box_node_bound_is_a_lower_bound() {
        let mut st = 11u64;
        for _ in 0..3000 {
            let lo = point(&mut st, 2.0);
            let hi = lo + V3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st));
            let q = nalgebra::UnitQuaternion::from_scaled_axis(point(&mut st, 6.0));
            let axes = q.to_rotation_matrix().into_inner();
            let half = V3::new(lcg(&mut st), lcg(&mut st), lcg(&mut st)) * 0.5;
            let center = point(&mut st, 4.0);
            let node = Node {
                center,
                radius: half.norm(),
                half,
                axes,
                index: 0,
                count: 1,
            };
            let b = box_node_bound(&lo, &hi, &node);
            for _ in 0..40 {
                let pa = V3::new(
                    lo[0] + (hi[0] - lo[0]) * lcg(&mut st),
                    lo[1] + (hi[1] - lo[1]) * lcg(&mut st),
                    lo[2] + (hi[2] - lo[2]) * lcg(&mut st),
                );
                let l = V3::new(
                    (2.0 * lcg(&mut st) - 1.0) * half[0],
                    (2.0 * lcg(&mut st) - 1.0) * half[1],
                    (2.0 * lcg(&mut st) - 1.0) * half[2],
                );
                let pb = center + axes * l;
                assert!(b <= (pa - pb).norm() + 1e-12, "{b} vs {}", (pa - pb).norm());
            }
        }
    }
}
