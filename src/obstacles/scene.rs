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
