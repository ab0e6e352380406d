//! Adaptive step-size control for every method: embedded pairs, Hairer's
//! combined estimator for DOP853, and step doubling (Richardson) for methods
//! without an embedded pair; a PI controller (Gustafsson; Hairer's dopri5.f
//! constants by default), Hairer's starting step, dense output, events.
//!
//! The loop follows Hairer's DOPRI5 code (Hairer, Norsett, Wanner, Solving
//! ODEs I, sec. II.4 and the code dopri5.f): with its default constants it
//! reproduces that code's step counts.
//!
//! Its parts (private modules, their types re-exported here): `run` the loop
//! ([`AdaptiveRun`]: one accepted step at a time, accept or reject, output,
//! limits); `step_size` the step-size controllers
//! ([`StepSizeController`], [`PiController`]); `estimate` the error norms;
//! `doubling` step doubling around any stepper ([`StepDoubling`]); `start`
//! the starting step; `events` the event functions and their roots ([`Events`]).

mod doubling;
mod estimate;
mod events;
mod run;
mod start;
mod step_size;

pub use doubling::StepDoubling;
pub use events::{Events, LinearEvent, LinearEvents, NoEvents};
pub use run::AdaptiveRun;
pub use step_size::{PiController, PiState, StepSizeController};

use crate::error::{CoreError, Result};
use crate::integrate::dense::DenseSegments;
use crate::integrate::driver::Solution;
use crate::integrate::steppers::{ErrorEstimate, Stepper};
use crate::integrate::system::OdeSystem;
use std::borrow::Borrow;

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

/// "auto", "doubling" or "doubling-extrapolate".
impl std::str::FromStr for Estimator {
    type Err = CoreError;

    fn from_str(name: &str) -> Result<Estimator> {
        match name {
            "auto" => Ok(Estimator::Auto),
            "doubling" => Ok(Estimator::StepDoubling { extrapolate: false }),
            "doubling-extrapolate" => Ok(Estimator::StepDoubling { extrapolate: true }),
            other => Err(CoreError::invalid(
                "error_estimate",
                format!("'{other}' is not one of 'auto', 'doubling', 'doubling-extrapolate'"),
            )),
        }
    }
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
    pub controller: PiController,
    pub estimator: Estimator,
    /// Output times (else every accepted step).
    pub t_eval: Option<Vec<f64>>,
    /// Keep every step's polynomial for `sol(t)`.
    pub dense_output: bool,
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
            controller: PiController::HAIRER_DOPRI5,
            estimator: Estimator::Auto,
            t_eval: None,
            dense_output: false,
            max_output_bytes: crate::integrate::driver::DEFAULT_MAX_OUTPUT_BYTES,
        }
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

/// Integrate adaptively from t0 to t1 with `stepper` (made for `sys.dim()`
/// values; see [`crate::with_stepper!`]). Its own error estimate is used
/// unless step doubling is asked for or it has none.
pub fn integrate_adaptive<K: Stepper + Clone, S: OdeSystem + ?Sized, E: Events + ?Sized>(
    stepper: K,
    sys: &mut S,
    span: (f64, f64),
    y0: &[f64],
    opts: &AdaptiveOptions,
    events: &mut E,
    keep_going: &mut dyn FnMut(f64) -> bool,
) -> Result<AdaptiveSolution> {
    let sizes = (sys.dim(), events.count());
    // made and run in place: a short run's cost is mostly fixed, moves of the run's state included
    match checked_doubling(&stepper, sizes.0, span, y0, opts, true)? {
        Some(extrapolate) => {
            let doubled = (StepDoubling::new(stepper, sizes.0, extrapolate), true);
            AdaptiveRun::new(doubled, span, opts, sizes, true).run(sys, y0, events, keep_going)
        }
        None => AdaptiveRun::new((stepper, false), span, opts, sizes, true).run(sys, y0, events, keep_going),
    }
}

/// An adaptive run, started: with the stepper's own error estimate, or with
/// step doubling around it.
pub enum StartedRun<K, O> {
    Own(AdaptiveRun<K, O>),
    Doubled(AdaptiveRun<StepDoubling<K>, O>),
}

/// Check the arguments and start an adaptive run from (t0, y0) towards t1,
/// to be advanced with [`AdaptiveRun::step`]: the checks and the choice of
/// error estimate of [`integrate_adaptive`]. `record`: whether the accepted
/// steps are kept in the solution (a run that records nothing is not held
/// to the output limit).
pub fn start_adaptive<K: Stepper + Clone, S: OdeSystem + ?Sized, E: Events + ?Sized, O: Borrow<AdaptiveOptions>>(
    stepper: K,
    sys: &mut S,
    span: (f64, f64),
    y0: &[f64],
    opts: O,
    events: &mut E,
    record: bool,
) -> Result<StartedRun<K, O>> {
    let sizes = (sys.dim(), events.count());
    Ok(match checked_doubling(&stepper, sizes.0, span, y0, opts.borrow(), record)? {
        Some(extrapolate) => {
            let doubled = (StepDoubling::new(stepper, sizes.0, extrapolate), true);
            let mut run = AdaptiveRun::new(doubled, span, opts, sizes, record);
            run.begin(sys, y0, events)?;
            StartedRun::Doubled(run)
        }
        None => {
            let mut run = AdaptiveRun::new((stepper, false), span, opts, sizes, record);
            run.begin(sys, y0, events)?;
            StartedRun::Own(run)
        }
    })
}

