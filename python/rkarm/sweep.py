"""Parameter sweeps: a TOML sweep file varies a base scenario over grids, lists or seeded random draws;
:func:`run_sweep` runs it in chunks on the local cores or on a Dask cluster, each chunk written to its own
Parquet file with an atomic rename, so an interrupted sweep resumes where it stopped.

>>> import rkarm.sweep
>>> sw = rkarm.sweep.load_sweep(rkarm.sweep.HERE / "example-gains.toml")
>>> sw.n_runs, sw.n_chunks, sw.labels
(25, 5, ['controller.kp', 'controller.kd'])

The format, the modes, resume and fault tolerance are described in ``docs/sweeps.md``.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import hashlib
import itertools
import json
import math
import os
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from . import __version__
from ._checks import shown
from ._files import read_toml_text
from .batch import simulate_batch
from .errors import Interrupted, RkarmError
from .scenarios import Scenario, ScenarioError, load_scenario, parse_toml
from .scenarios import names as scenario_names
from .simulation import METRIC_NAMES

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["HERE", "Parameter", "Sweep", "SweepError", "SweepResult", "load_sweep", "open_sweep", "run_sweep"]

#: Where the shipped sweep files live (``example-gains.toml``).
HERE = Path(__file__).resolve().parent / "sweeps"

#: The version of the layout of ``sweep.json`` and the chunk files.
FORMAT = 1

DEFAULT_CHUNK_SIZE = 200

#: The most runs a sweep file may have unless it sets ``max_runs``: a typo in a grid (``num = 1000000``
#: for two parameters) is refused at load instead of starting 10^12 runs.
MAX_RUNS = 1_000_000

_TOP_KEYS = (
    "name", "title", "base", "seed", "combine", "chunk_size", "max_runs", "overrides", "parameter", "record", "summary",
)  # fmt: skip
_PARAMETER_KEYS = ("key", "values", "grid", "random", "broadcast", "joint")
_GRID_KEYS = ("start", "stop", "num")
_RANDOM_KEYS = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std")}
_RECORD_KEYS = ("metrics", "t_eval")
_SUMMARY_KEYS = ("metric", "joint", "peak_torque_below", "top", "heatmap")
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


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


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
    for k in spec:
        if k not in _GRID_KEYS:
            raise SweepError(f"{where}: unknown key '{key}.{k}'; the keys of this table are: {', '.join(_GRID_KEYS)}")
    for k in _GRID_KEYS:
        if k not in spec:
            raise SweepError(f"{where}: missing key '{key}.{k}'")
    start, stop, num = spec["start"], spec["stop"], spec["num"]
    for k, v in (("start", start), ("stop", stop)):
        if not (_is_number(v) and math.isfinite(v)):
            raise SweepError(f"{where}: key '{key}.{k}' must be a finite number, got {v!r}")
    if not _is_int(num) or num < 1:
        raise SweepError(f"{where}: key '{key}.num' must be an integer >= 1, got {num!r}")
    _check_count(where, f"{key}.num", num, limit)
    return [float(x) for x in np.linspace(float(start), float(stop), int(num))]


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
        Each value is a number given to every joint.
    joint : int or None
        Each value is a number for this joint only (1-based); the other joints keep the base value.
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
    base : Scenario
    parameters : list of Parameter
    combine : {"grid", "zip"}
    chunk_size : int
    metrics : tuple of str
        The recorded metrics (a subset of :data:`rkarm.simulation.METRIC_NAMES`).
    t_eval : list of float or None
        Times at which each run's angles are recorded (trajectory files), or None.
    summary : dict
        The ``[summary]`` options (metric, joint, peak_torque_below, top, heatmap).
    """

    name: str
    where: str
    base: Scenario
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
        return self.base.n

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
        return {
            "format": FORMAT,
            "base": base,
            "parameters": [p.canonical() for p in self.parameters],
            "combine": self.combine,
            "chunk_size": self.chunk_size,
            "metrics": list(self.metrics),
            "t_eval": self.t_eval,
        }

    @functools.cached_property
    def digest(self) -> str:
        """SHA-256 of the canonical spec: two sweeps with the same digest write the same chunks."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"), allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()


def _compose(base: Scenario, parameters: Sequence[Parameter], combo: Sequence[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    n = base.n
    for p, v in zip(parameters, combo, strict=True):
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


def _lookup(data: dict[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _per_joint(base: Scenario, key: str, n: int) -> list[Any]:
    v = _lookup(base.data, key)
    if _is_number(v):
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
    for key in data:
        if key not in _TOP_KEYS:
            raise SweepError(f"{where}: unknown key '{key}'; the keys of a sweep file are: {', '.join(_TOP_KEYS)}")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name or "/" in name:
        raise SweepError(f"{where}: key 'name' must be a non-empty string without '/', got {name!r}")
    title = data.get("title", "")
    if not isinstance(title, str):
        raise SweepError(f"{where}: key 'title' must be a string, got {title!r}")
    base = _load_base(where, data, root_dir)
    overrides = data.get("overrides", {})
    if not isinstance(overrides, dict):
        raise SweepError(f"{where}: key 'overrides' must be a table of dotted scenario keys ([overrides])")
    flat = _flatten(overrides)
    if flat:
        try:
            base = base.with_overrides(flat)
        except ScenarioError as exc:
            raise SweepError(f"{where}: [overrides]: {exc}") from None
    combine = data.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise SweepError(f'{where}: key \'combine\' must be "grid" (Cartesian product) or "zip", got {combine!r}')
    chunk_size = data.get("chunk_size", DEFAULT_CHUNK_SIZE)
    if not _is_int(chunk_size) or chunk_size < 1:
        raise SweepError(f"{where}: key 'chunk_size' must be an integer >= 1 (runs per task), got {chunk_size!r}")
    seed = data.get("seed")
    if seed is not None and (not _is_int(seed) or seed < 0):
        raise SweepError(f"{where}: key 'seed' must be an integer >= 0, got {seed!r}")
    max_runs = data.get("max_runs", MAX_RUNS)
    if not _is_int(max_runs) or max_runs < 1:
        raise SweepError(f"{where}: key 'max_runs' must be an integer >= 1 (default {MAX_RUNS}), got {max_runs!r}")
    entries = data.get("parameter")
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict) for e in entries):
        raise SweepError(f"{where}: key 'parameter' must be one or more [[parameter]] tables, got {shown(entries)}")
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
    summary = _summary_options(where, data.get("summary", {}), parameters, metrics, base.n)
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


def _load_base(where: str, data: dict[str, Any], root: Path) -> Scenario:
    if "base" not in data:
        raise SweepError(f"{where}: missing key 'base' (a shipped scenario name or a scenario file)")
    base = data["base"]
    if not isinstance(base, str) or not base:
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
    if not isinstance(sc, Scenario):
        raise SweepError(f"{where}: key 'base': {base!r} is not an arm under a controller (kind = \"chain\")")
    return sc


def _declared_count(entry: dict[str, Any]) -> int | None:
    """How many values a [[parameter]] declares (None if it is malformed: _parameter then says how)."""
    source = entry.get("values", entry.get("grid", entry.get("random")))
    if isinstance(source, list):
        return len(source)
    count: Any = source.get("num", source.get("count")) if isinstance(source, dict) else None
    return int(count) if _is_int(count) and count >= 1 else None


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
    where: str, i: int, entry: dict[str, Any], base: Scenario, seed: int | None, max_runs: int | None = None
) -> Parameter:
    key = entry.get("key")
    at = f"{where}: parameter {i + 1}" + (f" ({key})" if isinstance(key, str) else "")
    for k in entry:
        if k not in _PARAMETER_KEYS:
            raise SweepError(f"{at}: unknown key '{k}'; the keys of a [[parameter]] are: {', '.join(_PARAMETER_KEYS)}")
    if not isinstance(key, str) or not key:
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
        if not isinstance(values, list) or not values:
            raise SweepError(f"{at}: key 'values' must be a non-empty list, got {shown(values)}")
        _check_count(at, "values", len(values), max_runs)
    elif source == "grid":
        values = _linspace(at, "grid", entry["grid"], max_runs)
    else:
        values = _random(at, entry["random"], seed, i, max_runs)
    broadcast = entry.get("broadcast", False)
    if not isinstance(broadcast, bool):
        raise SweepError(f"{at}: key 'broadcast' must be true or false, got {broadcast!r}")
    joint = entry.get("joint")
    n = base.n
    if joint is not None and (not _is_int(joint) or not 1 <= joint <= n):
        raise SweepError(f"{at}: key 'joint' must be an integer from 1 to {n} (the arm's links), got {joint!r}")
    if joint is not None and broadcast:
        raise SweepError(f"{at}: keys 'joint' and 'broadcast' exclude each other")
    current = _lookup(base.data, key)
    if broadcast or joint is not None:
        bad = [v for v in values if not _is_number(v)]
        if bad:
            what = "broadcast = true" if broadcast else "joint"
            raise SweepError(f"{at}: key '{source}': with {what} every value must be a number, got {bad[0]!r}")
        if joint is not None and current is None:
            raise SweepError(
                f"{at}: key 'joint': the base scenario has no value of '{key}' to keep for the other joints; "
                "set one in [overrides]"
            )
    elif isinstance(current, list) and any(_is_number(v) for v in values) and key.split(".")[-1] not in _GAINS:
        raise SweepError(
            f"{at}: key '{source}': '{key}' is a list with one entry per joint; give lists of {n} numbers, or "
            "numbers with broadcast = true (all joints) or joint = N (one joint)"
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
    if not _is_int(count) or count < 1:
        raise SweepError(f"{at}: key 'random.count' must be an integer >= 1, got {count!r}")
    _check_count(at, "random.count", count, max_runs)
    a, b = spec[needed[0]], spec[needed[1]]
    for k, v in ((needed[0], a), (needed[1], b)):
        if not (_is_number(v) and math.isfinite(v)):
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


def _record(where: str, record: Any, base: Scenario) -> tuple[tuple[str, ...], list[float] | None]:
    if not isinstance(record, dict):
        raise SweepError(f"{where}: key 'record' must be a table ([record])")
    for k in record:
        if k not in _RECORD_KEYS:
            raise SweepError(f"{where}: unknown key 'record.{k}'; the keys of [record] are: {', '.join(_RECORD_KEYS)}")
    metrics = record.get("metrics", list(METRIC_NAMES))
    if not isinstance(metrics, list) or not metrics:
        raise SweepError(f"{where}: key 'record.metrics' must be a non-empty list of metric names")
    for m in metrics:
        if m not in METRIC_NAMES:
            raise SweepError(f"{where}: key 'record.metrics': unknown metric {m!r}; the metrics are: "
                             f"{', '.join(METRIC_NAMES)}")  # fmt: skip
    ordered = tuple(m for m in METRIC_NAMES if m in metrics)
    t_eval: list[float] | None = None
    if "t_eval" in record:
        spec = record["t_eval"]
        if isinstance(spec, list):
            if not spec or not all(_is_number(x) and math.isfinite(x) for x in spec):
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
    where: str, summary: Any, parameters: list[Parameter], metrics: tuple[str, ...], n: int
) -> dict[str, Any]:
    if not isinstance(summary, dict):
        raise SweepError(f"{where}: key 'summary' must be a table ([summary])")
    for k in summary:
        if k not in _SUMMARY_KEYS:
            raise SweepError(
                f"{where}: unknown key 'summary.{k}'; the keys of [summary] are: {', '.join(_SUMMARY_KEYS)}"
            )
    out = dict(summary)
    metric = out.setdefault("metric", "settling_time" if "settling_time" in metrics else metrics[0])
    if metric not in metrics:
        raise SweepError(f"{where}: key 'summary.metric': {metric!r} is not recorded (record.metrics: {list(metrics)})")
    joint = out.get("joint")
    if joint is not None and (not _is_int(joint) or not 1 <= joint <= n):
        raise SweepError(f"{where}: key 'summary.joint' must be an integer from 1 to {n}, got {joint!r}")
    limit = out.get("peak_torque_below")
    if limit is not None:
        if not _is_number(limit) or not limit > 0:
            raise SweepError(f"{where}: key 'summary.peak_torque_below' must be a number > 0, got {limit!r}")
        if "peak_torque" not in metrics:
            raise SweepError(f"{where}: key 'summary.peak_torque_below' needs 'peak_torque' in record.metrics")
    top = out.setdefault("top", 10)
    if not _is_int(top) or top < 1:
        raise SweepError(f"{where}: key 'summary.top' must be an integer >= 1, got {top!r}")
    labels = [p.label for p in parameters]
    if "heatmap" in out:
        hm = out["heatmap"]
        if not (isinstance(hm, list) and len(hm) == 2 and all(h in labels for h in hm) and hm[0] != hm[1]):
            raise SweepError(f"{where}: key 'summary.heatmap' must be two different parameters of {labels}, got {hm!r}")
    return out


# --- running ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _ChunkJob:
    """Everything a worker needs for one chunk (picklable: it travels to Dask workers)."""

    chunk: int
    runs: tuple[int, int]
    base: Scenario
    overrides: list[dict[str, Any]]
    columns: list[tuple[str, list[Any]]]
    metrics: tuple[str, ...]
    t_eval: list[float] | None
    threads: int
    digest: str
    directory: str


def _chunk_path(directory: Path, chunk: int) -> Path:
    return directory / f"chunk-{chunk:05d}.parquet"


def _traj_path(directory: Path, chunk: int) -> Path:
    return directory / f"traj-{chunk:05d}.parquet"


def _write_atomic(table: Any, path: Path) -> None:
    """Write a Parquet file under a temporary name in the same directory, flush it to disk, then rename it
    (``os.replace`` is atomic): a reader, or a resumed sweep, sees the whole file or none."""
    pq = _require_pyarrow().parquet
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _run_chunk(job: _ChunkJob) -> int:
    """Run one chunk and write its files; returns the number of rows. Runs in a Dask worker or locally."""
    pa = _require_pyarrow()
    res = simulate_batch(job.base, job.overrides, t_eval=job.t_eval, threads=job.threads or None)
    n = res.n
    start, stop = job.runs
    cols: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    for label, values in job.columns:
        if isinstance(values[0], list):
            arr = np.asarray(values, dtype=np.float64)
            for i in range(arr.shape[1]):
                cols[f"{label}[{i}]"] = arr[:, i]
        else:
            cols[label] = np.asarray(values)
    for name in job.metrics:
        for i in range(n):
            cols[f"{name}_{i + 1}"] = res.metrics[name][:, i]
    for i in range(n):
        cols[f"final_theta_{i + 1}"] = res.final_theta[:, i]
    cols["status"] = res.status.astype(np.int32)
    cols["nsteps"] = res.nsteps.astype(np.int64)
    cols["message"] = res.message
    meta = {"rkarm.sweep": job.digest, "rkarm.chunk": str(job.chunk)}
    directory = Path(job.directory)
    if job.t_eval is not None and res.theta is not None:
        m = len(job.t_eval)
        traj: dict[str, Any] = {
            "run": np.repeat(cols["run"], m),
            "t": np.tile(np.asarray(job.t_eval), stop - start),
        }
        for i in range(n):
            traj[f"theta_{i + 1}"] = res.theta[:, :, i].reshape(-1)
        _write_atomic(pa.table(traj).replace_schema_metadata(meta), _traj_path(directory, job.chunk))
    _write_atomic(pa.table(cols).replace_schema_metadata(meta), _chunk_path(directory, job.chunk))
    return stop - start


def _chunk_ok(sweep: Sweep, directory: Path, chunk: int) -> bool:
    """Whether a chunk's files exist and hold this sweep's rows of this chunk."""
    pq = _require_pyarrow().parquet
    files = [_chunk_path(directory, chunk)] + ([_traj_path(directory, chunk)] if sweep.t_eval is not None else [])
    runs = sweep.chunk_runs(chunk)
    for i, path in enumerate(files):
        if not path.exists():
            return False
        try:
            meta = pq.read_metadata(path)
            digest = (meta.metadata or {}).get(b"rkarm.sweep", b"").decode()
            rows = len(runs) * (1 if i == 0 else len(sweep.t_eval or []))
            if digest != sweep.digest or meta.num_rows != rows:
                return False
            if i == 0:
                got = pq.read_table(path, columns=["run"]).column("run").to_numpy()
                if not np.array_equal(got, np.arange(runs.start, runs.stop)):
                    return False
        except (OSError, ValueError, KeyError):
            return False
    return True


def _prepare(sweep: Sweep, out: Path, resume: bool) -> None:
    """Check the output directory against the sweep (``sweep.json``), record the sweep, clear stale files."""
    info_path = out / "sweep.json"
    chunks = out / "chunks"
    if info_path.exists():
        try:
            info = json.loads(info_path.read_text())
            old = str(info["digest"])
        except (ValueError, KeyError, TypeError):
            raise SweepError(
                f"{info_path}: not a sweep record (sweep.json); remove {out} or choose another out dir"
            ) from None
        if old != sweep.digest:
            raise SweepError(
                f"{out} holds a different sweep ({info.get('name')!r}, {old[:12]} from {info.get('source')}); this "
                f"one ({sweep.name!r} from {sweep.where}) is {sweep.digest[:12]}. Choose another out dir (--out) "
                "or remove that one"
            )
    elif out.exists() and any(out.iterdir()):
        raise SweepError(f"{out} is not empty and holds no sweep.json: choose another out dir (--out) or empty it")
    chunks.mkdir(parents=True, exist_ok=True)
    for stale in chunks.glob(".*.tmp"):  # left by a process killed while writing
        stale.unlink(missing_ok=True)
    if not resume:
        for old_file in itertools.chain(chunks.glob("chunk-*.parquet"), chunks.glob("traj-*.parquet")):
            old_file.unlink()
    record = {
        "format": FORMAT,
        "name": sweep.name,
        "title": sweep.title,
        "source": sweep.where,
        "digest": sweep.digest,
        "rkarm_version": __version__,
        "n_runs": sweep.n_runs,
        "n_chunks": sweep.n_chunks,
        "parameters": sweep.labels,
        "summary": sweep.summary,
        "spec": sweep.canonical(),
    }
    tmp = info_path.with_name(f".sweep.json.{uuid.uuid4().hex}.tmp")
    tmp.write_text(json.dumps(record, indent=1, allow_nan=True) + "\n")
    os.replace(tmp, info_path)


def _job(sweep: Sweep, chunk: int, threads: int, directory: Path) -> _ChunkJob:
    runs = sweep.chunk_runs(chunk)
    combos = [sweep.combination(r) for r in runs]
    overrides = [_compose(sweep.base, sweep.parameters, c) for c in combos]
    columns = [(p.label, [c[k] for c in combos]) for k, p in enumerate(sweep.parameters)]
    return _ChunkJob(
        chunk, (runs.start, runs.stop), sweep.base, overrides, columns, sweep.metrics, sweep.t_eval, threads,
        sweep.digest, str(directory),
    )  # fmt: skip


class _Progress:
    """A rich progress bar of runs with runs/s and the time left (or nothing)."""

    def __init__(self, enabled: bool, total: int, done: int) -> None:
        self.enabled, self.total, self.done, self.start_done = enabled, total, done, done
        self.start = time.perf_counter()
        self.bar: Any = None

    def __enter__(self) -> _Progress:
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            columns = (TextColumn("runs"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
                       TimeRemainingColumn())  # fmt: skip
            self.bar = Progress(*columns)
            self.bar.__enter__()
            self.task = self.bar.add_task("sweep", total=self.total, completed=self.done, rate="")
        return self

    def advance(self, rows: int) -> None:
        self.done += rows
        if self.bar is not None:
            rate = (self.done - self.start_done) / max(time.perf_counter() - self.start, 1e-9)
            self.bar.update(self.task, completed=self.done, rate=f"{rate:.0f} runs/s")

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


def run_sweep(
    path_or_spec: str | Path | Sweep,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    local_cluster: bool = False,
    resume: bool = False,
    progress: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    connect_timeout: float | None = None,
) -> SweepResult:
    """Run a sweep, chunk by chunk, into ``out_dir``.

    Parameters
    ----------
    path_or_spec : path or Sweep
        A sweep file, a shipped sweep's name, or a :class:`Sweep` (:func:`load_sweep`, :func:`sweep_from_dict`).
    out_dir : path
        Receives ``sweep.json`` and ``chunks/chunk-00000.parquet`` ... (and ``chunks/traj-*.parquet`` with
        ``record.t_eval``). Must be empty, absent, or hold this same sweep.
    workers : int, optional
        Local mode: the threads of each chunk (default all cores). With ``local_cluster``: the worker processes
        (default 2).
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster (``"tcp://host:8786"``, or a connected client): one task per chunk, each written
        by its worker, so ``out_dir`` must be on a filesystem every worker sees at the same path.
    local_cluster : bool
        Start a ``distributed.LocalCluster`` of ``workers`` single-threaded processes for this sweep.
    resume : bool
        Keep the chunks already written by an earlier run of this sweep (each checked: its sweep hash, its rows)
        and run only the others. Without it every chunk is computed again.
    progress : bool
        Show a progress bar (runs, runs/s, time left), updated as chunks finish.
    on_chunk : callable(chunk, rows), optional
        Called in this process after each chunk has been written.
    connect_timeout : float, optional
        Seconds to wait for the scheduler to answer (default ``$RKARM_DASK_TIMEOUT``, else
        :data:`DEFAULT_CONNECT_TIMEOUT`), and for it to have a worker.

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepError
        A bad sweep file, an out dir holding another sweep, a chunk that failed on every retry.
    rkarm.errors.InvalidArgumentError
        A malformed scheduler address or connect timeout (checked before anything is written).
    SchedulerError
        The scheduler does not answer within the timeout, has no workers, or was lost mid-sweep (the finished
        chunks stay; ``.partial`` is the :class:`SweepResult` and the message says how to resume).
    rkarm.errors.Interrupted
        On Ctrl-C (or a ``KeyboardInterrupt`` from ``on_chunk``): no new chunk is started, the finished chunks
        stay; ``.partial`` is the :class:`SweepResult` and the message says how to resume.
    """
    sweep = path_or_spec if isinstance(path_or_spec, Sweep) else load_sweep(path_or_spec)
    if scheduler is not None and local_cluster:
        raise SweepError("run_sweep: give a scheduler address or local_cluster=True, not both")
    if scheduler is not None and workers is not None:
        raise SweepError("run_sweep: workers applies to local runs and local clusters; a scheduler has its workers")
    if workers is not None and (not _is_int(workers) or workers < 1):
        raise SweepError(f"run_sweep: workers must be an integer >= 1, got {workers!r}")
    _require_pyarrow()
    timeout = _dask_connect_timeout(connect_timeout) if scheduler is not None or connect_timeout is not None else 0.0
    if scheduler is not None:
        _check_scheduler(scheduler)
    out = Path(out_dir)
    _prepare(sweep, out, resume)
    chunks_dir = out / "chunks"
    todo = [c for c in range(sweep.n_chunks) if not (resume and _chunk_ok(sweep, chunks_dir, c))]
    done_rows = sweep.n_runs - sum(len(sweep.chunk_runs(c)) for c in todo)
    result = SweepResult(sweep, out)
    try:
        with _Progress(progress, sweep.n_runs, done_rows) as bar:

            def finished(chunk: int, rows: int) -> None:
                bar.advance(rows)
                if on_chunk is not None:
                    on_chunk(chunk, rows)

            if scheduler is None and not local_cluster:
                for c in todo:
                    finished(c, _run_chunk(_job(sweep, c, workers or 0, chunks_dir)))
            else:
                _run_dask(sweep, todo, chunks_dir, scheduler, local_cluster, workers, finished, timeout)
    except KeyboardInterrupt:
        have = sum(_chunk_path(chunks_dir, c).exists() for c in range(sweep.n_chunks))
        raise Interrupted(
            f"sweep {sweep.name!r} interrupted: {have} of {sweep.n_chunks} chunks are in {chunks_dir}; "
            f"run it again with resume (rkarm sweep {sweep.where} --out {out} --resume) to finish it",
            result,
        ) from None
    for stale in chunks_dir.glob(".*.tmp"):
        stale.unlink(missing_ok=True)
    return result


#: Seconds to wait for a Dask scheduler to answer when ``connect_timeout`` is not given and ``$RKARM_DASK_TIMEOUT``
#: is not set. Short, so that a wrong address fails at once; raise it for a scheduler behind a slow network.
DEFAULT_CONNECT_TIMEOUT = 5.0

# the schemes distributed connects to (distributed.comm.registry); bare HOST:PORT means tcp, as for distributed
_SCHEDULER_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss", "inproc")
_SCHEDULER_EXAMPLE = "tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786 (the address `dask scheduler` prints)"


class SchedulerError(RkarmError, ConnectionError):
    """The Dask scheduler does not answer, has no workers, or was lost mid-sweep: the message names the address
    and what to do. ``partial`` is the :class:`SweepResult` of the chunks kept when the sweep had started."""

    def __init__(self, message: str, partial: SweepResult | None = None) -> None:
        super().__init__(message)
        self.partial = partial


def _check_scheduler(scheduler: Any) -> None:
    """A scheduler is an address (checked by :func:`_check_scheduler_address`) or a ``distributed.Client``."""
    from .errors import InvalidArgumentError

    if isinstance(scheduler, str):
        _check_scheduler_address(scheduler)
    elif not (callable(getattr(scheduler, "submit", None)) and hasattr(scheduler, "nthreads")):
        raise InvalidArgumentError(
            f"scheduler must be an address ({_SCHEDULER_EXAMPLE}) or a distributed.Client, got {scheduler!r}"
        )


def _check_scheduler_address(address: str) -> None:
    """Raise InvalidArgumentError unless ``address`` has the form distributed connects to: ``[SCHEME://]HOST:PORT``
    (``inproc://NAME`` for a scheduler in this process)."""
    from .errors import InvalidArgumentError

    def bad(why: str) -> InvalidArgumentError:
        return InvalidArgumentError(
            f"scheduler address {address!r} is malformed: {why}; give it as {_SCHEDULER_EXAMPLE}"
        )

    if not address:
        raise bad("it is empty")
    if any(ch.isspace() for ch in address):
        raise bad("it contains white space")
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in _SCHEDULER_SCHEMES:
        raise bad(f"unknown scheme {scheme + '://'!r} (the schemes are {', '.join(_SCHEDULER_SCHEMES)})")
    if scheme == "inproc":
        if not rest:
            raise bad("no name after inproc://")
        return
    host, colon, port = rest.rpartition(":")
    if not colon:
        raise bad(f"no port after the host {rest!r}" if rest else "no host and port")
    if host.startswith("[") and host.endswith("]"):  # an IPv6 address
        ok_host = len(host) > 2 and all(ch in "0123456789abcdefABCDEF:." for ch in host[1:-1])
    else:
        ok_host = bool(host) and all(ch.isalnum() or ch in ".-_" for ch in host)
    if not ok_host:
        raise bad(f"{host!r} is not a host name or IP address" if host else "no host before the port")
    if not (port.isdigit() and 1 <= int(port) <= 65535):
        raise bad(f"the port {port!r} is not a number from 1 to 65535")


def _dask_connect_timeout(value: float | None) -> float:
    """The connect timeout in seconds: the argument, else ``$RKARM_DASK_TIMEOUT``, else the default."""
    from .errors import InvalidArgumentError

    where = "connect_timeout"
    if value is None:
        env = os.environ.get("RKARM_DASK_TIMEOUT")
        if env is None:
            return DEFAULT_CONNECT_TIMEOUT
        where = "RKARM_DASK_TIMEOUT"
        try:
            value = float(env)
        except ValueError:
            value = math.nan
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        shown = os.environ.get("RKARM_DASK_TIMEOUT") if where == "RKARM_DASK_TIMEOUT" else value
        raise InvalidArgumentError(f"{where} must be a number of seconds > 0 (e.g. 5), got {shown!r}")
    return float(value)


def _probe_scheduler(address: str, timeout: float) -> None:
    """Connect to the scheduler and complete distributed's handshake within ``timeout``, or raise SchedulerError.
    ``Client`` alone would wait forever on a port that accepts connections but never answers (its handshake read
    has no timeout), so the probe runs under its own deadline, in a thread (the caller may be inside an event
    loop, as in Jupyter)."""
    import asyncio
    import threading

    import distributed

    dd: Any = distributed  # untyped; imports distributed.comm and distributed.security

    async def probe() -> None:
        args = dd.security.Security().get_connection_args("client")
        comm = await asyncio.wait_for(dd.comm.connect(address, timeout=timeout, **args), timeout)
        await comm.close()

    failure: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(probe())
        except BaseException as exc:  # reported to the caller's thread below
            failure.append(exc)

    thread = threading.Thread(target=target, name="rkarm-probe-scheduler", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if thread.is_alive() or failure:
        why = "no answer" if thread.is_alive() else _describe(failure[0])
        raise SchedulerError(
            f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({why}). Check the address (the one "
            f"`dask scheduler` prints) and that the scheduler runs and is reachable from here; a slow network needs "
            f"a longer timeout (RKARM_DASK_TIMEOUT=30 or run_sweep(..., connect_timeout=30))"
        )


def _describe(exc: BaseException) -> str:
    if isinstance(exc, TimeoutError):
        return "timed out"
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1]}" if text else type(exc).__name__


def _connect(stack: contextlib.ExitStack, address: str, timeout: float) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, closed by ``stack``; SchedulerError if it does not
    answer within ``timeout`` or has no worker."""
    import distributed

    dd: Any = distributed
    _probe_scheduler(address, timeout)
    try:
        client = dd.Client(address, set_as_default=False, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address}: {_describe(exc)}") from None
    stack.callback(_close_client, client)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise SchedulerError(
            f"the Dask scheduler at {address} has no workers (waited {timeout:g} s): start some with "
            f"`dask worker {address}` on machines that see the out dir, then run the sweep again"
        ) from None
    return client


def _close_client(client: Any) -> None:
    """Close a client; if it lost its scheduler, without the traceback distributed logs when the close cancels the
    client's attempts to reconnect (the sweep's own error already says what happened)."""
    if client.status == "running":
        client.close()
        return
    import logging

    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        client.close()
    finally:
        log.setLevel(level)


def _run_dask(
    sweep: Sweep,
    todo: list[int],
    directory: Path,
    scheduler: str | Any | None,
    local_cluster: bool,
    workers: int | None,
    finished: Callable[[int, int], None],
    timeout: float = DEFAULT_CONNECT_TIMEOUT,
) -> None:
    """Chunks as Dask tasks: at most twice as many in flight as the cluster has threads; each task writes its
    chunk; a task whose worker dies is run again by the scheduler, one that raises is retried twice. Losing the
    scheduler stops the sweep with SchedulerError; the chunks already written stay for a resume."""
    try:
        import distributed
    except ImportError:
        raise ImportError("Dask sweeps need distributed: pip install 'rkarm[sweep]'") from None
    from concurrent.futures import CancelledError

    dd: Any = distributed  # its annotations are partial; the calls below are checked by the tests
    Client, LocalCluster, as_completed = dd.Client, dd.LocalCluster, dd.as_completed
    with contextlib.ExitStack() as stack:
        if local_cluster:
            cluster = stack.enter_context(
                LocalCluster(n_workers=workers or 2, threads_per_worker=1, processes=True, dashboard_address=None)
            )
            client = stack.enter_context(Client(cluster, set_as_default=False))
        elif isinstance(scheduler, str):
            client = _connect(stack, scheduler, timeout)
        else:
            client = scheduler
        address = str(client.scheduler.address) if client.scheduler is not None else str(scheduler)
        threads = sum(client.nthreads().values())
        window = max(4, 2 * threads)
        token = uuid.uuid4().hex[:8]
        pending: Iterator[int] = iter(todo)
        chunk_of: dict[str, int] = {}

        def submit() -> Any:
            c = next(pending, None)
            if c is None:
                return None
            job = _job(sweep, c, 1, directory)
            fut = client.submit(_run_chunk, job, key=f"rkarm-sweep-{token}-chunk-{c:05d}", pure=False, retries=2)
            chunk_of[fut.key] = c
            return fut

        queue = as_completed([f for f in (submit() for _ in range(window)) if f is not None], loop=client.loop)
        try:
            for fut in queue:
                c = chunk_of[fut.key]
                try:
                    rows = int(fut.result())
                except CancelledError as exc:
                    raise _cancelled(sweep, directory, address, c, exc) from None
                except OSError as exc:
                    # distributed's CommClosedError (an OSError): the result could not be gathered because the
                    # connection to the scheduler is gone, which (depending on timing) comes instead of the
                    # cancellation of every task
                    raise _cancelled(sweep, directory, address, c, exc, lost=True) from None
                except Exception as exc:
                    raise SweepError(
                        f"chunk {c} (runs {sweep.chunk_runs(c).start}-{sweep.chunk_runs(c).stop - 1}) failed: {exc!r}"
                    ) from exc
                fut.release()  # done: the scheduler need not keep (or recompute, if its worker dies) the count
                if not _chunk_path(directory, c).exists():
                    raise SweepError(
                        f"a worker wrote {_chunk_path(directory, c)}, but it is not visible here: the out dir must "
                        "be on a filesystem shared by every worker, at the same path"
                    )
                finished(c, rows)
                nxt = submit()
                if nxt is not None:
                    queue.add(nxt)
        except BaseException:
            if client.status == "running":  # a lost scheduler has nothing left to cancel
                with contextlib.suppress(Exception):
                    client.cancel([f for f in queue.futures if not f.done()], force=True)
            raise


def _cancelled(
    sweep: Sweep, directory: Path, address: str, chunk: int, exc: BaseException, *, lost: bool = False
) -> SchedulerError:
    """The error for a chunk whose task was cancelled or whose result could not be gathered: mostly because the
    connection to the scheduler was lost (the scheduler died or the network failed), which cancels every task
    of the sweep."""
    have = sum(_chunk_path(directory, c).exists() for c in range(sweep.n_chunks))
    out = directory.parent
    reason = getattr(exc, "reason", "")
    what = (
        f"lost the connection to the Dask scheduler at {address}"
        if lost or reason == "scheduler-connection-lost"
        else f"the task of chunk {chunk} was cancelled on the Dask scheduler at {address} ({reason or exc!r})"
    )
    return SchedulerError(
        f"sweep {sweep.name!r} stopped: {what}. {have} of {sweep.n_chunks} chunks are kept in {directory}; start "
        f"the scheduler and workers again and finish with: rkarm sweep {sweep.where} --out {out} --scheduler "
        f"{address} --resume (or leave out --scheduler to finish on the local cores)",
        SweepResult(sweep, out),
    )


# --- results ------------------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """The chunks of a sweep in ``out_dir``: the table, a summary of the best runs, heat maps.

    Attributes
    ----------
    sweep : Sweep
    out_dir : Path
    """

    sweep: Sweep
    out_dir: Path

    @property
    def chunks_dir(self) -> Path:
        return self.out_dir / "chunks"

    def missing_chunks(self) -> list[int]:
        """The chunks without a valid file."""
        return [c for c in range(self.sweep.n_chunks) if not _chunk_ok(self.sweep, self.chunks_dir, c)]

    def arrow(self) -> Any:
        """All chunks as one ``pyarrow.Table``, sorted by run (one row per run). Read once: a result is
        the snapshot of a finished sweep (resuming one returns a new result)."""
        return self._arrow

    @functools.cached_property
    def _arrow(self) -> Any:
        pa = _require_pyarrow()
        missing = self.missing_chunks()
        if missing:
            raise SweepError(
                f"{self.chunks_dir}: {len(missing)} of {self.sweep.n_chunks} chunks are missing or invalid "
                f"(first: {missing[0]}); finish the sweep with resume=True (--resume)"
            )
        tables = [pa.parquet.read_table(_chunk_path(self.chunks_dir, c)) for c in range(self.sweep.n_chunks)]
        table = pa.concat_tables(tables).sort_by("run").replace_schema_metadata(None)
        runs = table.column("run").to_numpy()
        if not np.array_equal(runs, np.arange(self.sweep.n_runs)):
            raise SweepError(f"{self.chunks_dir}: the chunks do not hold every run exactly once")
        return table

    def table(self) -> dict[str, NDArray[Any]]:
        """All chunks as a dict of numpy columns, sorted by run: ``run``, the parameters (by
        :attr:`Sweep.labels`; a list-valued parameter as ``key[i]``), the recorded metrics per joint
        (``settling_time_1`` ...), ``final_theta_i``, ``status``, ``nsteps``, ``message``."""
        return dict(self._table)

    @functools.cached_property
    def _table(self) -> dict[str, NDArray[Any]]:
        t = self.arrow()
        return {name: np.asarray(t.column(name).to_numpy(zero_copy_only=False)) for name in t.column_names}

    def trajectories(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """With ``record.t_eval``: the times ``(m,)`` and the angles ``(runs, m, n)``."""
        if self.sweep.t_eval is None:
            raise SweepError(f"{self.sweep.where}: no trajectories were recorded: add record.t_eval to the sweep file")
        pa = _require_pyarrow()
        self.arrow()  # checks that every chunk is there
        tables = [pa.parquet.read_table(_traj_path(self.chunks_dir, c)) for c in range(self.sweep.n_chunks)]
        t = pa.concat_tables(tables).sort_by([("run", "ascending"), ("t", "ascending")])
        n, m = self.sweep.n_joints, len(self.sweep.t_eval)
        theta = np.stack([t.column(f"theta_{i + 1}").to_numpy() for i in range(n)], axis=-1)
        return np.asarray(self.sweep.t_eval), theta.reshape(self.sweep.n_runs, m, n)

    def _score(self, cols: dict[str, NDArray[Any]], metric: str, joint: int | None) -> NDArray[np.float64]:
        if metric not in self.sweep.metrics:
            raise SweepError(f"metric {metric!r} is not recorded; the recorded metrics are: {list(self.sweep.metrics)}")
        n = self.sweep.n_joints
        if joint is not None:
            if not 1 <= joint <= n:
                raise SweepError(f"joint must be from 1 to {n}, got {joint}")
            return np.asarray(cols[f"{metric}_{joint}"], dtype=np.float64)
        # NaN in any joint (e.g. never settled) makes the run's score NaN: it is not ranked
        per_joint = np.stack([np.asarray(cols[f"{metric}_{i + 1}"], dtype=np.float64) for i in range(n)])
        return np.asarray(np.max(per_joint, axis=0), dtype=np.float64)

    def summary(
        self,
        metric: str | None = None,
        *,
        joint: int | None = None,
        peak_torque_below: float | None = None,
        top: int | None = None,
    ) -> str:
        """A Markdown table of the best runs: the smallest ``metric`` (max over the joints, or of one joint),
        among finished runs with a finite value whose peak torque (max over joints) stays below the limit.

        Parameters default to the sweep file's ``[summary]`` (metric ``settling_time``, top 10).
        """
        opts = self.sweep.summary
        metric = metric or opts.get("metric", "settling_time")
        joint = joint if joint is not None else opts.get("joint")
        limit = peak_torque_below if peak_torque_below is not None else opts.get("peak_torque_below")
        top = top or opts.get("top", 10)
        assert metric is not None and top is not None
        cols = self.table()
        score = self._score(cols, metric, joint)
        ok = (cols["status"] == 0) & np.isfinite(score)
        if limit is not None:
            ok &= self._score(cols, "peak_torque", None) < limit
        order = np.flatnonzero(ok)[np.argsort(score[ok], kind="stable")][:top]
        which = f"joint {joint}" if joint is not None else "max over joints"
        lines = [f"# {self.sweep.name}: best runs by {metric} ({which})", ""]
        cond = f", peak torque < {limit:g}" if limit is not None else ""
        lines.append(f"{int(ok.sum())} of {self.sweep.n_runs} runs finished with a finite {metric}{cond}.")
        lines.append("")
        if order.size == 0:
            lines.append("No run qualifies.")
            return "\n".join(lines) + "\n"
        params = [c for c in cols if c == "run" or any(c == lb or c.startswith(lb + "[") for lb in self.sweep.labels)]
        params.remove("run")
        shown = [metric] + [m for m in self.sweep.metrics if m != metric]
        head = ["rank", "run", *params, *(f"{m}" for m in shown)]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join(" ---: " for _ in head) + "|")
        agg = {m: self._score(cols, m, joint) for m in shown}
        for rank, i in enumerate(order, 1):
            cells = [str(rank), str(int(cols["run"][i]))]
            cells += [_fmt(cols[p][i]) for p in params]
            cells += [_fmt(agg[m][i]) for m in shown]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def heatmap(
        self,
        metric: str | None = None,
        x_key: str | None = None,
        y_key: str | None = None,
        *,
        joint: int | None = None,
        path: str | Path | None = None,
    ) -> Figure:
        """A metric over two swept parameters as a heat map (max over the joints unless ``joint`` is given).

        Parameters
        ----------
        metric : str, optional
            Default the ``[summary]`` metric.
        x_key, y_key : str, optional
            Parameter labels (:attr:`Sweep.labels`); default ``[summary].heatmap`` or the first two parameters.
        joint : int, optional
            One joint (1-based) instead of the max over the joints.
        path : path, optional
            Also save the figure there (PNG, PDF, SVG by the suffix).

        Returns
        -------
        matplotlib.figure.Figure
            Drawn without pyplot (an Agg canvas). Cells of runs that did not finish, or whose metric is NaN
            (never settled, say), are grey. With more than two parameters each cell shows the smallest value
            over the others.
        """
        from .plots import _figure

        labels = self.sweep.labels
        default = self.sweep.summary.get("heatmap", labels[:2])
        metric = metric or self.sweep.summary.get("metric", "settling_time")
        assert metric is not None
        x_key = x_key or (default[0] if len(default) > 0 else None)
        y_key = y_key or (default[1] if len(default) > 1 else None)
        if x_key is None or y_key is None or x_key == y_key:
            raise SweepError(f"a heat map needs two different swept parameters; this sweep has {labels}")
        cols = self.table()
        for k in (x_key, y_key):
            if k not in cols or k not in labels:
                raise SweepError(f"{k!r} is not a swept parameter with one number per run; the parameters are {labels}")
            if not np.issubdtype(cols[k].dtype, np.number):
                raise SweepError(f"parameter {k!r} is not numeric, so it cannot be an axis of a heat map")
        score = self._score(cols, metric, joint)
        score = np.where(cols["status"] == 0, score, np.nan)
        xs, xi = np.unique(cols[x_key], return_inverse=True)
        ys, yi = np.unique(cols[y_key], return_inverse=True)
        grid = np.full((ys.size, xs.size), np.nan)
        for x, y, s in zip(xi, yi, score, strict=True):
            if np.isfinite(s) and not s >= grid[y, x]:  # NaN cell or a smaller value
                grid[y, x] = s
        fig = _figure(width=6.4, height=5.0, dpi=110)
        ax = fig.subplots()
        import matplotlib

        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
        im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap)
        ax.set_xticks(range(xs.size), [f"{v:.4g}" for v in xs], rotation=45 if xs.size > 8 else 0)
        ax.set_yticks(range(ys.size), [f"{v:.4g}" for v in ys])
        ax.set_xlabel(x_key)
        ax.set_ylabel(y_key)
        which = f"joint {joint}" if joint is not None else "max over joints"
        ax.set_title(f"{self.sweep.name}: {metric} ({which})")
        fig.colorbar(im, ax=ax, label=metric)
        if xs.size * ys.size <= 144:
            finite = grid[np.isfinite(grid)]
            mid = float(np.mean([finite.min(), finite.max()])) if finite.size else 0.0
            for (y, x), v in np.ndenumerate(grid):
                text = "–" if not np.isfinite(v) else f"{v:.3g}"
                ax.text(x, y, text, ha="center", va="center", fontsize=7, color="black" if v > mid else "white")
        if path is not None:
            fig.savefig(Path(path))
        return fig

    def write_outputs(self, out_dir: str | Path | None = None) -> list[Path]:
        """Write ``results.parquet`` (the whole table), ``summary.md`` and, with two or more numeric parameters
        with one number per run, ``heatmap.png``.

        Parameters
        ----------
        out_dir : path, optional
            Default the sweep's out dir.

        Returns
        -------
        list of Path
            The files written.
        """
        pq = _require_pyarrow().parquet
        out = Path(out_dir) if out_dir is not None else self.out_dir
        out.mkdir(parents=True, exist_ok=True)
        results = out / "results.parquet"
        pq.write_table(self.arrow(), results)
        summary = out / "summary.md"
        summary.write_text(self.summary())
        files = [results, summary]
        cols = self.table()
        numeric = [lb for lb in self.sweep.labels if lb in cols and np.issubdtype(cols[lb].dtype, np.number)]
        if len(numeric) >= 2 or "heatmap" in self.sweep.summary:
            keys = self.sweep.summary.get("heatmap", numeric[:2])
            png = out / "heatmap.png"
            self.heatmap(x_key=keys[0], y_key=keys[1], path=png)
            files.append(png)
        if self.sweep.t_eval is not None:
            files.append(self.chunks_dir)
        return files


def _fmt(v: Any) -> str:
    if isinstance(v, float | np.floating):
        return f"{float(v):.4g}"
    return str(v)


def open_sweep(out_dir: str | Path, sweep: str | Path | Sweep | None = None) -> SweepResult:
    """The results of a sweep already run into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        A directory written by :func:`run_sweep`.
    sweep : path or Sweep, optional
        The sweep file; by default the spec recorded in ``out_dir/sweep.json`` is used.
    """
    out = Path(out_dir)
    info_path = out / "sweep.json"
    try:
        info = json.loads(info_path.read_text())
    except (OSError, ValueError) as exc:
        raise SweepError(f"{info_path}: cannot read the sweep record: {exc}") from None
    if sweep is not None:
        sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
        if sw.digest != info.get("digest"):
            raise SweepError(f"{out} holds a different sweep than {sw.where} (hash {str(info.get('digest'))[:12]})")
        return SweepResult(sw, out)
    spec = info["spec"]
    base = Scenario({"name": info["name"], **spec["base"]}, None)
    params = [Parameter(p["key"], p["values"], p["broadcast"], p["joint"]) for p in spec["parameters"]]
    sw = Sweep(
        info["name"], str(info.get("source", info_path)), base, params, spec["combine"], spec["chunk_size"],
        tuple(spec["metrics"]), spec["t_eval"], dict(info.get("summary", {})), str(info.get("title", "")),
    )  # fmt: skip
    if sw.digest != info["digest"]:
        raise SweepError(f"{info_path}: the recorded spec does not match its hash; the file was edited")
    return SweepResult(sw, out)
