//! Obstacles (thesis ch. 6): the scene, and the distance engine the obstacle methods build on.
//!
//! - [`Scene`] holds closed triangle meshes (validated; errors name the obstacle id), each
//!   prepared once as a [`MeshShape`]: outward orientation, face/edge/vertex pseudo-normals,
//!   edge topology, connected components and a bounding-volume hierarchy (oriented boxes and
//!   spheres).
//! - [`Scene::body_distance`]: the exact signed distance between a posed body (its mesh, or
//!   its sample points) and the scene, with the closest points, the contact normal and the
//!   obstacle id — for key validation, motion checks and the barrier manifold.
//! - [`Scene::point_distance`]: the signed distance of a point with its gradient — for the
//!   enclosing-ball method (VMDPO I) and point paths (VCDPO).
//! - [`field`]: the obstacles' signed distance field on a grid (with its interpolation error
//!   bound) and geodesic distances in free space with back-traced obstacle-avoiding paths.
//! - [`check`]: key validation and the clearance check of unconstrained motions.
//!
//! # What the signed distance means
//!
//! For a mesh body B at a pose and an obstacle O (both the bounded solids their surfaces
//! enclose):
//!
//! - **d > 0**: the solids are disjoint and `d` is the Euclidean distance between them (the
//!   distance between the surfaces; exact up to rounding).
//! - **d = 0**: the surfaces touch and no witness point (below) lies strictly inside the other
//!   solid.
//! - **d < 0**: the solids overlap (their surfaces cross, or one holds a component of the
//!   other) and `−d` is the largest distance to the other surface among the **witness
//!   points** lying inside the other solid: all vertices of B inside O, all vertices of O
//!   inside B, the midpoint of every piece of an edge of either mesh that runs inside the
//!   other solid between two crossings of its surface, the centroid of every triangle that
//!   intersects or touches a triangle of the other mesh, and B's and O's volume centroids
//!   (when inside their own solid and inside the other). Every witness is a point of one solid
//!   lying `−d` deep in the other, so **`−d` is a lower bound on the penetration depth** (the
//!   length of the shortest translation that separates the interiors); it equals it when the
//!   deepest point of the overlap is a vertex (vertex–face contact).
//!
//! In general position overlapping solids always have a witness strictly inside, so the
//! value is negative; it is 0 only for exactly touching solids and for degenerate overlaps in
//! which every witness lies on the other surface. It is never positive for overlapping
//! solids. The scene value is the smallest over the obstacles (overlapping obstacles are not
//! merged).
//!
//! For a body given as sample points, d is the smallest signed distance of a point to the
//! obstacle surfaces (negative inside: minus the depth of the deepest point).

pub mod ball;
pub mod barrier;
mod bvh;
pub mod certify;
pub mod check;
mod distance;
pub mod field;
pub mod frame;
pub mod full_shape;
pub mod geom;
pub mod sampling;
mod scene;
mod shape;
mod sweep;
pub mod vcdpo;

pub use certify::{Certificate, CertifyBudget, FailedInterval, certify_motion};
pub use check::{
    CLEARANCE_SUBSTEPS, MethodRan, MotionClearance, SceneMethod, SceneOptions, SceneReport,
    check_keys, motion_clearance, solve_in_scene,
};
pub use field::{DistanceField, FieldBound, GeodesicField, initial_curve};
pub use frame::{LocalFrame, LocalFrameReport};
pub use scene::{BodyDistance, PointDistance, Scene};
pub use shape::{BodyShape, MeshShape, PointShape};

/// A deterministic uniform `[0, 1)` generator for the unit tests of this module's files.
#[cfg(test)]
pub(crate) fn test_lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64) / ((1u64 << 53) as f64)
}
