"""What could have produced a printed numerical column that rkarm does not reproduce: a search over the
methods rkarm ships (and the papers' misprinted ones), the step sizes that reach the tabulated times, and the
readings of the model's garbled parameters, and a least-squares fit of the joint's own parameters.

A column is *explained* by a candidate whose solution matches every printed value to the printed digits
(:data:`EXPLAINED`); otherwise the search reports the best candidates with their residuals, which is the evidence
that none of them fits. ``python docs/scripts/search_printed_columns.py`` prints the full ranking.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg import expm
from scipy.optimize import least_squares

from ..methods import Method, methods, printed, printed_names
from ..models import LinearArm
from ._common import run_reduced

__all__ = ["EXPLAINED", "READINGS_SEARCHED", "Candidate", "ColumnSearch", "fit_joint", "search"]

#: A candidate explains a column if it matches every printed value to within this (the columns print 8-10 digits).
EXPLAINED = 1e-8

#: The readings of the model's printed parameters that the search tries (name: LinearArm parameters changed).
READINGS_SEARCHED: dict[str, dict[str, float]] = {
    "rkarm's": {},
    "B10 = 0.00265": {"B10": 0.00265},
    "A11 = -0.240": {"A11": -0.240},
    "B10 = 0.00265, A11 = -0.240": {"B10": 0.00265, "A11": -0.240},
    "joint 2 unsquared": {"A20": 0.0438, "A21": 0.3610, "B20": 0.0967},
}


@dataclass(frozen=True)
class Candidate:
    """One way of computing a column: a reading of the model, a method, a step, and how far it is from the
    printed values (max over the printed times of |candidate - printed|)."""

    reading: str
    method: str
    h: float
    residual: float


@dataclass(frozen=True)
class ColumnSearch:
    """The search's result for one printed column: its label, its distance from the exact solution
    (max |printed - exact|, the error it shows), the best candidates and how many were tried."""

    label: str
    printed_error: float
    best: tuple[Candidate, ...]
    tried: int

    @property
    def explained(self) -> bool:
        return self.best[0].residual <= EXPLAINED


def _arm(reading: dict[str, float]) -> LinearArm:
    p = LinearArm.paper()
    kw = {k: getattr(p, k) for k in ("A10", "A11", "B10", "A20", "A21", "B20")} | reading
    return LinearArm(**kw)


def searched_methods() -> list[str | Method]:
    """Every method rkarm ships and every misprinted one of the papers (methods/printed/)."""
    return [*methods(), *(printed(name) for name in printed_names())]


def _name(m: str | Method) -> str:
    return m if isinstance(m, str) else m.name


@functools.lru_cache(maxsize=8)
def _runs(times: tuple[float, ...], hs: tuple[float, ...]) -> list[tuple[str, str, float, np.ndarray]]:
    """(reading, method, h, solution at times, shape (4, len(times))) for every candidate with a finite run."""
    out = []
    for reading, changes in READINGS_SEARCHED.items():
        arm = _arm(changes)
        for m in searched_methods():
            for h in hs:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # the means' fallbacks, a misprinted method's growth
                    y = run_reduced(m, h, times, arm)
                if np.all(np.isfinite(y)):
                    out.append((reading, _name(m), h, y))
    return out


def search(
    columns: Mapping[str, tuple[int, Sequence[float]]],
    times: Sequence[float],
    hs: Sequence[float],
    keep: int = 3,
) -> list[ColumnSearch]:
    """Search every candidate for each printed column.

    ``columns``: label -> (state index k of e = (e1, e2, e3, e4), the printed values of e_k at ``times``).
    ``times`` start at 0 (not compared: every candidate starts at e(0)); ``hs`` must reach every time.
    """
    t = tuple(float(x) for x in times)
    runs = _runs(t, tuple(float(h) for h in hs))
    exact = LinearArm.paper().exact(np.asarray(t))
    out = []
    for label, (k, values) in columns.items():
        v = np.asarray(values, dtype=np.float64)
        ranked = sorted(
            (Candidate(reading, m, h, float(np.max(np.abs(y[k, 1:] - v[1:])))) for reading, m, h, y in runs),
            key=lambda c: c.residual,
        )
        tried = len(ranked)
        # a reading that does not touch this state gives the same run: keep one of each (method, h, residual)
        seen: set[tuple[str, float, float]] = set()
        distinct = []
        for c in ranked:
            if (c.method, c.h, c.residual) not in seen:
                seen.add((c.method, c.h, c.residual))
                distinct.append(c)
        err = float(np.max(np.abs(v[1:] - exact[k, 1:])))
        out.append(ColumnSearch(label, err, tuple(distinct[:keep]), tried))
    return out


def _joint_solution(params: np.ndarray, t: np.ndarray, rate: bool) -> np.ndarray:
    """e (or e') of e'' = B0 - A1 e' - A0 e, e(0) = -1, e'(0) = 0 (T = 1), by the matrix exponential."""
    a0, a1, b0 = params
    M = np.array([[0.0, 1.0, 0.0], [-a0, -a1, b0], [0.0, 0.0, 0.0]])
    z0 = np.array([-1.0, 0.0, 1.0])
    return np.array([(expm(tt * M) @ z0)[1 if rate else 0] for tt in t])


#: Starting points of the fit (A0, A1, B0): rkarm's joints, the printed (unsquared, 0.00265, -0.240) values, and
#: a spread of others.
FIT_STARTS = (
    (0.1730, -0.2140, 0.0265),
    (0.1730, -0.240, 0.00265),
    (0.00191844, 0.130321, 0.00935089),
    (0.0438, 0.3610, 0.0967),
    (0.5, 0.5, 0.1),
    (1.0, 1.0, 1.0),
    (0.01, 0.1, 0.01),
)


def fit_joint(
    times: Sequence[float],
    position: Sequence[float] | None,
    rate: Sequence[float] | None,
    starts: Sequence[Sequence[float]] = FIT_STARTS,
) -> dict[str, Any]:
    """The (A0, A1, B0) whose exact solution comes closest (least squares) to printed columns of one joint: its
    angle error e (``position``) and/or its rate e' (``rate``) at ``times`` (the first, t = 0, is the initial
    condition e = -1, e' = 0 and is not fitted). Returns the best parameters over ``starts`` and the max residual."""
    t = np.asarray(times[1:], dtype=np.float64)
    parts = [(False, np.asarray(position[1:], dtype=np.float64))] if position is not None else []
    parts += [(True, np.asarray(rate[1:], dtype=np.float64))] if rate is not None else []

    def residuals(p: np.ndarray) -> np.ndarray:
        return np.concatenate([_joint_solution(p, t, is_rate) - v for is_rate, v in parts])

    best: dict[str, Any] = {"residual": np.inf, "params": None}
    for x0 in starts:
        r = least_squares(residuals, np.asarray(x0, dtype=np.float64), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                          max_nfev=4000)  # fmt: skip
        res = float(np.max(np.abs(r.fun)))
        if res < best["residual"]:
            best = {"residual": res, "params": tuple(float(x) for x in r.x)}
    return best


def _candidate(c: Candidate) -> str:
    return f"{c.method}, h = {c.h:g}, {c.reading} model: {c.residual:.2e}"


def search_table(s: Any, results: list[ColumnSearch], hs: Sequence[float], digits: str) -> None:
    """The search's table and verdict in a report section (``s``: a report Section)."""
    n_methods = len(searched_methods())
    s.text(
        "The search: `rkarm.reproduce.search`; `python docs/scripts/search_printed_columns.py` prints the full "
        f"ranking. Candidates: {n_methods} methods (every method rkarm ships, the nonlinear means and limiting "
        "formulas included, and the papers' misprinted ones of `methods/printed/`) x the steps h = "
        + ", ".join(f"{h:g}" for h in hs)
        + f" x {len(READINGS_SEARCHED)} readings of the model ("
        + "; ".join(READINGS_SEARCHED)
        + f"). A candidate explains a column if it matches every printed value to {EXPLAINED:g}. Residual = "
        "max over the printed times of |candidate - printed|; 'printed error' = max |printed - exact|."
    )
    rows = [
        [
            r.label,
            f"{r.printed_error:.2e}",
            _candidate(r.best[0]),
            _candidate(r.best[1]),
            "yes" if r.explained else "no",
        ]
        for r in results
    ]
    s.table(
        f"The best candidates for each printed column ({results[0].tried} tried per column)",
        ["printed column", "printed error", "best candidate: residual", "second", "explained"],
        rows,
    )
    explained = [r.label for r in results if r.explained]
    best = min(r.best[0].residual for r in results)
    s.text(
        (f"Explained: {', '.join(explained)}. " if explained else "No candidate explains any column: ")
        + f"the smallest residual over all columns is {best:.2e}, where the columns print {digits}."
    )
