//! The incremental solver (`rkarm.Solver`): an adaptive run that Python
//! advances one accepted step per `step()` call, as SciPy's `OdeSolver`. It
//! is the core's [`AdaptiveRun`], the loop `solve_ivp` runs to the end, so
//! both take the same steps.

use crate::errors::{guarded, rkarm_error, to_py};
use crate::methods::CoreMethod;
use crate::solve::{controller_from, tolerance_vec, DenseSolution};
use crate::systems::{with_concrete_system, Builtin, CoreSystem, Derivatives, PyCallable};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use rkarm_core::integrate::adaptive::{start_adaptive, AdaptiveOptions, AdaptiveRun, NoEvents, StartedRun};
use rkarm_core::integrate::dense::DenseSegments;
use rkarm_core::integrate::driver::Status;
use rkarm_core::integrate::steppers::{
    LimitingStepper, MeanStepper, Scheme, SecondDerivative, Stepper, TableauStepper,
};
use rkarm_core::integrate::system::OdeSystem;

/// A started run of any stepper, behind one object-safe face.
trait Stepping: Send + Sync {
    fn step(&mut self, sys: &mut dyn OdeSystem) -> bool;
    fn segment(&mut self, sys: &mut dyn OdeSystem) -> rkarm_core::Result<Option<DenseSegments>>;
    fn run(&self) -> View<'_>;
}

/// What Python reads of a run between steps.
struct View<'a> {
    t: f64,
    y: &'a [f64],
    last_step: (f64, f64),
    next_step: f64,
    status: Option<Status>,
    message: &'a str,
    nfev: u64,
    counts: (u64, u64, u64),
}

impl<K: Stepper + Send + Sync> Stepping for AdaptiveRun<K, AdaptiveOptions> {
    fn step(&mut self, sys: &mut dyn OdeSystem) -> bool {
        AdaptiveRun::step(self, sys, &mut NoEvents)
    }
    fn segment(&mut self, sys: &mut dyn OdeSystem) -> rkarm_core::Result<Option<DenseSegments>> {
        Ok(AdaptiveRun::segment(self, sys)?.cloned())
    }
    fn run(&self) -> View<'_> {
        let out = self.solution();
        View {
            t: self.t(),
            y: self.y(),
            last_step: self.last_step(),
            next_step: self.next_step_size(),
            status: (!self.running()).then_some(out.sol.status),
            message: &out.sol.message,
            nfev: self.nfev(),
            counts: (out.sol.nsteps, out.naccept, out.nreject),
        }
    }
}

fn boxed<K: Stepper + Clone + Send + Sync + 'static>(started: StartedRun<K, AdaptiveOptions>) -> Box<dyn Stepping> {
    match started {
        StartedRun::Own(run) => Box::new(run),
        StartedRun::Doubled(run) => Box::new(run),
    }
}

/// The right-hand side: a built-in system, or a Python callable with its
/// extra arguments and derivatives.
enum Target {
    Builtin(Builtin),
    Python {
        fun: Py<PyAny>,
        args: Py<PyTuple>,
        jac: Option<Py<PyAny>>,
        jvp: Option<Py<PyAny>>,
        dfdt: Option<Py<PyAny>>,
    },
}

impl Target {
    /// Run `f` on the system; a Python error raised in it is returned beside.
    fn with<R>(&mut self, py: Python<'_>, n: usize, f: impl FnOnce(&mut dyn OdeSystem) -> R) -> (R, Option<PyErr>) {
        match self {
            Target::Builtin(sys) => (with_concrete_system!(sys, s => f(s)), None),
            Target::Python { fun, args, jac, jvp, dfdt } => {
                let mut sys = PyCallable::new(py, fun.bind(py), Some(args.bind(py).clone()), n);
                let bound = |o: &Option<Py<PyAny>>| o.as_ref().map(|x| x.bind(py).clone());
                sys.derivatives = Derivatives { jac: bound(jac), jvp: bound(jvp), dfdt: bound(dfdt) };
                let r = f(&mut sys);
                (r, sys.error.take())
            }
        }
    }
}

#[pyclass(module = "rkarm._core")]
pub struct CoreSolver {
    run: Box<dyn Stepping>,
    target: Target,
    n: usize,
    t_bound: f64,
}

