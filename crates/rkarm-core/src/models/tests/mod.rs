//! Tests of the planar chain. Shared helpers here: a seeded generator, random
//! chains and states, a classical RK4 written independently of the crate's
//! stepper, and small matrix utilities.

mod arm;
mod dynamics;
mod energy;
mod errors;
mod forward;
mod joints;
mod linearize;
mod pendulum;
mod timing;

use super::{Algorithm, PlanarChain};
use crate::integrate::system::OdeSystem;

/// Every forward-dynamics algorithm (at n = 2, `Auto` is the closed form, the others are not).
pub(super) const ALGORITHMS: [Algorithm; 3] = [Algorithm::Auto, Algorithm::ArticulatedBody, Algorithm::MassMatrix];

/// SplitMix64: a small, seeded, reproducible generator.
pub(super) struct Rng(u64);

impl Rng {
    pub(super) fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub(super) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(super) fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

/// A chain of n links with masses in [0.5, 2), lengths in [0.5, 1.5), g = 9.81.
pub(super) fn random_chain(rng: &mut Rng, n: usize) -> PlanarChain {
    PlanarChain::new(rng.vec(n, 0.5, 2.0), rng.vec(n, 0.5, 1.5)).unwrap()
}

/// (theta, theta', tau): angles in [-pi, pi), rates in [-2, 2), forces in [-5, 5).
pub(super) fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let pi = std::f64::consts::PI;
    (rng.vec(n, -pi, pi), rng.vec(n, -2.0, 2.0), rng.vec(n, -5.0, 5.0))
}

/// Classical RK4 with `steps` steps of size h from y; calls `observe(y)`
/// after every step (and once at the start).
pub(super) fn rk4<S: OdeSystem>(sys: &mut S, y: &mut [f64], h: f64, steps: usize, mut observe: impl FnMut(&[f64])) {
    let d = y.len();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
        (vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    observe(y);
    for s in 0..steps {
        let t = s as f64 * h;
        sys.rhs(t, y, &mut k1).unwrap();
        axpy(y, 0.5 * h, &k1, &mut tmp);
        sys.rhs(t + 0.5 * h, &tmp, &mut k2).unwrap();
        axpy(y, 0.5 * h, &k2, &mut tmp);
        sys.rhs(t + 0.5 * h, &tmp, &mut k3).unwrap();
        axpy(y, h, &k3, &mut tmp);
        sys.rhs(t + h, &tmp, &mut k4).unwrap();
        for i in 0..d {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        observe(y);
    }
}

fn axpy(y: &[f64], a: f64, x: &[f64], out: &mut [f64]) {
    for ((o, yi), xi) in out.iter_mut().zip(y).zip(x) {
        *o = yi + a * xi;
    }
}

/// (A x) for A n x n row-major.
pub(super) fn matvec(a: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum()).collect()
}

/// max_i |a_i - b_i| / max(max_i |b_i|, floor).
pub(super) fn rel_err(a: &[f64], b: &[f64], floor: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(floor, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}
