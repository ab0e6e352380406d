"""Scenario files: one TOML file holds the arm, the controller, the initial
state, the target, the method and step, the time span and the outputs.

>>> import rkarm
>>> "baccouch2024-6.6" in rkarm.scenarios.names()
True
>>> sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"controller.kp": [40, 40, 40]})
>>> sc.controller.kp
(40.0, 40.0, 40.0)

The format (every key, its type and default) is in ``docs/scenarios.md``; the
shipped files live beside this module. Errors name the file, the key and the
expected form.
"""

from __future__ import annotations

import copy
import functools
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .._checks import shown
from .._files import read_toml_text
from ..control import LAWS, Controller, Quintic, _from_validated_scenario
from ..errors import InvalidArgumentError, RkarmError, UnknownMethodError
from ..methods import method
from ..models import PlanarChain

__all__ = ["ReducedArmRun", "ReducedArmScenario", "Scenario", "ScenarioError", "load_scenario", "names"]

HERE = Path(__file__).resolve().parent

_S = TypeVar("_S", bound="_ScenarioFile")

#: The most records ``simulation.output_step`` may ask for (the list of times is made in Python).
MAX_RECORDS = 10_000_000


class ScenarioError(InvalidArgumentError):
    """A scenario file is malformed: the message names the file, the key and the expected form.

    ``key`` is the dotted key at fault (None when the file as a whole is), so that
    :func:`load_scenario` can add the line it is on."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


def _fail(where: str, key: str, text: str) -> ScenarioError:
    """The error for one key: ``<where>: key '<key>' <text>``."""
    return ScenarioError(f"{where}: key '{key}' {text}", key)


# key -> (expected form, required); tables are checked one by one
_SCHEMA: dict[str, dict[str, tuple[str, bool]]] = {
    "": {
        "name": ("str", True),
        "title": ("str", False),
        "source": ("str", False),
        "notes": ("str", False),
        "arm": ("table", True),
        "controller": ("table", True),
        "target": ("table", True),
        "initial": ("table", True),
        "simulation": ("table", True),
        "outputs": ("table", False),
    },
    "arm": {"masses": ("vector", True), "lengths": ("vector", True), "gravity": ("number", False)},
    "controller": {
        "law": ("str", True),
        "kp": ("gains", False),
        "kd": ("gains", False),
        "ki": ("gains", False),
        "lambda": ("gains", False),
        "k": ("gains", False),
        "phi": ("gains", False),
        "torque_limit": ("gains", False),
        "period": ("number", False),
        "model": ("table", False),
    },
    "controller.model": {"masses": ("vector", True), "lengths": ("vector", True), "gravity": ("number", False)},
    "target": {
        "theta": ("vector", True),
        "path": ("str", False),
        "duration": ("number", False),
        "start": ("number", False),
    },
    "initial": {"theta": ("vector", True), "dtheta": ("vector", False), "integral": ("vector", False)},
    "simulation": {
        "t_span": ("vector", True),
        "method": ("str", False),
        "h": ("number", False),
        "rtol": ("number", False),
        "atol": ("number", False),
        "output_step": ("number", False),
    },
    "outputs": {"figures": ("bool", False), "animation": ("bool", False), "format": ("str", False)},
}

#: ``kind = "reduced-arm"``: the papers' linear model (rkarm.models.LinearArm), no controller.
_REDUCED_SCHEMA: dict[str, dict[str, tuple[str, bool]]] = {
    "": {
        "name": ("str", True),
        "kind": ("str", True),
        "title": ("str", False),
        "source": ("str", False),
        "notes": ("str", False),
        "arm": ("table", True),
        "initial": ("table", True),
        "simulation": ("table", True),
        "outputs": ("table", False),
    },
    "arm": {k: ("number", k not in ("T1", "T2")) for k in ("A10", "A11", "B10", "A20", "A21", "B20", "T1", "T2")},
    "initial": {"e": ("vector", True)},
    "simulation": _SCHEMA["simulation"],
    "outputs": _SCHEMA["outputs"],
}

_FORMS = {
    "str": "a string",
    "table": "a table ([section])",
    "vector": "a list of numbers",
    "gains": "a number or a list of numbers (one per joint)",
    "number": "a number",
    "bool": "true or false",
}


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _fits(form: str, v: Any) -> bool:
    if form == "str":
        return isinstance(v, str)
    if form == "table":
        return isinstance(v, dict)
    if form == "bool":
        return isinstance(v, bool)
    if form == "number":
        return _is_number(v)
    if form == "vector":
        return isinstance(v, list) and all(_is_number(x) for x in v)
    if form == "gains":
        return _is_number(v) or (isinstance(v, list) and all(_is_number(x) for x in v))
    raise AssertionError(form)


def _check_table(
    where: str, table: str, data: dict[str, Any], schemas: dict[str, dict[str, tuple[str, bool]]] = _SCHEMA
) -> None:
    schema = schemas[table]
    for key in data:
        if key not in schema:
            known = ", ".join(sorted(schema))
            raise ScenarioError(
                f"{where}: unknown key '{_join(table, key)}'; the keys of this table are: {known}", _join(table, key)
            )
    for key, (form, required) in schema.items():
        full = _join(table, key)
        if key not in data:
            if required:
                raise ScenarioError(f"{where}: missing key '{full}' ({_FORMS[form]})", table or None)
            continue
        if not _fits(form, data[key]):
            raise _fail(where, full, f"must be {_FORMS[form]}, got {shown(data[key])}")


def _join(table: str, key: str) -> str:
    return f"{table}.{key}" if table else key


def _finite(x: Any) -> bool:
    return math.isfinite(x)


def _positive(x: Any) -> bool:
    return math.isfinite(x) and x > 0


def _check_entries(where: str, key: str, v: Any, ok: Any, what: str) -> None:
    """Each entry of a number or list ``v`` must pass ``ok`` (``what`` says what passes)."""
    for i, x in enumerate(v if isinstance(v, list) else [v]):
        if not ok(x):
            if isinstance(v, list):
                raise ScenarioError(f"{where}: key '{key}': entry {i} is {x!r}; entries must be {what}", key)
            raise _fail(where, key, f"is {x!r}; entries must be {what}")


def _check_arm(where: str, table: str, arm: dict[str, Any]) -> None:
    """Masses and lengths finite and > 0 (a massless or zero-length link makes M singular), g finite."""
    for key in ("masses", "lengths"):
        _check_entries(where, f"{table}.{key}", arm[key], _positive, "finite and > 0")
    if not arm["masses"]:
        raise _fail(where, f"{table}.masses", "must have at least one entry (one per link)")
    if "gravity" in arm and not _finite(arm["gravity"]):
        raise _fail(where, f"{table}.gravity", f"must be a finite number (m/s^2), got {arm['gravity']!r}")


def _check_controller_values(where: str, c: dict[str, Any]) -> None:
    """The core's rules (control/law.rs), checked at load so that a bad file fails before a run."""
    for key in ("kp", "kd", "ki", "lambda", "k"):
        if key in c:
            _check_entries(where, f"controller.{key}", c[key], _finite, "finite")
    if "phi" in c:
        _check_entries(where, "controller.phi", c["phi"], lambda x: _finite(x) and x >= 0, ">= 0 (0: sign function)")
    if "torque_limit" in c:
        _check_entries(where, "controller.torque_limit", c["torque_limit"], lambda x: x > 0, "> 0 (inf: no limit)")
    if "period" in c and not _positive(c["period"]):
        raise _fail(where, "controller.period", f"must be a finite time > 0 (s), got {c['period']!r}")
    if "model" in c:
        _check_arm(where, "controller.model", c["model"])


