"""The scenario types: :class:`Scenario` (an arm under a controller) and :class:`ReducedArmScenario` (the
papers' reduced linear arm), built from checked data, with overrides and the runs they describe."""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..compiled import load_function
from ..control import (
    COMPILED_LAW,
    LAW_SPECS,
    CompiledLaw,
    Controller,
    ExternalTorque,
    Quintic,
    _from_validated_scenario,
    controller_for,
)
from ..models import ArmModel
from ..systems import BuiltinSystem
from .arms import arm_kind, build_arm
from .schema import ScenarioError, resolve_names, validate
from .system import SystemRun, build_system

_S = TypeVar("_S", bound="_ScenarioFile")


@dataclass(frozen=True)
class _ScenarioFile:
    """What every kind of scenario has. ``data`` is the validated TOML content; the other fields are views of it."""

    data: dict[str, Any]
    path: Path | None = None
    #: Set by rkarm's loaders, which have validated ``data``; a scenario built by hand is validated here.
    _checked: bool = field(default=False, repr=False, compare=False)
    #: The ``kind`` of the files of this class.
    _kind = "chain"

    def __post_init__(self) -> None:
        if not self._checked:
            validate(f"{type(self).__name__}(...)", self.data)
            expected = self._kind
            if self.data.get("kind", "chain") != expected:
                raise ScenarioError(
                    f"{type(self).__name__}(...): key 'kind' is {self.data.get('kind')!r}; "
                    "use rkarm.load_scenario(data), which picks the class",
                    "kind",
                )

    @property
    def name(self) -> str:
        return str(self.data["name"])

    @property
    def title(self) -> str:
        return str(self.data.get("title", self.name))

    @property
    def notes(self) -> str:
        return str(self.data.get("notes", ""))

    @property
    def t_span(self) -> tuple[float, float]:
        t0, t1 = self.data["simulation"]["t_span"]
        return float(t0), float(t1)

    @property
    def method(self) -> str:
        return str(self.data["simulation"].get("method", "RK4"))

    @property
    def h(self) -> float | None:
        sim = self.data["simulation"]
        if "h" in sim:
            return float(sim["h"])
        return None if ("rtol" in sim or "atol" in sim) else 0.01

    @property
    def rtol(self) -> float | None:
        v = self.data["simulation"].get("rtol")
        return None if v is None else float(v)

    @property
    def atol(self) -> float | None:
        v = self.data["simulation"].get("atol")
        return None if v is None else float(v)

    def solver_options(self, h: float | None = None) -> dict[str, Any]:
        """The step options of :func:`rkarm.solve_ivp`: ``h`` (this one, else the file's: fixed steps), or
        the file's ``rtol`` and ``atol`` (1e-6 and 1e-9 where one is not given)."""
        step = h if h is not None else self.h
        if step is not None:
            return {"h": step}
        return {"rtol": self.rtol or 1e-6, "atol": self.atol or 1e-9}

    @property
    def t_eval(self) -> list[float] | None:
        step = self.data["simulation"].get("output_step")
        if step is None:
            return None
        t0, t1 = self.t_span
        k = math.floor((t1 - t0) / step + 1e-9)
        ts = [t0 + i * step for i in range(k + 1)]
        if t1 - ts[-1] > 1e-9 * step:
            ts.append(t1)
        return ts

    @property
    def outputs(self) -> dict[str, Any]:
        o = {"figures": True, "animation": False, "format": "csv"}
        o.update(self.data.get("outputs", {}))
        return o

    def with_overrides(self: _S, overrides: dict[str, Any]) -> _S:
        """A copy with dotted keys replaced, e.g. ``{"controller.kp": [40, 40, 40], "simulation.h": 0.001}``;
        the result is validated like a file (an unknown key or a wrong form raises ScenarioError)."""
        # Copy only the tables on the overridden paths: scenarios are never changed in place, so the
        # copy shares the rest (a batch of thousands of runs pays for its overrides, not for deep copies).
        if not isinstance(overrides, dict):
            raise ScenarioError(
                f"overrides: expected a dict of dotted keys and values, got {type(overrides).__name__}; "
                'e.g. {"controller.kp": [40, 40, 40]}'
            )
        data = dict(self.data)
        for dotted, value in overrides.items():
            parts = dotted.split(".") if isinstance(dotted, str) else []
            if not parts or not all(parts):
                raise ScenarioError(
                    f"override {dotted!r}: expected a dotted scenario key such as 'controller.kp' (a string)"
                )
            if parts == ["kind"]:
                raise ScenarioError(
                    "override 'kind': a scenario's kind cannot be overridden; load a scenario of the other kind",
                    "kind",
                )
            node = data
            for p in parts[:-1]:
                child = node.get(p, {})
                if not isinstance(child, dict):
                    raise ScenarioError(
                        f"override '{dotted}': '{p}' is a value, not a table; override '{p}' itself", dotted
                    )
                child = dict(child)
                node[p] = child
                node = child
            node[parts[-1]] = copy.deepcopy(value)
            if parts == ["simulation", "h"]:
                data["simulation"].pop("rtol", None)
                data["simulation"].pop("atol", None)
            if parts[:1] == ["simulation"] and parts[-1] in ("rtol", "atol"):
                data["simulation"].pop("h", None)
        where = f"{self.path or self.name} (with overrides)"
        resolve_names(where, data)
        validate(where, data, changed={dotted.split(".")[0] for dotted in overrides})
        return type(self)(data, self.path, _checked=True)


