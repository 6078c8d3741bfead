//! parry shapes for the model's `<collision>` geometry and for obstacles.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::shape::SharedShape;

use super::convert::point_to_glam;
use crate::error::Error;
use crate::model::types::{Geometry, Link, LinkShape};

/// One collision shape of the robot, ready for parry.
#[derive(Clone)]
pub(crate) struct LinkCollisionShape {
    /// Link index.
    pub link: usize,
    /// Index among the link's `<collision>` elements.
    pub index: usize,
    /// Pose of the parry shape in the link frame (URDF origin, plus the z→y axis
    /// correction for cylinders: parry's cylinder axis is local y).
    pub local: Isometry3<f64>,
    /// The shape.
    pub shape: SharedShape,
    /// For capsules: the core segment and the radius. A capsule is its segment dilated by
    /// the radius, so its contact is the segment's contact shifted by the radius; this
    /// avoids EPA (expensive) whenever the segment itself is outside the other body.
    pub round: Option<(SharedShape, f64)>,
}

impl std::fmt::Debug for LinkCollisionShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkCollisionShape")
            .field("link", &self.link)
            .field("index", &self.index)
            .field("local", &self.local)
            .finish_non_exhaustive()
    }
}

/// Rotation taking parry's cylinder axis (y) onto the URDF cylinder axis (z): Rx(π/2)·ŷ = ẑ.
pub(crate) fn y_to_z() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

/// parry shape of a geometry, and the extra local rotation it needs (cylinders).
pub(crate) fn parry_shape(
    g: &Geometry,
    what: &dyn Fn() -> String,
) -> Result<(SharedShape, Option<UnitQuaternion<f64>>), Error> {
    Ok(match g {
        Geometry::Box { half_extents: h } => (SharedShape::cuboid(h.x, h.y, h.z), None),
        Geometry::Sphere { radius } => (SharedShape::ball(*radius), None),
        Geometry::Cylinder { radius, length } => {
            (SharedShape::cylinder(length / 2.0, *radius), Some(y_to_z()))
        }
        Geometry::Capsule { radius, length } => {
            (SharedShape::capsule_z(length / 2.0, *radius), None)
        }
        Geometry::ConvexHull { points, .. } => (convex_hull(points, what)?, None),
        Geometry::Mesh { .. } => {
            return Err(Error::InvalidShape {
                what: what(),
                message: "visual mesh used as a collision shape".into(),
            });
        }
    })
}

/// Convex hull of points as a parry shape.
pub(crate) fn convex_hull(
    points: &[Point3<f64>],
    what: &dyn Fn() -> String,
) -> Result<SharedShape, Error> {
    let pts: Vec<_> = points.iter().map(point_to_glam).collect();
    SharedShape::convex_hull(&pts).ok_or_else(|| Error::InvalidShape {
        what: what(),
        message: format!(
            "the convex hull of {} points is degenerate (flat or too few points)",
            points.len()
        ),
    })
}

/// Whether `link.collision[k..k + 3]` is a cylinder followed by a sphere of its radius on
/// each end of its axis (either order; 1e-9 relative): the URDF 1.0 spelling of a capsule.
fn capsule_triple(shapes: &[LinkShape], k: usize) -> Option<Geometry> {
    let Geometry::Cylinder { radius, length } = shapes.get(k)?.geometry else {
        return None;
    };
    let tol = 1e-9 * radius.max(length).max(1.0);
    let ends = [-0.5 * length, 0.5 * length].map(|z| shapes[k].origin * Point3::new(0.0, 0.0, z));
    let sphere_at = |s: &LinkShape| match s.geometry {
        Geometry::Sphere { radius: r } if (r - radius).abs() <= tol => {
            Some(Point3::from(s.origin.translation.vector))
        }
        _ => None,
    };
    let (a, b) = (
        sphere_at(shapes.get(k + 1)?)?,
        sphere_at(shapes.get(k + 2)?)?,
    );
    let near = |p: Point3<f64>, q: Point3<f64>| (p - q).norm() <= tol;
    ((near(a, ends[0]) && near(b, ends[1])) || (near(a, ends[1]) && near(b, ends[0])))
        .then_some(Geometry::Capsule { radius, length })
}

/// The parry shapes of every link's `<collision>` elements. A cylinder capped by two
/// spheres ([`capsule_triple`]) becomes one capsule (the same solid, one exact query),
/// reported under the cylinder's index.
pub(crate) fn build_link_shapes(links: &[Link]) -> Result<Vec<LinkCollisionShape>, Error> {
    let mut out = Vec::new();
    for (li, link) in links.iter().enumerate() {
        let mut k = 0;
        while k < link.collision.len() {
            let s = &link.collision[k];
            let capsule = capsule_triple(&link.collision, k);
            let geometry = capsule.as_ref().unwrap_or(&s.geometry);
            let what = || format!("link `{}` collision {k}", link.name);
            let (shape, rot) =
                parry_shape(geometry, &what).map_err(|e| match (e, &s.geometry) {
                    (Error::InvalidShape { message, .. }, Geometry::ConvexHull { path, .. }) => {
                        Error::BadMesh {
                            link: link.name.clone(),
                            path: path.display().to_string(),
                            message,
                        }
                    }
                    (e, _) => e,
                })?;
            let mut local = s.origin;
            if let Some(r) = rot {
                local.rotation *= r;
            }
            let round = match *geometry {
                Geometry::Capsule { radius, length } => {
                    let h = length / 2.0;
                    let seg = parry3d_f64::shape::Segment::new(
                        parry3d_f64::math::Vector::new(0.0, 0.0, -h),
                        parry3d_f64::math::Vector::new(0.0, 0.0, h),
                    );
                    Some((SharedShape::new(seg), radius))
                }
                _ => None,
            };
            out.push(LinkCollisionShape {
                link: li,
                index: k,
                local,
                shape,
                round,
            });
            k += if capsule.is_some() { 3 } else { 1 };
        }
    }
    Ok(out)
}

impl LinkCollisionShape {
    /// The shape for exact queries: the capsule core and its radius, or the shape and 0.
    pub(crate) fn geometry(&self) -> (&dyn parry3d_f64::shape::Shape, f64) {
        match &self.round {
            Some((core, r)) => (&**core, *r),
            None => (&*self.shape, 0.0),
        }
    }
}
