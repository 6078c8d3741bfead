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

use crate::Error;
use crate::approx::{Approximation, SurfaceMesh};
use crate::repair::MeshRepair;
use nalgebra::{Isometry3, Point3, Vector3};
use rustc_hash::{FxHashMap, FxHashSet};
use std::path::Path;
use std::sync::Arc;

/// Tolerances used when building a polyhedron from a triangle mesh or a point cloud.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshSettings {
    /// Two adjacent triangles are merged into one face when their normals differ by less
    /// than this angle, in radians (default: 1e-4 rad ≈ 0.006°).
    pub merge_angle: f64,
    /// …and every vertex of the triangle is within this distance of the growing face's
    /// plane, relative to the mesh's bounding-box diagonal (default: 1e-6).
    pub merge_distance: f64,
    /// A face is planar when all its vertices are within this distance of its plane,
    /// relative to the bounding-box diagonal (default: 1e-6).
    pub planarity_tolerance: f64,
    /// A face (or triangle) has zero area when its area is below this times the squared
    /// bounding-box diagonal (default: 1e-14).
    pub area_tolerance: f64,
    /// Mesh intake welds vertices closer than this distance, relative to the bounding-box
    /// diagonal (default: 1e-7, i.e. 10 nm on a 10 cm object: float rounding of exported
    /// texture seams, never two distinct features).
    pub weld_distance: f64,
    /// Planar approximation of curved meshes ([`crate::approx`]): the largest distance of a
    /// facet point from the true surface, relative to the bounding-box diagonal (default
    /// 0.00625: 0.5 mm on an 8 cm diagonal). Facets are grown in a slab of half this width.
    pub deviation: f64,
    /// The planar facets replace a mesh's exact faces only when there are at most this
    /// fraction as many of them (default 0.75): a box, a prism or a coarse cylinder (whose
    /// sides cannot be merged within the deviation) keeps its exact faces unchanged; the
    /// narrow strips of a finely tessellated curved surface are merged.
    pub approximation_gain: f64,
    /// Mesh intake fills a boundary loop (a missing scan patch) when the loop's extent is at
    /// most this fraction of the bounding-box diagonal (default 0.4); larger openings (a
    /// cup's rim) keep the convex-hull stand-in.
    pub max_hole_fraction: f64,
}

impl Default for MeshSettings {
    fn default() -> Self {
        Self {
            merge_angle: 1e-4,
            merge_distance: 1e-6,
            planarity_tolerance: 1e-6,
            area_tolerance: 1e-14,
            weld_distance: 1e-7,
            deviation: 0.00625,
            approximation_gain: 0.75,
            max_hole_fraction: 0.4,
        }
    }
}

