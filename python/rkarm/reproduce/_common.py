"""Shared pieces of the reports: the reduced arm's tables, number formatting, figures."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from ..identify import CaseRow
from ..ivp import solve_ivp
from ..methods import Method, method
from ..models import LinearArm
from .report import Section

Array = NDArray[np.float64]

TIMES = (0.0, 0.25, 0.5, 0.75, 1.0)
STATE_NAMES = ("e1", "x2", "e3", "x4")


def new_figure(width: float, height: float) -> Figure:
    """A pyplot-free figure with an Agg canvas."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def fmt(x: float, digits: int = 10) -> str:
    return f"{x:.{digits}f}"


def sci(x: float) -> str:
    return f"{x:.2e}"


def cost_per_step(m: Method) -> int:
    """Evaluations per step as the 2008 paper counts them: stages (for a limiting formula the f-stages plus
    the one evaluation of y'')."""
    return int(m.stages)


#: Why rkarm's reading of a printed parameter differs from it (the 2008 and 2009 reports; docs/errata.md).
READINGS = {
    "A11": "[2009], [2012] print -0.2140; the printed exponent 0.107 = -A11/2",
    "B10": "0.0265 ([2012]); the printed particular part 0.15317919 = B10/A10 needs it",
    "A20": "enters squared (eq. 5.7 writes A20^2): 0.0438^2",
    "A21": "enters squared: 0.3610^2",
    "B20": "enters squared: 0.0967^2",
}


def model_quantities(arm: LinearArm) -> dict[str, float]:
    """The quantities of ``arm`` under the names of the data files' ``[[parameter]]`` entries."""
    q = {"A10": arm.A10, "A11": arm.A11, "B10": arm.B10, "A20": arm.A20, "A21": arm.A21, "B20": arm.B20}
    q |= {"T1": arm.T1, "T2": arm.T2}
    q |= {f"e{k + 1}(0)": float(arm.y0[k]) for k in range(4)}
    return q


def parameter_table(
    sec: Section,
    params: list[dict[str, Any]],
    where: str,
    used: dict[str, float] | None = None,
    why: dict[str, str] | None = None,
) -> None:
    """The printed parameters (a data file's ``[[parameter]]`` entries) beside the values rkarm uses (default
    ``LinearArm.paper()``), with the reading where they differ (``why``, default :data:`READINGS`). An entry with
    ``negated = true`` prints minus the quantity; entries with a ``symbol`` add the printed symbol and place."""
    used = model_quantities(LinearArm.paper()) if used is None else used
    why = READINGS if why is None else why
    detailed = any("symbol" in p for p in params)
    rows = []
    for p in params:
        u = -used[p["name"]] if p.get("negated") else used[p["name"]]
        note = "as printed" if abs(u - p["value"]) <= 1e-12 else why.get(p["name"], "differs (no reading recorded)")
        quantity = f"-{p['name']}" if p.get("negated") else p["name"]
        lead = [quantity, p["symbol"], p["where"]] if detailed else [quantity]
        rows.append([*lead, p["printed"], f"{u:.10g}", note])
    sec.table(
        f"Parameters: printed ({where}) and used by rkarm (LinearArm.paper())",
        ["parameter", *(["printed as", "where"] if detailed else []), "printed", "rkarm", "reading"],
        rows,
    )


def closed_form_table(sec: Section, exact: list[dict[str, Any]], where: str) -> None:
    """The printed exact solution (a data file's ``[[exact]]`` entries) beside rkarm's closed form of
    ``LinearArm.paper()`` (``ClosedForm.values``). A sign carried by the formula's operator is shown with the
    digits ("-6.904124484")."""
    values = LinearArm.paper().closed_form().values()
    rows = []
    for e in exact:
        c = values[e["key"]]
        printed = f"-{e['printed']}" if e.get("sign_from_formula") else e["printed"]
        rows.append([e["key"], e["where"], printed, f"{c:.11g}", sci(c - e["value"]), e.get("note", "")])
    sec.table(
        f"{where}, the exact solution: printed against rkarm's closed form (LinearArm.paper().closed_form())",
        ["coefficient", "where", "printed", "rkarm", "rkarm - printed", "note"],
        rows,
    )


def solve_reduced(m: str | Method, h: float, times: Sequence[float], arm: LinearArm | None = None) -> Any:
    """The fixed-step run of the reduced arm from times[0] to times[-1], recorded at ``times`` (an OdeResult)."""
    arm = arm or LinearArm.paper()
    with warnings.catch_warnings():
        # a nonlinear mean falls back to the arithmetic mean where a pair of slopes has opposite signs (warned;
        # the count is in the result's extra["mean_fallbacks"])
        warnings.simplefilter("ignore", RuntimeWarning)
        return solve_ivp(arm.system(), (float(times[0]), float(times[-1])), arm.y0, method=method(m), h=h,
                         t_eval=np.asarray(times))  # fmt: skip


