"""The one result of the Rust core that crosses into Python as a dict: ``_core.solve_fixed`` and
``_core.solve_adaptive``'s, typed here (the stub ``_core.pyi`` returns these).

It stays a dict, with exactly the fields of :class:`rkarm.OdeResult` but ``method`` and ``h``,
already of their types, because :func:`rkarm.solve_ivp` adopts it as the result's ``__dict__``:
a short built-in run costs a few microseconds, and building a typed object field by field would
cost as much again (``crates/rkarm-py/src/solve.rs``, ``result_dict``). Every other result of the
core is a ``#[pyclass]`` (``CoreTrajectory``, ``CoreBatch``, ``DenseSolution``). The tests hold
the dicts to these declarations, key by key and type by type.
"""

from __future__ import annotations

from typing import TypedDict

import numpy as np
from numpy.typing import NDArray

from ._core import DenseSolution


class RawExtra(TypedDict):
    """Counts beyond SciPy's fields (``OdeResult.extra``)."""

    #: Whether the error estimate was step doubling (a method without an embedded pair).
    step_doubling: bool
    #: Evaluations of y'' (limiting formulas).
    n_second_derivatives: int
    #: Pairs of slopes where a nonlinear mean fell back to the arithmetic mean.
    mean_fallbacks: int


class RawSolution(TypedDict):
    """A run of the core's drivers: :class:`rkarm.OdeResult`'s fields but ``method`` and ``h``."""

    t: NDArray[np.float64]
    #: Shape (n, n_points).
    y: NDArray[np.float64]
    nfev: int
    nsteps: int
    status: int
    message: str
    sol: DenseSolution | None
    t_events: list[NDArray[np.float64]] | None
    y_events: list[NDArray[np.float64]] | None
    njev: int
    nlu: int
    naccept: int
    nreject: int
    extra: RawExtra
