//! The free arm under constant generalized forces as an [`OdeSystem`].
//!
//! State y = [theta_1..n, theta'_1..n] (absolute angles, length 2n);
//! y' = [theta', theta''(theta, theta', tau)] with tau fixed (absolute-angle
//! generalized forces; convert motor torques with
//! [`torque_relative_to_absolute`](super::joints::torque_relative_to_absolute)).

use super::chain::{check_len, PlanarChain};
use super::forward::{Algorithm, ChainWorkspace};
use super::linearize::Linearizer;
use crate::error::{CoreError, Result};
use crate::integrate::system::OdeSystem;

/// A [`PlanarChain`] driven by constant tau. `rhs` allocates nothing.
#[derive(Debug, Clone)]
pub struct FreeArm {
    chain: PlanarChain,
    tau: Vec<f64>,
    algorithm: Algorithm,
    ws: ChainWorkspace<f64>,
    /// Dual-number Jacobian-vector products for the exact y'' (made on first use).
    jvp: Option<Box<(Linearizer, Vec<f64>)>>,
}

impl FreeArm {
    /// The arm with constant `tau` (length n, finite; zeros for the
    /// unactuated arm), using the default [`Algorithm`].
    pub fn new(chain: PlanarChain, tau: Vec<f64>) -> Result<FreeArm> {
        check_len("tau", &tau, chain.n())?;
        if let Some(i) = tau.iter().position(|t| !t.is_finite()) {
            return Err(CoreError::invalid("tau", format!("entry {i} is {}; entries must be finite", tau[i])));
        }
        let ws = ChainWorkspace::new(chain.n());
        Ok(FreeArm { chain, tau, algorithm: Algorithm::default(), ws, jvp: None })
    }

    /// The unactuated arm (tau = 0).
    pub fn unactuated(chain: PlanarChain) -> FreeArm {
        let n = chain.n();
        FreeArm { chain, tau: vec![0.0; n], algorithm: Algorithm::default(), ws: ChainWorkspace::new(n), jvp: None }
    }

    /// The same arm solving forward dynamics with `algorithm`.
    pub fn with_algorithm(mut self, algorithm: Algorithm) -> FreeArm {
        self.algorithm = algorithm;
        self
    }

    /// The chain.
    pub fn chain(&self) -> &PlanarChain {
        &self.chain
    }

    /// The constant generalized forces (length n).
    pub fn tau(&self) -> &[f64] {
        &self.tau
    }
}

impl OdeSystem for FreeArm {
    fn dim(&self) -> usize {
        2 * self.chain.n()
    }

    fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        let n = self.chain.n();
        check_len("y", y, 2 * n)?;
        check_len("dydt", dydt, 2 * n)?;
        let (theta, dtheta) = y.split_at(n);
        let (dtheta_out, ddtheta) = dydt.split_at_mut(n);
        dtheta_out.copy_from_slice(dtheta);
        self.chain.forward_dynamics(theta, dtheta, &self.tau, ddtheta, self.algorithm, &mut self.ws)
    }

    /// y'' = (df/dy) f exactly, by one dual-number Jacobian-vector product
    /// (the system is autonomous: tau is constant).
    fn second_derivative(&mut self, _t: f64, y: &[f64], f: &[f64], out: &mut [f64]) -> Result<bool> {
        let n = self.chain.n();
        let (chain, algorithm) = (&self.chain, self.algorithm);
        let slot = self
            .jvp
            .get_or_insert_with(|| Box::new((Linearizer::with_algorithm(chain.clone(), algorithm), vec![0.0; 2 * n])));
        let (lin, scratch) = &mut **slot;
        lin.jvp(y, &self.tau, f, None, scratch, out)?;
        Ok(true)
    }
}
