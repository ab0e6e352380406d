//! The stepper of every Butcher tableau of the registry (explicit methods).

use super::sums::combination_with_errors;
use super::{no_error_estimate, ErrorEstimate, Stages, Stepper};
use crate::error::Result;
use crate::integrate::system::OdeSystem;
use crate::methods::tableau::Tableau;
use std::ops::Deref;

#[derive(Debug, Clone)]
pub struct TableauStepper<T> {
    /// The tableau, borrowed or owned (a run that outlives its caller's
    /// borrow, such as Python's incremental solver, owns it).
    tab: T,
    /// The method's stages, then the extra stages of its dense output.
    k: Stages,
}

impl<T: Deref<Target = Tableau>> TableauStepper<T> {
    pub fn new(tab: T, n: usize) -> Self {
        let total = tab.stages + tab.dense.as_ref().map_or(0, |d| d.c_extra.len());
        TableauStepper { tab, k: Stages::new(n, total) }
    }

    pub fn tableau(&self) -> &Tableau {
        &self.tab
    }

    /// Stage derivative i (0-based; extra dense stages follow the method's).
    pub fn stage(&self, i: usize) -> &[f64] {
        self.k.stage(i)
    }

    #[inline(always)]
    fn eval_stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64]) -> Result<()> {
        eval_stages(&self.tab, &mut self.k, sys, (t, h), y)
    }
}

/// Evaluate every stage of a step of size h from (t, y) into `k`; the first
/// only unless it was supplied.
#[inline(always)]
fn eval_stages<S: OdeSystem + ?Sized>(
    tab: &Tableau,
    k: &mut Stages,
    sys: &mut S,
    (t, h): (f64, f64),
    y: &[f64],
) -> Result<()> {
    let s = tab.stages;
    k.first(sys, t, y)?;
    for i in 1..s {
        k.eval(sys, i, t + tab.c[i] * h, (y, h, &tab.a[i * s..i * s + i]))?;
    }
    Ok(())
}

/// The stages, y_new and the error estimates err_e = h sum_j (b_j -
/// bh_e,j) k_j of the embedded weights `embedded[e]` into `errors[e]`,
/// all in one pass over the stages instead of one pass each. Each sum
/// adds the same terms in the same order as `combine` would, so the
/// values are the same.
fn stages_with_errors<S: OdeSystem + ?Sized, const E: usize>(
    (tab, k): (&Tableau, &mut Stages),
    sys: &mut S,
    (t, h): (f64, f64),
    y: &[f64],
    y_new: &mut [f64],
    embedded: [&[f64]; E],
    errors: [&mut [f64]; E],
) -> Result<()> {
    eval_stages(tab, k, sys, (t, h), y)?;
    combination_with_errors(k.all(), y, h, &tab.b, y_new, embedded, errors);
    Ok(())
}

impl<T: Deref<Target = Tableau>> Stepper for TableauStepper<T> {
    fn order(&self) -> usize {
        self.tab.order
    }

    /// If the tableau is FSAL and the previous step ended at this (t, y), its
    /// last stage is reused.
    ///
    /// The step is always inlined, down to the stage sums: a pack of closed
    /// loops (`control::packs`) runs it in a kernel compiled for AVX-512 or
    /// AVX2, and only what is inlined there is compiled for them.
    #[inline(always)]
    fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64], y_new: &mut [f64]) -> Result<()> {
        self.trial(sys, t, h, y, y_new)?;
        if self.tab.fsal {
            // the last stage was f(t + h, y_new): it is the next step's first
            self.k.hand_on(self.tab.stages - 1);
        }
        Ok(())
    }

    #[inline(always)]
    fn trial<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &[f64],
        y_new: &mut [f64],
    ) -> Result<()> {
        self.eval_stages(sys, t, h, y)?;
        self.k.combine(y_new, y, h, &self.tab.b);
        Ok(())
    }

    fn stages(&self) -> &Stages {
        &self.k
    }

    fn stages_mut(&mut self) -> &mut Stages {
        &mut self.k
    }

    /// The first embedded pair, or DOP853's two (Hairer's combined estimate).
    fn error_estimate(&self) -> ErrorEstimate {
        match self.tab.embedded.len() {
            0 => ErrorEstimate::None,
            1 => ErrorEstimate::One,
            _ => ErrorEstimate::FifthAndThird,
        }
    }

    /// One embedded pair: min(p, p_hat) + 1; DOP853's combined estimate
    /// behaves as order p (dop853.f's exponent 1/8); step doubling p + 1.
    fn error_order(&self) -> usize {
        let p = self.tab.order;
        match self.error_estimate() {
            ErrorEstimate::One => p.min(self.tab.embedded[0].0) + 1,
            ErrorEstimate::FifthAndThird => p,
            ErrorEstimate::None => p + 1,
        }
    }

    fn trial_with_error<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        step: (f64, f64),
        y: &[f64],
        y_new: &mut [f64],
        errors: [&mut [f64]; 2],
    ) -> Result<()> {
        let (tab, k) = (&*self.tab, &mut self.k);
        let [err, err3] = errors;
        match tab.embedded.as_slice() {
            [] => Err(no_error_estimate()),
            [(_, bh)] => stages_with_errors((tab, k), sys, step, y, y_new, [bh], [err]),
            [(_, b5), (_, b3), ..] => stages_with_errors((tab, k), sys, step, y, y_new, [b5, b3], [err, err3]),
        }
    }

    fn end_derivative(&self) -> Option<&[f64]> {
        self.tab.fsal.then(|| self.k.stage(self.tab.stages - 1))
    }

    fn dense_tableau(&self) -> Option<&Tableau> {
        self.tab.dense.is_some().then_some(&*self.tab)
    }

    /// An extra stage that is f(t + h, y_new) (row = b, c = 1) is copied from `f_new`.
    fn dense_stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        (t, h): (f64, f64),
        y: &[f64],
        f_new: &[f64],
    ) -> Result<()> {
        let tab = &*self.tab;
        let Some(d) = tab.dense.as_ref() else { return Ok(()) };
        for (j, c) in d.c_extra.iter().enumerate() {
            let i = tab.stages + j;
            if d.is_step_end[j] {
                self.k.set_stage(i, f_new);
            } else {
                let row = &d.a_extra[j];
                self.k.eval(sys, i, t + c * h, (y, h, &row[..i.min(row.len())]))?;
            }
        }
        Ok(())
    }
}