def run_reduced(m: str | Method, h: float, times: Sequence[float] = TIMES, arm: LinearArm | None = None) -> Array:
    """The fixed-step solution of the reduced arm at ``times`` (shape (4, len(times)))."""
    res = solve_reduced(m, h, times, arm)
    if not res.success:
        raise RuntimeError(f"{m}: {res.message}")
    return np.asarray(res.y, dtype=np.float64)


def error_at(m: str | Method, h: float, t_end: float = 1.0) -> float:
    """max over the four states of |numerical - exact| at ``t_end``."""
    arm = LinearArm.paper()
    y = run_reduced(m, h, (0.0, t_end), arm)[:, -1]
    return float(np.max(np.abs(y - arm.exact(t_end))))


def observed_order(hs: Sequence[float], errs: Sequence[float]) -> float:
    """Least-squares slope of log(error) against log(h), over the errors above 1e-13 (round-off)."""
    pts = [(h, e) for h, e in zip(hs, errs, strict=True) if e > 1e-13]
    if len(pts) < 2:
        return float("nan")
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def convergence_figures(
    names: Sequence[str | Method], hs: Sequence[float], t_end: float, title: str
) -> tuple[Figure, Figure, dict[str, list[float]]]:
    """Error at ``t_end`` against h and against the number of evaluations, one line per method."""
    errs: dict[str, list[float]] = {}
    f1, f2 = new_figure(6.4, 4.6), new_figure(6.4, 4.6)
    a1, a2 = f1.subplots(), f2.subplots()
    for name in names:
        m = method(name)
        e = [max(error_at(m, h, t_end), 1e-17) for h in hs]
        errs[m.name] = e
        cost = [cost_per_step(m) * round(t_end / h) for h in hs]
        style = "--" if m.order == 0 else "-"
        a1.loglog(hs, e, style, marker="o", ms=3, label=f"{m.name} (order {m.order})")
        a2.loglog(cost, e, style, marker="o", ms=3, label=f"{m.name} ({cost_per_step(m)} evaluations/step)")
    a1.set_xlabel("step h")
    a1.set_ylabel(f"max |y - exact| at t = {t_end:g}")
    a1.set_title(f"{title}: error against h")
    a2.set_xlabel(f"evaluations on [0, {t_end:g}] (stages x steps)")
    a2.set_ylabel(f"max |y - exact| at t = {t_end:g}")
    a2.set_title(f"{title}: error against cost")
    for a in (a1, a2):
        a.grid(True, which="both", lw=0.3)
        a.legend(fontsize="small")
    return f1, f2, errs


@functools.cache
def _papers_case() -> tuple[CaseRow, ...]:
    """rkarm.identify.papers_case, once per process (both the 2008 and the 2009 report show it)."""
    from ..identify import papers_case

    return tuple(papers_case(t1=30.0))


def identification_section(s: Section) -> None:
    """The reduced model examined by identification (docs/identification.md), into the report section
    ``s``: the papers' arm under four stabilising controllers, the identified models, the printed model's fit."""
    rows = []
    for r in _papers_case():
        f1, f2 = r.fits
        rows.append(
            [
                r.controller,
                f"{f1.A0:.4f}, {f1.A1:.4f}, {f1.B0:.5f}",
                sci(f1.nrmse),
                f"{f1.decoupling_error:.2f}",
                f"{f2.A0:.4f}, {f2.A1:.4f}, {f2.B0:.5f}",
                f"{f2.decoupling_error:.2f}",
                f"{r.printed_nrmse:.0f}",
            ]
        )
    s.text(
        "The printed joint-1 model (A10 = 0.1730, A11 = -0.2140, B10 = 0.0265) is unstable: its poles are "
        "0.107 +- 0.402i. rkarm identifies G(s) = B0 / (s^2 + A1 s + A0) per joint (torque in, angle out; "
        "`rkarm.identify`) from the papers' arm (M1 = 2 kg, M2 = 5 kg, d1 = d2 = 1 m) under four stabilising "
        "controllers, from rest to a set point over 30 s, and drives the printed model with the same torque. Every "
        "identified model is stable (A1 > 0); the printed model misses the response by an NRMSE of hundreds; the "
        "joints are strongly coupled (decoupling error: the other joint's share of what moves a joint). No "
        "stabilised response of this arm is fitted by the printed model (docs/identification.md)."
    )
    s.table(
        "Identified reduced models of the papers' arm, and the printed joint-1 model's fit",
        [
            "controller",
            "joint 1: A0, A1, B0",
            "NRMSE",
            "decoupling",
            "joint 2: A0, A1, B0",
            "decoupling",
            "printed model NRMSE",
        ],
        rows,
    )
