//! Step doubling (Richardson): the error estimate of any stepper, from one
//! step of h against two of h/2.

use crate::error::Result;
use crate::integrate::steppers::{Counters, ErrorEstimate, Stages, Stepper};
use crate::integrate::system::OdeSystem;

/// A stepper with step doubling's error estimate: the two half steps are the
/// solution (their error is estimated as (y_half - y_full) / (2^p - 1)), and
/// with `extrapolate` the extrapolated, order p + 1 value is.
#[derive(Debug, Clone)]
pub struct StepDoubling<K> {
    /// The stepper of the full steps, and that of the half steps.
    full: K,
    half: K,
    extrapolate: bool,
    /// The full step's value, and the midpoint of the half steps.
    big: Vec<f64>,
    mid: Vec<f64>,
    /// The error estimate of `trial` (which has no caller's array for it).
    err: Vec<f64>,
}

impl<K: Stepper + Clone> StepDoubling<K> {
    /// `stepper` for a state of `n` values.
    pub fn new(stepper: K, n: usize, extrapolate: bool) -> Self {
        let half = stepper.clone();
        StepDoubling { full: stepper, half, extrapolate, big: vec![0.0; n], mid: vec![0.0; n], err: vec![0.0; n] }
    }
}

impl<K: Stepper> StepDoubling<K> {
    fn doubled<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        (t, h): (f64, f64),
        y: &[f64],
        y_new: &mut [f64],
        err: &mut [f64],
    ) -> Result<()> {
        self.full.trial(sys, t, h, y, &mut self.big)?;
        // two half steps from the same first stage (supplied to both)
        self.half.step(sys, t, 0.5 * h, y, &mut self.mid)?;
        self.half.step(sys, t + 0.5 * h, 0.5 * h, &self.mid, y_new)?;
        self.half.reset();
        let denom = 2f64.powi(self.full.order() as i32) - 1.0;
        for ((e, yn), big) in err.iter_mut().zip(y_new.iter_mut()).zip(&self.big) {
            *e = (*yn - big) / denom;
            if self.extrapolate {
                *yn += *e;
            }
        }
        Ok(())
    }
}

impl<K: Stepper> Stepper for StepDoubling<K> {
    fn order(&self) -> usize {
        self.full.order()
    }

    /// No stage is handed on, so a trial step is this step.
    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        let mut err = std::mem::take(&mut self.err);
        let done = self.doubled(sys, (t, h), y, y_new, &mut err);
        self.err = err;
        done
    }

    /// The full steps' stages (the half steps' are the wrapper's own business).
    fn stages(&self) -> &Stages {
        self.full.stages()
    }

    fn stages_mut(&mut self) -> &mut Stages {
        self.full.stages_mut()
    }

    fn set_first_stage(&mut self, f: &[f64]) {
        self.full.set_first_stage(f);
        self.half.set_first_stage(f);
    }

    fn reset(&mut self) {
        self.full.reset();
        self.half.reset();
    }

    fn nfev(&self) -> u64 {
        self.full.nfev() + self.half.nfev()
    }

    fn count_evaluation(&mut self) {
        self.full.count_evaluation();
    }

    fn counters(&self) -> Counters {
        self.full.counters() + self.half.counters()
    }

    fn error_estimate(&self) -> ErrorEstimate {
        ErrorEstimate::One
    }

    /// The estimate is of the error of the order-p half steps: order p + 1.
    fn error_order(&self) -> usize {
        self.full.order() + 1
    }

    fn trial_with_error<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        step: (f64, f64),
        y: &[f64],
        y_new: &mut [f64],
        errors: [&mut [f64]; 2],
    ) -> Result<()> {
        let [err, _] = errors;
        self.doubled(sys, step, y, y_new, err)
    }
}
