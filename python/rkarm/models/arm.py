"""What control, simulation, batches and plots ask of an arm: the :class:`ArmModel` protocol.

The Python twin of the core's ``ArmModel`` trait (``crates/rkarm-core/src/models/arm_model.rs``).
:func:`rkarm.simulate`, :class:`rkarm.control.Controller`, :class:`rkarm.simulation.Trajectory`
and :mod:`rkarm.plots` use these members only, so any arm that has them runs under them.
:class:`rkarm.models.PlanarChain` is one.

The closed loop runs in the core, so an arm also carries ``_core``: its model in the core,
one of :data:`CORE_ARMS` (the core kinds the binding's closed loop is compiled for; a new
kind of arm is a new entry there and in ``crates/rkarm-py/src/control.rs``).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from ..errors import InvalidArgumentError

#: The core's arm models that its closed loop runs (the ``_core`` of an :class:`ArmModel`).
CORE_ARMS: tuple[type, ...] = (_core.CorePlanarChain, _core.CoreRigidBodyTree)


@runtime_checkable
class ArmModel(Protocol):
    """An arm of ``n`` joints, as control, simulation and drawing use it.

    Shapes: ``theta``, ``dtheta``, ``ddtheta``, ``tau`` are ``(n,)`` (or ``(B, n)`` for a batch,
    where the model supports it); the dynamics are ``M(theta) theta'' + c(theta, theta') +
    G(theta) = tau``.
    """

    @property
    def n(self) -> int:
        """Degrees of freedom (joints)."""
        ...

    @property
    def masses(self) -> NDArray[np.float64]:
        """Each link's mass, shape ``(n,)`` (drawings size the links' markers by it)."""
        ...

    @property
    def _core(self) -> Any:
        """The arm's model in the core (one of :data:`CORE_ARMS`)."""
        ...

    def mass_matrix(self, theta: ArrayLike) -> NDArray[np.float64]:
        """``M(theta)``, shape ``(n, n)``."""
        ...

    def bias(self, theta: ArrayLike, dtheta: ArrayLike) -> NDArray[np.float64]:
        """``c(theta, theta')``, shape ``(n,)``."""
        ...

    def gravity(self, theta: ArrayLike) -> NDArray[np.float64]:
        """``G(theta)``, shape ``(n,)``."""
        ...

    def forward_dynamics(self, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """``theta''`` under the joint torques ``tau``, shape ``(n,)``."""
        ...

    def inverse_dynamics(self, theta: ArrayLike, dtheta: ArrayLike, ddtheta: ArrayLike) -> NDArray[np.float64]:
        """The joint torques that give ``theta''``, shape ``(n,)``."""
        ...

    def energy(self, theta: ArrayLike, dtheta: ArrayLike) -> float | NDArray[np.float64]:
        """Kinetic plus potential energy."""
        ...

    def frame_origins(self, theta: ArrayLike) -> NDArray[np.float64]:
        """The points to draw the arm through, in 3-D: the base, then the far end of every
        link, shape ``(n + 1, 3)`` (or ``(B, n + 1, 3)``)."""
        ...


def check_arm(where: str, arm: object) -> ArmModel:
    """``arm`` if it is an :class:`ArmModel` whose core model the closed loop runs; otherwise
    :class:`rkarm.errors.InvalidArgumentError` saying what is missing."""
    if not isinstance(arm, ArmModel):
        missing = [m for m in _MEMBERS if not hasattr(arm, m)]
        lacks = f"it lacks {', '.join(missing)}" if missing else f"it does not have all of {', '.join(_MEMBERS)}"
        raise InvalidArgumentError(
            f"{where}: {type(arm).__name__} is not an arm model (rkarm.models.ArmModel); {lacks}. "
            "Give a rkarm.models.PlanarChain or another arm model"
        )
    if not isinstance(arm._core, CORE_ARMS):
        kinds = ", ".join(k.__name__ for k in CORE_ARMS)
        raise InvalidArgumentError(
            f"{where}: the closed loop runs in the core, and the arm's _core ({type(arm._core).__name__}) is "
            f"not one of the core's arm models ({kinds})"
        )
    return arm


def reach(arm: ArmModel) -> float:
    """The length of the arm stretched out: the distances between consecutive frame origins
    at theta = 0, summed (the drawings' scale)."""
    p = np.asarray(arm.frame_origins(np.zeros(arm.n)), dtype=np.float64)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


_MEMBERS = (
    "n",
    "masses",
    "_core",
    "mass_matrix",
    "bias",
    "gravity",
    "forward_dynamics",
    "inverse_dynamics",
    "energy",
    "frame_origins",
)
