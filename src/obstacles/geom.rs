//! Exact geometric primitives of the distance engine: closest points on triangles and
//! segments, triangle–triangle distance, and segment–triangle crossings.
//!
//! Everything is plain `f64` arithmetic on [`V3`]; results are exact up to rounding (no
//! iteration, no tolerance).

use nalgebra::Vector3;

/// The vector type of the engine.
pub type V3 = Vector3<f64>;

/// Where on a triangle a closest point lies. Edge `k` runs from corner `k` to corner `k + 1`
/// (mod 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// Corner `k`.
    Vertex(u8),
    /// The open edge from corner `k` to corner `k + 1`.
    Edge(u8),
    /// The open face.
    Face,
}

/// Closest point to `p` on the segment `[a, b]` and its parameter in `[0, 1]`.
#[inline]
pub fn closest_point_segment(p: &V3, a: &V3, b: &V3) -> (V3, f64) {
    let ab = b - a;
    let l2 = ab.norm_squared();
    if !(l2 > 0.0) {
        return (*a, 0.0);
    }
    let t = ((p - a).dot(&ab) / l2).clamp(0.0, 1.0);
    (a + ab * t, t)
}

/// Closest point to `p` on the triangle `abc` (Ericson, *Real-Time Collision Detection*,
/// 5.1.5) and the feature it lies on. Degenerate (zero-area) triangles are handled as the
/// union of their edges.
#[inline]
pub fn closest_point_triangle(p: &V3, a: &V3, b: &V3, c: &V3) -> (V3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let sum = va + vb + vc;
    if !(sum > 0.0) || !sum.is_finite() {
        return closest_on_edges(p, [a, b, c]);
    }
    let v = vb / sum;
    let w = vc / sum;
    (a + ab * v + ac * w, Feature::Face)
}

/// Closest point on the boundary of a (degenerate) triangle.
fn closest_on_edges(p: &V3, v: [&V3; 3]) -> (V3, Feature) {
    let mut best = (*v[0], Feature::Vertex(0));
    let mut best_d = f64::INFINITY;
    for k in 0..3 {
        let (x, t) = closest_point_segment(p, v[k], v[(k + 1) % 3]);
        let d = (p - x).norm_squared();
        if d < best_d {
            best_d = d;
            let f = if t <= 0.0 {
                Feature::Vertex(k as u8)
            } else if t >= 1.0 {
                Feature::Vertex(((k + 1) % 3) as u8)
            } else {
                Feature::Edge(k as u8)
            };
            best = (x, f);
        }
    }
    best
}

