//! Forward dynamics theta'' = M^-1 (tau - c - G) of the planar chain, three ways:
//!
//! - [`Algorithm::Auto`] (the default): the closed form for two links
//!   (module `two_link`), the articulated-body recursion otherwise;
//! - [`Algorithm::ArticulatedBody`]: an O(n) articulated-body
//!   recursion written directly in absolute angles (derivation below);
//! - [`Algorithm::MassMatrix`]: form M, c and G from their formulas (O(n^2))
//!   and solve with a Cholesky factorization (O(n^3)).
//!
//! Both are generic over [`Scalar`] and allocate nothing once a
//! [`ChainWorkspace`] of the right size exists.
//!
//! ## The O(n) recursion
//! Let u_k = (cos, sin) theta_k, e_k = (-sin, cos) theta_k, a_{k-1} the
//! acceleration of joint k (the inner end of link k, a_0 = 0) and f_k the
//! force link k passes to mass k. Then
//! a_k = a_{k-1} + l_k theta''_k e_k + kappa_k with kappa_k = -l_k theta'_k^2 u_k,
//! f_k = m_k (a_k + g y-hat) + f_{k+1}, and, link k being massless,
//! tau_k = l_k e_k . f_k. Inward from f_{n+1} = 0 one finds
//! f_{k+1} = Phi_{k+1} a_k + beta_{k+1}; with P_k = m_k I + Phi_{k+1} and
//! p_k = m_k g y-hat + beta_{k+1} the joint equation gives
//!
//! ```text
//! theta''_k = (tau_k - l_k e_k . (P_k (a_{k-1} + kappa_k) + p_k)) / (l_k^2 e_k . P_k e_k)
//! Phi_k     = P_k - P_k e_k e_k^T P_k / (e_k . P_k e_k)     (rank one: Phi_k e_k = 0)
//! beta_k    = Phi_k kappa_k + p_k + P_k e_k (tau_k / l_k - e_k . p_k) / (e_k . P_k e_k)
//! ```
//!
//! so an inward pass builds (P_k, p_k) and an outward pass yields theta''_k and
//! a_k. The pivot l_k^2 e.P e >= l_k^2 m_k > 0. For the outermost link
//! P_n = m_n I, so e.P e = m_n and Phi_n = m_n u_n u_n^T exactly (|e| = 1): the
//! recursion starts there without a division.

use super::chain::{check_len, PlanarChain};
use super::{Real, Scalar};
use crate::error::{CoreError, Result};

/// How [`PlanarChain::forward_dynamics`] solves for theta''.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// The fastest exact route: for two links the closed form of
    /// the module `two_link` (a third of the recursion's arithmetic), otherwise
    /// [`Algorithm::ArticulatedBody`].
    #[default]
    Auto,
    /// O(n) articulated-body recursion (the `#[ignore]`d timing test of this
    /// module compares it with [`Algorithm::MassMatrix`] from n = 1 to 1000).
    ArticulatedBody,
    /// Form M (O(n^2)) and solve M theta'' = tau - c - G by Cholesky (O(n^3)).
    MassMatrix,
}

/// Reusable scratch space for the chain's dynamics routines. Built for n
/// links by [`ChainWorkspace::new`]; a routine given a workspace of another
/// size resizes it (allocating once). The n x n buffer of
/// [`Algorithm::MassMatrix`] is allocated by its first use, after which no
/// routine allocates.
#[derive(Debug, Clone)]
pub struct ChainWorkspace<T> {
    n: usize,
    /// `[cos theta_k, sin theta_k]`.
    pub(super) trig: Vec<[T; 2]>,
    /// Articulated inertias P_k as `[xx, xy, yy]`.
    pub(super) inertia: Vec<[T; 3]>,
    /// Per-link 2-vectors: p_k (forward dynamics) or a_k + g y-hat (inverse).
    pub(super) vec2: Vec<[T; 2]>,
    /// 1 / (l_k^2 e_k . P_k e_k), the reciprocal pivots of the recursion.
    inv_pivot: Vec<T>,
    /// n x n, row-major: M, then its Cholesky factor (lower triangle).
    matrix: Vec<T>,
    /// tau - c - G, then the solution.
    rhs: Vec<T>,
}

impl<T: Real> ChainWorkspace<T> {
    /// Scratch space for a chain of `n` links.
    pub fn new(n: usize) -> ChainWorkspace<T> {
        let z = T::splat(0.0);
        ChainWorkspace {
            n,
            trig: vec![[z; 2]; n],
            inertia: vec![[z; 3]; n],
            vec2: vec![[z; 2]; n],
            inv_pivot: vec![z; n],
            matrix: Vec::new(),
            rhs: vec![z; n],
        }
    }

    /// The number of links this workspace is sized for.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Resize for n links if needed (allocates only on a size change).
    pub(super) fn fit(&mut self, n: usize) {
        if self.n != n {
            *self = ChainWorkspace::new(n);
        }
    }

