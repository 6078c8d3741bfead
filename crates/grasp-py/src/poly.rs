//! `Polyhedron`: a closed polyhedron with planar faces (grasp_core::Polyhedron).

use std::path::PathBuf;
use std::sync::Arc;

use grasp_core::{MeshSettings, Polyhedron as CorePolyhedron};
use nalgebra::Point3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::convert::{array1, array2_rows, rows};
use crate::errors::{IntoPyResult, file_err, guard_call};

/// A closed, consistently oriented polyhedron with planar polygon faces and outward
/// normals. Face indices are stable (they are what `stable_grasp(faces=…)` takes).
#[pyclass(module = "grasp_rs", frozen)]
pub struct Polyhedron {
    pub(crate) inner: Arc<CorePolyhedron>,
}

fn to_points(v: Vec<[f64; 3]>) -> Vec<Point3<f64>> {
    v.into_iter()
        .map(|p| Point3::new(p[0], p[1], p[2]))
        .collect()
}

#[pymethods]
impl Polyhedron {
    /// From vertices ((n, 3) float64) and faces (vertex index loops, counter-clockwise seen
    /// from outside).
    #[new]
    fn new(py: Python<'_>, vertices: &Bound<'_, PyAny>, faces: Vec<Vec<usize>>) -> PyResult<Self> {
        let v = to_points(rows::<3>(vertices, "vertices")?);
        let (nv, nf) = (v.len(), faces.len());
        guard_call(
            "Polyhedron",
            || format!("{nv} vertices, {nf} faces"),
            || {
                Ok(Self {
                    inner: Arc::new(CorePolyhedron::new(v, faces).py_err(py)?),
                })
            },
        )
    }

    /// Loads an OBJ or STL triangle mesh and merges coplanar triangles into faces.
    #[staticmethod]
    fn from_mesh(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        guard_call(
            "Polyhedron.from_mesh",
            || path.display().to_string(),
            || {
                let p = CorePolyhedron::from_mesh_file(&path, &MeshSettings::default())
                    .map_err(|e| file_err(py, &path, &e))?;
                Ok(Self { inner: Arc::new(p) })
            },
        )
    }

    /// Convex hull of a point cloud ((n, 3) float64).
    #[staticmethod]
    fn convex_hull(py: Python<'_>, points: &Bound<'_, PyAny>) -> PyResult<Self> {
        let pts = to_points(rows::<3>(points, "points")?);
        let n = pts.len();
        guard_call(
            "Polyhedron.convex_hull",
            || format!("{n} points"),
            || {
                let p = CorePolyhedron::convex_hull(&pts, &MeshSettings::default()).py_err(py)?;
                Ok(Self { inner: Arc::new(p) })
            },
        )
    }

    /// Axis-aligned box of size x × y × z centred at the origin. Faces: 0 = +x, 1 = −x,
    /// 2 = +y, 3 = −y, 4 = +z, 5 = −z.
    #[staticmethod]
    #[pyo3(name = "box")]
    fn cuboid(py: Python<'_>, x: f64, y: f64, z: f64) -> PyResult<Self> {
        guard_call(
            "Polyhedron.box",
            || format!("{x}, {y}, {z}"),
            || {
                Ok(Self {
                    inner: Arc::new(CorePolyhedron::cuboid(x, y, z).py_err(py)?),
                })
            },
        )
    }

    /// Vertices, (n, 3) float64.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<[f64; 3]> = self
            .inner
            .vertices()
            .iter()
            .map(|p| [p.x, p.y, p.z])
            .collect();
        array2_rows(py, &v)
    }

    /// Faces as vertex index loops (counter-clockwise seen from outside).
    #[getter]
    fn faces(&self) -> Vec<Vec<usize>> {
        self.inner
            .faces()
            .iter()
            .map(|f| f.vertices.clone())
            .collect()
    }

    /// Outward unit face normals, (m, 3) float64.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<[f64; 3]> = self.inner.faces().iter().map(|f| f.normal.into()).collect();
        array2_rows(py, &v)
    }

    /// Face plane offsets h (face i lies in nᵢ·x = hᵢ), (m,) float64.
    #[getter]
    fn offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.faces().iter().map(|f| f.offset).collect())
    }

    /// Face areas (m²), (m,) float64.
    #[getter]
    fn areas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.inner.faces().iter().map(|f| f.area).collect())
    }

    /// Face area centroids, (m, 3) float64.
    #[getter]
    fn centroids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<[f64; 3]> = self
            .inner
            .faces()
            .iter()
            .map(|f| [f.centroid.x, f.centroid.y, f.centroid.z])
            .collect();
        array2_rows(py, &v)
    }

    /// What mesh intake repaired, as one line (`"no repair"` for a clean mesh).
    #[getter]
    fn repair(&self) -> String {
        self.inner.repair().to_string()
    }

    /// Enclosed volume (m³).
    #[getter]
    fn volume(&self) -> f64 {
        self.inner.volume()
    }

    /// Volume centroid, (3,) float64.
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let c = self.inner.centroid();
        array1(py, vec![c.x, c.y, c.z])
    }

    /// Largest vertex distance from the volume centroid (the torque scale of ε).
    #[getter]
    fn max_radius(&self) -> f64 {
        self.inner.max_radius()
    }

    /// Number of faces.
    fn __len__(&self) -> usize {
        self.inner.face_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Polyhedron(vertices={}, faces={}, volume={:.6e})",
            self.inner.vertices().len(),
            self.inner.face_count(),
            self.inner.volume()
        )
    }
}