/// Closest points of the segments `[p1, q1]` and `[p2, q2]` (Ericson 5.1.9) and their squared
/// distance.
#[inline]
pub fn closest_segment_segment(p1: &V3, q1: &V3, p2: &V3, q2: &V3) -> (V3, V3, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let (s, t);
    if !(a > 0.0) && !(e > 0.0) {
        return (*p1, *p2, r.norm_squared());
    }
    if !(a > 0.0) {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if !(e > 0.0) {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1, c2, (c1 - c2).norm_squared())
}

/// Where the segment from `p` to `q` crosses the triangle `abc`: the parameter `t ∈ [0, 1]`
/// of the crossing and whether the segment enters the solid there (moves against the normal
/// `(b − a) × (c − a)`, outward for outward-oriented meshes).
///
/// The line test uses edge functions `(q − p)·((u − p) × (v − p))`, which change sign exactly
/// when an edge is traversed the other way, so a line through an edge shared by two triangles
/// is found by at least one of them (by both when it hits the edge exactly). A segment lying
/// in the triangle's plane does not cross it.
#[inline]
pub fn segment_crossing(p: &V3, q: &V3, a: &V3, b: &V3, c: &V3) -> Option<(f64, bool)> {
    let n = (b - a).cross(&(c - a));
    let sp = (p - a).dot(&n);
    let sq = (q - a).dot(&n);
    if (sp > 0.0 && sq > 0.0) || (sp < 0.0 && sq < 0.0) || (sp == 0.0 && sq == 0.0) {
        return None;
    }
    if !(sp.is_finite() && sq.is_finite()) {
        return None;
    }
    let d = q - p;
    let (pa, pb, pc) = (a - p, b - p, c - p);
    let e0 = d.dot(&pa.cross(&pb));
    let e1 = d.dot(&pb.cross(&pc));
    let e2 = d.dot(&pc.cross(&pa));
    let all_pos = e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0;
    let all_neg = e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0;
    if !(all_pos || all_neg) || (e0 == 0.0 && e1 == 0.0 && e2 == 0.0) {
        return None;
    }
    let t = (sp / (sp - sq)).clamp(0.0, 1.0);
    Some((t, sq < sp))
}

/// Result of [`triangle_distance`]: the distance and the closest points.
#[derive(Debug, Clone, Copy)]
pub struct TriTri {
    /// Euclidean distance (0 when the triangles intersect or touch).
    pub distance: f64,
    /// Closest point on the first triangle.
    pub p: V3,
    /// Closest point on the second triangle.
    pub q: V3,
}

/// Signed distances of the three corners of `t` from the plane through `o` with normal `n`,
/// and a lower bound on the distance of `t` from that plane's triangle: the smallest
/// |distance| when all three lie strictly on one side, else 0.
#[inline]
fn plane_bound(t: &[V3; 3], o: &V3, n: &V3) -> ([f64; 3], f64, bool) {
    let s = [(t[0] - o).dot(n), (t[1] - o).dot(n), (t[2] - o).dot(n)];
    if s[0] > 0.0 && s[1] > 0.0 && s[2] > 0.0 {
        (s, s[0].min(s[1]).min(s[2]), false)
    } else if s[0] < 0.0 && s[1] < 0.0 && s[2] < 0.0 {
        (s, -(s[0].max(s[1]).max(s[2])), false)
    } else {
        (s, 0.0, true)
    }
}

/// One side of the slab bound: (0 for `p`, 1 for `q`; the triangle; its normal; the other
/// triangle; the other's plane bound).
type SlabSide<'a> = (usize, &'a [V3; 3], &'a V3, &'a [V3; 3], f64);

/// Whether the unit normal `n` of `t` is accurate enough for an inside test and a plane
/// distance at rounding level: the sine of the angle at `t[0]` at least `1e-3` (the normal's
/// direction is then within about `1e-13` radians). Slivers and degenerate triangles (zero
/// normal) are not.
#[inline]
pub(crate) fn well_shaped(t: &[V3; 3], n: &V3) -> bool {
    let (a, b) = (t[1] - t[0], t[2] - t[0]);
    n.norm_squared() > 0.0
        && a.cross(&b).norm_squared() >= 1e-6 * a.norm_squared() * b.norm_squared()
}

/// Distance between the triangles `p` and `q` with unit normals `np`, `nq` (zero for
/// degenerate triangles), if it is below `upper`; `None` otherwise.
///
/// Intersecting triangles have distance 0 (found by segment–triangle crossings of the six
/// edges). Disjoint triangles have a closest pair on two edges or a corner over the inside
/// of the other triangle (a closest point on the other's boundary makes an edge–edge pair,
/// the corner being an end of its own edges): the distance is the smallest of the 9
/// edge–edge distances and the plane distances of the corners that project into the other
/// triangle, which the signs of the edge-slab bound below tell (slivers, whose normals are
/// not accurate enough for that, take the corner's closest point on the triangle). The
/// plane and slab bounds reject most pairs before that.
pub fn triangle_distance(p: &[V3; 3], np: &V3, q: &[V3; 3], nq: &V3, upper: f64) -> Option<TriTri> {
    let planar = |t: &[V3; 3], n: &V3| if well_shaped(t, n) { *n } else { V3::zeros() };
    triangle_distance_slabs(p, &planar(p, np), None, q, &planar(q, nq), upper)
}

