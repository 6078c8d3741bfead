//! Python exceptions and the mapping of Rust errors onto them.
//!
//! * `GraspError(Exception)` — base of every exception raised by grasp_rs.
//! * `InvalidInputError(GraspError, ValueError)` — input that is wrong: every variant of
//!   `grasp_core::Error`, `grasp_robot::Error` (and `grasp_plan::PlanError`) maps here; the
//!   message is the Rust error's `Display` followed by its `source()` chain (and the file,
//!   for the loaders of files, when the message does not name it already).
//! * `NoGraspError(GraspError)` — a no-grasp outcome, raised only where the caller asked for
//!   it (`raise_on_failure=True`); by default such outcomes are returned as a status.
//! * `InternalError(GraspError)` — the panic firewall: a Rust panic (a bug) inside a binding
//!   call is caught at the boundary by [`guard_call`] and raised as
//!   `InternalError("internal error in grasp_rs.<function>(<input>): <message> at
//!   <file:line> (a bug in grasp-rs; please report it)")` instead of pyo3's
//!   `PanicException` (a `BaseException`, which `except Exception` would not catch). Rust's
//!   default panic message on standard error is suppressed. Files being written are temporary files with a drop guard
//!   (`grasp_plan::io`), removed while the panic unwinds.
//!
//! Tests trigger the firewall with `GRASP_RS_INJECT_PANIC=start` (checked at the start of
//! every guarded call) or `=write` (inside every atomic write), see
//! `grasp_plan::io::inject_panic`.

use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    grasp_rs,
    GraspError,
    PyException,
    "Base class of every exception raised by grasp_rs."
);
pyo3::create_exception!(
    grasp_rs,
    NoGraspError,
    GraspError,
    "No stable or feasible grasp (raised only where asked for, e.g. `raise_on_failure=True`)."
);

pyo3::create_exception!(
    grasp_rs,
    InternalError,
    GraspError,
    "An internal error (a Rust panic: a bug in grasp-rs, please report it); the message names \
     the function, its input and the panic."
);

static INVALID_INPUT: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `InvalidInputError(GraspError, ValueError)`: two bases, which `create_exception!` cannot
/// express, so the class is made with `type(name, bases, dict)`.
pub fn invalid_input_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    INVALID_INPUT
        .get_or_try_init(py, || -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(
                py,
                [py.get_type::<GraspError>(), py.get_type::<PyValueError>()],
            )?;
            let dict = PyDict::new(py);
            dict.set_item("__module__", "grasp_rs")?;
            dict.set_item(
                "__doc__",
                "Input that is wrong (bad mesh, URDF, scene, setting, face index, …). \
                 Also a ValueError. The message is the Rust error with its cause chain.",
            )?;
            let ty = py
                .get_type::<PyType>()
                .call1(("InvalidInputError", bases, dict))?;
            Ok(ty.cast_into::<PyType>()?.unbind())
        })
        .map(|t| t.bind(py))
}

/// The error's `Display` followed by every `source()` whose text it does not already
/// contain, joined by `": "`.
pub fn message_with_causes(e: &dyn std::error::Error) -> String {
    grasp_plan::error::error_chain(e)
}

/// An `InvalidInputError` with this message.
pub fn invalid_input(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    match invalid_input_type(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), msg.into()),
        Err(e) => e,
    }
}

/// Maps any Rust library error to `InvalidInputError` (message with the cause chain).
pub fn to_py_err(py: Python<'_>, e: &dyn std::error::Error) -> PyErr {
    invalid_input(py, message_with_causes(e))
}

/// Extension to turn `Result<T, E: Error>` into `PyResult<T>`.
pub trait IntoPyResult<T> {
    /// Maps the error with [`to_py_err`].
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T, E: std::error::Error> IntoPyResult<T> for Result<T, E> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py_err(py, &e))
    }
}

/// Like [`IntoPyResult::py_err`], for the loaders of a file: the message names `path` when
/// the Rust error does not already.
pub fn file_err(py: Python<'_>, path: &std::path::Path, e: &dyn std::error::Error) -> PyErr {
    let msg = message_with_causes(e);
    let name = path.display().to_string();
    if msg.contains(&name) {
        invalid_input(py, msg)
    } else {
        invalid_input(py, format!("{name}: {msg}"))
    }
}

/// Where the last panic happened (set by the hook installed in [`register`]).
static PANIC_LOCATION: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    match PANIC_LOCATION.lock().ok().and_then(|mut l| l.take()) {
        Some(loc) => format!("{what} at {loc}"),
        None => what,
    }
}

/// The panic firewall of one binding call: runs `f` (after the test-only injection point
/// `start`, see the module docs) and turns a panic into `InternalError` naming
/// `grasp_rs.<function>` and its input (`input` is evaluated only then).
pub fn guard_call<T>(
    function: &str,
    input: impl FnOnce() -> String,
    f: impl FnOnce() -> PyResult<T>,
) -> PyResult<T> {
    firewall(|| function.to_owned(), input, f)
}

fn firewall<T>(
    function: impl FnOnce() -> String,
    input: impl FnOnce() -> String,
    f: impl FnOnce() -> PyResult<T>,
) -> PyResult<T> {
    let run = || {
        grasp_plan::io::inject_panic("start");
        f()
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(r) => r,
        Err(payload) => Err(InternalError::new_err(format!(
            "internal error in grasp_rs.{}({}): {} (a bug in grasp-rs; please report it)",
            function(),
            input(),
            panic_text(payload.as_ref())
        ))),
    }
}

/// Test hook: panics inside [`guard_call`], to check that a Rust panic surfaces as
/// `InternalError` (not part of the public API).
#[pyfunction]
pub fn _panic_for_tests() -> PyResult<()> {
    guard_call(
        "_panic_for_tests",
        || "no input".into(),
        || panic!("deliberate panic from the test hook"),
    )
}

/// Installs the panic hook of the firewall: it records the location for the
/// `InternalError` message and prints nothing (the exception carries the message).
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            if let (Some(loc), Ok(mut slot)) = (info.location(), PANIC_LOCATION.lock()) {
                *slot = Some(format!("{}:{}", loc.file(), loc.line()));
            }
        }));
    });
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GraspError", py.get_type::<GraspError>())?;
    m.add("InvalidInputError", invalid_input_type(py)?)?;
    m.add("NoGraspError", py.get_type::<NoGraspError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    install_panic_hook();
    m.add_function(pyo3::wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
