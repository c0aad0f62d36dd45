//! The obstacle scene and its distance queries.

use nalgebra::Matrix3;

use super::distance::{PairResult, Xf, mesh_pair, points_pair};
use super::geom::V3;
use super::shape::{BodyShape, MeshShape, node_point_bound, volume_and_centroid};
use crate::error::{Error, ErrorKind, Result};
use crate::kinematics::Body;
use crate::kinematics::mesh::validate_closed_mesh;

/// A set of fixed obstacles: closed triangle meshes in world coordinates, each the bounded
/// solid its surface encloses. Ids are 0, 1, 2, ... in the order added.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    obstacles: Vec<MeshShape>,
}

/// Signed distance between a posed body and the scene, with the closest points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDistance {
    /// Signed distance: positive apart (exact Euclidean distance between the solids), 0
    /// touching, negative overlapping (minus a lower bound on the penetration depth; see
    /// [`crate::obstacles`]). When `exact` is false, a lower bound `≥ max_distance`.
    /// `+∞` for an empty scene.
    pub distance: f64,
    /// False when the query stopped early because the distance is at least `max_distance`.
    pub exact: bool,
    /// The obstacle realising the distance (`None` for an empty scene or an inexact result).
    pub obstacle: Option<u32>,
    /// World point of the body: the closest point when apart, the deepest point inside the
    /// obstacle (or the body surface point closest to the obstacle's deepest point) when
    /// overlapping.
    pub point_on_body: V3,
    /// World point of the obstacle, paired with `point_on_body`:
    /// `|point_on_body − point_on_obstacle| = |distance|`.
    pub point_on_obstacle: V3,
    /// Unit direction in which translating the body increases the signed distance fastest
    /// (the thesis' contact normal `n_c`, pointing out of the obstacle): apart
    /// `(point_on_body − point_on_obstacle) / distance`, overlapping
    /// `(point_on_obstacle − point_on_body) / depth`, touching the obstacle triangle's normal.
    pub normal: V3,
}

/// Signed distance from a point to the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointDistance {
    /// Smallest signed distance to an obstacle surface, negative inside an obstacle
    /// (`+∞` for an empty scene). When `exact` is false, a lower bound `≥ max_distance`.
    pub distance: f64,
    /// False when the query stopped early because the distance is at least `max_distance`.
    pub exact: bool,
    /// The obstacle realising the distance.
    pub obstacle: Option<u32>,
    /// The closest point on that obstacle's surface.
    pub closest: V3,
    /// Gradient of the signed distance (unit, pointing away from the obstacle; the surface's
    /// pseudo-normal when the point is on the surface).
    pub gradient: V3,
}

/// Scenes with at most this many triangles are rebuilt when moved ([`Scene::translated`]).
pub(crate) const REBUILD_TRIANGLES: usize = 50_000;

