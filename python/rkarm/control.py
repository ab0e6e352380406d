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

Each law's gains, their rules and its formula are described once, in the core's law registry
(``crates/rkarm-core/src/control/law.rs``), read here as :data:`LAW_SPECS`. :class:`Controller`
takes any registered law by name with its gains (``Controller(target, "pid", {"kp": 30, "kd": 10})``);
the classes above are conveniences with the gains as fields.

The reference ``theta_d(t)`` is a constant set point (``target``) or, with
``path=Quintic(...)``, a quintic point-to-point motion. Every controller takes
``torque_limit`` (``|tau_i| <= limit_i`` after the law), ``period`` (None:
continuous, the law evaluated at every stage of every step; a number:
sampled-and-held, the torque computed at ``t0 + k period`` from the state there
and held until the next sample) and ``model`` (the arm model, a :class:`rkarm.models.PlanarChain` say, the
controller believes in, default the plant itself: set it to study model
error). Continuous and sampled control give different results; the
trajectory says which was used (``Trajectory.sampling``).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._checks import as_float, is_real
from .compiled import address, as_parameters, compiled_external_torque, compiled_law, is_compiled_function
from .errors import InvalidArgumentError, ShapeError
from .models import ArmModel, check_arm
from .systems import BuiltinSystem

__all__ = [
    "COMPILED_LAW",
    "LAW_SPECS",
    "PID",
    "ClosedLoopSystem",
    "CompiledLaw",
    "ComputedTorque",
    "Controller",
    "ExternalTorque",
    "GainSpec",
    "LawSpec",
    "PDGravity",
    "PaperPID",
    "Quintic",
    "SlidingMode",
]

#: The law name of a compiled law (:class:`CompiledLaw`): not in the registry, whose laws the core ships.
COMPILED_LAW = "compiled"

#: A gain: one number for every joint or one per joint.
Gain = tuple[float, ...] | float


@dataclass(frozen=True)
class GainSpec:
    """One gain vector of a law: its name (the scenario key ``controller.<name>``), the rule its
    entries obey, whether leaving it out means zeros (otherwise it is required), and what it is."""

    name: str
    rule: Literal["finite", "nonnegative"]
    zero_if_absent: bool
    doc: str


@dataclass(frozen=True)
class LawSpec:
    """A control law of the core's registry: its name, formula (``doc``) and gains."""

    name: str
    doc: str
    gains: tuple[GainSpec, ...]

    @property
    def gain_names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.gains)

    @property
    def required(self) -> tuple[str, ...]:
        """The gains that must be given (the others are zeros when left out)."""
        return tuple(g.name for g in self.gains if not g.zero_if_absent)


#: Every control law, by name, as the core describes it.
LAW_SPECS: dict[str, LawSpec] = {
    name: LawSpec(name, doc, tuple(GainSpec(*g) for g in gains)) for name, (doc, gains) in _core.CONTROL_LAWS.items()
}


def law_spec(law: object) -> LawSpec:
    """The registry entry of ``law``; an :class:`InvalidArgumentError` lists the laws otherwise."""
    spec = LAW_SPECS.get(law) if isinstance(law, str) else None
    if spec is None:
        raise InvalidArgumentError(f"law: {law!r} is not one of {', '.join(map(repr, LAW_SPECS))}")
    return spec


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


_RULES = {
    "finite": (math.isfinite, "finite"),
    "nonnegative": (lambda x: math.isfinite(x) and x >= 0, ">= 0 (0 is the sign function)"),
    "positive": (lambda x: x > 0, "> 0 (inf for no limit)"),
}