def _check_state_values(where: str, data: dict[str, Any]) -> None:
    _check_entries(where, "target.theta", data["target"]["theta"], _finite, "finite (rad)")
    for k in ("theta", "dtheta", "integral"):
        if k in data["initial"]:
            _check_entries(where, f"initial.{k}", data["initial"][k], _finite, "finite")
    target = data["target"]
    if "duration" in target and not _positive(target["duration"]):
        raise _fail(where, "target.duration", f"must be a finite time > 0 (s), got {target['duration']!r}")
    if "start" in target and not _finite(target["start"]):
        raise _fail(where, "target.start", f"must be a finite time (s), got {target['start']!r}")


def _validate_simulation(where: str, sim: dict[str, Any]) -> None:
    span = sim["t_span"]
    if len(span) != 2 or not all(_finite(t) for t in span) or not span[1] > span[0]:
        raise _fail(where, "simulation.t_span", f"must be [t0, t1], finite, with t1 > t0 (s), got {shown(span)}")
    if "h" in sim and ("rtol" in sim or "atol" in sim):
        raise ScenarioError(
            f"{where}: keys 'simulation.h' and 'simulation.rtol'/'atol' exclude each other; keep h (fixed steps) "
            "or rtol/atol (error control)",
            "simulation.h",
        )
    for key in ("h", "rtol", "atol", "output_step"):
        if key in sim and not _positive(sim[key]):
            raise _fail(where, f"simulation.{key}", f"must be a finite number > 0, got {sim[key]!r}")
    if "output_step" in sim and (span[1] - span[0]) / sim["output_step"] > MAX_RECORDS:
        count = (span[1] - span[0]) / sim["output_step"]
        raise _fail(
            where,
            "simulation.output_step",
            f"is {sim['output_step']!r}: {count:.3g} records over the time span {shown(span)}, more than "
            f"{MAX_RECORDS}; give a larger output step (or none: a record per step)",
        )
    if "method" in sim:
        try:
            method(sim["method"])
        except UnknownMethodError as exc:
            raise ScenarioError(
                f"{where}: key 'simulation.method': {exc} (`rkarm methods` lists them)", "simulation.method"
            ) from None


