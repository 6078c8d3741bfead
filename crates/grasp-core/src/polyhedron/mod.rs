//! Polyhedral objects with planar polygon faces and outward normals (`docs/design.md` §2.1).
//!
//! A [`Polyhedron`] is closed and consistently oriented: every directed edge `(a, b)` of a
//! face loop appears exactly once, and its reverse `(b, a)` exactly once in another face.
//! Face loops are counter-clockwise seen from outside, so Newell's normal of a loop is the
//! outward normal. A polyhedron whose loops all turn the other way (negative volume) is
//! **fixed** by reversing every loop, not reported: a consistently inward mesh is a common
//! export artefact and carries no ambiguity.
//!
//! Faces may be non-convex simple polygons (a merged face of a non-convex mesh); collinear
//! vertices are kept in the loops, so that neighbouring faces keep sharing their edges.

// `!(x > 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod files;
pub(crate) mod settings;
pub(crate) mod topology;
mod true_surface;

pub use settings::MeshSettings;
pub(crate) use topology::{
    FacePlane, bbox_diagonal, check_finite, compact_tris, referenced_bbox_diagonal,
    triangle_normals,
};
use topology::{boundary_loop, check_edges, check_indices, compact, split_into_disks};

use crate::Error;
use crate::repair::MeshRepair;
use crate::surface::{Approximation, SurfaceMesh};
use nalgebra::{Isometry3, Point3, Vector3};
use rustc_hash::{FxHashMap, FxHashSet};
use std::sync::Arc;

/// One planar face of a [`Polyhedron`].
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// Vertex indices, counter-clockwise seen from outside.
    pub vertices: Vec<usize>,
    /// Outward unit normal **n**.
    pub normal: Vector3<f64>,
    /// Plane offset h: the face lies in **n**·x = h.
    pub offset: f64,
    /// Area (m²).
    pub area: f64,
    /// Area centroid of the polygon.
    pub centroid: Point3<f64>,
    /// Whether the polygon is convex (collinear vertices allowed).
    pub convex: bool,
}

/// A closed, consistently oriented polyhedron with planar polygon faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyhedron {
    vertices: Vec<Point3<f64>>,
    faces: Vec<Face>,
    volume: f64,
    centroid: Point3<f64>,
    repair: MeshRepair,
    /// Set when the faces are planar facets approximating a curved mesh.
    approximation: Option<Approximation>,
    /// The true surface the facets approximate (same frame as the vertices).
    surface: Option<Arc<SurfaceMesh>>,
    /// Per face, per loop edge j (vertex j → j + 1): the signed turn angle to the
    /// neighbouring face across it ([`Polyhedron::edge_turn`]).
    edge_turns: Vec<Vec<f64>>,
    /// Per face, the largest angle (rad) between its normal and the normals of the
    /// true-surface triangles it stands for ([`Polyhedron::normal_spread`]); empty for
    /// exact faces (all 0).
    normal_spread: Vec<f64>,
    /// Per face, per loop edge: the signed turn across that edge between the true-surface
    /// triangles on either side ([`Polyhedron::true_edge_turn`]); empty for exact faces.
    true_turns: Vec<Vec<f64>>,
    /// Per face, per loop edge: whether the true triangle across it is outside the
    /// facet's angle ([`Polyhedron::true_edge_margin`]); empty for exact faces.
    sharp_edges: Vec<Vec<bool>>,
    /// The true surface near each face, built on first use by the true-surface checks.
    surface_index: crate::surface_index::IndexCell,
}

impl Polyhedron {
    /// Builds a polyhedron from vertices and polygon faces (vertex index loops,
    /// counter-clockwise seen from outside), with default [`MeshSettings`].
    ///
    /// Unreferenced vertices are dropped (indices are remapped). Checks: finite
    /// coordinates, ≥ 4 vertices, valid simple loops, non-zero area, planarity, closed and
    /// consistently oriented edges, non-zero volume; an inward mesh is reversed.
    pub fn new(vertices: Vec<Point3<f64>>, faces: Vec<Vec<usize>>) -> Result<Self, Error> {
        Self::new_with(vertices, faces, &MeshSettings::default())
    }

    /// [`Polyhedron::new`] with explicit tolerances.
    pub fn new_with(
        vertices: Vec<Point3<f64>>,
        faces: Vec<Vec<usize>>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        Self::build(vertices, faces, None, settings)
    }

