//! Planar approximation of curved triangle meshes, and the check of grasp contacts on the
//! true surface (`docs/design.md` §2.1: the paper's method needs planar faces whose chords
//! have useful length; a tessellated sphere has hundreds of slivers).
//!
//! **Facets.** Triangles of the closed, consistently oriented mesh are grouped by region
//! growing: a facet grows breadth-first from its lowest-index free triangle with a fixed
//! normal **n**; a neighbour joins when its normal is within [`MAX_FACET_ANGLE`] of **n** and
//! the signed heights **n**·v of all the facet's vertices then span at most `deviation`
//! ([`MeshSettings::deviation`] × the bounding-box diagonal). The facet's plane is **n**·x =
//! h at the middle of that span, so every true-surface vertex of the facet is within
//! `deviation / 2` of it. The growth is redone (at most twice) with **n** refitted as the
//! area-weighted mean normal of the facet when that makes it larger (noisy scans).
//!
//! **Polyhedron.** The faces are the facets' boundary loops (true-mesh vertices and edges,
//! shared by neighbouring facets, so the polyhedron is closed and consistently oriented by
//! construction) with the facets' planes; loops that are not simple are split as in
//! [`Polyhedron::from_triangles`]. Non-convex meshes stay non-convex (a face may be a
//! non-convex polygon; nothing here needs convex pieces).
//!
//! **The bound, checked.** After building, every facet is checked (not assumed): each of its
//! triangles' vertices within `deviation / 2` of its plane, and each triangle's normal
//! within [`MAX_FACET_ANGLE`] of the plane's (so the triangles project one-to-one onto the
//! facet). Then a point of the facet within `deviation / 2` of its plane lies within
//! `deviation` of the true surface; contacts are re-checked individually by
//! [`surface_check`] all the same.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::polyhedron::settings::MeshSettings;
use crate::polyhedron::topology::{
    FacePlane, bounding_box, referenced_bbox_diagonal, triangle_normals,
};
use crate::{Error, Polyhedron};
use nalgebra::{Point3, Vector3};
use rustc_hash::FxHashMap;
use std::collections::VecDeque;

pub use crate::surface::{Approximation, SurfaceMesh};
pub use crate::surface_check::{
    CONE_TOLERANCE, ContactSurfaceCheck, SurfaceCheck, face_on_surface, surface_check,
};

/// Largest angle between a triangle's normal and its facet's normal (30°).
pub const MAX_FACET_ANGLE: f64 = std::f64::consts::FRAC_PI_6;

/// The planar-facet polyhedron of a closed, consistently oriented triangle mesh (see the
/// module docs), with its [`Approximation`] record and the mesh as its true surface.
pub(crate) fn approximate(
    vertices: Vec<Point3<f64>>,
    triangles: &[[usize; 3]],
    settings: &MeshSettings,
) -> Result<Polyhedron, Error> {
    let (normals, edge_owner) = triangle_normals(&vertices, triangles, settings)?;
    // The object's own extent: unreferenced vertices must not widen the bound.
    let diag = referenced_bbox_diagonal(&vertices, triangles);
    let bound = settings.deviation * diag;
    let half = 0.5 * bound;
    let (groups, planes) = grow_facets(&vertices, triangles, &normals, &edge_owner, bound);
    let max_plane_distance = check_facets(&vertices, triangles, &normals, &groups, &planes, half)?;
    // Loop vertices are true-surface vertices within `half` of their plane.
    let relaxed = MeshSettings {
        planarity_tolerance: settings.planarity_tolerance.max(settings.deviation),
        ..settings.clone()
    };
    let surface = SurfaceMesh {
        vertices: vertices.clone(),
        triangles: triangles.to_vec(),
    };
    let view = MeshView {
        vertices: &surface.vertices,
        triangles,
        normals: &normals,
        edge_owner: &edge_owner,
    };
    let (mut poly, face_groups) = Polyhedron::from_groups(
        vertices,
        triangles,
        &edge_owner,
        &groups,
        Some(&planes),
        &relaxed,
    )?;
    check_closure(&poly, diag, max_plane_distance)?;
    let facets = true_facet_data(&poly, &view, &groups, &face_groups);
    poly.set_true_facets(facets);
    let record = Approximation {
        deviation_bound: bound,
        max_plane_distance,
        facets: poly.face_count(),
        surface_triangles: triangles.len(),
    };
    poly.set_approximation(record, surface);
    Ok(poly)
}

