//! Core errors as Python exceptions (classes defined in `rkarm/errors.py`),
//! and the guard that turns a panic into `rkarm.errors.InternalError`.

use pyo3::prelude::*;
use rkarm_core::CoreError;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Build an instance of `rkarm.errors.<class>` with `message`.
pub fn rkarm_error(py: Python<'_>, class: &str, message: String) -> PyErr {
    match py.import("rkarm.errors").and_then(|m| m.getattr(class)) {
        Ok(cls) => match cls.call1((message.clone(),)) {
            Ok(value) => PyErr::from_value(value),
            Err(e) => e,
        },
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(message),
    }
}

/// `rkarm.errors.Interrupted(message)` carrying what was computed before the
/// interrupt as `.partial` (a Ctrl-C loses nothing that was finished).
pub fn interrupted_error<'py>(py: Python<'py>, message: String, partial: Bound<'py, PyAny>) -> PyResult<PyErr> {
    let cls = py.import("rkarm.errors")?.getattr("Interrupted")?;
    Ok(PyErr::from_value(cls.call1((message, partial))?))
}

pub fn to_py(py: Python<'_>, e: CoreError) -> PyErr {
    let class = match &e {
        CoreError::MethodFile { .. } => "MethodFileError",
        CoreError::UnknownMethod { .. } => "UnknownMethodError",
        CoreError::InvalidArgument { .. } => "InvalidArgumentError",
        CoreError::Callback { .. } => "RkarmError",
        CoreError::Interrupted { .. } => "RkarmError",
    };
    rkarm_error(py, class, e.to_string())
}

/// Run `f`, turning a panic into `InternalError` (a Rust panic never crosses
/// into Python as a panic).
pub fn guarded<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(rkarm_error(
                py,
                "InternalError",
                format!("internal error in rkarm's core: {what} (this is a bug; please report it)"),
            ))
        }
    }
}
