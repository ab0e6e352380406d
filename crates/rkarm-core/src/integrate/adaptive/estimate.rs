//! The scaled norms of a trial step's error estimate.

use crate::integrate::steppers::ErrorEstimate;

/// The tolerances of a run: rtol, and atol per component.
pub(crate) struct Tolerances {
    pub rtol: f64,
    pub atol: Vec<f64>,
}

impl Tolerances {
    /// The scaled error of a trial step from y to y_new with error estimate
    /// `err` (and DOP853's 3rd-order `err3`): <= 1 accepts the step.
    pub fn scaled_error(&self, kind: ErrorEstimate, err: &[f64], err3: &[f64], y: &[f64], y_new: &[f64]) -> f64 {
        match kind {
            ErrorEstimate::FifthAndThird => {
                // dop853.f: err = |h| err5 / sqrt(n (err5 + 0.01 err3)) in sums of squares
                let (e5, e3) = error_norms(err, err3, y, y_new, self.rtol, &self.atol);
                let (e5, e3) = (e5.powi(2), e3.powi(2));
                let mut deno = e5 + 0.01 * e3;
                if deno <= 0.0 {
                    deno = 1.0;
                }
                e5 / deno.sqrt()
            }
            ErrorEstimate::One | ErrorEstimate::None => error_norm(err, y, y_new, self.rtol, &self.atol),
        }
    }
}

/// Weighted RMS norm: sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y1_i|)))^2)).
fn error_norm(e: &[f64], y: &[f64], y1: &[f64], rtol: f64, atol: &[f64]) -> f64 {
    let n = e.len();
    let sum: f64 = (0..n)
        .map(|i| {
            let sk = atol[i] + rtol * y[i].abs().max(y1[i].abs());
            (e[i] / sk).powi(2)
        })
        .sum();
    (sum / n as f64).sqrt()
}

/// `error_norm` of e and of e3 in one pass over the scales (the same
/// arithmetic as two calls, so the same values).
fn error_norms(e: &[f64], e3: &[f64], y: &[f64], y1: &[f64], rtol: f64, atol: &[f64]) -> (f64, f64) {
    let n = e.len();
    let (mut s, mut s3) = (0.0, 0.0);
    for i in 0..n {
        let sk = atol[i] + rtol * y[i].abs().max(y1[i].abs());
        s += (e[i] / sk).powi(2);
        s3 += (e3[i] / sk).powi(2);
    }
    ((s / n as f64).sqrt(), (s3 / n as f64).sqrt())
}