def _validate_reduced(where: str, data: dict[str, Any]) -> None:
    for table in ("", "arm", "initial", "simulation", "outputs"):
        if table == "" or table in data:
            _check_table(where, table, data if table == "" else data[table], _REDUCED_SCHEMA)
    for key, v in data["arm"].items():
        if not _finite(v):
            raise _fail(where, f"arm.{key}", f"must be a finite number, got {v!r}")
    if len(data["initial"]["e"]) != 4:
        raise _fail(where, "initial.e", "must have 4 entries (e1, e2, e3, e4)")
    _check_entries(where, "initial.e", data["initial"]["e"], _finite, "finite")
    _validate_simulation(where, data["simulation"])
    _check_outputs(where, data)


def _check_outputs(where: str, data: dict[str, Any]) -> None:
    fmt = data.get("outputs", {}).get("format", "csv")
    if fmt not in ("csv", "parquet"):
        raise _fail(where, "outputs.format", f'must be "csv" or "parquet", got {fmt!r}')


def _check_lengths(where: str, data: dict[str, Any]) -> None:
    n = len(data["arm"]["masses"])
    vectors = [("arm.lengths", data["arm"]["lengths"]), ("target.theta", data["target"]["theta"])]
    vectors += [(f"initial.{k}", data["initial"][k]) for k in ("theta", "dtheta", "integral") if k in data["initial"]]
    for k in ("kp", "kd", "ki", "lambda", "k", "phi", "torque_limit"):
        if isinstance(data["controller"].get(k), list):
            vectors.append((f"controller.{k}", data["controller"][k]))
    model = data["controller"].get("model")
    if model is not None:
        vectors += [("controller.model.masses", model["masses"]), ("controller.model.lengths", model["lengths"])]
    for key, v in vectors:
        if len(v) != n:
            raise _fail(where, key, f"has {len(v)} entries; the arm has {n} links (arm.masses): give {n}")


def _check_law(where: str, c: dict[str, Any]) -> None:
    law = c["law"]
    if law not in LAWS:
        raise _fail(where, "controller.law", f"must be one of {', '.join(sorted(LAWS))}; got {law!r}")
    needed, foreign = (("lambda", "k", "phi"), ("kp", "kd", "ki")) if law == "sliding-mode" else (("kp", "kd"), ())
    for key in needed:
        if key not in c:
            raise ScenarioError(
                f"{where}: missing key 'controller.{key}' (a number or a list), needed by {law!r}", "controller"
            )
    for key in (*foreign, *(("lambda", "k", "phi") if law != "sliding-mode" else ())):
        if key in c:
            raise _fail(where, f"controller.{key}", f"does not belong to the law {law!r}; its gains are {needed}")
    if law == "pd-gravity" and "ki" in c:
        raise _fail(where, "controller.ki", "is not allowed: the law 'pd-gravity' has no integral gain; use 'pid'")


