//! The topology and geometry helpers of polyhedron building: index and finiteness checks,
//! bounding boxes, compaction, boundary loops, triangle normals, edge checks and turns, and
//! face planes.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::settings::MeshSettings;
use crate::Error;
use nalgebra::{Point3, Vector3};
use rustc_hash::{FxHashMap, FxHashSet};

pub(crate) fn check_finite(vertices: &[Point3<f64>]) -> Result<(), Error> {
    for (i, v) in vertices.iter().enumerate() {
        if !v.iter().all(|c| c.is_finite()) {
            // The coordinates identify the vertex in a file too, where `i` (the index
            // after loading) need not be the file's numbering.
            return Err(Error::NotFinite {
                what: format!("vertex {i} ({:.6}, {:.6}, {:.6})", v.x, v.y, v.z),
            });
        }
    }
    Ok(())
}

pub(super) fn check_indices(faces: &[Vec<usize>], n: usize) -> Result<(), Error> {
    for (fi, f) in faces.iter().enumerate() {
        if let Some(&index) = f.iter().find(|&&i| i >= n) {
            return Err(Error::VertexIndexOutOfRange {
                face: fi,
                index,
                vertex_count: n,
            });
        }
    }
    Ok(())
}

pub(crate) fn bbox_diagonal(vertices: &[Point3<f64>]) -> f64 {
    let (lo, hi) = bounding_box(vertices);
    let d = (hi - lo).norm();
    if d.is_finite() && d > 0.0 { d } else { 1.0 }
}

/// The lowest and highest corners of the axis-aligned box of `points` (±∞ when there
/// are none).
pub(crate) fn bounding_box<'a>(
    points: impl IntoIterator<Item = &'a Point3<f64>>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    (lo, hi)
}

/// [`bbox_diagonal`] of the vertices that `triangles` use (valid indices): vertices no
/// triangle uses — left behind by welding or by dropped degenerate triangles, possibly far
/// away — do not widen the tolerances scaled by it.
pub(crate) fn referenced_bbox_diagonal(vertices: &[Point3<f64>], triangles: &[[usize; 3]]) -> f64 {
    let (lo, hi) = bounding_box(triangles.iter().flatten().map(|&i| &vertices[i]));
    let d = (hi - lo).norm();
    if d.is_finite() && d > 0.0 { d } else { 1.0 }
}

/// Drops unreferenced vertices, keeping the order of the others.
pub(super) fn compact(
    vertices: Vec<Point3<f64>>,
    faces: Vec<Vec<usize>>,
) -> (Vec<Point3<f64>>, Vec<Vec<usize>>) {
    let mut map = vec![usize::MAX; vertices.len()];
    for f in &faces {
        for &v in f {
            map[v] = 0;
        }
    }
    let mut out = Vec::new();
    for (i, v) in vertices.into_iter().enumerate() {
        if map[i] == 0 {
            map[i] = out.len();
            out.push(v);
        }
    }
    let faces = faces
        .into_iter()
        .map(|f| f.into_iter().map(|v| map[v]).collect())
        .collect();
    (out, faces)
}

pub(crate) fn compact_tris(
    points: &[Point3<f64>],
    tris: &[[usize; 3]],
) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
    let mut map = vec![usize::MAX; points.len()];
    let mut out = Vec::new();
    let mut tout = Vec::with_capacity(tris.len());
    for t in tris {
        let mut r = [0; 3];
        for k in 0..3 {
            if map[t[k]] == usize::MAX {
                map[t[k]] = out.len();
                out.push(points[t[k]]);
            }
            r[k] = map[t[k]];
        }
        tout.push(r);
    }
    (out, tout)
}

/// The boundary loop of a set of triangles (directed edges whose reverse is outside the
/// set), starting at its lowest vertex; `None` unless it is one simple loop.
pub(super) fn boundary_loop(
    members: &[usize],
    inside: impl Fn(usize) -> bool,
    triangles: &[[usize; 3]],
    edge_owner: &FxHashMap<(usize, usize), usize>,
) -> Option<Vec<usize>> {
    let mut next: FxHashMap<usize, usize> = FxHashMap::default();
    let mut start: Option<usize> = None;
    let mut count = 0;
    for &t in members {
        for k in 0..3 {
            let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
            let inner = edge_owner.get(&(b, a)).is_some_and(|&o| inside(o));
            if !inner {
                if next.insert(a, b).is_some() {
                    return None;
                }
                count += 1;
                start = Some(start.map_or(a, |s| s.min(a)));
            }
        }
    }
    let start = start?;
    let mut loop_ = vec![start];
    let mut v = next[&start];
    while v != start {
        loop_.push(v);
        if loop_.len() > count {
            return None;
        }
        v = *next.get(&v)?;
    }
    (loop_.len() == count).then_some(loop_)
}

