//! The stepper of the limiting formulas ([`LimitingScheme`]; the formulas
//! and the ways to obtain y'' are described in [`crate::special::limiting`]).

use super::sums::{add_scaled, linear_combination};
use super::{Counters, Stages, Stepper};
use crate::error::Result;
use crate::special::limiting::{second_derivative, LimitingScheme, SecondDerivative};
use crate::system::OdeSystem;

#[derive(Debug, Clone)]
pub struct LimitingStepper<'s> {
    scheme: &'s LimitingScheme,
    /// How y'' is obtained: the family's option, fixed at construction.
    mode: SecondDerivative,
    /// The f-stages (stage 0 is f(t, y)).
    f: Stages,
    /// y'' at the start of the step, and the difference quotients' scratch.
    f2: Vec<f64>,
    probe: Vec<f64>,
    work: Vec<f64>,
    /// Evaluations of y'' (exact, or one difference quotient each).
    n_second: u64,
}

impl<'s> LimitingStepper<'s> {
    pub fn new(scheme: &'s LimitingScheme, n: usize, mode: SecondDerivative) -> Self {
        LimitingStepper {
            scheme,
            mode,
            f: Stages::new(n, scheme.stages()),
            f2: vec![0.0; n],
            probe: vec![0.0; n],
            work: vec![0.0; n],
            n_second: 0,
        }
    }
}

impl Stepper for LimitingStepper<'_> {
    fn order(&self) -> usize {
        self.scheme.order
    }

    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        let sc = self.scheme;
        self.f.first(sys, t, y)?;
        let f1 = self.f.stage(0);
        let extra = second_derivative(sys, self.mode, (t, y, f1), &mut self.probe, &mut self.work, &mut self.f2)?;
        self.f.count_evaluations(extra);
        self.n_second += 1;
        let (h2, f2) = (h * h, &self.f2);
        for i in 1..sc.stages() {
            self.f.eval_with(sys, i, t + sc.c[i] * h, |state, done| {
                // entries on and above the diagonal are zero (checked at load)
                linear_combination(state, Some(y), h, &sc.a[i][..i], done);
                add_scaled(state, h2, sc.alpha[i], f2);
            })?;
        }
        self.f.combine(y_new, y, h, &sc.b);
        add_scaled(y_new, h2, sc.beta2, &self.f2);
        Ok(())
    }

    fn stages(&self) -> &Stages {
        &self.f
    }

    fn stages_mut(&mut self) -> &mut Stages {
        &mut self.f
    }

    fn counters(&self) -> Counters {
        Counters { second_derivatives: self.n_second, mean_fallbacks: 0 }
    }
}
