//! The moving body and the metric it induces on the kinematic image space (thesis ch. 2).
//!
//! The squared distance of two affine maps is the mass-weighted mean of the squared distances
//! of the body's points under both maps (eq. 2.2). Written per unit mass in the body's principal
//! frame (origin at the barycenter, axes along the eigenvectors of the second-moment tensor
//! `J = ∫ (x − s)(x − s)ᵀ dm`) it is diagonal (eq. 2.8–2.9):
//! `‖C‖² = ‖c0‖² + Σ_j w_j ‖c_j‖²` with `w_j = λ_j / m`.

use std::sync::Arc;

use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};

use crate::error::{Error, Result, num};
use crate::motion::discretize::MAX_COORDINATE;
use crate::obstacles::{BodyShape, MeshShape, PointShape};

/// Second moments below `DEGENERATE_MOMENT_FLOOR · λ_max` are raised to that value so that no
/// direction of rotation is invisible to the metric (thin rods, flat plates).
pub const DEGENERATE_MOMENT_FLOOR: f64 = 1e-4;

/// Bodies whose smallest second moment is at most this fraction of the largest are refused
/// as degenerate: collinear or coplanar points (`InvalidArgument`), a needle or a flat sliver
/// of a mesh (`InvalidMesh`).
const DEGENERATE_MOMENT_RATIO: f64 = 1e-12;

/// Mass properties of a body, as reported through `vm_body_mass_properties`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Total mass: the volume for a uniform-density mesh, the sum of weights for points.
    pub mass: f64,
    /// Barycenter in body coordinates.
    pub barycenter: Vector3<f64>,
    /// Eigenvalues of the central second-moment tensor J, ascending, as measured.
    pub second_moments: [f64; 3],
    /// The metric weights `max(λ_j, floor) / mass`, in the same axis order.
    pub metric_weights: [f64; 3],
    /// Eigenvalues of the angular inertia tensor `I = tr(J)·1 − J`, same axis order.
    pub principal_inertia: [f64; 3],
    /// Rotation from the principal frame to the body frame (columns are the principal axes).
    pub principal_frame: Matrix3<f64>,
    /// Largest distance from the barycenter to a vertex or sample point.
    pub bounding_radius: f64,
}

/// A rigid body: its mass distribution reduced to what the metric needs, and its geometry
/// (triangle mesh or sample points with a bounding-volume hierarchy, built once at creation
/// and shared by clones) for distance queries against obstacles.
#[derive(Debug, Clone)]
pub struct Body {
    props: MassProperties,
    shape: Arc<BodyShape>,
}

impl PartialEq for Body {
    fn eq(&self, other: &Self) -> bool {
        self.props == other.props
            && (Arc::ptr_eq(&self.shape, &other.shape) || self.shape == other.shape)
    }
}

impl Body {
    /// The body's mass properties.
    pub fn mass_properties(&self) -> &MassProperties {
        &self.props
    }

    /// The body's geometry in its own (user) frame.
    pub fn shape(&self) -> &BodyShape {
        &self.shape
    }

    /// Metric weights `w_j` of the rotation columns in the principal frame (per unit mass).
    pub fn weights(&self) -> [f64; 3] {
        self.props.metric_weights
    }

    /// Closest rigid pose (w-first quaternion, translation; user body frame) to the affine map
    /// `x ↦ A x + a` given as `(a, columns of A)`, with the exact uniqueness margin (Alg. 1).
    pub fn project_user_affine(&self, affine: &[f64]) -> ([f64; 4], [f64; 3], f64) {
        let p = &self.props;
        let a = Matrix3::from_column_slice(&affine[3..12]);
        let t = Vector3::new(affine[0], affine[1], affine[2]);
        // In the principal frame: A_p = A E, a0 = A s + a.
        let ap = a * p.principal_frame;
        let a0 = a * p.barycenter + t;
        let fit = crate::kinematics::pose::fit_rotation(&ap, &p.metric_weights);
        let r = fit.rotation * p.principal_frame.transpose();
        let tr = a0 - r * p.barycenter;
        let q =
            UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
        let q = UnitQuaternion::new_normalize(q.into_inner());
        ([q.w, q.i, q.j, q.k], tr.into(), fit.margin)
    }