#[pymethods]
impl CoreSolver {
    /// Start a run: the checks, f(t0, y0), the events' start and the first
    /// step size, as `solve_adaptive` makes them. `controller` is (safety,
    /// beta, fac_min, fac_max).
    #[new]
    #[pyo3(signature = (method, fun, t0, t_bound, y0, rtol, atol, controller, estimator = "auto", first_step = None,
                        max_step = f64::INFINITY, min_step = 0.0, max_steps = 1_000_000, args = None,
                        second_derivative = "exact", jac = None, jvp = None, dfdt = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        method: &CoreMethod,
        fun: &Bound<'_, PyAny>,
        t0: f64,
        t_bound: f64,
        y0: Vec<f64>,
        rtol: f64,
        atol: &Bound<'_, PyAny>,
        controller: (f64, f64, f64, f64),
        estimator: &str,
        first_step: Option<f64>,
        max_step: f64,
        min_step: f64,
        max_steps: u64,
        args: Option<Bound<'_, PyTuple>>,
        second_derivative: &str,
        jac: Option<Py<PyAny>>,
        jvp: Option<Py<PyAny>>,
        dfdt: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        guarded(py, || {
            let opts = AdaptiveOptions {
                rtol,
                atol: tolerance_vec(atol)?,
                first_step,
                max_step,
                min_step,
                max_steps,
                controller: controller_from(py, controller)?,
                estimator: estimator.parse().map_err(|e| to_py(py, e))?,
                ..Default::default()
            };
            let second: SecondDerivative = second_derivative.parse().map_err(|e| to_py(py, e))?;
            let n = y0.len();
            let mut target = match fun.cast::<CoreSystem>() {
                Ok(b) => Target::Builtin(b.get().inner.clone()),
                Err(_) => Target::Python {
                    fun: fun.clone().unbind(),
                    args: args.unwrap_or_else(|| PyTuple::empty(py)).unbind(),
                    jac,
                    jvp,
                    dfdt,
                },
            };
            let (started, fun_error) = target.with(py, n, |sys| {
                let (span, y0) = ((t0, t_bound), &y0[..]);
                // the stepper owns a copy of the scheme: the run outlives this call
                Ok::<_, rkarm_core::CoreError>(match &*method.scheme {
                    Scheme::Tableau(t) => {
                        let k = TableauStepper::new(Box::new(t.clone()), n);
                        boxed(start_adaptive(k, sys, span, y0, opts, &mut NoEvents, false)?)
                    }
                    Scheme::Mean(m) => {
                        let k = MeanStepper::new(Box::new(m.clone()), n);
                        boxed(start_adaptive(k, sys, span, y0, opts, &mut NoEvents, false)?)
                    }
                    Scheme::Limiting(l) => {
                        let k = LimitingStepper::new(Box::new(l.clone()), n, second);
                        boxed(start_adaptive(k, sys, span, y0, opts, &mut NoEvents, false)?)
                    }
                })
            });
            let run = match (started, fun_error) {
                (_, Some(e)) => return Err(e),
                (Err(e), None) => return Err(to_py(py, e)),
                (Ok(run), None) => run,
            };
            Ok(CoreSolver { run, target, n, t_bound })
        })
    }

    /// One accepted step. Returns whether the run goes on; an exception that
    /// fun raised during the step is raised here.
    fn step(&mut self, py: Python<'_>) -> PyResult<bool> {
        guarded(py, || {
            let run = &mut self.run;
            let (going, fun_error) = self.target.with(py, self.n, |sys| run.step(sys));
            match fun_error {
                Some(e) => Err(e),
                None => Ok(going),
            }
        })
    }

    /// The last accepted step's polynomial, as a dense solution over that step.
    fn dense_output(&mut self, py: Python<'_>) -> PyResult<DenseSolution> {
        guarded(py, || {
            let run = &mut self.run;
            let (segment, fun_error) = self.target.with(py, self.n, |sys| run.segment(sys));
            if let Some(e) = fun_error {
                return Err(e);
            }
            let Some(segments) = segment.map_err(|e| to_py(py, e))? else {
                return Err(rkarm_error(
                    py,
                    "InvalidArgumentError",
                    "dense_output(): no step has been taken yet; call step() first".to_string(),
                ));
            };
            let (t_old, h) = self.run.run().last_step;
            let (a, b) = (t_old, t_old + h);
            Ok(DenseSolution::new(segments, a.min(b), a.max(b)))
        })
    }

    #[getter]
    fn t(&self) -> f64 {
        self.run.run().t
    }
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.run.run().y)
    }
    #[getter]
    fn t_bound(&self) -> f64 {
        self.t_bound
    }
    /// The start of the last accepted step (None before the first).
    #[getter]
    fn t_old(&self) -> Option<f64> {
        let v = self.run.run();
        (v.counts.1 > 0).then_some(v.last_step.0)
    }
    /// |h| of the last accepted step (None before the first).
    #[getter]
    fn step_size(&self) -> Option<f64> {
        let v = self.run.run();
        (v.counts.1 > 0).then_some(v.last_step.1.abs())
    }
    /// The signed size of the next trial step.
    #[getter]
    fn next_step_size(&self) -> f64 {
        self.run.run().next_step
    }
    /// "running", "finished" or "failed".
    #[getter]
    fn status(&self) -> &'static str {
        match self.run.run().status {
            None => "running",
            Some(Status::Finished) => "finished",
            Some(_) => "failed",
        }
    }
    /// Why the run ended (empty while it runs).
    #[getter]
    fn message(&self) -> String {
        self.run.run().message.to_string()
    }
    #[getter]
    fn nfev(&self) -> u64 {
        self.run.run().nfev
    }
    /// (trial steps, accepted, rejected).
    #[getter]
    fn counts(&self) -> (u64, u64, u64) {
        self.run.run().counts
    }
    #[getter]
    fn n(&self) -> usize {
        self.n
    }
}
