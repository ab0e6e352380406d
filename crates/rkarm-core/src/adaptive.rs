//! Adaptive step-size control for every method: embedded pairs, Hairer's
//! combined estimator for DOP853, and step doubling (Richardson) for methods
//! without an embedded pair; a PI controller (Gustafsson; Hairer's dopri5.f
//! constants by default), Hairer's starting step, dense output, events.
//!
//! The loop follows Hairer's DOPRI5 code (Hairer, Norsett, Wanner, Solving
//! ODEs I, sec. II.4 and the code dopri5.f): with its default constants it
//! reproduces that code's step counts.

use crate::dense::DenseSegments;
use crate::driver::{Solution, Status};
use crate::error::{CoreError, Result};
use crate::kernel::{Counters, Kernel, Scheme};
use crate::special::limiting::SecondDerivative;
use crate::system::OdeSystem;
use crate::tableau::Tableau;

/// The PI step-size controller: on acceptance the step ratio is
/// safety * err^(-alpha) * err_prev^beta, with alpha = 1/(q+1) - 0.75 beta
/// (Hairer's choice; beta = 0 gives the classical I controller), bounded to
/// [fac_min, fac_max]; on rejection safety * err^(-alpha), at least fac_min.
/// After a rejection the next step may not grow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    pub safety: f64,
    pub beta: f64,
    pub fac_min: f64,
    pub fac_max: f64,
}

impl Controller {
    /// dopri5.f's defaults: safe = 0.9, beta = 0.04, fac1 = 0.2, fac2 = 10.
    pub const HAIRER_DOPRI5: Controller = Controller { safety: 0.9, beta: 0.04, fac_min: 0.2, fac_max: 10.0 };
    /// dop853.f's defaults: safe = 0.9, beta = 0, fac1 = 0.333, fac2 = 6.
    pub const HAIRER_DOP853: Controller = Controller { safety: 0.9, beta: 0.0, fac_min: 0.333, fac_max: 6.0 };
    /// The I controller of SciPy's RK45/RK23/DOP853: safety 0.9, factors 0.2 ... 10.
    pub const I_SCIPY: Controller = Controller { safety: 0.9, beta: 0.0, fac_min: 0.2, fac_max: 10.0 };

    pub fn validate(&self) -> Result<()> {
        let ok = self.safety > 0.0
            && self.safety <= 1.0
            && self.beta >= 0.0
            && self.beta < 0.3
            && self.fac_min > 0.0
            && self.fac_min < 1.0
            && self.fac_max > 1.0
            && [self.safety, self.beta, self.fac_min, self.fac_max].iter().all(|x| x.is_finite());
        if ok {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "controller",
                format!("needs 0 < safety <= 1, 0 <= beta < 0.3, 0 < fac_min < 1 < fac_max; got {self:?}"),
            ))
        }
    }
}

/// How the local error is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimator {
    /// The method's embedded pair (or DOP853's combined 5th/3rd order pair);
    /// step doubling when the method has none.
    Auto,
    /// Step doubling (Richardson): one step of h against two of h/2.
    /// `extrapolate` propagates the extrapolated (order p+1) solution.
    StepDoubling { extrapolate: bool },
}

/// Everything the adaptive driver needs besides the method and the system.
#[derive(Debug, Clone)]
pub struct AdaptiveOptions {
    pub rtol: f64,
    /// One entry, or one per component.
    pub atol: Vec<f64>,
    pub first_step: Option<f64>,
    pub max_step: f64,
    /// Below this |h| the run stops with status -1.
    pub min_step: f64,
    pub max_steps: u64,
    pub controller: Controller,
    pub estimator: Estimator,
    /// Output times (else every accepted step).
    pub t_eval: Option<Vec<f64>>,
    /// Keep every step's polynomial for `sol(t)`.
    pub dense_output: bool,
    /// How limiting formulas obtain y'' (ignored by other methods).
    pub second_derivative: SecondDerivative,
    /// The largest output (recorded times and states, dense output, events;
    /// 8 bytes a value) a run may make. A run that needs more is refused up
    /// front when that is known (t_eval, max_step); otherwise it stops with
    /// status -1 when it reaches the limit, keeping what it recorded.
    pub max_output_bytes: u64,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        AdaptiveOptions {
            rtol: 1e-3,
            atol: vec![1e-6],
            first_step: None,
            max_step: f64::INFINITY,
            min_step: 0.0,
            max_steps: 1_000_000,
            controller: Controller::HAIRER_DOPRI5,
            estimator: Estimator::Auto,
            t_eval: None,
            dense_output: false,
            second_derivative: SecondDerivative::Exact,
            max_output_bytes: crate::driver::DEFAULT_MAX_OUTPUT_BYTES,
        }
    }
}

