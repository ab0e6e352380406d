//! The fixed-step driver: from t0 to t1 with step h, the last step shortened
//! to land on t1, output at every step or only at requested times.
//!
//! The step points are t0 + k h (computed from k, not accumulated). Requested
//! output times that fall between step points are inserted as extra step
//! boundaries, so every output is a value of the method itself (no
//! interpolation), and the uniform grid is otherwise kept.

use crate::error::{CoreError, Result};
use crate::integrate::steppers::{Counters, Stepper};
use crate::integrate::system::OdeSystem;

/// What the integration records.
#[derive(Debug, Clone)]
pub enum Output {
    /// t0 and the end of every step.
    EveryStep,
    /// Only these times (inside the span, in the direction of integration).
    At(Vec<f64>),
}

/// The message of a run that reached the end of its span (SciPy's).
pub const FINISHED: &str = "The solver successfully reached the end of the integration interval.";

/// The message of a run stopped by an interrupt at t (both drivers, and batches of closed loops).
pub fn interrupted_message(t: f64) -> String {
    format!("interrupted at t = {t}")
}

/// How a run ended (SciPy's convention: 0 reached the end, -1 failed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Finished = 0,
    /// A terminal event stopped the run.
    Event = 1,
    Failed = -1,
    Interrupted = -2,
}

#[derive(Debug, Clone)]
pub struct Solution {
    pub n: usize,
    pub t: Vec<f64>,
    /// Recorded states, time-major: `y[k*n .. (k+1)*n]` is the state at `t[k]`.
    pub y: Vec<f64>,
    pub nfev: u64,
    pub nsteps: u64,
    pub status: Status,
    pub message: String,
    /// Where a failed run stopped (the last finite state's time).
    pub t_stop: f64,
    /// Why a failed run stopped, when the right-hand side itself failed.
    pub error: Option<CoreError>,
    /// Second-derivative evaluations, nonlinear-mean fallbacks.
    pub counters: Counters,
}

impl Solution {
    pub fn new(n: usize, t0: f64) -> Solution {
        Solution {
            n,
            t: vec![],
            y: vec![],
            nfev: 0,
            nsteps: 0,
            status: Status::Finished,
            message: String::new(),
            t_stop: t0,
            error: None,
            counters: Counters::default(),
        }
    }
}

/// The options of a fixed-step run.
#[derive(Debug, Clone)]
pub struct FixedOptions {
    pub h: f64,
    pub output: Output,
    /// The largest output (recorded times and states, 8 bytes a value) a run
    /// may make; a run that would record more is refused before its first step.
    pub max_output_bytes: u64,
}

impl FixedOptions {
    pub fn new(h: f64, output: Output) -> Self {
        FixedOptions { h, output, max_output_bytes: DEFAULT_MAX_OUTPUT_BYTES }
    }
}

/// The default output limit of both drivers and of closed-loop runs: 4 GiB,
/// so that a mistaken step size is refused with a message instead of
/// exhausting the memory (an allocation failure aborts the process).
pub const DEFAULT_MAX_OUTPUT_BYTES: u64 = 4 << 30;

/// A size in bytes for a message (GiB, MiB or KiB with 3 digits).
pub fn format_bytes(bytes: f64) -> String {
    const UNITS: [(&str, f64); 4] = [("GiB", 1073741824.0), ("MiB", 1048576.0), ("KiB", 1024.0), ("bytes", 1.0)];
    let (unit, size) = UNITS.iter().find(|(_, s)| bytes >= *s).copied().unwrap_or(("bytes", 1.0));
    if unit == "bytes" {
        format!("{bytes} bytes")
    } else {
        format!("{:.3} {unit}", bytes / size)
    }
}

/// The refusal of a run whose output would exceed the limit: the size, and
/// the ways to make it smaller (`what` says how many values are recorded).
pub fn output_too_large(bytes: f64, limit: u64, what: &str, remedies: &str) -> CoreError {
    CoreError::invalid(
        "output",
        format!(
            "{what} need {} of memory, above the limit of {} (max_output_bytes, or the environment variable \
             RKARM_MAX_OUTPUT_BYTES); {remedies}, or raise the limit",
            format_bytes(bytes),
            format_bytes(limit as f64)
        ),
    )
}

