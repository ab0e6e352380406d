//! The stage derivatives of a step and the bookkeeping every stepper
//! shares: whether the first stage is known already (handed on by FSAL, or
//! supplied by the driver), how many times f was evaluated, and the one
//! place where a stage is evaluated.

use super::sums::linear_combination;
use crate::error::Result;
use crate::integrate::system::OdeSystem;

/// Stage derivatives k_i, stage-major (k[i*n .. (i+1)*n]), with the stage
/// state y + h sum_j a_ij k_j after them in the same allocation (a short
/// run makes a stepper per call, so its allocations count).
#[derive(Debug, Clone)]
pub struct Stages {
    n: usize,
    k: Vec<f64>,
    state_at: usize,
    /// k[0] already holds f(t, y) for the next step.
    first_ready: bool,
    nfev: u64,
}

impl Stages {
    /// Room for `count` stage derivatives of `n` values.
    pub fn new(n: usize, count: usize) -> Stages {
        let state_at = count * n;
        Stages { n, k: vec![0.0; state_at + n], state_at, first_ready: false, nfev: 0 }
    }

    /// k_0 = f(t, y), unless it is known already; from then on it is not.
    #[inline(always)]
    pub fn first<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> Result<()> {
        if !self.first_ready {
            sys.rhs(t, y, &mut self.k[..self.n])?;
            self.nfev += 1;
        }
        self.first_ready = false;
        Ok(())
    }

    /// k_i = f(t_stage, y + h sum_{j < w.len()} w_j k_j), w over earlier stages.
    /// (Always inlined, as `eval_with`: a call per stage shows in the step's cost.)
    #[inline(always)]
    pub fn eval<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        i: usize,
        t_stage: f64,
        (y, h, w): (&[f64], f64, &[f64]),
    ) -> Result<()> {
        self.eval_with(sys, i, t_stage, |state, k| linear_combination(state, Some(y), h, w, k))
    }

    /// k_i = f(t_stage, state), the stage state written by `fill(state, k)`
    /// from the stage derivatives k (it may read only those before i).
    #[inline(always)]
    pub fn eval_with<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        i: usize,
        t_stage: f64,
        fill: impl FnOnce(&mut [f64], &[f64]),
    ) -> Result<()> {
        let n = self.n;
        let (k, state) = self.k.split_at_mut(self.state_at);
        fill(state, k);
        sys.rhs(t_stage, state, &mut k[i * n..(i + 1) * n])?;
        self.nfev += 1;
        Ok(())
    }

    /// out = y + h sum_j w_j k_j.
    #[inline(always)]
    pub fn combine(&self, out: &mut [f64], y: &[f64], h: f64, w: &[f64]) {
        linear_combination(out, Some(y), h, w, &self.k);
    }

    /// Stage derivative i.
    #[inline]
    pub fn stage(&self, i: usize) -> &[f64] {
        &self.k[i * self.n..(i + 1) * self.n]
    }

    /// Overwrite stage derivative i.
    pub fn set_stage(&mut self, i: usize, f: &[f64]) {
        self.k[i * self.n..(i + 1) * self.n].copy_from_slice(f);
    }

    /// Every stage derivative, stage-major.
    #[inline]
    pub fn all(&self) -> &[f64] {
        &self.k[..self.state_at]
    }

    /// Supply f(t, y) for the next step's first stage.
    pub fn set_first(&mut self, f: &[f64]) {
        self.set_stage(0, f);
        self.first_ready = true;
    }

    /// Stage `last` (f at the step's end, FSAL) becomes the next step's first.
    pub fn hand_on(&mut self, last: usize) {
        let n = self.n;
        self.k.copy_within(last * n..(last + 1) * n, 0);
        self.first_ready = true;
    }

    /// Forget a first stage supplied or handed on.
    pub fn reset(&mut self) {
        self.first_ready = false;
    }

    /// Evaluations of f so far.
    pub fn nfev(&self) -> u64 {
        self.nfev
    }

    /// Count an evaluation of f made for this stepper elsewhere.
    pub fn count_evaluations(&mut self, count: u64) {
        self.nfev += count;
    }
}