def _validate(where: str, data: Any, changed: set[str] | None = None) -> None:
    """Raise ScenarioError unless ``data`` is a valid scenario. With ``changed``, the tables of a
    validated scenario that were overridden: the others keep their checked forms, so only these
    tables are checked key by key (the cross-table checks always run)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: a scenario must be a table of keys (a dict), got {type(data).__name__}")
    kind = data.get("kind", "chain")
    if kind == "reduced-arm":
        _validate_reduced(where, data)
        return
    if kind != "chain":
        raise _fail(where, "kind", f'must be "chain" (default) or "reduced-arm", got {shown(kind)}')
    data = {k: v for k, v in data.items() if k != "kind"}
    _check_table(where, "", data)
    for table in ("arm", "controller", "target", "initial", "simulation", "outputs"):
        if table in data and (changed is None or table in changed):
            _check_table(where, table, data[table])
    if "model" in data["controller"] and (changed is None or "controller" in changed):
        _check_table(where, "controller.model", data["controller"]["model"])
    _check_lengths(where, data)
    _check_law(where, data["controller"])
    if changed is None or "arm" in changed:
        _check_arm(where, "arm", data["arm"])
    if changed is None or "controller" in changed:
        _check_controller_values(where, data["controller"])
    if changed is None or "target" in changed or "initial" in changed:
        _check_state_values(where, data)
    if changed is None or "simulation" in changed:
        _validate_simulation(where, data["simulation"])
    target = data["target"]
    if "path" in target:
        if target["path"] != "quintic":
            raise _fail(where, "target.path", f'must be "quintic" (or absent for a set point), got {target["path"]!r}')
        if "duration" not in target:
            raise ScenarioError(
                f"{where}: missing key 'target.duration' (a number > 0), needed by the quintic path", "target"
            )
    _check_outputs(where, data)


@dataclass(frozen=True)
class _ScenarioFile:
    """What every kind of scenario has. ``data`` is the validated TOML content; the other fields are views of it."""

    data: dict[str, Any]
    path: Path | None = None
    #: Set by rkarm's loaders, which have validated ``data``; a scenario built by hand is validated here.
    _checked: bool = field(default=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self._checked:
            _validate(f"{type(self).__name__}(...)", self.data)
            expected = "reduced-arm" if isinstance(self, ReducedArmScenario) else "chain"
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
        _validate(where, data, changed={dotted.split(".")[0] for dotted in overrides})
        return type(self)(data, self.path, _checked=True)


@dataclass(frozen=True)
class Scenario(_ScenarioFile):
    """A validated scenario of the planar chain under a controller (``kind = "chain"``, the default)."""

    @property
    def n(self) -> int:
        """The number of links (without building the chain)."""
        return len(self.data["arm"]["masses"])

    @functools.cached_property
    def chain(self) -> PlanarChain:
        """The arm (built once per scenario)."""
        a = self.data["arm"]
        return PlanarChain(a["masses"], a["lengths"], a.get("gravity", 9.81))

    @property
    def controller(self) -> Controller:
        c = self.data["controller"]
        t = self.data["target"]
        cls = LAWS[c["law"]]
        path = None
        if t.get("path") == "quintic":
            path = Quintic(duration=float(t["duration"]), t0=float(t.get("start", self.t_span[0])))
        model = None
        if "model" in c:
            mm = c["model"]
            model = PlanarChain(mm["masses"], mm["lengths"], mm.get("gravity", 9.81))

        def vec(v: Any) -> tuple[float, ...] | float | None:
            if v is None:
                return None
            return tuple(float(x) for x in v) if isinstance(v, list) else float(v)

        kwargs: dict[str, Any] = {
            "target": tuple(float(x) for x in t["theta"]),
            "path": path,
            "torque_limit": vec(c.get("torque_limit")),
            "period": None if "period" not in c else float(c["period"]),
            "model": model,
        }
        if c["law"] == "sliding-mode":
            kwargs.update(lam=vec(c["lambda"]), k=vec(c["k"]), phi=vec(c["phi"]))
        else:
            kwargs.update(kp=vec(c["kp"]), kd=vec(c["kd"]))
        if c["law"] not in ("pd-gravity", "sliding-mode"):
            kwargs["ki"] = vec(c.get("ki"))
        with _from_validated_scenario():  # checked at load, by the same rules
            return cls(**kwargs)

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
        step = h if h is not None else self.h
        kw: dict[str, Any] = {"h": step} if step is not None else {"rtol": self.rtol or 1e-6, "atol": self.atol or 1e-9}
        m = method or self.method
        r = solve_ivp(arm.system(), self.t_span, arm.y0, method=m, t_eval=self.t_eval, **kw)
        return ReducedArmRun(self.name, m, step, r.t, r.y.T.copy(), arm.exact(r.t).T.copy(), r.status, r.message)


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


def names() -> list[str]:
    """The names of the shipped scenarios."""
    return sorted(p.stem for p in HERE.glob("*.toml"))


def load_scenario(path_or_name: str | Path | dict[str, Any]) -> Any:
    """A scenario from a file path or a shipped name (see :func:`names`), or from a dict with the
    content of a scenario file: a :class:`Scenario`, or a :class:`ReducedArmScenario` for
    ``kind = "reduced-arm"``. Everything is checked here (forms, lengths, values, the method and
    the law), so a scenario that loads can be run; errors are :class:`ScenarioError` naming the
    file, the key and its line."""
    if isinstance(path_or_name, dict):
        return _from_data(path_or_name, None, "<scenario dict>")
    if not isinstance(path_or_name, str | Path):
        raise ScenarioError(
            f"load_scenario: expected a file path, a shipped scenario name or a dict, got {type(path_or_name).__name__}"
        )
    p = _find(path_or_name)
    text = read_toml_text(p, ScenarioError, "scenario file")
    data = parse_toml(text, p, ScenarioError)
    try:
        return _from_data(data, p, str(p))
    except ScenarioError as exc:
        line = key_line(text, exc.key) if exc.key else None
        if line is None:
            raise
        raise ScenarioError(str(exc).replace(f"{p}: ", f"{p}:{line}: ", 1), exc.key) from None


def _find(path_or_name: str | Path) -> Path:
    p = Path(path_or_name)
    if p.exists():
        return p
    shipped = HERE / f"{path_or_name}.toml"
    if isinstance(path_or_name, str) and "/" not in path_or_name and shipped.exists():
        return shipped
    if p.suffix == ".toml" or p.parent != Path("."):
        raise ScenarioError(f"{p}: no such file; check the path (or give a shipped name: {', '.join(names())})")
    raise ScenarioError(f"no scenario named '{path_or_name}'; the shipped ones are: {', '.join(names())}")


def _from_data(data: Any, p: Path | None, where: str) -> Any:
    _validate(where, data)
    if data.get("kind") == "reduced-arm":
        return ReducedArmScenario(data, p, _checked=True)
    return Scenario(data, p, _checked=True)


def parse_toml(text: str, p: Path | str, error: type[RkarmError]) -> dict[str, Any]:
    """``tomllib.loads`` with its failures as ``error``: a syntax error with its line, and a document
    nested too deeply for the parser (tomllib recurses once per level)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = re.search(r"at line (\d+)", str(exc))
        at = f"{p}:{found.group(1)}" if found else f"{p}"
        raise error(f"{at}: not valid TOML: {exc}; fix the syntax there") from None
    except RecursionError:
        raise error(f"{p}: nested too deeply to read (arrays or tables inside each other); flatten it") from None


def key_line(text: str, dotted: str) -> int | None:
    """The line (1-based) where the dotted key is set (or its table begins), or None: enough for
    the keys of a scenario file (``key = ...`` under ``[table]``, or ``table.key = ...``)."""
    table, _, key = dotted.rpartition(".")
    current = ""
    header = None
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if line.startswith("["):
            current = line.strip("[]").split("]")[0].strip().replace(" ", "")
            if current == dotted:
                header = number
            continue
        name = line.split("=", 1)[0].strip().replace(" ", "").strip('"')
        if "=" in line and _join(current, name) == dotted:
            return number
        if "=" in line and not table and current == "" and name == key:
            return number
    return header