@dataclass(frozen=True)
class Scenario(_ScenarioFile):
    """A validated scenario of the planar chain under a controller (``kind = "chain"``, the default)."""

    @property
    def n(self) -> int:
        """The number of links (without building the chain)."""
        kind = arm_kind(self.data["arm"])
        assert kind is not None, "the scenario was checked"
        return kind.joints(self.data["arm"])

    @functools.cached_property
    def chain(self) -> ArmModel:
        """The arm, of the kind its table describes (scenarios/arms.py; built once per scenario)."""
        return build_arm(self.data["arm"])

    @property
    def controller(self) -> Controller:
        c = self.data["controller"]
        t = self.data["target"]
        path = None
        if t.get("path") == "quintic":
            path = Quintic(duration=float(t["duration"]), t0=float(t.get("start", self.t_span[0])))
        model = None
        if "model" in c:
            model = build_arm(c["model"])

        def vec(v: Any) -> tuple[float, ...] | float:
            return tuple(float(x) for x in v) if isinstance(v, list) else float(v)

        options: dict[str, Any] = {
            "path": path,
            "torque_limit": vec(c["torque_limit"]) if "torque_limit" in c else None,
            "period": None if "period" not in c else float(c["period"]),
            "model": model,
        }
        target = tuple(float(x) for x in t["theta"])
        if c["law"] == COMPILED_LAW:
            fun = load_function(c["function"])  # loaded at load too: the file's own function
            return CompiledLaw(target=target, fun=fun, params=tuple(c.get("params", ())), **options)
        gains = {g.name: vec(c[g.name]) for g in LAW_SPECS[c["law"]].gains if g.name in c}
        with _from_validated_scenario():  # checked at load, by the same rules
            return controller_for(c["law"], gains, target, **options)

    @property
    def external_torque(self) -> ExternalTorque | None:
        """The torque of the user's own on the arm (``[external_torque]``), if the scenario has one."""
        e = self.data.get("external_torque")
        if e is None:
            return None
        return ExternalTorque(fun=load_function(e["function"]), params=tuple(e.get("params", ())))

    def core_loop(self) -> _core.CoreClosedLoop:
        """The core's closed loop of this scenario: its arm under its controller, with its external torque."""
        return self.controller._core_loop(self.chain, self.theta0, self.external_torque)

    @property
    def initial_state(self) -> NDArray[np.float64]:
        """The closed loop's initial state [x(0), theta(0), theta'(0)], shape (3n,) (zeros where not given)."""
        n = len(self.theta0)
        return np.concatenate([self.integral0 or [0.0] * n, self.theta0, self.dtheta0 or [0.0] * n])

    @property
    def theta0(self) -> list[float]:
        return [float(x) for x in self.data["initial"]["theta"]]

    @property
    def dtheta0(self) -> list[float] | None:
        v = self.data["initial"].get("dtheta")
        return None if v is None else [float(x) for x in v]

    @property
    def integral0(self) -> list[float] | None:
        v = self.data["initial"].get("integral")
        return None if v is None else [float(x) for x in v]

    def simulate(self, **kwargs: Any) -> Any:
        """:func:`rkarm.simulate` on this scenario (keyword arguments override it)."""
        from ..simulation import simulate

        return simulate(self, **kwargs)