/// The arguments checked; then whether the run needs step doubling, and
/// with extrapolation (None: the stepper's own error estimate).
fn checked_doubling<K: Stepper>(
    stepper: &K,
    n: usize,
    (t0, t1): (f64, f64),
    y0: &[f64],
    opts: &AdaptiveOptions,
    record: bool,
) -> Result<Option<bool>> {
    validate(n, t0, t1, y0, opts)?;
    if record {
        check_known_output(n, t0, t1, opts)?;
    }
    Ok(match opts.estimator {
        Estimator::StepDoubling { extrapolate } => Some(extrapolate),
        Estimator::Auto => (stepper.error_estimate() == ErrorEstimate::None).then_some(false),
    })
}

fn validate(n: usize, t0: f64, t1: f64, y0: &[f64], o: &AdaptiveOptions) -> Result<()> {
    if y0.len() != n {
        return Err(CoreError::invalid("y0", format!("has {} components but the system has dimension {n}", y0.len())));
    }
    crate::integrate::driver::validate_span(t0, t1, y0)?;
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
        crate::integrate::driver::validate_t_eval(ts, (t0, t1), 1e-12)?;
    }
    Ok(())
}

/// The ways to record less in an adaptive run.
pub(crate) const ADAPTIVE_REMEDIES: &str = "record fewer points with t_eval (only the end: t_eval=[t1]), leave out \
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
        return Err(crate::integrate::driver::output_too_large(bytes, o.max_output_bytes, &what, ADAPTIVE_REMEDIES));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::steppers::TableauStepper;
    use crate::methods::registry::find;
    use crate::methods::tableau::Tableau;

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
        let tab = Tableau::from_spec(find("DOPRI5").unwrap());
        let opts = AdaptiveOptions { rtol: 1e-7, atol: vec![1e-7], first_step: Some(1e-4), ..Default::default() };
        let s = integrate_adaptive(
            TableauStepper::new(&tab, 4),
            &mut Arenstorf,
            (0.0, PERIOD),
            &Y0,
            &opts,
            &mut NoEvents,
            &mut |_| true,
        )
        .unwrap();
        assert_eq!((s.sol.nfev + 1, s.sol.nsteps, s.naccept, s.nreject), (1430, 238, 217, 21), "{}", s.sol.message);
        let y = &s.sol.y[s.sol.y.len() - 4..];
        // dopri5.f's final state for this run
        let reference = [9.940021704030663e-01, 9.040891036151961e-06, 1.459758305600828e-03, -2.001245515834718e+00];
        for (a, b) in y.iter().zip(reference) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
    }

    /// A run stepped from outside, recording nothing, takes the steps of the
    /// whole run and builds, when asked, each step's polynomial as the whole
    /// run's dense output has it (DOP853: its own extension, with extra
    /// stages; RK4 by step doubling: cubic Hermite).
    #[test]
    fn a_run_stepped_from_outside_takes_the_whole_runs_steps() {
        for name in ["DOP853", "RK4", "DOPRI5"] {
            let tab = Tableau::from_spec(find(name).unwrap());
            let opts = AdaptiveOptions { rtol: 1e-8, atol: vec![1e-8], dense_output: true, ..Default::default() };
            let (span, stepper) = ((0.0, PERIOD), TableauStepper::new(&tab, 4));
            let whole =
                integrate_adaptive(stepper.clone(), &mut Arenstorf, span, &Y0, &opts, &mut NoEvents, &mut |_| true)
                    .unwrap();
            match start_adaptive(stepper, &mut Arenstorf, span, &Y0, &opts, &mut NoEvents, false).unwrap() {
                StartedRun::Own(run) => check_steps(run, &whole),
                StartedRun::Doubled(run) => {
                    assert_eq!(name, "RK4", "only RK4 has no embedded pair");
                    check_steps(run, &whole)
                }
            }
        }
    }

    fn check_steps<K: Stepper>(mut run: AdaptiveRun<K, &AdaptiveOptions>, whole: &AdaptiveSolution) {
        let (n, dense) = (4, whole.dense.as_ref().unwrap());
        let mut i = 0;
        let mut going = true;
        while going {
            going = run.step(&mut Arenstorf, &mut NoEvents);
            i += 1;
            assert_eq!(run.t(), whole.sol.t[i]);
            assert_eq!(run.y(), &whole.sol.y[i * n..(i + 1) * n]);
            let (t_old, h) = run.last_step();
            assert_eq!(t_old, whole.sol.t[i - 1]);
            let seg = run.segment(&mut Arenstorf).unwrap().unwrap();
            let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
            for frac in [0.25, 0.5, 0.9] {
                seg.eval_segment(0, t_old + frac * h, &mut a);
                dense.eval_segment(i - 1, t_old + frac * h, &mut b);
                assert_eq!(a, b);
            }
        }
        assert_eq!(i, whole.sol.t.len() - 1);
        assert!(run.solution().sol.t.len() <= 1, "nothing beyond the start is recorded");
        let done = run.finish();
        assert_eq!((done.sol.status, done.naccept, done.nreject), (whole.sol.status, whole.naccept, whole.nreject));
        assert_eq!(done.sol.nfev, whole.sol.nfev, "the polynomials' extra stages are made once either way");
    }
}
