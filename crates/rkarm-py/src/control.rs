//! Closed-loop control for Python: a controller on an arm (any kind of
//! `crate::arms`), run whole
//! in Rust (GIL released), as a built-in system for `solve_ivp`, and the
//! per-joint metrics of a recorded run.

use crate::arms::{with_arm_loop, AnyArm, ArmLoop};
use crate::errors::{guarded, interrupted_error, rkarm_error, to_py, Throttle};
use crate::methods::CoreMethod;
use crate::polling::{run_polled, Polled};
use crate::solve::{controller_from, late_signal, poll_signals, states};
use crate::systems::{Builtin, CoreSystem};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rkarm_core::control::law::GainRule;
use rkarm_core::control::metrics::joint_metrics;
use rkarm_core::control::{
    simulate_limited, BatchOptions, BatchRun, ClosedLoop, Controller, ExternalTorque, Law, Reference, Stepping,
    Trajectory,
};
use rkarm_core::integrate::adaptive::AdaptiveOptions;
use rkarm_core::integrate::driver::Status;
use rkarm_core::models::ArmModel;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// An arm (any core arm model with a Python class: `crate::arms`) under a
/// controller. State [x, theta, theta'] (3n). The gains are named per law
/// (`kp`, `kd`, `ki`; `lambda`, `k`, `phi` for sliding mode).
#[pyclass(frozen, module = "rkarm._core")]
pub struct CoreClosedLoop {
    inner: ArmLoop,
}

/// (rtol, atol, (safety, beta, fac_min, fac_max), first_step, max_step, max_steps)
pub(crate) type AdaptiveSpec = (f64, Vec<f64>, (f64, f64, f64, f64), Option<f64>, f64, u64);

/// The control laws as Python reads them: name -> (formula, ((gain, rule, zero if absent, meaning), ...)),
/// the rule "finite" or "nonnegative".
pub fn law_table(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let table = PyDict::new(py);
    for law in &rkarm_core::control::law::LAWS {
        let gains: Vec<(&str, &str, bool, &str)> = law
            .gains
            .iter()
            .map(|g| {
                let rule = match g.rule {
                    GainRule::Finite => "finite",
                    GainRule::NonNegative => "nonnegative",
                };
                (g.name, rule, g.zero_if_absent, g.doc)
            })
            .collect();
        table.set_item(law.name, (law.doc, gains))?;
    }
    Ok(table)
}

/// The C function at `address`.
///
/// # Safety
/// `address` is that of a live function of the C signature
/// `void f(double t, const double *s, double *out, const double *p)`.
unsafe fn function(address: usize) -> rkarm_core::integrate::compiled::RhsFn {
    // SAFETY: the caller's contract
    unsafe { std::mem::transmute::<usize, rkarm_core::integrate::compiled::RhsFn>(address) }
}

