//! Integration for Python: fixed steps or adaptive, a Python callable or a
//! built-in system (the latter with the GIL released, no Python per step).

use crate::errors::{guarded, interrupted_error, rkarm_error, to_py};
use crate::methods::CoreMethod;
use crate::systems::{with_concrete_system, Builtin, CoreSystem, Derivatives, PyCallable};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyFloat, PyList, PyString, PyTuple};
use rkarm_core::integrate::adaptive::{
    integrate_adaptive, AdaptiveOptions, AdaptiveSolution, Estimator, Events, LinearEvent, LinearEvents, PiController,
};
use rkarm_core::integrate::dense::DenseSegments;
use rkarm_core::integrate::driver::{
    integrate_fixed, FixedOptions, Output, Solution, Status, DEFAULT_MAX_OUTPUT_BYTES, FINISHED,
};
use rkarm_core::integrate::steppers::SecondDerivative;
use rkarm_core::integrate::system::OdeSystem;
use rkarm_core::with_stepper;
use rkarm_core::CoreError;

pub(crate) fn states<'py>(py: Python<'py>, n: usize, flat: &[f64]) -> Bound<'py, PyArray2<f64>> {
    // SciPy's layout: y[i, k] is component i at the k-th time
    let m = flat.len().checked_div(n).unwrap_or(0);
    // SAFETY: a new array that only this function refers to, filled
    // completely below before anyone else sees it (written through a plain
    // slice: the borrow tracking of `readwrite` costs more than the copy on
    // the short runs that are this function's common case).
    unsafe {
        let y = PyArray2::<f64>::new(py, [n, m], false);
        if let Ok(out) = y.as_slice_mut() {
            for (i, row) in out.chunks_exact_mut(m.max(1)).enumerate().take(n) {
                for (k, v) in row.iter_mut().enumerate() {
                    *v = flat[k * n + i];
                }
            }
        }
        y
    }
}

/// The fields of a result that most runs leave as they are, in the order
/// `result_dict` sets the rest.
static RESULT_TEMPLATE: PyOnceLock<Py<PyDict>> = PyOnceLock::new();
static EXTRA_TEMPLATE: PyOnceLock<Py<PyDict>> = PyOnceLock::new();

/// A value of a template dict.
enum Value {
    None,
    Int(i64),
    Bool(bool),
    Text(&'static str),
}

/// A copy of a dict made once, with these keys and values: one allocation
/// of the right size, where inserting the keys one by one would resize the
/// dict as it grows.
fn copy_of<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyDict>>,
    entries: &[(&str, Value)],
) -> PyResult<Bound<'py, PyDict>> {
    let template = cell.get_or_try_init(py, || -> PyResult<Py<PyDict>> {
        let d = PyDict::new(py);
        for (key, value) in entries {
            let key = PyString::intern(py, key);
            match *value {
                Value::None => d.set_item(key, py.None())?,
                Value::Int(x) => d.set_item(key, x)?,
                Value::Bool(x) => d.set_item(key, x)?,
                Value::Text(x) => d.set_item(key, x)?,
            }
        }
        Ok(d.unbind())
    })?;
    template.bind(py).copy()
}