/// Event functions g_i(t, y), located where they change sign.
pub trait Events {
    fn count(&self) -> usize;
    fn eval(&mut self, t: f64, y: &[f64], out: &mut [f64]) -> Result<()>;
    /// 0: not terminal; k > 0: stop at the k-th occurrence.
    fn terminal(&self, i: usize) -> u64;
    /// +1: only rising, -1: only falling, 0: both.
    fn direction(&self, i: usize) -> f64;
}

/// No events.
pub struct NoEvents;

impl Events for NoEvents {
    fn count(&self) -> usize {
        0
    }
    fn eval(&mut self, _: f64, _: &[f64], _: &mut [f64]) -> Result<()> {
        Ok(())
    }
    fn terminal(&self, _: usize) -> u64 {
        0
    }
    fn direction(&self, _: usize) -> f64 {
        0.0
    }
}

/// Built-in event functions g(t, y) = c . y - d, evaluated in Rust (for
/// example a component crossing a value), so that a built-in system with
/// these events runs without any Python call per step.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearEvent {
    pub c: Vec<f64>,
    pub d: f64,
    pub terminal: u64,
    pub direction: f64,
}

/// A set of built-in linear events.
#[derive(Debug, Clone, Default)]
pub struct LinearEvents(pub Vec<LinearEvent>);

impl Events for LinearEvents {
    fn count(&self) -> usize {
        self.0.len()
    }
    fn eval(&mut self, _t: f64, y: &[f64], out: &mut [f64]) -> Result<()> {
        for (o, e) in out.iter_mut().zip(&self.0) {
            *o = e.c.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() - e.d;
        }
        Ok(())
    }
    fn terminal(&self, i: usize) -> u64 {
        self.0[i].terminal
    }
    fn direction(&self, i: usize) -> f64 {
        self.0[i].direction
    }
}

#[derive(Debug, Clone)]
pub struct AdaptiveSolution {
    pub sol: Solution,
    pub naccept: u64,
    pub nreject: u64,
    pub dense: Option<DenseSegments>,
    /// Per event: the times found, and the states there (time-major).
    pub t_events: Vec<Vec<f64>>,
    pub y_events: Vec<Vec<f64>>,
    /// Whether the error estimate came from step doubling.
    pub step_doubling: bool,
}

/// How the error of a trial step is formed from the stages (the embedded
/// weights b_hat are the tableau's own: the differences b - b_hat are formed
/// as the stages are summed, with no copy per run).
enum ErrorWeights<'a> {
    /// err = h * sum (b - b_hat)_i k_i
    Single(&'a [f64]),
    /// Hairer's DOP853: err5, err3 combined as err5^2 / sqrt(err5^2 + 0.01 err3^2)
    Combined {
        b5: &'a [f64],
        b3: &'a [f64],
    },
    Doubling {
        extrapolate: bool,
    },
}

/// The exponent q + 1 of the controller for an estimate of local order q + 1.
fn error_order(scheme: &Scheme, weights: &ErrorWeights<'_>) -> usize {
    let p = scheme.order();
    match (weights, scheme.tableau()) {
        (ErrorWeights::Single(_), Some(tab)) => p.min(tab.embedded[0].0) + 1,
        (ErrorWeights::Combined { .. }, _) => p,
        _ => p + 1,
    }
}

/// Weighted RMS norm: sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y1_i|)))^2)).
fn error_norm(e: &[f64], y: &[f64], y1: &[f64], rtol: f64, atol: &[f64]) -> f64 {
    let n = e.len();
    let sum: f64 = (0..n)
        .map(|i| {
            let sk = atol[i] + rtol * y[i].abs().max(y1[i].abs());
            (e[i] / sk).powi(2)
        })
        .sum();
    (sum / n as f64).sqrt()
}

/// `error_norm` of e and of e3 in one pass over the scales (the same
/// arithmetic as two calls, so the same values).
fn error_norms(e: &[f64], e3: &[f64], y: &[f64], y1: &[f64], rtol: f64, atol: &[f64]) -> (f64, f64) {
    let n = e.len();
    let (mut s, mut s3) = (0.0, 0.0);
    for i in 0..n {
        let sk = atol[i] + rtol * y[i].abs().max(y1[i].abs());
        s += (e[i] / sk).powi(2);
        s3 += (e3[i] / sk).powi(2);
    }
    ((s / n as f64).sqrt(), (s3 / n as f64).sqrt())
}