#[pymethods]
impl CoreClosedLoop {
    /// `path` = (from, t0, duration) makes the reference a quintic from `from`
    /// to `target`; otherwise `target` is a constant set point. `law` =
    /// "compiled" takes `compiled` = (address, params): a C function of the
    /// signature `rkarm.control.CompiledLaw` checked and keeps alive.
    /// `external` = (address, params) adds the external torque of such a
    /// function (`rkarm.control.ExternalTorque`) to the plant's.
    #[new]
    #[pyo3(signature = (chain, law, gains, target, path = None, torque_limit = None, period = None,
                        model = None, max_rate = rkarm_core::control::closed_loop::DEFAULT_MAX_RATE,
                        compiled = None, external = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        chain: &Bound<'_, PyAny>,
        law: &str,
        gains: HashMap<String, Vec<f64>>,
        target: Vec<f64>,
        path: Option<(Vec<f64>, f64, f64)>,
        torque_limit: Option<Vec<f64>>,
        period: Option<f64>,
        model: Option<&Bound<'_, PyAny>>,
        max_rate: f64,
        compiled: Option<(usize, Vec<f64>)>,
        external: Option<(usize, Vec<f64>)>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let plant = AnyArm::extract(chain, "arm")?;
            let law = match (law, compiled) {
                ("compiled", Some((address, params))) if address != 0 => {
                    // SAFETY: rkarm.control.CompiledLaw took the address from a function object
                    // whose C signature it checked, and keeps that object alive with the loop
                    let fun = unsafe { function(address) };
                    Law::Compiled(
                        unsafe { rkarm_core::control::CompiledLaw::new(fun, params) }.map_err(|e| to_py(py, e))?,
                    )
                }
                ("compiled", _) => {
                    return Err(rkarm_error(py, "InvalidArgumentError", "a compiled law needs its function".into()))
                }
                (name, _) => Law::from_gains(name, gains, plant.dof()).map_err(|e| to_py(py, e))?,
            };
            let model = model.map(|m| AnyArm::extract(m, "controller.model")).transpose()?;
            let reference = match path {
                None => Reference::SetPoint(target),
                Some((from, t0, duration)) => Reference::Quintic { from, to: target, t0, duration },
            };
            let controller = Controller { law, reference, torque_limit, period, model };
            let mut inner = ArmLoop::new(plant, controller).map_err(|e| to_py(py, e))?.with_max_rate(max_rate);
            match external {
                Some((address, params)) if address != 0 => {
                    // SAFETY: rkarm.control.ExternalTorque took the address from a function object
                    // whose C signature it checked, and keeps that object alive with the loop
                    let fun = unsafe { function(address) };
                    let external = unsafe { ExternalTorque::new(fun, params) }.map_err(|e| to_py(py, e))?;
                    inner = inner.with_external_torque(external);
                }
                Some(_) => {
                    return Err(rkarm_error(py, "InvalidArgumentError", "an external torque needs its function".into()))
                }
                None => {}
            }
            Ok(CoreClosedLoop { inner })
        })
    }

    /// One copy of this loop per row of the gain arrays: `gains` maps gain
    /// names of its law to arrays of shape (N, n) (row r: run r's vector);
    /// the other gains stay this loop's. A batch's gain sets, without a
    /// scenario per run.
    fn with_gains(&self, py: Python<'_>, gains: HashMap<String, PyReadonlyArray2<'_, f64>>) -> PyResult<Vec<Self>> {
        guarded(py, || {
            let n = self.inner.n();
            let runs = gains.values().next().map_or(0, |a| a.shape()[0]);
            for (name, a) in &gains {
                if a.shape() != [runs, n] {
                    return Err(rkarm_error(
                        py,
                        "ShapeError",
                        format!("controller.{name}: expected shape ({runs}, {n}) (runs x joints), got {:?}", a.shape()),
                    ));
                }
            }
            let arrays: Vec<(&String, numpy::ndarray::ArrayView2<'_, f64>)> =
                gains.iter().map(|(name, a)| (name, a.as_array())).collect();
            (0..runs)
                .map(|r| {
                    let mut law = self.inner.law().clone();
                    for (name, a) in &arrays {
                        law.set_gain(name, a.row(r).to_vec()).map_err(|e| to_py(py, e))?;
                    }
                    Ok(CoreClosedLoop { inner: self.inner.with_law(law).map_err(|e| to_py(py, e))? })
                })
                .collect()
        })
    }

    #[getter]
    fn dim(&self) -> usize {
        3 * self.inner.n()
    }

    /// The closed loop as a built-in system (continuous control) for solve_ivp.
    fn system(&self) -> CoreSystem {
        CoreSystem { inner: Builtin::ClosedLoop(Box::new(self.inner.clone())) }
    }

    /// A whole run: fixed steps `h`, or `adaptive`. Returns a
    /// [`CoreTrajectory`]; raises `rkarm.errors.Interrupted` with the partial
    /// one on Ctrl-C.
    /// `progress(t)`, if given, is called with the time reached about every
    /// 0.1 s while the run goes on (the records' pass after the integration
    /// reports its times again); an exception it raises stops the run.
    #[pyo3(signature = (method, t0, t1, u0, h = None, adaptive = None, t_eval = None,
                        max_output_bytes = rkarm_core::integrate::driver::DEFAULT_MAX_OUTPUT_BYTES,
                        progress = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        method: &CoreMethod,
        t0: f64,
        t1: f64,
        u0: PyReadonlyArray1<'py, f64>,
        h: Option<f64>,
        adaptive: Option<AdaptiveSpec>,
        t_eval: Option<PyReadonlyArray1<'py, f64>>,
        max_output_bytes: u64,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, CoreTrajectory>> {
        guarded(py, || {
            let stepping = stepping_from(py, h, adaptive)?;
            let u0 = u0.as_array().to_vec();
            let t_eval = t_eval.map(|t| t.as_array().to_vec());
            let mut sys = self.inner.clone();
            let scheme = method.scheme.clone();
            let mut interrupt: Option<PyErr> = None;
            let mut report = progress.map(|cb| Reporter::new(cb.unbind()));
            let traj = py
                .detach(|| {
                    let t_eval = t_eval.as_deref();
                    let mut keep_going =
                        |t| poll_signals(&mut interrupt) && report.as_mut().is_none_or(|r| r.report(t));
                    with_arm_loop!(&mut sys, sys => simulate_limited(
                        &scheme,
                        sys,
                        (t0, t1),
                        &u0,
                        &stepping,
                        t_eval,
                        max_output_bytes,
                        &mut keep_going,
                    ))
                })
                .map_err(|e| to_py(py, e))?;
            // Ctrl-C while the callback ran reaches us as its exception: an interrupt like any other
            // (the partial run is kept); any other exception of the callback is raised as it is
            let interrupt = match report.and_then(|r| r.error) {
                Some(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Some(e),
                Some(e) => return Err(e),
                None => interrupt,
            };
            let interrupt = interrupt.or_else(|| late_signal(py));
            let d = Bound::new(py, CoreTrajectory::new(py, &traj))?;
            if traj.status == Some(Status::Interrupted) || interrupt.is_some() {
                let message =
                    format!("interrupted at t = {}; the trajectory so far is in the exception's .partial", traj.t_stop);
                return Err(interrupted_error(py, message, d.into_any())?);
            }
            Ok(d)
        })
    }
}

/// A run's progress callback, called with the time reached at most every
/// [`Reporter::EVERY`]; the first exception it raises stops the run.
struct Reporter {
    callback: Py<PyAny>,
    pace: Throttle,
    error: Option<PyErr>,
}

impl Reporter {
    const EVERY: std::time::Duration = std::time::Duration::from_millis(100);

    fn new(callback: Py<PyAny>) -> Reporter {
        Reporter { callback, pace: Throttle::new(Self::EVERY, false), error: None }
    }

    /// false: the callback raised (the run stops, the error is kept).
    fn report(&mut self, t: f64) -> bool {
        if !self.pace.due() {
            return true;
        }
        Python::attach(|py| match self.callback.bind(py).call1((t,)) {
            Ok(_) => true,
            Err(e) => {
                self.error = Some(e);
                false
            }
        })
    }
}

/// A closed-loop run as the core computed it, records time-major in the
/// core and (component, time) here, SciPy's layout: `u` (3n, m), `tau`,
/// `tau_hat`, `ddtheta`, `reference` (n, m), `t` (m,), the state where the
/// run ended `u_end` (3n,), the counts, `status` (0 finished, -1 failed,
/// -2 interrupted), `message` and `t_stop`. Python face:
/// `rkarm.Trajectory`.
#[pyclass(frozen, get_all, module = "rkarm._core")]
pub struct CoreTrajectory {
    t: Py<PyArray1<f64>>,
    u: Py<PyArray2<f64>>,
    tau: Py<PyArray2<f64>>,
    tau_hat: Py<PyArray2<f64>>,
    ddtheta: Py<PyArray2<f64>>,
    reference: Py<PyArray2<f64>>,
    u_end: Py<PyArray1<f64>>,
    nfev: u64,
    nsteps: u64,
    naccept: u64,
    nreject: u64,
    samples: u64,
    status: i32,
    message: String,
    t_stop: f64,
}

impl CoreTrajectory {
    fn new(py: Python<'_>, traj: &Trajectory) -> CoreTrajectory {
        let n = traj.n;
        CoreTrajectory {
            t: PyArray1::from_slice(py, &traj.t).unbind(),
            u: states(py, 3 * n, &traj.u).unbind(),
            tau: states(py, n, &traj.tau).unbind(),
            tau_hat: states(py, n, &traj.tau_hat).unbind(),
            ddtheta: states(py, n, &traj.ddtheta).unbind(),
            reference: states(py, n, &traj.reference).unbind(),
            u_end: PyArray1::from_slice(py, &traj.u_end).unbind(),
            nfev: traj.nfev,
            nsteps: traj.nsteps,
            naccept: traj.naccept,
            nreject: traj.nreject,
            samples: traj.samples,
            status: traj.status.map_or(0, |s| s as i32),
            message: traj.message.clone(),
            t_stop: traj.t_stop,
        }
    }
}

/// Per-joint metrics of a record: `t` (m,), `theta` and `tau` (m, n), `target` (n,).
/// A list of n dicts (rise_time, settling_time, overshoot_percent,
/// steady_state_error, peak_torque, iae).
#[pyfunction]
pub fn control_metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    theta: PyReadonlyArray2<'py, f64>,
    tau: PyReadonlyArray2<'py, f64>,
    target: Vec<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let (m, n) = (t.len(), target.len());
    for (name, a) in [("theta", &theta), ("tau", &tau)] {
        if a.shape() != [m, n] {
            return Err(rkarm_error(
                py,
                "ShapeError",
                format!("{name}: expected shape ({m}, {n}) (times x joints), got {:?}", a.shape()),
            ));
        }
    }
    let (t, th, ta) = (t.as_array().to_vec(), theta.as_array(), tau.as_array());
    let th: Vec<f64> = th.iter().copied().collect();
    let ta: Vec<f64> = ta.iter().copied().collect();
    let out = PyList::empty(py);
    for (i, &target_i) in target.iter().enumerate() {
        let jm = joint_metrics(&t, &th, &ta, n, i, target_i);
        let d = PyDict::new(py);
        d.set_item("rise_time", jm.rise_time)?;
        d.set_item("settling_time", jm.settling_time)?;
        d.set_item("overshoot_percent", jm.overshoot_percent)?;
        d.set_item("steady_state_error", jm.steady_state_error)?;
        d.set_item("peak_torque", jm.peak_torque)?;
        d.set_item("iae", jm.iae)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Runs many closed loops in parallel with the GIL released: `loops` (N),
/// `u0` (N, 3n), fixed `h` or `adaptive`, records at `t_eval` on request,
/// `threads` (0: all cores). The calling thread polls Ctrl-C and calls
/// `progress(done)` about every 0.1 s. Returns a [`CoreBatch`].
#[pyfunction]
#[pyo3(signature = (method, loops, t0, t1, u0, h = None, adaptive = None, t_eval = None, threads = 0,
                    progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    method: &CoreMethod,
    loops: Vec<PyRef<'py, CoreClosedLoop>>,
    t0: f64,
    t1: f64,
    u0: PyReadonlyArray2<'py, f64>,
    h: Option<f64>,
    adaptive: Option<AdaptiveSpec>,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, CoreBatch>> {
    guarded(py, || {
        let stepping = stepping_from(py, h, adaptive)?;
        let ts = t_eval.map(|t| t.as_array().to_vec());
        let spec = BatchSpec { method, span: (t0, t1), u0, stepping, t_eval: ts, threads, progress };
        // a batch runs one kind of arm (the core's batch is generic over it)
        match loops.first().map(|l| &l.inner) {
            Some(ArmLoop::Tree(_)) => {
                let systems = same_kind(py, &loops, |l| match l {
                    ArmLoop::Tree(l) => Some(l),
                    _ => None,
                })?;
                run_batch(py, systems, spec)
            }
            _ => {
                let systems = same_kind(py, &loops, |l| match l {
                    ArmLoop::Planar(l) => Some(l),
                    _ => None,
                })?;
                run_batch(py, systems, spec)
            }
        }
    })
}

/// What a batch runs besides its closed loops.
struct BatchSpec<'a, 'py> {
    method: &'a CoreMethod,
    span: (f64, f64),
    u0: PyReadonlyArray2<'py, f64>,
    stepping: Stepping,
    t_eval: Option<Vec<f64>>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
}

/// The closed loops of a batch, all of the first one's kind.
fn same_kind<M: ArmModel>(
    py: Python<'_>,
    loops: &[PyRef<'_, CoreClosedLoop>],
    pick: impl Fn(&ArmLoop) -> Option<&ClosedLoop<M>>,
) -> PyResult<Vec<ClosedLoop<M>>> {
    loops
        .iter()
        .map(|l| {
            pick(&l.inner).cloned().ok_or_else(|| {
                rkarm_error(py, "InvalidArgumentError", "every run of a batch needs the same kind of arm".into())
            })
        })
        .collect()
}

fn run_batch<'py, M: ArmModel>(
    py: Python<'py>,
    systems: Vec<ClosedLoop<M>>,
    spec: BatchSpec<'_, 'py>,
) -> PyResult<Bound<'py, CoreBatch>> {
    let BatchSpec { method, span: (t0, t1), u0, stepping, t_eval: ts, threads, progress } = spec;
    let n = systems.first().map_or(0, |s| s.n());
    if systems.iter().any(|s| s.n() != n) {
        return Err(rkarm_error(py, "ShapeError", "every run of a batch needs the same number of links".into()));
    }
    let shape = u0.shape().to_vec();
    if shape != [systems.len(), 3 * n] {
        return Err(rkarm_error(
            py,
            "ShapeError",
            format!("y0: expected shape ({}, {}) (runs x [x, theta, theta']), got {shape:?}", systems.len(), 3 * n),
        ));
    }
    let u0s: Vec<Vec<f64>> = u0.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
    let scheme = method.scheme.clone();
    let (abort, done) = (AtomicBool::new(false), AtomicUsize::new(0));
    let opts = BatchOptions { span: (t0, t1), stepping: &stepping, t_eval: ts.as_deref(), threads };
    let progress: Option<Py<PyAny>> = progress.map(Bound::unbind);
    let (result, Polled { interrupt, callback_error }) = run_polled(py, progress, &abort, &done, || {
        rkarm_core::control::simulate_batch(&scheme, &systems, &u0s, &opts, &abort, &done)
    });
    let runs = result.map_err(|e| to_py(py, e))?;
    if let Some(e) = callback_error {
        return Err(e);
    }
    let d = Bound::new(py, CoreBatch::new(py, &runs, n, ts.as_deref())?)?;
    if interrupt.is_some() {
        let finished = runs.iter().filter(|r| r.status != Status::Interrupted).count();
        let message = format!("interrupted: {finished} of {} runs finished; the results are in .partial", runs.len());
        return Err(interrupted_error(py, message, d.into_any())?);
    }
    Ok(d)
}

pub(crate) fn stepping_from(py: Python<'_>, h: Option<f64>, adaptive: Option<AdaptiveSpec>) -> PyResult<Stepping> {
    match (h, adaptive) {
        (Some(h), None) => Ok(Stepping::Fixed { h }),
        (None, Some((rtol, atol, ctrl, first_step, max_step, max_steps))) => {
            Ok(Stepping::Adaptive(Box::new(AdaptiveOptions {
                rtol,
                atol,
                first_step,
                max_step,
                max_steps,
                controller: controller_from(py, ctrl)?,
                ..AdaptiveOptions::default()
            })))
        }
        _ => Err(rkarm_error(
            py,
            "InvalidArgumentError",
            "give either h (fixed steps) or the adaptive options, not both".to_string(),
        )),
    }
}

/// The runs of a batch as the core computed them, one row per run: the
/// per-joint `metrics` (name -> (N, n); NaN for a run without them),
/// `u_end` (N, 3n), `status` (N,), `message` (N), `t_stop` (N,), `nsteps`
/// and `nfev` (N,); with records, `t` (m,), `u` (N, m, 3n) and `tau`
/// (N, m, n), NaN after a run stopped. Python face: `rkarm.BatchResult`.
#[pyclass(frozen, get_all, module = "rkarm._core")]
pub struct CoreBatch {
    metrics: Py<PyDict>,
    u_end: Py<PyAny>,
    status: Py<PyArray1<i32>>,
    message: Vec<String>,
    t_stop: Py<PyArray1<f64>>,
    nsteps: Py<PyArray1<u64>>,
    nfev: Py<PyArray1<u64>>,
    t: Option<Py<PyArray1<f64>>>,
    u: Option<Py<PyAny>>,
    tau: Option<Py<PyAny>>,
}

impl CoreBatch {
    fn new(py: Python<'_>, runs: &[BatchRun], n: usize, ts: Option<&[f64]>) -> PyResult<CoreBatch> {
        let count = runs.len();
        let nan_metrics = vec![rkarm_core::control::metrics::JointMetrics::NAN; n];
        let metric = |f: &dyn Fn(&rkarm_core::control::metrics::JointMetrics) -> f64| -> Vec<f64> {
            runs.iter()
                .flat_map(|r| {
                    if r.metrics.len() == n { &r.metrics } else { &nan_metrics }.iter().map(f).collect::<Vec<_>>()
                })
                .collect()
        };
        let matrix = |v: Vec<f64>, cols: usize| -> PyResult<Py<PyAny>> {
            Ok(PyArray1::from_vec(py, v).reshape([count, cols])?.into_any().unbind())
        };
        let m = PyDict::new(py);
        m.set_item("rise_time", matrix(metric(&|j| j.rise_time), n)?)?;
        m.set_item("settling_time", matrix(metric(&|j| j.settling_time), n)?)?;
        m.set_item("overshoot_percent", matrix(metric(&|j| j.overshoot_percent), n)?)?;
        m.set_item("steady_state_error", matrix(metric(&|j| j.steady_state_error), n)?)?;
        m.set_item("peak_torque", matrix(metric(&|j| j.peak_torque), n)?)?;
        m.set_item("iae", matrix(metric(&|j| j.iae), n)?)?;
        let mut batch = CoreBatch {
            metrics: m.unbind(),
            u_end: matrix(runs.iter().flat_map(|r| r.u_end.iter().copied()).collect(), 3 * n)?,
            status: PyArray1::from_vec(py, runs.iter().map(|r| r.status as i32).collect()).unbind(),
            message: runs.iter().map(|r| r.message.clone()).collect(),
            t_stop: PyArray1::from_vec(py, runs.iter().map(|r| r.t_stop).collect()).unbind(),
            nsteps: PyArray1::from_vec(py, runs.iter().map(|r| r.nsteps).collect()).unbind(),
            nfev: PyArray1::from_vec(py, runs.iter().map(|r| r.nfev).collect()).unbind(),
            t: None,
            u: None,
            tau: None,
        };
        if let Some(ts) = ts {
            let m_t = ts.len();
            // runs that stopped early have fewer records: pad with NaN
            let mut u = vec![f64::NAN; count * m_t * 3 * n];
            let mut tau = vec![f64::NAN; count * m_t * n];
            for (k, r) in runs.iter().enumerate() {
                if let Some((_, ru, rtau)) = &r.records {
                    u[k * m_t * 3 * n..k * m_t * 3 * n + ru.len()].copy_from_slice(ru);
                    tau[k * m_t * n..k * m_t * n + rtau.len()].copy_from_slice(rtau);
                }
            }
            batch.t = Some(PyArray1::from_slice(py, ts).unbind());
            batch.u = Some(PyArray1::from_vec(py, u).reshape([count, m_t, 3 * n])?.into_any().unbind());
            batch.tau = Some(PyArray1::from_vec(py, tau).reshape([count, m_t, n])?.into_any().unbind());
        }
        Ok(batch)
    }
}
