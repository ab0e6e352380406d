//! The planar n-link chain: parameters, kinematics, energy, the terms of
//! `M(theta) theta'' + c(theta, theta') + G(theta) = tau` and the O(n)
//! recursive inverse dynamics. Angles are absolute (from the x-axis); the
//! module docs of [`crate::models`] give the formulas and their source.
//!
//! Shapes: `theta`, `dtheta`, `ddtheta`, `tau` have length n; matrices are
//! n x n, row-major; points are `[x, y]`.

use super::forward::ChainWorkspace;
use super::{Real, Scalar, STANDARD_GRAVITY};
use crate::error::{CoreError, Result};

/// A planar chain of n massless links with point masses at the link ends.
/// Immutable once built; construct with [`PlanarChain::new`] or
/// [`PlanarChain::with_gravity`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain {
    masses: Vec<f64>,
    lengths: Vec<f64>,
    g: f64,
    /// `tail[j] = S_j = sum_{i >= j} m_i` (0-based), the mass carried by link j.
    tail: Vec<f64>,
    /// `1 / l_k`, kept so that the O(n) forward dynamics divides once per link, not three times.
    inv_lengths: Vec<f64>,
}

/// `Err` naming `arg` unless `x.len() == n`.
pub(super) fn check_len<T>(arg: &str, x: &[T], n: usize) -> Result<()> {
    if x.len() == n {
        Ok(())
    } else {
        Err(CoreError::invalid(arg, format!("expected {n} entries (one per link), found {}", x.len())))
    }
}

fn check_positive(arg: &str, x: &[f64]) -> Result<()> {
    match x.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        None => Ok(()),
        Some(i) => Err(CoreError::invalid(arg, format!("entry {i} is {}; entries must be finite and > 0", x[i]))),
    }
}

impl PlanarChain {
    /// A chain with standard gravity g = 9.81. `masses[i]` sits at the end of
    /// link i of length `lengths[i]`; both must be finite, positive and of the
    /// same non-zero length.
    pub fn new(masses: Vec<f64>, lengths: Vec<f64>) -> Result<PlanarChain> {
        PlanarChain::with_gravity(masses, lengths, STANDARD_GRAVITY)
    }

    /// A chain with gravity `g` (any finite value; 0 for a free chain) along -y.
    pub fn with_gravity(masses: Vec<f64>, lengths: Vec<f64>, g: f64) -> Result<PlanarChain> {
        if masses.is_empty() {
            return Err(CoreError::invalid("masses", "the chain needs at least one link"));
        }
        check_len("lengths", &lengths, masses.len())?;
        check_positive("masses", &masses)?;
        check_positive("lengths", &lengths)?;
        if !g.is_finite() {
            return Err(CoreError::invalid("g", format!("must be finite, found {g}")));
        }
        let mut tail = masses.clone();
        for j in (0..tail.len().saturating_sub(1)).rev() {
            tail[j] += tail[j + 1];
        }
        let inv_lengths = lengths.iter().map(|l| l.recip()).collect();
        Ok(PlanarChain { masses, lengths, g, tail, inv_lengths })
    }

    /// Number of links n.
    pub fn n(&self) -> usize {
        self.masses.len()
    }

    /// Point masses m_i (length n).
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Link lengths l_i (length n).
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// Gravitational acceleration, acting along -y.
    pub fn g(&self) -> f64 {
        self.g
    }

    /// `1 / l_k` (length n).
    pub(super) fn inv_lengths(&self) -> &[f64] {
        &self.inv_lengths
    }

    /// S_j = sum_{i >= j} m_i (length n): the mass beyond joint j.
    pub fn tail_masses(&self) -> &[f64] {
        &self.tail
    }

    /// Positions p_i = sum_{j <= i} l_j (cos theta_j, sin theta_j) of the
    /// masses into `out` (length n): `out[i]` is the outer end of link i, so
    /// the joints are the origin and `out[..n-1]`, the end effector `out[n-1]`.
    pub fn positions<T: Scalar>(&self, theta: &[T], out: &mut [[T; 2]]) -> Result<()> {
        check_len("theta", theta, self.n())?;
        check_len("positions", out, self.n())?;
        let mut p = [T::zero(), T::zero()];
        for ((o, th), &l) in out.iter_mut().zip(theta).zip(&self.lengths) {
            let (s, c) = th.sin_cos();
            p = [p[0] + c * l, p[1] + s * l];
            *o = p;
        }
        Ok(())
    }

