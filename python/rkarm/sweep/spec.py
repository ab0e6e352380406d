"""The sweep file: its parameters (grids, lists, seeded random draws, broadcast and per-joint values), the
records and the summary it asks for, checked as it is read (:func:`load_sweep`, :func:`sweep_from_dict`)."""

from __future__ import annotations

import copy
import functools
import hashlib
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._checks import shown
from .._files import read_toml_text
from .._schema import Schema, check_table, is_integer, is_number
from ..errors import RkarmError
from ..scenarios import Scenario, ScenarioError, SystemScenario, load_scenario, parse_toml
from ..scenarios import names as scenario_names
from ..simulation import METRIC_NAMES

if TYPE_CHECKING:
    pass


#: Where the shipped sweep files live (``example-gains.toml``).
HERE = Path(__file__).resolve().parent

#: The version of the layout of ``sweep.json`` and the chunk files.
FORMAT = 1

DEFAULT_CHUNK_SIZE = 200

#: The most runs a sweep file may have unless it sets ``max_runs``: a typo in a grid (``num = 1000000``
#: for two parameters) is refused at load instead of starting 10^12 runs.
MAX_RUNS = 1_000_000

# The sweep file's tables (rkarm._schema): key -> (form, required). The values' rules follow in the code.
_SCHEMA: Schema = {
    "": {
        "name": ("str", False),
        "title": ("str", False),
        "base": ("str", False, "a scenario name or a path (a string)"),  # required: _load_base says what it may be
        "seed": ("integer", False),
        "combine": ("str", False),
        "chunk_size": ("integer", False),
        "max_runs": ("integer", False),
        "overrides": ("table", False, "a table of dotted scenario keys ([overrides])"),
        "parameter": ("tables", True, "one or more [[parameter]] tables"),
        "record": ("table", False, "a table ([record])"),
        "summary": ("table", False, "a table ([summary])"),
    },
    "parameter": {
        "key": ("str", False, 'a dotted scenario key such as "controller.kp"'),  # required: said in _parameter
        "values": ("list", False),
        "grid": ("table", False),
        "random": ("table", False),
        "broadcast": ("bool", False),
        "joint": ("integer", False),
        "component": ("integer", False),
    },
    "grid": {"start": ("number", True), "stop": ("number", True), "num": ("integer", True)},
    "record": {
        "metrics": ("list", False, "a non-empty list of metric names"),
        "t_eval": ("any", False),
    },
    "summary": {
        "metric": ("str", False),
        "joint": ("integer", False),
        "component": ("integer", False),
        "peak_torque_below": ("number", False),
        "top": ("integer", False),
        "heatmap": ("list", False),
    },
}
# a random parameter's keys depend on its distribution
_RANDOM_KEYS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std")}
#: What a sweep of a system (``kind = "system"``) records of each run: the end state (one column per
#: component, ``y_end_1`` ...), the time it reached, the evaluations of f and the steps.
SYSTEM_METRICS = ("y_end", "t_end", "nfev", "nsteps")
#: Those of them that are one number per run (the others have one column per component).
PER_RUN_METRICS = ("t_end", "nfev", "nsteps")

# keys describing a scenario that do not change its results (left out of the sweep's hash)
_DESCRIPTIVE = ("name", "title", "source", "notes", "outputs")


class SweepError(RkarmError, ValueError):
    """A sweep file or a sweep's output directory is unusable: the message names the file and the key."""


def _require_pyarrow() -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise ImportError("sweeps write Parquet and need pyarrow: pip install 'rkarm[sweep]'") from None
    return pyarrow


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"controller": {"kp": 1}}`` (TOML's reading of ``controller.kp = 1``) as ``{"controller.kp": 1}``."""
    out: dict[str, Any] = {}
    for k, v in table.items():
        dotted = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, dotted + "."))
        else:
            out[dotted] = v
    return out


