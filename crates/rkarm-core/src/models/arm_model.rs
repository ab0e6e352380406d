//! What the closed loop, the control laws, the packs and the batches ask of
//! an arm: [`ArmModel`], joint-space rigid-body dynamics
//! `M(q) q'' + c(q, q') + G(q) = tau` over any scalar.
//!
//! A model splits each evaluation in two, as [`PlanarChain`] always did:
//! [`ArmModel::load`] computes what depends on the joint positions alone
//! (the planar chain: cos and sin of every angle) into the model's
//! [`ArmModel::Workspace`], once per evaluation, and the `*_loaded` routines
//! read it. The law's model and the plant then share that work when
//! [`ArmModel::shares_loaded`] says so. The loaded routines are generic over
//! [`Real`], so one body of code serves a single run (`Lanes<1>`), a pack of
//! runs in SIMD lanes (`Lanes<N>`) and dual numbers; they check nothing
//! (every slice has length [`ArmModel::dof`]). The checked entries
//! (`mass_matrix`, `bias`, ...) take the positions, check every length and
//! load the workspace themselves.
//!
//! Adding an arm is implementing this trait: the closed loop
//! ([`crate::control::ClosedLoop`]), every law, batches and packs then take it
//! unchanged (`docs/architecture.md`, "How to add an arm model").

use super::lanes::{as_run_pairs_mut, as_run_slice, Lanes, Real};
use super::{trig, ChainWorkspace, PlanarChain, Scalar};
use crate::error::Result;
use std::fmt::Debug;

/// An arm's joint-space dynamics, generic over the scalar (see the module docs).
///
/// Shapes: positions, rates, accelerations and torques have length
/// [`dof`](Self::dof); the mass matrix is dof x dof, row-major.
pub trait ArmModel: Clone + Debug + PartialEq + Send + Sync {
    /// What [`load`](Self::load) computes at the positions and the loaded
    /// routines read, with their scratch (nothing is allocated per call).
    type Workspace<T: Real>: Clone + Debug + Send + Sync;

    /// SIMD vectors per number when a batch steps this model's runs
    /// together ([`crate::control::simulate_batch`]): 3 (12 runs per pack
    /// with AVX2) or 1 (4 runs), the only two the pack kernels are compiled
    /// for. More vectors hide the latency of the recursions' dependent
    /// operations; fewer keep a pack's workspace in registers and the
    /// first-level cache. A model whose per-body data are large (the tree's
    /// 6x6 articulated inertias) is faster with 1.
    const PACK_VECTORS: usize = 3;

    /// Degrees of freedom (joints).
    fn dof(&self) -> usize;

    /// A workspace for this model's routines.
    fn workspace<T: Real>(&self) -> Self::Workspace<T>;

    /// The position-dependent quantities at `theta` (one run or a pack of
    /// runs) into `ws`.
    fn load<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut Self::Workspace<Lanes<N>>);

    /// Whether a workspace loaded by `self` serves `other` too (the law's
    /// model and the plant): then the closed loop loads once per evaluation.
    fn shares_loaded(&self, other: &Self) -> bool {
        self == other
    }

    /// q'' = M^-1 (tau - c - G) into `ddtheta`, `ws` loaded at the positions.
    fn forward_dynamics_loaded<T: Real>(&self, dtheta: &[T], tau: &[T], ddtheta: &mut [T], ws: &mut Self::Workspace<T>);

    /// tau = M q'' + c + G into `tau`, `ws` loaded at the positions.
    fn inverse_dynamics_loaded<T: Real>(&self, dtheta: &[T], ddtheta: &[T], tau: &mut [T], ws: &mut Self::Workspace<T>);

    /// G(q) into `out`, `ws` loaded at the positions.
    fn gravity_loaded<T: Real>(&self, out: &mut [T], ws: &mut Self::Workspace<T>);

    /// q'' = M^-1 (tau - c) into `ddtheta`, `ws` loaded at the positions:
    /// the forward dynamics with G(q) cancelled, as PD + gravity on the
    /// nominal model commands it (the law's G and the plant's cancel
    /// exactly). `g` is scratch of length dof. By default G is added to tau
    /// and the forward dynamics subtracts it again (the same bits as the law
    /// followed by [`forward_dynamics_loaded`](Self::forward_dynamics_loaded));
    /// a model whose recursion takes gravity as a parameter (the tree: its
    /// base acceleration) leaves it out instead and saves the G(q) pass.
    #[inline(always)]
    fn forward_dynamics_gravity_cancelled_loaded<T: Real>(
        &self,
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut Self::Workspace<T>,
        g: &mut [T],
    ) {
        self.gravity_loaded(g, ws);
        for (gi, t) in g.iter_mut().zip(tau) {
            *gi = *t + *gi;
        }
        self.forward_dynamics_loaded(dtheta, g, ddtheta, ws);
    }

    /// M(q) into `out` (dof x dof, row-major).
    fn mass_matrix<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut Self::Workspace<T>) -> Result<()>;

    /// c(q, q') (Coriolis and centrifugal) into `out`.
    fn bias<T: Scalar>(&self, theta: &[T], dtheta: &[T], out: &mut [T], ws: &mut Self::Workspace<T>) -> Result<()>;

    /// G(q) into `out`.
    fn gravity<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut Self::Workspace<T>) -> Result<()>;

    /// tau = M q'' + c + G into `tau`.
    fn inverse_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        ws: &mut Self::Workspace<T>,
    ) -> Result<()>;

    /// q'' = M^-1 (tau - c - G) into `ddtheta`, by the model's default algorithm.
    fn forward_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut Self::Workspace<T>,
    ) -> Result<()>;

    /// Forward kinematics for drawing: the base, then the far end of every
    /// link in order (the last is the end effector), as 3-D points (length dof + 1).
    fn frame_origins(&self, theta: &[f64]) -> Result<Vec<[f64; 3]>>;
}