impl MeshSettings {
    /// Checks every field (finite, positive, angle below π/2, relative values below 1).
    pub fn validate(&self) -> Result<(), Error> {
        let check = |field: &str, v: f64, hi: f64| {
            if v.is_finite() && v > 0.0 && v < hi {
                Ok(())
            } else {
                Err(Error::InvalidSetting {
                    field: format!("MeshSettings::{field}"),
                    reason: format!("{v} is not in (0, {hi})"),
                })
            }
        };
        check("merge_angle", self.merge_angle, std::f64::consts::FRAC_PI_2)?;
        check("merge_distance", self.merge_distance, 1.0)?;
        check("planarity_tolerance", self.planarity_tolerance, 1.0)?;
        check("area_tolerance", self.area_tolerance, 1.0)?;
        check("weld_distance", self.weld_distance, 1.0)?;
        check("deviation", self.deviation, 1.0)?;
        check("approximation_gain", self.approximation_gain, 1.0)?;
        check("max_hole_fraction", self.max_hole_fraction, 1.0)
    }
}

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
    }

    /// The polyhedron whose faces are the boundary loops of `groups` (edge-connected sets of
    /// triangles of a closed, consistently oriented mesh; `edge_owner` maps each directed
    /// edge to its triangle). A group with a hole or a pinched boundary (a washer's flat
    /// side) is split into simple polygons, counted in [`MeshRepair::split_faces`]. With
    /// `planes`, each group's faces get its plane (see [`Polyhedron::build`]).
    pub(crate) fn from_groups(
        vertices: Vec<Point3<f64>>,
        triangles: &[[usize; 3]],
        edge_owner: &FxHashMap<(usize, usize), usize>,
        groups: &[Vec<usize>],
        planes: Option<&[FacePlane]>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        let mut group = vec![usize::MAX; triangles.len()];
        for (gi, members) in groups.iter().enumerate() {
            members.iter().for_each(|&t| group[t] = gi);
        }
        let mut faces = Vec::with_capacity(groups.len());
        let mut face_planes = Vec::new();
        let mut split_faces = 0;
        for (gi, members) in groups.iter().enumerate() {
            if let Some(l) = boundary_loop(members, |t| group[t] == gi, triangles, edge_owner) {
                faces.push(l);
                face_planes.extend(planes.map(|p| p[gi]));
                continue;
            }
            split_faces += 1;
            for disk in split_into_disks(members, triangles, edge_owner) {
                let inside: FxHashSet<usize> = disk.iter().copied().collect();
                let l = boundary_loop(&disk, |t| inside.contains(&t), triangles, edge_owner)
                    .ok_or(Error::FaceWithHole { face: faces.len() })?;
                faces.push(l);
                face_planes.extend(planes.map(|p| p[gi]));
            }
        }
        let planes = planes.map(|_| face_planes);
        let mut poly = Self::build(vertices, faces, planes, settings)?;
        poly.repair.split_faces = split_faces;
        Ok(poly)
    }

    /// Loads a Wavefront OBJ triangle (or polygon, fan-triangulated) mesh and merges
    /// coplanar triangles (see [`Polyhedron::from_triangles`]). All objects of the file
    /// form one mesh.
    pub fn from_obj_file(path: impl AsRef<Path>, settings: &MeshSettings) -> Result<Self, Error> {
        let path = path.as_ref();
        // Read the whole file first: the I/O error (a directory, EIO, …) is then reported
        // as such instead of tobj's bare "read error".
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_obj_bytes(&bytes, path, settings)
    }

    /// Parses Wavefront OBJ text held in memory, exactly as [`Polyhedron::from_obj_file`]
    /// does a file, except that no other file is read (`mtllib` is ignored: materials are
    /// unused). `name` is the path reported in errors.
    pub fn from_obj_bytes(
        bytes: &[u8],
        name: impl AsRef<Path>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        let path = name.as_ref();
        let no_materials = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
        let (models, _materials) =
            tobj::load_obj_buf(&mut &bytes[..], &OBJ_LOAD_OPTIONS, no_materials).map_err(|e| {
                Error::Parse {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                }
            })?;
        let (vertices, tris) = obj_triangles(&models);
        Self::from_file_triangles(path, vertices, tris, settings)
    }

    /// Loads an STL (ASCII or binary) triangle mesh, welds identical vertices and merges
    /// coplanar triangles (see [`Polyhedron::from_triangles`]).
    pub fn from_stl_file(path: impl AsRef<Path>, settings: &MeshSettings) -> Result<Self, Error> {
        let path = path.as_ref();
        // As for OBJ: read errors (a directory, EIO, …) are I/O errors, not parse errors.
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_stl_bytes(&bytes, path, settings)
    }

    /// Parses an STL (ASCII or binary) mesh held in memory, exactly as
    /// [`Polyhedron::from_stl_file`] does a file. `name` is the path reported in errors.
    pub fn from_stl_bytes(
        bytes: &[u8],
        name: impl AsRef<Path>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        Self::from_stl_reader(&mut std::io::Cursor::new(bytes), name.as_ref(), settings)
    }

    fn from_stl_reader(
        reader: &mut (impl std::io::Read + std::io::Seek),
        path: &Path,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        let mesh = stl_io::read_stl(reader).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let vertices: Vec<Point3<f64>> = mesh
            .vertices
            .iter()
            .map(|v| Point3::new(v.0[0] as f64, v.0[1] as f64, v.0[2] as f64))
            .collect();
        let tris: Vec<[usize; 3]> = mesh.faces.iter().map(|f| f.vertices).collect();
        Self::from_file_triangles(path, vertices, tris, settings)
    }

    /// The common end of the file loaders: a file without triangles is a parse error;
    /// the soup is repaired, then coplanar triangles merged.
    fn from_file_triangles(
        path: &Path,
        vertices: Vec<Point3<f64>>,
        tris: Vec<[usize; 3]>,
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        if tris.is_empty() {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                message: "no triangles".into(),
            });
        }
        Self::from_triangle_soup(vertices, &tris, settings)
    }

    /// Builds a polyhedron from any triangle soup, as the file loaders do: the mesh is
    /// welded, cleaned, oriented, small holes filled and, when still open or non-manifold,
    /// replaced by its convex hull (see [`crate::repair`]); then coplanar triangles are
    /// merged as in [`Polyhedron::from_triangles`]. A curved mesh (whose exact faces are many
    /// narrow strips, [`MeshSettings::approximation_gain`]) is replaced by planar facets within
    /// [`MeshSettings::deviation`] of it ([`crate::approx`]). [`Polyhedron::repair`] says
    /// what was changed, [`Polyhedron::approximation`] what was approximated.
    ///
    /// Errors only for what cannot be an object: non-finite coordinates, bad indices, no
    /// volume.
    pub fn from_triangle_soup(
        vertices: Vec<Point3<f64>>,
        triangles: &[[usize; 3]],
        settings: &MeshSettings,
    ) -> Result<Self, Error> {
        let fixed = crate::repair::repair_soup(vertices, triangles, settings)?;
        let mut poly = Self::from_triangles(fixed.vertices.clone(), &fixed.triangles, settings)?;
        // A failed approximation keeps the exact faces (the ranking then says whether
        // there are too many of them).
        if let Ok(approx) = crate::approx::approximate(fixed.vertices, &fixed.triangles, settings)
            && (approx.face_count() as f64)
                <= settings.approximation_gain * poly.face_count() as f64
        {
            poly = approx;
        }
        if let Some(open) = fixed.open_surface {
            // Contacts on the hull stand-in are re-checked on the open mesh itself (a
            // contact on the hull's lid over a cup's opening touches nothing).
            poly.surface = Some(Arc::new(open));
        }
        let split = poly.repair.split_faces;
        poly.repair = fixed.repair;
        poly.repair.split_faces = split;
        Ok(poly)
    }

    /// Loads `.obj` or `.stl` (case-insensitive extension).
    pub fn from_mesh_file(path: impl AsRef<Path>, settings: &MeshSettings) -> Result<Self, Error> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("obj") => Self::from_obj_file(path, settings),
            Some("stl") => Self::from_stl_file(path, settings),
            _ => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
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

/// How OBJ files are read: polygons fan-triangulated, points and lines ignored.
const OBJ_LOAD_OPTIONS: tobj::LoadOptions = tobj::LoadOptions {
    triangulate: true,
    single_index: false,
    ignore_points: true,
    ignore_lines: true,
};

/// All models of an OBJ file as one triangle soup.
fn obj_triangles(models: &[tobj::Model]) -> (Vec<Point3<f64>>, Vec<[usize; 3]>) {
    let mut vertices = Vec::new();
    let mut tris = Vec::new();
    for m in models {
        let base = vertices.len();
        let p = &m.mesh.positions;
        for c in p.chunks_exact(3) {
            vertices.push(Point3::new(c[0] as f64, c[1] as f64, c[2] as f64));
        }
        for t in m.mesh.indices.chunks_exact(3) {
            tris.push([
                base + t[0] as usize,
                base + t[1] as usize,
                base + t[2] as usize,
            ]);
        }
    }
    (vertices, tris)
}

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

fn check_indices(faces: &[Vec<usize>], n: usize) -> Result<(), Error> {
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
fn compact(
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
fn boundary_loop(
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
fn split_into_disks(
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
fn check_edges(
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