/// What the true triangles say about each facet (`docs/design.md` §2.14), as
/// [`TrueFacets`]: per loop edge, the signed turn between the two true triangles that share
/// it (the one of the face's group and the one across) and whether the edge is sharp (the
/// triangle across is more than [`MAX_FACET_ANGLE`] off the facet's normal); per facet, its
/// normal spread: the largest angle between the facet's normal and a triangle of its group
/// or across one of its edges that is not sharp (a face split off a group gets the
/// group's). An edge that is not a mesh edge gets NaN and counts as sharp.
fn true_facet_data(
    poly: &Polyhedron,
    mesh: &MeshView,
    groups: &[Vec<usize>],
    face_groups: &[usize],
) -> TrueFacets {
    let mut group_of = vec![usize::MAX; mesh.triangles.len()];
    for (gi, members) in groups.iter().enumerate() {
        members.iter().for_each(|&t| group_of[t] = gi);
    }
    // The polyhedron keeps the vertices its loops use, in the mesh's order (`compact`):
    // walk both lists to find each one's mesh vertex.
    let mut mesh_vertex = Vec::with_capacity(poly.vertices().len());
    let mut j = 0;
    for p in poly.vertices() {
        while j < mesh.vertices.len() && mesh.vertices[j] != *p {
            j += 1;
        }
        mesh_vertex.push(j);
    }
    let angle = |n: &Vector3<f64>, t: usize| n.dot(&mesh.normals[t]).clamp(-1.0, 1.0).acos();
    let mut spread_of_group = vec![0.0f64; groups.len()];
    let mut turns = Vec::with_capacity(poly.face_count());
    let mut sharp = Vec::with_capacity(poly.face_count());
    for (f, &gi) in poly.faces().iter().zip(face_groups) {
        let own = groups[gi].iter().map(|&t| angle(&f.normal, t));
        let mut worst = own.fold(0.0, f64::max);
        let k = f.vertices.len();
        let (mut face_turns, mut face_sharp) = (Vec::with_capacity(k), Vec::with_capacity(k));
        for j in 0..k {
            let (va, vb) = (f.vertices[j], f.vertices[(j + 1) % k]);
            let (a, b) = (mesh_vertex[va], mesh_vertex[vb]);
            let (Some(&t1), Some(&t2)) =
                (mesh.edge_owner.get(&(a, b)), mesh.edge_owner.get(&(b, a)))
            else {
                face_turns.push(f64::NAN);
                face_sharp.push(true);
                continue;
            };
            let (own, other) = if group_of[t1] == gi {
                (t1, t2)
            } else {
                (t2, t1)
            };
            let (na, nb) = (mesh.normals[own], mesh.normals[other]);
            // Along face A's loop (as `Polyhedron::edge_turn`).
            let t = (poly.vertices()[vb] - poly.vertices()[va]).normalize();
            face_turns.push(na.cross(&nb).dot(&t).atan2(na.dot(&nb)));
            let across = angle(&f.normal, other);
            let is_sharp = !(across <= MAX_FACET_ANGLE);
            if !is_sharp {
                worst = worst.max(across);
            }
            face_sharp.push(is_sharp);
        }
        spread_of_group[gi] = spread_of_group[gi].max(worst);
        turns.push(face_turns);
        sharp.push(face_sharp);
    }
    TrueFacets {
        spread: face_groups.iter().map(|&g| spread_of_group[g]).collect(),
        turns,
        sharp,
    }
}

/// The per-facet data of [`true_facet_data`].
pub(crate) struct TrueFacets {
    /// Per face, the normal spread (rad).
    pub(crate) spread: Vec<f64>,
    /// Per face, per loop edge, the true triangles' turn (rad; NaN when unknown).
    pub(crate) turns: Vec<Vec<f64>>,
    /// Per face, per loop edge, whether the edge is sharp.
    pub(crate) sharp: Vec<Vec<bool>>,
}

/// The triangle mesh being grouped, with its triangle normals and directed-edge owners.
#[derive(Clone, Copy)]
struct MeshView<'a> {
    vertices: &'a [Point3<f64>],
    triangles: &'a [[usize; 3]],
    normals: &'a [Vector3<f64>],
    edge_owner: &'a FxHashMap<(usize, usize), usize>,
}

