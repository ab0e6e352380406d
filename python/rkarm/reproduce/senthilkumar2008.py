"""Senthilkumar (2008), limiting formulas of RK(7,8): tables 1-4, and the claim that the limiting formula is
"more accurate", tested."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from ..analysis import find_erratum, stability_interval
from ..methods import Method, method, printed
from ..models import LinearArm, TwoLinkArm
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
from ._stability import polynomial_table, update_paragraph
from .conditions2008 import paper_coefficients, printed_conditions
from .data import load
from .report import Report, Section
from .search import fit_joint, search, search_table

#: The step of the tables (the paper gives none; h = 0.25 is the tables' own spacing: one step per row).
TABLE_H = 0.25
#: The methods of the tables: (column label of the paper, rkarm method).
METHODS_2008 = (("RKAM", "RK4"), ("RK-Butcher", "RK-Butcher"), ("RK6", "RK6"), ("LF7", "LF7"))
#: Shipped with rkarm from methods/printed/ (rkarm.methods.printed).
PRINTED_LF = "lf7-senthilkumar2008-printed.toml"
CONVERGENCE_H = tuple(2.0 / 2**k for k in range(6))
#: The end of the convergence runs (t = 1, the tables' end, is reached with round-off errors already at h = 1/8).
CONVERGENCE_T = 10.0


#: The 2008 paper's RK6 as printed, shipped in methods/printed/: (file, where it is printed).
PRINTED_RK6 = (
    ("rk6-senthilkumar2008-text.toml", "the formula text, eq. (2.2)"),
    ("rk6-a72-36-13.toml", "RK6 (the 2009 table) with the text's a72 only"),
    ("rk6-senthilkumar2008-table.toml", "the table of section 2"),
)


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


def _differences(m: Method, ref: Method) -> list[str]:
    """The coefficients in which ``m`` differs from ``ref`` (paper numbering: a_ij, b_j, c_i from 1)."""
    out = [f"c{i + 1} = {x} ({y})" for i, (x, y) in enumerate(zip(m.c, ref.c, strict=True)) if x != y]
    for i, (row, ref_row) in enumerate(zip(m.A, ref.A, strict=True)):
        out += [f"a{i + 1}{j + 1} = {x} ({y})" for j, (x, y) in enumerate(zip(row, ref_row, strict=True)) if x != y]
    out += [f"b{j + 1} = {x} ({y})" for j, (x, y) in enumerate(zip(m.b, ref.b, strict=True)) if x != y]
    return out


def rk6_section(s: Section) -> None:
    """The RK6 of section 2 as printed (formula text and table), each with its computed order and what the
    erratum finder (rkarm.analysis.find_erratum) restores."""
    ref = method("RK6")
    s.text(
        "Section 2 prints RK-sixth order twice, as a formula (2.2) and as a table, and they disagree. Each printed "
        "version is shipped as a method file (`methods/printed/`) and examined here: the coefficients in which it "
        "differs from rkarm's RK6 (the 2009 paper's table, `methods/rk6.toml`, its value in brackets), its "
        "computed order (exact order conditions), the rows whose sum is not c_i, and the single coefficient "
        "change that the erratum finder (`rkarm.analysis.find_erratum`, exact) finds to restore order 6. "
        f"rkarm's RK6 itself has computed order {ref.order}."
    )
    rows = []
    for file_name, where in PRINTED_RK6:
        m = printed(file_name)
        e = find_erratum(m)
        fix = "; ".join(f"{c.coefficient} = {c.corrected} (printed {c.printed})" for c in e.corrections)
        rows.append(
            [
                f"`{file_name}`",
                where,
                ", ".join(_differences(m, ref)),
                str(m.order),
                "; ".join(e.row_sum_defects) or "all equal c_i",
                fix or "no single change restores order 6 (several coefficients are misprinted)",
            ]
        )
    s.table(
        "The printed RK6 versions (computed when the report is built)",
        ["method file", "printed in", "differs from RK6 in (RK6's value)", "order", "row sums", "erratum finder"],
        rows,
    )


def stability_section(s: Section, data: dict[str, Any]) -> None:
    """Section 3: the update (3.3) read literally against the polynomials (3.4), (3.5) and rkarm's."""
    s.text(update_paragraph(data["stability_update"][0], "(3.4)"))
    polynomial_table(s, data["polynomial"])
    ends = {name: stability_interval(name)[0] for name in ("RK6", "RK-Butcher")}
    s.text(
        "The paper prints no stability interval in section 3; computed (the real root of R(x)^2 = 1): "
        + ", ".join(f"{name} ({lo:.10f}, 0)" for name, lo in ends.items())
        + ". The 2009 report draws the regions."
    )


