"""The stability polynomials of the reports: printed (exact fractions from the data files) against computed
(:func:`rkarm.analysis.stability_polynomial`), and an interval finder independent of rkarm's exact routine."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from ..analysis import stability_polynomial
from .report import Section


def poly_text(coeffs: list[Fraction]) -> str:
    terms = []
    for k, c in enumerate(coeffs):
        if c == 0:
            continue
        z = "" if k == 0 else ("z" if k == 1 else f"z^{k}")
        mag = abs(c)
        if mag.denominator == 1:
            term = (str(mag) if mag != 1 or not z else "") + ("·" if mag != 1 and z else "") + z
        else:
            term = (
                ("" if mag.numerator == 1 and z else f"{mag.numerator}" + ("·" if z else ""))
                + z
                + f"/{mag.denominator}"
            )
        terms.append(("- " if c < 0 else "+ ") + term)
    s = " ".join(terms)
    return s[2:] if s.startswith("+ ") else s


def poly_eval(coeffs: list[Fraction], z: complex | float) -> complex:
    return complex(sum(complex(float(c)) * z**k for k, c in enumerate(coeffs)))


def implied_order(coeffs: list[Fraction]) -> int:
    """The largest p with R(z) = e^z + O(z^(p+1)) for these coefficients: the order a method can have at most."""
    p = -1
    fact = Fraction(1)
    for k, c in enumerate(coeffs):
        if k > 0:
            fact *= k
        if c != Fraction(1) / fact:
            break
        p = k
    return p


def real_interval_of(coeffs: list[Fraction]) -> float:
    """The first x < 0 with |P(x)| > 1 (scan at 1e-4, then bisection): independent of rkarm's exact routine."""
    x = -1e-6
    while abs(poly_eval(coeffs, x)) <= 1.0 and x > -20:
        x -= 1e-4
    a, b = x + 1e-4, x
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if abs(poly_eval(coeffs, m)) <= 1.0 else (a, m)
    return 0.5 * (a + b)


def polynomial_table(s: Section, polynomials: list[dict[str, Any]]) -> None:
    """A table of printed polynomials (data-file entries: label, where, method, coefficients, truncated)
    against rkarm's, with a verdict; a "Q2" entry (the 2009 paper's "in-correct" one) also gets its implied
    order."""
    rows = []
    for p in polynomials:
        printed = [Fraction(c) for c in p["coefficients"]]
        computed = stability_polynomial(p["method"])
        n = len(printed)
        same = computed[:n] == printed and (p.get("truncated", False) or len(computed) == n)
        first_diff = next((k for k in range(n) if k >= len(computed) or computed[k] != printed[k]), None)
        verdict = (
            "agrees (exact)"
            if same
            else f"differs from z^{first_diff}: printed {printed[first_diff]}, computed {computed[first_diff]}"
            if first_diff is not None
            else "differs"
        )
        if p["label"] == "Q2":
            p_max = implied_order(printed)
            verdict += f"; R = e^z + O(z^{p_max + 1}) only, so no method of order > {p_max} has it"
        rows.append(
            [
                f"{p['label']} {p['where']}",
                p["method"],
                poly_text(printed) + (" + O(z^6)" if p.get("truncated") else ""),
                poly_text(computed),
                verdict,
            ]
        )
    s.table(
        "Printed against computed (rkarm.analysis.stability_polynomial, exact fractions)",
        ["printed", "method", "printed R(z)", "computed R(z)", "verdict"],
        rows,
    )


def update_paragraph(upd: dict[str, Any], polynomial_where: str) -> str:
    """The printed update y_(n+1) = y_n + (h lambda y_n / divisor) P(z) (a data file's ``stability_update``)
    read as printed against the polynomial the paper prints next (``polynomial_where``) and rkarm's."""
    bracket = [Fraction(c) for c in upd["bracket"]]
    divisor = Fraction(upd["divisor"])
    literal = [Fraction(1), *(c / divisor for c in bracket)]  # (y_n + z y_n P(z)/2160) / y_n
    as_quotient = [c / divisor for c in bracket]  # y_n P(z)/2160
    computed = stability_polynomial(upd["method"])
    return (
        f"The paper derives the stability polynomial of {upd['method']} from its stages and prints the update "
        f"{upd['where']} as y_(n+1) = y_n + (h lambda y_n / {divisor}) P(z) with P(z) = {poly_text(bracket)}. "
        f"Read as printed, y_(n+1)/y_n = 1 + z P(z)/{divisor} = {poly_text(literal)}, which agrees with e^z only "
        f"to order {implied_order(literal)} and contradicts the paper's own {polynomial_where}. What "
        f"{polynomial_where} follows from is y_(n+1) = y_n P(z)/{divisor} = y_n ({poly_text(as_quotient)}), with "
        "neither the 'y_n +' nor the 'h lambda' of the print"
        + (
            f" - and that is rkarm's computed polynomial of {upd['method']}, exactly."
            if as_quotient == computed
            else "."
        )
    )