/// [`triangle_distance`] for normals that are zero unless the triangle is
/// [`well_shaped`] (the plane and slab bounds and the inside test need accurate normals;
/// [`super::shape::LeafTri`] keeps them so), with the unit edge-slab normals of `p` and their
/// offsets given
/// (`p_slabs[k + 1] · x ≤ p_offs[k + 1]` inside edge `k`, from `p[k]` to `p[k + 1]`; entry 0
/// is the face normal), as [`super::distance`]'s leaf sets keep them: the slab bound of `p`
/// then needs three dot products per edge instead of a cross product and its norm.
#[inline]
pub(crate) fn triangle_distance_slabs(
    p: &[V3; 3],
    np: &V3,
    p_slabs: Option<(&[V3; 4], &[f64; 4])>,
    q: &[V3; 3],
    nq: &V3,
    upper: f64,
) -> Option<TriTri> {
    let (hp, lb_p, straddle_p) = plane_bound(p, &q[0], nq);
    let (hq, lb_q, straddle_q) = plane_bound(q, &p[0], np);
    // A zero normal (degenerate triangle) gives all-zero distances: "straddling", bound 0.
    if lb_p.max(lb_q) >= upper {
        return None;
    }
    // In-plane edge slabs: a triangle lies on the inner side of the plane through each of its
    // edges with outward normal `m = e × n` (|m| = |e|); the other triangle wholly beyond it
    // by `s / |m|` has every difference vector x − y with a component ≥ s / |m| along m̂ and,
    // orthogonal to it, a component ≥ h along n (its plane bound): its distance is at least
    // √((s / |m|)² + h²). The sum matters when both are near `upper`: facing meshes a
    // clearance apart, where the plane bound alone passes every pair with overlapping shadows
    // and the slab alone every pair less than `upper` apart in the plane.
    let upper2 = upper * upper;
    // `outside[side][v]`: corner `v` of the other triangle lies beyond an edge slab of
    // triangle `side` (0: p, 1: q), so it does not project into it.
    let mut outside = [[false; 3]; 2];
    if let Some((dirs, offs)) = p_slabs {
        let reach2 = upper2 - lb_q * lb_q;
        for k in 1..4 {
            let d = [
                dirs[k].dot(&q[0]) - offs[k],
                dirs[k].dot(&q[1]) - offs[k],
                dirs[k].dot(&q[2]) - offs[k],
            ];
            let s = d[0].min(d[1]).min(d[2]);
            if s > 0.0 && s * s >= reach2 {
                return None;
            }
            for v in 0..3 {
                outside[0][v] |= d[v] > 0.0;
            }
        }
    }
    let sides: &[SlabSide] = if p_slabs.is_some() {
        &[(1, q, nq, p, lb_p)]
    } else {
        &[(0, p, np, q, lb_q), (1, q, nq, p, lb_p)]
    };
    for &(side, t, n, o, h) in sides {
        for k in 0..3 {
            let m = (t[(k + 1) % 3] - t[k]).cross(n);
            let d = [
                (o[0] - t[k]).dot(&m),
                (o[1] - t[k]).dot(&m),
                (o[2] - t[k]).dot(&m),
            ];
            let s = d[0].min(d[1]).min(d[2]);
            let m2 = m.norm_squared();
            if s > 0.0 && s * s >= (upper2 - h * h) * m2 {
                return None;
            }
            for v in 0..3 {
                outside[side][v] |= d[v] > 0.0;
            }
        }
    }
    if straddle_p && straddle_q {
        for k in 0..3 {
            let (a, b) = (&p[k], &p[(k + 1) % 3]);
            if let Some((t, _)) = segment_crossing(a, b, &q[0], &q[1], &q[2]) {
                let x = a + (b - a) * t;
                return Some(TriTri {
                    distance: 0.0,
                    p: x,
                    q: x,
                });
            }
            let (a, b) = (&q[k], &q[(k + 1) % 3]);
            if let Some((t, _)) = segment_crossing(a, b, &p[0], &p[1], &p[2]) {
                let x = a + (b - a) * t;
                return Some(TriTri {
                    distance: 0.0,
                    p: x,
                    q: x,
                });
            }
        }
    }
    let mut best2 = upper * upper;
    let mut best: Option<(V3, V3)> = None;
    if !(upper.is_finite()) {
        best2 = f64::INFINITY;
    }
    // Corners over the other face (the usual closest pair of facing meshes), then the edges.
    let shaped = [np.norm_squared() > 0.0, nq.norm_squared() > 0.0];
    for v in 0..3 {
        // q's corner v over p, then p's corner v over q.
        for side in 0..2 {
            let (face, n, corner, h) = if side == 0 {
                (p, np, &q[v], hq[v])
            } else {
                (q, nq, &p[v], hp[v])
            };
            let (d2, x) = if !shaped[side] {
                let (x, _) = closest_point_triangle(corner, &face[0], &face[1], &face[2]);
                ((corner - x).norm_squared(), x)
            } else if !outside[side][v] {
                (h * h, corner - n * h)
            } else {
                continue;
            };
            if d2 < best2 {
                best2 = d2;
                best = Some(if side == 0 {
                    (x, *corner)
                } else {
                    (*corner, x)
                });
            }
        }
    }
    // The plane bounds are lower bounds of the distance: a corner over the face at the
    // larger one is a closest pair (facing meshes: the usual case), no edge pair is closer.
    let lb = lb_p.max(lb_q);
    if best.is_some() && best2 <= lb * lb {
        return best.map(|(a, b)| TriTri {
            distance: best2.sqrt(),
            p: a,
            q: b,
        });
    }
    for i in 0..3 {
        let (p1, q1) = (&p[i], &p[(i + 1) % 3]);
        for j in 0..3 {
            let (p2, q2) = (&q[j], &q[(j + 1) % 3]);
            let (c1, c2, d2) = closest_segment_segment(p1, q1, p2, q2);
            if d2 < best2 {
                best2 = d2;
                best = Some((c1, c2));
            }
        }
    }
    best.map(|(a, b)| TriTri {
        distance: best2.sqrt(),
        p: a,
        q: b,
    })
}

