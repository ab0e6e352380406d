"""The scenario schema: every table and key with its form, and the checks of a scenario's values (a file, a
dict, or a scenario after overrides), each error naming the file, the key and the expected form."""

from __future__ import annotations

import math
from typing import Any

from .._checks import shown
from .._schema import KeySpec, Schema, check_table
from ..compiled import load_function
from ..control import COMPILED_LAW as COMPILED
from ..control import LAW_SPECS
from ..errors import InvalidArgumentError, ModelFileError, UnknownMethodError
from ..methods import method
from .arms import ARM_KINDS, Rules, arm_kind, arm_schema, resolve_joint_names
from .system import SYSTEM_TABLES, validate_system

#: The kinds of scenario: an arm under a controller, the papers' reduced linear arm, a bare ODE system.
KINDS = ("chain", "reduced-arm", "system")

#: Every gain of every law (``controller.<gain>``), from the core's law registry.
GAIN_KEYS: tuple[str, ...] = tuple(dict.fromkeys(g.name for spec in LAW_SPECS.values() for g in spec.gains))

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


# key -> (expected form, required); tables are checked one by one (rkarm._schema)
_SCHEMA: Schema = {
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
        "external_torque": ("table", False),
    },
    # "arm" and "controller.model": the keys of their kind of arm (scenarios/arms.py)
    "controller": {
        "law": ("str", True),
        **{gain: ("gains", False) for gain in GAIN_KEYS},
        "torque_limit": ("gains", False),
        "period": ("number", False),
        "model": ("table", False),
        # law = "compiled" (rkarm.control.CompiledLaw): its function and parameters
        "function": ("str", False),
        "params": ("vector", False),
    },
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
    # a torque of the user's own on the arm (rkarm.control.ExternalTorque)
    "external_torque": {"function": ("str", True), "params": ("vector", False)},
}

#: The top-level keys of a scenario of a kind other than "chain", besides its own tables.
_KIND_KEYS: dict[str, KeySpec] = {
    "name": ("str", True),
    "kind": ("str", True),
    "title": ("str", False),
    "source": ("str", False),
    "notes": ("str", False),
    "initial": ("table", True),
    "simulation": ("table", True),
    "outputs": ("table", False),
}

#: ``kind = "reduced-arm"``: the papers' linear model (rkarm.models.LinearArm), no controller.
_REDUCED_SCHEMA: Schema = {
    "": {**_KIND_KEYS, "arm": ("table", True)},
    "arm": {k: ("number", k not in ("T1", "T2")) for k in ("A10", "A11", "B10", "A20", "A21", "B20", "T1", "T2")},
    "initial": {"e": ("vector", True)},
    "simulation": _SCHEMA["simulation"],
    "outputs": _SCHEMA["outputs"],
}

#: ``kind = "system"``: a bare ODE (scenarios/system.py).
_SYSTEM_SCHEMA: Schema = {
    "": {**_KIND_KEYS, "system": ("table", True)},
    **SYSTEM_TABLES,
    "simulation": _SCHEMA["simulation"],
    "outputs": _SCHEMA["outputs"],
}


def _check_table(where: str, table: str, data: dict[str, Any], schemas: Schema = _SCHEMA) -> None:
    check_table(where, table, data, schemas[table], ScenarioError)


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


#: The schema's value checks, for the arm kinds' rules (scenarios/arms.py).
_RULES = Rules(entries=_check_entries, fail=_fail)


def _check_arm_table(where: str, table: str, arm: dict[str, Any]) -> None:
    """An arm table's keys by its kind (scenarios/arms.py), and the kind's name."""
    kind = arm.get("kind", "planar")
    if not isinstance(kind, str) or arm_kind(arm) is None:
        raise _fail(
            where, f"{table}.kind", f"must be one of {', '.join(ARM_KINDS)} (default planar), got {shown(kind)}"
        )
    check_table(where, table, arm, arm_schema(arm)[""], ScenarioError)


def _check_arm(where: str, table: str, arm: dict[str, Any]) -> None:
    """The values of an arm table, by its kind's rules."""
    kind = arm_kind(arm)
    assert kind is not None, "the arm table was checked"
    kind.check(where, table, arm, _RULES)


_GAIN_RULES = {
    "finite": (_finite, "finite"),
    "nonnegative": (lambda x: _finite(x) and x >= 0, ">= 0 (0: sign function)"),
}


def _check_controller_values(where: str, c: dict[str, Any]) -> None:
    """The core's rules (its law registry, control/law.rs), checked at load so that a bad file fails before
    a run; the law and its gains' names were checked by ``_check_law``."""
    if "params" in c:
        _check_entries(where, "controller.params", c["params"], _finite, "finite")
    for g in LAW_SPECS[c["law"]].gains if c["law"] in LAW_SPECS else ():
        if g.name in c:
            ok, what = _GAIN_RULES[g.rule]
            _check_entries(where, f"controller.{g.name}", c[g.name], ok, what)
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
    arm = data["arm"]
    n = _joints(where, "arm", arm)
    vectors = [(f"arm.{k}", arm[k]) for k in _per_joint(arm)] + [("target.theta", data["target"]["theta"])]
    vectors += [(f"initial.{k}", data["initial"][k]) for k in ("theta", "dtheta", "integral") if k in data["initial"]]
    for k in (*GAIN_KEYS, "torque_limit"):
        if isinstance(data["controller"].get(k), list):
            vectors.append((f"controller.{k}", data["controller"][k]))
    model = data["controller"].get("model")
    if model is not None:
        vectors += [(f"controller.model.{k}", model[k]) for k in _per_joint(model)]
    for key, v in vectors:
        if len(v) != n:
            raise _fail(where, key, f"has {len(v)} entries; the arm has {n} {_counted(arm)}: give {n}")