/// The result as a dict with exactly the fields of `rkarm.OdeResult` (but
/// `method` and `h`, which the Python side adds), already of their types, so
/// that Python can adopt it as the result's `__dict__` without converting
/// field by field. The keys are interned: a fresh string per key and call
/// was a noticeable part of a short run; so is each value set, and the
/// template's status and message are those of a run that reached its end.
fn result_dict<'py>(
    py: Python<'py>,
    sol: &Solution,
    naccept: u64,
    step_doubling: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = copy_of(
        py,
        &RESULT_TEMPLATE,
        &[
            ("t", Value::None),
            ("y", Value::None),
            ("nfev", Value::None),
            ("nsteps", Value::None),
            ("status", Value::Int(Status::Finished as i64)),
            ("message", Value::Text(FINISHED)),
            ("sol", Value::None),
            ("t_events", Value::None),
            ("y_events", Value::None),
            ("njev", Value::Int(0)),
            ("nlu", Value::Int(0)),
            ("naccept", Value::None),
            ("nreject", Value::Int(0)),
            ("extra", Value::None),
        ],
    )?;
    d.set_item(intern!(py, "t"), PyArray1::from_slice(py, &sol.t))?;
    d.set_item(intern!(py, "y"), states(py, sol.n, &sol.y))?;
    d.set_item(intern!(py, "nfev"), sol.nfev)?;
    d.set_item(intern!(py, "nsteps"), sol.nsteps)?;
    if sol.status != Status::Finished || sol.message != FINISHED {
        d.set_item(intern!(py, "status"), sol.status as i32)?;
        d.set_item(intern!(py, "message"), &sol.message)?;
    }
    d.set_item(intern!(py, "naccept"), naccept)?;
    let extra = copy_of(
        py,
        &EXTRA_TEMPLATE,
        &[
            ("step_doubling", Value::Bool(false)),
            ("n_second_derivatives", Value::Int(0)),
            ("mean_fallbacks", Value::Int(0)),
        ],
    )?;
    if step_doubling {
        extra.set_item(intern!(py, "step_doubling"), true)?;
    }
    if sol.counters.second_derivatives > 0 {
        extra.set_item(intern!(py, "n_second_derivatives"), sol.counters.second_derivatives)?;
    }
    if sol.counters.mean_fallbacks > 0 {
        extra.set_item(intern!(py, "mean_fallbacks"), sol.counters.mean_fallbacks)?;
    }
    d.set_item(intern!(py, "extra"), extra)?;
    Ok(d)
}

/// A copy of the initial state, made with the GIL held (so nothing else can
/// write the array meanwhile), without the numpy crate's borrow tracking
/// of a `PyReadonlyArray`: on a short run that costs more than the copy.
fn state_copy(y0: &Bound<'_, PyArray1<f64>>) -> Vec<f64> {
    // a strided array (y0[::2]) has no slice; its view is copied instead
    y0.to_vec().unwrap_or_else(|_| y0.to_owned_array().to_vec())
}

/// The interrupt poll for built-in systems: re-acquires the GIL to check signals.
pub(crate) fn poll_signals(slot: &mut Option<PyErr>) -> bool {
    match Python::attach(|py| py.check_signals()) {
        Ok(()) => true,
        Err(e) => {
            *slot = Some(e);
            false
        }
    }
}

/// A signal (Ctrl-C) that arrived after the run's last poll: the run is
/// complete, but the user asked to stop, so it is reported as an interrupt
/// with the whole result (rather than a bare KeyboardInterrupt at the next
/// Python instruction, which would lose it).
pub(crate) fn late_signal(py: Python<'_>) -> Option<PyErr> {
    py.check_signals().err()
}

/// Integrate with fixed step h. Returns a dict with t, y (n x m), nfev,
/// nsteps, status, message. `fun` is a `CoreSystem` or a Python callable.
#[pyfunction]
#[pyo3(signature = (method, fun, t0, t1, y0, h, t_eval = None, args = None, second_derivative = "exact",
                    jac = None, jvp = None, dfdt = None, max_output_bytes = DEFAULT_MAX_OUTPUT_BYTES))]
