"""Ponalagusamy & Senthilkumar (2009), RK6 and stability: the tables, the stability polynomials and intervals,
the stability regions (figures 1-3)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..analysis import plot_stability_regions, stability_interval, stability_polynomial
from ..methods import method
from ._common import READINGS, closed_form_table, identification_section, new_figure, parameter_table
from ._stability import poly_eval, polynomial_table, real_interval_of, update_paragraph
from .data import load
from .report import Figure, Report, Section
from .senthilkumar2008 import TABLE_H, add_tables

METHODS_2009 = (("RKAM", "RK4"), ("RK-Butcher", "RK-Butcher"), ("RK6", "RK6"))

#: The 2009 paper's own evidence for reading joint 2's parameters squared: eq. (5) prints them plain, but its
#: exact solution (6) has e3's exponents -0.113404416 and -0.016916839, the roots of s^2 + A21^2 s + A20^2
#: (with A21 and A20 plain the roots are complex), and the constant 4.874215508 = B20^2 / A20^2.
READINGS_2009 = READINGS | {
    "A20": "enters squared: the exponents of e3 in the exact solution (6), -0.113404416 and -0.016916839, are the "
    "roots of s^2 + A21^2 s + A20^2 (with A21, A20 as printed they are complex): 0.0438^2",
    "A21": "enters squared (the exponents of (6)): 0.3610^2",
    "B20": "enters squared: (6)'s constant 4.874215508 = B20^2 / A20^2: 0.0967^2",
}


def polynomial_region_figure(coeffs: list[Fraction], label: str, title: str, lo: float = -5.0) -> Figure:
    fig = new_figure(6.0, 5.0)
    ax = fig.subplots()
    x = np.linspace(lo, 1.5, 500)
    y = np.linspace(-4.0, 4.0, 500)
    X, Y = np.meshgrid(x, y)
    Z = X + 1j * Y
    R = np.zeros_like(Z)
    for k, c in enumerate(coeffs):
        R = R + float(c) * Z**k
    mask = (np.abs(R) <= 1.0).astype(float)
    ax.contourf(X, Y, mask, levels=[0.5, 1.5], colors=["#d62728"], alpha=0.15)
    ax.contour(X, Y, mask, levels=[0.5], colors=["#d62728"])
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("Re(λh)")
    ax.set_ylabel("Im(λh)")
    ax.set_title(title)
    ax.text(lo + 0.2, 3.5, label, fontsize="small")
    return fig


def regions_figure(methods: list[str], title: str) -> Figure:
    fig = new_figure(6.4, 5.6)
    ax = fig.subplots()
    plot_stability_regions(methods, ax)
    ax.set_title(title)
    return fig


#: A second 6-stage fifth-order method, to show that the z^6 coefficient tells the members apart.
OTHER_SIXTH_STAGE = "CashKarp"


def butcher_tableau_section(s: Section) -> None:
    """Which RK-Butcher rkarm uses, and the evidence: the z^6 coefficient b.A^5.e of a 6-stage fifth-order
    method differs between members of the family, and only the shipped one gives the printed (13)'s 1/640."""
    m = method("RK-Butcher")
    other = method(OTHER_SIXTH_STAGE)
    s.text(
        "None of the four papers prints the coefficients of its RK-Butcher (the 2008 and 2009 papers name it "
        "'RK-Butcher' or 'RK-fifth order'). rkarm uses Butcher's 6-stage fifth-order method "
        f"(`methods/butcher5.toml`; source: {m.source}). The evidence for this member of the family: the "
        "coefficient of z^6 in the stability polynomial of a 6-stage method is b.A^5.e, which differs between "
        f"fifth-order members (computed: {stability_polynomial(m)[6]} for this one, "
        f"{stability_polynomial(other)[6]} for {other.name}), and the 2009 paper's (13) and the 2008 paper's "
        "(3.5) print 1/640."
    )
    rows = [
        [str(ci), *(str(x) for x in row[:i]), *([""] * (m.stages - i))]
        for i, (ci, row) in enumerate(zip(m.c, m.A, strict=True))
    ]
    rows.append(["b", *(str(x) for x in m.b)])
    s.table(
        f"RK-Butcher as rkarm uses it (computed order {m.order})",
        ["c", *(f"a_i{j + 1}" for j in range(m.stages))],
        rows,
    )