def _linspace(where: str, key: str, spec: Any, limit: int | None = None) -> list[float]:
    """``{start, stop, num}`` as ``num`` evenly spaced numbers, both ends included (``num`` at most
    ``limit``, checked before the numbers are made)."""
    if not isinstance(spec, dict):
        raise SweepError(f"{where}: key '{key}' must be a table {{start = ..., stop = ..., num = ...}}, got {spec!r}")
    _check_table(where, key, spec, "a grid", schema="grid")
    start, stop, num = spec["start"], spec["stop"], spec["num"]
    for k, v in (("start", start), ("stop", stop)):
        if not math.isfinite(v):
            raise SweepError(f"{where}: key '{key}.{k}' must be a finite number, got {v!r}")
    if num < 1:
        raise SweepError(f"{where}: key '{key}.num' must be an integer >= 1, got {num!r}")
    _check_count(where, f"{key}.num", num, limit)
    return [float(x) for x in np.linspace(float(start), float(stop), int(num))]


def _check_table(where: str, table: str, data: dict[str, Any], what: str, schema: str | None = None) -> None:
    """The keys of one of the sweep file's tables (``schema``: its entry in the schema, default ``table``)."""
    keys = _SCHEMA[table if schema is None else schema]
    check_table(where, table, data, keys, lambda message, _key: SweepError(message), what)


def _check_count(where: str, key: str, count: int, limit: int | None) -> None:
    if limit is not None and count > limit:
        raise SweepError(
            f"{where}: key '{key}' is {count}, more values than the {limit} runs a sweep may have; "
            f"give fewer, or raise the cap with max_runs = N at the top of the sweep file"
        )