    /// `[cos theta_k, sin theta_k]`, as the O(n) routines read them.
    pub(crate) fn trig_mut(&mut self) -> &mut [[T; 2]] {
        &mut self.trig
    }

    pub(crate) fn trig(&self) -> &[[T; 2]] {
        &self.trig
    }

    /// The trig and a per-link scratch of 2-vectors (the inverse dynamics' accelerations).
    pub(crate) fn trig_and_scratch_mut(&mut self) -> (&[[T; 2]], &mut [[T; 2]]) {
        (&self.trig, &mut self.vec2)
    }
}

impl<T: Scalar> ChainWorkspace<T> {
    pub(super) fn load_trig(&mut self, theta: &[T]) {
        for (t, th) in self.trig.iter_mut().zip(theta) {
            let (s, c) = th.sin_cos();
            *t = [c, s];
        }
    }
}

impl PlanarChain {
    /// Forward dynamics: theta'' (into `ddtheta`, length n) from theta,
    /// theta' and the absolute-angle generalized forces tau (all length n),
    /// with the chosen algorithm. Errors name a slice of the wrong length; the
    /// Cholesky route also fails if M is not numerically positive definite
    /// (non-finite input).
    pub fn forward_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        algorithm: Algorithm,
        ws: &mut ChainWorkspace<T>,
    ) -> Result<()> {
        let n = self.n();
        check_len("theta", theta, n)?;
        check_len("dtheta", dtheta, n)?;
        check_len("tau", tau, n)?;
        check_len("ddtheta", ddtheta, n)?;
        ws.fit(n);
        ws.load_trig(theta);
        match algorithm {
            Algorithm::Auto => {
                self.forward_dynamics_loaded(dtheta, tau, ddtheta, ws);
                Ok(())
            }
            Algorithm::ArticulatedBody => {
                self.articulated(dtheta, tau, ddtheta, ws);
                Ok(())
            }
            Algorithm::MassMatrix => self.mass_matrix_solve(dtheta, tau, ddtheta, ws),
        }
    }

    /// [`Algorithm::Auto`]'s forward dynamics with `ws.trig` already loaded
    /// for theta and every slice of length n (the closed loop's entry: it
    /// loads the trig once for the law and the plant, and checks the lengths
    /// once).
    #[inline(always)]
    pub(crate) fn forward_dynamics_loaded<T: Real>(
        &self,
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut ChainWorkspace<T>,
    ) {
        if self.n() == 2 {
            self.two_link_forward(&ws.trig, dtheta, tau, ddtheta);
        } else {
            self.articulated(dtheta, tau, ddtheta, ws);
        }
    }

    /// The O(n) articulated-body recursion (arguments as for
    /// [`Self::forward_dynamics_loaded`]).
    #[inline(always)]
    pub(crate) fn articulated<T: Real>(&self, dtheta: &[T], tau: &[T], ddtheta: &mut [T], ws: &mut ChainWorkspace<T>) {
        self.articulated_inward(dtheta, tau, ws);
        self.articulated_outward(dtheta, tau, ddtheta, ws);
    }

    /// Inward pass: P_k into `ws.inertia[k]`, p_k into `ws.vec2[k]`, the
    /// reciprocal pivot into `ws.inv_pivot[k]`. (Written with mul_add, which
    /// fuses only in Lanes: the same numbers as the formulas for f64.)
    #[inline(always)]
    fn articulated_inward<T: Real>(&self, dtheta: &[T], tau: &[T], ws: &mut ChainWorkspace<T>) {
        let z = T::splat(0.0);
        let n = self.n();
        // the outermost link: P = m I, so e . P e = m exactly and P e / (e . P e) = e;
        // Phi = m (I - e e^T) = m u u^T with u = (c, s): no division, and Phi e = 0 exactly
        let (k, m) = (n - 1, self.masses()[n - 1]);
        let [c, s] = ws.trig[k];
        let (pm, pv) = ([z + m, z, z + m], [z, z + self.g() * m]);
        (ws.inertia[k], ws.vec2[k]) = (pm, pv);
        let inv_l = self.inv_lengths()[k];
        ws.inv_pivot[k] = T::splat(inv_l * inv_l / m);
        let mut phi = [c * c * m, c * s * m, s * s * m];
        let mut beta = self.inward_bias(k, &phi, (-s, c), pv, dtheta[k], tau[k], [c, s]);
        for k in (0..n - 1).rev() {
            let m = self.masses()[k];
            let [c, s] = ws.trig[k];
            let pm = [phi[0] + m, phi[1], phi[2] + m];
            let pv = [beta[0], beta[1] + self.g() * m];
            (ws.inertia[k], ws.vec2[k]) = (pm, pv);
            let pe = [pm[1].mul_add(c, -(pm[0] * s)), pm[2].mul_add(c, -(pm[1] * s))];
            let inv_epe = pe[1].mul_add(c, -(pe[0] * s)).recip();
            let inv_l = self.inv_lengths()[k];
            ws.inv_pivot[k] = inv_epe * (inv_l * inv_l);
            let (pe0, pe1) = (pe[0] * inv_epe, pe[1] * inv_epe);
            phi = [(-pe[0]).mul_add(pe0, pm[0]), (-pe[0]).mul_add(pe1, pm[1]), (-pe[1]).mul_add(pe1, pm[2])];
            beta = self.inward_bias(k, &phi, (pe0, pe1), pv, dtheta[k], tau[k], [c, s]);
        }
    }

    /// beta_k = Phi_k kappa_k + p_k + (P_k e_k / e.P e) (tau_k / l_k - e_k . p_k).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn inward_bias<T: Real>(
        &self,
        k: usize,
        phi: &[T; 3],
        (pe0, pe1): (T, T),
        pv: [T; 2],
        dtheta: T,
        tau: T,
        [c, s]: [T; 2],
    ) -> [T; 2] {
        let w2l = dtheta * dtheta * (-self.lengths()[k]);
        let kappa = [c * w2l, s * w2l];
        let r = tau.mul_add(T::splat(self.inv_lengths()[k]), -pv[1].mul_add(c, -(pv[0] * s)));
        [
            pe0.mul_add(r, phi[0].mul_add(kappa[0], phi[1] * kappa[1]) + pv[0]),
            pe1.mul_add(r, phi[1].mul_add(kappa[0], phi[2] * kappa[1]) + pv[1]),
        ]
    }

    /// Outward pass: theta''_k and the joint accelerations a_k.
    #[inline(always)]
    fn articulated_outward<T: Real>(&self, dtheta: &[T], tau: &[T], ddtheta: &mut [T], ws: &ChainWorkspace<T>) {
        let mut a = [T::splat(0.0); 2];
        for k in 0..self.n() {
            let l = self.lengths()[k];
            let [c, s] = ws.trig[k];
            let (pm, pv) = (ws.inertia[k], ws.vec2[k]);
            let w2l = dtheta[k] * dtheta[k] * (-l);
            let b = [c.mul_add(w2l, a[0]), s.mul_add(w2l, a[1])];
            let f = [pm[0].mul_add(b[0], pm[1] * b[1]) + pv[0], pm[1].mul_add(b[0], pm[2] * b[1]) + pv[1]];
            let dd = (-f[1].mul_add(c, -(f[0] * s))).mul_add(T::splat(l), tau[k]) * ws.inv_pivot[k];
            ddtheta[k] = dd;
            let dl = dd * l;
            a = [(-s).mul_add(dl, b[0]), c.mul_add(dl, b[1])];
        }
    }

    /// M theta'' = tau - c - G by Cholesky (trig already loaded).
    fn mass_matrix_solve<T: Scalar>(
        &self,
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut ChainWorkspace<T>,
    ) -> Result<()> {
        let n = self.n();
        if ws.matrix.len() != n * n {
            ws.matrix = vec![T::zero(); n * n];
        }
        self.fill_mass_matrix(&ws.trig, &mut ws.matrix);
        self.fill_bias(&ws.trig, dtheta, &mut ws.rhs);
        let weights = self.lengths().iter().zip(self.tail_masses()).map(|(l, s)| self.g() * l * s);
        for (((r, &t), [c, _]), w) in ws.rhs.iter_mut().zip(tau).zip(&ws.trig).zip(weights) {
            *r = t - *r - *c * w;
        }
        cholesky_in_place(&mut ws.matrix, n)?;
        cholesky_solve(&ws.matrix, n, &mut ws.rhs);
        ddtheta.copy_from_slice(&ws.rhs);
        Ok(())
    }
}

