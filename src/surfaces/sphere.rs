//! The round sphere, the built-in analytic surface.

use super::{Surface, SurfaceFailure, V3, add, norm, scale as vscale, sub};
use crate::error::{Error, Result, num};
use crate::motion::discretize::MAX_COORDINATE;

/// The sphere `‖x − c‖ = r`. Projection: `c + r (y − c)/‖y − c‖`, undefined at the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    center: V3,
    radius: f64,
}

impl Sphere {
    /// The sphere with `center` and `radius > 0` (finite, within the coordinate limit).
    pub fn new(center: [f64; 3], radius: f64) -> Result<Sphere> {
        if !center
            .iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE)
        {
            return Err(Error::invalid(format!(
                "sphere centre ({}, {}, {}) must be finite and within {MAX_COORDINATE:e}",
                num(center[0]),
                num(center[1]),
                num(center[2])
            )));
        }
        if !(radius > 0.0) || !(radius <= MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "sphere radius = {} must be positive, finite and at most {MAX_COORDINATE:e}",
                num(radius)
            )));
        }
        Ok(Sphere { center, radius })
    }

    /// The centre.
    pub fn center(&self) -> [f64; 3] {
        self.center
    }

    /// The radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

/// Points closer to the centre than this fraction of the radius have no usable projection.
const CENTRE_MARGIN: f64 = 1e-6;

impl Surface for Sphere {
    fn project(&self, y: &V3) -> std::result::Result<V3, SurfaceFailure> {
        let d = sub(y, &self.center);
        let l = norm(&d);
        if !(l > CENTRE_MARGIN * self.radius) || !l.is_finite() {
            return Err(SurfaceFailure::Ambiguous(format!(
                "({}, {}, {}) is within {CENTRE_MARGIN:e} radii of the sphere's centre, where \
                 the closest point is not unique",
                num(y[0]),
                num(y[1]),
                num(y[2])
            )));
        }
        Ok(add(&self.center, &vscale(&d, self.radius / l)))
    }

    fn normal(&self, x: &V3) -> std::result::Result<V3, SurfaceFailure> {
        let d = sub(x, &self.center);
        let l = norm(&d);
        if !(l > 0.0) {
            return Err(SurfaceFailure::Ambiguous(
                "normal at the sphere's centre".into(),
            ));
        }
        Ok(vscale(&d, 1.0 / l))
    }

    fn has_geodesic_paths(&self) -> bool {
        true
    }

    fn scale(&self) -> f64 {
        self.radius
    }

    fn geodesic_path(
        &self,
        a: &V3,
        b: &V3,
    ) -> Option<std::result::Result<Vec<V3>, SurfaceFailure>> {
        // The great-circle arc (slerp), undefined for antipodal points.
        let u = self.normal(a).ok()?;
        let v = self.normal(b).ok()?;
        let c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let s = norm(&super::cross(&u, &v));
        let angle = s.atan2(c);
        if s < 1e-9 && c < 0.0 {
            return Some(Err(SurfaceFailure::Ambiguous(
                "the points are antipodal: the great circle through them is not unique".into(),
            )));
        }
        let steps = 64;
        let mut out = Vec::with_capacity(steps + 1);
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            let (wa, wb) = if angle.abs() < 1e-12 {
                (1.0 - t, t)
            } else {
                (
                    ((1.0 - t) * angle).sin() / angle.sin(),
                    (t * angle).sin() / angle.sin(),
                )
            };
            let d = add(&vscale(&u, wa), &vscale(&v, wb));
            out.push(add(&self.center, &vscale(&d, self.radius / norm(&d))));
        }
        Some(Ok(out))
    }
}