#[allow(clippy::too_many_arguments)]
pub fn solve_fixed<'py>(
    py: Python<'py>,
    method: &CoreMethod,
    fun: &Bound<'py, PyAny>,
    t0: f64,
    t1: f64,
    y0: &Bound<'py, PyArray1<f64>>,
    h: f64,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    args: Option<Bound<'py, PyTuple>>,
    second_derivative: &str,
    jac: Option<Bound<'py, PyAny>>,
    jvp: Option<Bound<'py, PyAny>>,
    dfdt: Option<Bound<'py, PyAny>>,
    max_output_bytes: u64,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let y0 = state_copy(y0);
        let output = match &t_eval {
            Some(ts) => Output::At(ts.as_array().to_vec()),
            None => Output::EveryStep,
        };
        let tab = method.scheme.clone();
        let opts = FixedOptions { h, output, max_output_bytes };
        let (second, n) = (second_derivative.parse::<SecondDerivative>().map_err(|e| to_py(py, e))?, y0.len());
        if let Ok(builtin) = fun.cast::<CoreSystem>() {
            let mut sys = builtin.get().inner.clone();
            check_dim(py, &sys, y0.len())?;
            let mut interrupt: Option<PyErr> = None;
            let sol = py
                .detach(|| {
                    with_stepper!(&*tab, n, second, |k| with_concrete_system!(&mut sys, s => {
                        integrate_fixed(k, s, (t0, t1), &y0, &opts, &mut |_| poll_signals(&mut interrupt))
                    }))
                })
                .map_err(|e| to_py(py, e))?;
            // fixed steps: every step is accepted
            let interrupt = interrupt.or_else(|| late_signal(py));
            return finish(py, sol.status, result_dict(py, &sol, sol.nsteps, false)?, interrupt, &sol);
        }
        let mut sys = PyCallable::new(py, fun, args, y0.len());
        sys.derivatives = Derivatives { jac, jvp, dfdt };
        let mut keep_going = |_: f64| py.check_signals().is_ok();
        let sol =
            with_stepper!(&*tab, n, second, |k| integrate_fixed(k, &mut sys, (t0, t1), &y0, &opts, &mut keep_going))
                .map_err(|e| to_py(py, e))?;
        let pending = pending_error(py, &sol, sys.error.take()).or_else(|| late_signal(py));
        let d = result_dict(py, &sol, sol.nsteps, false)?;
        d.set_item(intern!(py, "njev"), sys.jacobian_calls)?;
        finish(py, sol.status, d, pending, &sol)
    })
}

/// A built-in system's dimension against y0's (checked here rather than in
/// Python, where reading the dimension is a call into the extension).
fn check_dim(py: Python<'_>, sys: &Builtin, n: usize) -> PyResult<()> {
    if sys.dim() == n {
        return Ok(());
    }
    Err(rkarm_error(py, "ShapeError", format!("y0 has {n} components but the system has dimension {}", sys.dim())))
}

fn pending_error(py: Python<'_>, sol: &Solution, from_fun: Option<PyErr>) -> Option<PyErr> {
    match (&sol.error, from_fun) {
        (_, Some(e)) => Some(e),
        (Some(e), None) => Some(to_py(py, e.clone())),
        (None, None) => None,
    }
}

/// Return the result, or raise the pending error with the partial result.
fn finish<'py>(
    py: Python<'py>,
    status: Status,
    d: Bound<'py, PyDict>,
    pending: Option<PyErr>,
    sol: &Solution,
) -> PyResult<Bound<'py, PyDict>> {
    match pending {
        None if status == Status::Interrupted => Err(interrupted(py, sol, d)?),
        Some(e) if e.is_instance_of::<PyKeyboardInterrupt>(py) => Err(interrupted(py, sol, d)?),
        Some(e) => {
            // the user's own exception, with the partial result attached
            let _ = e.value(py).setattr("partial", d);
            Err(e)
        }
        None => Ok(d),
    }
}

fn interrupted<'py>(py: Python<'py>, sol: &Solution, d: Bound<'py, PyDict>) -> PyResult<PyErr> {
    let message = format!("interrupted at t = {}; the result so far is in the exception's .partial", sol.t_stop);
    interrupted_error(py, message, d.into_any())
}

/// Event functions written in Python: g(t, y, *args) -> float.
struct PyEvents<'py> {
    py: Python<'py>,
    funcs: Vec<Bound<'py, PyAny>>,
    terminal: Vec<u64>,
    direction: Vec<f64>,
    args: Bound<'py, PyTuple>,
    error: Option<PyErr>,
}

