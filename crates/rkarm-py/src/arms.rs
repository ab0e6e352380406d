//! The arm kinds the binding's closed loop runs: one variant per core arm
//! model that has a Python class (today the planar chain's
//! `CorePlanarChain`). The core's closed loop, laws, batches and packs are
//! generic over `ArmModel`; the binding picks the kind once per call
//! ([`with_arm_loop!`]), so every run inside is monomorphic.
//!
//! A new kind is a variant of [`AnyArm`] and of [`ArmLoop`], its arm in
//! [`AnyArm::extract`] and [`with_arm_loop!`], and its class in
//! `rkarm.models.CORE_ARMS`; the compiler lists the other matches (a batch
//! takes runs of one kind).

use crate::errors::rkarm_error;
use crate::models::CorePlanarChain;
use pyo3::prelude::*;
use rkarm_core::control::{ClosedLoop, Controller};
use rkarm_core::integrate::system::OdeSystem;
use rkarm_core::models::PlanarChain;
use rkarm_core::Result;

/// A core arm model, of any kind the binding knows.
#[derive(Debug, Clone)]
pub enum AnyArm {
    Planar(PlanarChain),
}

impl AnyArm {
    /// The core model of `obj` (a Python arm's `_core`); `what` names the argument in the error.
    pub fn extract(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<AnyArm> {
        if let Ok(chain) = obj.cast::<CorePlanarChain>() {
            return Ok(AnyArm::Planar(chain.borrow().chain.clone()));
        }
        let kind = obj.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string());
        Err(rkarm_error(
            obj.py(),
            "InvalidArgumentError",
            format!("{what}: a {kind} is not one of the core's arm models (CorePlanarChain)"),
        ))
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        match self {
            AnyArm::Planar(chain) => chain.n(),
        }
    }
}

/// A closed loop on an arm of any kind the binding knows.
#[derive(Debug, Clone)]
pub enum ArmLoop {
    Planar(ClosedLoop<PlanarChain>),
}

/// `$body` with `$l` bound to the `ClosedLoop<M>` inside the `ArmLoop` `$arm_loop` (by reference
/// or by value, as `$arm_loop` is given), compiled once per kind.
macro_rules! with_arm_loop {
    ($arm_loop:expr, $l:ident => $body:expr) => {
        match $arm_loop {
            $crate::arms::ArmLoop::Planar($l) => $body,
        }
    };
}
pub(crate) use with_arm_loop;

impl ArmLoop {
    /// The plant under `controller`, whose model (if any) must be of the plant's kind.
    pub fn new(plant: AnyArm, controller: Controller<AnyArm>) -> Result<ArmLoop> {
        let Controller { law, reference, torque_limit, period, model } = controller;
        match plant {
            AnyArm::Planar(plant) => {
                let model = model.map(|m| match m {
                    AnyArm::Planar(m) => m,
                });
                let controller = Controller { law, reference, torque_limit, period, model };
                Ok(ArmLoop::Planar(ClosedLoop::new(plant, controller)?))
            }
        }
    }

    /// Degrees of freedom of the arm.
    pub fn n(&self) -> usize {
        with_arm_loop!(self, l => l.n())
    }

    /// The loop with another law of the same kind (a batch's gain sets).
    pub fn with_law(&self, law: rkarm_core::control::Law) -> Result<ArmLoop> {
        Ok(match self {
            ArmLoop::Planar(l) => ArmLoop::Planar(l.with_law(law)?),
        })
    }

    /// The law the loop runs.
    pub fn law(&self) -> &rkarm_core::control::Law {
        with_arm_loop!(self, l => &l.controller().law)
    }

    /// The loop with another divergence limit on the joint rates.
    pub fn with_max_rate(self, max_rate: f64) -> ArmLoop {
        match self {
            ArmLoop::Planar(l) => ArmLoop::Planar(l.with_max_rate(max_rate)),
        }
    }
}

impl OdeSystem for ArmLoop {
    fn dim(&self) -> usize {
        with_arm_loop!(self, l => l.dim())
    }

    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        with_arm_loop!(self, l => l.rhs(t, y, dydt))
    }
}
