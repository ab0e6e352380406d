"""Senthilkumar (2008), limiting formulas of RK(7,8): tables 1-4, and the claim that the limiting formula is
"more accurate", tested."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..methods import Method, printed
from ..models import LinearArm
from ._common import (
    STATE_NAMES,
    TIMES,
    closed_form_table,
    convergence_figures,
    fmt,
    identification_section,
    observed_order,
    parameter_table,
    run_reduced,
    sci,
)
from .data import load
from .report import Report, Section

#: The step of the tables (the paper gives none; h = 0.25 is the tables' own spacing: one step per row).
TABLE_H = 0.25
#: The methods of the tables: (column label of the paper, rkarm method).
METHODS_2008 = (("RKAM", "RK4"), ("RK-Butcher", "RK-Butcher"), ("RK6", "RK6"), ("LF7", "LF7"))
#: Shipped with rkarm from methods/printed/ (rkarm.methods.printed).
PRINTED_LF = "lf7-senthilkumar2008-printed.toml"
CONVERGENCE_H = tuple(2.0 / 2**k for k in range(6))
#: The end of the convergence runs (t = 1, the tables' end, is reached with round-off errors already at h = 1/8).
CONVERGENCE_T = 10.0


def printed_lf_method() -> Method:
    """The printed (4.23)-(4.24) as a method (order 0)."""
    return printed(PRINTED_LF)


def table_values(methods: Sequence[tuple[str, str]], h: float) -> dict[str, Any]:
    """The computed columns: exact (closed form) and, per method, solution and error (numerical - exact)
    at TIMES for the four states."""
    arm = LinearArm.paper()
    exact = arm.exact(np.asarray(TIMES))
    out: dict[str, Any] = {"exact": exact, "h": h}
    for label, name in methods:
        y = run_reduced(name, h)
        out[label] = {"solution": y, "error": y - exact}
    return out


def _printed_lookup(values: list[dict[str, Any]]) -> dict[tuple[int, float, str, str], dict[str, Any]]:
    return {(v["table"], v["t"], v["method"], v["kind"]): v for v in values}


#: How far a printed error may be from its row's printed solution minus printed exact value (or the
#: negative) and still be read as that: three numbers printed to 10 decimals, each rounded by <= 5e-11.
CONVENTION_TOL = 2e-10


def printed_convention(error: float, solution: float, exact: float) -> str:
    """How a printed error relates to its row's printed solution and exact value: "num - ex", "ex - num",
    or "neither" (to :data:`CONVENTION_TOL`; an error of 0 with equal columns reads as "num - ex")."""
    d = solution - exact
    if abs(error - d) <= CONVENTION_TOL:
        return "num - ex"
    if abs(error + d) <= CONVENTION_TOL:
        return "ex - num"
    return "neither"


def add_tables(
    sec: Section,
    methods: Sequence[tuple[str, str]],
    h: float,
    printed: list[dict[str, Any]] | None,
    source: str,
) -> dict[str, Any]:
    """Tables 1-4: per state a table of solutions and one of errors; with the printed values and the
    differences (computed - printed) beside them when ``printed`` is given. A printed error is read in the
    convention of its own row (:func:`printed_convention`) and compared with its sign; one that matches neither
    convention is compared in absolute value and marked."""
    vals = table_values(methods, h)
    look = _printed_lookup(printed or [])
    for k, name in enumerate(STATE_NAMES):
        head = ["t", "exact (rkarm)"]
        err_head = ["t"]
        if printed:
            head += ["exact (printed)", "diff"]
        for label, _ in methods:
            head += [f"{label}"] + ([f"{label} (printed)", "diff"] if printed else [])
            err_head += [f"{label} error"] + ([f"{label} error (printed)", "printed as", "diff"] if printed else [])
        rows, err_rows = [], []
        for j, t in enumerate(TIMES):
            ex = float(vals["exact"][k, j])
            row, erow = [f"{t:.2f}", fmt(ex)], [f"{t:.2f}"]
            if printed:
                p = look[(k + 1, t, "exact", "solution")]
                row += [p["printed"], sci(ex - p["value"])]
            for label, mname in methods:
                y = float(vals[label]["solution"][k, j])
                e = float(vals[label]["error"][k, j])
                row.append(fmt(y))
                erow.append(sci(e))
                if printed:
                    ps, pe = look[(k + 1, t, mname, "solution")], look[(k + 1, t, mname, "error")]
                    row += [ps["printed"], sci(y - ps["value"])]
                    how = printed_convention(pe["value"], ps["value"], p["value"])
                    read = {"num - ex": pe["value"], "ex - num": -pe["value"]}.get(how)
                    diff = sci(e - read) if read is not None else f"{sci(abs(e) - abs(pe['value']))} (of abs)"
                    erow += [pe["printed"], how, diff]
            rows.append(row)
            err_rows.append(erow)
        sec.table(f"Table {k + 1} ({source}): {name}(t), solutions, h = {h:g}", head, rows)
        sec.table(f"Table {k + 1} ({source}): {name}(t), errors (numerical - exact), h = {h:g}", err_head, err_rows)
    return vals


def build() -> Report:
    data = load("2008")
    rep = Report(
        "senthilkumar2008",
        "Senthilkumar 2008: numerical solution for the robot arm problem using limiting formulas of RK(7,8)",
        f"{data['paper']['citation']}. Reproduced by `rkarm reproduce 2008`. Printed values: "
        "`python/rkarm/reproduce/data/senthilkumar2008.toml` (table, row, column, the printed string and a verbatim "
        "quote). Every computed number below is computed by rkarm when this report is built.",
    )
    s = rep.section("Model and readings")
    s.text(
        "The reduced linear 2-link arm (eq. 5.7) with rkarm's readings (docs/errata.md): B10 = 0.0265, A11 = -0.2140, "
        "joint 2 with the squares of its printed parameters; T1 = T2 = 1, e(0) = (-1, 0, -1, 0). Only this reading "
        "reproduces the printed exact solution. The 'exact' columns are rkarm's closed form (`LinearArm.exact`)."
    )
    parameter_table(s, data["parameter"], "eq. (5.7)")
    closed_form_table(s, data["exact"], "Eqs. (5.9)-(5.10)")

    s = rep.section("Tables 1-4")
    s.text(
        f"The paper does not state its step size. rkarm uses **h = {TABLE_H:g}** (one step per table row, the "
        "coarsest step that reaches every tabulated time) for RKAM (rkarm's `RK4`), RK-Butcher, RK6 (the table "
        "version of the coefficients) and the limiting formula. For the limiting formula rkarm uses **LF7**, its "
        "derived 8-stage (7 f + y'') 7th-order formula of the paper's form (4.1) satisfying (4.2)-(4.22): the "
        "printed coefficients (4.23)-(4.24) have order 0 (below). Errors are numerical - exact; the paper's error "
        "columns change sign convention between tables and within a column (table 3's RKAM error is numerical - "
        "exact at t = 0.25 and exact - numerical after it): each printed error is read in the convention its own "
        "row's printed solution and exact value give ('printed as': num - ex or ex - num, to 2e-10) and compared "
        "with its sign; one that matches neither (a misprint) is compared in absolute value and marked. "
        "'diff' = computed - printed."
    )
    vals = add_tables(s, METHODS_2008, TABLE_H, data["value"], "[2008]")
    worst = {lab: float(np.max(np.abs(vals[lab]["error"]))) for lab, _ in METHODS_2008}
    printed_worst = {
        lab: max(abs(v["value"]) for v in data["value"] if v["method"] == m and v["kind"] == "error")
        for lab, m in METHODS_2008
    }
    s.text(
        "Largest error over the four tables, computed (h = 0.25) against printed: "
        + "; ".join(f"{lab} {sci(worst[lab])} against {sci(printed_worst[lab])}" for lab, _ in METHODS_2008)
        + ". The printed exact columns agree with the closed form to about 1e-7 (their rounding of the printed "
        "coefficients); the printed numerical columns do not follow from the model with this (or any usual) step: "
        "their errors are 1e-5 to 1e-2, where a 4th- to 7th-order method at h = 0.25 errs by 1e-7 to 1e-14."
    )

    s = rep.section("The printed limiting formula (4.23)-(4.24)")
    pm = printed_lf_method()
    y = run_reduced(pm, TABLE_H)
    ex = LinearArm.paper().exact(np.asarray(TIMES))
    rows = [
        [f"{t:.2f}"] + [f"{y[k, j]:.6f} ({sci(y[k, j] - ex[k, j])})" for k in range(4)] for j, t in enumerate(TIMES)
    ]
    s.text(
        f"Read as an explicit 7-stage Runge-Kutta method (`methods/printed/{PRINTED_LF}`, loaded with "
        f"`rkarm.methods.printed({PRINTED_LF!r})`), the printed coefficients have computed order {pm.order}: "
        f"the weights sum to {float(sum(pm.b)):.4f}, not 1. What they would give at h = {TABLE_H:g}:"
    )
    s.table("The printed (4.23)-(4.24) on the reduced arm: solution (error)", ["t", *STATE_NAMES], rows)

    s = rep.section("The claim: the limiting formula is 'more accurate'")
    s.text(f'Printed (section 7): *"...{data["claim"]["quote"]}"*.')
    names: list[str | Method] = ["RK4", "RK-Butcher", "RK6", "LF7"]
    names.append(pm)
    f1, f2, errs = convergence_figures(names, CONVERGENCE_H, CONVERGENCE_T, f"Reduced arm, t = {CONVERGENCE_T:g}")
    rows = []
    for name, e in errs.items():
        rows.append([name, *(sci(x) for x in e), f"{observed_order(CONVERGENCE_H, e):.2f}"])
    s.table(
        f"Max error over the four states at t = {CONVERGENCE_T:g} against h (rkarm)",
        ["method", *(f"h = {h:g}" for h in CONVERGENCE_H), "observed order"],
        rows,
    )
    s.figure(
        "error_vs_h",
        f1,
        f"Error at t = {CONVERGENCE_T:g} against the step h (dashed: the printed (4.23)-(4.24), order 0)",
    )
    s.figure(
        "error_vs_cost",
        f2,
        f"Error at t = {CONVERGENCE_T:g} against the number of evaluations (the paper's stage count)",
    )
    s.text(verdict(errs, CONVERGENCE_H, CONVERGENCE_T))
    identification_section(rep.section("The reduced model, examined by identification (section 5.2)"))
    return rep


def _interp_error(costs: list[float], errs: list[float], at: float) -> float:
    """log-log interpolation of a method's error at ``at`` evaluations (nan outside its range)."""
    if not min(costs) <= at <= max(costs):
        return float("nan")
    return float(np.exp(np.interp(np.log(at), np.log(costs), np.log(errs))))


