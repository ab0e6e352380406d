//! One generic explicit Runge-Kutta stepper for every tableau of the registry.
//! Its work arrays are allocated once, in `new`; stepping allocates nothing.

use crate::error::Result;
use crate::system::OdeSystem;
use crate::tableau::Tableau;

pub struct RkStepper<'t> {
    tab: &'t Tableau,
    n: usize,
    /// Stage derivatives k_i, stage-major: k[i*n .. (i+1)*n]; after the
    /// method's stages come the extra stages of its dense output, and after
    /// those, at `k[stage_at..]`, the stage state y + h sum_j a_ij k_j (one
    /// allocation for both: a short run makes a stepper per call).
    k: Vec<f64>,
    stage_at: usize,
    /// k[0] already holds f(t, y) for the next step (FSAL, or supplied).
    first_stage_ready: bool,
    /// Number of right-hand-side evaluations so far.
    pub nfev: u64,
}

impl<'t> RkStepper<'t> {
    pub fn new(tab: &'t Tableau, n: usize) -> Self {
        let total = tab.stages + tab.dense.as_ref().map_or(0, |d| d.c_extra.len());
        let stage_at = total * n;
        RkStepper { tab, n, k: vec![0.0; stage_at + n], stage_at, first_stage_ready: false, nfev: 0 }
    }

    pub fn tableau(&self) -> &Tableau {
        self.tab
    }

    /// Forget the cached first stage (after y was changed from outside).
    pub fn reset(&mut self) {
        self.first_stage_ready = false;
    }

    /// Supply f(t, y) for the next step's first stage.
    pub fn set_first_stage(&mut self, f: &[f64]) {
        self.k[..self.n].copy_from_slice(f);
        self.first_stage_ready = true;
    }

    /// Stage derivative i (0-based; extra dense stages follow the method's).
    pub fn stage(&self, i: usize) -> &[f64] {
        &self.k[i * self.n..(i + 1) * self.n]
    }

    /// y + h * sum_j w_j k_j into `out` (w over the first w.len() stages).
    pub fn combine(&self, y: &[f64], h: f64, w: &[f64], out: &mut [f64]) {
        linear_combination(out, Some(y), h, w, &self.k);
    }

    /// Evaluate stage i at (t + c h, y + h sum_{j<i} a_j k_j).
    fn eval_stage<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        i: usize,
        (t_stage, h): (f64, f64),
        y: &[f64],
        a: &[f64],
    ) -> Result<()> {
        let n = self.n;
        let (k, stage) = self.k.split_at_mut(self.stage_at);
        linear_combination(stage, Some(y), h, &a[..i.min(a.len())], k);
        sys.rhs(t_stage, stage, &mut k[i * n..(i + 1) * n])?;
        self.nfev += 1;
        Ok(())
    }

    /// All stages of a step of size h from (t, y) and the new solution in
    /// `y_new`. The first stage is evaluated unless it was supplied.
    pub fn stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &[f64],
        y_new: &mut [f64],
    ) -> Result<()> {
        self.eval_stages(sys, t, h, y)?;
        self.combine(y, h, &self.tab.b, y_new);
        Ok(())
    }

    /// `stages`, and with y_new the error estimates err_e = h sum_j (b_j -
    /// bh_e,j) k_j of the embedded weights `embedded[e]` into `errors[e]`,
    /// all in one pass over the stages instead of one pass each. Each sum
    /// adds the same terms in the same order as `combine` would, so the
    /// values are the same.
    pub fn stages_with_errors<S: OdeSystem + ?Sized, const E: usize>(
        &mut self,
        sys: &mut S,
        (t, h): (f64, f64),
        y: &[f64],
        y_new: &mut [f64],
        embedded: [&[f64]; E],
        errors: [&mut [f64]; E],
    ) -> Result<()> {
        self.eval_stages(sys, t, h, y)?;
        combination_with_errors(&self.k, y, h, &self.tab.b, y_new, embedded, errors);
        Ok(())
    }

    /// Evaluate every stage of a step of size h from (t, y); the first only
    /// unless it was supplied.
    fn eval_stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, y: &[f64]) -> Result<()> {
        let (s, n) = (self.tab.stages, self.n);
        if !self.first_stage_ready {
            sys.rhs(t, y, &mut self.k[..n])?;
            self.nfev += 1;
        }
        self.first_stage_ready = false;
        let tab = self.tab;
        for i in 1..s {
            self.eval_stage(sys, i, (t + tab.c[i] * h, h), y, &tab.a[i * s..i * s + i])?;
        }
        Ok(())
    }

    /// The extra stages of the dense output, after an accepted step. An extra
    /// stage that is f(t + h, y_new) (row = b, c = 1) is copied from `f_new`.
    pub fn dense_stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &[f64],
        f_new: &[f64],
    ) -> Result<()> {
        let Some(d) = self.tab.dense.as_ref() else { return Ok(()) };
        let s = self.tab.stages;
        for (j, c) in d.c_extra.iter().enumerate() {
            let i = s + j;
            if d.is_step_end[j] {
                let n = self.n;
                self.k[i * n..(i + 1) * n].copy_from_slice(f_new);
            } else {
                let row = &d.a_extra[j];
                self.eval_stage(sys, i, (t + c * h, h), y, row)?;
            }
        }
        Ok(())
    }

    /// One step of size h from (t, y) into `y_new`. If the tableau is FSAL and
    /// the previous step ended at this (t, y), its last stage is reused.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &[f64],
        y_new: &mut [f64],
    ) -> Result<()> {
        self.stages(sys, t, h, y, y_new)?;
        if self.tab.fsal {
            // the last stage was f(t + h, y_new): it is the next step's first
            let (s, n) = (self.tab.stages, self.n);
            self.k.copy_within((s - 1) * n..s * n, 0);
            self.first_stage_ready = true;
        }
        Ok(())
    }

    /// The stage derivatives of the last step (stage-major).
    pub fn stages_slice(&self) -> &[f64] {
        &self.k[..self.stage_at]
    }
}

