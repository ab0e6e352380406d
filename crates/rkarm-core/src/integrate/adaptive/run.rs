//! The adaptive loop: trial step, accept or reject, output, limits.

use super::estimate::Tolerances;
use super::events::EventTracker;
use super::start::initial_step;
use super::step_size::{PiState, StepSizeController};
use super::{AdaptiveOptions, AdaptiveSolution, Events, ADAPTIVE_REMEDIES};
use crate::error::{CoreError, Result};
use crate::integrate::dense::DenseSegments;
use crate::integrate::driver::{Solution, Status};
use crate::integrate::steppers::Stepper;
use crate::integrate::system::OdeSystem;
use std::borrow::Borrow;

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

/// An adaptive run of stepper K in progress, one accepted step at a time:
/// [`AdaptiveRun::new`] and [`AdaptiveRun::begin`], then [`AdaptiveRun::step`] until it returns false,
/// then [`AdaptiveRun::finish`] for the solution. [`super::integrate_adaptive`]
/// is that sequence; Python's incremental solver makes the same calls from
/// Python, so both take the same steps.
///
/// `O` is the options, borrowed by a run that lives inside its caller's call,
/// owned by one that outlives it.
pub struct AdaptiveRun<K, O> {
    stepper: K,
    opts: O,
    n: usize,
    t0: f64,
    t1: f64,
    dir: f64,
    tol: Tolerances,
    hmax: f64,
    out: AdaptiveSolution,
    /// The current step's polynomial (for t_eval, events and `segment`), and
    /// whether it is built for the last accepted step.
    current: DenseSegments,
    segment_ready: bool,
    next_eval: usize,
    events: EventTracker,
    /// Whether accepted steps are recorded (false: only the current one is
    /// kept, as Python's incremental solver wants).
    record: bool,
    /// y, y_new, err, err3, f0 and f_new in one allocation (a short run's
    /// fixed cost is mostly its allocations); `flip` swaps the roles of y
    /// and y_new, and of f0 and f_new, at each accepted step.
    work: Vec<f64>,
    flip: bool,
    t: f64,
    h: f64,
    /// The last accepted step: its start and size.
    t_old: f64,
    h_done: f64,
    last: bool,
    ended: bool,
    controller: PiState,
    nfev: u64,
    nonfinite_note: String,
}

/// The work arrays' roles: (y, y_new, err, err3, f0, f_new).
type Roles<'w> = (&'w mut [f64], &'w mut [f64], &'w mut [f64], &'w mut [f64], &'w mut [f64], &'w mut [f64]);

fn roles(work: &mut [f64], n: usize, flip: bool) -> Roles<'_> {
    let [a, b, err, err3, c, d] = split_work(work, n);
    if flip {
        (b, a, err, err3, d, c)
    } else {
        (a, b, err, err3, c, d)
    }
}

impl<K: Stepper, O: Borrow<AdaptiveOptions>> AdaptiveRun<K, O> {
    /// A run of n values from t0 towards t1, to be begun with
    /// [`AdaptiveRun::begin`]. `step_doubling`: whether `stepper` is a
    /// [`super::StepDoubling`] (reported in the solution); `n_events`: the
    /// number of event functions; `record`: whether accepted steps are kept
    /// in the solution.
    pub fn new(
        (stepper, step_doubling): (K, bool),
        (t0, t1): (f64, f64),
        opts: O,
        (n, n_events): (usize, usize),
        record: bool,
    ) -> Self {
        let o = opts.borrow();
        let degree = stepper.dense_tableau().and_then(|t| t.dense.as_ref()).map_or(3, |d| d.degree);
        let atol = if o.atol.len() == 1 { vec![o.atol[0]; n] } else { o.atol.clone() };
        let (tol, hmax) = (Tolerances { rtol: o.rtol, atol }, o.max_step.min((t1 - t0).abs()));
        let (dense, controller) = (o.dense_output, o.controller.start(stepper.error_order()));
        AdaptiveRun {
            stepper,
            opts,
            n,
            t0,
            t1,
            dir: (t1 - t0).signum(),
            tol,
            hmax,
            out: AdaptiveSolution {
                sol: Solution::new(n, t0),
                naccept: 0,
                nreject: 0,
                dense: dense.then(|| DenseSegments::new(n, degree)),
                t_events: vec![],
                y_events: vec![],
                step_doubling,
            },
            current: DenseSegments::new(n, degree),
            segment_ready: false,
            next_eval: 0,
            events: EventTracker::new(n_events),
            record,
            work: vec![0.0; 6 * n],
            flip: false,
            t: t0,
            h: 0.0,
            t_old: t0,
            h_done: 0.0,
            last: false,
            ended: false,
            controller,
            nfev: 0,
            nonfinite_note: String::new(),
        }
    }