/// Region growing of facets (module docs): the triangle groups and their planes.
fn grow_facets(
    vertices: &[Point3<f64>],
    triangles: &[[usize; 3]],
    normals: &[Vector3<f64>],
    edge_owner: &FxHashMap<(usize, usize), usize>,
    span: f64,
) -> (Vec<Vec<usize>>, Vec<FacePlane>) {
    let n = triangles.len();
    let mut taken = vec![false; n];
    let mut stamp = vec![usize::MAX; n];
    let mut round = 0;
    let mut groups = Vec::new();
    let mut planes = Vec::new();
    for seed in 0..n {
        if taken[seed] {
            continue;
        }
        let mut normal = normals[seed];
        let mut best: Option<(Vec<usize>, FacePlane)> = None;
        for _ in 0..3 {
            let grown = grow_one(
                seed,
                &normal,
                &MeshView {
                    vertices,
                    triangles,
                    normals,
                    edge_owner,
                },
                &taken,
                &mut stamp,
                round,
                span,
            );
            round += 1;
            if best.as_ref().is_some_and(|b| b.0.len() >= grown.0.len()) {
                break;
            }
            let refit: Vector3<f64> = grown
                .0
                .iter()
                .map(|&t| {
                    let [a, b, c] = triangles[t].map(|i| vertices[i]);
                    (b - a).cross(&(c - a))
                })
                .sum();
            best = Some(grown);
            match refit.try_normalize(0.0) {
                Some(r) if r.dot(&normals[seed]) > MAX_FACET_ANGLE.cos() => normal = r,
                _ => break,
            }
        }
        let (mut members, plane) = best.expect("one growth at least");
        members.sort_unstable();
        members.iter().for_each(|&t| taken[t] = true);
        groups.push(members);
        planes.push(plane);
    }
    (groups, planes)
}

/// One breadth-first growth from `seed` with the fixed normal `normal` over free
/// triangles; `stamp`/`round` mark this growth's visits. Returns the members and the plane.
fn grow_one(
    seed: usize,
    normal: &Vector3<f64>,
    mesh: &MeshView,
    taken: &[bool],
    stamp: &mut [usize],
    round: usize,
    span: f64,
) -> (Vec<usize>, FacePlane) {
    let MeshView {
        vertices,
        triangles,
        normals,
        edge_owner,
    } = *mesh;
    let cos_max = MAX_FACET_ANGLE.cos();
    let height = |v: usize| normal.dot(&vertices[v].coords);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in &triangles[seed] {
        lo = lo.min(height(v));
        hi = hi.max(height(v));
    }
    let mut members = vec![seed];
    stamp[seed] = round;
    let mut queue = VecDeque::from([seed]);
    while let Some(t) = queue.pop_front() {
        for k in 0..3 {
            let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
            let Some(&nb) = edge_owner.get(&(b, a)) else {
                continue;
            };
            if taken[nb] || stamp[nb] == round || normals[nb].dot(normal) < cos_max {
                continue;
            }
            let (mut l, mut h) = (lo, hi);
            for &v in &triangles[nb] {
                l = l.min(height(v));
                h = h.max(height(v));
            }
            if h - l <= span {
                (lo, hi) = (l, h);
                stamp[nb] = round;
                members.push(nb);
                queue.push_back(nb);
            }
        }
    }
    (members, (*normal, 0.5 * (lo + hi)))
}

/// The proof of the bound (module docs): every facet triangle's vertices within `half` of
/// the facet plane and its normal within [`MAX_FACET_ANGLE`]. Returns the largest vertex
/// distance; an error names the first facet that fails (never expected).
fn check_facets(
    vertices: &[Point3<f64>],
    triangles: &[[usize; 3]],
    normals: &[Vector3<f64>],
    groups: &[Vec<usize>],
    planes: &[FacePlane],
    half: f64,
) -> Result<f64, Error> {
    let cos_max = MAX_FACET_ANGLE.cos();
    let mut worst: f64 = 0.0;
    for (gi, (members, (n, h))) in groups.iter().zip(planes).enumerate() {
        for &t in members {
            let d = triangles[t]
                .iter()
                .map(|&v| (n.dot(&vertices[v].coords) - h).abs())
                .fold(0.0, f64::max);
            worst = worst.max(d);
            // Relative slack for the rounding of the mid-span offset.
            if !(d <= half * (1.0 + 1e-9)) || !(normals[t].dot(n) >= cos_max - 1e-12) {
                return Err(Error::NonPlanarFace {
                    face: gi,
                    deviation: d,
                });
            }
        }
    }
    Ok(worst)
}

