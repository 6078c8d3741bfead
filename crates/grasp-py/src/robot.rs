//! `Robot`: a URDF kinematic model (grasp_robot::RobotModel) with its own workspace.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use grasp_robot::{
    FingertipSet, Matrix9xX, RobotData, RobotDescription, RobotModel, fingertip_jacobian,
    forward_kinematics, point_jacobian,
};
use nalgebra::{Matrix6xX, Point3, Vector3};
use numpy::IntoPyArray;
use numpy::PyArray2;
use numpy::ndarray::Array2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array2_col_major, array2_rows, isometry, pose_array, rows, vector};
use crate::errors::{IntoPyResult, file_err, guard_call};

/// A robot model read from URDF: joint tree, limits, collision shapes.
///
/// Joint values `q` are in the order of `joint_names` (actuated joints, depth-first), rad
/// for revolute and m for prismatic joints. All poses and Jacobians are in the world frame
/// = base pose · root link frame (identity base pose unless `set_base_pose` was called).
/// The model is immutable; the per-call workspace is guarded by a lock, so one `Robot` may
/// be shared between threads (calls are serialised).
#[pyclass(module = "grasp_rs", frozen)]
pub struct Robot {
    pub(crate) model: Arc<RobotModel>,
    data: Mutex<RobotData>,
    /// The fingertip links of the robot description, when one was read.
    tips: Option<FingertipSet>,
}

impl Robot {
    fn from_model(model: RobotModel) -> Self {
        let data = Mutex::new(RobotData::new(&model));
        Self {
            model: Arc::new(model),
            data,
            tips: None,
        }
    }

    /// Reads the description at `path` (given, or `beside` the URDF when that file exists)
    /// and keeps its fingertips.
    fn with_description(
        mut self,
        py: Python<'_>,
        given: Option<PathBuf>,
        beside: Option<PathBuf>,
    ) -> PyResult<Self> {
        let Some(path) = given.or(beside.filter(|p| p.is_file())) else {
            return Ok(self);
        };
        let load = || -> Result<FingertipSet, grasp_robot::Error> {
            let d = RobotDescription::from_file(&path)?;
            d.validate(&self.model)?;
            FingertipSet::from_description(&self.model, &d)
        };
        self.tips = Some(load().map_err(|e| file_err(py, &path, &e))?);
        Ok(self)
    }

    /// Runs FK for `q` and gives the locked workspace to `f`.
    fn with_fk<T>(
        &self,
        what: &str,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        f: impl FnOnce(&RobotData) -> PyResult<T>,
    ) -> PyResult<T> {
        let q = vector(q, "q", Some(self.model.dof()))?;
        let input = || format!("robot `{}`, q = {q:?}", self.model.name());
        guard_call(what, input, || {
            let mut data = self.data.lock().unwrap_or_else(|p| p.into_inner());
            forward_kinematics(&self.model, &mut data, &q).py_err(py)?;
            f(&data)
        })
    }

    fn tip_set(
        &self,
        py: Python<'_>,
        tips: Option<Vec<String>>,
        offsets: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<FingertipSet> {
        let offs: [Vector3<f64>; 3] = match offsets {
            None => [Vector3::zeros(); 3],
            Some(o) => {
                let r = rows::<3>(o, "offsets")?;
                if r.len() != 3 {
                    return Err(PyValueError::new_err(format!(
                        "offsets must have shape (3, 3), got shape ({}, 3)",
                        r.len()
                    )));
                }
                std::array::from_fn(|i| Vector3::from(r[i]))
            }
        };
        match tips {
            None => {
                let Some(d) = &self.tips else {
                    return Err(PyValueError::new_err(
                        "no robot description was read: pass tips (3 link names), or load \
                         the robot with description=",
                    ));
                };
                let links = d.links();
                let names = links.map(|l| self.model.links()[l].name.as_str());
                FingertipSet::new(&self.model, std::array::from_fn(|i| (names[i], offs[i])))
                    .py_err(py)
            }
            Some(t) => {
                if t.len() != 3 {
                    return Err(PyValueError::new_err(format!(
                        "tips must name 3 links, got {}",
                        t.len()
                    )));
                }
                FingertipSet::new(
                    &self.model,
                    std::array::from_fn(|i| (t[i].as_str(), offs[i])),
                )
                .py_err(py)
            }
        }
    }
}

#[pymethods]
impl Robot {
    /// Reads a URDF file; relative mesh paths resolve against its directory, `package://`
    /// URIs along `GRASP_PACKAGE_PATH`, `ROS_PACKAGE_PATH`, then its directory and above.
    /// The robot description (`description`, default `<urdf stem>.robot.toml` beside the
    /// URDF when it exists) gives the default fingertip links.
    #[staticmethod]
    #[pyo3(signature = (path, description=None))]
    fn from_urdf(py: Python<'_>, path: PathBuf, description: Option<PathBuf>) -> PyResult<Self> {
        guard_call(
            "Robot.from_urdf",
            || path.display().to_string(),
            || {
                let model =
                    RobotModel::from_urdf_file(&path).map_err(|e| file_err(py, &path, &e))?;
                let beside = RobotDescription::path_beside(&path);
                Self::from_model(model).with_description(py, description, Some(beside))
            },
        )
    }

    /// Parses a URDF string; relative mesh paths resolve against `mesh_dir` (default: the
    /// current directory). `description`: a robot description file giving the default
    /// fingertip links (default: none).
    #[staticmethod]
    #[pyo3(signature = (urdf, mesh_dir=None, description=None))]
    fn from_urdf_string(
        py: Python<'_>,
        urdf: &str,
        mesh_dir: Option<PathBuf>,
        description: Option<PathBuf>,
    ) -> PyResult<Self> {
        let n = urdf.len();
        guard_call(
            "Robot.from_urdf_string",
            || format!("{n} bytes"),
            || {
                let m = match mesh_dir {
                    Some(d) => RobotModel::from_urdf_str_in(urdf, d),
                    None => RobotModel::from_urdf_str(urdf),
                };
                Self::from_model(m.py_err(py)?).with_description(py, description, None)
            },
        )
    }