    /// Whether the steps' polynomials are needed (dense output, t_eval, events).
    fn needs_segment(&self) -> bool {
        let o = self.opts.borrow();
        o.dense_output || o.t_eval.is_some() || self.events.count() > 0
    }

    /// The bytes of output recorded so far (times, states, dense output, events).
    fn output_bytes(&self) -> u64 {
        let sol = &self.out.sol;
        let dense = self.out.dense.as_ref().map_or(0, |d| d.t0.len() + d.h.len() + d.y0.len() + d.q.len());
        8 * (sol.t.len() + sol.y.len() + dense + self.events.recorded_values()) as u64
    }

    fn fail(&mut self, t: f64, message: String) {
        self.out.sol.status = Status::Failed;
        self.out.sol.message = message;
        self.out.sol.t_stop = t;
    }

    /// A failure of f (or of an event function) at t: kept as the run's error.
    fn fail_with(&mut self, t: f64, e: CoreError) {
        self.fail(t, e.to_string());
        self.out.sol.error = Some(e);
    }

    /// Begin at y0: the first record, f(t0, y0) (which must be finite), the
    /// events' start and the first step size.
    pub fn begin<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        &mut self,
        sys: &mut S,
        y0: &[f64],
        events: &mut E,
    ) -> Result<()> {
        let n = self.n;
        let mut work = std::mem::take(&mut self.work);
        let (y, y_new, err, err3, f0, _) = roles(&mut work, n, false);
        y.copy_from_slice(y0);
        if !self.record {
            // only the current step is kept
        } else if self.opts.borrow().t_eval.is_none() {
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
        sys.rhs(self.t0, y, f0)?;
        self.nfev += 1;
        if let Some(i) = f0.iter().position(|x| !x.is_finite()) {
            return Err(CoreError::invalid(
                "fun",
                format!("f(t0, y0) is not finite (component {i} = {}); the right-hand side must be finite at the initial point", f0[i]),
            ));
        }
        self.events.start(events, self.t0, y)?;
        let o = self.opts.borrow();
        self.h = match o.first_step {
            Some(h) => h.min(self.hmax),
            None => {
                // y_new, err and err3 are not in use yet: the probe's scratch
                let scratch = [&mut *y_new, &mut *err, &mut *err3];
                let tol = (self.tol.rtol, &self.tol.atol[..]);
                let order = self.stepper.error_order();
                initial_step(sys, self.t0, (y, f0), scratch, self.dir, order, tol, self.hmax, &mut self.nfev)?
            }
        } * self.dir;
        self.work = work;
        Ok(())
    }

    /// Advance by one accepted step (rejected trials are retried inside).
    /// Returns whether the run goes on; when it does not, the solution's
    /// status and message say why (finished, an event, a failure).
    pub fn step<S: OdeSystem + ?Sized, E: Events + ?Sized>(&mut self, sys: &mut S, events: &mut E) -> bool {
        if self.ended {
            return false;
        }
        self.advance(sys, events, None)
    }

    /// Accepted steps until the run ends, or (`keep_going` None) one.
    /// `keep_going` is polled every 1024 accepted steps with the time reached.
    fn advance<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        &mut self,
        sys: &mut S,
        events: &mut E,
        keep_going: Option<&mut dyn FnMut(f64) -> bool>,
    ) -> bool {
        let mut work = std::mem::take(&mut self.work);
        let going = self.steps(sys, events, &mut work, keep_going);
        self.work = work;
        self.ended = !going;
        going
    }

    fn steps<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        &mut self,
        sys: &mut S,
        events: &mut E,
        work: &mut [f64],
        mut keep_going: Option<&mut dyn FnMut(f64) -> bool>,
    ) -> bool {
        let n = self.n;
        let (mut y, mut y_new, err, err3, mut f0, mut f_new) = roles(work, n, self.flip);
        let (max_steps, min_step) = (self.opts.borrow().max_steps, self.opts.borrow().min_step);
        let (mut t, mut h) = (self.t, self.h);
        loop {
            if self.out.sol.nsteps >= max_steps {
                self.fail(
                    t,
                    format!(
                        "the step limit ({max_steps}) was reached at t = {t}; raise max_steps or loosen the tolerances"
                    ),
                );
                return false;
            }
            let h_floor = min_step.max(10.0 * f64::EPSILON * t.abs().max(1e-300));
            if h.abs() < h_floor || 0.1 * h.abs() <= t.abs() * f64::EPSILON {
                let note = &self.nonfinite_note;
                let message = format!(
                    "the required step size {:.3e} fell below the smallest allowed ({h_floor:.3e}) at t = {t}{note}; the problem may be stiff or singular there, or the tolerances too tight",
                    h.abs()
                );
                self.fail(t, message);
                return false;
            }
            if (t + 1.01 * h - self.t1) * self.dir > 0.0 {
                h = self.t1 - t;
                self.last = true;
            }
            self.out.sol.nsteps += 1;

            // the trial step and its error estimate
            self.stepper.set_first_stage(f0);
            if let Err(e) = self.stepper.trial_with_error(sys, (t, h), y, y_new, [&mut *err, &mut *err3]) {
                self.fail_with(t, e);
                return false;
            }
            let err_norm = self.tol.scaled_error(self.stepper.error_estimate(), err, err3, y, y_new);
            let finite = err_norm.is_finite() && y_new.iter().all(|x| x.is_finite());
            if !(finite && err_norm <= 1.0) {
                // rejected: shrink and retry (a non-finite trial shrinks maximally)
                if !finite {
                    self.nonfinite_note = format!(
                        " (trial steps from there gave non-finite values: the solution may blow up near t = {t})"
                    );
                }
                h *= self.controller.rejected(finite.then_some(err_norm));
                self.last = false;
                self.out.nreject += 1;
                continue;
            }
            // accepted: the next step from this error and the previous one
            let factor = self.controller.accepted(err_norm);
            self.out.naccept += 1;
            let t_new = if self.last { self.t1 } else { t + h };
            (self.t_old, self.h_done) = (t, h);
            if let Err(e) = self.finish_step(sys, (t, h), y, y_new, f_new) {
                self.fail_with(t, e);
                return false;
            }
            self.segment_ready = self.needs_segment();
            if self.segment_ready {
                self.build_segment((t, h), y, f0, y_new, f_new);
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
                match self.events.step(events, &self.current, (t, t_new, self.dir), y_new) {
                    Ok(s) => stop_at = s,
                    Err(e) => {
                        self.fail_with(t, e);
                        return false;
                    }
                }
            }
            let t_end = stop_at.unwrap_or(t_new);
            self.record_step(t_end, stop_at.is_some(), y_new);
            std::mem::swap(&mut y, &mut y_new);
            std::mem::swap(&mut f0, &mut f_new);
            self.flip = !self.flip;
            (t, self.t) = (t_new, t_new);
            let last = self.last;
            let max_bytes = self.opts.borrow().max_output_bytes;
            if stop_at.is_none() && !last && self.output_bytes() > max_bytes {
                let bytes = self.output_bytes() as f64;
                let e = crate::integrate::driver::output_too_large(
                    bytes,
                    max_bytes,
                    &format!("the {} points recorded up to t = {t_new}", self.out.sol.t.len()),
                    ADAPTIVE_REMEDIES,
                );
                self.fail(t_new, format!("the run stopped at the output limit: {e}; the records so far are kept"));
                return false;
            }
            if let Some(te) = stop_at {
                self.out.sol.status = Status::Event;
                self.out.sol.message = "A termination event occurred.".to_string();
                self.out.sol.t_stop = te;
                return false;
            }
            if last {
                self.out.sol.status = Status::Finished;
                self.out.sol.message = crate::integrate::driver::FINISHED.to_string();
                self.out.sol.t_stop = self.t1;
                return false;
            }
            h = (h.abs() * factor).min(self.hmax) * self.dir;
            self.h = h;
            let Some(keep_going) = keep_going.as_mut() else { return true };
            if self.out.naccept.is_multiple_of(1024) && !keep_going(t) {
                self.interrupt();
                return false;
            }
        }
    }

    /// An accepted step's output: its end (or the event's time, the state
    /// there from the step's polynomial), or the t_eval points it covers.
    fn record_step(&mut self, t_end: f64, at_event: bool, y_new: &[f64]) {
        if !self.record {
            return;
        }
        if self.opts.borrow().t_eval.is_some() {
            self.emit_t_eval(t_end, y_new, !at_event && self.last);
            return;
        }
        self.out.sol.t.push(t_end);
        if at_event {
            let mut ye = vec![0.0; self.n];
            self.current.eval_segment(0, t_end, &mut ye);
            self.out.sol.y.extend_from_slice(&ye);
        } else {
            self.out.sol.y.extend_from_slice(y_new);
        }
    }

    /// Stop as interrupted at the current time.
    pub fn interrupt(&mut self) {
        self.ended = true;
        self.out.sol.status = Status::Interrupted;
        self.out.sol.message = crate::integrate::driver::interrupted_message(self.t);
        self.out.sol.t_stop = self.t;
    }

    /// Whether the run goes on (false once it finished, failed, met a
    /// terminal event or was interrupted).
    pub fn running(&self) -> bool {
        !self.ended
    }

    /// The current time and state.
    pub fn t(&self) -> f64 {
        self.t
    }

    pub fn y(&self) -> &[f64] {
        let n = self.n;
        let at = if self.flip { n } else { 0 };
        &self.work[at..at + n]
    }

    /// The last accepted step: its start and its size (signed); (t0, 0) before the first.
    pub fn last_step(&self) -> (f64, f64) {
        (self.t_old, self.h_done)
    }

    /// The size (signed) the next trial step will have.
    pub fn next_step_size(&self) -> f64 {
        self.h
    }

    /// The solution so far: status, message, counts and the records.
    pub fn solution(&self) -> &AdaptiveSolution {
        &self.out
    }

    /// Evaluations of f so far.
    pub fn nfev(&self) -> u64 {
        self.nfev + self.stepper.nfev()
    }

    /// The polynomial of the last accepted step, built when first asked for
    /// (with the extra stages of the method's own continuous extension, if
    /// it has one). None before the first step.
    pub fn segment<S: OdeSystem + ?Sized>(&mut self, sys: &mut S) -> Result<Option<&DenseSegments>> {
        if self.out.naccept == 0 {
            return Ok(None);
        }
        if !self.segment_ready {
            let (step, n) = ((self.t_old, self.h_done), self.n);
            let mut work = std::mem::take(&mut self.work);
            // after the step the roles flipped: "y_new" and "f_new" hold its start
            let (y, y_old, _, _, f, f_old) = roles(&mut work, n, self.flip);
            let built = self.stepper.dense_stages(sys, step, y_old, f);
            if built.is_ok() {
                self.build_segment(step, y_old, f_old, y, f);
            }
            self.work = work;
            built?;
            self.segment_ready = true;
        }
        Ok(Some(&self.current))
    }

    /// The solution, with the counts of evaluations and the events found.
    pub fn finish(mut self) -> AdaptiveSolution {
        self.out.sol.nfev = self.nfev + self.stepper.nfev();
        self.out.sol.counters = self.stepper.counters();
        let events = std::mem::replace(&mut self.events, EventTracker::new(0));
        (self.out.t_events, self.out.y_events) = (events.t_events, events.y_events);
        self.out
    }

    /// The whole run from y0: [`AdaptiveRun::begin`], every step (the
    /// interrupt polled every 1024 accepted steps), [`AdaptiveRun::finish`].
    pub fn run<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        mut self,
        sys: &mut S,
        y0: &[f64],
        events: &mut E,
        keep_going: &mut dyn FnMut(f64) -> bool,
    ) -> Result<AdaptiveSolution> {
        self.begin(sys, y0, events)?;
        self.advance(sys, events, Some(keep_going));
        Ok(self.finish())
    }

    /// After acceptance: f(t + h, y_new) into `f_new` (the FSAL stage, or one
    /// evaluation that the next step then uses as its first stage), and the
    /// extra stages of the method's dense output when output needs them.
    fn finish_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        (t, h): (f64, f64),
        y: &[f64],
        y_new: &[f64],
        f_new: &mut [f64],
    ) -> Result<()> {
        match self.stepper.end_derivative() {
            Some(f) => f_new.copy_from_slice(f),
            None => {
                sys.rhs(t + h, y_new, f_new)?;
                self.stepper.count_evaluation();
            }
        }
        if self.needs_segment() {
            self.stepper.dense_stages(sys, (t, h), y, f_new)?;
        }
        Ok(())
    }

    /// The accepted step's polynomial into `current`: the method's own
    /// continuous extension, else cubic Hermite interpolation.
    fn build_segment(&mut self, (t, h): (f64, f64), y: &[f64], f0: &[f64], y_new: &[f64], f_new: &[f64]) {
        self.current.clear();
        match self.stepper.dense_tableau().and_then(|tab| tab.dense.as_ref()) {
            Some(d) => self.current.push_own(d, t, h, y, self.stepper.stages().all()),
            None => self.current.push_hermite(t, h, y, f0, y_new, f_new),
        }
    }

    fn emit_t_eval_at_start(&mut self, y0: &[f64]) {
        let Some(ts) = &self.opts.borrow().t_eval else { return };
        while self.next_eval < ts.len() && ts[self.next_eval] == self.t0 {
            self.out.sol.t.push(self.t0);
            self.out.sol.y.extend_from_slice(y0);
            self.next_eval += 1;
        }
    }

    /// Output the requested times up to t_end from the current segment.
    fn emit_t_eval(&mut self, t_end: f64, y_new: &[f64], at_t1: bool) {
        let Some(ts) = &self.opts.borrow().t_eval else { return };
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
}
