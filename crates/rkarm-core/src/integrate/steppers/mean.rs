//! The stepper of RK4 on nonlinear means ([`MeanScheme`]; the method and
//! its guard are described in [`crate::methods::special::means`]).

use super::{Counters, Stages, Stepper};
use crate::error::Result;
use crate::integrate::system::OdeSystem;
use crate::methods::special::means::MeanScheme;
use std::ops::Deref;

#[derive(Debug, Clone)]
pub struct MeanStepper<Sc> {
    /// The scheme, borrowed or owned (see [`super::TableauStepper`]).
    scheme: Sc,
    /// The four slopes.
    k: Stages,
    /// Pairs of slopes where the guard used the arithmetic mean.
    fallbacks: u64,
}

impl<Sc: Deref<Target = MeanScheme>> MeanStepper<Sc> {
    pub fn new(scheme: Sc, n: usize) -> Self {
        MeanStepper { scheme, k: Stages::new(n, 4), fallbacks: 0 }
    }

    /// Slope i at (t + (sum w) h, y + h sum_j w_j k_j).
    fn eval<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        i: usize,
        (t, h): (f64, f64),
        y: &[f64],
        w: &[f64],
    ) -> Result<()> {
        let c = w.iter().fold(0.0, |c, wj| c + wj);
        self.k.eval(sys, i, t + c * h, (y, h, w))
    }
}

impl<Sc: Deref<Target = MeanScheme>> Stepper for MeanStepper<Sc> {
    fn order(&self) -> usize {
        self.scheme.order
    }

    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        let a = self.scheme.a;
        self.k.first(sys, t, y)?;
        self.eval(sys, 1, (t, h), y, &[a[0]])?;
        self.eval(sys, 2, (t, h), y, &[a[1], a[2]])?;
        self.eval(sys, 3, (t, h), y, &[a[3], a[4], a[5]])?;
        let mean = self.scheme.mean;
        for (r, out) in y_new.iter_mut().enumerate() {
            let mut acc = 0.0;
            for i in 0..3 {
                let (m, guarded) = mean.apply(self.k.stage(i)[r], self.k.stage(i + 1)[r]);
                acc += m;
                self.fallbacks += u64::from(guarded);
            }
            *out = y[r] + h / 3.0 * acc;
        }
        Ok(())
    }

    fn stages(&self) -> &Stages {
        &self.k
    }

    fn stages_mut(&mut self) -> &mut Stages {
        &mut self.k
    }

    fn counters(&self) -> Counters {
        Counters { second_derivatives: 0, mean_fallbacks: self.fallbacks }
    }
}