/// Splits a planar group of triangles into topological disks (each with a simple
/// boundary loop): regions grow from the lowest-index free triangle and take a
/// neighbour only when it keeps the region a disk — it shares two edges with the region,
/// or one edge and its third vertex is not yet in the region. O(m) over the group.
pub(super) fn split_into_disks(
    members: &[usize],
    triangles: &[[usize; 3]],
    edge_owner: &FxHashMap<(usize, usize), usize>,
) -> Vec<Vec<usize>> {
    use std::collections::VecDeque;
    let in_group: FxHashSet<usize> = members.iter().copied().collect();
    let mut taken: FxHashSet<usize> = FxHashSet::default();
    let mut out = Vec::new();
    for &seed in members {
        if taken.contains(&seed) {
            continue;
        }
        let mut region: FxHashSet<usize> = FxHashSet::from_iter([seed]);
        let mut region_vertices: FxHashSet<usize> = triangles[seed].iter().copied().collect();
        taken.insert(seed);
        let neighbours = |t: usize| {
            (0..3).filter_map(move |k| {
                let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
                edge_owner.get(&(b, a)).copied()
            })
        };
        let mut queue: VecDeque<usize> = neighbours(seed).collect();
        while let Some(t) = queue.pop_front() {
            if taken.contains(&t) || !in_group.contains(&t) {
                continue;
            }
            let shared: Vec<usize> = (0..3)
                .filter(|&k| {
                    let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
                    edge_owner.get(&(b, a)).is_some_and(|o| region.contains(o))
                })
                .collect();
            let keeps_disk = match shared.as_slice() {
                [k] => !region_vertices.contains(&triangles[t][(k + 2) % 3]),
                [_, _] => true,
                _ => false,
            };
            if !keeps_disk {
                continue;
            }
            region.insert(t);
            taken.insert(t);
            region_vertices.extend(triangles[t]);
            queue.extend(neighbours(t).filter(|n| !taken.contains(n)));
        }
        let mut disk: Vec<usize> = region.into_iter().collect();
        disk.sort_unstable();
        out.push(disk);
    }
    out
}

/// A face plane (outward unit normal **n**, offset h: **n**·x = h).
pub(crate) type FacePlane = (Vector3<f64>, f64);

/// Checks a triangle mesh (settings, finite coordinates, indices, no repeated vertex, no
/// zero-area triangle, closed and consistently oriented) and returns each triangle's unit
/// normal and the owner triangle of each directed edge.
#[allow(clippy::type_complexity)]
pub(crate) fn triangle_normals(
    vertices: &[Point3<f64>],
    triangles: &[[usize; 3]],
    settings: &MeshSettings,
) -> Result<(Vec<Vector3<f64>>, FxHashMap<(usize, usize), usize>), Error> {
    settings.validate()?;
    check_finite(vertices)?;
    let loops: Vec<Vec<usize>> = triangles.iter().map(|t| t.to_vec()).collect();
    check_indices(&loops, vertices.len())?;
    let diag = referenced_bbox_diagonal(vertices, triangles);
    let mut normals = Vec::with_capacity(triangles.len());
    for (ti, t) in triangles.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(Error::BadFaceLoop {
                face: ti,
                reason: "a vertex is repeated".into(),
            });
        }
        let c = (vertices[t[1]] - vertices[t[0]]).cross(&(vertices[t[2]] - vertices[t[0]]));
        let area = 0.5 * c.norm();
        if !(area > settings.area_tolerance * diag * diag) {
            return Err(Error::ZeroAreaFace { face: ti, area });
        }
        normals.push(c / (2.0 * area));
    }
    let edge_owner = check_edges(&loops, |i| i)?;
    Ok((normals, edge_owner))
}

/// Checks that every directed edge appears once and its reverse once; returns the owner
/// face of each directed edge.
pub(super) fn check_edges(
    faces: &[Vec<usize>],
    face_id: impl Fn(usize) -> usize,
) -> Result<FxHashMap<(usize, usize), usize>, Error> {
    let mut owner: FxHashMap<(usize, usize), usize> = FxHashMap::default();
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..f.len() {
            let e = (f[k], f[(k + 1) % f.len()]);
            if let Some(&other) = owner.get(&e) {
                return Err(Error::InconsistentOrientation {
                    edge: e,
                    faces: (face_id(other), face_id(fi)),
                });
            }
            owner.insert(e, fi);
        }
    }
    // Each undirected edge must be used by exactly two faces, once each way. Faces are
    // walked in order (not the hash map), so the reported edge is the same on every run.
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            if !owner.contains_key(&(b, a)) {
                return Err(Error::OpenMesh {
                    edge: (a, b),
                    face: face_id(fi),
                });
            }
        }
    }
    Ok(owner)
}