impl Scene {
    /// An empty scene.
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds an obstacle: a closed, consistently oriented triangle mesh with non-zero volume
    /// (either orientation). Returns its id. Errors name the obstacle id.
    pub fn add_obstacle(&mut self, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<u32> {
        let id = self.obstacles.len();
        if id >= u32::MAX as usize {
            return Err(Error::new(ErrorKind::Limit, "too many obstacles"));
        }
        let what = format!("obstacle {id}");
        validate_closed_mesh(vertices, triangles, &what)?;
        let (vol, _) = volume_and_centroid(vertices, triangles);
        let o = vertices.iter().fold(V3::zeros(), |s, v| s + V3::from(*v)) / vertices.len() as f64;
        let scale = vertices
            .iter()
            .map(|v| (V3::from(*v) - o).norm())
            .fold(0.0, f64::max);
        if !(vol.abs() > 1e-12 * scale.powi(3)) || !vol.is_finite() {
            return Err(Error::mesh(format!(
                "{what}: enclosed volume {:e} is zero or negligible (extent {scale:e}); an \
                 obstacle must enclose a solid",
                vol.abs()
            )));
        }
        let shape = MeshShape::from_validated(vertices, triangles)
            .map_err(|e| Error::new(e.kind, format!("{what}: {}", e.message)))?;
        self.obstacles
            .try_reserve(1)
            .map_err(|_| Error::new(ErrorKind::Limit, "cannot allocate obstacles"))?;
        self.obstacles.push(shape);
        Ok(id as u32)
    }

    /// The scene moved by `−offset` (every vertex `v ↦ v − offset`, rounded; the same ids),
    /// and the largest Euclidean distance between a moved vertex and the exact `v − offset`
    /// (0 when every vertex moved exactly, as vertices of about the magnitude of `offset` do
    /// by Sterbenz's lemma: then the result is the exact translate).
    ///
    /// Scenes of up to [`REBUILD_TRIANGLES`] triangles are rebuilt from the moved vertices
    /// and the outward triangles: the same geometry, hierarchies included, as a scene built at
    /// the moved coordinates, so that an exact translate of a problem is, in the local
    /// frame, bitwise the same problem. Larger ones copy the prepared geometry of every
    /// obstacle that moves exactly ([`MeshShape::translated_exactly`], linear in its size)
    /// and rebuild the others. Measured (one thread, busy host): 328k triangles rebuilt in
    /// 1.0–1.5 s, copied in 0.08–0.13 s; 82k in 0.28–0.32 s and 0.02–0.03 s. The copy keeps
    /// the hierarchy built at the old coordinates, which can break ties between equally
    /// close triangle pairs differently, and the full-shape method amplifies such
    /// differences (the 12-triangle test scene of `tests/offsets.rs` with the copy forced:
    /// motions 5e-8–1e-7 apart instead of the rounding of the offset).
    pub(crate) fn translated(&self, offset: &V3) -> Result<(Scene, f64)> {
        let mut out = Scene::new();
        out.obstacles
            .try_reserve_exact(self.obstacles.len())
            .map_err(|_| Error::new(ErrorKind::Limit, "cannot allocate obstacles"))?;
        let triangles: usize = self.obstacles.iter().map(|o| o.triangles.len()).sum();
        let copy = triangles > REBUILD_TRIANGLES;
        let mut worst: f64 = 0.0;
        for (id, o) in self.obstacles.iter().enumerate() {
            if copy && let Some(shape) = o.translated_exactly(offset)? {
                out.obstacles.push(shape);
                continue;
            }
            let mut vertices = Vec::new();
            vertices
                .try_reserve_exact(o.vertices.len())
                .map_err(|_| Error::new(ErrorKind::Limit, "cannot allocate mesh vertices"))?;
            for v in &o.vertices {
                let mut moved = [0.0; 3];
                let mut err2 = 0.0;
                for k in 0..3 {
                    let (s, e) = two_sum(v[k], -offset[k]);
                    moved[k] = s;
                    err2 += e * e;
                }
                worst = worst.max(err2.sqrt());
                vertices.push(moved);
            }
            let shape = MeshShape::from_validated(&vertices, &o.triangles)
                .map_err(|e| Error::new(e.kind, format!("obstacle {id}: {}", e.message)))?;
            out.obstacles.push(shape);
        }
        Ok((out, worst))
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// Whether the scene has no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// The prepared mesh of obstacle `id`.
    pub fn obstacle(&self, id: u32) -> Option<&MeshShape> {
        self.obstacles.get(id as usize)
    }

    /// Signed distance between `body` at the pose `x ↦ rotation·x + translation` (body frame
    /// → world) and the scene: the smallest over the obstacles of the body–obstacle signed
    /// distance (see the [module docs](crate::obstacles) for what negative values mean).
    ///
    /// `max_distance` (`+∞` for an exact answer; NaN counts as `+∞`) lets the query stop
    /// early: when the distance is at least `max_distance`, the result may be that bound with
    /// `exact = false`. Obstacles whose box is farther from the body's bounding sphere than
    /// the best distance so far are skipped without touching their meshes.
    pub fn body_distance(
        &self,
        body: &Body,
        rotation: &Matrix3<f64>,
        translation: &V3,
        max_distance: f64,
    ) -> BodyDistance {
        self.body_distance_within(body, rotation, translation, max_distance, 0.0)
    }

    /// [`body_distance`](Self::body_distance) up to an absolute tolerance `tol ≥ 0`, for
    /// callers that need a lower bound: the true signed distance is at least
    /// `distance − tol` and, when `exact` is set, at most `distance` (the returned points are
    /// a real pair at that distance). Results within `tol` of contact, and every
    /// penetration, are computed exactly. Much faster than the exact query for fine meshes
    /// near each other with nearly parallel faces, where thousands of triangle pairs lie
    /// within rounding of the minimum. Point-sampled bodies ignore `tol`. NaN or negative
    /// `tol` counts as 0.
    pub fn body_distance_within(
        &self,
        body: &Body,
        rotation: &Matrix3<f64>,
        translation: &V3,
        max_distance: f64,
        tol: f64,
    ) -> BodyDistance {
        let tol = if tol > 0.0 { tol } else { 0.0 };
        let max_distance = if max_distance.is_nan() {
            f64::INFINITY
        } else {
            max_distance
        };
        let mut result = BodyDistance {
            distance: f64::INFINITY,
            exact: true,
            obstacle: None,
            point_on_body: V3::zeros(),
            point_on_obstacle: V3::zeros(),
            normal: V3::zeros(),
        };
        if self.obstacles.is_empty() {
            return result;
        }
        let xf = Xf::new(rotation, translation);
        let props = body.mass_properties();
        let center = xf.apply(&props.barycenter);
        let radius = props.bounding_radius;
        let mut order: Vec<(f64, usize)> = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| (node_point_bound(&o.nodes[0], &center) - radius, i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = max_distance;
        let mut exact = false;
        for (lb, i) in order {
            if lb > 0.0 && lb >= best - tol {
                break;
            }
            let obs = &self.obstacles[i];
            let upper = best.max(0.0);
            let r = match body.shape() {
                BodyShape::Mesh(m) => mesh_pair(m, obs, &xf, upper, tol),
                BodyShape::Points(p) => points_pair(p, obs, &xf, upper),
            };
            let (d, pb, po, normal) = match r {
                PairResult::Beyond => continue,
                PairResult::Apart(f) => {
                    let n = (f.on_body - f.on_obstacle) / f.distance;
                    (f.distance, f.on_body, f.on_obstacle, n)
                }
                PairResult::Touching(f) => (
                    0.0,
                    f.on_body,
                    f.on_obstacle,
                    obs.normals[f.obstacle_triangle as usize],
                ),
                PairResult::Penetrating(p) => {
                    let n = (p.on_obstacle - p.on_body) / p.depth;
                    (-p.depth, p.on_body, p.on_obstacle, n)
                }
            };
            if d < best || (!exact && d <= best) {
                best = d;
                exact = true;
                result = BodyDistance {
                    distance: d,
                    exact: true,
                    obstacle: Some(i as u32),
                    point_on_body: pb,
                    point_on_obstacle: po,
                    normal,
                };
            }
        }
        if !exact {
            result.distance = max_distance;
            result.exact = false;
        }
        result
    }

    /// [`Scene::body_distance`] at a pose given in the body's principal frame (the frame of
    /// the optimisation nodes, [`crate::motion::Motion::principal_poses`]).
    pub fn body_distance_principal(
        &self,
        body: &Body,
        pose: &crate::kinematics::Pose,
        max_distance: f64,
    ) -> BodyDistance {
        let (r, t) = pose.to_user(body);
        self.body_distance(body, &r, &t, max_distance)
    }

    /// One vertex of every connected component of every obstacle (world coordinates).
    pub(crate) fn component_vertices(&self) -> impl Iterator<Item = V3> + '_ {
        self.obstacles
            .iter()
            .flat_map(|o| o.representatives.iter().map(|&v| o.vertices[v as usize]))
    }

    /// Signed distance from the world point `p` to the scene: the smallest over the obstacles
    /// of the signed distance to the obstacle's surface (negative inside it), with the closest
    /// surface point and the gradient. Inside overlapping obstacles this is the deepest single
    /// obstacle's value (the distance to the union's surface can only be larger in
    /// magnitude). `max_distance` as in [`Scene::body_distance`].
    pub fn point_distance(&self, p: &V3, max_distance: f64) -> PointDistance {
        let max_distance = if max_distance.is_nan() {
            f64::INFINITY
        } else {
            max_distance
        };
        let mut result = PointDistance {
            distance: f64::INFINITY,
            exact: true,
            obstacle: None,
            closest: V3::zeros(),
            gradient: V3::zeros(),
        };
        if self.obstacles.is_empty() {
            return result;
        }
        let mut order: Vec<(f64, usize)> = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| (node_point_bound(&o.nodes[0], p), i))
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = max_distance;
        let mut exact = false;
        for (lb, i) in order {
            if lb > 0.0 && lb >= best {
                break;
            }
            let obs = &self.obstacles[i];
            let (lo, hi) = obs.aabb();
            let in_box = (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]);
            // Outside the box the point is outside the solid: only a closer surface matters.
            // Inside the box it may be inside: then only a deeper inside point matters.
            let c = if in_box {
                let stop = if best < 0.0 { -best } else { f64::NEG_INFINITY };
                obs.closest(p, stop, f64::INFINITY)
            } else {
                obs.closest(p, f64::NEG_INFINITY, best.max(f64::MIN_POSITIVE))
            };
            let Some(c) = c else { continue };
            let d = if c.inside { -c.distance } else { c.distance };
            if d < best || (!exact && d <= best) {
                best = d;
                exact = true;
                let diff = p - c.point;
                let len = diff.norm();
                let gradient = if len > 1e-12 * (1.0 + p.amax()) {
                    if c.inside { -diff / len } else { diff / len }
                } else {
                    c.pseudo_normal.try_normalize(0.0).unwrap_or(V3::zeros())
                };
                result = PointDistance {
                    distance: d,
                    exact: true,
                    obstacle: Some(i as u32),
                    closest: c.point,
                    gradient,
                };
            }
        }
        if !exact {
            result.distance = max_distance;
            result.exact = false;
        }
        result
    }
}

