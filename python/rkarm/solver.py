"""Adaptive integration one step at a time, like SciPy's ``OdeSolver``.

:class:`Solver` is the loop :func:`rkarm.solve_ivp` runs (the core's adaptive run, in Rust), advanced by
Python one accepted step per :meth:`Solver.step` call: the same steps, the same states, the same counts.
Use it to watch a run, to stop it on a condition of your own, or to act between steps.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _checks as checks
from . import _core
from .ivp import _as_state, _controller, _resolve_method, _target, _tolerances
from .methods import Method
from .systems import BuiltinSystem


class Solver:
    """An adaptive run from ``(t0, y0)`` towards ``t_bound``, advanced by :meth:`step`.

    The attributes follow ``scipy.integrate.OdeSolver``: ``t``, ``y`` (shape (n,)), ``t_old``,
    ``step_size`` (``None`` before the first step), ``t_bound``, ``direction``, ``n``, ``status``
    (``"running"``, ``"finished"``, ``"failed"``), ``nfev``; and ``message``, ``nsteps``, ``naccept``,
    ``nreject``.

    Parameters
    ----------
    fun : callable ``fun(t, y, *args) -> array (n,)``, or a built-in system (``rkarm.systems``)
    t0 : float
    y0 : array_like, shape (n,)
    t_bound : float
        The end of the run (before ``t0`` integrates backwards).
    method : str or Method, default "RK45"
        As in :func:`rkarm.solve_ivp`; a method without an embedded pair is controlled by step doubling.
    rtol, atol, first_step, max_step, min_step, max_steps, controller, error_estimate, args, vectorized,
    second_derivative, jac, jvp, dfdt
        As in :func:`rkarm.solve_ivp`.

    Raises
    ------
    rkarm.errors.InvalidArgumentError, rkarm.errors.ShapeError
        An argument, or ``fun(t0, y0)``, rkarm cannot use; the message names it.

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> s = rkarm.Solver(lambda t, y: -y, 0.0, [1.0], 1.0, method="DOP853", rtol=1e-10, atol=1e-12)
    >>> while s.status == "running":
    ...     s.step()
    >>> s.status, bool(abs(s.y[0] - np.exp(-1.0)) < 1e-10)
    ('finished', True)
    >>> mid = s.t_old + 0.5 * s.step_size
    >>> bool(abs(s.dense_output()(mid)[0] - np.exp(-mid)) < 1e-10)
    True
    """

    def __init__(
        self,
        fun: Callable[..., ArrayLike] | BuiltinSystem,
        t0: float,
        y0: ArrayLike,
        t_bound: float,
        method: str | Method = "RK45",
        *,
        rtol: float = 1e-3,
        atol: float | ArrayLike = 1e-6,
        first_step: float | None = None,
        max_step: float = np.inf,
        min_step: float = 0.0,
        max_steps: int = 1_000_000,
        controller: str | dict[str, float] | tuple[float, ...] = "hairer",
        error_estimate: str = "auto",
        args: tuple[Any, ...] | None = None,
        vectorized: bool = False,
        second_derivative: str = "exact",
        jac: Callable[..., ArrayLike] | None = None,
        jvp: Callable[..., ArrayLike] | None = None,
        dfdt: Callable[..., ArrayLike] | None = None,
    ) -> None:
        self.method = _resolve_method(method)
        y = np.array(_as_state(y0), dtype=float)
        t0 = checks.real("t0", t0, "0.0")
        t_bound = checks.real("t_bound", t_bound, "10.0")
        if args is not None and not isinstance(args, tuple):
            args = tuple(args) if isinstance(args, list) else (args,)
        target = _target(fun, checks.flag("vectorized", vectorized))
        rr, aa = _tolerances(rtol, atol, y.size)
        self._core = _core.CoreSolver(
            self.method._core,
            target,
            t0,
            t_bound,
            y,
            rr,
            aa,
            _controller(controller, self.method),
            error_estimate,
            None if first_step is None else checks.positive("first_step", first_step, "1e-3"),
            checks.positive("max_step", max_step, "0.1 (or inf, the default)", allow_inf=True),
            checks.real("min_step", min_step, "0.0"),
            checks.count("max_steps", max_steps, "1_000_000"),
            args,
            second_derivative,
            jac,
            jvp,
            dfdt,
        )
        self.direction = float(np.sign(t_bound - t0)) if t_bound != t0 else 1.0

    def step(self) -> str | None:
        """Take one accepted step (rejected trials are retried inside).

        Returns ``None``, or the message of a run that failed in this step (as SciPy's
        ``OdeSolver.step``). An exception raised by ``fun`` propagates; the solver is then failed.

        Raises
        ------
        RuntimeError
            When the solver is no longer running (finished or failed).
        """
        if self.status != "running":
            raise RuntimeError(f"the solver is {self.status} ({self.message}); start a new Solver to go on")
        self._core.step()
        return self.message if self.status == "failed" else None

    def dense_output(self) -> Any:
        """The last step's polynomial, callable as ``sol(t)`` over ``[t_old, t]``: shape (n,) for a
        scalar ``t``, (n, k) for k times. The method's own continuous extension where it has one (its
        extra stages are evaluated on this call, counted in ``nfev``), cubic Hermite otherwise."""
        return self._core.dense_output()

    @property
    def t(self) -> float:
        return self._core.t

    @property
    def y(self) -> NDArray[np.float64]:
        return self._core.y

    @property
    def t_bound(self) -> float:
        return self._core.t_bound

    @property
    def t_old(self) -> float | None:
        return self._core.t_old

    @property
    def step_size(self) -> float | None:
        return self._core.step_size

    @property
    def n(self) -> int:
        return self._core.n

    @property
    def status(self) -> str:
        return self._core.status

    @property
    def message(self) -> str:
        return self._core.message

    @property
    def nfev(self) -> int:
        return self._core.nfev

    @property
    def nsteps(self) -> int:
        return self._core.counts[0]

    @property
    def naccept(self) -> int:
        return self._core.counts[1]

    @property
    def nreject(self) -> int:
        return self._core.counts[2]

    def __repr__(self) -> str:
        where = f"t={self.t:g}, t_bound={self.t_bound:g}"
        return f"Solver({self.method.name}, {where}, {self.status}, {self.naccept} steps)"
