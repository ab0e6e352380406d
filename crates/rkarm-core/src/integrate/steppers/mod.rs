//! One step of any method family: the [`Stepper`] trait, its three
//! implementations ([`TableauStepper`] for Butcher tableaux, [`MeanStepper`]
//! for RK4 on nonlinear means, [`LimitingStepper`] for the limiting
//! formulas), and [`Scheme`], a method of any family in floating point.
//!
//! The drivers are generic over the stepper (static dispatch: the step is
//! inlined into the loop); [`crate::with_stepper!`] makes the stepper of a scheme
//! once, at the driver's entry. A family's own options (the limiting
//! formulas' y'' source) are its stepper's constructor arguments, so the
//! drivers never see them.

mod limiting;
mod mean;
mod stages;
pub(crate) mod sums;
mod tableau;

pub use limiting::{LimitingStepper, SecondDerivative};
pub use mean::MeanStepper;
pub use stages::Stages;
pub use tableau::TableauStepper;

use crate::error::{CoreError, Result};
use crate::integrate::system::OdeSystem;
use crate::methods::special::limiting::LimitingScheme;
use crate::methods::special::means::MeanScheme;
use crate::methods::tableau::Tableau;

/// A method of any family, in floating point.
#[derive(Debug, Clone)]
pub enum Scheme {
    Tableau(Tableau),
    Mean(MeanScheme),
    Limiting(LimitingScheme),
}

impl Scheme {
    pub fn order(&self) -> usize {
        match self {
            Scheme::Tableau(t) => t.order,
            Scheme::Mean(m) => m.order,
            Scheme::Limiting(l) => l.order,
        }
    }

    pub fn tableau(&self) -> Option<&Tableau> {
        match self {
            Scheme::Tableau(t) => Some(t),
            _ => None,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            Scheme::Tableau(t) => &t.name,
            Scheme::Mean(m) => &m.name,
            Scheme::Limiting(l) => &l.name,
        }
    }
}

/// What a run counted besides evaluations of f.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Evaluations of y'' (limiting formulas).
    pub second_derivatives: u64,
    /// Pairs of slopes where a nonlinear mean fell back to the arithmetic mean.
    pub mean_fallbacks: u64,
}

impl std::ops::Add for Counters {
    type Output = Counters;
    fn add(self, other: Counters) -> Counters {
        Counters {
            second_derivatives: self.second_derivatives + other.second_derivatives,
            mean_fallbacks: self.mean_fallbacks + other.mean_fallbacks,
        }
    }
}

/// The local error estimate a stepper forms with its trial steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorEstimate {
    /// None of its own (the adaptive driver then doubles its steps).
    None,
    /// One error vector (an embedded pair, or step doubling).
    One,
    /// Hairer's DOP853 estimate: a 5th- and a 3rd-order error vector,
    /// combined into one norm.
    FifthAndThird,
}

/// One step of a method, for the drivers. Work arrays are allocated in the
/// constructor; stepping allocates nothing.
///
/// The methods after `counters` are the capabilities of the adaptive driver
/// (an error estimate, FSAL, a continuous extension of the method's own);
/// their defaults say "not available", and the driver falls back to step
/// doubling and Hermite interpolation.
pub trait Stepper {
    /// The order of the method's solution.
    fn order(&self) -> usize;

    /// One step of size h from (t, y) into `y_new`. A last stage that is
    /// f(t + h, y_new) (FSAL) becomes the next step's first.
    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()>;

    /// A step that may be rejected: nothing is handed on to the next step.
    /// (A family without FSAL hands nothing on: its trial step is its step.)
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &[f64],
        y_new: &mut [f64],
    ) -> Result<()> {
        self.step(sys, t, h, y, y_new)
    }

    /// The stage derivatives and their bookkeeping.
    fn stages(&self) -> &Stages;
    fn stages_mut(&mut self) -> &mut Stages;

    /// Supply f(t, y) for the next step's first stage.
    fn set_first_stage(&mut self, f: &[f64]) {
        self.stages_mut().set_first(f);
    }

    /// Forget a first stage supplied or handed on (after y was changed from outside).
    fn reset(&mut self) {
        self.stages_mut().reset();
    }

    /// Evaluations of f so far (those of y'' difference quotients included).
    fn nfev(&self) -> u64 {
        self.stages().nfev()
    }

    /// Count one evaluation of f made for this stepper by the driver.
    fn count_evaluation(&mut self) {
        self.stages_mut().count_evaluations(1);
    }

    /// What the stepper counted besides evaluations of f.
    fn counters(&self) -> Counters {
        Counters::default()
    }

    /// The error estimate of [`Stepper::trial_with_error`].
    fn error_estimate(&self) -> ErrorEstimate {
        ErrorEstimate::None
    }

    /// The order q + 1 of the local error estimate (the step-size
    /// controller's exponent is 1 / (q + 1)); also the order of Hairer's
    /// starting step.
    fn error_order(&self) -> usize {
        self.order() + 1
    }

    /// A trial step and its local error estimate into `errors[0]` (and, for
    /// [`ErrorEstimate::FifthAndThird`], the 3rd-order one into `errors[1]`).
    fn trial_with_error<S: OdeSystem + ?Sized>(
        &mut self,
        _sys: &mut S,
        _step: (f64, f64),
        _y: &[f64],
        _y_new: &mut [f64],
        _errors: [&mut [f64]; 2],
    ) -> Result<()> {
        Err(no_error_estimate())
    }

    /// f(t + h, y_new) of the last trial step, when the step computed it (FSAL).
    fn end_derivative(&self) -> Option<&[f64]> {
        None
    }

    /// The tableau whose continuous extension [`Stepper::dense_stages`] and
    /// the stage derivatives ([`Stepper::stages`]) serve, if the method has one.
    fn dense_tableau(&self) -> Option<&Tableau> {
        None
    }

    /// The extra stages of the continuous extension, after an accepted step.
    fn dense_stages<S: OdeSystem + ?Sized>(
        &mut self,
        _sys: &mut S,
        _step: (f64, f64),
        _y: &[f64],
        _f_new: &[f64],
    ) -> Result<()> {
        Ok(())
    }
}

/// The refusal of an error estimate by a stepper that forms none.
pub(crate) fn no_error_estimate() -> CoreError {
    CoreError::invalid("method", "this method has no error estimate of its own; use step doubling")
}

/// Run `$body` with `$k` bound to the stepper of `$scheme` for a state of
/// dimension `$n`; `$second` is the limiting formulas' y'' source. Each
/// family's body is compiled for its own stepper type.
#[macro_export]
macro_rules! with_stepper {
    ($scheme:expr, $n:expr, $second:expr, |$k:ident| $body:expr) => {
        match $scheme {
            $crate::integrate::steppers::Scheme::Tableau(tab) => {
                let $k = $crate::integrate::steppers::TableauStepper::new(tab, $n);
                $body
            }
            $crate::integrate::steppers::Scheme::Mean(m) => {
                let $k = $crate::integrate::steppers::MeanStepper::new(m, $n);
                $body
            }
            $crate::integrate::steppers::Scheme::Limiting(l) => {
                let $k = $crate::integrate::steppers::LimitingStepper::new(l, $n, $second);
                $body
            }
        }
    };
}
