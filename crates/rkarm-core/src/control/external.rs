//! A torque of the user's own on the plant: friction, a spring, a disturbance, a payload's
//! pull. A compiled function of the arm's state, added to whatever the controller commands
//! (or holds), so theta'' = M^-1 (tau + tau_ext - c - G).
//!
//! The C signature (s = [theta, theta'], 2n values; tau_ext n values; p the parameters):
//!
//! ```c
//! void tau_ext(double t, const double *s, double *tau_ext, const double *p);
//! ```
//!
//! The applied torque a run records stays the controller's (limited, held): the external
//! torque is the world's, not the actuators'.

use super::law::CompiledLaw;
use crate::error::Result;
use crate::integrate::compiled::RhsFn;
use crate::models::Real;

/// tau_ext(t, theta, theta'; p) through a C function pointer, one parameter vector per lane.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalTorque(CompiledLaw);

impl ExternalTorque {
    /// The external torque `fun` with parameters `params`.
    ///
    /// # Safety
    /// `fun` has the C signature above, reads 2n values of s and `params.len()` of p, writes n
    /// of tau_ext, keeps no pointer after it returns, and may be called from any thread.
    pub unsafe fn new(fun: RhsFn, params: Vec<f64>) -> Result<ExternalTorque> {
        Ok(ExternalTorque(CompiledLaw::new(fun, params)?))
    }

    /// The external torques of N runs as one (None if their functions differ).
    pub(crate) fn pack(terms: &[&ExternalTorque]) -> Option<ExternalTorque> {
        let calls: Vec<&CompiledLaw> = terms.iter().map(|e| &e.0).collect();
        CompiledLaw::pack(&calls).map(ExternalTorque)
    }

    /// Whether `other` calls the same function (whatever its parameters).
    pub(crate) fn same_function(&self, other: &ExternalTorque) -> bool {
        self.0.same_function(&other.0)
    }

    /// tau_ext at (t, theta, theta') into `out`, lane by lane (`flat`: 3n values of scratch).
    #[inline(always)]
    pub(crate) fn torque<T: Real>(&self, t: f64, theta: &[T], dtheta: &[T], out: &mut [T], flat: &mut Vec<f64>) {
        let n = theta.len();
        flat.resize(3 * n, 0.0);
        for r in 0..T::LANES {
            for i in 0..n {
                flat[i] = theta[i].lane(r);
                flat[n + i] = dtheta[i].lane(r);
            }
            self.0.call(t, r, flat, 2, n);
            for i in 0..n {
                out[i].set_lane(r, flat[2 * n + i]);
            }
        }
    }
}