/// out = base + sum_j (h w_j) k_j over the stages j with w_j != 0 (base zero
/// when None), k stage-major with out.len() values per stage.
///
/// The step of a small system is dominated by these sums, not by f: for the
/// common small dimensions the state is held in a fixed-size array, which
/// the compiler keeps in registers and unrolls, instead of a loop of
/// unknown length that stores `out` after every stage. The additions are
/// the same, in the same order, so the results are identical.
pub(crate) fn linear_combination(out: &mut [f64], base: Option<&[f64]>, h: f64, w: &[f64], k: &[f64]) {
    match out.len() {
        1 => fixed_combination::<1>(out, base, h, w, k),
        2 => fixed_combination::<2>(out, base, h, w, k),
        3 => fixed_combination::<3>(out, base, h, w, k),
        4 => fixed_combination::<4>(out, base, h, w, k),
        6 => fixed_combination::<6>(out, base, h, w, k),
        8 => fixed_combination::<8>(out, base, h, w, k),
        // the closed loop's [x, theta, theta'] of 3, 4 and 6 links
        9 => fixed_combination::<9>(out, base, h, w, k),
        12 => fixed_combination::<12>(out, base, h, w, k),
        18 => fixed_combination::<18>(out, base, h, w, k),
        n => {
            match base {
                Some(b) => out.copy_from_slice(b),
                None => out.fill(0.0),
            }
            for (j, &wj) in w.iter().enumerate() {
                add_scaled(out, h, wj, &k[j * n..(j + 1) * n]);
            }
        }
    }
}

#[inline(always)]
fn fixed_combination<const N: usize>(out: &mut [f64], base: Option<&[f64]>, h: f64, w: &[f64], k: &[f64]) {
    let mut acc = [0.0; N];
    if let Some(b) = base {
        acc.copy_from_slice(&b[..N]);
    }
    for (j, &wj) in w.iter().enumerate() {
        let kj: &[f64; N] = k[j * N..(j + 1) * N].try_into().expect("N values per stage");
        add_scaled(&mut acc, h, wj, kj);
    }
    out[..N].copy_from_slice(&acc);
}