/// The facets must close and enclose the true surface's volume V (from its triangles) to
/// within their plane distance d (divergence theorem; D the bounding-box diagonal, A the
/// facets' total area, P their total perimeter):
///
/// * |⅓ Σ A_f (h_f − n_f·c) − V| ≤ τ = 1e-6·D³ + 2·d·A, the facet planes' volume about
///   the centre c of the facets' bounding box. Facets that close only to within
///   s = Σ A_f n_f (their planes are fitted, the loops are not planar) have no single
///   divergence volume: about a point o it moves by s·(o − c)/3. About c it is the
///   object's own measure, the same wherever the mesh sits (about the origin, a scan in
///   world coordinates 80 m away would be refused for s·c, not for its facets).
/// * ‖s‖ ≤ 1e-6·D² + 2·d·P.
/// * τ ≤ V/2: the allowed error is a small part of the volume, i.e. d is small against the
///   object's mean thickness V/A (τ/V is 0.02–0.16 on the generated corpus of curved
///   meshes; a degenerate mesh whose facet loops are planar within a large d yet fold over
///   themselves fails here).
///
/// Otherwise the approximation is refused and the caller keeps the exact faces (the error,
/// about the whole facet set, says face 0).
fn check_closure(poly: &Polyhedron, diag: f64, d: f64) -> Result<(), Error> {
    let verts = poly.vertices();
    let (lo, hi) = bounding_box(
        poly.faces()
            .iter()
            .flat_map(|f| f.vertices.iter().map(|&v| &verts[v])),
    );
    let centre = (lo + hi) * 0.5;
    let (mut volume3, mut area, mut perimeter) = (0.0, 0.0, 0.0);
    let mut area_normal = Vector3::zeros();
    for f in poly.faces() {
        volume3 += f.area * (f.offset - f.normal.dot(&centre));
        area += f.area;
        area_normal += f.normal * f.area;
        let k = f.vertices.len();
        for j in 0..k {
            let (a, b) = (f.vertices[j], f.vertices[(j + 1) % k]);
            perimeter += (verts[b] - verts[a]).norm();
        }
    }
    let volume = poly.volume();
    let tolerance = 1e-6 * diag.powi(3) + 2.0 * area * d;
    let volume_gap = (volume3 / 3.0 - volume).abs();
    let closes = volume_gap <= tolerance
        && area_normal.norm() <= 1e-6 * diag * diag + 2.0 * perimeter * d
        && tolerance <= 0.5 * volume;
    if closes {
        Ok(())
    } else {
        Err(Error::BadFaceLoop {
            face: 0,
            reason: format!(
                "the approximating facets do not close: volume {:e} by the divergence \
                 theorem against {volume:e} (allowed error {tolerance:e}), ‖Σ A n‖ = {:e} \
                 (plane distance {d:e})",
                volume3 / 3.0,
                area_normal.norm()
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grasp_testkit::meshes::{cylinder, open_cup};

    /// An open cup is planned on its convex hull, whose top face bridges the opening: the
    /// open mesh is kept as the true surface, and exactly that lid is off it.
    #[test]
    fn a_hull_stand_in_keeps_its_open_mesh_and_finds_the_lid() {
        let (v, t) = open_cup(0.04, 0.1, 24);
        let cup = Polyhedron::from_triangle_soup(v, &t, &MeshSettings::default()).unwrap();
        let surface = cup.surface().expect("the open mesh is the true surface");
        assert_eq!(surface.triangles.len(), t.len());
        let off: Vec<usize> = (0..cup.face_count())
            .filter(|&f| !face_on_surface(&cup, f))
            .collect();
        assert_eq!(off.len(), 1, "{off:?}");
        assert!(cup.faces()[off[0]].normal.z > 0.999);
        // A closed mesh with exact faces has no separate surface: every face is on it.
        let (v, t) = cylinder(0.03, 0.08, 24);
        let cyl = Polyhedron::from_triangle_soup(v, &t, &MeshSettings::default()).unwrap();
        assert!(cyl.surface().is_none());
        assert!((0..cyl.face_count()).all(|f| face_on_surface(&cyl, f)));
    }
}