def verdict(errs: dict[str, list[float]], hs: Sequence[float], t_end: float) -> str:
    """The claim checked on the computed errors: the most accurate method at each h, and at equal cost."""
    from ..methods import method

    names = [n for n in errs if n in ("RK4", "RK-Butcher", "RK6", "LF7")]
    best_h = []
    for k, h in enumerate(hs):
        e = {n: errs[n][k] for n in names}
        b = min(e, key=lambda n: e[n])
        best_h.append(f"h = {h:g}: {b} ({sci(e[b])})")
    cost_lines = []
    for at in (100.0, 1000.0, 5000.0):
        e = {}
        for n in names:
            c = [float(method(n).stages * round(t_end / h)) for h in hs]
            e[n] = _interp_error(c, errs[n], at)
        ok = {n: v for n, v in e.items() if np.isfinite(v)}
        if ok:
            b = min(ok, key=lambda n: ok[n])
            cost_lines.append(f"{at:g} evaluations: {b} (" + ", ".join(f"{n} {sci(v)}" for n, v in ok.items()) + ")")
    return (
        "Most accurate at equal h (computed): " + "; ".join(best_h) + ". At equal cost (errors interpolated "
        "log-log between the computed points): " + "; ".join(cost_lines) + ". Errors below about 1e-14 are "
        "round-off, where the ranking means nothing. The printed (4.23)-(4.24), order 0, does not converge, so "
        "the claim cannot hold for the formula as printed; for the derived LF7 it is the order statement above. "
        "The printed tables show errors of 1e-5 to 1e-2 for every method, which no step used here reproduces."
    )
