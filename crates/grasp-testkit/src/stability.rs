//! The independent 3-D re-check of a stable grasp, shared by grasp-core's stability tests
//! and the `stability` fuzz target, so both check exactly the same invariants. It uses only
//! `grasp_core` and `nalgebra`, and reads nothing of the planner's own 2-D numbers beyond
//! what it re-derives (`docs/design.md` §2.7–§2.8).

use grasp_core::{Polyhedron, StabilitySettings, StableGrasp};
use nalgebra::{Point3, Vector3};

/// All three components finite.
pub fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Point in the polygon of a face (crossing number in the face plane), `tol` for points
/// on the boundary.
pub fn inside_face(poly: &Polyhedron, face: usize, p: &Point3<f64>, tol: f64) -> bool {
    let f = poly.face(face).expect("face exists");
    let n = f.normal;
    let a = grasp_core::plane::any_perpendicular(&n);
    let b = n.cross(&a);
    let pts: Vec<(f64, f64)> = poly
        .face_points(face)
        .map(|v| ((v - p).dot(&a), (v - p).dot(&b)))
        .collect();
    let k = pts.len();
    for j in 0..k {
        let (p0, p1) = (pts[j], pts[(j + 1) % k]);
        let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
        let len2 = dx * dx + dy * dy;
        let t = (-(p0.0 * dx + p0.1 * dy) / len2).clamp(0.0, 1.0);
        let (cx, cy) = (p0.0 + t * dx, p0.1 + t * dy);
        if (cx * cx + cy * cy).sqrt() <= tol {
            return true;
        }
    }
    let mut inside = false;
    for j in 0..k {
        let (p0, p1) = (pts[j], pts[(j + 1) % k]);
        if (p0.1 > 0.0) != (p1.1 > 0.0) {
            let x = p0.0 + (0.0 - p0.1) * (p1.0 - p0.0) / (p1.1 - p0.1);
            if x > 0.0 {
                inside = !inside;
            }
        }
    }
    inside
}

/// Re-checks a stable grasp from the raw geometry and returns the equilibrium forces it
/// solved: every number finite; contacts on their faces' planes and polygons and in the
/// grasp plane; each contact inside its segment, the segments no shorter than the margin;
/// the line to the focus inside the 3-D friction cone of each face; the focus strictly
/// inside the contact triangle; positive forces along those lines summing to zero and
/// matching the reported magnitudes; margin > `min_margin` × max radius.
pub fn recheck(poly: &Polyhedron, g: &StableGrasp, s: &StabilitySettings) -> [f64; 3] {
    let r = poly.max_radius();
    let tol = 1e-9 * r;
    let m = g.plane.normal;
    assert!(finite3(&m) && g.plane.offset.is_finite() && g.margin.is_finite());
    assert!(finite3(&g.focus.coords));
    assert!(g.effective_mu.iter().all(|x| x.is_finite() && *x > 0.0));
    assert!(g.plane.leeway.is_finite() || g.plane.leeway == f64::INFINITY);
    assert!((m.norm() - 1.0).abs() < 1e-12, "plane normal not unit");
    let [lo, hi] = g.plane.offset_interval;
    assert!(
        lo - tol <= g.plane.offset && g.plane.offset <= hi + tol,
        "offset {} outside [{lo}, {hi}]",
        g.plane.offset
    );
    let cone_cos = 1.0 / (1.0 + g.mu * g.mu).sqrt();
    for c in &g.contacts {
        assert!(g.faces.contains(&c.face));
        let face = poly.face(c.face).expect("contact face exists");
        assert!(finite3(&c.point.coords) && finite3(&c.force_direction));
        assert!(c.segment_length.is_finite() && c.force_magnitude.is_finite());
        for p in [c.point, c.segment[0], c.segment[1]] {
            assert!(finite3(&p.coords));
            assert!(
                (face.normal.dot(&p.coords) - face.offset).abs() <= tol,
                "off the plane of face {}",
                c.face
            );
            assert!(
                (m.dot(&p.coords) - g.plane.offset).abs() <= tol,
                "off the grasp plane"
            );
            assert!(
                inside_face(poly, c.face, &p, tol),
                "outside face {} polygon",
                c.face
            );
        }
        let seg = c.segment[1] - c.segment[0];
        let t = (c.point - c.segment[0]).dot(&seg) / seg.norm_squared();
        assert!(
            (-1e-9..=1.0 + 1e-9).contains(&t),
            "point outside its segment"
        );
        assert!((seg.norm() - c.segment_length).abs() <= tol);
        assert!(c.segment_length >= g.margin - tol);
        let d = (g.focus - c.point).normalize();
        assert!(
            d.dot(&-face.normal) >= cone_cos - 1e-9,
            "force outside the friction cone of face {}: cos {} < {cone_cos}",
            c.face,
            d.dot(&-face.normal)
        );
        assert!((d - c.force_direction).norm() < 1e-9);
        assert!((c.normal - face.normal).norm() < 1e-12);
    }
    let p = g.contacts.each_ref().map(|c| c.point);
    let area = |a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>| (b - a).cross(&(c - a)).dot(&m);
    let total = area(&p[0], &p[1], &p[2]);
    let bary = [
        area(&g.focus, &p[1], &p[2]) / total,
        area(&p[0], &g.focus, &p[2]) / total,
        area(&p[0], &p[1], &g.focus) / total,
    ];
    assert!(
        bary.iter().all(|&b| b > 1e-9),
        "focus not strictly inside the contact triangle: {bary:?}"
    );
    let d = p.map(|pi| (g.focus - pi).normalize());
    let mut alpha = [
        d[1].cross(&d[2]).dot(&m),
        d[2].cross(&d[0]).dot(&m),
        d[0].cross(&d[1]).dot(&m),
    ];
    let sum: f64 = alpha.iter().sum();
    for a in &mut alpha {
        *a /= sum;
    }
    assert!(
        alpha.iter().all(|&a| a > 0.0),
        "forces not positive: {alpha:?}"
    );
    let resid: Vector3<f64> = (0..3).map(|i| d[i] * alpha[i]).sum();
    assert!(resid.norm() < 1e-9, "forces do not sum to zero: {resid}");
    for (a, c) in alpha.iter().zip(&g.contacts) {
        assert!((a - c.force_magnitude).abs() < 1e-6, "force magnitude");
    }
    assert!(g.margin > s.min_margin * r, "margin {} not > 0", g.margin);
    alpha
}