impl PyEvents<'_> {
    fn call(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> PyResult<()> {
        for (i, g) in self.funcs.iter().enumerate() {
            let y_arr = PyArray1::from_slice(self.py, y);
            let mut call_args = vec![t.into_pyobject(self.py)?.into_any(), y_arr.into_any()];
            call_args.extend(self.args.iter());
            let v = g.call1(PyTuple::new(self.py, call_args)?)?;
            out[i] = match v.extract::<f64>() {
                Ok(x) => x,
                Err(_) => {
                    return Err(rkarm_error(
                        self.py,
                        "ShapeError",
                        format!("event function {i} returned {}; it must return a single number", v.repr()?),
                    ))
                }
            };
            if !out[i].is_finite() {
                return Err(rkarm_error(
                    self.py,
                    "InvalidArgumentError",
                    format!("event function {i} returned {} at t = {t}", out[i]),
                ));
            }
        }
        Ok(())
    }
}

impl Events for PyEvents<'_> {
    fn count(&self) -> usize {
        self.funcs.len()
    }
    fn eval(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> rkarm_core::Result<()> {
        self.call(t, y, out).map_err(|e| {
            let message = e.to_string();
            self.error = Some(e);
            CoreError::Callback { t, message }
        })
    }
    fn terminal(&self, i: usize) -> u64 {
        self.terminal[i]
    }
    fn direction(&self, i: usize) -> f64 {
        self.direction[i]
    }
}

/// The dense output of a run, vectorised over t: `sol(t)` is (n,) for a
/// scalar t and (n, len(t)) for an array, like SciPy's OdeSolution.
#[pyclass(frozen, module = "rkarm._core")]
pub struct DenseSolution {
    segments: DenseSegments,
    #[pyo3(get)]
    t_min: f64,
    #[pyo3(get)]
    t_max: f64,
}

impl DenseSolution {
    /// The polynomials `segments`, covering [t_min, t_max].
    pub(crate) fn new(segments: DenseSegments, t_min: f64, t_max: f64) -> Self {
        DenseSolution { segments, t_min, t_max }
    }
}

#[pymethods]
impl DenseSolution {
    fn __call__<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let arr = py.import("numpy")?.call_method1("asarray", (t, "float64"))?;
        let t: PyReadonlyArrayDyn<'py, f64> = arr.extract()?;
        let n = self.segments.n;
        let ts: Vec<f64> = t.as_array().iter().copied().collect();
        if let Some(bad) = ts.iter().find(|x| !x.is_finite()) {
            return Err(rkarm_error(py, "InvalidArgumentError", format!("sol(t): t must be finite, got {bad}")));
        }
        let mut flat = vec![0.0; ts.len() * n];
        for (k, &tk) in ts.iter().enumerate() {
            self.segments.eval(tk, &mut flat[k * n..(k + 1) * n]);
        }
        if t.ndim() == 0 {
            Ok(PyArray1::from_vec(py, flat).into_any())
        } else {
            Ok(states(py, n, &flat).into_any())
        }
    }
    #[getter]
    fn n_segments(&self) -> usize {
        self.segments.len()
    }
    #[getter]
    fn degree(&self) -> usize {
        self.segments.degree
    }
    /// The step boundaries (SciPy's OdeSolution.ts).
    #[getter]
    fn ts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut ts = self.segments.t0.clone();
        if let (Some(t), Some(h)) = (self.segments.t0.last(), self.segments.h.last()) {
            ts.push(t + h);
        }
        PyArray1::from_vec(py, ts)
    }
}

pub(crate) fn controller_from(py: Python<'_>, spec: (f64, f64, f64, f64)) -> PyResult<PiController> {
    let c = PiController { safety: spec.0, beta: spec.1, fac_min: spec.2, fac_max: spec.3 };
    c.validate().map_err(|e| to_py(py, e))?;
    Ok(c)
}