/// Hairer's starting step (dopri5.f, HINIT): an explicit Euler step probes the
/// second derivative; h^order * max(|f0|, |f'|) = 0.01 in the scaled norm.
/// Costs one evaluation of f. (Hairer's norms are sums, not means, of squares.)
/// `scratch` is three work arrays of y's length (for the scales, the Euler
/// step and f there), whose values it overwrites.
#[allow(clippy::too_many_arguments)]
fn initial_step<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    (y, f0): (&[f64], &[f64]),
    scratch: [&mut [f64]; 3],
    dir: f64,
    order: usize,
    (rtol, atol): (f64, &[f64]),
    hmax: f64,
    nfev: &mut u64,
) -> Result<f64> {
    let n = y.len();
    let [sk, y1, f1] = scratch;
    for i in 0..n {
        sk[i] = atol[i] + rtol * y[i].abs();
    }
    let dnf: f64 = (0..n).map(|i| (f0[i] / sk[i]).powi(2)).sum();
    let dny: f64 = (0..n).map(|i| (y[i] / sk[i]).powi(2)).sum();
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
    h = h.min(hmax) * dir;
    for i in 0..n {
        y1[i] = y[i] + h * f0[i];
    }
    sys.rhs(t + h, y1, f1)?;
    *nfev += 1;
    let der2 = (0..n).map(|i| ((f1[i] - f0[i]) / sk[i]).powi(2)).sum::<f64>().sqrt() / h.abs();
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 { (h.abs() * 1e-3).max(1e-6) } else { (0.01 / der12).powf(1.0 / order as f64) };
    Ok((100.0 * h.abs()).min(h1).min(hmax))
}

fn validate(n: usize, t0: f64, t1: f64, y0: &[f64], o: &AdaptiveOptions) -> Result<()> {
    if y0.len() != n {
        return Err(CoreError::invalid("y0", format!("has {} components but the system has dimension {n}", y0.len())));
    }
    crate::driver::validate_span(t0, t1, y0)?;
    if !(o.rtol.is_finite() && o.rtol > 0.0) {
        return Err(CoreError::invalid("rtol", format!("must be positive and finite, got {}", o.rtol)));
    }
    if o.atol.len() != 1 && o.atol.len() != n {
        return Err(CoreError::invalid(
            "atol",
            format!("must be a scalar or have shape ({n},), got {} values", o.atol.len()),
        ));
    }
    if let Some(a) = o.atol.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
        return Err(CoreError::invalid("atol", format!("must be non-negative and finite, got {a}")));
    }
    if o.atol.iter().all(|a| *a == 0.0) && o.rtol == 0.0 {
        return Err(CoreError::invalid("rtol, atol", "cannot both be zero"));
    }
    if o.max_step.is_nan() || o.max_step <= 0.0 {
        return Err(CoreError::invalid("max_step", format!("must be positive, got {}", o.max_step)));
    }
    if let Some(h) = o.first_step {
        // one longer than the span is shortened to the span, as every step is
        if !(h.is_finite() && h > 0.0) {
            return Err(CoreError::invalid("first_step", format!("must be positive and finite, got {h}")));
        }
    }
    if !(o.min_step >= 0.0 && o.min_step.is_finite()) {
        return Err(CoreError::invalid("min_step", format!("must be non-negative and finite, got {}", o.min_step)));
    }
    if o.max_steps == 0 {
        return Err(CoreError::invalid("max_steps", "must be at least 1"));
    }
    o.controller.validate()?;
    if let Some(ts) = &o.t_eval {
        crate::driver::validate_t_eval(ts, (t0, t1), 1e-12)?;
    }
    check_known_output(n, t0, t1, o)
}

/// The ways to record less in an adaptive run.
const ADAPTIVE_REMEDIES: &str = "record fewer points with t_eval (only the end: t_eval=[t1]), leave out \
                                 dense_output, raise max_step or loosen the tolerances";

/// Refuse up front a run whose output is known to exceed the limit: the
/// t_eval records, or with every step recorded at least |t1 - t0| / max_step
/// steps.
fn check_known_output(n: usize, t0: f64, t1: f64, o: &AdaptiveOptions) -> Result<()> {
    let min_steps = ((t1 - t0).abs() / o.max_step).ceil().max(1.0);
    let points = o.t_eval.as_ref().map_or(min_steps + 1.0, |ts| ts.len() as f64);
    let mut bytes = points * (n as f64 + 1.0) * 8.0;
    if o.dense_output {
        // a segment holds its start, step, state and at least 3 coefficient vectors
        bytes += min_steps * (4.0 * n as f64 + 2.0) * 8.0;
    }
    if bytes > o.max_output_bytes as f64 {
        let what = format!("at least {points:.4e} recorded points of {} values (t and the state)", n + 1);
        return Err(crate::driver::output_too_large(bytes, o.max_output_bytes, &what, ADAPTIVE_REMEDIES));
    }
    Ok(())
}

/// The number of state values reserved for the output of a run at its start
/// (1 KiB).
const SHORT_RUN_STATES: usize = 128;

/// COUNT slices of length n, one after another, from the start of `work`
/// (which holds at least COUNT * n values).
fn split_work<const COUNT: usize>(mut work: &mut [f64], n: usize) -> [&mut [f64]; COUNT] {
    std::array::from_fn(|_| {
        let (head, tail) = std::mem::take(&mut work).split_at_mut(n);
        work = tail;
        head
    })
}