def conditions_section(s: Section) -> None:
    """(4.2)-(4.22) evaluated on LF7 exactly, as printed and as read."""
    m = method("LF7")
    p = paper_coefficients(m)
    s.text(
        "The paper's simplifying assumptions (4.2)-(4.4) and conditions (4.5)-(4.22) for its 8-stage limiting "
        "formula (4.1), transcribed with their printed index ranges (`rkarm.reproduce.conditions2008`; stage 2 "
        "is y'') and evaluated exactly (fractions) on rkarm's LF7. Residual = left side - right side; where an "
        "equation cannot be read as printed, rkarm's reading is evaluated beside the literal one. LF7 has "
        f"computed order {m.order} from the B-series order conditions (docs/limiting-formulas.md) and satisfies "
        "the paper's assumptions (c8 = 1, b3 = 0, (4.2)-(4.4), and D(1), from which (4.6)-(4.9) follow), so every "
        "read condition must vanish."
    )
    rows = []
    for c in printed_conditions():
        lit = c.literal(p)
        read = None if c.reading is None else c.reading(p)
        rows.append(
            [
                c.where,
                c.printed,
                _exact_or_sci(lit),
                "" if read is None else _exact_or_sci(read),
                c.note,
            ]
        )
    s.table(
        "The printed conditions on LF7 (exact residuals)",
        ["eq.", "as printed", "residual as printed", "residual as read", "reading"],
        rows,
    )


def _exact_or_sci(x: Fraction) -> str:
    return (
        "0"
        if x == 0
        else f"{sci(float(x))} (= {x.numerator}/{x.denominator})"
        if x.denominator < 10**12
        else sci(float(x))
    )


#: The configurations at which the nonlinear arm's printed terms are compared with the computed ones.
ARM_SAMPLES = 200