    /// The end effector p_n = sum_j l_j (cos theta_j, sin theta_j).
    pub fn end_effector<T: Scalar>(&self, theta: &[T]) -> Result<[T; 2]> {
        check_len("theta", theta, self.n())?;
        let mut p = [T::zero(), T::zero()];
        for (th, &l) in theta.iter().zip(&self.lengths) {
            let (s, c) = th.sin_cos();
            p = [p[0] + c * l, p[1] + s * l];
        }
        Ok(p)
    }

    /// Velocities v_i = sum_{j <= i} l_j theta'_j (-sin theta_j, cos theta_j)
    /// of the masses into `out` (length n).
    pub fn velocities<T: Scalar>(&self, theta: &[T], dtheta: &[T], out: &mut [[T; 2]]) -> Result<()> {
        check_len("theta", theta, self.n())?;
        check_len("dtheta", dtheta, self.n())?;
        check_len("velocities", out, self.n())?;
        let mut v = [T::zero(), T::zero()];
        for (i, o) in out.iter_mut().enumerate() {
            let (s, c) = theta[i].sin_cos();
            let w = dtheta[i] * self.lengths[i];
            v = [v[0] - s * w, v[1] + c * w];
            *o = v;
        }
        Ok(())
    }

    /// Kinetic energy T = sum_i m_i |v_i|^2 / 2, from the mass velocities
    /// (O(n); it does not use M).
    pub fn kinetic_energy<T: Scalar>(&self, theta: &[T], dtheta: &[T]) -> Result<T> {
        check_len("theta", theta, self.n())?;
        check_len("dtheta", dtheta, self.n())?;
        let mut v = [T::zero(), T::zero()];
        let mut e = T::zero();
        for i in 0..self.n() {
            let (s, c) = theta[i].sin_cos();
            let w = dtheta[i] * self.lengths[i];
            v = [v[0] - s * w, v[1] + c * w];
            e += (v[0] * v[0] + v[1] * v[1]) * (0.5 * self.masses[i]);
        }
        Ok(e)
    }

    /// Potential energy V = g sum_i m_i y_i (zero at the base height).
    pub fn potential_energy<T: Scalar>(&self, theta: &[T]) -> Result<T> {
        check_len("theta", theta, self.n())?;
        let mut y = T::zero();
        let mut e = T::zero();
        for ((th, &l), &m) in theta.iter().zip(&self.lengths).zip(&self.masses) {
            y += th.sin() * l;
            e += y * (self.g * m);
        }
        Ok(e)
    }

    /// Total energy E = sum_i m_i (|v_i|^2 / 2 + g y_i).
    pub fn energy<T: Scalar>(&self, theta: &[T], dtheta: &[T]) -> Result<T> {
        Ok(self.kinetic_energy(theta, dtheta)? + self.potential_energy(theta)?)
    }

