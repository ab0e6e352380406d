//! Closed-form dynamics of the two-link chain (n = 2): the arm of the papers
//! and of most gain studies, where the general O(n) recursions spend three
//! times the arithmetic they need.
//!
//! With `c_k, s_k = cos, sin theta_k` (absolute angles), `S_1 = m_1 + m_2`,
//! `k = m_2 l_1 l_2`, `cos d = c_1 c_2 + s_1 s_2` and
//! `sin d = s_1 c_2 - c_1 s_2` (d = theta_1 - theta_2), the model's formulas
//! ([`crate::models`]) read
//!
//! ```text
//! M = [[S_1 l_1^2, k cos d], [k cos d, m_2 l_2^2]]
//! c + G = [ k sin d theta_2'^2 + g S_1 l_1 c_1,  -k sin d theta_1'^2 + g m_2 l_2 c_2]
//! det M = S_1 m_2 l_1^2 l_2^2 - k^2 cos^2 d = k^2 (m_1 / m_2 + sin^2 d)
//! ```
//!
//! The last form (from `1 - cos^2 d = sin^2 d`) has no cancellation: det M
//! is positive to full relative accuracy at every pose, whereas
//! `M_11 M_22 - M_12^2` loses digits when `m_1 << m_2` and the links align.
//! Forward dynamics is then Cramer's rule on `M theta'' = tau - c - G`.
//!
//! Per evaluation this is about 30 operations and one division, against
//! about 100 and one division for the Newton-Euler and articulated-body
//! recursions together; the closed loop of a computed-torque law runs both
//! (`cargo run --release -p rkarm-core --example batch_timing` times it).
//! The tests check both forms against the recursions and against M, c and G
//! assembled from their formulas.

use super::chain::PlanarChain;
use super::Real;

/// The pose-dependent part of the two-link terms: `M_12 = k cos d`, `k sin d` and `c + G`.
#[inline(always)]
fn coupling_and_bias<T: Real>(chain: &PlanarChain, trig: &[[T; 2]], dtheta: &[T]) -> (T, T, [T; 2]) {
    let ([c1, s1], [c2, s2]) = (trig[0], trig[1]);
    let (l, m, g) = (chain.lengths(), chain.masses(), chain.g());
    let k = m[1] * l[0] * l[1];
    let m12 = c1.mul_add(c2, s1 * s2) * k;
    let k_sin_d = s1.mul_add(c2, -(c1 * s2)) * k;
    let b1 = (k_sin_d * dtheta[1]).mul_add(dtheta[1], c1 * (g * l[0] * chain.tail_masses()[0]));
    let b2 = (-(k_sin_d * dtheta[0])).mul_add(dtheta[0], c2 * (g * l[1] * m[1]));
    (m12, k_sin_d, [b1, b2])
}

impl PlanarChain {
    /// tau = M theta'' + c + G for two links, from `trig[k] = [cos, sin] theta_k`
    /// (every slice of length 2).
    #[inline(always)]
    pub(crate) fn two_link_inverse<T: Real>(&self, trig: &[[T; 2]], dtheta: &[T], ddtheta: &[T], tau: &mut [T]) {
        let (m12, _, [b1, b2]) = coupling_and_bias(self, trig, dtheta);
        let (l, m) = (self.lengths(), self.masses());
        let (m11, m22) = (self.tail_masses()[0] * l[0] * l[0], m[1] * l[1] * l[1]);
        tau[0] = m12.mul_add(ddtheta[1], ddtheta[0].mul_add(T::splat(m11), b1));
        tau[1] = m12.mul_add(ddtheta[0], ddtheta[1].mul_add(T::splat(m22), b2));
    }

    /// theta'' = M^-1 (tau - c - G) for two links by Cramer's rule with the
    /// cancellation-free det M (module docs); `trig` as for [`Self::two_link_inverse`].
    #[inline(always)]
    pub(crate) fn two_link_forward<T: Real>(&self, trig: &[[T; 2]], dtheta: &[T], tau: &[T], ddtheta: &mut [T]) {
        let (m12, k_sin_d, [b1, b2]) = coupling_and_bias(self, trig, dtheta);
        let (l, m) = (self.lengths(), self.masses());
        let (m11, m22) = (self.tail_masses()[0] * l[0] * l[0], m[1] * l[1] * l[1]);
        let k = m[1] * l[0] * l[1];
        let inv_det = k_sin_d.mul_add(k_sin_d, T::splat(k * k * (m[0] / m[1]))).recip();
        let (r1, r2) = (tau[0] - b1, tau[1] - b2);
        ddtheta[0] = (-m12).mul_add(r2, r1 * m22) * inv_det;
        ddtheta[1] = (-m12).mul_add(r1, r2 * m11) * inv_det;
    }
}
