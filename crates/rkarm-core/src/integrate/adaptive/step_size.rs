//! Step-size control: the [`StepSizeController`] trait and the PI
//! controller (Gustafsson; Hairer, Norsett, Wanner, Solving ODEs I,
//! sec. II.4), with the constants of Hairer's codes and SciPy's defined here
//! once (the Python API's presets are these).

use crate::error::{CoreError, Result};

/// Chooses the next step from the scaled error norm of the last trial step
/// (err <= 1 accepts it).
pub trait StepSizeController {
    /// The ratio of the next step to an accepted step of error `err`.
    fn accepted(&mut self, err: f64) -> f64;
    /// The ratio of the retry to a rejected step of error `err` (None: the
    /// trial step was not finite).
    fn rejected(&mut self, err: Option<f64>) -> f64;
}

/// The constants of the PI controller: on acceptance the step ratio is
/// safety * err^(-alpha) * err_prev^beta, with alpha = 1/(q+1) - 0.75 beta
/// (Hairer's choice; beta = 0 gives the classical I controller), bounded to
/// [fac_min, fac_max]; on rejection safety * err^(-alpha), at least fac_min.
/// After a rejection the next step may not grow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiController {
    pub safety: f64,
    pub beta: f64,
    pub fac_min: f64,
    pub fac_max: f64,
}

impl PiController {
    /// dopri5.f's defaults: safe = 0.9, beta = 0.04, fac1 = 0.2, fac2 = 10.
    pub const HAIRER_DOPRI5: PiController = PiController { safety: 0.9, beta: 0.04, fac_min: 0.2, fac_max: 10.0 };
    /// dop853.f's defaults: safe = 0.9, beta = 0, fac1 = 0.333, fac2 = 6.
    pub const HAIRER_DOP853: PiController = PiController { safety: 0.9, beta: 0.0, fac_min: 0.333, fac_max: 6.0 };
    /// The I controller of SciPy's RK45/RK23/DOP853: safety 0.9, factors 0.2 ... 10.
    pub const I_SCIPY: PiController = PiController { safety: 0.9, beta: 0.0, fac_min: 0.2, fac_max: 10.0 };

    /// The named presets, as the Python API offers them: "hairer" (dopri5.f's),
    /// "hairer-dop853" (dop853.f's, which "hairer" means for DOP853), "scipy"
    /// and its other name "I".
    pub const PRESETS: [(&'static str, PiController); 4] = [
        ("hairer", Self::HAIRER_DOPRI5),
        ("hairer-dop853", Self::HAIRER_DOP853),
        ("scipy", Self::I_SCIPY),
        ("I", Self::I_SCIPY),
    ];

    pub fn validate(&self) -> Result<()> {
        let ok = self.safety > 0.0
            && self.safety <= 1.0
            && self.beta >= 0.0
            && self.beta < 0.3
            && self.fac_min > 0.0
            && self.fac_min < 1.0
            && self.fac_max > 1.0
            && [self.safety, self.beta, self.fac_min, self.fac_max].iter().all(|x| x.is_finite());
        if ok {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "controller",
                format!("needs 0 < safety <= 1, 0 <= beta < 0.3, 0 < fac_min < 1 < fac_max; got {self:?}"),
            ))
        }
    }

    /// The controller of a run whose error estimate has order `error_order` (q + 1).
    pub fn start(self, error_order: usize) -> PiState {
        PiState { c: self, alpha: 1.0 / error_order as f64 - 0.75 * self.beta, err_prev: 1e-4, after_rejection: false }
    }
}

/// A PI controller during a run: its constants and what it remembers.
#[derive(Debug, Clone)]
pub struct PiState {
    c: PiController,
    alpha: f64,
    /// The error of the last accepted step (at least 1e-4, as dopri5.f).
    err_prev: f64,
    after_rejection: bool,
}

impl StepSizeController for PiState {
    fn accepted(&mut self, err: f64) -> f64 {
        let c = self.c;
        // x^0 = 1 exactly: skip a pow per step for the I controllers (DOP853's, SciPy's)
        let pi_term = if c.beta == 0.0 { 1.0 } else { self.err_prev.powf(c.beta) };
        let factor = (c.safety * err.powf(-self.alpha) * pi_term).clamp(c.fac_min, c.fac_max);
        self.err_prev = err.max(1e-4);
        if std::mem::take(&mut self.after_rejection) {
            factor.min(1.0)
        } else {
            factor
        }
    }

    fn rejected(&mut self, err: Option<f64>) -> f64 {
        self.after_rejection = true;
        match err {
            Some(err) => (self.c.safety * err.powf(-self.alpha)).max(self.c.fac_min),
            None => self.c.fac_min,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The I controller's ratio is safety err^(-1/(q+1)) within the bounds,
    /// and a step after a rejection does not grow.
    #[test]
    fn ratios_follow_the_formula_and_bounds() {
        let mut c = PiController::I_SCIPY.start(5);
        assert_eq!(c.accepted(1e-5), 0.9 * 1e-5f64.powf(-0.2));
        assert_eq!(c.accepted(1e-12), 10.0);
        assert_eq!(c.rejected(Some(3.0)), 0.9 * 3f64.powf(-0.2));
        assert_eq!(c.rejected(None), 0.2);
        assert_eq!(c.accepted(1e-5), 1.0);
        assert!(c.accepted(1e-5) > 1.0);
    }

    /// The PI term uses the previous accepted error: err_prev^beta.
    #[test]
    fn the_pi_term_remembers_the_last_error() {
        let mut c = PiController::HAIRER_DOPRI5.start(5);
        let alpha = 0.2 - 0.75 * 0.04;
        let first = c.accepted(0.5);
        assert_eq!(first, 0.9 * 0.5f64.powf(-alpha) * 1e-4f64.powf(0.04));
        assert_eq!(c.accepted(0.5), 0.9 * 0.5f64.powf(-alpha) * 0.5f64.powf(0.04));
    }
}