def nonlinear_arm_section(s: Section) -> None:
    """(5.2)-(5.5): the printed terms and equations against the chain's dynamics (TwoLinkArm), at the papers'
    M1 = 2, M2 = 5, d1 = d2 = 1, at random states."""
    arm = TwoLinkArm()
    rng = np.random.default_rng(2008)
    q = rng.uniform(-np.pi, np.pi, (ARM_SAMPLES, 2))
    dq, ddq = rng.uniform(-2, 2, (ARM_SAMPLES, 2)), rng.uniform(-2, 2, (ARM_SAMPLES, 2))
    got, pr = arm.terms(q), arm.printed_terms(q)
    s.text(
        "The papers' 2-link arm (M1 = 2, M2 = 5, d1 = d2 = 1, angles from the upward vertical: a double inverted "
        "pendulum), computed from rkarm's chain (`rkarm.TwoLinkArm`: D = J^T M J, velocity and gravity terms "
        "from the chain's inverse dynamics), against the printed (5.2)-(5.5) (`rkarm.models.printed_terms`), at "
        f"{ARM_SAMPLES} random states (q uniform in [-pi, pi], q' and q'' in [-2, 2]). 'max diff' = "
        "max |printed - computed|; docs/errata.md gives each correction's derivation."
    )
    rows = []
    for name in ("D11", "D12", "D22", "D112", "D122", "D211", "D1", "D2"):
        a, b = getattr(pr, name), getattr(got, name)
        diff = float(np.max(np.abs(a - b)))
        neg = float(np.max(np.abs(a + b)))
        gap = a - b
        verdict = (
            "agrees"
            if diff < 1e-12
            else "opposite sign"
            if neg < 1e-10
            else f"differs by a constant, {float(np.mean(gap)):.6g}"
            if float(np.ptp(gap)) < 1e-12
            else "differs"
        )
        rows.append([name, sci(diff), verdict])
    s.table("The printed terms against the computed ones", ["term", "max diff", "verdict"], rows)
    T = arm.inverse_dynamics(q, dq, ddq)
    t = got
    as_printed = t.D11 * ddq[:, 0] + t.D12 * ddq[:, 1] + t.D122 * ddq[:, 1] ** 2 + t.D112 * dq[:, 0] * dq[:, 1] + t.D1
    read = t.D11 * ddq[:, 0] + t.D12 * ddq[:, 1] + t.D122 * dq[:, 1] ** 2 + t.D112 * dq[:, 0] * dq[:, 1] + t.D1
    t2_printed = t.D21 * ddq[:, 0] + t.D22 * ddq[:, 1] + t.D122 * dq[:, 0] ** 2 + t.D2
    t2_read = t.D21 * ddq[:, 0] + t.D22 * ddq[:, 1] + t.D211 * dq[:, 0] ** 2 + t.D2
    acc = arm.forward_dynamics(q, dq, T)
    x2, x4 = dq[:, 0], dq[:, 1]
    d = t.D11 * t.D22 - t.D12**2
    p1 = t.D122 * x2**2 + t.D112 * x2 * x4 + t.D1 + T[:, 0]
    p2 = t.D211 * x4**2 + t.D2 + T[:, 1]
    r1 = T[:, 0] - (t.D122 * x4**2 + t.D112 * x2 * x4 + t.D1)
    r2 = T[:, 1] - (t.D211 * x2**2 + t.D2)
    rows = [
        ["(5.2) with D122 (q2'')^2, as printed", sci(float(np.max(np.abs(as_printed - T[:, 0]))))],
        ["(5.2) with D122 (q2')^2", sci(float(np.max(np.abs(read - T[:, 0]))))],
        ["(5.3) with D122 (q1')^2, as printed", sci(float(np.max(np.abs(t2_printed - T[:, 1]))))],
        ["(5.3) with D211 (q1')^2", sci(float(np.max(np.abs(t2_read - T[:, 1]))))],
        ["(5.5) x2' as printed", sci(float(np.max(np.abs((t.D22 * p1 - t.D12 * p2) / d - acc[:, 0]))))],
        ["(5.5) x4' as printed (-D12/d twice)", sci(float(np.max(np.abs((-t.D12 * p1 - t.D12 * p2) / d - acc[:, 1]))))],
        [
            "(5.5) read: x2' = (D22 r1 - D12 r2)/d",
            sci(float(np.max(np.abs((t.D22 * r1 - t.D12 * r2) / d - acc[:, 0])))),
        ],
        [
            "(5.5) read: x4' = (-D12 r1 + D11 r2)/d",
            sci(float(np.max(np.abs((-t.D12 * r1 + t.D11 * r2) / d - acc[:, 1])))),
        ],
    ]
    s.text(
        "The equations, with the computed terms, against the chain: (5.2) and (5.3) against its inverse dynamics "
        "(the joints' torques), (5.5) against its forward dynamics (accelerations). In the read (5.5), "
        "r1 = T1 - (D122 X4^2 + D112 X2 X4 + D1) and r2 = T2 - (D211 X2^2 + D2): the velocity terms swap their "
        "X2, X4 and enter with the opposite sign, and x4' has D11/d where the print repeats -D12/d."
    )
    s.table("The printed equations against the chain (max |residual|)", ["equation", "max residual"], rows)


#: The steps the search tries for the 2008 tables (each reaches t = 0.25, 0.5, 0.75, 1).
SEARCH_H = (0.25, 0.125, 0.0625, 0.05, 0.025, 0.01, 0.005)


