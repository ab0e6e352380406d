//! Hairer's starting step.

use crate::error::Result;
use crate::integrate::system::OdeSystem;

/// Hairer's starting step (dopri5.f, HINIT): an explicit Euler step probes the
/// second derivative; h^order * max(|f0|, |f'|) = 0.01 in the scaled norm.
/// Costs one evaluation of f. (Hairer's norms are sums, not means, of squares.)
/// `scratch` is three work arrays of y's length (for the scales, the Euler
/// step and f there), whose values it overwrites.
#[allow(clippy::too_many_arguments)]
pub(crate) fn initial_step<S: OdeSystem + ?Sized>(
    sys: &mut S,
    t: f64,
    (y, f0): (&[f64], &[f64]),
    scratch: [&mut [f64]; 3],
    dir: f64,
    order: usize,
    (rtol, atol): (f64, &[f64]),
    hmax: f64,
    nfev: &mut u64,
) -> Result<f64> {
    let n = y.len();
    let [sk, y1, f1] = scratch;
    for i in 0..n {
        sk[i] = atol[i] + rtol * y[i].abs();
    }
    let dnf: f64 = (0..n).map(|i| (f0[i] / sk[i]).powi(2)).sum();
    let dny: f64 = (0..n).map(|i| (y[i] / sk[i]).powi(2)).sum();
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 { 1e-6 } else { (dny / dnf).sqrt() * 0.01 };
    h = h.min(hmax) * dir;
    for i in 0..n {
        y1[i] = y[i] + h * f0[i];
    }
    sys.rhs(t + h, y1, f1)?;
    *nfev += 1;
    let der2 = (0..n).map(|i| ((f1[i] - f0[i]) / sk[i]).powi(2)).sum::<f64>().sqrt() / h.abs();
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 { (h.abs() * 1e-3).max(1e-6) } else { (0.01 / der12).powf(1.0 / order as f64) };
    Ok((100.0 * h.abs()).min(h1).min(hmax))
}