    /// The mass matrix M_kq = l_k l_q cos(theta_k - theta_q) S_max(k,q) into
    /// `out` (n x n, row-major). O(n^2); `ws` holds cos and sin of theta.
    pub fn mass_matrix<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut ChainWorkspace<T>) -> Result<()> {
        let n = self.n();
        check_len("theta", theta, n)?;
        check_len("mass matrix", out, n * n)?;
        ws.fit(n);
        ws.load_trig(theta);
        self.fill_mass_matrix(&ws.trig, out);
        Ok(())
    }

    /// M from precomputed `trig[k] = [cos theta_k, sin theta_k]`; writes the
    /// lower triangle and mirrors it (`out` is n x n, row-major).
    pub(super) fn fill_mass_matrix<T: Scalar>(&self, trig: &[[T; 2]], out: &mut [T]) {
        let n = self.n();
        for k in 0..n {
            let [ck, sk] = trig[k];
            let lks = self.lengths[k] * self.tail[k];
            for q in 0..=k {
                let [cq, sq] = trig[q];
                let m = (ck * cq + sk * sq) * (lks * self.lengths[q]);
                out[k * n + q] = m;
                out[q * n + k] = m;
            }
        }
    }

    /// The Coriolis/centrifugal term
    /// c_k = sum_q l_k l_q sin(theta_k - theta_q) S_max(k,q) theta'_q^2 into
    /// `out` (length n). O(n^2), the formula as written.
    pub fn bias<T: Scalar>(&self, theta: &[T], dtheta: &[T], out: &mut [T], ws: &mut ChainWorkspace<T>) -> Result<()> {
        let n = self.n();
        check_len("theta", theta, n)?;
        check_len("dtheta", dtheta, n)?;
        check_len("bias", out, n)?;
        ws.fit(n);
        ws.load_trig(theta);
        self.fill_bias(&ws.trig, dtheta, out);
        Ok(())
    }

    pub(super) fn fill_bias<T: Scalar>(&self, trig: &[[T; 2]], dtheta: &[T], out: &mut [T]) {
        let n = self.n();
        for k in 0..n {
            let [ck, sk] = trig[k];
            let mut acc = T::zero();
            for q in 0..n {
                let [cq, sq] = trig[q];
                let w = self.lengths[q] * self.tail[k.max(q)];
                acc += (sk * cq - ck * sq) * dtheta[q] * dtheta[q] * w;
            }
            out[k] = acc * self.lengths[k];
        }
    }

    /// The gravity term G_k = g l_k cos(theta_k) S_k into `out` (length n).
    pub fn gravity<T: Scalar>(&self, theta: &[T], out: &mut [T]) -> Result<()> {
        check_len("theta", theta, self.n())?;
        check_len("gravity", out, self.n())?;
        for (k, o) in out.iter_mut().enumerate() {
            *o = theta[k].cos() * (self.g * self.lengths[k] * self.tail[k]);
        }
        Ok(())
    }

    /// Inverse dynamics tau = M theta'' + c + G into `tau` (length n): for two
    /// links in closed form (module `two_link`), otherwise by the O(n)
    /// Newton-Euler recursion: outward, the mass accelerations
    /// a_i = sum_{j <= i} l_j (theta''_j e_j - theta'_j^2 u_j) with
    /// u_j = (cos, sin) theta_j and e_j = (-sin, cos) theta_j; inward, the
    /// force carried by link k, f_k = sum_{i >= k} m_i (a_i + g y-hat), whose
    /// moment arm gives the generalized force tau_k = l_k e_k . f_k.
    pub fn inverse_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        ws: &mut ChainWorkspace<T>,
    ) -> Result<()> {
        let n = self.n();
        check_len("theta", theta, n)?;
        check_len("dtheta", dtheta, n)?;
        check_len("ddtheta", ddtheta, n)?;
        check_len("tau", tau, n)?;
        ws.fit(n);
        ws.load_trig(theta);
        self.inverse_dynamics_loaded(&ws.trig, dtheta, ddtheta, tau, &mut ws.vec2);
        Ok(())
    }

    /// [`PlanarChain::inverse_dynamics`] from `trig[k] = [cos theta_k, sin theta_k]`,
    /// every slice of length n: the closed form for two links
    /// (module `two_link`), the Newton-Euler recursion otherwise; `acc` is
    /// the recursion's scratch (length n).
    #[inline(always)]
    pub(crate) fn inverse_dynamics_loaded<T: Real>(
        &self,
        trig: &[[T; 2]],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        acc: &mut [[T; 2]],
    ) {
        if self.n() == 2 {
            self.two_link_inverse(trig, dtheta, ddtheta, tau);
        } else {
            self.newton_euler_loaded(trig, dtheta, ddtheta, tau, acc);
        }
    }

    /// The O(n) Newton-Euler recursion of [`PlanarChain::inverse_dynamics`]
    /// (arguments as for [`Self::inverse_dynamics_loaded`]).
    #[inline(always)]
    pub(crate) fn newton_euler_loaded<T: Real>(
        &self,
        trig: &[[T; 2]],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        acc: &mut [[T; 2]],
    ) {
        let z = T::splat(0.0);
        let mut a = [z, z];
        for i in 0..self.n() {
            let [c, s] = trig[i];
            let (at, ar) = (ddtheta[i] * self.lengths[i], dtheta[i] * dtheta[i] * self.lengths[i]);
            // mul_add fuses only in Lanes (Real::mul_add): for f64 these are the formulas as written
            a = [(-c).mul_add(ar, (-s).mul_add(at, a[0])), (-s).mul_add(ar, c.mul_add(at, a[1]))];
            acc[i] = [a[0], a[1] + self.g];
        }
        let mut f = [z, z];
        for k in (0..self.n()).rev() {
            let [c, s] = trig[k];
            let m = T::splat(self.masses[k]);
            f = [acc[k][0].mul_add(m, f[0]), acc[k][1].mul_add(m, f[1])];
            tau[k] = c.mul_add(f[1], -(s * f[0])) * self.lengths[k];
        }
    }

    /// G_k = g l_k S_k cos theta_k from `trig` (length n each).
    #[inline(always)]
    pub(crate) fn gravity_loaded<T: Real>(&self, trig: &[[T; 2]], out: &mut [T]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = trig[k][0] * (self.g * self.lengths[k] * self.tail[k]);
        }
    }
}
