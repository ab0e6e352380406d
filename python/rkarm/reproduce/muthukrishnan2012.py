"""Muthukrishnan, Subbulakshmi & Sekar (2012), RKCeM: tables 1-2 at h = 0.01 for t = 0 ... 5, and RKCeM
against the other nonlinear means and RKAM."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..models import LinearArm
from ._common import (
    closed_form_table,
    convergence_figures,
    model_quantities,
    new_figure,
    observed_order,
    parameter_table,
    run_reduced,
    sci,
    solve_reduced,
)
from .data import load
from .report import Figure, Report, Section
from .search import search, search_table

MEANS = ("RKAM-mean", "RKCeM", "RKCoM", "RKGM", "RKHeM", "RKHM", "RKRMS")
TIMES_2012 = tuple(0.5 * k for k in range(11))
#: The set points q1d, q2d (eq. 3.6): q1 = e1 + q1d, q2 = e3 + q2d (eq. 3.9).
SET_POINTS = (1.0, 1.0)
#: Why rkarm's reading differs from a printed number of section 3's Example (docs/errata.md).
READINGS_2012 = {
    "A20": "enters squared (eq. 3.2 writes A_0^2 for joint 2): 0.0438^2, as the matrix of (3.4) prints it",
    "A21": "enters squared (eq. 3.2): 0.3610^2, as the matrix prints it",
    "B20": "enters squared (eq. 3.2): 0.0967^2, as the matrix prints it",
}


def model_quantities_2012(arm: LinearArm) -> dict[str, float]:
    """rkarm's values of the quantities the paper prints for the model: LinearArm's parameters, torques and
    e(0), the set points and q(0) = e(0) + q_d (the angles and, for q1'(0), q2'(0), the rates e2(0), e4(0))."""
    q = model_quantities(arm)
    q1d, q2d = SET_POINTS
    q |= {"q1d": q1d, "q2d": q2d, "q1(0)": q["e1(0)"] + q1d, "q2(0)": q["e3(0)"] + q2d}
    q |= {"q1'(0)": q["e2(0)"], "q2'(0)": q["e4(0)"]}
    return q


def mean_fallbacks(m: str, h: float, steps: int, arm: LinearArm | None = None) -> int:
    """The pairs of slopes where the mean of method ``m`` was undefined (a product < 0, so rkarm took the
    arithmetic mean) in the first ``steps`` steps of size ``h`` on the reduced arm."""
    return int(solve_reduced(m, h, (0.0, steps * h), arm).extra["mean_fallbacks"])


def first_fallback_step(m: str, h: float, steps: int) -> int | None:
    """The number k (1-based) of the first step with a fallback among the first ``steps``, by bisection on
    the count of the runs of k steps (the run of k steps is the first k steps of any longer run); None if none."""
    if mean_fallbacks(m, h, steps) == 0:
        return None
    lo, hi = 0, steps  # no fallback in lo steps, one in hi steps
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if mean_fallbacks(m, h, mid) else (mid, hi)
    return hi


def computed_columns(h: float) -> dict[str, np.ndarray]:
    """q1 = e1 + 1 and q2 = e3 + 1 (eq. 3.9): exact (closed form), RKCeM, RKCeM - exact (signed) and its
    magnitude at TIMES_2012 (each of shape (2, len(TIMES_2012)))."""
    arm = LinearArm.paper()
    ex = arm.exact(np.asarray(TIMES_2012))
    y = run_reduced("RKCeM", h, TIMES_2012, arm)
    return {
        "exact": np.stack([ex[0] + SET_POINTS[0], ex[2] + SET_POINTS[1]]),
        "RKCeM": np.stack([y[0] + SET_POINTS[0], y[2] + SET_POINTS[1]]),
        "signed": np.stack([y[0] - ex[0], y[2] - ex[2]]),
        "error": np.abs(np.stack([y[0] - ex[0], y[2] - ex[2]])),
    }


#: The states of Figures 1-2 (eq. 3.9): (label, index into e = (e1, e2, e3, e4), set point added).
FIGURE_STATES = (("q1", 0, SET_POINTS[0]), ("q1'", 1, 0.0), ("q2", 2, SET_POINTS[1]), ("q2'", 3, 0.0))


def solution_figures(h: float, printed: list[dict[str, Any]]) -> tuple[Figure, Figure]:
    """Figures 1-2 of the paper, redrawn: the exact (closed form) and RKCeM solutions of q1, q1', q2, q2' on
    [0, 5] at every step of size ``h``, and |RKCeM - exact|; the printed Table 1 solutions and Table 2 errors
    (q1, q2 at t = 0, 0.5, ..., 5) as markers."""
    arm = LinearArm.paper()
    t = np.linspace(0.0, TIMES_2012[-1], round(TIMES_2012[-1] / h) + 1)
    ex, y = arm.exact(t), run_reduced("RKCeM", h, tuple(t), arm)
    look = {(v["table"], v["t"], v["column"]): v["value"] for v in printed}
    f1, f2 = new_figure(9.0, 6.0), new_figure(9.0, 6.0)
    for fig, kind in ((f1, "solution"), (f2, "error")):
        axes = fig.subplots(2, 2, sharex=True).ravel()
        for ax, (label, k, offset) in zip(axes, FIGURE_STATES, strict=True):
            if kind == "solution":
                ax.plot(t, ex[k] + offset, color="0.2", lw=2.2, label="exact")
                ax.plot(t, y[k] + offset, color="#d62728", lw=1.0, ls="--", label="RKCeM")
                if "'" not in label:
                    ax.plot(TIMES_2012, [look[(1, tt, label)] for tt in TIMES_2012], "o", mfc="none", color="#1f77b4",
                            label="printed (Table 1)")  # fmt: skip
            else:
                err = np.abs(y[k] - ex[k])
                ax.semilogy(t[1:], np.maximum(err[1:], 1e-18), color="#d62728", lw=1.0, label="|RKCeM - exact|")
                if "'" not in label:
                    ax.semilogy(TIMES_2012[1:], [look[(2, tt, label)] for tt in TIMES_2012[1:]], "o", mfc="none",
                                color="#1f77b4", label="printed (Table 2)")  # fmt: skip
            ax.set_title(label)
            ax.grid(alpha=0.3)
        for ax in axes[2:]:
            ax.set_xlabel("t")
        axes[0].legend(fontsize="small")
    return f1, f2


#: The steps the search tries for the 2012 tables (each reaches t = 0.5, 1, ..., 5).
SEARCH_H = (0.5, 0.25, 0.1, 0.05, 0.02, 0.01, 0.005)


def printed_columns(values: list[dict[str, Any]]) -> dict[str, tuple[int, list[float]]]:
    """The printed RKCeM columns q1, q2 of Table 1 for :func:`rkarm.reproduce.search.search`, as the states they
    print, e = q - q_d (eq. 3.9, each joint's set point): label -> (state index, e at TIMES_2012)."""
    look = {(v["table"], v["t"], v["column"]): v["value"] for v in values}
    joints = (("q1", 0, SET_POINTS[0]), ("q2", 2, SET_POINTS[1]))
    return {f"Table 1, RKCeM {q}": (k, [look[(1, t, q)] - qd for t in TIMES_2012]) for q, k, qd in joints}


def search_section(s: Section, values: list[dict[str, Any]]) -> None:
    """What could have produced the printed q1, q2 columns of RKCeM (rkarm.reproduce.search)."""
    s.text(
        "The printed RKCeM columns have the magnitude of rkarm's RKCeM errors but not their digits. Which method, "
        "step and reading of the model does reproduce them (as e = q - q_d)?"
    )
    search_table(s, search(printed_columns(values), TIMES_2012, SEARCH_H), SEARCH_H, "9 decimals")


def build() -> Report:
    data = load("2012")
    h = float(data["paper"]["h"])
    rep = Report(
        "muthukrishnan2012",
        "Muthukrishnan, Subbulakshmi & Sekar 2012: the robot arm with RK based on the centroidal mean (RKCeM)",
        f"{data['paper']['citation']}. Reproduced by `rkarm reproduce 2012`. Printed values: "
        "`python/rkarm/reproduce/data/muthukrishnan2012.toml`. Every computed number is computed by rkarm when "
        "this report is built.",
    )
    s = rep.section("Model and exact solution")
    s.text(
        "The reduced linear 2-link arm (eq. 3.2: joint 2 with the squares of its parameters) as `LinearArm.paper()` "
        "holds it: A10 = 0.1730, A11 = -0.2140, B10 = 0.0265 and, for joint 2, the squares 0.00191844, 0.130321, "
        "0.00935089 that the matrices of (3.4) print; T1 = T2 = 1; e(0) = (-1, 0, -1, 0) from q(0) = 0, "
        "q'(0) = 0 and q_d = 1 (eq. 3.6). [2012] prints B10 = 0.0265, the value rkarm uses for all three papers "
        "([2008], [2009] print 0.00265; docs/errata.md, 'The reduced 2-link arm'). The matrices A and B of (3.4) "
        "hold -A_1 and -A_0, so their entries are compared with the negated parameters ('-A11'). The "
        "transcription drops the dots of the rates in (3.6) and in 'x_1(0) = 0, x_3(0) = 0'."
    )
    parameter_table(s, data["parameter"], "section 3 and eqs. (3.4), (3.6)", model_quantities_2012(LinearArm.paper()),
                    READINGS_2012)  # fmt: skip
    closed_form_table(s, data["exact"], "Eq. (3.8)")
    s.text(
        "Not compared (as transcribed; docs/errata.md): (3.8) prints x2 with the term 0.107 e^{0.107t}[...] twice "
        "and a constant '+ 3.80', and x4 as -0.116795962 e^{-0.016916839 t} alone, where x4 = e3' is "
        "-0.116795962 e^{r1 t} + 0.116795962 e^{r2 t} ([2008], [2009]); its rate -0.11340416 is the root "
        "-0.1134041603 rounded, where [2008] and [2009] print -0.113404416."
    )

    s = rep.section("Tables 1-2")
    s.text(
        f"The reduced arm with the parameters as [2012] prints them (B10 = 0.0265; joint 2 squared: 0.130321, "
        f"0.00191844, 0.00935089); q1 = e1 + 1, q2 = e3 + 1 (eq. 3.9). RKCeM at the paper's h = {h:g} "
        "('the step-size h = 0.01'), with the coefficients rkarm derives for the centroidal mean (the paper prints "
        "none; docs/nonlinear-means.md). 'diff' = computed - printed."
    )
    cols = computed_columns(h)
    look = {(v["table"], v["t"], v["column"]): v for v in data["value"]}
    rows = []
    for j, t in enumerate(TIMES_2012):
        row = [f"{t:.2f}"]
        for kind, pcol in (("exact", "ex-q1"), ("exact", "ex-q2"), ("RKCeM", "q1"), ("RKCeM", "q2")):
            joint = int(pcol[-1]) - 1
            c = float(cols[kind][joint, j])
            p = look[(1, t, pcol)]
            row += [f"{c:.9f}", p["printed"], sci(c - p["value"])]
        rows.append(row)
    head = ["t"]
    for name in ("exact q1", "exact q2", "RKCeM q1", "RKCeM q2"):
        head += [name, "printed", "diff"]
    s.table(f"Table 1: solution, h = {h:g}", head, rows)
    rows, same, opposite = [], [], 0
    for j, t in enumerate(TIMES_2012):
        row = [f"{t:.2f}"]
        for joint in (0, 1):
            q = f"q{joint + 1}"
            c = float(cols["signed"][joint, j])
            signed_print = look[(1, t, q)]["value"] - look[(1, t, f"ex-{q}")]["value"]
            row += [sci(c), look[(2, t, q)]["printed"], sci(signed_print)]
            if c * signed_print > 0:
                same.append(f"{q} at t = {t:g}")
            opposite += c * signed_print < 0
        rows.append(row)
    head = ["t", "q1: RKCeM - exact", "printed (Table 2)", "printed q1 - ex-q1 (Table 1)"]
    head += ["q2: RKCeM - exact", "printed (Table 2)", "printed q2 - ex-q2 (Table 1)"]
    s.table(f"Table 2: error RKCeM - exact with its sign, h = {h:g}", head, rows)
    s.text(
        "The paper's Table 2 prints magnitudes; its Table 1 gives the signs (q - ex-q, to the printed digits). "
        f"With them, rkarm's error and the paper's have opposite signs at {opposite} of the times and the same "
        f"sign at {len(same)}" + (f" ({', '.join(same)})" if same else "") + " (both nonzero)."
    )
    exact_diff = max(
        abs(float(cols["exact"][v["joint"] - 1, TIMES_2012.index(v["t"])]) - v["value"])
        for v in data["value"]
        if v["kind"] == "exact"
    )
    pe1 = max(v["value"] for v in data["value"] if v["table"] == 2 and v["joint"] == 1)
    s.text(
        f"The exact columns agree with the printed ones to the printed digits (largest difference "
        f"{exact_diff:.1e}). "
        f"The largest RKCeM error in q1 is {float(cols['error'][0].max()):.2e} computed against {pe1:.2e} printed: "
        "the same magnitude (that of a second-order method at h = 0.01), not the same digits; the paper's "
        "coefficients are not printed, so the factor cannot be traced."
    )

    search_section(rep.section("What could have produced the printed RKCeM columns"), data["value"])

    s = rep.section("Figures 1-2: the solutions and the errors against t")
    f1, f2 = solution_figures(h, data["value"])
    s.text(
        f"The paper's Figures 1 and 2 show 'the exact and discrete solutions and the absolute error between them' "
        f"for q1, q1', q2, q2' (printed 'q1, q1, q2 and q2', the primes lost); the transcription only refers to "
        f"them, so they are redrawn from rkarm's runs "
        f"(RKCeM at h = {h:g}, every step; exact = the closed form), with the printed Table 1-2 values of q1 and "
        "q2 as markers. The paper prints no values of q1', q2'."
    )
    s.figure("fig1_solutions", f1, f"Figure 1 (redrawn): exact and RKCeM solutions, h = {h:g}")
    s.figure("fig2_errors", f2, f"Figure 2 (redrawn): |RKCeM - exact| against t, h = {h:g}, printed Table 2 as markers")

    s = rep.section("RKCeM against the other means and RKAM")
    rows = []
    arm = LinearArm.paper()
    for name in ("RK4", *MEANS):
        y = run_reduced(name, h, (0.0, 5.0), arm)[:, -1]
        rows.append([name, sci(float(np.max(np.abs(y - arm.exact(5.0)))))])
    hs = tuple(0.2 / 2**k for k in range(6))
    f1, f2, errs = convergence_figures(["RK4", *MEANS], hs, 5.0, "Reduced arm, t = 5")
    for r in rows:
        r.append(f"{observed_order(hs, errs[r[0]]):.2f}")
    s.table(
        f"Max error over the four states at t = 5 (h = {h:g}) and the order observed over h = 0.2 ... 0.00625",
        ["method", "error at t = 5", "observed order"],
        rows,
    )
    s.figure("means_error_vs_h", f1, "Error at t = 5 against h: the nonlinear means are second order on this system")
    s.figure("means_error_vs_cost", f2, "Error at t = 5 against the number of evaluations")
    s.text(
        "The means other than the arithmetic one ('RKAM-mean', which is RK4 itself) are fourth order for scalar "
        "autonomous equations only; on a system like the arm they are second order (docs/nonlinear-means.md), so "
        "RKCeM is far less accurate than RKAM at the same h, contrary to the 'fourth order' of the paper's title."
    )
    steps = round(5.0 / h)
    count, first = mean_fallbacks("RKCeM", h, steps), first_fallback_step("RKCeM", h, steps)
    where = "" if first is None else f", in step {first} (t = {(first - 1) * h:.2f} ... {first * h:.2f})"
    s.text(
        "A nonlinear mean of two slopes is undefined where they have opposite signs; rkarm then takes the "
        "arithmetic mean for that pair and counts it (`OdeResult.extra['mean_fallbacks']`). The zero rates "
        "e2(0) = e4(0) = 0 at the start are no such case: a mean of a zero and a nonzero slope is defined "
        f"(docs/nonlinear-means.md), and the first step has {mean_fallbacks('RKCeM', h, 1)} fallbacks. Counted at "
        f"h = {h:g} on [0, 5]: {count} pair{'s' if count != 1 else ''}{where}, where e2' changes sign."
    )
    return rep
