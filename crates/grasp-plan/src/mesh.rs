//! Triangulation of a polyhedron's polygon faces, for the collision trimeshes of non-convex
//! obstacles and for the meshes drawn in recordings: convex faces are fanned, non-convex
//! faces (a polyhedron's faces may be non-convex, e.g. the cap of an L-shaped prism) are
//! ear clipped in their own plane.

use grasp_core::Face;
use grasp_core::Polyhedron;
use nalgebra::{Point3, Vector3};

/// Triangulates the polygon faces of a polyhedron: `(vertices, triangles)`, each triangle
/// counter-clockwise seen from outside. Convex faces are fanned; non-convex faces are ear
/// clipped in their own plane.
pub fn triangulate(poly: &Polyhedron) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut triangles = Vec::new();
    for face in poly.faces() {
        triangulate_face(poly.vertices(), face, &mut triangles);
    }
    (poly.vertices().to_vec(), triangles)
}

/// Appends the triangles of one face to `out` (indices into `vertices`, the polyhedron's
/// vertices; counter-clockwise seen from outside): a fan from the face's first vertex when
/// the face is convex (or a triangle), ear clipping otherwise.
pub fn triangulate_face(vertices: &[Point3<f64>], face: &Face, out: &mut Vec<[u32; 3]>) {
    let v = &face.vertices;
    if face.convex || v.len() <= 3 {
        for k in 1..v.len().saturating_sub(1) {
            out.push([v[0] as u32, v[k] as u32, v[k + 1] as u32]);
        }
    } else {
        ear_clip(vertices, v, &face.normal, out);
    }
}

/// Ear clipping of one simple polygon (indices `loop_`, CCW about `normal`).
fn ear_clip(
    vertices: &[Point3<f64>],
    loop_: &[usize],
    normal: &Vector3<f64>,
    out: &mut Vec<[u32; 3]>,
) {
    let e1 = grasp_core::plane::any_perpendicular(normal);
    let e2 = normal.cross(&e1);
    let p2 = |i: usize| {
        let p = vertices[i].coords;
        (p.dot(&e1), p.dot(&e2))
    };
    let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64)| {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    };
    let mut rest: Vec<usize> = loop_.to_vec();
    let mut guard = 0;
    while rest.len() > 3 && guard < 10 * loop_.len() * loop_.len() {
        guard += 1;
        let n = rest.len();
        let mut clipped = false;
        for k in 0..n {
            let (ia, ib, ic) = (rest[(k + n - 1) % n], rest[k], rest[(k + 1) % n]);
            let (a, b, c) = (p2(ia), p2(ib), p2(ic));
            if cross(a, b, c) <= 0.0 {
                continue; // reflex or degenerate corner
            }
            let inside = rest.iter().any(|&j| {
                if j == ia || j == ib || j == ic {
                    return false;
                }
                let p = p2(j);
                cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
            });
            if !inside {
                out.push([ia as u32, ib as u32, ic as u32]);
                rest.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    // What is left (a triangle, or a degenerate remainder) is fanned.
    for k in 1..rest.len().saturating_sub(1) {
        out.push([rest[0] as u32, rest[k] as u32, rest[k + 1] as u32]);
    }
}