    /// The fingertip links of the robot description (finger order), `None` without one.
    #[getter]
    fn fingertip_links(&self) -> Option<Vec<String>> {
        self.tips.as_ref().map(|t| {
            t.links()
                .iter()
                .map(|&l| self.model.links()[l].name.clone())
                .collect()
        })
    }

    /// The URDF robot name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// Number of actuated joints (the length of `q`).
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Actuated joint names, in `q` order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model
            .dof_names()
            .into_iter()
            .map(String::from)
            .collect()
    }

    /// Link names, depth-first (index 0 = root).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.links().iter().map(|l| l.name.clone()).collect()
    }

    /// Number of URDF `<collision>` elements of every link: `{link name: count}` (links
    /// without one included, as 0).
    #[getter]
    fn collision_counts(&self) -> std::collections::BTreeMap<String, usize> {
        self.model
            .links()
            .iter()
            .map(|l| (l.name.clone(), l.collision.len()))
            .collect()
    }

    /// Joint limits, (dof, 2) float64 `[lower, upper]`; `∓inf` for continuous joints.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<[f64; 2]> = (0..self.model.dof())
            .map(|k| {
                let (lo, hi) = self.model.dof_limits(k);
                [lo, hi]
            })
            .collect();
        array2_rows(py, &v)
    }

    /// The pose of the root link in the world, (4, 4) float64.
    #[getter]
    fn base_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let data = self.data.lock().unwrap_or_else(|p| p.into_inner());
        pose_array(py, data.base_pose())
    }

    /// Places the root link in the world (a (4, 4) rigid transform).
    fn set_base_pose(&self, pose: &Bound<'_, PyAny>) -> PyResult<()> {
        let iso = isometry(pose, "pose")?;
        let mut data = self.data.lock().unwrap_or_else(|p| p.into_inner());
        data.set_base_pose(iso);
        Ok(())
    }

    /// World pose of every link for `q` ((dof,) float64): `{link name: (4, 4) float64}`.
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.with_fk("Robot.forward_kinematics", py, q, |data| {
            let d = PyDict::new(py);
            for (l, p) in self.model.links().iter().zip(data.link_poses()) {
                d.set_item(&l.name, pose_array(py, p))?;
            }
            Ok(d)
        })
    }

    /// Geometric Jacobian, (6, dof) float64, rows `[v; ω]` in the world frame, of a point
    /// moving with link `link`: ṗ = J[:3] q̇, ω_link = J[3:] q̇.
    ///
    /// `point` ((3,) float64) is in the world frame when `frame="world"` (default) and in the
    /// link's own frame when `frame="link"`; default: the link frame's origin.
    #[pyo3(signature = (q, link, point=None, frame="world"))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: &str,
        point: Option<&Bound<'py, PyAny>>,
        frame: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if frame != "world" && frame != "link" {
            return Err(PyValueError::new_err(format!(
                "frame must be \"world\" or \"link\", got {frame:?}"
            )));
        }
        let p = point.map(|p| vector(p, "point", Some(3))).transpose()?;
        let li = self.model.link_index(link).py_err(py)?;
        self.with_fk("Robot.jacobian", py, q, |data| {
            let pose = data.link_pose(li);
            let pw = match (&p, frame) {
                (None, _) => Point3::from(pose.translation.vector),
                (Some(v), "world") => Point3::new(v[0], v[1], v[2]),
                (Some(v), _) => pose * Point3::new(v[0], v[1], v[2]),
            };
            let mut j = Matrix6xX::zeros(self.model.dof());
            point_jacobian(&self.model, data, li, &pw, &mut j).py_err(py)?;
            array2_col_major(6, j.ncols(), j.as_slice()).map(|a| a.into_pyarray(py))
        })
    }

    /// Stacked positional Jacobian of three fingertip points, (9, dof) float64, world frame
    /// (rows 3i..3i+3 = tip i). Default tips: the origins of the robot description's
    /// fingertip links (`fingertip_links`); `tips` names other links, `offsets` ((3, 3)
    /// float64) are points in those links' frames.
    #[pyo3(signature = (q, tips=None, offsets=None))]
    fn fingertip_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tips: Option<Vec<String>>,
        offsets: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let set = self.tip_set(py, tips, offsets)?;
        self.with_fk("Robot.fingertip_jacobian", py, q, |data| {
            let mut j = Matrix9xX::zeros(self.model.dof());
            fingertip_jacobian(&self.model, data, &set, &mut j).py_err(py)?;
            array2_col_major(9, j.ncols(), j.as_slice()).map(|a| a.into_pyarray(py))
        })
    }

    /// World positions of the three fingertip points, (3, 3) float64 (row i = tip i); same
    /// `tips`/`offsets` as `fingertip_jacobian`.
    #[pyo3(signature = (q, tips=None, offsets=None))]
    fn fingertip_positions<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        tips: Option<Vec<String>>,
        offsets: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let set = self.tip_set(py, tips, offsets)?;
        self.with_fk("Robot.fingertip_positions", py, q, |data| {
            let p = set.positions(data).py_err(py)?;
            Ok(Array2::from_shape_fn((3, 3), |(i, j)| p[i][j]).into_pyarray(py))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, links={})",
            self.model.name(),
            self.model.dof(),
            self.model.links().len()
        )
    }
}