/// `(s, e)` with `s = fl(a + b)` and `s + e = a + b` exactly (Knuth's TwoSum; no branch,
/// correct for any finite `a`, `b` whose sum does not overflow).
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-convex obstacle (a bumpy sphere) and a box, far from the origin.
    fn far_scene(at: [f64; 3]) -> Scene {
        let mut s = Scene::new();
        let (v, t) = crate::shapes::icosphere([1.0; 3], at, 3, |d| 1.0 + 0.3 * (5.0 * d.x).sin());
        s.add_obstacle(&v, &t).unwrap();
        let (v, t) =
            crate::shapes::icosphere([0.5, 0.2, 0.1], [at[0] + 2.0, at[1], at[2]], 1, |_| 1.0);
        s.add_obstacle(&v, &t).unwrap();
        s
    }

    /// The moved copy of exactly moving obstacles ([`MeshShape::translated_exactly`])
    /// answers point and body queries with the same distances as the obstacles rebuilt from
    /// the moved vertices ([`Scene::translated`] of a small scene), and as the original at
    /// the moved-back pose up to rounding; an inexact move is rebuilt and its rounding error
    /// reported.
    #[test]
    fn translated_scene_is_the_translate() {
        let at = [1e5 + 0.25, -2e5, 3e5 + 0.5];
        let s = far_scene(at);
        let offset = V3::new(1e5, -2e5, 3e5);
        let (rebuilt, err) = s.translated(&offset).unwrap();
        assert_eq!(err, 0.0);
        let copied = Scene {
            obstacles: s
                .obstacles
                .iter()
                .map(|o| o.translated_exactly(&offset).unwrap().expect("exact"))
                .collect(),
        };
        let (bv, bt) = crate::shapes::icosphere([0.3, 0.2, 0.1], [0.0; 3], 2, |_| 1.0);
        let body = Body::from_mesh(&bv, &bt).unwrap();
        let mut state = 7u64;
        let mut rnd = || crate::obstacles::test_lcg(&mut state) - 0.5;
        for _ in 0..2000 {
            let p = V3::new(0.25 + 6.0 * rnd(), 3.0 * rnd(), 0.5 + 3.0 * rnd());
            let a = copied.point_distance(&p, f64::INFINITY);
            let b = rebuilt.point_distance(&p, f64::INFINITY);
            assert_eq!(a.distance, b.distance, "at {p:?}");
            assert_eq!(a.obstacle, b.obstacle);
            let c = s.point_distance(&(p + offset), f64::INFINITY);
            assert!(
                (a.distance - c.distance).abs() <= 1e-9,
                "{} {}",
                a.distance,
                c.distance
            );
        }
        for _ in 0..300 {
            let p = V3::new(0.25 + 6.0 * rnd(), 3.0 * rnd(), 0.5 + 3.0 * rnd());
            let r = nalgebra::Rotation3::from_scaled_axis(V3::new(rnd(), rnd(), rnd()) * 6.0)
                .into_inner();
            let a = copied.body_distance(&body, &r, &p, f64::INFINITY);
            let b = rebuilt.body_distance(&body, &r, &p, f64::INFINITY);
            assert_eq!(a.distance, b.distance, "at {p:?}");
            let c = s.body_distance(&body, &r, &(p + offset), f64::INFINITY);
            assert!(
                (a.distance - c.distance).abs() <= 1e-9,
                "{} {}",
                a.distance,
                c.distance
            );
        }
        // An obstacle near the origin does not move exactly: rebuilt, error reported.
        let near_origin = far_scene([0.1, 0.2, 0.3]);
        assert!(
            near_origin.obstacles[0]
                .translated_exactly(&offset)
                .unwrap()
                .is_none()
        );
        let (n, err) = near_origin.translated(&offset).unwrap();
        assert!(err > 0.0 && err < 1e-10, "{err}");
        let p = V3::new(0.1, 0.2, 0.3) - offset;
        let d = n.point_distance(&p, f64::INFINITY).distance;
        assert!((d + 1.0).abs() < 0.31, "{d}");
    }

    /// The cost of moving a scene (`cargo test --release --lib translate_cost -- --ignored
    /// --nocapture`).
    #[test]
    #[ignore]
    fn translate_cost() {
        for sub in [4u32, 6, 7] {
            let (v, t) = crate::shapes::icosphere([1.0; 3], [1e5, 2e5, 3e5], sub, |_| 1.0);
            let mut s = Scene::new();
            s.add_obstacle(&v, &t).unwrap();
            let offset = V3::new(1e5, 2e5, 3e5);
            let t1 = std::time::Instant::now();
            let copied = s.obstacles[0].translated_exactly(&offset).unwrap();
            let copy = t1.elapsed().as_secs_f64();
            assert!(copied.is_some());
            let t2 = std::time::Instant::now();
            let (_, err) = s.translated(&V3::new(3e5, 2e5, 1e5)).unwrap();
            eprintln!(
                "triangles {}: copied in {copy:.3} s, rebuilt (inexact move, error {err:e}) in \
                 {:.3} s",
                t.len(),
                t2.elapsed().as_secs_f64()
            );
        }
    }
}
