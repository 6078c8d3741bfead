//! Does the fingertip fit at its contact? (beyond the paper, whose objects are convex.)
//!
//! A fingertip of radius ρ touching face f at **p** (outward normal **n**) has its centre
//! at **c** = **p** + ρ**n**. On a convex object nothing else is near; in a concavity (a
//! groove, a mug's handle, the inside of a bowl) another part of the object may be closer
//! than ρ to **c**, and the tip cannot be placed there at all. The check is exact on the
//! true triangles: the sphere fits iff **c** lies outside the solid and
//! dist(**c**, true surface) ≥ ρ − τ, with τ the facets' deviation bound (a contact on a
//! facet is within τ of the true surface) plus [`FIT_SLACK`]. A grasp with a contact whose
//! tip does not fit is no candidate; the reason names the face the tip would hit.

use grasp_core::{Polyhedron, StableGrasp};
use nalgebra::{Point3, Vector3};
use rapier3d_f64::parry::math::Vector;
use rapier3d_f64::parry::query::PointQuery;
use rapier3d_f64::parry::shape::{TriMesh, TriMeshFlags};

use crate::scene::closed_mesh;

/// Slack (m) on the fit test against round-off and the STL's f32 vertices.
pub(crate) const FIT_SLACK: f64 = 1e-4;

/// The object's true surface, ready for the fit test (world frame).
pub(crate) struct FitCheck {
    mesh: TriMesh,
    /// Whether the mesh is closed (then a centre inside the solid is told apart).
    solid: bool,
    tip_radius: f64,
    tolerance: f64,
}

/// Why a fingertip does not fit at a contact.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Misfit {
    /// Index of the contact (0, 1, 2).
    pub contact: usize,
    /// The contact's face.
    pub face: usize,
    /// The face the tip would hit.
    pub hits_face: usize,
    /// How deep (m) the tip would go into the object there.
    pub depth: f64,
}

impl std::fmt::Display for Misfit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the fingertip at contact {} (face {}) does not fit: it would go {:.1} mm into face {}",
            self.contact + 1,
            self.face,
            self.depth * 1e3,
            self.hits_face
        )
    }
}

impl FitCheck {
    /// The check for `object` (world frame) and fingertips of `tip_radius`; `None` when the
    /// object has no triangles to test against.
    pub(crate) fn new(object: &Polyhedron, tip_radius: f64) -> Option<Self> {
        let (vertices, triangles, solid) = match closed_mesh(object) {
            Some((v, t)) => (v, t, true),
            None => {
                let s = object.surface()?;
                let t = s.triangles.iter().map(|t| t.map(|i| i as u32)).collect();
                (s.vertices.clone(), t, false)
            }
        };
        let points: Vec<Vector> = vertices
            .iter()
            .map(|p| Vector::new(p.x, p.y, p.z))
            .collect();
        let flags = if solid {
            TriMeshFlags::ORIENTED
        } else {
            TriMeshFlags::empty()
        };
        let mesh = TriMesh::with_flags(points, triangles, flags).ok()?;
        let tolerance = object.approximation().map_or(0.0, |a| a.deviation_bound) + FIT_SLACK;
        Some(FitCheck {
            mesh,
            solid,
            tip_radius,
            tolerance,
        })
    }

    /// The first contact of `grasp` at which the tip does not fit on `object`, if any.
    pub(crate) fn misfit(&self, object: &Polyhedron, grasp: &StableGrasp) -> Option<Misfit> {
        let rho = self.tip_radius;
        grasp.contacts.iter().enumerate().find_map(|(i, c)| {
            let centre = c.point + c.normal * rho;
            let q = Vector::new(centre.x, centre.y, centre.z);
            let proj = self.mesh.project_local_point(q, false);
            let foot = Point3::new(proj.point.x, proj.point.y, proj.point.z);
            let gap = (foot - centre).norm();
            // The outward normal of the face hit points from the foot toward the centre,
            // or away from it when the centre is inside the solid.
            let (depth, outward) = if self.solid && proj.is_inside {
                (rho + gap, foot - centre)
            } else {
                (rho - gap, centre - foot)
            };
            (depth > self.tolerance).then(|| Misfit {
                contact: i,
                face: c.face,
                hits_face: nearest_face(object, &foot, &outward),
                depth,
            })
        })
    }
}

/// The face of `object` nearest to the surface point `x` (distance to its plane plus how
/// far `x` is beyond the face's circumscribed disc), preferring faces whose normal
/// points along `outward`.
fn nearest_face(object: &Polyhedron, x: &Point3<f64>, outward: &Vector3<f64>) -> usize {
    let score = |i: usize| {
        let f = &object.faces()[i];
        let radius = object
            .face_points(i)
            .map(|p| (p - f.centroid).norm())
            .fold(0.0, f64::max);
        let plane = (f.normal.dot(&x.coords) - f.offset).abs();
        let beyond = ((x - f.centroid).norm() - radius).max(0.0);
        let away = if f.normal.dot(outward) > 0.0 {
            0.0
        } else {
            1.0
        };
        away + plane + beyond
    };
    (0..object.face_count())
        .min_by(|&a, &b| score(a).total_cmp(&score(b)))
        .unwrap_or(0)
}