def _check_gain(owner: str, name: str, value: object, n: int | None, rule: str = "finite") -> None:
    """At construction: ``value`` is a number or a flat sequence of numbers (``n`` of them when the
    target gives n) whose entries obey ``rule`` (a gain's rule, or "positive" for a torque limit).
    Strings, nested lists and booleans are refused with what to give instead."""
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
    holds, what = _RULES[rule]
    if not all(holds(x) for x in entries):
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
    """Any registered control law by name, with its gains by name (:data:`LAW_SPECS` lists the laws,
    their gains and formulas). The named classes below (:class:`PaperPID`, ...) are conveniences that
    take the gains as fields; their ``law`` and ``gains`` are filled in.

    ``gains`` maps each gain of the law to one number (every joint) or one per joint; a gain that is
    zero when left out (an integral gain) may be left out.

    Examples
    --------
    >>> import rkarm
    >>> c = rkarm.control.Controller((0.5, 0.0), "pd-gravity", {"kp": 60.0, "kd": (20.0, 10.0)})
    >>> c.law, rkarm.control.LAW_SPECS[c.law].gain_names
    ('pd-gravity', ('kp', 'kd'))
    """

    target: tuple[float, ...]
    law: str = "pid"
    gains: Mapping[str, Gain] = field(default_factory=dict, hash=False)
    path: Quintic | None = None
    torque_limit: Gain | None = None
    period: float | None = None
    model: ArmModel | None = field(default=None, compare=False)

    #: A named class's field for each gain of its law (the generic controller has none).
    _FIELDS: ClassVar[dict[str, str]] = {}

    def __post_init__(self) -> None:
        if self._FIELDS:
            given = {gain: getattr(self, f) for gain, f in self._FIELDS.items() if getattr(self, f) is not None}
            object.__setattr__(self, "gains", given)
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
        self._check_gains(owner, n)
        if self.torque_limit is not None:
            _check_gain(owner, "torque_limit", self.torque_limit, n, rule="positive")
        if self.period is not None:
            _check_time(owner, "period (controller.period)", self.period, positive=True)
        if self.path is not None and not isinstance(self.path, Quintic):
            raise InvalidArgumentError(f"{owner}: path must be a rkarm.control.Quintic or None, got {self.path!r}")
        if self.model is not None:
            check_arm(f"{owner}: model (the arm the controller believes in, or None)", self.model)

    def _check_gains(self, owner: str, n: int | None) -> None:
        """The gains by the law's registry entry: its names only, the required ones given, each by its rule."""
        spec = law_spec(self.law)
        if not isinstance(self.gains, Mapping):
            raise InvalidArgumentError(f"{owner}: gains must be a dict of gain name -> value, got {self.gains!r}")
        for name in self.gains:
            if name not in spec.gain_names:
                raise InvalidArgumentError(
                    f"{owner}: gain {name!r}: the law {spec.name!r} takes only {', '.join(spec.gain_names)}"
                )
        for g in spec.gains:
            shown = self._FIELDS.get(g.name, g.name)
            if g.name in self.gains:
                _check_gain(owner, shown, self.gains[g.name], n, rule=g.rule)
            elif not g.zero_if_absent:
                raise InvalidArgumentError(
                    f"{owner}: gain {shown!r} is missing; the law {spec.name!r} needs {', '.join(spec.required)}"
                )

    @property
    def sampling(self) -> str:
        """``"continuous"`` or ``"sampled-and-held every <period> s"``."""
        return "continuous" if self.period is None else f"sampled-and-held every {self.period:g} s"

    def system(
        self, chain: ArmModel, theta0: ArrayLike | None = None, external_torque: ExternalTorque | None = None
    ) -> ClosedLoopSystem:
        """The arm under this controller (continuous control) as a built-in system for
        :func:`rkarm.solve_ivp`: state ``[x, theta, theta']`` (3n), integrated in Rust.
        ``theta0`` is needed only by a quintic path without a ``start``; ``external_torque``
        (:class:`ExternalTorque`) acts on the arm besides the controller."""
        if self.period is not None:
            raise InvalidArgumentError("period: a sampled controller is not an ODE; use rkarm.simulate for it")
        loop = self._core_loop(check_arm("Controller.system: arm", chain), theta0, external_torque)
        # the system holds the compiled functions the core calls by address
        return ClosedLoopSystem(loop, keep=(self, external_torque))

    def _named_gains(self, n: int) -> dict[str, list[float]]:
        """The law's gain vectors under the registry's names (those left out stay out: the core fills zeros)."""
        return {name: _gains(self._FIELDS.get(name, name), v, n).tolist() for name, v in self.gains.items()}

    def _core_loop(
        self, chain: ArmModel, theta0: ArrayLike | None = None, external_torque: ExternalTorque | None = None
    ) -> _core.CoreClosedLoop:
        """The Rust closed loop of this controller on ``chain`` (any arm model of the core's kinds), with
        ``external_torque`` on the arm if given."""
        n = check_arm("arm", chain).n
        target = _gains("target", self.target, n)
        path = None
        if self.path is not None:
            start = self.path.start if self.path.start is not None else theta0
            if start is None:
                raise InvalidArgumentError("path: give Quintic(start=...) or an initial pose to start from")
            path = (_gains("path.start", start, n).tolist(), float(self.path.t0), float(self.path.duration))
        limit = None if self.torque_limit is None else _gains("torque_limit", self.torque_limit, n).tolist()
        model = None if self.model is None else self.model._core
        gains, compiled = self._core_law(n)
        return _core.CoreClosedLoop(
            chain._core,
            self.law,
            gains,
            target.tolist(),
            path,
            limit,
            None if self.period is None else float(self.period),
            model,
            compiled=compiled,
            external=None if external_torque is None else _external(external_torque)._core(n),
        )

    def _core_law(self, n: int) -> tuple[dict[str, list[float]], tuple[int, list[float]] | None]:
        """The law's gains for the core, and a compiled law's (address, parameters) (None here)."""
        return self._named_gains(n), None