/// Find the root of g on [a, b] (g(a), g(b) of opposite sign or zero) by the
/// Illinois variant of regula falsi, safeguarded by bisection.
fn locate(mut g: impl FnMut(f64) -> Result<f64>, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64) -> Result<f64> {
    if ga == 0.0 {
        return Ok(a);
    }
    if gb == 0.0 {
        return Ok(b);
    }
    let tol = 4.0 * f64::EPSILON * a.abs().max(b.abs()) + 1e-300;
    let mut side = 0i8;
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c.is_finite() && (c - a) * (c - b) < 0.0) {
            c = 0.5 * (a + b);
        }
        let gc = g(c)?;
        if gc == 0.0 {
            return Ok(c);
        }
        if (gc > 0.0) == (gb > 0.0) {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(if ga.abs() < gb.abs() { a } else { b })
}

/// Integrate adaptively from t0 to t1.
pub fn integrate_adaptive<S: OdeSystem + ?Sized, E: Events + ?Sized>(
    scheme: &Scheme,
    sys: &mut S,
    (t0, t1): (f64, f64),
    y0: &[f64],
    opts: &AdaptiveOptions,
    events: &mut E,
    keep_going: &mut dyn FnMut() -> bool,
) -> Result<AdaptiveSolution> {
    let n = sys.dim();
    validate(n, t0, t1, y0, opts)?;
    Loop::new(scheme, n, t0, t1, opts, events.count()).run(sys, y0, events, keep_going)
}

/// The state of one adaptive run.
struct Loop<'a> {
    scheme: &'a Scheme,
    /// The Butcher tableau, when the method is one (embedded pairs, own dense output, FSAL).
    tab: Option<&'a Tableau>,
    opts: &'a AdaptiveOptions,
    n: usize,
    t0: f64,
    t1: f64,
    dir: f64,
    atol: Vec<f64>,
    weights: ErrorWeights<'a>,
    alpha: f64,
    hmax: f64,
    out: AdaptiveSolution,
    /// The current step's polynomial (for t_eval and events), and all of them.
    current: DenseSegments,
    next_eval: usize,
    event_counts: Vec<u64>,
}

impl<'a> Loop<'a> {
    fn new(scheme: &'a Scheme, n: usize, t0: f64, t1: f64, opts: &'a AdaptiveOptions, n_events: usize) -> Self {
        let tab = scheme.tableau();
        let weights = match (opts.estimator, tab) {
            (Estimator::StepDoubling { extrapolate }, _) => ErrorWeights::Doubling { extrapolate },
            (Estimator::Auto, None) => ErrorWeights::Doubling { extrapolate: false },
            (Estimator::Auto, Some(tab)) => match tab.embedded.as_slice() {
                [] => ErrorWeights::Doubling { extrapolate: false },
                [(_, bh)] => ErrorWeights::Single(bh),
                [(_, b5), (_, b3), ..] => ErrorWeights::Combined { b5, b3 },
            },
        };
        let q1 = error_order(scheme, &weights) as f64;
        let alpha = 1.0 / q1 - 0.75 * opts.controller.beta;
        let degree = if matches!(weights, ErrorWeights::Doubling { .. }) {
            3
        } else {
            tab.and_then(|t| t.dense.as_ref()).map_or(3, |d| d.degree)
        };
        let step_doubling = matches!(weights, ErrorWeights::Doubling { .. });
        Loop {
            scheme,
            tab,
            opts,
            n,
            t0,
            t1,
            dir: (t1 - t0).signum(),
            atol: if opts.atol.len() == 1 { vec![opts.atol[0]; n] } else { opts.atol.clone() },
            weights,
            alpha,
            hmax: opts.max_step.min((t1 - t0).abs()),
            out: AdaptiveSolution {
                sol: Solution::new(n, t0),
                naccept: 0,
                nreject: 0,
                dense: opts.dense_output.then(|| DenseSegments::new(n, degree)),
                t_events: vec![vec![]; n_events],
                y_events: vec![vec![]; n_events],
                step_doubling,
            },
            current: DenseSegments::new(n, degree),
            next_eval: 0,
            event_counts: vec![0; n_events],
        }
    }

    /// Whether the method's own continuous extension is used.
    fn own_dense(&self) -> bool {
        self.tab.is_some_and(|t| t.dense.is_some()) && !matches!(self.weights, ErrorWeights::Doubling { .. })
    }

    fn needs_segment(&self, n_events: usize) -> bool {
        self.opts.dense_output || self.opts.t_eval.is_some() || n_events > 0
    }

    /// The bytes of output recorded so far (times, states, dense output, events).
    fn output_bytes(&self) -> u64 {
        let sol = &self.out.sol;
        let dense = self.out.dense.as_ref().map_or(0, |d| d.t0.len() + d.h.len() + d.y0.len() + d.q.len());
        let events: usize = self.out.t_events.iter().chain(&self.out.y_events).map(Vec::len).sum();
        8 * (sol.t.len() + sol.y.len() + dense + events) as u64
    }