/// The ways to record less in a fixed-step run.
const FIXED_REMEDIES: &str = "record fewer points with t_eval (only the end: t_eval=[t1]), or take a larger step h";

/// Relative tolerance (in units of h) below which two times are the same point.
pub(crate) const SAME_POINT: f64 = 1e-9;

/// The span must be finite and of positive length, the initial state finite.
/// Shared by both drivers.
pub(crate) fn validate_span(t0: f64, t1: f64, y0: &[f64]) -> Result<()> {
    if !t0.is_finite() || !t1.is_finite() {
        return Err(CoreError::invalid("t_span", format!("must be finite, got ({t0}, {t1})")));
    }
    if t1 == t0 {
        return Err(CoreError::invalid(
            "t_span",
            format!("t0 and t1 are equal ({t0}); give an interval of positive length"),
        ));
    }
    if let Some(i) = y0.iter().position(|x| !x.is_finite()) {
        return Err(CoreError::invalid(
            "y0",
            format!("component {i} is {}; every initial value must be finite", y0[i]),
        ));
    }
    Ok(())
}

/// The grid of [`integrate_fixed`]: `steps` steps of h from t0, the last
/// one ending on t1 (snapped to it when t1 is on the grid to rounding).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedGrid {
    t0: f64,
    t1: f64,
    /// h with the direction of integration.
    hs: f64,
    pub steps: u64,
}

impl FixedGrid {
    pub fn new(t0: f64, t1: f64, h: f64) -> FixedGrid {
        let ratio = (t1 - t0).abs() / h;
        let steps = if (ratio - ratio.round()).abs() <= SAME_POINT * ratio.max(1.0) {
            ratio.round() as u64
        } else {
            ratio.ceil() as u64
        };
        // a step longer than the span is one step, shortened to land on t1
        // (rounding the ratio would otherwise make it none)
        let steps = steps.max(1);
        FixedGrid { t0, t1, hs: h * (t1 - t0).signum(), steps }
    }

    /// Grid point k (t1 from `steps` on).
    #[inline]
    pub fn at(&self, k: u64) -> f64 {
        if k >= self.steps {
            self.t1
        } else {
            self.t0 + (k as f64) * self.hs
        }
    }
}

pub(crate) fn validate(t0: f64, t1: f64, h: f64, y0: &[f64], output: &Output) -> Result<()> {
    validate_span(t0, t1, y0)?;
    if !(h.is_finite() && h > 0.0) {
        return Err(CoreError::invalid("h", format!("must be a positive finite step, got {h}")));
    }
    if let Output::At(ts) = output {
        validate_t_eval(ts, (t0, t1), SAME_POINT)?;
    }
    let t_max = t0.abs().max(t1.abs());
    if h <= 4.0 * f64::EPSILON * t_max {
        // t + h would round to t (or nearly): the steps would not advance time
        return Err(CoreError::invalid(
            "h",
            format!(
                "{h} is below the resolution of the times near t = {t_max} (about {:.3e}); take a larger step \
                 or shift t_span towards 0",
                f64::EPSILON * t_max
            ),
        ));
    }
    let steps = (t1 - t0).abs() / h;
    if steps > 1e12 {
        return Err(CoreError::invalid(
            "h",
            format!("{h} needs {steps:.3e} steps over the span; choose a larger step"),
        ));
    }
    Ok(())
}

/// Refuse a run whose records (t and the state at each output point) would
/// need more than `max_output_bytes`, before its first step.
fn check_output_size(grid: &FixedGrid, n: usize, output: &Output, max_output_bytes: u64) -> Result<()> {
    let points = match output {
        Output::EveryStep => grid.steps as f64 + 1.0,
        Output::At(ts) => ts.len() as f64,
    };
    let bytes = points * (n as f64 + 1.0) * 8.0;
    if bytes > max_output_bytes as f64 {
        let what = format!("{points:.4e} recorded points of {} values (t and the state)", n + 1);
        return Err(output_too_large(bytes, max_output_bytes, &what, FIXED_REMEDIES));
    }
    Ok(())
}

