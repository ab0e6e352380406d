//! The adaptive loop: trial step, accept or reject, output, limits.

use super::estimate::Tolerances;
use super::events::EventTracker;
use super::start::initial_step;
use super::step_size::StepSizeController;
use super::{AdaptiveOptions, AdaptiveSolution, Events, ADAPTIVE_REMEDIES};
use crate::error::{CoreError, Result};
use crate::integrate::dense::DenseSegments;
use crate::integrate::driver::{Solution, Status};
use crate::integrate::steppers::Stepper;
use crate::integrate::system::OdeSystem;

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

/// The state of one adaptive run of stepper K.
pub(super) struct Loop<'a, K> {
    stepper: K,
    opts: &'a AdaptiveOptions,
    n: usize,
    t0: f64,
    t1: f64,
    dir: f64,
    tol: Tolerances,
    hmax: f64,
    out: AdaptiveSolution,
    /// The current step's polynomial (for t_eval and events), and all of them.
    current: DenseSegments,
    next_eval: usize,
    events: EventTracker,
}

impl<'a, K: Stepper> Loop<'a, K> {
    /// `step_doubling`: whether `stepper` is a [`super::StepDoubling`] (reported in the solution).
    pub fn new(
        stepper: K,
        step_doubling: bool,
        (t0, t1): (f64, f64),
        opts: &'a AdaptiveOptions,
        n: usize,
        n_events: usize,
    ) -> Self {
        let degree = stepper.dense_tableau().and_then(|t| t.dense.as_ref()).map_or(3, |d| d.degree);
        let atol = if opts.atol.len() == 1 { vec![opts.atol[0]; n] } else { opts.atol.clone() };
        Loop {
            stepper,
            opts,
            n,
            t0,
            t1,
            dir: (t1 - t0).signum(),
            tol: Tolerances { rtol: opts.rtol, atol },
            hmax: opts.max_step.min((t1 - t0).abs()),
            out: AdaptiveSolution {
                sol: Solution::new(n, t0),
                naccept: 0,
                nreject: 0,
                dense: opts.dense_output.then(|| DenseSegments::new(n, degree)),
                t_events: vec![],
                y_events: vec![],
                step_doubling,
            },
            current: DenseSegments::new(n, degree),
            next_eval: 0,
            events: EventTracker::new(n_events),
        }
    }

    /// Whether the steps' polynomials are needed (dense output, t_eval, events).
    fn needs_segment(&self) -> bool {
        self.opts.dense_output || self.opts.t_eval.is_some() || self.events.count() > 0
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

    pub fn run<S: OdeSystem + ?Sized, E: Events + ?Sized>(
        mut self,
        sys: &mut S,
        y0: &[f64],
        events: &mut E,
        keep_going: &mut dyn FnMut() -> bool,
    ) -> Result<AdaptiveSolution> {
        let (n, opts) = (self.n, self.opts);
        // the loop's work arrays, in one allocation (a short run's fixed
        // cost is mostly its allocations)
        let mut work = vec![0.0; 6 * n];
        let [mut y, mut y_new, err, err3, mut f0, mut f_new] = split_work(&mut work, n);
        y.copy_from_slice(y0);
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
        self.events.start(events, self.t0, y)?;
        let error_order = self.stepper.error_order();
        let mut h = match opts.first_step {
            Some(h) => h.min(self.hmax),
            None => {
                // y_new, err and err3 are not in use yet: the probe's scratch
                let scratch = [&mut *y_new, &mut *err, &mut *err3];
                let tol = (self.tol.rtol, &self.tol.atol[..]);
                match initial_step(sys, self.t0, (y, f0), scratch, self.dir, error_order, tol, self.hmax, &mut nfev) {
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
        let mut last = false;
        let mut controller = opts.controller.start(error_order);
        let mut nonfinite_note = String::new();
        self.stepper.set_first_stage(f0);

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
            if let Err(e) = self.stepper.trial_with_error(sys, (t, h), y, y_new, [&mut *err, &mut *err3]) {
                self.fail_with(t, e);
                break;
            }
            let err_norm = self.tol.scaled_error(self.stepper.error_estimate(), err, err3, y, y_new);
            let finite = err_norm.is_finite() && y_new.iter().all(|x| x.is_finite());
            if !(finite && err_norm <= 1.0) {
                // rejected: shrink and retry (a non-finite trial shrinks maximally)
                if !finite {
                    nonfinite_note = format!(
                        " (trial steps from there gave non-finite values: the solution may blow up near t = {t})"
                    );
                }
                h *= controller.rejected(finite.then_some(err_norm));
                last = false;
                self.out.nreject += 1;
                self.stepper.set_first_stage(f0);
                continue;
            }
            // accepted: the next step from this error and the previous one
            let factor = controller.accepted(err_norm);
            self.out.naccept += 1;
            let t_new = if last { self.t1 } else { t + h };
            if let Err(e) = self.finish_step(sys, (t, h), y, y_new, f_new) {
                self.fail_with(t, e);
                break;
            }
            if self.needs_segment() {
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
            self.stepper.set_first_stage(f0);
            t = t_new;
            if stop_at.is_none() && !last && self.output_bytes() > opts.max_output_bytes {
                let bytes = self.output_bytes() as f64;
                let e = crate::integrate::driver::output_too_large(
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
                self.out.sol.message = crate::integrate::driver::FINISHED.to_string();
                self.out.sol.t_stop = self.t1;
                break;
            }
            h = (h.abs() * factor).min(self.hmax) * self.dir;
            if self.out.naccept.is_multiple_of(1024) && !keep_going() {
                self.out.sol.status = Status::Interrupted;
                self.out.sol.message = crate::integrate::driver::interrupted_message(t);
                self.out.sol.t_stop = t;
                break;
            }
        }
        self.out.sol.nfev = nfev + self.stepper.nfev();
        self.out.sol.counters = self.stepper.counters();
        let events = std::mem::replace(&mut self.events, EventTracker::new(0));
        (self.out.t_events, self.out.y_events) = (events.t_events, events.y_events);
        Ok(self.out)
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
}