@dataclass(frozen=True)
class ReducedArmScenario(_ScenarioFile):
    """``kind = "reduced-arm"``: the papers' reduced linear 2-link arm (:class:`rkarm.models.LinearArm`),
    integrated and compared with its closed form. ``simulate()`` returns a :class:`ReducedArmRun`."""

    _kind = "reduced-arm"

    @property
    def arm(self) -> Any:
        from ..models import LinearArm

        a = {k: float(v) for k, v in self.data["arm"].items()}
        return LinearArm(
            a["A10"], a["A11"], a["B10"], a["A20"], a["A21"], a["B20"], a.get("T1", 1.0), a.get("T2", 1.0), self.e0
        )

    @property
    def e0(self) -> list[float]:
        return [float(x) for x in self.data["initial"]["e"]]

    def simulate(self, method: str | None = None, h: float | None = None) -> ReducedArmRun:
        """Integrate with the scenario's method and step (or these) and compare with the closed form."""
        from ..ivp import solve_ivp

        arm = self.arm
        kw = self.solver_options(h)
        m = method or self.method
        r = solve_ivp(arm.system(), self.t_span, arm.y0, method=m, t_eval=self.t_eval, **kw)
        return ReducedArmRun(self.name, m, kw.get("h"), r.t, r.y.T.copy(), arm.exact(r.t).T.copy(), r.status, r.message)


@dataclass(frozen=True)
class ReducedArmRun:
    """A run of the reduced arm: ``e`` and ``exact`` of shape ``(m, 4)`` (e1, e2, e3, e4)."""

    name: str
    method: str
    h: float | None
    t: Any
    e: Any
    exact: Any
    status: int
    message: str

    @property
    def error(self) -> Any:
        return self.e - self.exact

    def to_csv(self, path: str | Path) -> Path:
        p = Path(path)
        cols = ["t"] + [f"e{i}" for i in range(1, 5)] + [f"exact{i}" for i in range(1, 5)]
        cols += [f"error{i}" for i in range(1, 5)]
        data = np.column_stack([self.t, self.e, self.exact, self.error])
        np.savetxt(p, data, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
        return p


@dataclass(frozen=True)
class SystemScenario(_ScenarioFile):
    """``kind = "system"``: a bare ODE y' = f(t, y) from ``initial.y``, either a built-in system
    (``system.builtin``) or a function of the user's own compiled by numba (``system.function``, with
    ``params``). ``simulate()`` integrates it with :func:`rkarm.solve_ivp` and returns a :class:`SystemRun`.

    >>> import rkarm
    >>> sc = rkarm.load_scenario("arenstorf")
    >>> run = sc.simulate()
    >>> run.status, run.y.shape[1], bool(abs(run.y[-1] - sc.y0).max() < 1e-5)
    (0, 4, True)
    """

    _kind = "system"

    @property
    def n(self) -> int:
        """The dimension of the state."""
        return len(self.data["initial"]["y"])

    @property
    def y0(self) -> NDArray[np.float64]:
        return np.asarray(self.data["initial"]["y"], dtype=np.float64)

    @property
    def system(self) -> BuiltinSystem:
        """The system (a compiled function is compiled once per process, whatever its parameters)."""
        return build_system(self.data["system"], self.n)

    def simulate(self, method: str | None = None, h: float | None = None) -> SystemRun:
        """Integrate with the scenario's method and step (or these)."""
        from ..ivp import solve_ivp

        m = method or self.method
        kw = self.solver_options(h)
        r = solve_ivp(self.system, self.t_span, self.y0, method=m, t_eval=self.t_eval, **kw)
        return SystemRun(self.name, m, kw.get("h"), r.t, r.y.T.copy(), r.status, r.message, r.nfev, r.nsteps)