impl ArmModel for PlanarChain {
    type Workspace<T: Real> = ChainWorkspace<T>;

    fn dof(&self) -> usize {
        self.n()
    }

    fn workspace<T: Real>(&self) -> ChainWorkspace<T> {
        ChainWorkspace::new(self.n())
    }

    /// cos and sin of every angle: a single run's through the vectorised
    /// [`trig::load_cos_sin`] (across joints), a pack's lane-wise (across
    /// runs); the two give the same bits.
    #[inline(always)]
    fn load<const N: usize>(&self, theta: &[Lanes<N>], ws: &mut ChainWorkspace<Lanes<N>>) {
        if let (Some(theta), Some(out)) = (as_run_slice(theta), as_run_pairs_mut(ws.trig_mut())) {
            trig::load_cos_sin(theta, out);
            return;
        }
        for (cs, th) in ws.trig_mut().iter_mut().zip(theta) {
            let (sin, cos) = trig::sin_cos_lanes(&th.0);
            *cs = [Lanes(cos), Lanes(sin)];
        }
    }

    /// The loaded trig depends on the angles alone: any chain of as many links reads it.
    fn shares_loaded(&self, other: &PlanarChain) -> bool {
        self.n() == other.n()
    }

    #[inline(always)]
    fn forward_dynamics_loaded<T: Real>(&self, dtheta: &[T], tau: &[T], ddtheta: &mut [T], ws: &mut ChainWorkspace<T>) {
        PlanarChain::forward_dynamics_loaded(self, dtheta, tau, ddtheta, ws);
    }

    #[inline(always)]
    fn inverse_dynamics_loaded<T: Real>(&self, dtheta: &[T], ddtheta: &[T], tau: &mut [T], ws: &mut ChainWorkspace<T>) {
        let (trig, acc) = ws.trig_and_scratch_mut();
        PlanarChain::inverse_dynamics_loaded(self, trig, dtheta, ddtheta, tau, acc);
    }

    #[inline(always)]
    fn gravity_loaded<T: Real>(&self, out: &mut [T], ws: &mut ChainWorkspace<T>) {
        PlanarChain::gravity_loaded(self, ws.trig(), out);
    }

    fn mass_matrix<T: Scalar>(&self, theta: &[T], out: &mut [T], ws: &mut ChainWorkspace<T>) -> Result<()> {
        PlanarChain::mass_matrix(self, theta, out, ws)
    }

    fn bias<T: Scalar>(&self, theta: &[T], dtheta: &[T], out: &mut [T], ws: &mut ChainWorkspace<T>) -> Result<()> {
        PlanarChain::bias(self, theta, dtheta, out, ws)
    }

    fn gravity<T: Scalar>(&self, theta: &[T], out: &mut [T], _ws: &mut ChainWorkspace<T>) -> Result<()> {
        PlanarChain::gravity(self, theta, out)
    }

    fn inverse_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        ddtheta: &[T],
        tau: &mut [T],
        ws: &mut ChainWorkspace<T>,
    ) -> Result<()> {
        PlanarChain::inverse_dynamics(self, theta, dtheta, ddtheta, tau, ws)
    }

    fn forward_dynamics<T: Scalar>(
        &self,
        theta: &[T],
        dtheta: &[T],
        tau: &[T],
        ddtheta: &mut [T],
        ws: &mut ChainWorkspace<T>,
    ) -> Result<()> {
        PlanarChain::forward_dynamics(self, theta, dtheta, tau, ddtheta, super::Algorithm::Auto, ws)
    }

    /// The origin, then the masses at the link ends, in the plane z = 0.
    fn frame_origins(&self, theta: &[f64]) -> Result<Vec<[f64; 3]>> {
        let mut p = vec![[0.0; 2]; self.n()];
        self.positions(theta, &mut p)?;
        Ok(std::iter::once([0.0; 3]).chain(p.iter().map(|&[x, y]| [x, y, 0.0])).collect())
    }
}
