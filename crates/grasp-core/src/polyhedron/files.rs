//! Mesh files: Wavefront OBJ and STL (ASCII or binary) into a [`Polyhedron`].

use super::{MeshSettings, Polyhedron};
use crate::Error;
use nalgebra::Point3;
use std::path::Path;
use std::sync::Arc;

impl Polyhedron {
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