    fn fail(&mut self, t: f64, message: String) {
        self.out.sol.status = Status::Failed;
        self.out.sol.message = message;
        self.out.sol.t_stop = t;
    }

    fn run<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        mut self,
        sys: &mut S,
        y0: &[f64],
        events: &mut E,
        keep_going: &mut dyn FnMut() -> bool,
    ) -> Result<AdaptiveSolution> {
        let (n, opts) = (self.n, self.opts);
        let mut main = Kernel::new(self.scheme, n, opts.second_derivative);
        // the stepper of the half steps exists only for step doubling: its
        // work arrays are a noticeable part of a short run otherwise
        let doubling = matches!(self.weights, ErrorWeights::Doubling { .. });
        let mut half = doubling.then(|| Kernel::new(self.scheme, n, opts.second_derivative));
        // the loop's work arrays, in one allocation: one each was a
        // noticeable part of a short run
        let mut work = vec![0.0; 8 * n];
        let [mut y, mut y_new, y_mid, big, err, err3, mut f0, mut f_new] = split_work(&mut work, n);
        y.copy_from_slice(y0);
        let mut g_old = vec![0.0; events.count()];
        let mut g_new = vec![0.0; events.count()];
        let mut nfev = 0u64;

        let record_all = opts.t_eval.is_none();
        if record_all {
            // room for a short run's steps at once, instead of a reallocation
            // each time the output doubles; at most 1 KiB of states, which
            // glibc's malloc serves from its per-thread cache (a larger block
            // takes a slower path through its bins, on every call)
            self.out.sol.t.reserve(64);
            self.out.sol.y.reserve((64 * n).min(SHORT_RUN_STATES));
            self.out.sol.t.push(self.t0);
            self.out.sol.y.extend_from_slice(y0);
        } else {
            self.emit_t_eval_at_start(y0);
        }
        let first = sys.rhs(self.t0, y, f0);
        nfev += 1;
        if let Err(e) = first {
            self.out.sol.error = Some(e.clone());
            return Err(e);
        }
        if let Some(i) = f0.iter().position(|x| !x.is_finite()) {
            return Err(CoreError::invalid(
                "fun",
                format!("f(t0, y0) is not finite (component {i} = {}); the right-hand side must be finite at the initial point", f0[i]),
            ));
        }
        if events.count() > 0 {
            events.eval(self.t0, y, &mut g_old)?;
        }
        let order_for_h0 = match self.weights {
            ErrorWeights::Single(_) | ErrorWeights::Doubling { .. } => error_order(self.scheme, &self.weights),
            ErrorWeights::Combined { .. } => self.scheme.order(),
        };
        let mut h = match opts.first_step {
            Some(h) => h.min(self.hmax),
            None => {
                // y_new, err and err3 are not in use yet: the probe's scratch
                let scratch = [&mut *y_new, &mut *err, &mut *err3];
                match initial_step(
                    sys,
                    self.t0,
                    (y, f0),
                    scratch,
                    self.dir,
                    order_for_h0,
                    (opts.rtol, &self.atol),
                    self.hmax,
                    &mut nfev,
                ) {
                    Ok(h) => h,
                    Err(e) => {
                        self.out.sol.nfev = nfev;
                        self.out.sol.error = Some(e.clone());
                        return Err(e);
                    }
                }
            }
        } * self.dir;

        let mut t = self.t0;
        let mut err_prev = 1e-4f64;
        let mut rejected = false;
        let mut last = false;
        let ctl = opts.controller;
        let mut nonfinite_note = String::new();
        main.set_first_stage(f0);

        loop {
            if self.out.sol.nsteps >= opts.max_steps {
                self.fail(
                    t,
                    format!(
                        "the step limit ({}) was reached at t = {t}; raise max_steps or loosen the tolerances",
                        opts.max_steps
                    ),
                );
                break;
            }
            let h_floor = opts.min_step.max(10.0 * f64::EPSILON * t.abs().max(1e-300));
            if h.abs() < h_floor || 0.1 * h.abs() <= t.abs() * f64::EPSILON {
                self.fail(t, format!(
                    "the required step size {:.3e} fell below the smallest allowed ({h_floor:.3e}) at t = {t}{nonfinite_note}; the problem may be stiff or singular there, or the tolerances too tight",
                    h.abs()
                ));
                break;
            }
            if (t + 1.01 * h - self.t1) * self.dir > 0.0 {
                h = self.t1 - t;
                last = true;
            }
            self.out.sol.nsteps += 1;

            // the trial step and its error estimate
            let trial = self.trial_step(sys, (&mut main, &mut half), (t, h), (y, f0), (y_new, y_mid, big), (err, err3));
            if let Err(e) = trial {
                self.out.sol.error = Some(e.clone());
                self.fail(t, e.to_string());
                break;
            }
            let err_norm = self.estimate(y, y_new, err, err3, h);
            let finite = err_norm.is_finite() && y_new.iter().all(|x| x.is_finite());
            if finite && err_norm <= 1.0 {
                // accepted: the next step from this error and the previous one
                // x^0 = 1 exactly: skip a pow per step for the I controllers (DOP853's, SciPy's)
                let pi_term = if ctl.beta == 0.0 { 1.0 } else { err_prev.powf(ctl.beta) };
                let factor = (ctl.safety * err_norm.powf(-self.alpha) * pi_term).clamp(ctl.fac_min, ctl.fac_max);
                err_prev = err_norm.max(1e-4);
                self.out.naccept += 1;
                let t_new = if last { self.t1 } else { t + h };
                if let Err(e) = self.finish_step(sys, &mut main, t, h, y, f0, y_new, f_new) {
                    self.out.sol.error = Some(e.clone());
                    self.fail(t, e.to_string());
                    break;
                }
                if self.needs_segment(events.count()) {
                    self.build_segment(&main, t, h, y, f0, y_new, f_new);
                }
                if let Some(dense) = self.out.dense.as_mut() {
                    let c = &self.current;
                    dense.t0.extend_from_slice(&c.t0);
                    dense.h.extend_from_slice(&c.h);
                    dense.y0.extend_from_slice(&c.y0);
                    dense.q.extend_from_slice(&c.q);
                }
                // events in (t, t_new]
                let mut stop_at: Option<f64> = None;
                if events.count() > 0 {
                    match self.handle_events(events, t, t_new, y_new, &mut g_old, &mut g_new) {
                        Ok(s) => stop_at = s,
                        Err(e) => {
                            self.out.sol.error = Some(e.clone());
                            self.fail(t, e.to_string());
                            break;
                        }
                    }
                }
                let t_end = stop_at.unwrap_or(t_new);
                if record_all {
                    self.out.sol.t.push(t_end);
                    if stop_at.is_some() {
                        let mut ye = vec![0.0; n];
                        self.current.eval_segment(0, t_end, &mut ye);
                        self.out.sol.y.extend_from_slice(&ye);
                    } else {
                        self.out.sol.y.extend_from_slice(y_new);
                    }
                } else {
                    self.emit_t_eval(t_end, y_new, stop_at.is_none() && last);
                }
                std::mem::swap(&mut y, &mut y_new);
                std::mem::swap(&mut f0, &mut f_new);
                main.set_first_stage(f0);
                t = t_new;
                if stop_at.is_none() && !last && self.output_bytes() > opts.max_output_bytes {
                    let bytes = self.output_bytes() as f64;
                    let e = crate::driver::output_too_large(
                        bytes,
                        opts.max_output_bytes,
                        &format!("the {} points recorded up to t = {t}", self.out.sol.t.len()),
                        ADAPTIVE_REMEDIES,
                    );
                    self.fail(t, format!("the run stopped at the output limit: {e}; the records so far are kept"));
                    break;
                }
                if let Some(te) = stop_at {
                    self.out.sol.status = Status::Event;
                    self.out.sol.message = "A termination event occurred.".to_string();
                    self.out.sol.t_stop = te;
                    break;
                }
                if last {
                    self.out.sol.status = Status::Finished;
                    self.out.sol.message = crate::driver::FINISHED.to_string();
                    self.out.sol.t_stop = self.t1;
                    break;
                }
                let mut h_new = (h.abs() * factor).min(self.hmax);
                if rejected {
                    h_new = h_new.min(h.abs());
                }
                rejected = false;
                h = h_new * self.dir;
                if self.out.naccept.is_multiple_of(1024) && !keep_going() {
                    self.out.sol.status = Status::Interrupted;
                    self.out.sol.message = crate::driver::interrupted_message(t);
                    self.out.sol.t_stop = t;
                    break;
                }
            } else {
                // rejected: shrink and retry (a non-finite trial shrinks maximally)
                if !finite {
                    nonfinite_note = format!(
                        " (trial steps from there gave non-finite values: the solution may blow up near t = {t})"
                    );
                }
                let factor =
                    if finite { (ctl.safety * err_norm.powf(-self.alpha)).max(ctl.fac_min) } else { ctl.fac_min };
                h *= factor;
                rejected = true;
                last = false;
                self.out.nreject += 1;
                main.set_first_stage(f0);
            }
        }
        self.out.sol.nfev = nfev + main.nfev() + half.as_ref().map_or(0, |k| k.nfev());
        let (a, b) = (main.counters(), half.as_ref().map(|k| k.counters()).unwrap_or_default());
        self.out.sol.counters = Counters {
            second_derivatives: a.second_derivatives + b.second_derivatives,
            mean_fallbacks: a.mean_fallbacks + b.mean_fallbacks,
        };
        Ok(self.out)
    }

    fn trial_step<S: OdeSystem + ?Sized>(
        &self,
        sys: &mut S,
        (main, half): (&mut Kernel<'_>, &mut Option<Kernel<'_>>),
        (t, h): (f64, f64),
        (y, f0): (&[f64], &[f64]),
        (y_new, y_mid, big): (&mut [f64], &mut [f64], &mut [f64]),
        (err, err3): (&mut [f64], &mut [f64]),
    ) -> Result<()> {
        let no_tableau = || CoreError::invalid("method", "an embedded error estimate needs a Butcher tableau");
        match self.weights {
            ErrorWeights::Single(bh) => {
                main.rk_mut().ok_or_else(no_tableau)?.stages_with_errors(sys, (t, h), y, y_new, [bh], [err])?;
            }
            ErrorWeights::Combined { b5, b3 } => {
                let rk = main.rk_mut().ok_or_else(no_tableau)?;
                rk.stages_with_errors(sys, (t, h), y, y_new, [b5, b3], [err, err3])?;
            }
            ErrorWeights::Doubling { extrapolate } => {
                main.trial(sys, t, h, y, y_new)?;
                let half = half.as_mut().ok_or_else(|| CoreError::invalid("method", "no stepper for half steps"))?;
                // two half steps from the same first stage
                big.copy_from_slice(y_new);
                half.set_first_stage(f0);
                half.step(sys, t, 0.5 * h, y, y_mid)?;
                half.step(sys, t + 0.5 * h, 0.5 * h, y_mid, y_new)?;
                half.reset();
                let denom = 2f64.powi(self.scheme.order() as i32) - 1.0;
                for i in 0..self.n {
                    err[i] = (y_new[i] - big[i]) / denom;
                    if extrapolate {
                        y_new[i] += err[i];
                    }
                }
            }
        }
        Ok(())
    }

    fn estimate(&self, y: &[f64], y_new: &[f64], err: &[f64], err3: &[f64], h: f64) -> f64 {
        match &self.weights {
            ErrorWeights::Combined { .. } => {
                // dop853.f: err = |h| err5 / sqrt(n (err5 + 0.01 err3)) in sums of squares
                let _ = h;
                let (e5, e3) = error_norms(err, err3, y, y_new, self.opts.rtol, &self.atol);
                let (e5, e3) = (e5.powi(2), e3.powi(2));
                let mut deno = e5 + 0.01 * e3;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                e5 / deno.sqrt()
            }
            _ => error_norm(err, y, y_new, self.opts.rtol, &self.atol),
        }
    }

    /// After acceptance: f(t + h, y_new) into `f_new` (the FSAL stage, or one
    /// evaluation that the next step then uses as its first stage), and the
    /// extra stages of the method's dense output when output needs them.
    #[allow(clippy::too_many_arguments)]
    fn finish_step<S: OdeSystem + ?Sized>(
        &self,
        sys: &mut S,
        main: &mut Kernel<'_>,
        t: f64,
        h: f64,
        y: &[f64],
        _f0: &[f64],
        y_new: &[f64],
        f_new: &mut [f64],
    ) -> Result<()> {
        let doubling = matches!(self.weights, ErrorWeights::Doubling { .. });
        match (self.tab, main.rk()) {
            (Some(tab), Some(rk)) if tab.fsal && !doubling => f_new.copy_from_slice(rk.stage(tab.stages - 1)),
            _ => {
                sys.rhs(t + h, y_new, f_new)?;
                main.count_evaluation();
            }
        }
        let wanted = self.opts.dense_output || self.opts.t_eval.is_some() || !self.event_counts.is_empty();
        if self.own_dense() && wanted {
            if let Some(rk) = main.rk_mut() {
                rk.dense_stages(sys, t, h, y, f_new)?;
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn build_segment(
        &mut self,
        main: &Kernel<'_>,
        t: f64,
        h: f64,
        y: &[f64],
        f0: &[f64],
        y_new: &[f64],
        f_new: &[f64],
    ) {
        self.current.clear();
        let own = self.own_dense();
        match (self.tab.and_then(|t| t.dense.as_ref()), main.rk()) {
            (Some(d), Some(rk)) if own => self.current.push_own(d, t, h, y, rk.stages_slice()),
            _ => self.current.push_hermite(t, h, y, f0, y_new, f_new),
        }
    }

    fn emit_t_eval_at_start(&mut self, y0: &[f64]) {
        let Some(ts) = &self.opts.t_eval else { return };
        while self.next_eval < ts.len() && ts[self.next_eval] == self.t0 {
            self.out.sol.t.push(self.t0);
            self.out.sol.y.extend_from_slice(y0);
            self.next_eval += 1;
        }
    }

    /// Output the requested times up to t_end from the current segment.
    fn emit_t_eval(&mut self, t_end: f64, y_new: &[f64], at_t1: bool) {
        let Some(ts) = &self.opts.t_eval else { return };
        let mut buf = vec![0.0; self.n];
        while self.next_eval < ts.len() {
            let te = ts[self.next_eval];
            let inside = (te - t_end) * self.dir <= 0.0;
            let at_end = at_t1 && (te - t_end).abs() <= 1e-12 * (self.t1 - self.t0).abs();
            if !(inside || at_end) {
                break;
            }
            if te == t_end && at_t1 {
                buf.copy_from_slice(y_new);
            } else {
                self.current.eval_segment(0, te, &mut buf);
            }
            self.out.sol.t.push(te);
            self.out.sol.y.extend_from_slice(&buf);
            self.next_eval += 1;
        }
    }

    /// Sign changes of the event functions over the accepted step (t, t_new]:
    /// roots located on the step's polynomial; returns the stop time of a
    /// terminal event.
    fn handle_events<E: Events + ?Sized>(
        &mut self,
        events: &mut E,
        t: f64,
        t_new: f64,
        y_new: &[f64],
        g_old: &mut [f64],
        g_new: &mut [f64],
    ) -> Result<Option<f64>> {
        events.eval(t_new, y_new, g_new)?;
        let mut found: Vec<(f64, usize)> = Vec::new();
        let mut buf = vec![0.0; self.n];
        let mut gbuf = vec![0.0; events.count()];
        for i in 0..events.count() {
            let (a, b) = (g_old[i], g_new[i]);
            let up = a <= 0.0 && b >= 0.0;
            let down = a >= 0.0 && b <= 0.0;
            let dir = events.direction(i);
            let active = (up && dir > 0.0) || (down && dir < 0.0) || ((up || down) && dir == 0.0);
            if !active || (a == 0.0 && b == 0.0) {
                continue;
            }
            let seg = &self.current;
            let root = locate(
                |tc| {
                    seg.eval_segment(0, tc, &mut buf);
                    events.eval(tc, &buf, &mut gbuf)?;
                    Ok(gbuf[i])
                },
                t,
                a,
                t_new,
                b,
            )?;
            found.push((root, i));
        }
        found.sort_by(|x, y| ((x.0 - y.0) * self.dir).total_cmp(&0.0));
        g_old.copy_from_slice(g_new);
        let mut stop = None;
        for (root, i) in found {
            if let Some(ts) = stop {
                if (root - ts) * self.dir > 0.0 {
                    break;
                }
            }
            self.current.eval_segment(0, root, &mut buf);
            self.out.t_events[i].push(root);
            self.out.y_events[i].extend_from_slice(&buf);
            self.event_counts[i] += 1;
            let term = events.terminal(i);
            if term > 0 && self.event_counts[i] >= term && stop.is_none() {
                stop = Some(root);
            }
        }
        Ok(stop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::find;

    /// The restricted three-body problem: Arenstorf's periodic orbit
    /// (Hairer, Norsett, Wanner, Solving ODEs I, sec. II.0, eq. (0.1)).
    pub struct Arenstorf;

    pub const MU: f64 = 0.012277471;
    #[allow(clippy::excessive_precision)]
    pub const PERIOD: f64 = 17.065_216_560_157_962_558_891_720_624_9;
    #[allow(clippy::excessive_precision)]
    pub const Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_24];

    impl OdeSystem for Arenstorf {
        fn dim(&self) -> usize {
            4
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) -> Result<()> {
            let mu1 = 1.0 - MU;
            let d1 = ((y[0] + MU).powi(2) + y[1] * y[1]).powf(1.5);
            let d2 = ((y[0] - mu1).powi(2) + y[1] * y[1]).powf(1.5);
            f[0] = y[2];
            f[1] = y[3];
            f[2] = y[0] + 2.0 * y[3] - mu1 * (y[0] + MU) / d1 - MU * (y[0] - mu1) / d2;
            f[3] = y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - MU * y[1] / d2;
            Ok(())
        }
    }

    #[test]
    fn dopri5_reproduces_hairers_counts_on_arenstorf() {
        // Hairer's driver starts with H = 1e-4; dopri5.f then adds 2 to NFCN
        // whether or not HINIT ran, so its 1430 is our 1429 evaluations + 1.
        let tab = Scheme::Tableau(Tableau::from_spec(find("DOPRI5").unwrap()));
        let opts = AdaptiveOptions { rtol: 1e-7, atol: vec![1e-7], first_step: Some(1e-4), ..Default::default() };
        let s =
            integrate_adaptive(&tab, &mut Arenstorf, (0.0, PERIOD), &Y0, &opts, &mut NoEvents, &mut || true).unwrap();
        assert_eq!((s.sol.nfev + 1, s.sol.nsteps, s.naccept, s.nreject), (1430, 238, 217, 21), "{}", s.sol.message);
        let y = &s.sol.y[s.sol.y.len() - 4..];
        // dopri5.f's final state for this run
        let reference = [9.940021704030663e-01, 9.040891036151961e-06, 1.459758305600828e-03, -2.001245515834718e+00];
        for (a, b) in y.iter().zip(reference) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }
}