    /// [`Polyhedron::new_with`], with each face's plane given (`planes[i]` = (**n**, h) of
    /// face `i`, outward) instead of Newell's plane of its loop: the loop's vertices must be
    /// within `planarity_tolerance` of it. Used for approximating facets.
    pub(crate) fn build(
        vertices: Vec<Point3<f64>>,
        faces: Vec<Vec<usize>>,
        mut planes: Option<Vec<FacePlane>>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        settings.validate()?;
        check_finite(&vertices)?;
        check_indices(&faces, vertices.len())?;
        let (vertices, mut faces) = compact(vertices, faces);
        if vertices.len() < 4 {
            return Err(Error::TooFewVertices {
                count: vertices.len(),
            });
        }
        let diag = bbox_diagonal(&vertices);
        for (fi, f) in faces.iter().enumerate() {
            if f.len() < 3 {
                return Err(Error::BadFaceLoop {
                    face: fi,
                    reason: format!("{} vertices", f.len()),
                });
            }
            let mut seen = f.clone();
            seen.sort_unstable();
            if seen.windows(2).any(|w| w[0] == w[1]) {
                return Err(Error::BadFaceLoop {
                    face: fi,
                    reason: "a vertex is repeated".into(),
                });
            }
        }
        check_edges(&faces, |i| i)?;
        // Signed volume by the divergence theorem over fan triangles (origin-free: about
        // the first vertex, so that far-away objects lose no precision).
        let o = vertices[0];
        let mut volume = 0.0;
        let mut moment = Vector3::zeros();
        for f in &faces {
            let a = vertices[f[0]] - o;
            for k in 1..f.len() - 1 {
                let b = vertices[f[k]] - o;
                let c = vertices[f[k + 1]] - o;
                let v6 = a.dot(&b.cross(&c));
                volume += v6;
                moment += v6 * (a + b + c) / 4.0;
            }
        }
        volume /= 6.0;
        if !(volume.abs() > 1e-12 * diag.powi(3)) {
            return Err(Error::ZeroVolume { volume });
        }
        // Closed with planar faces needs at least 4 of them; fewer (e.g. coplanar merging
        // of a hull at an extreme scale) is no polyhedron.
        if faces.len() < 4 {
            return Err(Error::TooFewFaces { count: faces.len() });
        }
        if volume < 0.0 {
            // Consistently inward: reverse every loop (documented fix).
            for f in &mut faces {
                f.reverse();
            }
            for (n, h) in planes.iter_mut().flatten() {
                *n = -*n;
                *h = -*h;
            }
            volume = -volume;
            moment = -moment;
        }
        let centroid = o + moment / (6.0 * volume);
        let mut out = Vec::with_capacity(faces.len());
        for (fi, loop_) in faces.into_iter().enumerate() {
            let plane = planes.as_ref().map(|p| p[fi]);
            out.push(make_face(fi, loop_, plane, &vertices, diag, settings)?);
        }
        let edge_turns = edge_turns(&out, &vertices);
        Ok(Self {
            vertices,
            faces: out,
            volume,
            centroid,
            repair: MeshRepair::default(),
            approximation: None,
            surface: None,
            edge_turns,
            normal_spread: Vec::new(),
            true_turns: Vec::new(),
            sharp_edges: Vec::new(),
            surface_index: Default::default(),
        })
    }

    /// Builds a polyhedron from a triangle mesh, merging coplanar adjacent triangles into
    /// planar polygon faces.
    ///
    /// The triangle mesh must itself be closed and consistently oriented (errors name the
    /// triangle indices). Merging grows each face from its lowest-index triangle: a
    /// neighbour joins when its normal is within `merge_angle` of the seed's and its
    /// vertices within `merge_distance` of the seed's plane (so curved surfaces do not
    /// drift into one face). Face order follows the lowest triangle index of each face.
    /// A merged face with a hole or a pinched boundary (a washer's flat side) is split
    /// into simple polygons, counted in [`MeshRepair::split_faces`].
    pub fn from_triangles(
        vertices: Vec<Point3<f64>>,
        triangles: &[[usize; 3]],
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        let (normals, edge_owner) = triangle_normals(&vertices, triangles, settings)?;
        let diag = referenced_bbox_diagonal(&vertices, triangles);
        // Region growing.
        let n = triangles.len();
        let mut group = vec![usize::MAX; n];
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let cos_tol = settings.merge_angle.cos();
        let dist_tol = settings.merge_distance * diag;
        for seed in 0..n {
            if group[seed] != usize::MAX {
                continue;
            }
            let gi = groups.len();
            let sn = normals[seed];
            let sh = sn.dot(&vertices[triangles[seed][0]].coords);
            let mut members = vec![seed];
            group[seed] = gi;
            let mut stack = vec![seed];
            while let Some(t) = stack.pop() {
                for k in 0..3 {
                    let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
                    let Some(&nb) = edge_owner.get(&(b, a)) else {
                        continue;
                    };
                    if group[nb] != usize::MAX {
                        continue;
                    }
                    let close = triangles[nb]
                        .iter()
                        .all(|&v| (sn.dot(&vertices[v].coords) - sh).abs() <= dist_tol);
                    if normals[nb].dot(&sn) >= cos_tol && close {
                        group[nb] = gi;
                        members.push(nb);
                        stack.push(nb);
                    }
                }
            }
            members.sort_unstable();
            groups.push(members);
        }
        Self::from_groups(vertices, triangles, &edge_owner, &groups, None, settings)
            .map(|(poly, _)| poly)
    }