def build() -> Report:
    data = load("2009")
    rep = Report(
        "ponalagusamy2009",
        "Ponalagusamy & Senthilkumar 2009: investigation on numerical solution for a robot arm problem",
        f"{data['paper']['citation']}. Reproduced by `rkarm reproduce 2009`. Printed values: "
        "`python/rkarm/reproduce/data/ponalagusamy2009.toml`. Every computed number is computed by rkarm when "
        "this report is built.",
    )
    s = rep.section("Model, parameters and exact solution")
    s.text("The same reduced arm as the 2008 paper (eq. 5), with the same readings (docs/errata.md).")
    parameter_table(s, data["parameter"], "eq. (5)", why=READINGS_2009)
    closed_form_table(s, data["exact"], "Eq. (6)")

    s = rep.section("Tables 1-4 (computed; the transcription holds no printed tables)")
    s.text(
        "The paper's section 5 refers to Tables 1-4 for RKAM, RK-Butcher and RK6, but the transcription does not "
        f"contain them, so there is nothing printed to put beside the computed columns. Step h = {TABLE_H:g}, as "
        "for the 2008 report; errors are numerical - exact."
    )
    add_tables(s, METHODS_2009, TABLE_H, None, "[2009]")

    butcher_tableau_section(rep.section("The RK-Butcher tableau (printed in none of the papers)"))

    s = rep.section("Stability polynomials (eqs. 11-15)")
    s.text(update_paragraph(data["stability_update"][0], "(12)"))
    polynomial_table(s, data["polynomial"])

    s = rep.section("Real-axis stability intervals")
    rows = []
    for iv in data["interval"]:
        lo, _ = stability_interval(iv["method"])
        r = abs(poly_eval(stability_polynomial(iv["method"]), iv["value"]))
        rows.append(
            [
                iv["method"],
                iv["reading"],
                f"({iv['printed']}, 0)",
                f"({lo:.10f}, 0)",
                f"{r:.4f}",
                "inside" if r <= 1 else "outside",
            ]
        )
    s.table(
        "Printed (section 4) against computed (rkarm.analysis.stability_interval: the real root of R(x)^2 = 1)",
        ["method", "printed as", "printed interval", "computed", "abs(R(printed end))", "printed end lies"],
        rows,
    )
    rk6 = stability_interval("RK6")[0]
    s.text(
        f"RK6 (not printed): ({rk6:.10f}, 0). The paper's 'wrong' ranges attributed to others are its 'corrected' "
        "ones with the methods swapped; neither pair matches: RKAM's end is -2.7853 (not -2.780) and RK-Butcher's "
        "-3.3865 (not -3.463, which lies outside its region)."
    )

    s = rep.section("Stability regions (figures 1-3)")
    q2 = next(p for p in data["polynomial"] if p["label"] == "Q2")
    q2c = [Fraction(c) for c in q2["coefficients"]]
    s.figure(
        "fig1_uncorrected_Q2",
        polynomial_region_figure(
            q2c, "R(z) = Q2, eq. (14), truncated as printed", "Fig. 1 (redrawn): region of the printed Q2"
        ),
        f"Figure 1 of the paper ('uncorrected', attributed to Murugesan et al.): redrawn here as the region of the "
        f"printed Q2 truncated after z^5 (real interval end {real_interval_of(q2c):.4f}); the original drawing is "
        "not in the transcription.",
    )
    s.figure(
        "fig2_rkam", regions_figure(["RK4"], "Fig. 2: RKAM (RK4)"), "Figure 2: the stability region of RKAM (computed)"
    )
    s.figure(
        "fig3_rk_butcher",
        regions_figure(["RK-Butcher"], "Fig. 3: RK-Butcher"),
        "Figure 3: the stability region of RK-Butcher (computed)",
    )
    s.figure(
        "regions_all",
        regions_figure(["RK4", "RK-Butcher", "RK6"], "RKAM, RK-Butcher, RK6"),
        "The three methods together (RK6 has no figure in the paper)",
    )
    identification_section(rep.section("The reduced model, examined by identification"))
    return rep
