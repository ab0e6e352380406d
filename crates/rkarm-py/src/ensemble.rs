//! `rkarm.solve_ivp_batch`: many runs of one method over built-in or
//! compiled systems, in parallel with the GIL released.

use crate::control::{stepping_from, AdaptiveSpec};
use crate::errors::{guarded, interrupted_error, rkarm_error, to_py};
use crate::methods::CoreMethod;
use crate::polling::{run_polled, Polled};
use crate::systems::{Builtin, CoreSystem};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rkarm_core::integrate::driver::Status;
use rkarm_core::integrate::ensemble::{solve_ensemble, EnsembleOptions, EnsembleRun};
use rkarm_core::integrate::steppers::SecondDerivative;
use rkarm_core::integrate::system::OdeSystem;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// Runs `systems` (N, or one for all) from the rows of `y0` (N, n, or one
/// row for all) with fixed `h` or the `adaptive` options, records at
/// `t_eval` on request, on `threads` workers (0: all cores); the calling
/// thread polls Ctrl-C and calls `progress(done)` about every 50 ms. Returns
/// a dict of per-run arrays (`rkarm.EnsembleResult`'s fields); on Ctrl-C
/// raises `rkarm.errors.Interrupted` with that dict as `.partial`.
#[pyfunction]
#[pyo3(signature = (method, systems, t0, t1, y0, h = None, adaptive = None, t_eval = None, threads = 0,
                    progress = None, second_derivative = "exact"))]
#[allow(clippy::too_many_arguments)]
pub fn solve_ivp_batch<'py>(
    py: Python<'py>,
    method: &CoreMethod,
    systems: Vec<PyRef<'py, CoreSystem>>,
    t0: f64,
    t1: f64,
    y0: PyReadonlyArray2<'py, f64>,
    h: Option<f64>,
    adaptive: Option<AdaptiveSpec>,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
    second_derivative: &str,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(py, || {
        let n = y0.shape()[1];
        if let Some(s) = systems.iter().find(|s| s.inner.dim() != n) {
            return Err(rkarm_error(
                py,
                "ShapeError",
                format!("y0 has {n} components per run but a system has dimension {}", s.inner.dim()),
            ));
        }
        let stepping = stepping_from(py, h, adaptive)?;
        let second = second_derivative.parse::<SecondDerivative>().map_err(|e| to_py(py, e))?;
        let ts = t_eval.map(|t| t.as_array().to_vec());
        let opts = EnsembleOptions {
            span: (t0, t1),
            stepping: &stepping,
            t_eval: ts.as_deref(),
            second_derivative: second,
            threads,
        };
        let y0s: Vec<Vec<f64>> = y0.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
        let inner: Vec<Builtin> = systems.iter().map(|s| s.inner.clone()).collect();
        let progress = progress.map(Bound::unbind);
        // one kind of system throughout: its own right-hand side inlines into the stages (the
        // enum's, a match over every kind, is called instead)
        let (result, polled) = match Kind::of(&inner) {
            Some(Kind::Compiled(c)) => polled_ensemble(py, method, &c, &y0s, &opts, progress),
            Some(Kind::ThreeBody(c)) => polled_ensemble(py, method, &c, &y0s, &opts, progress),
            Some(Kind::Kepler(c)) => polled_ensemble(py, method, &c, &y0s, &opts, progress),
            Some(Kind::Linear(c)) => polled_ensemble(py, method, &c, &y0s, &opts, progress),
            None => polled_ensemble(py, method, &inner, &y0s, &opts, progress),
        };
        let runs = result.map_err(|e| to_py(py, e))?;
        if let Some(e) = polled.callback_error {
            return Err(e);
        }
        let d = ensemble_dict(py, &runs, n, ts.as_deref())?;
        if polled.interrupt.is_some() {
            let finished = runs.iter().filter(|r| r.status != Status::Interrupted).count();
            let message =
                format!("interrupted: {finished} of {} runs finished; the results are in .partial", runs.len());
            return Err(interrupted_error(py, message, d.into_any())?);
        }
        Ok(d)
    })
}

