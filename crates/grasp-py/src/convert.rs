//! numpy ↔ Rust conversions with the checks the stubs promise: a wrong dtype is a
//! `TypeError`, a wrong shape a `ValueError`, both naming the expected shape.

use nalgebra::{Isometry3, Matrix4};
use numpy::ndarray::{Array1, Array2, ShapeBuilder};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Reads a float64 ndarray (any layout) or a (nested) Python sequence of numbers into a
/// shape and row-major values. Other ndarray dtypes are a `TypeError`.
fn read_f64(
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: &str,
) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        if !arr.dtype().is_equiv_to(&numpy::dtype::<f64>(py)) {
            return Err(PyTypeError::new_err(format!(
                "{name} must be a float64 array of shape {expected}, got dtype {}",
                arr.dtype()
            )));
        }
        let arr = arr.cast::<PyArrayDyn<f64>>()?;
        let ro = arr.readonly();
        let view = ro.as_array();
        return Ok((view.shape().to_vec(), view.iter().copied().collect()));
    }
    if obj.is_instance_of::<pyo3::types::PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>()
    {
        return Err(PyTypeError::new_err(format!(
            "{name} must be a float64 array of shape {expected}, got {}",
            obj.get_type().name()?
        )));
    }
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        return Ok((vec![v.len()], v));
    }
    if let Ok(rows) = obj.extract::<Vec<Vec<f64>>>() {
        let cols = rows.first().map_or(0, Vec::len);
        if rows.iter().any(|r| r.len() != cols) {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape {expected}: its rows have different lengths"
            )));
        }
        let n = rows.len();
        return Ok((vec![n, cols], rows.into_iter().flatten().collect()));
    }
    Err(PyTypeError::new_err(format!(
        "{name} must be a float64 array of shape {expected}, got {}",
        obj.get_type().name()?
    )))
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A 1-D float64 vector of length `len` (`None`: any length).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, len: Option<usize>) -> PyResult<Vec<f64>> {
    // A 1-D float64 array (the common case, e.g. q in a loop): no shape vector.
    if let Ok(arr) = obj.cast::<PyArray1<f64>>() {
        let v = arr.readonly().as_array().to_vec();
        if len.is_none_or(|n| v.len() == n) {
            return Ok(v);
        }
    }
    let expected = len.map_or("(n,)".to_string(), |n| format!("({n},)"));
    let (shape, v) = read_f64(obj, name, &expected)?;
    if shape.len() != 1 || len.is_some_and(|n| shape[0] != n) {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {expected}, got shape {}",
            shape_str(&shape)
        )));
    }
    Ok(v)
}

/// A float64 array of shape (n, C) as rows.
pub fn rows<const C: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; C]>> {
    let expected = format!("(n, {C})");
    let (shape, v) = read_f64(obj, name, &expected)?;
    if shape.len() != 2 || shape[1] != C {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {expected}, got shape {}",
            shape_str(&shape)
        )));
    }
    Ok(v.chunks_exact(C)
        .map(|c| std::array::from_fn(|i| c[i]))
        .collect())
}

/// A float64 (4, 4) homogeneous rigid transform.
pub fn isometry(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Isometry3<f64>> {
    let (shape, v) = read_f64(obj, name, "(4, 4)")?;
    if shape != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (4, 4), got shape {}",
            shape_str(&shape)
        )));
    }
    let m = Matrix4::from_row_slice(&v);
    let r = m.fixed_view::<3, 3>(0, 0).into_owned();
    let ortho = (r.transpose() * r - nalgebra::Matrix3::identity())
        .abs()
        .max();
    let bottom = (m.fixed_view::<1, 4>(3, 0) - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0))
        .abs()
        .max();
    if !(ortho < 1e-6 && bottom < 1e-12 && r.determinant() > 0.0) {
        return Err(PyValueError::new_err(format!(
            "{name} must be a rigid transform (rotation part orthonormal with det +1, last row [0, 0, 0, 1])"
        )));
    }
    let rot = nalgebra::Rotation3::from_matrix(&r);
    Ok(Isometry3::from_parts(
        nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
    ))
}

/// A (n,) float64 array.
pub fn array1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v).into_pyarray(py)
}

/// A (n, C) float64 array from rows.
pub fn array2_rows<'py, const C: usize>(
    py: Python<'py>,
    rows: &[[f64; C]],
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.len(), C), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// A (rows, cols) array from column-major data (nalgebra's storage order) in one copy: the
/// array is Fortran-ordered (the Jacobians, whose Python calls are timed against
/// Pinocchio's).
pub fn array2_col_major(rows: usize, cols: usize, data: &[f64]) -> PyResult<Array2<f64>> {
    Array2::from_shape_vec((rows, cols).f(), data.to_vec()).map_err(|e| {
        pyo3::exceptions::PyRuntimeError::new_err(format!(
            "internal: a ({rows}, {cols}) matrix: {e}"
        ))
    })
}

/// The (4, 4) homogeneous matrix of a pose.
pub fn pose_array<'py>(py: Python<'py>, p: &Isometry3<f64>) -> Bound<'py, PyArray2<f64>> {
    let h = p.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| h[(i, j)]).into_pyarray(py)
}

/// Python → JSON for settings dicts: dict (str keys), list/tuple, str, bool, int, float
/// (numpy scalars via `float()`/`int()`), None.
pub fn py_to_json(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{name}: keys must be str")))?;
            let val = py_to_json(&v, &format!("{name}.{key}"))?;
            map.insert(key, val);
        }
        return Ok(Value::Object(map));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(Value::String(s));
    }
    if (obj.is_instance_of::<pyo3::types::PyInt>() || obj.hasattr("__index__")?)
        && let Ok(i) = obj.extract::<i64>()
    {
        return Ok(Value::from(i));
    }
    if let Ok(x) = obj.extract::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{name} is not finite ({x})")));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<pyo3::types::PyTuple>() {
        let mut out = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            out.push(py_to_json(&v?, &format!("{name}[{i}]"))?);
        }
        return Ok(Value::Array(out));
    }
    Err(PyTypeError::new_err(format!(
        "{name}: cannot use a {} as a setting value",
        obj.get_type().name()?
    )))
}