/// atol from Python: a float for every component (the common case: no
/// one-element array to make), or an array of one value per component.
/// Tested for a float first, by type: a failed extraction builds an error
/// object, which would cost more than the array saved.
pub(crate) fn tolerance_vec(atol: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = atol.cast::<PyFloat>() {
        return Ok(vec![a.value()]);
    }
    Ok(atol.extract::<PyReadonlyArray1<'_, f64>>()?.as_array().to_vec())
}

/// A built-in event from Python: (coefficients c, offset d, terminal, direction).
type LinearEventSpec = (Vec<f64>, f64, u64, f64);

/// Integrate adaptively. `controller` is (safety, beta, fac_min, fac_max);
/// `estimator` is "auto", "doubling" or "doubling-extrapolate"; `events` a
/// list of callables with `terminal` (int) and `direction` given alongside.
/// The result's `t_events` and `y_events` are lists when `events` or
/// `linear_events` is given (even empty), None otherwise.
#[pyfunction]
#[pyo3(signature = (method, fun, t0, t1, y0, rtol, atol, controller, estimator = "auto", first_step = None,
                    max_step = f64::INFINITY, min_step = 0.0, max_steps = 1_000_000, t_eval = None,
                    dense_output = false, events = None, terminal = None, direction = None, args = None,
                    linear_events = None, second_derivative = "exact", jac = None, jvp = None, dfdt = None,
                    max_output_bytes = DEFAULT_MAX_OUTPUT_BYTES))]