/// Requested output times must lie in the span (to `slack` of its length) and
/// be sorted in the direction of integration. Shared by both drivers.
pub(crate) fn validate_t_eval(ts: &[f64], (t0, t1): (f64, f64), slack: f64) -> Result<()> {
    let dir = (t1 - t0).signum();
    let span = (t1 - t0).abs();
    for (i, &t) in ts.iter().enumerate() {
        if !t.is_finite() || (t - t0) * dir < -slack * span || (t - t1) * dir > slack * span {
            return Err(CoreError::invalid("t_eval", format!("t_eval[{i}] = {t} lies outside t_span ({t0}, {t1})")));
        }
        if i > 0 && (t - ts[i - 1]) * dir < 0.0 {
            return Err(CoreError::invalid(
                "t_eval",
                format!(
                    "must be sorted in the direction of integration; t_eval[{}] = {} comes after t_eval[{i}] = {t}",
                    i - 1,
                    ts[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// A fixed-step run in progress, one step at a time: the grid of
/// `FixedGrid` with the requested times that fall between its points
/// inserted as step ends, the stepper, and the check that a step stayed
/// finite. [`integrate_fixed`] records it into a [`Solution`]; a pack of
/// closed loops (`control::packs`) into its metrics.
pub struct FixedRun<K> {
    stepper: K,
    grid: FixedGrid,
    dir: f64,
    /// Two times closer than this are the same point.
    same: f64,
    targets: Vec<f64>,
    /// The requested times at t0 (indices into the targets).
    at_start: std::ops::Range<usize>,
    next_target: usize,
    y: Vec<f64>,
    y_new: Vec<f64>,
    t: f64,
    /// Grid points reached.
    k: u64,
    nsteps: u64,
}

/// What [`FixedRun::run`] tells before and after each step (both nothing by
/// default). A trait rather than closures: its methods, always inlined,
/// are compiled into a pack's kernel for its instruction set, where a
/// closure would be a function of its own compiled without them.
pub trait StepWatch<S: ?Sized> {
    /// Before step k, from (t, y).
    #[inline(always)]
    fn before(&mut self, _sys: &mut S, _k: u64, _t: f64, _y: &[f64]) {}

    /// After a step, at (t, y), with the requested times it reached.
    #[inline(always)]
    fn after(&mut self, _targets: &[f64], _t: f64, _y: &[f64]) {}
}

/// How [`FixedRun::run`] ended (at [`FixedRun::t`]; a failure at the start of the failed step).
pub enum Ended {
    Finished,
    Interrupted,
    Failed(StepFailure),
}

/// Why a step of a [`FixedRun`] failed: the right-hand side's error, or a
/// non-finite state (the message says where).
pub struct StepFailure {
    pub message: String,
    pub error: Option<CoreError>,
}

impl<K: Stepper> FixedRun<K> {
    /// A run from (t0, y0) to t1, stepping `stepper` with h; `targets`
    /// (sorted in the direction of integration, in the span) are the times
    /// to land on. Refuses what [`integrate_fixed`] refuses.
    pub fn new(stepper: K, (t0, t1): (f64, f64), y0: &[f64], h: f64, targets: Vec<f64>) -> Result<FixedRun<K>> {
        validate(t0, t1, h, y0, &Output::EveryStep)?;
        validate_t_eval(&targets, (t0, t1), SAME_POINT)?;
        // two times closer than this are the same point; relative to the span
        // as well as to h, so that a step longer than the span does not merge
        // the output times inside it with t0 (on valid steps, h <= span, it is
        // SAME_POINT * h as ever)
        let same = SAME_POINT * h.min((t1 - t0).abs());
        let mut run = FixedRun {
            stepper,
            grid: FixedGrid::new(t0, t1, h),
            dir: (t1 - t0).signum(),
            same,
            targets,
            at_start: 0..0,
            next_target: 0,
            y: y0.to_vec(),
            y_new: vec![0.0; y0.len()],
            t: t0,
            k: 0,
            nsteps: 0,
        };
        run.pass_targets_at(t0);
        run.at_start = 0..run.next_target;
        Ok(run)
    }

    /// The requested times at t0 (indices into the targets): the state there is y0.
    pub fn targets_at_start(&self) -> std::ops::Range<usize> {
        self.at_start.clone()
    }

    fn pass_targets_at(&mut self, t: f64) {
        while self.targets.get(self.next_target).is_some_and(|&te| (te - t).abs() <= self.same) {
            self.next_target += 1;
        }
    }

    /// Whether the run reached t1.
    #[inline(always)]
    pub fn done(&self) -> bool {
        self.k >= self.grid.steps
    }

    /// One step: to the next grid point, or to a requested time before it.
    /// Returns the requested times reached (indices into the targets).
    #[inline(always)]
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
    ) -> std::result::Result<std::ops::Range<usize>, StepFailure> {
        let (t, t_grid) = (self.t, self.grid.at(self.k + 1));
        // a requested time strictly inside (t, t_grid) becomes the step's end
        let (t_end, on_grid, target_here) = match self.targets.get(self.next_target) {
            Some(&te) if (t_grid - te) * self.dir > self.same => (te, false, true),
            Some(&te) if (te - t_grid).abs() <= self.same => (t_grid, true, true),
            _ => (t_grid, true, false),
        };
        if let Err(e) = self.stepper.step(sys, t, t_end - t, &self.y, &mut self.y_new) {
            return Err(StepFailure { message: e.to_string(), error: Some(e) });
        }
        self.nsteps += 1;
        if !self.y_new.iter().fold(true, |ok, x| ok & x.is_finite()) {
            let i = self.y_new.iter().position(|x| !x.is_finite()).unwrap_or(0);
            let message = format!(
                "the solution became non-finite (component {i} = {}) in the step from t = {t} to t = {t_end}; the step size may be too large for this problem (stability), or the solution blows up",
                self.y_new[i]
            );
            return Err(StepFailure { message, error: None });
        }
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.t = t_end;
        if on_grid {
            self.k += 1;
        }
        let start = self.next_target;
        if target_here {
            self.next_target += 1;
            self.pass_targets_at(t_end);
        }
        Ok(start..self.next_target)
    }

    /// Step to t1, telling `watch` before and after each step, and asking
    /// `keep_going(t)` every 4096 steps (false: stop, interrupted). The one
    /// fixed-step loop: [`integrate_fixed`] records after each step, a pack
    /// of closed loops (`control::packs`) before each.
    #[inline(always)]
    pub fn run<S: OdeSystem + ?Sized, W: StepWatch<S>>(
        &mut self,
        sys: &mut S,
        keep_going: &mut dyn FnMut(f64) -> bool,
        watch: &mut W,
    ) -> Ended {
        while !self.done() {
            watch.before(sys, self.nsteps, self.t, &self.y);
            match self.step(sys) {
                Ok(reached) => watch.after(&self.targets[reached], self.t, &self.y),
                Err(failure) => return Ended::Failed(failure),
            }
            if self.nsteps.is_multiple_of(4096) && !keep_going(self.t) {
                return Ended::Interrupted;
            }
        }
        Ended::Finished
    }

    /// The time reached.
    #[inline(always)]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The state at [`FixedRun::t`].
    #[inline(always)]
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// Requested time i.
    pub fn target(&self, i: usize) -> f64 {
        self.targets[i]
    }

    /// Steps taken.
    #[inline(always)]
    pub fn nsteps(&self) -> u64 {
        self.nsteps
    }

    pub fn stepper(&self) -> &K {
        &self.stepper
    }
}

fn record(sol: &mut Solution, t: f64, y: &[f64]) {
    sol.t.push(t);
    sol.y.extend_from_slice(y);
}

/// What [`integrate_fixed`] records after each step: the state at every
/// step end (`every`) and at the requested times.
struct Recorder<'a> {
    sol: &'a mut Solution,
    every: bool,
}

impl<S: ?Sized> StepWatch<S> for Recorder<'_> {
    fn after(&mut self, targets: &[f64], t: f64, y: &[f64]) {
        if self.every {
            record(self.sol, t, y);
        }
        for &te in targets {
            record(self.sol, te, y);
        }
    }
}

/// Integrate with fixed steps of `stepper` (made for `sys.dim()` values; see
/// [`crate::with_stepper!`]). `keep_going` is polled every few thousand steps
/// with the time reached (for a progress bar; return false to interrupt, e.g.
/// on Ctrl-C); the partial solution is kept.
pub fn integrate_fixed<K: Stepper, S: OdeSystem + ?Sized>(
    stepper: K,
    sys: &mut S,
    (t0, t1): (f64, f64),
    y0: &[f64],
    opts: &FixedOptions,
    keep_going: &mut dyn FnMut(f64) -> bool,
) -> Result<Solution> {
    let (h, output) = (opts.h, &opts.output);
    let n = sys.dim();
    if y0.len() != n {
        return Err(CoreError::invalid("y0", format!("has {} components but the system has dimension {n}", y0.len())));
    }
    validate(t0, t1, h, y0, output)?;
    check_output_size(&FixedGrid::new(t0, t1, h), n, output, opts.max_output_bytes)?;
    let (every, targets) = match output {
        Output::EveryStep => (true, Vec::new()),
        Output::At(ts) => (false, ts.clone()),
    };
    let mut run = FixedRun::new(stepper, (t0, t1), y0, h, targets)?;
    let mut sol = Solution::new(n, t0);
    for i in run.targets_at_start() {
        record(&mut sol, run.target(i), y0);
    }
    if every {
        record(&mut sol, t0, y0);
    }
    let ended = run.run(sys, keep_going, &mut Recorder { sol: &mut sol, every });
    match ended {
        Ended::Finished => {
            sol.message = FINISHED.to_string();
            sol.t_stop = t1;
        }
        Ended::Interrupted => {
            sol.status = Status::Interrupted;
            sol.message = interrupted_message(run.t());
            sol.t_stop = run.t();
        }
        // keep what was computed; the caller decides how to report it
        Ended::Failed(failure) => {
            sol.status = Status::Failed;
            sol.message = failure.message;
            sol.t_stop = run.t();
            sol.error = failure.error;
        }
    }
    sol.nsteps = run.nsteps();
    sol.nfev = run.stepper().nfev();
    sol.counters = run.stepper().counters();
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::steppers::TableauStepper;
    use crate::integrate::system::LinearSystem;
    use crate::methods::registry::find;
    use crate::methods::tableau::Tableau;

    fn scheme(name: &str) -> Tableau {
        Tableau::from_spec(find(name).unwrap())
    }

    /// The stepper of a tableau for the scalar test problems.
    fn one(tab: &Tableau) -> TableauStepper<&Tableau> {
        TableauStepper::new(tab, 1)
    }

    fn decay() -> LinearSystem {
        LinearSystem::new(vec![-1.0], vec![0.0]).unwrap()
    }

    #[test]
    fn lands_on_t1_and_counts_evaluations() {
        let tab = scheme("RK4");
        let sol = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.3, Output::EveryStep),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(sol.t.len(), 5);
        assert_eq!(*sol.t.last().unwrap(), 1.0);
        assert!((sol.t[3] - 0.9).abs() < 1e-15);
        assert_eq!(sol.nsteps, 4);
        assert_eq!(sol.nfev, 16);
        assert!((sol.y[4] - (-1.0f64).exp()).abs() < 1e-4);
    }

    #[test]
    fn requested_times_are_method_values() {
        let tab = scheme("RK4");
        let every = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.1, Output::EveryStep),
            &mut |_| true,
        )
        .unwrap();
        let at = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.1, Output::At(vec![0.0, 0.3, 1.0])),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(at.t, vec![0.0, 0.3, 1.0]);
        assert_eq!(at.y[1], every.y[3]);
        assert_eq!(at.y[2], every.y[10]);
        let off = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.1, Output::At(vec![0.25])),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(off.nsteps, 11);
        assert!((off.y[0] - (-0.25f64).exp()).abs() < 1e-6);
    }

    #[test]
    fn fsal_saves_one_evaluation_per_step() {
        let tab = scheme("DOPRI5");
        assert!(tab.fsal);
        let sol = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.1, Output::EveryStep),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(sol.nfev, 7 + 9 * 6);
    }

    #[test]
    fn backward_integration_and_bad_arguments() {
        let tab = scheme("RK4");
        let sol = integrate_fixed(
            one(&tab),
            &mut decay(),
            (1.0, 0.0),
            &[1.0],
            &FixedOptions::new(0.01, Output::EveryStep),
            &mut |_| true,
        )
        .unwrap();
        assert!((sol.y.last().unwrap() - 1f64.exp()).abs() < 1e-9);
        for (t0, t1, h, y0) in [
            (0.0, 0.0, 0.1, 1.0),
            (0.0, 1.0, 0.0, 1.0),
            (0.0, 1.0, -1.0, 1.0),
            (0.0, f64::NAN, 0.1, 1.0),
            (0.0, 1.0, 0.1, f64::INFINITY),
        ] {
            assert!(integrate_fixed(
                one(&tab),
                &mut decay(),
                (t0, t1),
                &[y0],
                &FixedOptions::new(h, Output::EveryStep),
                &mut |_| true
            )
            .is_err());
        }
    }

    #[test]
    fn a_step_longer_than_the_span_is_one_step_landing_on_t1() {
        let tab = scheme("RK4");
        for (span, h) in [((0.0, 1.0), 1e9), ((1.0, 0.0), 1e9), ((0.0, 1.0), 1.0), ((0.0, 1e-12), 1.0)] {
            let sol = integrate_fixed(
                one(&tab),
                &mut decay(),
                span,
                &[1.0],
                &FixedOptions::new(h, Output::EveryStep),
                &mut |_| true,
            )
            .unwrap();
            assert_eq!(sol.nsteps, 1);
            assert_eq!(sol.t, vec![span.0, span.1]);
            assert!(sol.y[1] != 1.0);
        }
        let at = integrate_fixed(
            one(&tab),
            &mut decay(),
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(1e9, Output::At(vec![0.5, 1.0])),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(at.nsteps, 2);
        assert!((at.y[0] - (-0.5f64).exp()).abs() < 1e-2 && (at.y[1] - (-1.0f64).exp()).abs() < 1e-2);
    }

    #[test]
    fn a_fixed_run_refuses_what_integrate_fixed_refuses_and_knows_its_start_targets() {
        let tab = scheme("RK4");
        for (h, targets) in [(0.0, vec![]), (f64::NAN, vec![]), (0.1, vec![2.0]), (0.1, vec![0.5, 0.2])] {
            assert!(FixedRun::new(one(&tab), (0.0, 1.0), &[1.0], h, targets).is_err());
        }
        let mut run = FixedRun::new(one(&tab), (0.0, 1.0), &[1.0], 0.1, vec![0.0, 0.0, 0.35]).unwrap();
        assert_eq!(run.targets_at_start(), 0..2);
        let reached: Vec<_> =
            std::iter::from_fn(|| (!run.done()).then(|| run.step(&mut decay()).ok().unwrap())).collect();
        // the target inside (0.3, 0.4) is a step's end: 10 grid steps and one more
        assert_eq!((run.nsteps(), run.t()), (11, 1.0));
        assert_eq!(reached[3], 2..3);
        assert!(reached.iter().enumerate().all(|(i, r)| i == 3 || r.is_empty()));
    }

    #[test]
    fn an_output_above_the_limit_is_refused_before_the_first_step() {
        let tab = scheme("RK4");
        let mut opts = FixedOptions::new(1e-3, Output::EveryStep);
        opts.max_output_bytes = 1000;
        let e = integrate_fixed(one(&tab), &mut decay(), (0.0, 1.0), &[1.0], &opts, &mut |_| true).unwrap_err();
        assert!(e.to_string().starts_with("output: ") && e.to_string().contains("t_eval"), "{e}");
        opts.output = Output::At(vec![1.0]);
        assert!(integrate_fixed(one(&tab), &mut decay(), (0.0, 1.0), &[1.0], &opts, &mut |_| true).is_ok());
    }

    #[test]
    fn blow_up_stops_with_status_and_keeps_the_steps() {
        let tab = scheme("Euler");
        let mut sys = LinearSystem::new(vec![1e300], vec![0.0]).unwrap();
        let sol = integrate_fixed(
            one(&tab),
            &mut sys,
            (0.0, 1.0),
            &[1.0],
            &FixedOptions::new(0.1, Output::EveryStep),
            &mut |_| true,
        )
        .unwrap();
        assert_eq!(sol.status, Status::Failed);
        assert!(sol.t.len() >= 2);
        assert!(sol.y.iter().all(|x| x.is_finite()));
    }
}
