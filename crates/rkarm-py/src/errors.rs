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
        CoreError::ModelFile { .. } => "ModelFileError",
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

/// At most once every `every`: the pace of work that re-acquires the GIL
/// from inside a long run (signal polls, progress callbacks).
pub struct Throttle {
    every: std::time::Duration,
    last: Option<std::time::Instant>,
}

impl Throttle {
    /// Due first after `every` (`started`), or at once.
    pub fn new(every: std::time::Duration, started: bool) -> Throttle {
        Throttle { every, last: started.then(std::time::Instant::now) }
    }

    /// Whether `every` has passed since it was last due (and if so, it is due now).
    pub fn due(&mut self) -> bool {
        if self.last.is_some_and(|l| l.elapsed() < self.every) {
            return false;
        }
        self.last = Some(std::time::Instant::now());
        true
    }
}

/// A cancellation hook for long computations of the core run without the GIL
/// (the exact order conditions): every `EVERY` it re-acquires the GIL and
/// runs Python's signal handlers, and keeps the error they raise (Ctrl-C:
/// KeyboardInterrupt) so that the caller can re-raise it as `Interrupted`.
pub struct SignalPoll {
    pace: std::sync::Mutex<Throttle>,
    error: std::sync::Mutex<Option<PyErr>>,
}

impl SignalPoll {
    const EVERY: std::time::Duration = std::time::Duration::from_millis(20);

    pub fn new() -> Self {
        let pace = Throttle::new(Self::EVERY, true);
        SignalPoll { pace: std::sync::Mutex::new(pace), error: std::sync::Mutex::new(None) }
    }

    /// `true`: stop (a signal handler raised).
    pub fn stop(&self) -> bool {
        let mut error = self.error.lock().unwrap_or_else(|e| e.into_inner());
        if error.is_some() {
            return true;
        }
        if !self.pace.lock().unwrap_or_else(|e| e.into_inner()).due() {
            return false;
        }
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            *error = Some(e);
            return true;
        }
        false
    }

    /// The error a signal handler raised, as Python should see it: a Ctrl-C
    /// becomes `rkarm.errors.Interrupted` (nothing partial to keep: `partial` is None).
    pub fn take_error(&self, py: Python<'_>, what: &str) -> Option<PyErr> {
        let e = self.error.lock().unwrap_or_else(|e| e.into_inner()).take()?;
        if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
            return Some(
                interrupted_error(py, format!("{what}: interrupted (Ctrl-C)"), py.None().into_bound(py)).unwrap_or(e),
            );
        }
        Some(e)
    }
}

impl Default for SignalPoll {
    fn default() -> Self {
        Self::new()
    }
}