    /// The polyhedron whose faces are the boundary loops of `groups` (edge-connected sets of
    /// triangles of a closed, consistently oriented mesh; `edge_owner` maps each directed
    /// edge to its triangle). A group with a hole or a pinched boundary (a washer's flat
    /// side) is split into simple polygons, counted in [`MeshRepair::split_faces`]. With
    /// `planes`, each group's faces get its plane (see [`Polyhedron::build`]). Also
    /// returns the group of each face.
    pub(crate) fn from_groups(
        vertices: Vec<Point3<f64>>,
        triangles: &[[usize; 3]],
        edge_owner: &FxHashMap<(usize, usize), usize>,
        groups: &[Vec<usize>],
        planes: Option<&[FacePlane]>,
        settings: &MeshSettings,
    ) -> Result<(Self, Vec<usize>), Error> {
        let mut group = vec![usize::MAX; triangles.len()];
        for (gi, members) in groups.iter().enumerate() {
            members.iter().for_each(|&t| group[t] = gi);
        }
        let mut faces = Vec::with_capacity(groups.len());
        let mut face_planes = Vec::new();
        let mut face_groups = Vec::with_capacity(groups.len());
        let mut split_faces = 0;
        for (gi, members) in groups.iter().enumerate() {
            if let Some(l) = boundary_loop(members, |t| group[t] == gi, triangles, edge_owner) {
                faces.push(l);
                face_planes.extend(planes.map(|p| p[gi]));
                face_groups.push(gi);
                continue;
            }
            split_faces += 1;
            for disk in split_into_disks(members, triangles, edge_owner) {
                let inside: FxHashSet<usize> = disk.iter().copied().collect();
                let l = boundary_loop(&disk, |t| inside.contains(&t), triangles, edge_owner)
                    .ok_or(Error::FaceWithHole { face: faces.len() })?;
                faces.push(l);
                face_planes.extend(planes.map(|p| p[gi]));
                face_groups.push(gi);
            }
        }
        let planes = planes.map(|_| face_planes);
        let mut poly = Self::build(vertices, faces, planes, settings)?;
        poly.repair.split_faces = split_faces;
        Ok((poly, face_groups))
    }

    /// The convex hull of a point cloud (incremental 3-D hull), with coplanar hull
    /// triangles merged into polygon faces by [`Polyhedron::from_triangles`].
    pub fn convex_hull(points: &[Point3<f64>], settings: &MeshSettings) -> Result<Self, Error> {
        check_finite(points)?;
        if points.len() < 4 {
            return Err(Error::TooFewVertices {
                count: points.len(),
            });
        }
        let tris = crate::hull3::hull_triangles(points).ok_or(Error::DegenerateHull {
            count: points.len(),
        })?;
        let (vertices, tris) = compact_tris(points, &tris);
        Self::from_triangles(vertices, &tris, settings)
    }

    /// An axis-aligned box of size `x × y × z` centred at the origin.
    ///
    /// Face order (stable): 0 = +x, 1 = −x, 2 = +y, 3 = −y, 4 = +z, 5 = −z.
    pub fn cuboid(x: f64, y: f64, z: f64) -> Result<Self, Error> {
        for (name, v) in [("x", x), ("y", y), ("z", z)] {
            if !v.is_finite() {
                return Err(Error::NotFinite {
                    what: format!("box size {name}"),
                });
            }
            if v <= 0.0 {
                return Err(Error::InvalidParameter {
                    name: format!("box size {name}"),
                    reason: format!("{v} is not positive"),
                });
            }
        }
        let (hx, hy, hz) = (x / 2.0, y / 2.0, z / 2.0);
        // Vertex k has signs (bit0 → x, bit1 → y, bit2 → z).
        let vertices: Vec<Point3<f64>> = (0..8)
            .map(|k| {
                Point3::new(
                    if k & 1 != 0 { hx } else { -hx },
                    if k & 2 != 0 { hy } else { -hy },
                    if k & 4 != 0 { hz } else { -hz },
                )
            })
            .collect();
        let faces = vec![
            vec![1, 3, 7, 5], // +x
            vec![0, 4, 6, 2], // −x
            vec![2, 6, 7, 3], // +y
            vec![0, 1, 5, 4], // −y
            vec![4, 5, 7, 6], // +z
            vec![0, 2, 3, 1], // −z
        ];
        Self::new(vertices, faces)
    }