def printed_columns(values: list[dict[str, Any]]) -> dict[str, tuple[int, list[float]]]:
    """The printed numerical columns of tables 1-4 for :func:`rkarm.reproduce.search.search`: label -> (state
    index, the printed solution at TIMES)."""
    look = {(v["table"], v["t"], v["method"], v["kind"]): v["value"] for v in values}
    return {
        f"table {tb} ({STATE_NAMES[tb - 1]}), {lab}": (tb - 1, [look[(tb, t, name, "solution")] for t in TIMES])
        for tb in (1, 2, 3, 4)
        for lab, name in METHODS_2008
    }


def joint_fits(values: list[dict[str, Any]]) -> dict[str, dict[int, dict[str, Any]]]:
    """Per method column and joint (1, 2): ``fit_joint`` of the printed e and e' together ("both") and of each
    alone ("e", "rate")."""
    columns = printed_columns(values)
    out: dict[str, dict[int, dict[str, Any]]] = {}
    for lab, _ in METHODS_2008:
        e1, x2, e3, x4 = (columns[f"table {k + 1} ({STATE_NAMES[k]}), {lab}"][1] for k in range(4))
        out[lab] = {
            joint: {"both": fit_joint(TIMES, e, r), "e": fit_joint(TIMES, e, None), "rate": fit_joint(TIMES, None, r)}
            for joint, (e, r) in ((1, (e1, x2)), (2, (e3, x4)))
        }
    return out


def search_section(s: Section, values: list[dict[str, Any]]) -> None:
    """What could have produced the printed numerical columns (rkarm.reproduce.search)."""
    s.text("For each printed numerical column: which method, step and reading of the model reproduces it?")
    search_table(s, search(printed_columns(values), TIMES, SEARCH_H), SEARCH_H, "10 decimals")
    rows = []
    joint_best, single_best = np.inf, (np.inf, "")
    for lab, fits in joint_fits(values).items():
        row = [lab]
        for joint, fit in fits.items():
            row.append(
                f"{fit['both']['residual']:.2e} at (" + ", ".join(f"{x:.4g}" for x in fit["both"]["params"]) + ")"
            )
            row.append(", ".join(f"{fit[k]['residual']:.1e}" for k in ("e", "rate")))
            joint_best = min(joint_best, fit["both"]["residual"])
            for k, tb in (("e", 2 * joint - 1), ("rate", 2 * joint)):
                if fit[k]["residual"] < single_best[0]:
                    single_best = (fit[k]["residual"], f"table {tb}, {lab}")
        rows.append(row)
    s.text(
        "A second question: is a printed column an exact solution of the model with some other parameters? For "
        "each joint, the (A0, A1, B0) of e'' = B0 - A1 e' - A0 e (e(0) = -1, e'(0) = 0) fitted by least squares "
        "(scipy, 7 starting points) to the printed e and e' of that joint together (8 values), and to each column "
        "alone (4 values for 3 parameters: a weak test, which a single column may pass by chance)."
    )
    s.table(
        "Best fits of the joint's parameters to the printed numerical columns (max residual)",
        ["method column", "joint 1: e1 and x2", "e1 alone, x2 alone", "joint 2: e3 and x4", "e3 alone, x4 alone"],
        rows,
    )
    s.text(
        f"No parameters make a joint's two printed columns an exact solution: the best joint fit misses by "
        f"{joint_best:.2e}. A single column alone comes as close as {single_best[0]:.1e} ({single_best[1]}), "
        "but with parameters that do not fit its joint's other column; e and e' of one joint come from one set. "
        "With 3 parameters for 4 values a single column leaves one degree of freedom, so a close fit alone is "
        "no evidence."
    )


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
    rk6_section(rep.section("RK-sixth order as printed (section 2)"))
    stability_section(rep.section("Stability (section 3, eqs. 3.3-3.5)"), data)
    conditions_section(rep.section("The order conditions of the limiting formula (4.2)-(4.22)"))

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

    search_section(rep.section("What could have produced the printed numerical columns"), data["value"])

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
    nonlinear_arm_section(rep.section("The nonlinear 2-link arm (5.2)-(5.5)"))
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
