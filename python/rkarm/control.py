"""Controllers for the planar n-link arm, evaluated in rkarm's Rust core.

Each controller is a documented law from the state ``u = [x, theta, theta']``
(x the integral of the error, the 2024 paper's layout) to the applied
generalized forces ``tau`` (conjugate to the absolute angles, the chain's
convention), with ``e = theta_d - theta`` and ``e' = theta_d' - theta'``:

- :class:`PaperPID`: Baccouch & Sun (2024), section 5:
  ``tau_hat = Kp e + Kd e' + Ki x``, ``theta'' = -M^-1 (c + G) + tau_hat``,
  so the applied torque is ``tau = M(theta) tau_hat``;
- :class:`PID`: a conventional joint PID on torque, ``tau = Kp e + Kd e' + Ki x``;
- :class:`PDGravity`: ``tau = Kp e + Kd e' + G(theta)``;
- :class:`ComputedTorque`: ``tau = M(theta)(theta_d'' + Kd e' + Kp e + Ki x) + c + G``;
- :class:`SlidingMode`: ``s = e' + lam e``, ``tau = M(theta)(theta_d'' + lam e' + k sat(s/phi)) + c + G``.

The reference ``theta_d(t)`` is a constant set point (``target``) or, with
``path=Quintic(...)``, a quintic point-to-point motion. Every controller takes
``torque_limit`` (``|tau_i| <= limit_i`` after the law), ``period`` (None:
continuous, the law evaluated at every stage of every step; a number:
sampled-and-held, the torque computed at ``t0 + k period`` from the state there
and held until the next sample) and ``model`` (the :class:`PlanarChain` the
controller believes in, default the plant itself: set it to study model
error). Continuous and sampled control give different results; the
trajectory says which was used (``Trajectory.sampling``).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._checks import as_float, is_real
from .errors import InvalidArgumentError, ShapeError
from .models import PlanarChain
from .systems import BuiltinSystem

__all__ = [
    "PID",
    "ClosedLoopSystem",
    "ComputedTorque",
    "Controller",
    "PDGravity",
    "PaperPID",
    "Quintic",
    "SlidingMode",
]

LawName = Literal["paper-pid", "pid", "pd-gravity", "computed-torque", "sliding-mode"]


def _gains(name: str, value: ArrayLike | None, n: int) -> NDArray[np.float64]:
    """A per-joint vector: a scalar is broadcast to all n joints."""
    if value is None:
        return np.zeros(n)
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise ShapeError(f"{name}: expected {n} entries (one per joint) or one number, got shape {a.shape}")
    if not np.isfinite(a).all():  # the method, not np.all: a batch builds thousands of these
        raise InvalidArgumentError(f"{name}: entries must be finite, got {a.tolist()}")
    return a


#: True while rkarm builds a controller from a scenario it has validated (the same rules, checked at load):
#: a batch builds thousands of them and need not check each twice.
_VALIDATED: ContextVar[bool] = ContextVar("rkarm_controller_validated", default=False)


@contextlib.contextmanager
def _from_validated_scenario() -> Iterator[None]:
    token = _VALIDATED.set(True)
    try:
        yield
    finally:
        _VALIDATED.reset(token)


def _check_gain(owner: str, name: str, value: object, n: int | None, positive: bool = False) -> None:
    """At construction: ``value`` is a number or a flat sequence of numbers (``n`` of them when the
    target gives n), finite (a torque limit: > 0, inf for none). Strings, nested lists and booleans
    are refused with what to give instead."""
    entries = _plain_numbers(value)
    if entries is None:  # numpy arrays and other sequences: the general, slower check
        a = _numbers(owner, name, value)
        entries = a.tolist() if a.ndim == 1 else [float(a)]
        size = a.size if a.ndim == 1 else None
    else:
        size = None if isinstance(value, int | float) else len(entries)
    if size is not None and n is not None and size != n:
        raise ShapeError(
            f"{owner}: {name}: expected {n} entries (one per joint, as in the target) or one number, got {size}"
        )
    bad = [x for x in entries if not (x > 0 if positive else math.isfinite(x))]
    if bad:
        what = "> 0 (inf for no limit)" if positive else "finite"
        raise InvalidArgumentError(f"{owner}: {name} must be {what}, got {entries}")


def _plain_numbers(value: object) -> list[float] | None:
    """A number or a non-empty tuple/list of numbers (what scenarios build) as a list, cheaply; None otherwise."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return [value]
    if isinstance(value, tuple | list) and value:
        if all(isinstance(x, int | float) and not isinstance(x, bool) for x in value):
            return list(value)
    return None


def _numbers(owner: str, name: str, value: object) -> NDArray[np.float64]:
    form = "a number or a sequence of numbers (one per joint)"
    if isinstance(value, str | bytes | bool | dict) or value is None:
        raise InvalidArgumentError(f"{owner}: {name} must be {form}, got {value!r}")
    if isinstance(value, list | tuple) and any(isinstance(x, str | bytes | bool) for x in value):
        raise InvalidArgumentError(f"{owner}: {name} must be {form}, got {value!r}")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{owner}: {name} must be {form}, got {value!r}") from None
    if a.ndim > 1 or (a.ndim == 1 and a.size == 0):
        raise ShapeError(f"{owner}: {name} must be {form}, got shape {a.shape}")
    return a