@dataclass(frozen=True, kw_only=True)
class _Named(Controller):
    """A named convenience: its law's gains are keyword fields (``_FIELDS``); ``law`` is fixed and
    ``gains`` derived from the fields."""

    gains: Mapping[str, Gain] = field(default_factory=dict, init=False, compare=False, repr=False, hash=False)


@dataclass(frozen=True, kw_only=True)
class _PIDGains(_Named):
    kp: Gain
    kd: Gain
    ki: Gain | None = None
    _FIELDS: ClassVar[dict[str, str]] = {"kp": "kp", "kd": "kd", "ki": "ki"}


@dataclass(frozen=True, kw_only=True)
class PaperPID(_PIDGains):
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

    law: str = field(default="paper-pid", init=False)


@dataclass(frozen=True, kw_only=True)
class PID(_PIDGains):
    """A conventional joint PID on torque: ``tau = Kp e + Kd e' + Ki x``."""

    law: str = field(default="pid", init=False)


@dataclass(frozen=True, kw_only=True)
class PDGravity(_Named):
    """PD with gravity compensation: ``tau = Kp e + Kd e' + G(theta)`` (no integral gain: use PID for one)."""

    kp: Gain
    kd: Gain
    ki: None = None  # not a gain of the law: refused with a pointer to PID, not a bare TypeError
    law: str = field(default="pd-gravity", init=False)
    _FIELDS: ClassVar[dict[str, str]] = {"kp": "kp", "kd": "kd"}

    def __post_init__(self) -> None:
        if self.ki is not None:
            raise InvalidArgumentError("ki: PD with gravity compensation has no integral gain; use PID for one")
        super().__post_init__()


@dataclass(frozen=True, kw_only=True)
class ComputedTorque(_PIDGains):
    """Computed torque: ``tau = M(theta)(theta_d'' + Kd e' + Kp e + Ki x) + c + G`` of ``model``
    (default the plant: then the error obeys ``e'' + Kd e' + Kp e + Ki x = 0`` exactly)."""

    law: str = field(default="computed-torque", init=False)