    /// What mesh intake repaired (all zero for a clean mesh, a box or a hull).
    pub fn repair(&self) -> &MeshRepair {
        &self.repair
    }

    /// The planar approximation, when the faces are facets approximating a curved mesh
    /// (`None`: the faces are the mesh's exact planar faces).
    pub fn approximation(&self) -> Option<&Approximation> {
        self.approximation.as_ref()
    }

    /// The true surface the facets approximate, or the open mesh a convex-hull stand-in
    /// replaces ([`crate::MeshRepair::stand_in`]); `None` when the faces are the exact
    /// surface.
    pub fn surface(&self) -> Option<&SurfaceMesh> {
        self.surface.as_deref()
    }

    /// Attaches the approximation record and the true surface (see [`crate::approx`]).
    pub(crate) fn set_approximation(&mut self, record: Approximation, surface: SurfaceMesh) {
        self.approximation = Some(record);
        self.surface = Some(Arc::new(surface));
    }

    /// The vertices.
    pub fn vertices(&self) -> &[Point3<f64>] {
        &self.vertices
    }

    /// All faces, in their stable index order.
    pub fn faces(&self) -> &[Face] {
        &self.faces
    }

    /// Face `i`, if it exists.
    pub fn face(&self, i: usize) -> Option<&Face> {
        self.faces.get(i)
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// The vertex positions of face `i`'s loop (panics if `i` is out of range). For an
    /// approximated object ([`Polyhedron::approximation`]) the loop's vertices (points of the
    /// true surface within half the deviation bound of the facet's plane) are projected onto
    /// the facet's plane, so each facet is an exactly planar polygon.
    pub fn face_points(&self, i: usize) -> impl Iterator<Item = Point3<f64>> + '_ {
        let f = &self.faces[i];
        let project = self.approximation.is_some();
        f.vertices.iter().map(move |&v| {
            let p = self.vertices[v];
            if project {
                p - f.normal * (f.normal.dot(&p.coords) - f.offset)
            } else {
                p
            }
        })
    }

    /// The signed turn angle θ (rad) from face `face` to the face across its loop edge
    /// `edge` (from vertex `edge` to `edge + 1` of [`Face::vertices`]): the angle between
    /// the two outward normals, positive on a convex edge (the surface turns away from the
    /// outside, as on a box: +π/2), negative on a concave one; `None` when either index
    /// is out of range or the edge has no neighbour. Invariant under
    /// [`Polyhedron::transformed`] and [`Polyhedron::scaled`].
    pub fn edge_turn(&self, face: usize, edge: usize) -> Option<f64> {
        self.edge_turns
            .get(face)?
            .get(edge)
            .copied()
            .filter(|t| !t.is_nan())
    }

    /// Enclosed volume (m³), positive.
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// Volume centroid (centre of mass for uniform density).
    pub fn centroid(&self) -> Point3<f64> {
        self.centroid
    }

    /// Largest vertex distance from the volume centroid (the torque scale of ε, §2.9).
    pub fn max_radius(&self) -> f64 {
        self.vertices
            .iter()
            .map(|v| (v - self.centroid).norm())
            .fold(0.0, f64::max)
    }

    /// The polyhedron moved by a rigid motion (face indices unchanged).
    pub fn transformed(&self, iso: &Isometry3<f64>) -> Self {
        let mut out = self.clone();
        out.surface_index = Default::default();
        for v in &mut out.vertices {
            *v = iso * *v;
        }
        for f in &mut out.faces {
            f.normal = iso.rotation * f.normal;
            f.centroid = iso * f.centroid;
            f.offset = f.normal.dot(&f.centroid.coords);
        }
        out.centroid = iso * self.centroid;
        if let Some(surface) = &self.surface {
            out.surface = Some(Arc::new(surface.map_points(|p| iso * p)));
        }
        out
    }