def _check_time(owner: str, name: str, value: object, positive: bool) -> None:
    what = "a finite number > 0 (s)" if positive else "a finite number (s)"
    ok = is_real(value) and math.isfinite(v := as_float(f"{owner}: {name}", value, what))
    if not ok or (positive and not v > 0):
        raise InvalidArgumentError(f"{owner}: {name} must be {what}, got {value!r}")


@dataclass(frozen=True)
class Quintic:
    """A quintic point-to-point path from ``start`` (default: the initial pose)
    to the controller's ``target``, beginning at ``t0`` and lasting ``duration``:
    ``theta_d = start + (target - start) s(u)``, ``s(u) = 10u^3 - 15u^4 + 6u^5``,
    ``u = (t - t0)/duration``, with zero rate and acceleration at both ends."""

    duration: float
    t0: float = 0.0
    start: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        _check_time("Quintic", "duration", self.duration, positive=True)
        _check_time("Quintic", "t0", self.t0, positive=False)
        if self.start is not None:
            _check_gain("Quintic", "start", self.start, None)


@dataclass(frozen=True)
class Controller:
    """Common fields of every law; use one of the subclasses."""

    target: tuple[float, ...]
    kp: tuple[float, ...] | float
    kd: tuple[float, ...] | float
    ki: tuple[float, ...] | float | None = None
    path: Quintic | None = None
    torque_limit: tuple[float, ...] | float | None = None
    period: float | None = None
    model: PlanarChain | None = field(default=None, compare=False)

    law: LawName = field(default="pid", init=False)

    def __post_init__(self) -> None:
        if _VALIDATED.get():
            return
        owner = type(self).__name__
        plain = _plain_numbers(self.target)
        n: int | None
        if plain is not None:
            n = None if isinstance(self.target, int | float) else len(plain)
        else:
            target = _numbers(owner, "target", self.target)
            n = target.size if target.ndim == 1 else None
        _check_gain(owner, "target", self.target, n)
        for name, value in self._gain_fields():
            _check_gain(owner, name, value, n)
        if self.torque_limit is not None:
            _check_gain(owner, "torque_limit", self.torque_limit, n, positive=True)
        if self.period is not None:
            _check_time(owner, "period (controller.period)", self.period, positive=True)
        if self.path is not None and not isinstance(self.path, Quintic):
            raise InvalidArgumentError(f"{owner}: path must be a rkarm.control.Quintic or None, got {self.path!r}")
        if self.model is not None and not isinstance(self.model, PlanarChain):
            raise InvalidArgumentError(
                f"{owner}: model must be a rkarm.models.PlanarChain (the model the controller believes in) or None, "
                f"got {type(self.model).__name__}"
            )

    def _gain_fields(self) -> list[tuple[str, object]]:
        gains: list[tuple[str, object]] = [("kp", self.kp), ("kd", self.kd)]
        return gains if self.ki is None else [*gains, ("ki", self.ki)]

    @property
    def sampling(self) -> str:
        """``"continuous"`` or ``"sampled-and-held every <period> s"``."""
        return "continuous" if self.period is None else f"sampled-and-held every {self.period:g} s"

    def system(self, chain: PlanarChain, theta0: ArrayLike | None = None) -> ClosedLoopSystem:
        """The arm under this controller (continuous control) as a built-in system for
        :func:`rkarm.solve_ivp`: state ``[x, theta, theta']`` (3n), integrated in Rust.
        ``theta0`` is needed only by a quintic path without a ``start``."""
        if self.period is not None:
            raise InvalidArgumentError("period: a sampled controller is not an ODE; use rkarm.simulate for it")
        return ClosedLoopSystem(self._core_loop(chain, theta0))

    def _named_gains(self, n: int) -> dict[str, list[float]]:
        """The law's gain vectors under the names the core takes (``ki`` only when given)."""
        gains = {"kp": _gains("kp", self.kp, n).tolist(), "kd": _gains("kd", self.kd, n).tolist()}
        if self.ki is not None:
            gains["ki"] = _gains("ki", self.ki, n).tolist()
        return gains

    def _core_loop(self, chain: PlanarChain, theta0: ArrayLike | None = None) -> _core.CoreClosedLoop:
        """The Rust closed loop of this controller on ``chain``."""
        n = chain.n
        target = _gains("target", self.target, n)
        path = None
        if self.path is not None:
            start = self.path.start if self.path.start is not None else theta0
            if start is None:
                raise InvalidArgumentError("path: give Quintic(start=...) or an initial pose to start from")
            path = (_gains("path.start", start, n).tolist(), float(self.path.t0), float(self.path.duration))
        limit = None if self.torque_limit is None else _gains("torque_limit", self.torque_limit, n).tolist()
        model = None if self.model is None else self.model._core
        return _core.CoreClosedLoop(
            chain._core,
            self.law,
            self._named_gains(n),
            target.tolist(),
            path,
            limit,
            None if self.period is None else float(self.period),
            model,
        )