@dataclass(frozen=True)
class Parameter:
    """One swept scenario key and its values.

    Attributes
    ----------
    key : str
        A dotted scenario key (``"controller.kp"``).
    values : list
        The values, in order (grids and random draws already expanded).
    broadcast : bool
        Each value is a number given to every joint (every component of a system's list).
    joint : int or None
        Each value is a number for this entry only (1-based): a joint of an arm (``joint = N`` in the file),
        a component of a system's list (``component = N``); the other entries keep the base value.
    """

    key: str
    values: list[Any]
    broadcast: bool = False
    joint: int | None = None

    @property
    def label(self) -> str:
        """The name of this parameter's column: ``key``, or ``key_j`` for one joint (1-based, like the metrics)."""
        return self.key if self.joint is None else f"{self.key}_{self.joint}"

    def canonical(self) -> dict[str, Any]:
        return {"key": self.key, "values": self.values, "broadcast": self.broadcast, "joint": self.joint}


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base scenario (its ``[overrides]`` applied), the parameters and how they combine.

    Attributes
    ----------
    name : str
    where : str
        The sweep file (for messages).
    base : Scenario or SystemScenario
        An arm under a controller, or a bare system (``kind = "system"``).
    parameters : list of Parameter
    combine : {"grid", "zip"}
    chunk_size : int
    metrics : tuple of str
        The recorded metrics (a subset of :data:`rkarm.simulation.METRIC_NAMES`; of :data:`SYSTEM_METRICS`
        for a system).
    t_eval : list of float or None
        Times at which each run's angles are recorded (trajectory files), or None.
    summary : dict
        The ``[summary]`` options (metric, joint, peak_torque_below, top, heatmap).
    """

    name: str
    where: str
    base: Scenario | SystemScenario
    parameters: list[Parameter]
    combine: str = "grid"
    chunk_size: int = DEFAULT_CHUNK_SIZE
    metrics: tuple[str, ...] = METRIC_NAMES
    t_eval: list[float] | None = None
    summary: dict[str, Any] = field(default_factory=dict)
    title: str = ""

    # --- the runs -------------------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        """The number of values of each parameter (the grid's shape, for ``combine = "grid"``)."""
        return tuple(len(p.values) for p in self.parameters)

    @property
    def n_runs(self) -> int:
        if self.combine == "zip":
            return self.shape[0]
        return math.prod(self.shape)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_runs // self.chunk_size)

    @property
    def n_joints(self) -> int:
        """The entries of the per-entry metrics: the arm's joints, or the system's components."""
        return self.base.n

    @property
    def is_system(self) -> bool:
        return isinstance(self.base, SystemScenario)

    @property
    def entry(self) -> str:
        """What the per-entry columns count: ``"joint"``, or ``"component"`` for a system."""
        return "component" if self.is_system else "joint"

    @property
    def labels(self) -> list[str]:
        return [p.label for p in self.parameters]

    def chunk_runs(self, chunk: int) -> range:
        """The run indices (= row ids) of one chunk."""
        return range(chunk * self.chunk_size, min((chunk + 1) * self.chunk_size, self.n_runs))

    def combination(self, run: int) -> tuple[Any, ...]:
        """The parameter values of one run: the Cartesian product in row-major order (the last parameter
        varies fastest) for ``"grid"``, the ``run``-th value of each for ``"zip"``."""
        if not 0 <= run < self.n_runs:
            raise IndexError(f"run {run} out of range: the sweep has {self.n_runs} runs")
        if self.combine == "zip":
            return tuple(p.values[run] for p in self.parameters)
        index = np.unravel_index(run, self.shape)
        return tuple(p.values[int(i)] for p, i in zip(self.parameters, index, strict=True))

    def overrides(self, run: int) -> dict[str, Any]:
        """The dotted-key overrides of one run, applied to :attr:`base`."""
        return _compose(self.base, self.parameters, self.combination(run))

    # --- identity -------------------------------------------------------------------------------------------
    def canonical(self) -> dict[str, Any]:
        """Everything that determines the results, as JSON-ready data (what :attr:`digest` hashes)."""
        base = {k: v for k, v in self.base.data.items() if k not in _DESCRIPTIVE}
        out = {
            "format": FORMAT,
            "base": base,
            "parameters": [p.canonical() for p in self.parameters],
            "combine": self.combine,
            "chunk_size": self.chunk_size,
            "metrics": list(self.metrics),
            "t_eval": self.t_eval,
        }
        files = _function_files(self.base.data)
        if files:  # an edited function file is another sweep: its chunks are not resumed into this one's
            out["function_files"] = files
        return out

    @functools.cached_property
    def digest(self) -> str:
        """SHA-256 of the canonical spec: two sweeps with the same digest write the same chunks."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"), allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()


def _function_files(data: dict[str, Any]) -> dict[str, str]:
    """SHA-256 of each Python file the scenario's compiled functions come from ("file.py:name"), by spec."""
    specs = [
        (data.get(table) or {}).get(key)
        for table, key in (("controller", "function"), ("external_torque", "function"), ("system", "function"),
                           ("system", "jac"))
    ]  # fmt: skip
    out: dict[str, str] = {}
    for spec in specs:
        if isinstance(spec, str) and ".py:" in spec:
            path = Path(spec.rpartition(":")[0])
            try:
                out[spec] = hashlib.sha256(path.read_bytes()).hexdigest()
            except OSError:
                out[spec] = "unreadable"
    return out


def _compose(base: Scenario | SystemScenario, parameters: Sequence[Parameter], combo: Sequence[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for p, v in zip(parameters, combo, strict=True):
        n = _entries(base, p.key)
        if p.joint is not None:
            current = out.get(p.key)
            if current is None:
                current = _per_joint(base, p.key, n)
            current = list(current)
            current[p.joint - 1] = v
            out[p.key] = current
        elif p.broadcast:
            out[p.key] = [v] * n
        else:
            out[p.key] = copy.deepcopy(v)
    return out


def _entries(base: Scenario | SystemScenario, key: str) -> int:
    """How many entries a list-valued key has: one per joint of an arm; for a system, as many as the base's
    list of that key (the state for ``initial.y``, the parameters for ``system.params``)."""
    if isinstance(base, SystemScenario):
        current = _lookup(base.data, key)
        if isinstance(current, list):
            return len(current)
    return base.n


def _lookup(data: dict[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _per_joint(base: Scenario | SystemScenario, key: str, n: int) -> list[Any]:
    v = _lookup(base.data, key)
    if is_number(v):
        return [v] * n
    if isinstance(v, list):
        return list(v)
    raise SweepError(f"key '{key}' has no base value to keep for the other joints")


# --- reading sweep files -----------------------------------------------------------------------------------


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file.

    Parameters
    ----------
    path : str or Path
        A sweep file (``.toml``), or the name of a shipped one (``"example-gains"``).

    Returns
    -------
    Sweep

    Raises
    ------
    SweepError
        A malformed file; the message names the file and the key.
    """
    if not isinstance(path, str | Path):
        raise SweepError(f"load_sweep: expected a sweep file path or a shipped sweep name, got {type(path).__name__}")
    p = Path(path)
    if not p.exists():
        shipped = HERE / f"{path}.toml"
        if isinstance(path, str) and "/" not in path and shipped.exists():
            p = shipped
        else:
            known = ", ".join(sorted(q.stem for q in HERE.glob("*.toml")))
            raise SweepError(f"{p}: no such sweep file; check the path (the shipped sweeps are: {known})")
    data = parse_toml(read_toml_text(p, SweepError, "sweep file"), p, SweepError)
    return sweep_from_dict(data, where=str(p), root=p.resolve().parent, default_name=p.stem)


def sweep_from_dict(
    data: dict[str, Any], *, where: str = "<sweep>", root: str | Path | None = None, default_name: str = "sweep"
) -> Sweep:
    """A :class:`Sweep` from the content of a sweep file.

    Parameters
    ----------
    data : dict
        The TOML content.
    where : str
        Named in error messages.
    root : path, optional
        The directory a relative ``base`` path is taken from (default: the working directory).
    default_name : str
        The name when ``data`` has no ``name``.
    """
    root_dir = Path(root) if root is not None else Path.cwd()
    if not isinstance(data, dict):
        raise SweepError(f"{where}: a sweep must be a table of keys (a dict), got {type(data).__name__}")
    _check_table(where, "", data, "a sweep file")
    name = data.get("name", default_name)
    if not name or "/" in name:
        raise SweepError(f"{where}: key 'name' must be a non-empty string without '/', got {name!r}")
    title = data.get("title", "")
    base = _load_base(where, data, root_dir)
    flat = _flatten(data.get("overrides", {}))
    if flat:
        try:
            base = base.with_overrides(flat)
        except ScenarioError as exc:
            raise SweepError(f"{where}: [overrides]: {exc}") from None
    combine = data.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise SweepError(f'{where}: key \'combine\' must be "grid" (Cartesian product) or "zip", got {combine!r}')
    chunk_size = data.get("chunk_size", DEFAULT_CHUNK_SIZE)
    if chunk_size < 1:
        raise SweepError(f"{where}: key 'chunk_size' must be an integer >= 1 (runs per task), got {chunk_size!r}")
    seed = data.get("seed")
    if seed is not None and seed < 0:
        raise SweepError(f"{where}: key 'seed' must be an integer >= 0, got {seed!r}")
    max_runs = data.get("max_runs", MAX_RUNS)
    if max_runs < 1:
        raise SweepError(f"{where}: key 'max_runs' must be an integer >= 1 (default {MAX_RUNS}), got {max_runs!r}")
    entries = data["parameter"]
    _check_declared_runs(where, entries, combine, max_runs)
    parameters = [_parameter(where, i, e, base, seed, max_runs) for i, e in enumerate(entries)]
    _check_parameter_set(where, parameters)
    if combine == "zip":
        lengths = {p.label: len(p.values) for p in parameters}
        if len(set(lengths.values())) > 1:
            raise SweepError(
                f"{where}: key 'combine' is \"zip\", which needs the same number of values for every parameter, "
                f'got {lengths}; give them equal lengths or use combine = "grid"'
            )
    metrics, t_eval = _record(where, data.get("record", {}), base)
    summary = _summary_options(where, data.get("summary", {}), parameters, metrics, base)
    sweep = Sweep(name, where, base, parameters, combine, chunk_size, metrics, t_eval, summary, title)
    if sweep.n_runs == 0:
        raise SweepError(f"{where}: the sweep has no run")
    if sweep.n_runs > max_runs:
        shape = " x ".join(str(k) for k in sweep.shape)
        raise SweepError(
            f"{where}: the sweep has {sweep.n_runs} runs ({shape}), more than max_runs = {max_runs}; use fewer values "
            f'(grid num, random count), combine = "zip", or raise the cap with max_runs = {sweep.n_runs} at the top'
        )
    try:  # the first run checks what single values cannot (e.g. arm.masses against arm.lengths)
        base.with_overrides(sweep.overrides(0))
    except ScenarioError as exc:
        raise SweepError(f"{where}: the first run's overrides {sweep.overrides(0)} are invalid: {exc}") from None
    return sweep


def _load_base(where: str, data: dict[str, Any], root: Path) -> Scenario | SystemScenario:
    if "base" not in data:
        raise SweepError(f"{where}: missing key 'base' (a shipped scenario name or a scenario file)")
    base = data["base"]
    if not base:
        raise SweepError(f"{where}: key 'base' must be a scenario name or a path (a string), got {base!r}")
    candidate = root / base
    try:
        if candidate.exists():
            sc = load_scenario(candidate)
        elif base in scenario_names():
            sc = load_scenario(base)
        else:
            raise SweepError(
                f"{where}: key 'base': {base!r} is neither a file (relative to {root}) nor a shipped scenario "
                f"({', '.join(scenario_names())})"
            )
    except ScenarioError as exc:
        raise SweepError(f"{where}: key 'base': {exc}") from None
    if not isinstance(sc, Scenario | SystemScenario):
        raise SweepError(
            f"{where}: key 'base': {base!r} is neither an arm under a controller (kind = \"chain\") nor a system "
            '(kind = "system")'
        )
    return sc


def _declared_count(entry: dict[str, Any]) -> int | None:
    """How many values a [[parameter]] declares (None if it is malformed: _parameter then says how)."""
    source = entry.get("values", entry.get("grid", entry.get("random")))
    if isinstance(source, list):
        return len(source)
    count: Any = source.get("num", source.get("count")) if isinstance(source, dict) else None
    return int(count) if is_integer(count) and count >= 1 else None


def _check_declared_runs(where: str, entries: list[dict[str, Any]], combine: str, max_runs: int) -> None:
    """The number of runs from the declared counts, before any value is made or checked (a sweep of
    10^12 runs is refused at once, not after a million values have been validated)."""
    declared = [_declared_count(e) for e in entries]
    counts = [c for c in declared if c is not None]
    if len(counts) < len(declared):
        return
    runs = max(counts) if combine == "zip" else math.prod(counts)
    if runs > max_runs:
        shape = " x ".join(str(c) for c in counts)
        raise SweepError(
            f"{where}: the sweep has {runs} runs ({shape}), more than max_runs = {max_runs}; use fewer values "
            f'(grid num, random count), combine = "zip", or raise the cap with max_runs = {runs} at the top'
        )


def _parameter(
    where: str,
    i: int,
    entry: dict[str, Any],
    base: Scenario | SystemScenario,
    seed: int | None,
    max_runs: int | None = None,
) -> Parameter:
    key = entry.get("key")
    at = f"{where}: parameter {i + 1}" + (f" ({key})" if isinstance(key, str) else "")
    _check_table(at, "", entry, "a [[parameter]]", schema="parameter")
    if not key:
        raise SweepError(f"{at}: missing key 'key' (a dotted scenario key such as \"controller.kp\")")
    if key.split(".")[0] == "simulation":
        raise SweepError(
            f"{at}: key 'key': {key!r} cannot be swept: the simulation settings (method, step, time span) are "
            "shared by every run of a batch; set them in [overrides], or make one sweep per setting"
        )
    sources = [k for k in ("values", "grid", "random") if k in entry]
    if len(sources) != 1:
        raise SweepError(f"{at}: give exactly one of 'values', 'grid' or 'random', got {sources or 'none'}")
    source = sources[0]
    if source == "values":
        values = entry["values"]
        _check_count(at, "values", len(values), max_runs)
    elif source == "grid":
        values = _linspace(at, "grid", entry["grid"], max_runs)
    else:
        values = _random(at, entry["random"], seed, i, max_runs)
    broadcast = entry.get("broadcast", False)
    system = isinstance(base, SystemScenario)
    index_key, other = ("component", "joint") if system else ("joint", "component")
    if other in entry:
        kind = 'a system (kind = "system") has components' if system else "an arm has joints"
        raise SweepError(f"{at}: key '{other}': {kind}; use {index_key} = N")
    joint = entry.get(index_key)
    current = _lookup(base.data, key)
    n = _entries(base, key)
    if system and (joint is not None or broadcast) and not isinstance(current, list):
        what = "component = N" if joint is not None else "broadcast = true"
        raise SweepError(
            f"{at}: key '{index_key if joint is not None else 'broadcast'}': {what} sets entries of a list, but the "
            f"base's '{key}' is {'missing' if current is None else 'not a list'}; give the whole value instead"
        )
    if joint is not None and not 1 <= joint <= n:
        counted = f"the {n} entries of the base's '{key}'" if system else "the arm's links"
        raise SweepError(f"{at}: key '{index_key}' must be an integer from 1 to {n} ({counted}), got {joint!r}")
    if joint is not None and broadcast:
        raise SweepError(f"{at}: keys '{index_key}' and 'broadcast' exclude each other")
    if system and isinstance(current, list):
        # one column per entry: every run's list has the base's length
        odd = next((v for v in values if isinstance(v, list) and len(v) != len(current)), None)
        if odd is not None:
            raise SweepError(
                f"{at}: key '{source}': the value {shown(odd)} has {len(odd)} entries; the base's '{key}' has "
                f"{len(current)}, and every run of a sweep keeps that length"
            )
    if broadcast or joint is not None:
        bad = [v for v in values if not is_number(v)]
        if bad:
            what = "broadcast = true" if broadcast else index_key
            raise SweepError(f"{at}: key '{source}': with {what} every value must be a number, got {bad[0]!r}")
        if joint is not None and current is None:
            raise SweepError(
                f"{at}: key '{index_key}': the base scenario has no value of '{key}' to keep for the other "
                f"{index_key}s; set one in [overrides]"
            )
    elif (
        isinstance(current, list) and any(is_number(v) for v in values) and (system or key.split(".")[-1] not in _GAINS)
    ):
        raise SweepError(
            f"{at}: key '{source}': '{key}' is a list with one entry per {index_key}; give lists of "
            f"{len(current)} numbers, or numbers with broadcast = true (all {index_key}s) or {index_key} = N "
            f"(one {index_key})"
        )
    param = Parameter(key, values, broadcast, joint)
    for v in values:  # each value alone must make a valid scenario
        try:
            base.with_overrides(_compose(base, [param], [v]))
        except ScenarioError as exc:
            raise SweepError(f"{at}: the value {shown(v)} is invalid: {exc}") from None
    return param


# keys whose scenario form is "a number or one per joint": a number alone is valid without broadcast
_GAINS = ("kp", "kd", "ki", "torque_limit")


def _random(at: str, spec: Any, seed: int | None, index: int, max_runs: int | None = None) -> list[float]:
    """Seeded draws: the generator of parameter ``index`` is ``numpy.random.default_rng([seed, index])``,
    so adding a parameter does not change the draws of the others."""
    if not isinstance(spec, dict):
        raise SweepError(f"{at}: key 'random' must be a table {{distribution = ..., count = ..., ...}}, got {spec!r}")
    dist = spec.get("distribution")
    if dist not in _RANDOM_KEYS:
        raise SweepError(f"{at}: key 'random.distribution' must be one of {', '.join(_RANDOM_KEYS)}, got {dist!r}")
    needed = _RANDOM_KEYS[dist]
    allowed = ("distribution", "count", *needed)
    for k in spec:
        if k not in allowed:
            raise SweepError(
                f"{at}: unknown key 'random.{k}' for distribution {dist!r}; its keys are: {', '.join(allowed)}"
            )
    for k in ("count", *needed):
        if k not in spec:
            raise SweepError(f"{at}: missing key 'random.{k}' (distribution {dist!r} needs {', '.join(allowed[1:])})")
    count = spec["count"]
    if not is_integer(count) or count < 1:
        raise SweepError(f"{at}: key 'random.count' must be an integer >= 1, got {count!r}")
    _check_count(at, "random.count", count, max_runs)
    a, b = spec[needed[0]], spec[needed[1]]
    for k, v in ((needed[0], a), (needed[1], b)):
        if not (is_number(v) and math.isfinite(v)):
            raise SweepError(f"{at}: key 'random.{k}' must be a finite number, got {v!r}")
    if dist in ("uniform", "loguniform") and not a < b:
        raise SweepError(f"{at}: keys 'random.low' and 'random.high' need low < high, got {a} and {b}")
    if dist == "loguniform" and not a > 0:
        raise SweepError(f"{at}: key 'random.low' must be > 0 for a loguniform distribution, got {a}")
    if dist == "normal" and not b > 0:
        raise SweepError(f"{at}: key 'random.std' must be > 0, got {b}")
    if seed is None:
        raise SweepError(f"{at}: random values need the top-level key 'seed' (an integer), so the sweep can be rerun")
    rng = np.random.default_rng([seed, index])
    draws: NDArray[np.float64]
    if dist == "uniform":
        draws = rng.uniform(float(a), float(b), size=(int(count),))
    elif dist == "loguniform":
        draws = np.exp(rng.uniform(math.log(a), math.log(b), size=(int(count),)))
    else:
        draws = rng.normal(float(a), float(b), size=(int(count),))
    return [float(x) for x in draws]


def _check_parameter_set(where: str, parameters: list[Parameter]) -> None:
    seen: dict[str, Parameter] = {}
    for p in parameters:
        clash = seen.get(p.label) or (seen.get(p.key) if p.joint is not None else None)
        if clash is None and p.joint is None:
            clash = next((q for q in seen.values() if q.key == p.key), None)
        if clash is not None:
            raise SweepError(
                f"{where}: parameters '{clash.label}' and '{p.label}' set the same value; sweep a key once, "
                "or different joints of it (joint = N)"
            )
        seen[p.label] = p


def _record(where: str, record: Any, base: Scenario | SystemScenario) -> tuple[tuple[str, ...], list[float] | None]:
    _check_table(where, "record", record, "[record]")
    names = SYSTEM_METRICS if isinstance(base, SystemScenario) else METRIC_NAMES
    metrics = record.get("metrics", list(names))
    for m in metrics:
        if m not in names:
            raise SweepError(f"{where}: key 'record.metrics': unknown metric {m!r}; the metrics are: "
                             f"{', '.join(names)}")  # fmt: skip
    ordered = tuple(m for m in names if m in metrics)
    t_eval: list[float] | None = None
    if "t_eval" in record:
        spec = record["t_eval"]
        if isinstance(spec, list):
            if not spec or not all(is_number(x) and math.isfinite(x) for x in spec):
                raise SweepError(
                    f"{where}: key 'record.t_eval' must be a list of finite numbers or {{start, stop, num}}"
                )
            t_eval = [float(x) for x in spec]
        else:
            t_eval = _linspace(where, "record.t_eval", spec)
        t0, t1 = base.t_span
        if any(b <= a for a, b in itertools.pairwise(t_eval)) or t_eval[0] < t0 or t_eval[-1] > t1:
            raise SweepError(
                f"{where}: key 'record.t_eval' must be increasing times within the time span [{t0:g}, {t1:g}]"
            )
    return ordered, t_eval


def _summary_options(
    where: str, summary: Any, parameters: list[Parameter], metrics: tuple[str, ...], base: Scenario | SystemScenario
) -> dict[str, Any]:
    _check_table(where, "summary", summary, "[summary]")
    out = dict(summary)
    n = base.n
    system = isinstance(base, SystemScenario)
    default = "nfev" if system else "settling_time"
    metric = out.setdefault("metric", default if default in metrics else metrics[0])
    if metric not in metrics:
        raise SweepError(f"{where}: key 'summary.metric': {metric!r} is not recorded (record.metrics: {list(metrics)})")
    index_key, other = ("component", "joint") if system else ("joint", "component")
    if other in out:
        raise SweepError(f"{where}: key 'summary.{other}': this sweep's entries are {index_key}s; use {index_key}")
    if system and "component" in out:  # one name in the code for "one entry": joint
        out["joint"] = out.pop("component")
    joint = out.get("joint")
    if joint is not None and not 1 <= joint <= n:
        raise SweepError(f"{where}: key 'summary.{index_key}' must be an integer from 1 to {n}, got {joint!r}")
    limit = out.get("peak_torque_below")
    if limit is not None and system:
        raise SweepError(f"{where}: key 'summary.peak_torque_below' belongs to arm sweeps; a system has no torque")
    if limit is not None:
        if not limit > 0:
            raise SweepError(f"{where}: key 'summary.peak_torque_below' must be a number > 0, got {limit!r}")
        if "peak_torque" not in metrics:
            raise SweepError(f"{where}: key 'summary.peak_torque_below' needs 'peak_torque' in record.metrics")
    top = out.setdefault("top", 10)
    if top < 1:
        raise SweepError(f"{where}: key 'summary.top' must be an integer >= 1, got {top!r}")
    labels = [p.label for p in parameters]
    if "heatmap" in out:
        hm = out["heatmap"]
        if not (isinstance(hm, list) and len(hm) == 2 and all(h in labels for h in hm) and hm[0] != hm[1]):
            raise SweepError(f"{where}: key 'summary.heatmap' must be two different parameters of {labels}, got {hm!r}")
    return out


# --- running ------------------------------------------------------------------------------------------------