def _joints(where: str, table: str, arm: dict[str, Any]) -> int:
    """The number of joints of an arm table; a kind that reads a file to know it reports a file it
    cannot read at the file's key."""
    kind = arm_kind(arm)
    assert kind is not None, "the arm table was checked"
    try:
        return kind.joints(arm)
    except (ModelFileError, InvalidArgumentError) as exc:
        raise _fail(where, f"{table}.{kind.paths[0]}" if kind.paths else table, str(exc)) from None


def _counted(arm: dict[str, Any]) -> str:
    """What the arm's joint count is counted from, for a message: "links (arm.masses)"."""
    kind = arm_kind(arm)
    assert kind is not None, "the arm table was checked"
    if kind.paths:  # a description file: its moving joints
        return f"joints (arm.{kind.paths[0]})"
    return f"links (arm.{kind.per_joint[0]})" if kind.per_joint else "links"


def _per_joint(arm: dict[str, Any]) -> tuple[str, ...]:
    kind = arm_kind(arm)
    assert kind is not None, "the arm table was checked"
    return kind.per_joint


def _check_law(where: str, c: dict[str, Any]) -> None:
    """The law is in the core's registry, its required gains are given, no other law's gains are; a
    compiled law has its function and no gains."""
    if c["law"] == COMPILED:
        if "function" not in c:
            raise ScenarioError(
                f"{where}: missing key 'controller.function' (\"laws.py:name\", a file relative to this one, or "
                f"\"module:name\"), needed by the law 'compiled'",
                "controller",
            )
        for key in GAIN_KEYS:
            if key in c:
                raise _fail(where, f"controller.{key}", "does not belong to a compiled law; give its numbers as params")
        try:
            load_function(c["function"])
        except InvalidArgumentError as exc:
            raise _fail(where, "controller.function", f"{exc}") from None
        return
    for key in ("function", "params"):
        if key in c:
            raise _fail(where, f"controller.{key}", f"belongs to law = {COMPILED!r} only, not {c['law']!r}")
    spec = LAW_SPECS.get(c["law"])
    if spec is None:
        laws = ", ".join(sorted([*LAW_SPECS, COMPILED]))
        raise _fail(where, "controller.law", f"must be one of {laws}; got {c['law']!r}")
    for key in spec.required:
        if key not in c:
            raise ScenarioError(
                f"{where}: missing key 'controller.{key}' (a number or a list), needed by {spec.name!r}", "controller"
            )
    for key in GAIN_KEYS:
        if key in c and key not in spec.gain_names:
            raise _fail(
                where,
                f"controller.{key}",
                f"does not belong to the law {spec.name!r}; its gains are {', '.join(spec.gain_names)}",
            )


def resolve_names(where: str, data: Any) -> None:
    """Before :func:`validate`: the per-joint values given by joint name become lists, in place
    (:func:`rkarm.scenarios.arms.resolve_joint_names`)."""
    if isinstance(data, dict) and data.get("kind", "chain") == "chain":
        resolve_joint_names(where, data, _fail)


def _check_external_torque(where: str, e: dict[str, Any]) -> None:
    """The external torque's function loads and its parameters are finite."""
    if "params" in e:
        _check_entries(where, "external_torque.params", e["params"], _finite, "finite")
    try:
        load_function(e["function"])
    except InvalidArgumentError as exc:
        raise _fail(where, "external_torque.function", f"{exc}") from None


def validate(where: str, data: Any, changed: set[str] | None = None) -> None:
    """Raise ScenarioError unless ``data`` is a valid scenario. With ``changed``, the tables of a
    validated scenario that were overridden: the others keep their checked forms, so only these
    tables are checked key by key (the cross-table checks always run)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: a scenario must be a table of keys (a dict), got {type(data).__name__}")
    kind = data.get("kind", "chain")
    if kind == "reduced-arm":
        _validate_reduced(where, data)
        return
    if kind == "system":
        validate_system(where, data, _fail, ScenarioError, _SYSTEM_SCHEMA)
        _validate_simulation(where, data["simulation"])
        _check_outputs(where, data)
        return
    if kind not in KINDS:
        raise _fail(where, "kind", f'must be one of {", ".join(KINDS)} ("chain" by default), got {shown(kind)}')
    data = {k: v for k, v in data.items() if k != "kind"}
    _check_table(where, "", data)
    for table in ("arm", "controller", "target", "initial", "simulation", "outputs", "external_torque"):
        if table in data and (changed is None or table in changed):
            check = _check_arm_table if table == "arm" else _check_table
            check(where, table, data[table])
    if "model" in data["controller"] and (changed is None or "controller" in changed):
        _check_arm_table(where, "controller.model", data["controller"]["model"])
    _check_lengths(where, data)
    _check_law(where, data["controller"])
    if "external_torque" in data and (changed is None or "external_torque" in changed):
        _check_external_torque(where, data["external_torque"])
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