    /// Builds a body from a closed, consistently oriented triangle mesh of uniform density.
    ///
    /// `vertices` are points in body coordinates, `triangles` index them. Inward-facing
    /// (negative-volume) meshes are accepted: the solid is the same.
    pub fn from_mesh(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Body> {
        crate::kinematics::mesh::validate_closed_mesh(vertices, triangles, "body mesh")?;
        // Integrate relative to the vertex centroid for accuracy far from the origin.
        let mut o = Vector3::zeros();
        for v in vertices {
            o += Vector3::from(*v);
        }
        o /= vertices.len() as f64;
        let mut vol = 0.0;
        let mut first = Vector3::zeros();
        let mut second = Matrix3::zeros();
        for t in triangles {
            let a = Vector3::from(vertices[t[0] as usize]) - o;
            let b = Vector3::from(vertices[t[1] as usize]) - o;
            let c = Vector3::from(vertices[t[2] as usize]) - o;
            // Signed tetrahedron (o, a, b, c).
            let det = a.dot(&b.cross(&c));
            let v = det / 6.0;
            vol += v;
            let sum = a + b + c;
            first += v * sum / 4.0;
            // ∫ x xᵀ over the tetrahedron with one vertex at the origin:
            // V/20 (Σ v_i v_iᵀ + (Σ v_i)(Σ v_i)ᵀ).
            second += (v / 20.0)
                * (a * a.transpose()
                    + b * b.transpose()
                    + c * c.transpose()
                    + sum * sum.transpose());
        }
        if vol < 0.0 {
            vol = -vol;
            first = -first;
            second = -second;
        }
        let scale = vertices
            .iter()
            .map(|v| (Vector3::from(*v) - o).norm())
            .fold(0.0, f64::max);
        if !(vol > 1e-12 * scale.powi(3)) || !vol.is_finite() {
            return Err(Error::mesh(format!(
                "body mesh: enclosed volume {vol:e} is zero or negligible (extent {scale:e}); \
                 a solid body needs positive volume"
            )));
        }
        let com = first / vol;
        let j = second - vol * com * com.transpose();
        let barycenter = com + o;
        let radius = vertices
            .iter()
            .map(|v| (Vector3::from(*v) - barycenter).norm())
            .fold(0.0, f64::max);
        let shape = BodyShape::Mesh(MeshShape::from_validated(vertices, triangles)?);
        Self::from_moments(vol, barycenter, j, radius, "body mesh", shape)
    }

    /// Builds a body from weighted sample points (`weights = None`: unit weights).
    pub fn from_points(points: &[[f64; 3]], weights: Option<&[f64]>) -> Result<Body> {
        if points.len() < 4 {
            return Err(Error::invalid(format!(
                "points: {} given, a body needs at least 4 non-coplanar points",
                points.len()
            )));
        }
        for (i, p) in points.iter().enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Err(Error::invalid(format!(
                    "points[{i}] = ({}, {}, {}) is not finite",
                    num(p[0]),
                    num(p[1]),
                    num(p[2])
                )));
            }
            if p.iter().any(|c| c.abs() > MAX_COORDINATE) {
                return Err(Error::invalid(format!(
                    "points[{i}] = ({:e}, {:e}, {:e}) exceeds the coordinate limit {MAX_COORDINATE:e}",
                    p[0], p[1], p[2]
                )));
            }
        }
        if let Some(w) = weights {
            for (i, &wi) in w.iter().enumerate() {
                if !(0.0..=MAX_COORDINATE).contains(&wi) {
                    return Err(Error::invalid(format!(
                        "weights[{i}] = {} must be finite, non-negative and at most \
                         {MAX_COORDINATE:e}",
                        num(wi)
                    )));
                }
            }
        }
        let weight = |i: usize| weights.map_or(1.0, |w| w[i]);
        let mass: f64 = (0..points.len()).map(weight).sum();
        if !(mass > 0.0) || !mass.is_finite() {
            return Err(Error::invalid(format!(
                "weights: total weight {} must be positive and finite",
                num(mass)
            )));
        }
        let mut com = Vector3::zeros();
        for (i, p) in points.iter().enumerate() {
            com += weight(i) * Vector3::from(*p);
        }
        com /= mass;
        let mut j = Matrix3::zeros();
        let mut radius: f64 = 0.0;
        for (i, p) in points.iter().enumerate() {
            let d = Vector3::from(*p) - com;
            j += weight(i) * d * d.transpose();
            if weight(i) > 0.0 {
                radius = radius.max(d.norm());
            }
        }
        let solid: Vec<[f64; 3]> = points
            .iter()
            .enumerate()
            .filter(|&(i, _)| weight(i) > 0.0)
            .map(|(_, p)| *p)
            .collect();
        let shape = BodyShape::Points(PointShape::new(&solid)?);
        Self::from_moments(mass, com, j, radius, "points", shape)
    }

    fn from_moments(
        mass: f64,
        barycenter: Vector3<f64>,
        j: Matrix3<f64>,
        bounding_radius: f64,
        what: &str,
        shape: BodyShape,
    ) -> Result<Body> {
        let j = 0.5 * (j + j.transpose());
        let eig = SymmetricEigen::new(j);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let lam = [
            eig.eigenvalues[order[0]].max(0.0),
            eig.eigenvalues[order[1]].max(0.0),
            eig.eigenvalues[order[2]].max(0.0),
        ];
        let lmax = lam[2];
        // A mesh that gets here encloses a volume, but one so thin (a needle, a flat sliver)
        // that its mass is collinear or coplanar to rounding: a mesh content problem
        // (VM_ERR_INVALID_MESH), as zero volume is; for points it is a bad argument.
        let is_mesh = matches!(shape, BodyShape::Mesh(_));
        let degenerate = |message: String| {
            if is_mesh {
                Error::mesh(message)
            } else {
                Error::invalid(message)
            }
        };
        if !(lmax > 0.0) || !lmax.is_finite() {
            return Err(degenerate(format!(
                "{what}: all points coincide (second moments are zero)"
            )));
        }
        if lam[0] <= DEGENERATE_MOMENT_RATIO * lmax {
            return Err(degenerate(if is_mesh {
                format!(
                    "{what}: the solid is a needle or a flat sliver (second moments {:e}, {:e}, \
                     {:e}: the smallest is below {DEGENERATE_MOMENT_RATIO:e} of the largest); a \
                     body needs extent in all three directions",
                    lam[0], lam[1], lam[2]
                )
            } else {
                format!(
                    "{what}: the mass is coplanar or collinear (second moments {:e}, {:e}, {:e}); \
                     at least 4 non-coplanar points are needed",
                    lam[0], lam[1], lam[2]
                )
            }));
        }
        let mut e = Matrix3::from_columns(&[
            eig.eigenvectors.column(order[0]).into_owned(),
            eig.eigenvectors.column(order[1]).into_owned(),
            eig.eigenvectors.column(order[2]).into_owned(),
        ]);
        if e.determinant() < 0.0 {
            e.set_column(2, &(-e.column(2)));
        }
        // Re-orthonormalise (the eigenvectors are orthonormal to rounding already).
        let e = UnitQuaternion::from_matrix(&e)
            .to_rotation_matrix()
            .into_inner();
        let floor = DEGENERATE_MOMENT_FLOOR * lmax;
        let tr = lam[0] + lam[1] + lam[2];
        let props = MassProperties {
            mass,
            barycenter,
            second_moments: lam,
            metric_weights: [
                lam[0].max(floor) / mass,
                lam[1].max(floor) / mass,
                lam[2].max(floor) / mass,
            ],
            principal_inertia: [tr - lam[0], tr - lam[1], tr - lam[2]],
            principal_frame: e,
            bounding_radius,
        };
        Ok(Body {
            props,
            shape: Arc::new(shape),
        })
    }
}
