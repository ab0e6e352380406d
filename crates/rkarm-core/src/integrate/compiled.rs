//! A right-hand side compiled elsewhere (numba, C, Fortran) and called
//! through a C function pointer: the one door through which a user's own
//! model runs without the Python interpreter at every stage.
//!
//! The C signatures (row-major `jac`, `p` the parameter array):
//!
//! ```c
//! void fun(double t, const double *y, double *dydt, const double *p);
//! void jac(double t, const double *y, double *J, const double *p);  /* J[i*n + j] = df_i/dy_j */
//! ```

use super::system::OdeSystem;
use crate::error::{CoreError, Result};

/// `fun(t, y, dydt, p)`: write f(t, y) into `dydt` (n values).
pub type RhsFn = unsafe extern "C" fn(f64, *const f64, *mut f64, *const f64);
/// `jac(t, y, J, p)`: write the n x n Jacobian df/dy into `J`, row-major.
pub type JacobianFn = unsafe extern "C" fn(f64, *const f64, *mut f64, *const f64);

/// y' = fun(t, y; p) through a C function pointer, with an optional
/// compiled Jacobian (for the limiting formulas' y'' = f_t + J f).
///
/// A NaN written from a finite y is an error that names the component (a
/// domain error in the user's code, which no step size can cure); an
/// infinity is left to the drivers, which reject or stop on it as for any
/// system (an adaptive trial step may overflow and be retried smaller).
#[derive(Debug, Clone)]
pub struct CompiledSystem {
    fun: RhsFn,
    jac: Option<JacobianFn>,
    n: usize,
    params: Vec<f64>,
    /// The Jacobian's n x n values and f(t + d, y), for y''.
    scratch: Vec<f64>,
}

impl CompiledSystem {
    /// The system of dimension `n` that `fun` (and `jac`) compute with the
    /// parameters `params`.
    ///
    /// # Safety
    /// `fun` and `jac` must have the C signatures above, read at most `n`
    /// values of `y` and `params.len()` of `p`, write exactly `n` values of
    /// `dydt` (n * n of `J`), keep no pointer after they return, and be
    /// callable from any thread (batches call them in parallel).
    pub unsafe fn new(fun: RhsFn, n: usize, params: Vec<f64>, jac: Option<JacobianFn>) -> Result<CompiledSystem> {
        if n == 0 {
            return Err(CoreError::invalid("n", "a compiled system needs at least one component"));
        }
        if let Some(i) = params.iter().position(|p| !p.is_finite()) {
            return Err(CoreError::invalid(
                "params",
                format!("p[{i}] is {}; every parameter must be finite", params[i]),
            ));
        }
        Ok(CompiledSystem { fun, jac, n, params, scratch: vec![] })
    }

    /// The same functions with other parameters (one compiled function per sweep).
    pub fn with_params(&self, params: Vec<f64>) -> Result<CompiledSystem> {
        // SAFETY: the functions were accepted by `new`, whose contract covers any p
        // the caller hands on; only the values change
        unsafe { CompiledSystem::new(self.fun, self.n, params, self.jac) }
    }

    pub fn params(&self) -> &[f64] {
        &self.params
    }

    pub fn has_jacobian(&self) -> bool {
        self.jac.is_some()
    }

    #[inline]
    fn call(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        debug_assert!(y.len() == self.n && dydt.len() == self.n);
        // SAFETY: `new`'s contract; y and dydt hold n values, params its own length
        unsafe { (self.fun)(t, y.as_ptr(), dydt.as_mut_ptr(), self.params.as_ptr()) }
    }

    /// The error for a NaN at `dydt[i]` written from the finite state y.
    fn nan_error(&self, t: f64, y: &[f64], what: &str, i: usize) -> CoreError {
        let shown: Vec<String> = y.iter().take(8).map(|v| format!("{v:.6e}")).collect();
        let more = if y.len() > 8 { ", ..." } else { "" };
        CoreError::Callback {
            t,
            message: format!(
                "the compiled {what} wrote NaN into component {i} at t = {t} from the finite state y = [{}{more}]; \
                 check its formula there (a division by zero, a sqrt or log of a negative number, \
                 or a parameter p it reads beyond the {} given)",
                shown.join(", "),
                self.params.len()
            ),
        }
    }
}

