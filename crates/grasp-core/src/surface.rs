//! The true surface behind a polyhedron's faces: the triangle mesh that planar facets
//! approximate (or that a convex-hull stand-in covers), and the record of the approximation.
//! Pure geometry and data (the contact check's result types), below
//! [`crate::polyhedron`], [`crate::approx`] and [`crate::surface_check()`].

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// What the planar approximation did (the object record of a report).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Approximation {
    /// Guaranteed largest distance (m) of a facet point from the true surface.
    pub deviation_bound: f64,
    /// Measured largest distance (m) of a true-surface vertex from its facet's plane
    /// (checked ≤ `deviation_bound / 2`).
    pub max_plane_distance: f64,
    /// Planar facets (the polyhedron's faces).
    pub facets: usize,
    /// Triangles of the true surface.
    pub surface_triangles: usize,
}

/// A triangle mesh: the true surface of an approximated object (closed), or the open mesh
/// behind a convex-hull stand-in (consistently oriented, outward by its signed volume).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
}

impl SurfaceMesh {
    /// The mesh with every vertex mapped by `f` (a rigid motion or a scale).
    pub fn map_points(&self, f: impl Fn(Point3<f64>) -> Point3<f64>) -> Self {
        Self {
            vertices: self.vertices.iter().map(|&p| f(p)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Where the line through `p` along the unit direction `n` meets the surface nearest to
    /// `p`, among triangles facing the same way (normal · `n` > 0): the point, that
    /// triangle's outward unit normal and the distance. The true-surface point of a facet
    /// point is found so (the facet's triangles project one-to-one onto it, module docs).
    /// O(F), like [`SurfaceMesh::closest_point`].
    pub fn project_along(
        &self,
        p: &Point3<f64>,
        n: &Vector3<f64>,
    ) -> Option<(Point3<f64>, Vector3<f64>, f64)> {
        let mut best: Option<(Point3<f64>, Vector3<f64>, f64)> = None;
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i]);
            let nt = (b - a).cross(&(c - a));
            let along = nt.dot(n);
            if !(along > 0.0) {
                continue;
            }
            let s = nt.dot(&(a - p)) / along;
            if best.is_some_and(|(_, _, d)| s.abs() >= d) {
                continue;
            }
            let q = p + n * s;
            // Inside (boundary included, with round-off slack) by the signed sub-areas.
            let slack = -1e-12 * nt.norm_squared();
            let inside = [(a, b), (b, c), (c, a)]
                .iter()
                .all(|(u, v)| (v - u).cross(&(q - u)).dot(&nt) >= slack);
            if inside {
                best = Some((q, nt.normalize(), s.abs()));
            }
        }
        best
    }

    /// The closest point of the surface to `p`, with its triangle's outward unit normal
    /// and the distance (exhaustive over the triangles: O(F), done for a grasp's three
    /// contacts only).
    pub fn closest_point(&self, p: &Point3<f64>) -> Option<(Point3<f64>, Vector3<f64>, f64)> {
        let mut best: Option<(Point3<f64>, usize, f64)> = None;
        for (ti, t) in self.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|i| self.vertices[i]);
            let q = closest_on_triangle(p, &a, &b, &c);
            let d = (q - p).norm_squared();
            if best.is_none_or(|(_, _, bd)| d < bd) {
                best = Some((q, ti, d));
            }
        }
        let (q, ti, d) = best?;
        let [a, b, c] = self.triangles[ti].map(|i| self.vertices[i]);
        let normal = (b - a).cross(&(c - a)).normalize();
        Some((q, normal, d.sqrt()))
    }
}

/// The closest point of triangle abc to p (Ericson, *Real-Time Collision Detection*, §5.1.5).
pub(crate) fn closest_on_triangle(
    p: &Point3<f64>,
    a: &Point3<f64>,
    b: &Point3<f64>,
    c: &Point3<f64>,
) -> Point3<f64> {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Round-off allowance (rad) of the cone test: a force within this of a true cone's
/// boundary is inside it (forces the planner places exactly on the boundary of a facet's
/// reduced cone, `docs/design.md` §2.14, land on it up to round-off).
pub const CONE_TOLERANCE: f64 = 1e-9;

/// One contact re-checked on the true surface ([`crate::surface_check()`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSurfaceCheck {
    /// Friction-cone margin (rad): atan μ minus the largest angle between the contact
    /// force and the inward normal of a true-surface element within the bound of the
    /// contact; ≥ 0 (to [`CONE_TOLERANCE`]) when the force is inside every such cone.
    pub cone_margin: f64,
    /// Distance (m) from the contact point to the true surface (its closest element).
    pub distance: f64,
    /// Distance within the bound and the force inside every true cone within it.
    pub ok: bool,
    /// How many true-surface elements (triangles; an exact polyhedron's faces) lie within
    /// the bound of the contact, each of whose cones was checked (reports written before
    /// the count existed read as 0).
    #[serde(default)]
    pub triangles_checked: usize,
    /// Outward unit normal of the true surface where the cone margin is smallest (the
    /// closest element when none is within the bound).
    pub true_normal: [f64; 3],
}

/// The true-surface check of a grasp (see [`crate::surface_check()`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceCheck {
    /// Whether the faces were approximating facets (else the check is against the exact
    /// faces themselves, or the open mesh behind a convex-hull stand-in).
    pub approximated: bool,
    /// Per contact, contact order.
    pub contacts: Vec<ContactSurfaceCheck>,
    /// Distance bound (m): the approximation's `deviation_bound`, or for exact faces the
    /// default planarity tolerance (10⁻⁶ × the bounding-box diagonal).
    pub deviation_bound: f64,
    /// Every contact ok.
    pub passed: bool,
}