#[allow(clippy::too_many_arguments)]
pub fn solve_adaptive<'py>(
    py: Python<'py>,
    method: &CoreMethod,
    fun: &Bound<'py, PyAny>,
    t0: f64,
    t1: f64,
    y0: &Bound<'py, PyArray1<f64>>,
    rtol: f64,
    atol: &Bound<'py, PyAny>,
    controller: (f64, f64, f64, f64),
    estimator: &str,
    first_step: Option<f64>,
    max_step: f64,
    min_step: f64,
    max_steps: u64,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    dense_output: bool,
    events: Option<Bound<'py, PyList>>,
    terminal: Option<Vec<u64>>,
    direction: Option<Vec<f64>>,
    args: Option<Bound<'py, PyTuple>>,
    linear_events: Option<Vec<LinearEventSpec>>,
    second_derivative: &str,
    jac: Option<Bound<'py, PyAny>>,
    jvp: Option<Bound<'py, PyAny>>,
    dfdt: Option<Bound<'py, PyAny>>,
    max_output_bytes: u64,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let y0 = state_copy(y0);
        let has_events = events.is_some() || linear_events.is_some();
        let native = LinearEvents(
            linear_events
                .unwrap_or_default()
                .into_iter()
                .map(|(c, d, terminal, direction)| LinearEvent { c, d, terminal, direction })
                .collect(),
        );
        if native.0.iter().any(|e| e.c.len() != y0.len()) {
            return Err(rkarm_error(py, "ShapeError", "a linear event's coefficients must match y0".to_string()));
        }
        let estimator: Estimator = estimator.parse().map_err(|e| to_py(py, e))?;
        let opts = AdaptiveOptions {
            rtol,
            atol: tolerance_vec(atol)?,
            first_step,
            max_step,
            min_step,
            max_steps,
            controller: controller_from(py, controller)?,
            estimator,
            t_eval: t_eval.as_ref().map(|t| t.as_array().to_vec()),
            dense_output,
            max_output_bytes,
        };
        let (second, n) = (second_derivative.parse::<SecondDerivative>().map_err(|e| to_py(py, e))?, y0.len());
        let funcs: Vec<Bound<'py, PyAny>> = events.map(|l| l.iter().collect()).unwrap_or_default();
        let k = funcs.len();
        let mut ev = PyEvents {
            py,
            funcs,
            terminal: terminal.unwrap_or_else(|| vec![0; k]),
            direction: direction.unwrap_or_else(|| vec![0.0; k]),
            args: args.clone().unwrap_or_else(|| PyTuple::empty(py)),
            error: None,
        };
        let tab = method.scheme.clone();
        let builtin = fun.cast::<CoreSystem>().ok().map(|b| b.get().inner.clone());
        if let Some(sys) = &builtin {
            check_dim(py, sys, y0.len())?;
        }
        // with no Python event functions the events (if any) are native ones
        let use_native = k == 0;
        let mut native = native;
        let mut njev = 0;
        let (result, fun_error) = match builtin {
            Some(mut sys) if use_native => {
                // the whole run in Rust, the GIL released
                let mut interrupt: Option<PyErr> = None;
                let r = py.detach(|| {
                    with_stepper!(&*tab, n, second, |k| with_concrete_system!(&mut sys, s => {
                        integrate_adaptive(k, s, (t0, t1), &y0, &opts, &mut native, &mut |_| poll_signals(&mut interrupt))
                    }))
                });
                (r, interrupt) // a signal after the last poll is looked for once, below
            }
            Some(mut sys) => {
                let mut keep_going = |_: f64| py.check_signals().is_ok();
                let r = with_stepper!(&*tab, n, second, |k| {
                    integrate_adaptive(k, &mut sys, (t0, t1), &y0, &opts, &mut ev, &mut keep_going)
                });
                (r, None)
            }
            None => {
                let mut sys = PyCallable::new(py, fun, args, y0.len());
                sys.derivatives = Derivatives { jac, jvp, dfdt };
                let mut keep_going = |_: f64| py.check_signals().is_ok();
                let r = with_stepper!(&*tab, n, second, |k| {
                    if use_native {
                        integrate_adaptive(k, &mut sys, (t0, t1), &y0, &opts, &mut native, &mut keep_going)
                    } else {
                        integrate_adaptive(k, &mut sys, (t0, t1), &y0, &opts, &mut ev, &mut keep_going)
                    }
                });
                njev = sys.jacobian_calls;
                (r, sys.error.take())
            }
        };
        let fun_error = fun_error.or(ev.error.take());
        let out = match result {
            Ok(out) => out,
            Err(e) => return Err(fun_error.unwrap_or_else(|| to_py(py, e))),
        };
        let d = adaptive_dict(py, &out, t0, has_events)?;
        d.set_item(intern!(py, "njev"), njev)?;
        let pending = pending_error(py, &out.sol, fun_error).or_else(|| late_signal(py));
        finish(py, out.sol.status, d, pending, &out.sol)
    })
}

/// The result of an adaptive run; `t_events` and `y_events` stay None (as
/// SciPy leaves them) unless events were given.
fn adaptive_dict<'py>(
    py: Python<'py>,
    out: &AdaptiveSolution,
    t0: f64,
    has_events: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = result_dict(py, &out.sol, out.naccept, out.step_doubling)?;
    d.set_item(intern!(py, "nreject"), out.nreject)?;
    if has_events {
        let n = out.sol.n;
        let t_events = PyList::empty(py);
        let y_events = PyList::empty(py);
        for (ts, ys) in out.t_events.iter().zip(&out.y_events) {
            t_events.append(PyArray1::from_slice(py, ts))?;
            let arr = states(py, n, ys);
            y_events.append(arr.call_method0("transpose")?.call_method0("copy")?)?;
        }
        d.set_item(intern!(py, "t_events"), t_events)?;
        d.set_item(intern!(py, "y_events"), y_events)?;
    }
    if let Some(seg) = &out.dense {
        let t_end = out.sol.t_stop;
        let (lo, hi) = if t_end >= t0 { (t0, t_end) } else { (t_end, t0) };
        d.set_item(intern!(py, "sol"), Py::new(py, DenseSolution { segments: seg.clone(), t_min: lo, t_max: hi })?)?;
    }
    Ok(d)
}
