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
use crate::tree::CoreRigidBodyTree;
use pyo3::prelude::*;
use rkarm_core::control::{ClosedLoop, Controller};
use rkarm_core::integrate::system::OdeSystem;
use rkarm_core::models::{PlanarChain, RigidBodyTree};
use rkarm_core::{CoreError, Result};

/// A core arm model, of any kind the binding knows.
#[derive(Debug, Clone)]
pub enum AnyArm {
    Planar(PlanarChain),
    Tree(RigidBodyTree),
}

impl AnyArm {
    /// The core model of `obj` (a Python arm's `_core`); `what` names the argument in the error.
    pub fn extract(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<AnyArm> {
        if let Ok(chain) = obj.cast::<CorePlanarChain>() {
            return Ok(AnyArm::Planar(chain.borrow().chain.clone()));
        }
        if let Ok(tree) = obj.cast::<CoreRigidBodyTree>() {
            return Ok(AnyArm::Tree(tree.borrow().tree.clone()));
        }
        let kind = obj.get_type().name().map_or_else(|_| "?".to_string(), |n| n.to_string());
        Err(rkarm_error(
            obj.py(),
            "InvalidArgumentError",
            format!("{what}: a {kind} is not one of the core's arm models (CorePlanarChain, CoreRigidBodyTree)"),
        ))
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        match self {
            AnyArm::Planar(chain) => chain.n(),
            AnyArm::Tree(tree) => tree.dof(),
        }
    }
}

/// A closed loop on an arm of any kind the binding knows.
// The variants differ by a few hundred bytes; a loop is built once per run and stepped in place,
// so boxing the larger one would only add an indirection to every stage.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum ArmLoop {
    Planar(ClosedLoop<PlanarChain>),
    Tree(ClosedLoop<RigidBodyTree>),
}

/// `$body` with `$l` bound to the `ClosedLoop<M>` inside the `ArmLoop` `$arm_loop` (by reference
/// or by value, as `$arm_loop` is given), compiled once per kind.
macro_rules! with_arm_loop {
    ($arm_loop:expr, $l:ident => $body:expr) => {
        match $arm_loop {
            $crate::arms::ArmLoop::Planar($l) => $body,
            $crate::arms::ArmLoop::Tree($l) => $body,
        }
    };
}
pub(crate) use with_arm_loop;

impl ArmLoop {
    /// The plant under `controller`, whose model (if any) must be of the plant's kind.
    pub fn new(plant: AnyArm, controller: Controller<AnyArm>) -> Result<ArmLoop> {
        let Controller { law, reference, torque_limit, period, model } = controller;
        let mismatch = || {
            CoreError::invalid("controller.model", "the controller's model must be of the plant's kind (a planar chain for a planar chain, a tree for a tree)")
        };
        match plant {
            AnyArm::Planar(plant) => {
                let model = match model {
                    None => None,
                    Some(AnyArm::Planar(m)) => Some(m),
                    Some(_) => return Err(mismatch()),
                };
                let controller = Controller { law, reference, torque_limit, period, model };
                Ok(ArmLoop::Planar(ClosedLoop::new(plant, controller)?))
            }
            AnyArm::Tree(plant) => {
                let model = match model {
                    None => None,
                    Some(AnyArm::Tree(m)) => Some(m),
                    Some(_) => return Err(mismatch()),
                };
                let controller = Controller { law, reference, torque_limit, period, model };
                Ok(ArmLoop::Tree(ClosedLoop::new(plant, controller)?))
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
            ArmLoop::Tree(l) => ArmLoop::Tree(l.with_law(law)?),
        })
    }

    /// The law the loop runs.
    pub fn law(&self) -> &rkarm_core::control::Law {
        with_arm_loop!(self, l => &l.controller().law)
    }

    /// The loop with `external` acting on the plant besides the controller's torque.
    pub fn with_external_torque(self, external: rkarm_core::control::ExternalTorque) -> ArmLoop {
        match self {
            ArmLoop::Planar(l) => ArmLoop::Planar(l.with_external_torque(external)),
            ArmLoop::Tree(l) => ArmLoop::Tree(l.with_external_torque(external)),
        }
    }

    /// The loop with another divergence limit on the joint rates.
    pub fn with_max_rate(self, max_rate: f64) -> ArmLoop {
        match self {
            ArmLoop::Planar(l) => ArmLoop::Planar(l.with_max_rate(max_rate)),
            ArmLoop::Tree(l) => ArmLoop::Tree(l.with_max_rate(max_rate)),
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
