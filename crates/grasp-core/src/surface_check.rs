//! The check of grasp contacts on the true surface ([`surface_check`]) and of faces lying
//! on it ([`face_on_surface`]).

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::polyhedron::bbox_diagonal;
use crate::{Polyhedron, StableGrasp};
use serde::{Deserialize, Serialize};

/// One contact re-checked on the true surface ([`surface_check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSurfaceCheck {
    /// Distance (m) from the contact point to the true surface.
    pub distance: f64,
    /// Outward unit normal of the true surface at the closest point.
    pub true_normal: [f64; 3],
    /// Friction-cone margin (rad): atan μ minus the angle between the contact force and
    /// the true inward normal; ≥ 0 when the force is inside the true cone.
    pub cone_margin: f64,
    /// Distance within the bound and the force inside the true cone.
    pub ok: bool,
}

/// The true-surface check of a grasp (see [`surface_check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceCheck {
    /// Distance bound (m): the approximation's `deviation_bound`, or for exact faces the
    /// default planarity tolerance (10⁻⁶ × the bounding-box diagonal).
    pub deviation_bound: f64,
    /// Whether the faces were approximating facets (else the check is against the exact
    /// faces themselves).
    pub approximated: bool,
    /// Per contact, contact order.
    pub contacts: Vec<ContactSurfaceCheck>,
    /// Every contact ok.
    pub passed: bool,
}

/// Re-checks each contact of `grasp` on the true surface of `poly` (§3's Coulomb cone,
/// `docs/design.md` §2.2). A contact's true-surface point is where the line through it
/// along its facet's normal meets the true surface ([`SurfaceMesh::project_along`]; the
/// closest point when the line misses, which the facet construction excludes): it must be
/// within the deviation bound, and the contact force must lie inside the friction cone of
/// half-angle atan μ about the **true** inward normal there. For exact faces (no
/// approximation) the true surface is the contact's own face.
pub fn surface_check(poly: &Polyhedron, grasp: &StableGrasp, mu: f64) -> SurfaceCheck {
    let half_angle = mu.atan();
    let (bound, approximated) = match poly.approximation() {
        Some(a) => (a.deviation_bound, true),
        None => (1e-6 * bbox_diagonal(poly.vertices()), false),
    };
    let contacts: Vec<ContactSurfaceCheck> = grasp
        .contacts
        .iter()
        .map(|c| {
            let (distance, normal) = match (poly.surface(), poly.face(c.face)) {
                (Some(s), facet) => {
                    let axis = facet.map_or(c.normal, |f| f.normal);
                    match s
                        .project_along(&c.point, &axis)
                        .or_else(|| s.closest_point(&c.point))
                    {
                        Some((_, n, d)) => (d, n),
                        None => (f64::INFINITY, c.normal),
                    }
                }
                (None, Some(f)) => ((f.normal.dot(&c.point.coords) - f.offset).abs(), f.normal),
                (None, None) => (f64::INFINITY, c.normal),
            };
            let cos = c.force_direction.dot(&-normal).clamp(-1.0, 1.0);
            let cone_margin = half_angle - cos.acos();
            ContactSurfaceCheck {
                distance,
                true_normal: normal.into(),
                cone_margin,
                ok: distance <= bound && cone_margin >= 0.0,
            }
        })
        .collect();
    let passed = contacts.iter().all(|c| c.ok);
    SurfaceCheck {
        deviation_bound: bound,
        approximated,
        contacts,
        passed,
    }
}

/// Whether face `f` of `poly` lies on its true surface ([`Polyhedron::surface`]), as far
/// as the contact check of [`surface_check`] can tell: its centroid and the midpoints
/// between the centroid and each loop vertex all project along the face's normal onto
/// the true surface within the check's distance bound. Always true without a separate
/// true surface or for an index out of range (nothing to say). Used to take a convex-hull
/// stand-in's faces that bridge an opening (a cup's lid) out of the contact regions.
/// O(k·F) for a face of k vertices and F true-surface triangles.
pub fn face_on_surface(poly: &Polyhedron, f: usize) -> bool {
    let (Some(surface), Some(face)) = (poly.surface(), poly.face(f)) else {
        return true;
    };
    let bound = poly
        .approximation()
        .map_or(1e-6 * bbox_diagonal(poly.vertices()), |a| a.deviation_bound);
    let c = face.centroid;
    std::iter::once(c)
        .chain(poly.face_points(f).map(|v| c + (v - c) * 0.5))
        .all(|p| {
            surface
                .project_along(&p, &face.normal)
                .is_some_and(|(_, _, d)| d <= bound)
        })
}