/// Unit normal of the triangle (zero when degenerate).
pub fn unit_normal(a: &V3, b: &V3, c: &V3) -> V3 {
    let n = (b - a).cross(&(c - a));
    let l = n.norm();
    if l > 0.0 && l.is_finite() {
        n / l
    } else {
        V3::zeros()
    }
}

/// Samples evenly spaced by arc length along a polyline whose vertices have the cumulative
/// lengths `cum` (`cum[0] = 0`, non-decreasing, at least two entries): for each of the
/// `count` samples at `total · k / (count − 1)`, the segment it falls in and its fraction
/// there (0 on segments of length 0). Shared by the point resampling of the geodesic starts
/// and the pose resampling of the planner's paths.
pub(crate) fn arc_length_samples(cum: &[f64], count: usize) -> Vec<(usize, f64)> {
    let total = cum[cum.len() - 1];
    let mut out = Vec::with_capacity(count);
    let mut seg = 0;
    for k in 0..count {
        let s = total * k as f64 / (count - 1) as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let len = cum[seg + 1] - cum[seg];
        let u = if len > 0.0 {
            ((s - cum[seg]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push((seg, u));
    }
    out
}

/// A deterministic xorshift generator of numbers in [−1, 1) for the randomised unit tests.
#[cfg(test)]
pub(crate) fn test_rng(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, z: f64) -> V3 {
        V3::new(x, y, z)
    }

    #[test]
    fn crossing_directions() {
        let (a, b, c) = (v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0));
        let (t, entering) =
            segment_crossing(&v(0.2, 0.2, 1.0), &v(0.2, 0.2, -1.0), &a, &b, &c).unwrap();
        assert!((t - 0.5).abs() < 1e-15 && entering);
        let (_, entering) =
            segment_crossing(&v(0.2, 0.2, -1.0), &v(0.2, 0.2, 3.0), &a, &b, &c).unwrap();
        assert!(!entering);
        assert!(segment_crossing(&v(2.0, 2.0, 1.0), &v(2.0, 2.0, -1.0), &a, &b, &c).is_none());
        assert!(segment_crossing(&v(0.2, 0.2, 1.0), &v(0.2, 0.2, 0.5), &a, &b, &c).is_none());
    }

    #[test]
    fn triangle_pairs() {
        let p = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let np = unit_normal(&p[0], &p[1], &p[2]);
        // Vertex over the face.
        let q = [v(0.2, 0.2, 0.5), v(0.3, 0.2, 2.0), v(0.2, 0.3, 2.0)];
        let nq = unit_normal(&q[0], &q[1], &q[2]);
        let r = triangle_distance(&p, &np, &q, &nq, f64::INFINITY).unwrap();
        assert!((r.distance - 0.5).abs() < 1e-15);
        // Crossing: distance 0.
        let q = [v(0.2, 0.2, -0.5), v(0.3, 0.2, 2.0), v(0.2, 0.3, 2.0)];
        let nq = unit_normal(&q[0], &q[1], &q[2]);
        let r = triangle_distance(&p, &np, &q, &nq, f64::INFINITY).unwrap();
        assert_eq!(r.distance, 0.0);
        // Edge–edge.
        let q = [v(2.0, -1.0, 1.0), v(-1.0, 2.0, 1.0), v(0.5, 0.5, 3.0)];
        let nq = unit_normal(&q[0], &q[1], &q[2]);
        let r = triangle_distance(&p, &np, &q, &nq, f64::INFINITY).unwrap();
        assert!((r.distance - 1.0).abs() < 1e-15, "{}", r.distance);
        assert!(triangle_distance(&p, &np, &q, &nq, 0.9).is_none());
    }

    /// The triangle distance by all 15 features (9 edge–edge, 6 corner–triangle closest
    /// points) and the six edge crossings, without bounds or shortcuts.
    fn reference_distance(p: &[V3; 3], q: &[V3; 3]) -> f64 {
        for k in 0..3 {
            if segment_crossing(&p[k], &p[(k + 1) % 3], &q[0], &q[1], &q[2]).is_some()
                || segment_crossing(&q[k], &q[(k + 1) % 3], &p[0], &p[1], &p[2]).is_some()
            {
                return 0.0;
            }
        }
        let mut best = f64::INFINITY;
        for i in 0..3 {
            for j in 0..3 {
                let (_, _, d2) =
                    closest_segment_segment(&p[i], &p[(i + 1) % 3], &q[j], &q[(j + 1) % 3]);
                best = best.min(d2);
            }
            let (x, _) = closest_point_triangle(&p[i], &q[0], &q[1], &q[2]);
            best = best.min((p[i] - x).norm_squared());
            let (x, _) = closest_point_triangle(&q[i], &p[0], &p[1], &p[2]);
            best = best.min((q[i] - x).norm_squared());
        }
        best.sqrt()
    }

    /// The evaluation from corner-over-face plane distances and edge pairs, pruned by the
    /// bounds, equals the unpruned 15-feature one, with and without precomputed slabs, and
    /// its points are on the triangles at that distance: facing pairs (corners over faces),
    /// random pairs, crossing pairs, slivers and degenerate triangles.
    #[test]
    fn triangle_distance_matches_all_features() {
        let mut rnd = test_rng(0x51_7cc1_b727_220a);
        let mut over_face = 0;
        for case in 0..20_000 {
            let mut p = [0, 1, 2].map(|_| V3::new(rnd(), rnd(), 0.1 * rnd()));
            let shift = match case % 4 {
                0 => V3::new(rnd(), rnd(), 0.2 + 0.05 * rnd()),
                1 => V3::new(2.0 * rnd(), 2.0 * rnd(), 2.0 * rnd()),
                2 => V3::new(0.3 * rnd(), 0.3 * rnd(), 0.05 * rnd()),
                _ => V3::new(rnd(), rnd(), 0.5 * rnd()),
            };
            let mut q = [0, 1, 2].map(|_| shift + V3::new(rnd(), rnd(), 0.1 * rnd()) * 0.7);
            if case % 97 == 0 {
                p[2] = p[0] + (p[1] - p[0]) * 0.3; // a sliver of zero area
            }
            if case % 89 == 0 {
                q[1] = q[0];
            }
            let (np, nq) = (
                unit_normal(&p[0], &p[1], &p[2]),
                unit_normal(&q[0], &q[1], &q[2]),
            );
            let r = triangle_distance(&p, &np, &q, &nq, f64::INFINITY).expect("no cut-off");
            let reference = reference_distance(&p, &q);
            // Never pruned below a cut-off just above it (degenerate triangles included,
            // whose computed normals are noise).
            if reference > 0.0 {
                assert!(
                    triangle_distance(&p, &np, &q, &nq, reference * (1.0 + 1e-9)).is_some(),
                    "case {case}: pruned"
                );
            }
            // The same with p's unit slab normals given, as the leaf sets pass them (and
            // their normals: zero unless well shaped).
            let (np, nq) = (
                if well_shaped(&p, &np) {
                    np
                } else {
                    V3::zeros()
                },
                if well_shaped(&q, &nq) {
                    nq
                } else {
                    V3::zeros()
                },
            );
            let mut dirs = [np, V3::zeros(), V3::zeros(), V3::zeros()];
            let mut offs = [np.dot(&p[0]), 0.0, 0.0, 0.0];
            for j in 0..3 {
                if let Some(m) = (p[(j + 1) % 3] - p[j]).cross(&np).try_normalize(0.0) {
                    dirs[j + 1] = m;
                    offs[j + 1] = m.dot(&p[j]);
                }
            }
            let rs = triangle_distance_slabs(&p, &np, Some((&dirs, &offs)), &q, &nq, f64::INFINITY)
                .expect("no cut-off");
            assert!((rs.distance - reference).abs() <= 1e-12 * (1.0 + reference));
            assert!(
                (r.distance - reference).abs() <= 1e-12 * (1.0 + reference),
                "case {case}: {} vs {reference}",
                r.distance
            );
            assert!(((r.p - r.q).norm() - r.distance).abs() <= 1e-12 * (1.0 + reference));
            // The points lie on their triangles: in the plane and inside the three edge
            // slabs (checked directly; closest_point_triangle itself is off by up to ~1e-12
            // on slivers). Degenerate triangles have no reliable plane.
            fn off_triangle(x: &V3, t: &[V3; 3], n: &V3) -> f64 {
                let mut off = (x - t[0]).dot(n).abs();
                for k in 0..3 {
                    let m = (t[(k + 1) % 3] - t[k]).cross(n).normalize();
                    off = off.max((x - t[k]).dot(&m));
                }
                off
            }
            if well_shaped(&p, &np) && well_shaped(&q, &nq) {
                assert!(
                    off_triangle(&r.p, &p, &np) <= 1e-12 && off_triangle(&r.q, &q, &nq) <= 1e-12,
                    "case {case}"
                );
            }
            // A corner strictly over the other's face: the case the plane distance decides.
            let inside = |x: &V3, t: &[V3; 3], n: &V3| {
                (0..3).all(|k| (x - t[k]).dot(&(t[(k + 1) % 3] - t[k]).cross(n)) < -1e-9)
            };
            if r.distance > 0.0
                && ((q.contains(&r.q) && inside(&r.p, &p, &np))
                    || (p.contains(&r.p) && inside(&r.q, &q, &nq)))
            {
                over_face += 1;
            }
        }
        assert!(over_face > 1000, "{over_face}");
    }

    /// The pruning bounds never reject a pair below the cut-off: with a cut-off just above
    /// the exact distance every pair is found, with one just below none is, over random
    /// pairs — many of them facing each other a small gap apart with lateral offsets, where
    /// the plane and slab bounds combine.
    #[test]
    fn pruning_keeps_every_pair_below_the_cutoff() {
        let mut rnd = test_rng(0x9e37_79b9_7f4a_7c15);
        let mut checked = 0;
        for case in 0..20_000 {
            // Nearly flat triangles in the xy-plane, as on facing fine meshes.
            fn tri(rnd: &mut impl FnMut() -> f64, scale: f64, shift: V3) -> [V3; 3] {
                [0, 1, 2].map(|_| shift + V3::new(rnd(), rnd(), rnd() * 0.1) * scale)
            }
            let p = tri(&mut rnd, 1.0, V3::zeros());
            let gap = 0.05 * (1.0 + rnd());
            let shift = if case % 2 == 0 {
                V3::new(2.0 * rnd(), 2.0 * rnd(), gap + 0.1)
            } else {
                V3::new(3.0 * rnd(), 3.0 * rnd(), 3.0 * rnd())
            };
            let scale = 0.3 + rnd().abs();
            let q = tri(&mut rnd, scale, shift);
            let (np, nq) = (
                unit_normal(&p[0], &p[1], &p[2]),
                unit_normal(&q[0], &q[1], &q[2]),
            );
            let exact = triangle_distance(&p, &np, &q, &nq, f64::INFINITY)
                .unwrap()
                .distance;
            // Dense barycentric samples: never closer than the exact distance.
            let k = 6;
            for (a, b) in (0..=k).flat_map(|a| (0..=k - a).map(move |b| (a, b))) {
                let (u, w) = (a as f64 / k as f64, b as f64 / k as f64);
                let x = p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * w;
                let (y, _) = closest_point_triangle(&x, &q[0], &q[1], &q[2]);
                assert!((x - y).norm() >= exact - 1e-12);
            }
            if exact <= 0.0 {
                continue;
            }
            let found = triangle_distance(&p, &np, &q, &nq, exact * (1.0 + 1e-9))
                .expect("a pair below the cut-off is never pruned");
            assert!((found.distance - exact).abs() <= 1e-12 * (1.0 + exact));
            assert!(triangle_distance(&p, &np, &q, &nq, exact * (1.0 - 1e-9)).is_none());
            checked += 1;
        }
        assert!(checked > 15_000, "{checked}");
    }
}
