//! An independent true-triangle check of a grasp's friction cones, for the no-false-`stable`
//! tests: written apart from `grasp_core::surface_check` (its own point–triangle distance,
//! no candidate lists, no facet data), from the raw triangles of the object's true surface.
//!
//! A contact passes when its closest true triangle is within the distance bound δ and its
//! force direction lies inside the friction cone (half-angle atan μ, with
//! [`CONE_TOLERANCE`]) about the inward normal of **every** true triangle within δ of it —
//! every triangle the fingertip can land on.

use grasp_core::{Polyhedron, StableGrasp};
use nalgebra::{Point3, Vector3};

/// Round-off allowance (rad) on the cone half-angle.
pub const CONE_TOLERANCE: f64 = 1e-9;

/// The true surface of `poly` as triangles: the recorded true surface when there is one
/// (an approximated mesh, or the open mesh behind a hull stand-in), else the exact faces
/// fan-triangulated (they must be convex: the generated hulls' are).
pub fn true_triangles(poly: &Polyhedron) -> Vec<[Point3<f64>; 3]> {
    if let Some(s) = poly.surface() {
        return s
            .triangles
            .iter()
            .map(|t| t.map(|i| s.vertices[i]))
            .collect();
    }
    let mut out = Vec::new();
    for (fi, f) in poly.faces().iter().enumerate() {
        assert!(f.convex, "face {fi} is not convex: no fan triangulation");
        let p: Vec<Point3<f64>> = poly.face_points(fi).collect();
        for k in 1..p.len() - 1 {
            out.push([p[0], p[k], p[k + 1]]);
        }
    }
    out
}

/// The distance bound δ the check uses: the approximation's deviation bound, else 10⁻⁶ of
/// the bounding-box diagonal (the exact faces' planarity tolerance).
pub fn distance_bound(poly: &Polyhedron) -> f64 {
    if let Some(a) = poly.approximation() {
        return a.deviation_bound;
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for v in poly.vertices() {
        lo = lo.inf(&v.coords);
        hi = hi.sup(&v.coords);
    }
    1e-6 * (hi - lo).norm()
}

/// One contact that fails the check.
#[derive(Debug, Clone)]
pub struct ConeViolation {
    /// Contact index (order of `grasp.contacts`).
    pub contact: usize,
    /// Distance (m) of the offending triangle (or of the closest one, when off the surface).
    pub distance: f64,
    /// Angle (rad) by which the force misses that triangle's cone (0 when the contact is
    /// off the surface instead).
    pub outside_by: f64,
    /// The offending triangle's outward unit normal.
    pub normal: Vector3<f64>,
    /// Whether the contact is farther than δ from the whole surface.
    pub off_surface: bool,
}

/// Every failure of the check of module docs for `grasp` at friction `mu` against the true
/// triangles `tris` with distance bound `bound`; empty when the grasp passes.
pub fn cone_violations(
    grasp: &StableGrasp,
    mu: f64,
    tris: &[[Point3<f64>; 3]],
    bound: f64,
) -> Vec<ConeViolation> {
    let half_angle = mu.atan();
    let mut out = Vec::new();
    for (ci, c) in grasp.contacts.iter().enumerate() {
        let mut closest = f64::INFINITY;
        let mut worst: Option<ConeViolation> = None;
        for t in tris {
            let d = point_triangle_distance(&c.point, t);
            closest = closest.min(d);
            if d > bound {
                continue;
            }
            let n = (t[1] - t[0]).cross(&(t[2] - t[0])).normalize();
            let angle = c.force_direction.angle(&-n);
            let outside_by = angle - half_angle;
            if outside_by > CONE_TOLERANCE
                && worst.as_ref().is_none_or(|w| outside_by > w.outside_by)
            {
                worst = Some(ConeViolation {
                    contact: ci,
                    distance: d,
                    outside_by,
                    normal: n,
                    off_surface: false,
                });
            }
        }
        if closest > bound {
            out.push(ConeViolation {
                contact: ci,
                distance: closest,
                outside_by: 0.0,
                normal: c.normal,
                off_surface: true,
            });
        } else if let Some(w) = worst {
            out.push(w);
        }
    }
    out
}

/// Distance from `p` to the triangle `t`: the foot of the perpendicular when it falls
/// inside (barycentric coordinates from the sub-triangle areas along the normal), else the
/// nearest of the three edges.
pub fn point_triangle_distance(p: &Point3<f64>, t: &[Point3<f64>; 3]) -> f64 {
    let [a, b, c] = *t;
    let n = (b - a).cross(&(c - a));
    let nn = n.norm_squared();
    if nn > 0.0 {
        let q = p - n * (n.dot(&(p - a)) / nn);
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|(u, v)| (v - u).cross(&(q - u)).dot(&n) >= 0.0);
        if inside {
            return (p - q).norm();
        }
    }
    [(a, b), (b, c), (c, a)]
        .iter()
        .map(|(u, v)| {
            let d = v - u;
            let s = if d.norm_squared() > 0.0 {
                ((p - u).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p - (u + d * s)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The generated corpus of the no-false-`stable` tests: the convex hull of `points` as a
/// triangle mesh (its exact faces fan-triangulated), to be read back through mesh intake
/// so that curved hulls are approximated by facets as a user's mesh would be.
pub fn hull_mesh(points: &[Point3<f64>]) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
    let hull = Polyhedron::convex_hull(points, &grasp_core::MeshSettings::default())
        .expect("points in general position");
    let mut tris = Vec::new();
    for f in hull.faces() {
        for k in 1..f.vertices.len() - 1 {
            tris.push([f.vertices[0], f.vertices[k], f.vertices[k + 1]]);
        }
    }
    (hull.vertices().to_vec(), tris)
}

/// `n` seeded pseudo-random points (xorshift): with `rounded`, on an ellipsoid of random
/// semi-axes 2–5 cm jittered radially by up to 3 %, whose hull is curved and gets
/// approximated; otherwise uniform in a 10 × 6 × 8 cm box (a hull of large exact faces).
pub fn random_points(seed: u64, n: usize, rounded: bool) -> Vec<Point3<f64>> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut unit = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    if !rounded {
        return (0..n)
            .map(|_| {
                Point3::new(
                    0.1 * unit() - 0.05,
                    0.06 * unit() - 0.03,
                    0.08 * unit() - 0.04,
                )
            })
            .collect();
    }
    let radii = [
        0.02 + 0.03 * unit(),
        0.02 + 0.03 * unit(),
        0.02 + 0.03 * unit(),
    ];
    (0..n)
        .map(|_| {
            let z = 2.0 * unit() - 1.0;
            let a = std::f64::consts::TAU * unit();
            let r = (1.0 - z * z).sqrt();
            let k = 1.0 + 0.03 * (2.0 * unit() - 1.0);
            Point3::new(
                k * radii[0] * r * a.cos(),
                k * radii[1] * r * a.sin(),
                k * radii[2] * z,
            )
        })
        .collect()
}
