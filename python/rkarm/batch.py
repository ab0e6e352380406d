"""Many simulations at once: :func:`simulate_batch` runs N variations of a
scenario in the Rust core on all cores (rayon, the GIL released) and returns
per-run metrics and final states, and trajectories only when asked for.

Runs that differ only in numbers (gains, limits, targets, initial states) and
step at a fixed h with a tableau method are stepped together, 24 per pack on
a processor with AVX-512 (12 with AVX2), one run per SIMD lane. Each lane
computes exactly what the run computes alone, so the results equal
``rkarm.simulate`` run by run, bit for bit. Other runs, and packs with a run
that diverges, go one by one. See ``docs/architecture.md``.

>>> import numpy as np, rkarm
>>> base = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
>>> res = rkarm.simulate_batch(base, {"controller.kp": [[k] * 3 for k in (20.0, 30.0, 40.0)]})
>>> res.metrics["overshoot_percent"].shape  # (runs, joints)
(3, 3)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._checks import shown
from ._schema import fits
from .control import LAW_SPECS
from .errors import Interrupted, InvalidArgumentError
from .methods import Method
from .methods import method as find_method
from .scenarios import Scenario, ScenarioError
from .simulation import METRIC_NAMES, adaptive_spec, scenario_stepping

__all__ = ["BatchResult", "simulate_batch"]

Array = NDArray[np.float64]


@dataclass
class BatchResult:
    """The results of N runs of n joints.

    Attributes
    ----------
    overrides : list of dict
        What each run changed in the base scenario.
    metrics : dict of name -> (N, n)
        :data:`rkarm.simulation.METRIC_NAMES`, from the records of every step.
    final_integral, final_theta, final_dtheta : (N, n)
        The state where each run ended (t1, or where it stopped).
    status : (N,) int
        0 finished, -1 stopped (diverged, non-finite), -2 not run (interrupted).
    message : list of str
    t, theta, dtheta, integral, tau : only with ``t_eval``: (m,) and (N, m, n) (NaN after a run stopped).
    """

    n: int
    overrides: list[dict[str, Any]]
    metrics: dict[str, Array]
    final_state: Array
    status: NDArray[np.int32]
    message: list[str]
    t_stop: Array
    nsteps: NDArray[np.uint64]
    t: Array | None = None
    states: Array | None = None
    tau: Array | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_runs(self) -> int:
        return len(self.overrides)

    @property
    def final_integral(self) -> Array:
        return self.final_state[:, : self.n]

    @property
    def final_theta(self) -> Array:
        return self.final_state[:, self.n : 2 * self.n]

    @property
    def final_dtheta(self) -> Array:
        return self.final_state[:, 2 * self.n :]

    def _series(self, k: int) -> Array | None:
        return None if self.states is None else self.states[:, :, k * self.n : (k + 1) * self.n]

    @property
    def integral(self) -> Array | None:
        return self._series(0)

    @property
    def theta(self) -> Array | None:
        return self._series(1)

    @property
    def dtheta(self) -> Array | None:
        return self._series(2)

    def table(self) -> dict[str, NDArray[Any]]:
        """Columns, one row per run: the overridden values (lists flattened as ``key[i]``), every metric
        per joint (``settling_time_1`` ...), the final angles, status and steps."""
        cols: dict[str, NDArray[Any]] = {"run": np.arange(self.n_runs)}
        keys = list(dict.fromkeys(k for o in self.overrides for k in o))
        for key in keys:
            vals = [o.get(key) for o in self.overrides]
            width = max((len(v) for v in vals if isinstance(v, list | tuple)), default=0)
            if width:
                # a run that does not override this key keeps the base value: NaN in the table
                rows = [v if isinstance(v, list | tuple) else [math.nan] * width for v in vals]
                arr = np.asarray(rows, dtype=np.float64)
                for i in range(width):
                    cols[f"{key}[{i}]"] = arr[:, i]
            else:
                cols[key] = np.asarray([math.nan if v is None else v for v in vals])
        for name in METRIC_NAMES:
            for i in range(self.n):
                cols[f"{name}_{i + 1}"] = self.metrics[name][:, i]
        for i in range(self.n):
            cols[f"final_theta_{i + 1}"] = self.final_theta[:, i]
        cols["status"] = self.status
        cols["nsteps"] = self.nsteps.astype(np.int64)
        return cols

    def to_dataframe(self) -> Any:
        """:meth:`table` as a pandas DataFrame (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from None
        return pd.DataFrame(self.table())

    def best(
        self, metric: str = "settling_time", joint: int | None = None, *, peak_torque_below: float | None = None
    ) -> int:
        """The index of the run with the smallest ``metric`` (the largest over the joints, or of one joint,
        1-based), among finished runs whose peak torque stays below ``peak_torque_below`` if given."""
        if metric not in self.metrics:
            raise InvalidArgumentError(f"metric: expected one of {sorted(self.metrics)}, got {metric!r}")
        values = self.metrics[metric]
        score = values[:, joint - 1] if joint is not None else np.max(values, axis=1)
        ok = (self.status == 0) & np.isfinite(score)
        if peak_torque_below is not None:
            ok &= np.max(self.metrics["peak_torque"], axis=1) < peak_torque_below
        if not np.any(ok):
            raise InvalidArgumentError(f"no finished run has a finite {metric} under the given limits")
        return int(np.flatnonzero(ok)[np.argmin(score[ok])])


_OVERRIDES_FORM = '{"controller.kp": [v1, v2, ...]} (N values per key) or a list of N dicts'


def _runs(overrides: Any) -> list[dict[str, Any]]:
    """Per-run override dicts from {key: [N values]} or from a list of N dicts."""
    if isinstance(overrides, Mapping):
        for k, v in overrides.items():
            _check_key(k)
            if isinstance(v, str | bytes | Mapping) or not isinstance(v, Sequence | np.ndarray):
                raise InvalidArgumentError(
                    f"overrides[{k!r}]: expected a list of values, one per run, got {type(v).__name__}; "
                    f"give {_OVERRIDES_FORM}"
                )
        lengths = {k: len(v) for k, v in overrides.items()}
        if len(set(lengths.values())) > 1:
            raise InvalidArgumentError(f"overrides: every key needs the same number of values, got {lengths}")
        count = next(iter(lengths.values()), 0)
        return [{k: _plain(v[i]) for k, v in overrides.items()} for i in range(count)]
    if isinstance(overrides, str | bytes) or not isinstance(overrides, Sequence):
        raise InvalidArgumentError(f"overrides: expected {_OVERRIDES_FORM}, got {type(overrides).__name__}")
    for i, o in enumerate(overrides):
        if not isinstance(o, Mapping):
            raise InvalidArgumentError(f"overrides[{i}]: expected a dict of dotted keys, got {type(o).__name__}")
        for k in o:
            _check_key(k)
    return [{k: _plain(v) for k, v in o.items()} for o in overrides]


def _check_key(key: Any) -> None:
    if not isinstance(key, str) or not all(key.split(".")):
        raise InvalidArgumentError(f"overrides: {key!r} is not a dotted scenario key such as 'controller.kp'")


def _check_threads(threads: Any) -> int:
    """The core's thread count: None (all cores) as 0, else an integer >= 1."""
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise InvalidArgumentError(f"threads: expected an integer >= 1, or None for all cores; got {threads!r}")
    return int(threads)


def _plain(v: Any) -> Any:
    """numpy values as the plain Python values a scenario file holds."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def simulate_batch(
    base: Scenario,
    overrides: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
    *,
    method: str | Method | None = None,
    h: float | None = None,
    rtol: float | None = None,
    atol: float | ArrayLike | None = None,
    t_eval: ArrayLike | None = None,
    threads: int | None = None,
    progress: bool = False,
) -> BatchResult:
    """Run ``base`` once per set of overrides, in parallel in the core.

    Parameters
    ----------
    base : Scenario
    overrides : {dotted key: N values} or N dicts
        Keys as in :meth:`Scenario.with_overrides` (``"controller.kp"``, ``"initial.theta"``,
        ``"arm.masses"``, ...). Every run must keep the number of links and the time span.
        A gain study (``{key: N values}`` with only the law's gains as keys, e.g. ``"controller.kp"``
        and ``"controller.kd"``) skips the scenario per run: the base's core loop is copied in the core
        with each run's gains: the same runs, without building a scenario for each.
    method, h, rtol, atol
        Override the scenario's method and step for every run.
    t_eval : array_like, optional
        Keep each run's states and torques at these times (memory N x m x 3n); by default only
        metrics and final states are kept.
    threads : int, optional
        Worker threads, an integer >= 1 (default None: all cores).
    progress : bool
        A progress bar with runs/s and the time left.

    Raises
    ------
    rkarm.errors.Interrupted
        On Ctrl-C; ``.partial`` is the :class:`BatchResult` with the finished runs (status -2 for the others).
    """
    if not isinstance(base, Scenario):
        raise InvalidArgumentError(f"base: expected a Scenario (rkarm.load_scenario(...)), got {type(base).__name__}")
    n_threads = _check_threads(threads)
    runs = _runs(overrides)
    if not runs:
        raise InvalidArgumentError("overrides: give at least one run")
    first, loops, u0 = _gain_runs(base, overrides, runs) or _scenario_runs(base, runs)
    n = first.n
    m = find_method(method or first.method)
    step, rtol, atol = scenario_stepping(first, h, rtol, atol)
    adaptive = None if step is not None else adaptive_spec(rtol, atol, 3 * n)
    te = None if t_eval is None else np.ascontiguousarray(t_eval, dtype=np.float64)
    t0, t1 = first.t_span
    try:
        raw = run_with_progress(
            len(runs),
            lambda cb: _core.simulate_batch(m._core, loops, t0, t1, u0, step, adaptive, te, n_threads, cb),
            progress,
        )
    except Interrupted as exc:
        partial = _result(exc.partial, n, runs) if isinstance(exc.partial, _core.CoreBatch) else None
        raise Interrupted(str(exc), partial) from None
    return _result(raw, n, runs)


_Runs = tuple[Scenario, list[_core.CoreClosedLoop], NDArray[np.float64]]


def _scenario_runs(base: Scenario, runs: list[dict[str, Any]]) -> _Runs:
    """A scenario per run (any overrides, checked as a file is), its core loop and initial state."""
    scenarios = [_run_scenario(base, i, o) for i, o in enumerate(runs)]
    first = scenarios[0]
    if any(sc.n != first.n or sc.t_span != first.t_span for sc in scenarios):
        raise InvalidArgumentError("overrides: every run of a batch needs the same number of links and time span")
    loops = [sc.core_loop() for sc in scenarios]
    return first, loops, np.array([sc.initial_state for sc in scenarios])


def _run_scenario(base: Scenario, i: int, overrides: dict[str, Any]) -> Scenario:
    try:
        return base.with_overrides(overrides)
    except ScenarioError as exc:
        raise ScenarioError(f"overrides of run {i} ({shown(overrides)}): {exc}", exc.key) from None


def _gain_runs(base: Scenario, overrides: Any, runs: list[dict[str, Any]]) -> _Runs | None:
    """The runs of a gain study without a scenario per run: when every override is a gain of the base's
    law with a finite number or vector per run, the base's core loop is copied in the core with each
    run's gains (1000 runs: about 2 ms instead of 45). None otherwise: the general path then builds,
    checks and reports errors as for any override."""
    if not isinstance(overrides, Mapping):
        return None
    spec = LAW_SPECS.get(base.data["controller"]["law"])
    if spec is None:  # a compiled law: its parameters vary through the general path
        return None
    names = spec.gain_names
    gains: dict[str, NDArray[np.float64]] = {}
    for key in overrides:
        table, _, name = key.partition(".")
        a = _gain_table([r[key] for r in runs], base.n) if table == "controller" and name in names else None
        if a is None:
            return None
        gains[name] = a
    loops = base.core_loop().with_gains(gains)
    return base, loops, np.tile(base.initial_state, (len(runs), 1))


def _gain_table(values: list[Any], n: int) -> NDArray[np.float64] | None:
    """Per-run gains, each a number or n numbers (as a scenario file gives them), as a finite (runs, n)
    array; None if any run's value is not of that form."""
    if not all(fits("gains", v) and (not isinstance(v, list) or len(v) == n) for v in values):
        return None
    a = np.array([v if isinstance(v, list) else [v] * n for v in values], dtype=np.float64)
    return a if np.isfinite(a).all() else None


_R = TypeVar("_R")


def run_with_progress(total: int, run: Callable[[Callable[[int], object] | None], _R], progress: bool) -> _R:
    """``run(callback)``: with ``progress``, a rich progress bar of ``total`` runs that the core's batch
    updates through ``callback(done)``; without, ``run(None)``. Shared by every batch of the core."""
    if not progress:
        return run(None)
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    rate = TextColumn("{task.fields[rate]}")
    columns = (TextColumn("runs"), BarColumn(), MofNCompleteColumn(), rate, TimeRemainingColumn())
    start = time.perf_counter()

    def update(done: int) -> None:
        rate = done / max(time.perf_counter() - start, 1e-9)
        bar.update(task, completed=done, rate=f"{rate:.0f} runs/s")

    with Progress(*columns) as bar:
        task = bar.add_task("batch", total=total, rate="")
        out = run(update)
        update(total)
    return out


def _result(raw: _core.CoreBatch, n: int, runs: list[dict[str, Any]]) -> BatchResult:
    res = BatchResult(
        n=n,
        overrides=runs,
        metrics=dict(raw.metrics),
        final_state=raw.u_end,
        status=raw.status,
        message=list(raw.message),
        t_stop=raw.t_stop,
        nsteps=raw.nsteps,
    )
    if raw.t is not None:
        res.t, res.states, res.tau = raw.t, raw.u, raw.tau
    return res