    /// The polyhedron scaled by `s > 0` about the origin.
    pub fn scaled(&self, s: f64) -> Result<Self, Error> {
        if !s.is_finite() {
            return Err(Error::NotFinite {
                what: "scale".into(),
            });
        }
        if s <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "scale".into(),
                reason: format!("{s} is not positive"),
            });
        }
        let mut out = self.clone();
        out.surface_index = Default::default();
        for v in &mut out.vertices {
            *v *= s;
        }
        for f in &mut out.faces {
            f.centroid *= s;
            f.offset *= s;
            f.area *= s * s;
        }
        out.centroid *= s;
        out.volume *= s * s * s;
        if let Some(surface) = &self.surface {
            out.surface = Some(Arc::new(surface.map_points(|p| p * s)));
        }
        if let Some(a) = &mut out.approximation {
            a.deviation_bound *= s;
            a.max_plane_distance *= s;
        }
        Ok(out)
    }
}

/// The signed turn angles of every loop edge (see [`Polyhedron::edge_turn`]): atan2 of
/// (**n**_A × **n**_B)·**t** and **n**_A·**n**_B, **t** the edge's unit direction along
/// face A's loop; NaN where the reverse edge has no owner (never in a closed polyhedron).
fn edge_turns(faces: &[Face], vertices: &[Point3<f64>]) -> Vec<Vec<f64>> {
    let mut owner: FxHashMap<(usize, usize), usize> = FxHashMap::default();
    for (fi, f) in faces.iter().enumerate() {
        let k = f.vertices.len();
        for j in 0..k {
            owner.insert((f.vertices[j], f.vertices[(j + 1) % k]), fi);
        }
    }
    faces
        .iter()
        .map(|f| {
            let k = f.vertices.len();
            (0..k)
                .map(|j| {
                    let (a, b) = (f.vertices[j], f.vertices[(j + 1) % k]);
                    let Some(&other) = owner.get(&(b, a)) else {
                        return f64::NAN;
                    };
                    let nb = faces[other].normal;
                    let t = (vertices[b] - vertices[a]).normalize();
                    f.normal.cross(&nb).dot(&t).atan2(f.normal.dot(&nb))
                })
                .collect()
        })
        .collect()
}

/// Face `fi` on its loop: Newell's plane of the loop, or `plane` when given (then the area
/// is that of the loop projected on it).
fn make_face(
    fi: usize,
    loop_: Vec<usize>,
    plane: Option<FacePlane>,
    vertices: &[Point3<f64>],
    diag: f64,
    settings: &MeshSettings,
) -> Result<Face, Error> {
    let pts: Vec<Point3<f64>> = loop_.iter().map(|&v| vertices[v]).collect();
    let o = pts[0];
    // Newell's normal: twice the vector area of the loop.
    let mut nv = Vector3::zeros();
    for k in 1..pts.len() - 1 {
        nv += (pts[k] - o).cross(&(pts[k + 1] - o));
    }
    let (normal, area) = match plane {
        Some((n, _)) => (n, 0.5 * nv.dot(&n)),
        None => (nv / nv.norm(), 0.5 * nv.norm()),
    };
    if !(area > settings.area_tolerance * diag * diag) {
        return Err(Error::ZeroAreaFace { face: fi, area });
    }
    // Signed fan areas along the normal give the exact centroid of non-convex polygons.
    let mut cen = Vector3::zeros();
    let mut wsum = 0.0;
    for k in 1..pts.len() - 1 {
        let w = 0.5 * (pts[k] - o).cross(&(pts[k + 1] - o)).dot(&normal);
        cen += w * ((pts[k] - o) + (pts[k + 1] - o)) / 3.0;
        wsum += w;
    }
    let mut centroid = o + cen / wsum;
    let offset = match plane {
        Some((_, h)) => {
            centroid -= normal * (normal.dot(&centroid.coords) - h);
            h
        }
        None => normal.dot(&centroid.coords),
    };
    let deviation = pts
        .iter()
        .map(|p| (normal.dot(&p.coords) - offset).abs())
        .fold(0.0, f64::max);
    if deviation > settings.planarity_tolerance * diag {
        return Err(Error::NonPlanarFace {
            face: fi,
            deviation,
        });
    }
    // Convex when no turn goes clockwise about the normal (collinear turns allowed).
    let m = pts.len();
    let tol = 1e-12 * diag * diag;
    let convex = (0..m).all(|k| {
        let a = pts[k];
        let b = pts[(k + 1) % m];
        let c = pts[(k + 2) % m];
        (b - a).cross(&(c - b)).dot(&normal) >= -tol
    });
    Ok(Face {
        vertices: loop_,
        normal,
        offset,
        area,
        centroid,
        convex,
    })
}