/// Overwrite the lower triangle of the symmetric n x n row-major `a` with L,
/// a = L L^T. Fails unless every pivot is positive.
pub(super) fn cholesky_in_place<T: Scalar>(a: &mut [T], n: usize) -> Result<()> {
    for j in 0..n {
        let (upto, below) = a.split_at_mut((j + 1) * n);
        let row_j = &mut upto[j * n..];
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if d.re().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(CoreError::invalid("theta", format!("the mass matrix is not positive definite (pivot {j})")));
        }
        row_j[j] = d.sqrt();
        let row_j = &upto[j * n..];
        for row_i in below.chunks_exact_mut(n) {
            row_i[j] = (row_i[j] - dot(&row_i[..j], &row_j[..j])) / row_j[j];
        }
    }
    Ok(())
}

/// Solve L L^T x = b in place (`l` from [`cholesky_in_place`]).
pub(super) fn cholesky_solve<T: Scalar>(l: &[T], n: usize, b: &mut [T]) {
    for i in 0..n {
        let row = &l[i * n..i * n + n];
        b[i] = (b[i] - dot(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

fn dot<T: Scalar>(x: &[T], y: &[T]) -> T {
    x.iter().zip(y).fold(T::zero(), |acc, (a, b)| acc + *a * *b)
}
