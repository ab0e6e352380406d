"""Ensembles: :func:`solve_ivp_batch` runs one method over N initial states
and/or N parameter sets of a built-in or compiled system, in parallel on all
cores in the Rust core (rayon, the GIL released), with per-run statuses.

>>> import numpy as np, rkarm
>>> sys = rkarm.systems.Kepler()
>>> y0 = np.array([sys.initial_state(e) for e in (0.0, 0.3, 0.6)])
>>> res = rkarm.solve_ivp_batch(sys, (0.0, 2 * np.pi), y0, method="DOP853", rtol=1e-10, atol=1e-10)
>>> bool(np.abs(res.y_end - y0).max() < 1e-7), res.status.tolist()
(True, [0, 0, 0])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _checks as checks
from . import _core
from .batch import _check_threads, run_with_progress
from .compiled import CompiledSystem, is_compiled_function
from .errors import Interrupted, InvalidArgumentError, ShapeError
from .ivp import OdeResult, _as_span, _as_times, _controller, _resolve_method, _tolerances
from .methods import Method
from .systems import BuiltinSystem

__all__ = ["EnsembleResult", "solve_ivp_batch"]


@dataclass
class EnsembleResult:
    """The results of N runs of an n-dimensional system, one row per run.

    Attributes
    ----------
    y_end : (N, n)
        The state where each run ended: at t1, or for a run that stopped the last state it recorded
        (with ``t_eval``, at the last requested time it reached); ``t_end`` (N,) says when.
    status : (N,) int
        0 finished, -1 failed (``message`` says why), -2 interrupted or not started.
    message : list of str
    nfev, nsteps, naccept, nreject : (N,) int
    t : (m,) or None
        ``t_eval``, when given.
    y : (N, n, m) or None
        ``y[k]`` is run k's states at ``t``, laid out as SciPy's ``res.y`` (NaN where a run did not reach
        a time).
    method : str
    """

    y_end: NDArray[np.float64]
    t_end: NDArray[np.float64]
    status: NDArray[np.int32]
    message: list[str]
    nfev: NDArray[np.uint64]
    nsteps: NDArray[np.uint64]
    naccept: NDArray[np.uint64]
    nreject: NDArray[np.uint64]
    method: str
    t: NDArray[np.float64] | None = None
    y: NDArray[np.float64] | None = None

    @property
    def success(self) -> NDArray[np.bool_]:
        """(N,) bool: which runs reached the end of the span."""
        return np.asarray(self.status >= 0)

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, k: int) -> OdeResult:
        """Run k as the :class:`~rkarm.OdeResult` ``rkarm.solve_ivp`` gives: its ``t_eval`` records, or
        without ``t_eval`` only its end state."""
        if not -len(self) <= k < len(self):
            raise IndexError(f"run {k} of an ensemble of {len(self)}")
        t, y = (
            (self.t, self.y[k])
            if self.t is not None and self.y is not None
            else (
                np.array([self.t_end[k]]),
                self.y_end[k][:, None],
            )
        )
        return OdeResult(
            t=np.asarray(t),
            y=np.asarray(y),
            nfev=int(self.nfev[k]),
            nsteps=int(self.nsteps[k]),
            status=int(self.status[k]),
            message=self.message[k],
            method=self.method,
            naccept=int(self.naccept[k]),
            nreject=int(self.nreject[k]),
        )


def _result(raw: dict[str, Any], method: str) -> EnsembleResult:
    return EnsembleResult(method=method, **raw)


def _rows(name: str, value: ArrayLike, width: int | None) -> NDArray[np.float64]:
    """``value`` as a finite (k, width) float array: one row for all runs, or one per run."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InvalidArgumentError(f"{name}: must be an array of numbers ({e})") from None
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] == 0 or (width is not None and a.shape[1] != width):
        want = f"(n,) or (N, n) with n = {width}" if width is not None else "(n,) or (N, n)"
        raise ShapeError(f"{name}: must have shape {want}, got {np.shape(value)}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        run, i = bad[0]
        raise InvalidArgumentError(f"{name}: run {run}, component {i} is {a[run, i]}; every value must be finite")
    return np.ascontiguousarray(a)


def _systems(fun: Any, n: int, params: ArrayLike | None) -> list[_core.CoreSystem]:
    """The core systems of the runs: one for all, or one per run (a sequence, or params rows)."""
    if isinstance(fun, Sequence) and not isinstance(fun, str | bytes):
        if params is not None:
            raise InvalidArgumentError("params: give either a list of systems or params, not both")
        if not fun:
            raise InvalidArgumentError("fun: an empty list of systems")
        return [s for f in fun for s in _systems(f, n, None)]
    if is_compiled_function(fun):
        fun = CompiledSystem(fun, n)
    if not isinstance(fun, BuiltinSystem):
        what = "a Python function" if callable(fun) else type(fun).__name__
        raise InvalidArgumentError(
            f"fun: solve_ivp_batch runs built-in and compiled systems in parallel, but got {what}, which would "
            "hold Python's lock at every evaluation; compile it with rkarm.compile_rhs(fun, n, params), or loop "
            "over rkarm.solve_ivp"
        )
    if params is None:
        return [fun._core]
    if not isinstance(fun, CompiledSystem):
        raise InvalidArgumentError(
            f"params: only a compiled system takes parameters; for {type(fun).__name__}, pass a list of systems "
            "(one per run) as fun"
        )
    return [fun.with_params(p)._core for p in _rows("params", params, fun.n_params)]


def _check_calls(fun: Any, t0: float, y0: NDArray[np.float64]) -> None:
    """Each distinct system compiled from Python called once at (t0, y0) from Python first
    (:meth:`CompiledSystem.check_call`), as :func:`rkarm.solve_ivp` does: a wrong output length is a
    ShapeError here, not memory the compiled code reads or writes out of bounds in every run."""
    seen: set[tuple[int, int]] = set()
    for f in fun if isinstance(fun, Sequence) and not isinstance(fun, str | bytes) else [fun]:
        if isinstance(f, CompiledSystem) and (key := (id(f.python_function), f.params.size)) not in seen:
            seen.add(key)
            f.check_call(t0, y0)


def solve_ivp_batch(
    fun: Any,
    t_span: Sequence[float],
    y0: ArrayLike,
    *,
    params: ArrayLike | None = None,
    method: str | Method = "RK45",
    t_eval: ArrayLike | None = None,
    h: float | None = None,
    rtol: float = 1e-3,
    atol: float | ArrayLike = 1e-6,
    first_step: float | None = None,
    max_step: float = np.inf,
    max_steps: int = 1_000_000,
    controller: str | dict[str, float] | tuple[float, ...] = "hairer",
    second_derivative: str = "exact",
    threads: int | None = None,
    progress: bool = False,
) -> EnsembleResult:
    """Solve y' = fun(t, y) from N initial states and/or N parameter sets, in parallel.

    Parameters
    ----------
    fun : built-in system, CompiledSystem, compiled function, or a list of N systems
        What :func:`rkarm.solve_ivp` runs without Python per step (``rkarm.systems``,
        :func:`rkarm.compile_rhs`, a bare numba ``@cfunc``...). A Python function is refused: compile it.
    t_span : (t0, t1)
    y0 : array_like, shape (n,) or (N, n)
        One start for every run, or one per run.
    params : array_like, shape (m,) or (N, m), optional
        For a compiled system: its parameters p per run (one compiled function serves them all).
    method, t_eval, h, rtol, atol, first_step, max_step, max_steps, controller, second_derivative
        As in :func:`rkarm.solve_ivp` (``h`` for fixed steps), the same for every run. Without ``t_eval``
        only the end states are kept (memory N x n).
    threads : int, optional
        Worker threads (default None: all cores).
    progress : bool
        A progress bar with runs/s and the time left.

    Returns
    -------
    EnsembleResult
        Per-run arrays (``y_end`` (N, n), ``status``, ``message``, the counts), ``y`` (N, n, m) with
        ``t_eval``; ``res[k]`` is run k as an :class:`~rkarm.OdeResult`. A run that fails (diverges, its
        step size underflows, its compiled f writes NaN) has status -1 and its message; the others go on.

    Raises
    ------
    rkarm.errors.Interrupted
        On Ctrl-C; ``.partial`` is the :class:`EnsembleResult` with the finished runs (status -2 for the
        others).
    """
    m = _resolve_method(method)
    t0, t1 = _as_span(t_span)
    starts = _rows("y0", y0, None)
    n = starts.shape[1]
    systems = _systems(fun, n, params)
    _check_calls(fun, t0, starts[0])
    counts = {len(systems), starts.shape[0]} - {1}
    if len(counts) > 1:
        raise ShapeError(
            f"{len(systems)} systems (or parameter sets) for {starts.shape[0]} initial states; give one of "
            "each per run, or one for all"
        )
    total = max(len(systems), starts.shape[0])
    te = None if t_eval is None else _as_times(t_eval)
    n_threads = _check_threads(threads)
    step, adaptive = None, None
    if h is not None:
        step = checks.positive("h", h, "0.01", noun="step")
    else:
        rr, aa = _tolerances(rtol, atol, n)
        first = None if first_step is None else checks.positive("first_step", first_step, "1e-3")
        top = checks.positive("max_step", max_step, "0.1 (or inf, the default)", allow_inf=True)
        atol_list = np.broadcast_to(np.asarray(aa, dtype=np.float64), (n,)).tolist()
        adaptive = (rr, atol_list, _controller(controller, m), first, top, checks.count("max_steps", max_steps, "1e6"))
    try:
        raw = run_with_progress(
            total,
            lambda cb: _core.solve_ivp_batch(
                m._core, systems, t0, t1, starts, step, adaptive, te, n_threads, cb, second_derivative
            ),
            checks.flag("progress", progress),
        )
    except Interrupted as exc:
        partial = _result(exc.partial, m.name) if isinstance(exc.partial, dict) else None
        raise Interrupted(str(exc), partial) from None
    return _result(raw, m.name)