@dataclass(frozen=True)
class PaperPID(Controller):
    """The 2024 paper's PID: ``tau_hat = Kp e + Kd e' + Ki x``, ``tau = M tau_hat``.

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> arm = rkarm.models.PlanarChain([1, 1, 1], [2, 1, 1])
    >>> pid = rkarm.control.PaperPID(target=(np.pi / 2, 0, 0), kp=30, kd=(15, 10, 10), ki=20)
    >>> tr = rkarm.simulate(arm, pid, (0, 30), theta0=[np.pi / 2] * 3, method="RK4", h=0.01)
    >>> bool(np.max(np.abs(tr.error[-1])) < 1e-3)
    True
    """

    law: LawName = field(default="paper-pid", init=False)


@dataclass(frozen=True)
class PID(Controller):
    """A conventional joint PID on torque: ``tau = Kp e + Kd e' + Ki x``."""

    law: LawName = field(default="pid", init=False)


@dataclass(frozen=True)
class PDGravity(Controller):
    """PD with gravity compensation: ``tau = Kp e + Kd e' + G(theta)`` (``ki`` must be None)."""

    law: LawName = field(default="pd-gravity", init=False)

    def __post_init__(self) -> None:
        if self.ki is not None:
            raise InvalidArgumentError("ki: PD with gravity compensation has no integral gain; use PID for one")
        super().__post_init__()


@dataclass(frozen=True)
class ComputedTorque(Controller):
    """Computed torque: ``tau = M(theta)(theta_d'' + Kd e' + Kp e + Ki x) + c + G`` of ``model``
    (default the plant: then the error obeys ``e'' + Kd e' + Kp e + Ki x = 0`` exactly)."""

    law: LawName = field(default="computed-torque", init=False)


@dataclass(frozen=True)
class SlidingMode(Controller):
    """Sliding-mode (variable-structure) control with a boundary layer.

    Per joint the sliding surface ``s = e' + lam e``; the commanded acceleration
    ``theta_d'' + lam e' + k sat(s / phi)`` goes through the controller's model,
    ``tau = M(theta) (...) + c + G``: the equivalent control plus the switching
    part. ``sat`` is the saturation, so inside the layer ``|s| < phi`` the law is
    linear and does not chatter; ``phi = 0`` is the sign function (chattering at
    the step rate). With model error (``model`` differs from the plant) ``k``
    must exceed the acceleration error the model makes; the steady error is then
    at most about ``phi / lam`` times the fraction of ``k`` the disturbance uses.
    After Slotine & Li, *Applied Nonlinear Control*, ch. 7, and the
    variable-structure control of Taha's 2-link arm that the 2008-2012 papers
    start from.
    """

    kp: tuple[float, ...] | float = 0.0  # unused: the law's gains are lam, k, phi
    kd: tuple[float, ...] | float = 0.0
    lam: tuple[float, ...] | float = 5.0
    k: tuple[float, ...] | float = 20.0
    phi: tuple[float, ...] | float = 0.05
    law: LawName = field(default="sliding-mode", init=False)

    def __post_init__(self) -> None:
        if self.ki is not None or not _is_zero(self.kp) or not _is_zero(self.kd):
            raise InvalidArgumentError("SlidingMode takes lam, k and phi, not kp, kd, ki")
        super().__post_init__()
        if _VALIDATED.get():
            return
        phi = _numbers("SlidingMode", "phi", self.phi)
        if (phi < 0).any():
            raise InvalidArgumentError(f"SlidingMode: phi must be >= 0 (0 is the sign function), got {phi.tolist()}")

    def _gain_fields(self) -> list[tuple[str, object]]:
        return [("lam", self.lam), ("k", self.k), ("phi", self.phi)]

    def _named_gains(self, n: int) -> dict[str, list[float]]:
        return {
            "lambda": _gains("lam", self.lam, n).tolist(),
            "k": _gains("k", self.k, n).tolist(),
            "phi": _gains("phi", self.phi, n).tolist(),
        }


def _is_zero(value: object) -> bool:
    """kp = kd = 0.0 are SlidingMode's placeholders; anything else given there is a mistake."""
    return isinstance(value, int | float) and not isinstance(value, bool) and value == 0


class ClosedLoopSystem(BuiltinSystem):
    """A planar chain under a continuous controller, state ``[x, theta, theta']``."""

    def __init__(self, loop: _core.CoreClosedLoop) -> None:
        self._core = loop.system()


LAWS: dict[str, type[Controller]] = {
    "paper-pid": PaperPID,
    "pid": PID,
    "pd-gravity": PDGravity,
    "computed-torque": ComputedTorque,
    "sliding-mode": SlidingMode,
}