/// The systems of an ensemble when they are all of one kind that inlines.
enum Kind {
    Compiled(Vec<rkarm_core::integrate::compiled::CompiledSystem>),
    ThreeBody(Vec<rkarm_core::integrate::system::ThreeBody>),
    Kepler(Vec<rkarm_core::integrate::system::Kepler>),
    Linear(Vec<rkarm_core::integrate::system::LinearSystem>),
}

impl Kind {
    fn of(systems: &[Builtin]) -> Option<Kind> {
        fn all<T: Clone>(systems: &[Builtin], pick: impl Fn(&Builtin) -> Option<&T>) -> Option<Vec<T>> {
            systems.iter().map(|s| pick(s).cloned()).collect()
        }
        match systems.first()? {
            Builtin::Compiled(_) => {
                all(systems, |s| if let Builtin::Compiled(c) = s { Some(c) } else { None }).map(Kind::Compiled)
            }
            Builtin::ThreeBody(_) => {
                all(systems, |s| if let Builtin::ThreeBody(c) = s { Some(c) } else { None }).map(Kind::ThreeBody)
            }
            Builtin::Kepler(_) => {
                all(systems, |s| if let Builtin::Kepler(c) = s { Some(c) } else { None }).map(Kind::Kepler)
            }
            Builtin::Linear(_) => {
                all(systems, |s| if let Builtin::Linear(c) = s { Some(c) } else { None }).map(Kind::Linear)
            }
            _ => None,
        }
    }
}

fn polled_ensemble<S: OdeSystem + Clone + Send + Sync>(
    py: Python<'_>,
    method: &CoreMethod,
    systems: &[S],
    y0: &[Vec<f64>],
    opts: &EnsembleOptions<'_>,
    progress: Option<Py<PyAny>>,
) -> (rkarm_core::Result<Vec<EnsembleRun>>, Polled) {
    let (abort, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    let scheme = method.scheme.clone();
    run_polled(py, progress, &abort, &done, || solve_ensemble(&scheme, systems, y0, opts, &abort, &done))
}

/// The runs as arrays: `status` (N,), `message` (N), `y_end` (N, n),
/// `t_end`, `nfev`, `nsteps`, `naccept`, `nreject` (N,); with records `t`
/// (m,) and `y` (N, n, m), NaN where a run did not reach a time.
fn ensemble_dict<'py>(
    py: Python<'py>,
    runs: &[EnsembleRun],
    n: usize,
    ts: Option<&[f64]>,
) -> PyResult<Bound<'py, PyDict>> {
    let count = runs.len();
    let d = PyDict::new(py);
    let column = |f: &dyn Fn(&EnsembleRun) -> u64| PyArray1::from_vec(py, runs.iter().map(f).collect());
    d.set_item("status", PyArray1::from_vec(py, runs.iter().map(|r| r.status as i32).collect()))?;
    d.set_item("message", runs.iter().map(|r| r.message.clone()).collect::<Vec<_>>())?;
    let y_end: Vec<f64> = runs.iter().flat_map(|r| r.y_end.iter().copied()).collect();
    d.set_item("y_end", PyArray1::from_vec(py, y_end).reshape([count, n])?)?;
    d.set_item("t_end", PyArray1::from_vec(py, runs.iter().map(|r| r.t_end).collect()))?;
    d.set_item("nfev", column(&|r| r.nfev))?;
    d.set_item("nsteps", column(&|r| r.nsteps))?;
    d.set_item("naccept", column(&|r| r.naccept))?;
    d.set_item("nreject", column(&|r| r.nreject))?;
    if let Some(ts) = ts {
        let m = ts.len();
        // SciPy's layout per run: y[i, :, k] is component i at t[k]
        let mut y = vec![f64::NAN; count * n * m];
        for (r, run) in runs.iter().enumerate() {
            if let Some((_, ys)) = &run.records {
                for (k, state) in ys.chunks_exact(n).enumerate().take(m) {
                    for (i, v) in state.iter().enumerate() {
                        y[r * n * m + i * m + k] = *v;
                    }
                }
            }
        }
        d.set_item("t", PyArray1::from_slice(py, ts))?;
        d.set_item("y", PyArray1::from_vec(py, y).reshape([count, n, m])?)?;
    }
    Ok(d)
}