/// y_new = y + sum_j (h b_j) k_j and errors[e] = sum_j (h (b_j - embedded[e]_j)) k_j
/// over the stages j with a nonzero weight, in one pass over k (stage-major,
/// y.len() values per stage); fixed-size arrays for the common small
/// dimensions, as in `linear_combination`, whose additions these are.
fn combination_with_errors<const E: usize>(
    k: &[f64],
    y: &[f64],
    h: f64,
    b: &[f64],
    y_new: &mut [f64],
    embedded: [&[f64]; E],
    errors: [&mut [f64]; E],
) {
    debug_assert!(embedded.iter().all(|bh| bh.len() == b.len()));
    match y.len() {
        1 => fixed_with_errors::<1, E>(k, y, h, b, y_new, embedded, errors),
        2 => fixed_with_errors::<2, E>(k, y, h, b, y_new, embedded, errors),
        3 => fixed_with_errors::<3, E>(k, y, h, b, y_new, embedded, errors),
        4 => fixed_with_errors::<4, E>(k, y, h, b, y_new, embedded, errors),
        6 => fixed_with_errors::<6, E>(k, y, h, b, y_new, embedded, errors),
        8 => fixed_with_errors::<8, E>(k, y, h, b, y_new, embedded, errors),
        n => {
            y_new.copy_from_slice(y);
            let mut errors = errors;
            for err in errors.iter_mut() {
                err.fill(0.0);
            }
            for (j, &bj) in b.iter().enumerate() {
                let kj = &k[j * n..(j + 1) * n];
                add_scaled(y_new, h, bj, kj);
                for (err, bh) in errors.iter_mut().zip(embedded) {
                    add_scaled(err, h, bj - bh[j], kj);
                }
            }
        }
    }
}

/// out += (h w) x, unless w is zero.
#[inline(always)]
fn add_scaled(out: &mut [f64], h: f64, w: f64, x: &[f64]) {
    if w != 0.0 {
        let hw = h * w;
        for (o, xi) in out.iter_mut().zip(x) {
            *o += hw * xi;
        }
    }
}

#[inline(always)]
fn fixed_with_errors<const N: usize, const E: usize>(
    k: &[f64],
    y: &[f64],
    h: f64,
    b: &[f64],
    y_new: &mut [f64],
    embedded: [&[f64]; E],
    errors: [&mut [f64]; E],
) {
    let mut acc = [0.0; N];
    acc.copy_from_slice(&y[..N]);
    let mut acc_err = [[0.0; N]; E];
    for (j, &bj) in b.iter().enumerate() {
        let kj: &[f64; N] = k[j * N..(j + 1) * N].try_into().expect("N values per stage");
        add_scaled(&mut acc, h, bj, kj);
        for (e, bh) in acc_err.iter_mut().zip(embedded) {
            add_scaled(e, h, bj - bh[j], kj);
        }
    }
    y_new[..N].copy_from_slice(&acc);
    for (err, e) in errors.into_iter().zip(&acc_err) {
        err[..N].copy_from_slice(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fused sums are `linear_combination`'s, to the bit, for the
    /// fixed-size dimensions and the general loop alike.
    #[test]
    fn combination_with_errors_matches_linear_combination() {
        let b = [0.1, 0.0, 0.45, 0.3, 0.15];
        let (b5, b3) = ([0.12, 0.0, 0.4, 0.33, 0.15], [0.1, 0.05, 0.45, 0.3, 0.1]);
        let h = 0.37;
        for n in 1..=9 {
            let k: Vec<f64> = (0..b.len() * n).map(|i| ((i * 7919 % 113) as f64 - 50.0) / 17.0).collect();
            let y: Vec<f64> = (0..n).map(|i| 1.0 / (i as f64 + 3.0)).collect();
            let (mut y_new, mut e5, mut e3) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            combination_with_errors(&k, &y, h, &b, &mut y_new, [&b5, &b3], [&mut e5, &mut e3]);
            let mut expected = vec![0.0; n];
            linear_combination(&mut expected, Some(&y), h, &b, &k);
            assert_eq!(y_new, expected, "y_new, n = {n}");
            for (err, bh) in [(&e5, &b5), (&e3, &b3)] {
                let w: Vec<f64> = b.iter().zip(bh).map(|(x, y)| x - y).collect();
                linear_combination(&mut expected, None, h, &w, &k);
                assert_eq!(*err, expected, "error estimate, n = {n}");
            }
        }
    }
}