impl OdeSystem for CompiledSystem {
    fn dim(&self) -> usize {
        self.n
    }

    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        self.call(t, y, dydt);
        // one pass for the common case; the search for the culprit only on failure
        if dydt.iter().any(|v| v.is_nan()) && y.iter().all(|v| v.is_finite()) {
            let i = dydt.iter().position(|v| v.is_nan()).unwrap_or(0);
            return Err(self.nan_error(t, y, "fun", i));
        }
        Ok(())
    }

    /// y'' = f_t + J f, J from the compiled Jacobian and f_t a forward
    /// difference in t alone (exactly 0 for an autonomous f).
    fn second_derivative(&mut self, t: f64, y: &[f64], f: &[f64], out: &mut [f64]) -> Result<bool> {
        let Some(jac) = self.jac else { return Ok(false) };
        let n = self.n;
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(n * n + n, 0.0);
        let (j, shifted) = scratch.split_at_mut(n * n);
        // SAFETY: `new`'s contract; j holds n * n values
        unsafe { jac(t, y.as_ptr(), j.as_mut_ptr(), self.params.as_ptr()) };
        if let Some(i) = j.iter().position(|v| v.is_nan()) {
            let err = self.nan_error(t, y, "jac", i);
            self.scratch = scratch;
            return Err(err);
        }
        let d = 1.490_116_119_384_765_6e-8 * (1.0 + t.abs());
        self.call(t + d, y, shifted);
        for (i, o) in out.iter_mut().enumerate() {
            let jf: f64 = j[i * n..(i + 1) * n].iter().zip(f).map(|(a, x)| a * x).sum();
            *o = jf + (shifted[i] - f[i]) / d;
        }
        self.scratch = scratch;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::system::ThreeBody;

    /// The restricted three-body problem written as a C function, p = [mu].
    unsafe extern "C" fn three_body(_t: f64, y: *const f64, f: *mut f64, p: *const f64) {
        let (y, f) = unsafe { (std::slice::from_raw_parts(y, 4), std::slice::from_raw_parts_mut(f, 4)) };
        let mut sys = ThreeBody { mu: unsafe { *p } };
        sys.rhs(0.0, y, f).unwrap();
    }

    /// y' = -p0 y + t (not autonomous), and its Jacobian.
    unsafe extern "C" fn decay(t: f64, y: *const f64, f: *mut f64, p: *const f64) {
        unsafe { *f = -*p * *y + t };
    }
    unsafe extern "C" fn decay_jac(_t: f64, _y: *const f64, j: *mut f64, p: *const f64) {
        unsafe { *j = -*p };
    }
    unsafe extern "C" fn nan_at_negative(_t: f64, y: *const f64, f: *mut f64, _p: *const f64) {
        unsafe { *f = (*y).sqrt() };
    }

    #[test]
    fn matches_the_builtin_three_body_bit_for_bit() {
        let mu = 0.012277471;
        let mut c = unsafe { CompiledSystem::new(three_body, 4, vec![mu], None) }.unwrap();
        let y = [0.994, 0.1, -0.2, -2.0];
        let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
        c.rhs(0.0, &y, &mut a).unwrap();
        ThreeBody { mu }.rhs(0.0, &y, &mut b).unwrap();
        assert_eq!(a, b);
        let mut other = c.with_params(vec![0.5]).unwrap();
        other.rhs(0.0, &y, &mut a).unwrap();
        ThreeBody { mu: 0.5 }.rhs(0.0, &y, &mut b).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn second_derivative_from_the_jacobian_and_a_difference_in_t() {
        let mut c = unsafe { CompiledSystem::new(decay, 1, vec![2.0], Some(decay_jac)) }.unwrap();
        let (t, y) = (0.5, [3.0]);
        let mut f = [0.0];
        c.rhs(t, &y, &mut f).unwrap();
        let mut ypp = [0.0];
        assert!(c.second_derivative(t, &y, &f, &mut ypp).unwrap());
        // closed form: y'' = -p y' + 1
        assert!((ypp[0] - (-2.0 * f[0] + 1.0)).abs() < 1e-7, "{}", ypp[0]);
        let mut none = unsafe { CompiledSystem::new(decay, 1, vec![2.0], None) }.unwrap();
        assert!(!none.second_derivative(t, &y, &f, &mut ypp).unwrap());
    }

    #[test]
    fn nan_from_a_finite_state_is_an_error_naming_the_component() {
        let mut c = unsafe { CompiledSystem::new(nan_at_negative, 1, vec![], None) }.unwrap();
        let mut f = [0.0];
        assert!(c.rhs(0.0, &[4.0], &mut f).is_ok());
        let err = c.rhs(1.5, &[-1.0], &mut f).unwrap_err().to_string();
        assert!(err.contains("component 0") && err.contains("t = 1.5"), "{err}");
        // from a non-finite state the drivers report the divergence themselves
        assert!(c.rhs(0.0, &[f64::NAN], &mut f).is_ok());
    }

    #[test]
    fn refuses_non_finite_parameters_and_no_components() {
        assert!(unsafe { CompiledSystem::new(decay, 1, vec![f64::NAN], None) }.is_err());
        assert!(unsafe { CompiledSystem::new(decay, 0, vec![], None) }.is_err());
    }
}