@dataclass(frozen=True, kw_only=True)
class SlidingMode(_Named):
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
    start from. ``lam`` is the registry's gain ``lambda`` (a Python keyword).
    """

    lam: Gain = 5.0
    k: Gain = 20.0
    phi: Gain = 0.05
    law: str = field(default="sliding-mode", init=False)
    _FIELDS: ClassVar[dict[str, str]] = {"lambda": "lam", "k": "k", "phi": "phi"}


@dataclass(frozen=True, kw_only=True)
class CompiledLaw(Controller):
    """A control law of your own, compiled to native code and called by the core at every evaluation
    (docs/compiled.md): ``tau = fun(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p)``.

    ``theta``, ``dtheta`` are the arm's coordinates and rates (a planar chain's absolute angles, a tree's
    joint coordinates), ``theta_d`` and its derivatives the reference at t (the target, or the quintic
    ``path``), ``x`` the integral of the error; ``tau`` are the generalized forces the built-in laws give
    (the torque limit, sampling and every output of :func:`rkarm.simulate` apply as for them).

    Parameters
    ----------
    target, path, torque_limit, period
        As for every controller.
    fun : callable or compiled function
        A numba-compatible Python function of those 8 arguments returning the n torques (an array or a
        tuple), or of 9 arguments writing them into the 8th (``tau``, before ``p``); compiled with numba
        for the arm's n on first use (``rkarm[numba]``). Or a compiled function (numba ``@cfunc``,
        ``scipy.LowLevelCallable``, ctypes, cffi) of the C signature
        ``void law(double t, const double *s, double *tau, const double *p)``, s = [theta, theta',
        theta_d, theta_d', theta_d'', x] (6n values).
    params : array_like
        The parameters ``p`` (default none).

    A torque that is NaN or infinite stops the run with a message naming the joint (the run so far is
    kept). Runs of a batch under the same compiled law share SIMD packs as the built-in laws do.

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> def pd(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p):
    ...     return p[0] * (theta_d - theta) + p[1] * (dtheta_d - dtheta)
    >>> arm = rkarm.models.PlanarChain([1.0, 1.0], [1.0, 1.0], g=0.0)
    >>> law = rkarm.control.CompiledLaw(target=(0.5, 0.5), fun=pd, params=(40.0, 15.0))
    >>> tr = rkarm.simulate(arm, law, (0.0, 5.0), theta0=(0.0, 0.0), method="RK4", h=0.01)
    >>> bool(np.abs(tr.error[-1]).max() < 1e-3)
    True
    """

    fun: Any
    params: Any = ()
    law: str = field(default=COMPILED_LAW, init=False)
    gains: Mapping[str, Gain] = field(default_factory=dict, init=False, compare=False, repr=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", tuple(as_parameters(self.params).tolist()))
        super().__post_init__()

    def _check_gains(self, owner: str, n: int | None) -> None:
        if not (callable(self.fun) or is_compiled_function(self.fun)):
            raise InvalidArgumentError(f"{owner}: fun must be a function or a compiled function, got {self.fun!r}")

    def _core_law(self, n: int) -> tuple[dict[str, list[float]], tuple[int, list[float]] | None]:
        fun = self.fun if is_compiled_function(self.fun) else compiled_law(self.fun, n, len(self.params))
        return {}, (address(fun, "fun"), list(self.params))


@dataclass(frozen=True)
class ExternalTorque:
    """A torque of your own on the arm, besides the controller's (docs/compiled.md): friction, a spring,
    a disturbance, a payload's pull. ``tau_ext = fun(t, theta, dtheta, p)``, compiled to native code and
    called by the core at every evaluation; the arm moves under ``tau + tau_ext``.

    The recorded torque (``Trajectory.tau``, the batches' ``peak_torque``) stays the controller's: the
    external torque is the world's, not the actuators'. It acts between a sampled controller's samples
    too, and under every law (the paper's PID and PD + gravity then take their general path, which
    forms the mass matrix).

    Parameters
    ----------
    fun : callable or compiled function
        A numba-compatible Python function ``(t, theta, dtheta, p)`` returning the n torques (an array or
        a tuple), or ``(t, theta, dtheta, tau_ext, p)`` writing them into ``tau_ext``; compiled with numba
        for the arm's n on first use (``rkarm[numba]``). Or a compiled function (numba ``@cfunc``,
        ``scipy.LowLevelCallable``, ctypes, cffi) of the C signature
        ``void tau_ext(double t, const double *s, double *tau_ext, const double *p)``, s = [theta, theta']
        (2n values).
    params : array_like
        The parameters ``p`` (default none); a batch or sweep varies them as ``external_torque.params``.

    A value that is NaN or infinite stops the run with a message naming the joint (the run so far is kept).

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> def viscous(t, theta, dtheta, p):
    ...     return -p[0] * dtheta
    >>> arm = rkarm.models.PlanarChain([1.0, 1.0], [1.0, 1.0])
    >>> law = rkarm.control.PDGravity(target=(0.5, 0.5), kp=40.0, kd=15.0)
    >>> friction = rkarm.control.ExternalTorque(viscous, params=(2.0,))
    >>> tr = rkarm.simulate(arm, law, (0.0, 5.0), theta0=(0.0, 0.0), h=0.01, external_torque=friction)
    >>> bool(np.abs(tr.error[-1]).max() < 1e-3)
    True
    """

    fun: Any
    params: Any = ()

    def __post_init__(self) -> None:
        if not (callable(self.fun) or is_compiled_function(self.fun)):
            raise InvalidArgumentError(
                f"external_torque: fun must be a function or a compiled function, got {self.fun!r}"
            )
        object.__setattr__(self, "params", tuple(as_parameters(self.params).tolist()))

    def _core(self, n: int) -> tuple[int, list[float]]:
        """The compiled function's address (compiled for n joints if need be) and the parameters."""
        fun = self.fun if is_compiled_function(self.fun) else compiled_external_torque(self.fun, n, len(self.params))
        return address(fun, "external_torque.fun"), list(self.params)


def _external(value: Any) -> ExternalTorque:
    if not isinstance(value, ExternalTorque):
        raise InvalidArgumentError(
            f"external_torque: expected an rkarm.control.ExternalTorque(fun, params), got {type(value).__name__}"
        )
    return value


class ClosedLoopSystem(BuiltinSystem):
    """A planar chain under a continuous controller, state ``[x, theta, theta']``."""

    def __init__(self, loop: _core.CoreClosedLoop, keep: Any = None) -> None:
        self._core = loop.system()
        self._keep = keep


#: The named convenience of each law that has one.
LAWS: dict[str, type[Controller]] = {
    "paper-pid": PaperPID,
    "pid": PID,
    "pd-gravity": PDGravity,
    "computed-torque": ComputedTorque,
    "sliding-mode": SlidingMode,
}


def controller_for(law: str, gains: Mapping[str, Gain], target: tuple[float, ...], **options: Any) -> Controller:
    """The law's named convenience with these gains (registry names) where it has one, else the generic
    :class:`Controller`; ``options`` are the common fields (``path``, ``torque_limit``, ``period``, ``model``)."""
    cls = LAWS.get(law)
    if cls is None:
        return Controller(target, law, dict(gains), **options)
    kwargs: dict[str, Any] = {cls._FIELDS.get(name, name): v for name, v in gains.items()}
    return cls(target=target, **kwargs, **options)
