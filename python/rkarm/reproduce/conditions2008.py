"""The 2008 paper's order conditions (4.2)-(4.22) of its 8-stage limiting formula (4.1), transcribed with
their printed index ranges and evaluated in exact rational arithmetic.

The paper numbers the stages 1, 3, 4, ..., 8 (its stage 2 is the second derivative y'' = f_t + f_y f, which
enters only through alpha_i and beta2); rkarm's limiting-formula files number the same stages 0, 1, ..., 6. A
coefficient a_ij of an explicit method is 0 for j >= i, so a printed upper bound beyond i - 1 adds only zeros.

Two conditions cannot be read as printed:

- (4.15) prints ``sum_i b_i sum_j a_ij sum_k a_ij c_k^2``, with a_ij twice; the tree of weight 1/60 is
  ``b a a c^2``, i.e. ``a_jk`` inside;
- (4.21) prints ``... sum_l a_kl c_k^3``, with the power on the outer index; the tree of weight 1/840 is
  ``b a a a c^3``, i.e. ``c_l^3``.

:func:`printed_conditions` returns, for each equation, the residual of the literal transcription and (where it
differs) of the reading, so the report shows both.

Source: S. Senthilkumar, J. KSCAM 12(2), 2008, section 4.1.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from ..errors import InvalidArgumentError
from ..methods import Method

__all__ = ["PaperCoefficients", "PrintedCondition", "paper_coefficients", "printed_conditions"]

#: The paper's stage numbers (stage 2 is y'').
STAGES = (1, 3, 4, 5, 6, 7, 8)


@dataclass(frozen=True)
class PaperCoefficients:
    """An 8-stage limiting formula in the paper's numbering: ``a[i][j]``, ``c[i]``, ``alpha[i]``, ``b[i]`` for
    i, j in (1, 3, ..., 8), and ``beta2``."""

    a: dict[int, dict[int, Fraction]]
    c: dict[int, Fraction]
    alpha: dict[int, Fraction]
    b: dict[int, Fraction]
    beta2: Fraction

    def A(self, i: int, j: int) -> Fraction:
        """a_ij, 0 where the explicit method has none (j >= i)."""
        return self.a[i].get(j, Fraction(0))


def paper_coefficients(m: Method) -> PaperCoefficients:
    """``m`` (a limiting formula of 7 f-stages and one y'', as LF7) in the paper's numbering."""
    if m.family != "limiting" or len(m.c) != len(STAGES) or m.beta2 is None:
        raise InvalidArgumentError(
            f"method: the 2008 paper's form (4.1) has 7 f-stages and one y'', got {m.name} "
            f"({m.family}, {len(m.c)} f-stages)"
        )
    a = {p: {STAGES[j]: m.A[r][j] for j in range(r)} for r, p in enumerate(STAGES)}
    return PaperCoefficients(
        a=a,
        c={p: m.c[r] for r, p in enumerate(STAGES)},
        alpha={p: m.alpha[r] for r, p in enumerate(STAGES)},
        b={p: m.b[r] for r, p in enumerate(STAGES)},
        beta2=m.beta2,
    )


def _r(lo: int, hi: int) -> range:
    """The paper's sum from lo to hi (inclusive)."""
    return range(lo, hi + 1)


Residual = Callable[[PaperCoefficients], Fraction]


@dataclass(frozen=True)
class PrintedCondition:
    """One printed equation: where, its form as printed, the residual (left - right) as printed and, where it
    cannot be read as printed, the residual of rkarm's reading."""

    where: str
    printed: str
    literal: Residual
    reading: Residual | None = None
    note: str = ""


def _row_sums(p: PaperCoefficients) -> Fraction:
    # (4.5): a31 = c3 and a_i1 + sum_{j=3}^{i-1} a_ij = c_i; the largest defect
    defects = [p.A(3, 1) - p.c[3]]
    defects += [p.A(i, 1) + sum(p.A(i, j) for j in _r(3, i - 1)) - p.c[i] for i in _r(4, 8)]
    return max(defects, key=abs)


def _c2(stages: range | tuple[int, ...]) -> Residual:
    def res(p: PaperCoefficients) -> Fraction:
        d = [sum(p.A(i, j) * p.c[j] for j in _r(3, i - 1)) + p.alpha[i] - p.c[i] ** 2 / 2 for i in stages]
        return max(d, key=abs)

    return res


def _c3(stages: range | tuple[int, ...]) -> Residual:
    def res(p: PaperCoefficients) -> Fraction:
        d = [sum(p.A(i, j) * p.c[j] ** 2 for j in _r(3, i - 1)) - p.c[i] ** 3 / 3 for i in stages]
        return max(d, key=abs)

    return res


def _b_a(p: PaperCoefficients) -> Fraction:
    # (4.6): sum_{i=j+1}^8 b_i a_ij = b_j (1 - c_j), printed "i = 4, ..., 7" (the free index is j)
    d = [sum(p.b[i] * p.A(i, j) for i in _r(j + 1, 8)) - p.b[j] * (1 - p.c[j]) for j in _r(4, 7)]
    return max(d, key=abs)


def _bc(power: int, lo: int) -> Callable[[PaperCoefficients], Fraction]:
    return lambda p: sum((p.b[i] * p.c[i] ** power for i in _r(lo, 8)), Fraction(0))


def _b_a_c(power: int) -> Callable[[PaperCoefficients], Fraction]:
    # sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j^power
    return lambda p: sum((p.b[i] * p.A(i, j) * p.c[j] ** power for i in _r(5, 8) for j in _r(4, i - 1)), Fraction(0))


def _b_a_a_c(power: int, k_hi: Callable[[int, int], int]) -> Callable[[PaperCoefficients], Fraction]:
    # sum_{i=6}^8 b_i sum_{j=5}^{i-1} a_ij sum_{k=4}^{k_hi} a_jk c_k^power
    return lambda p: sum(
        (
            p.b[i] * p.A(i, j) * p.A(j, k) * p.c[k] ** power
            for i in _r(6, 8)
            for j in _r(5, i - 1)
            for k in _r(4, k_hi(i, j))
        ),
        Fraction(0),
    )


def _b_a_a_a_c(power: int, on_l: bool) -> Callable[[PaperCoefficients], Fraction]:
    # sum_{i=7}^8 b_i sum_{j=6}^{i-1} a_ij sum_{k=5}^{i-1} a_jk sum_{l=4}^{k-1} a_kl c_(l or k)^power
    return lambda p: sum(
        (
            p.b[i] * p.A(i, j) * p.A(j, k) * p.A(k, l) * p.c[l if on_l else k] ** power
            for i in _r(7, 8)
            for j in _r(6, i - 1)
            for k in _r(5, i - 1)
            for l in _r(4, k - 1)  # noqa: E741 (the paper's index)
        ),
        Fraction(0),
    )


def _literal_4_15(p: PaperCoefficients) -> Fraction:
    # sum_{i=6}^8 b_i sum_{j=5}^8 a_ij sum_{k=4}^{i-1} a_ij c_k^2, a_ij twice as printed
    return sum(
        (p.b[i] * p.A(i, j) * p.A(i, j) * p.c[k] ** 2 for i in _r(6, 8) for j in _r(5, 8) for k in _r(4, i - 1)),
        Fraction(0),
    )


def _minus(f: Callable[[PaperCoefficients], Fraction], rhs: Fraction) -> Residual:
    return lambda p: f(p) - rhs


def _4_7(p: PaperCoefficients) -> Fraction:
    return sum((p.b[i] * p.A(i, 3) for i in _r(4, 8)), Fraction(0))


def _4_8(p: PaperCoefficients) -> Fraction:
    return sum(
        (p.b[i] * p.A(i, j) * p.A(j, k) * p.A(k, 3) for i in _r(6, 8) for j in _r(5, i - 1) for k in _r(4, i - 1)),
        Fraction(0),
    )


def _4_9(p: PaperCoefficients) -> Fraction:
    return sum((p.b[i] * p.A(i, j) * p.c[j] * p.A(j, 3) for i in _r(5, 8) for j in _r(4, i - 1)), Fraction(0))


def _4_10(p: PaperCoefficients) -> Fraction:
    return p.b[1] + sum((p.b[i] for i in _r(4, 8)), Fraction(0)) - 1


def _4_11(p: PaperCoefficients) -> Fraction:
    return _bc(1, 4)(p) + p.beta2 - Fraction(1, 2)


def _4_22(p: PaperCoefficients) -> Fraction:
    return sum(
        (
            p.b[i] * p.A(i, j) * p.c[j] * p.A(j, k) * p.c[k] ** 3
            for i in _r(6, 8)
            for j in _r(5, i - 1)
            for k in _r(4, j - 1)
        ),
        Fraction(0),
    ) - Fraction(1, 168)


F = Fraction


def printed_conditions() -> list[PrintedCondition]:
    """The equations (4.2)-(4.22) of the 2008 paper, in its order."""
    i_minus_1 = lambda i, j: i - 1  # noqa: E731 (the printed upper bound)
    j_minus_1 = lambda i, j: j - 1  # noqa: E731
    return [
        PrintedCondition("(4.2)", "alpha3 = c3^2/2", lambda p: p.alpha[3] - p.c[3] ** 2 / 2),
        PrintedCondition(
            "(4.3)",
            "sum_{j=3}^{i-1} a_ij c_j + alpha_i = c_i^2/2, (i = 4, 5, 8)",
            _c2((4, 5, 8)),
            _c2(range(4, 9)),
            "read for every i = 4, ..., 8 (the print lists 4, 5, 8)",
        ),
        PrintedCondition(
            "(4.4)",
            "sum_{j=3}^{i-1} a_ij c_j^2 = c_i^3/3, (i = 4, 5, 8)",
            _c3((4, 5, 8)),
            _c3(range(4, 9)),
            "read for every i = 4, ..., 8 (the print lists 4, 5, 8)",
        ),
        PrintedCondition("(4.5)", "a31 = c3, a_i1 + sum_{j=3}^{i-1} a_ij = c_i, i = 4, ..., 8", _row_sums),
        PrintedCondition(
            "(4.6)",
            "sum_{i=j+1}^8 b_i a_ij = b_j (1 - c_j), i = 4, ..., 7",
            _b_a,
            note="the range is that of j (the print names i)",
        ),
        PrintedCondition("(4.7)", "sum_{i=4}^8 b_i a_i3 = 0", _4_7),
        PrintedCondition("(4.8)", "sum_{i=6}^8 b_i sum_{j=5}^{i-1} a_ij sum_{k=4}^{i-1} a_jk a_k3 = 0", _4_8),
        PrintedCondition("(4.9)", "sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j a_j3 = 0", _4_9),
        PrintedCondition("(4.10)", "b1 + sum_{i=4}^8 b_i = 1", _4_10),
        PrintedCondition("(4.11)", "sum_{i=4}^8 b_i c_i + beta2 = 1/2", _4_11),
        PrintedCondition("(4.12)", "sum_{i=4}^8 b_i c_i^2 = 1/3", _minus(_bc(2, 4), F(1, 3))),
        PrintedCondition("(4.13)", "sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j^2 = 1/12", _minus(_b_a_c(2), F(1, 12))),
        PrintedCondition("(4.14)", "sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j^3 = 1/20", _minus(_b_a_c(3), F(1, 20))),
        PrintedCondition(
            "(4.15)",
            "sum_{i=6}^8 b_i sum_{j=5}^8 a_ij sum_{k=4}^{i-1} a_ij c_k^2 = 1/60",
            _minus(_literal_4_15, F(1, 60)),
            _minus(_b_a_a_c(2, j_minus_1), F(1, 60)),
            "read as b_i a_ij a_jk c_k^2 (the print repeats a_ij)",
        ),
        PrintedCondition("(4.16)", "sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j^4 = 1/30", _minus(_b_a_c(4), F(1, 30))),
        PrintedCondition(
            "(4.17)",
            "sum_{i=6}^8 b_i sum_{j=5}^{i-1} a_ij sum_{k=4}^{i-1} a_jk c_k^3 = 1/120",
            _minus(_b_a_a_c(3, i_minus_1), F(1, 120)),
        ),
        PrintedCondition(
            "(4.18)",
            "sum_{i=7}^8 b_i sum_{j=6}^{i-1} a_ij sum_{k=5}^{i-1} a_jk sum_{l=4}^{k-1} a_kl c_l^2 = 1/360",
            _minus(_b_a_a_a_c(2, on_l=True), F(1, 360)),
        ),
        PrintedCondition("(4.19)", "sum_{i=5}^8 b_i sum_{j=4}^{i-1} a_ij c_j^5 = 1/42", _minus(_b_a_c(5), F(1, 42))),
        PrintedCondition(
            "(4.20)",
            "sum_{i=6}^8 b_i sum_{j=5}^{i-1} a_ij sum_{k=4}^{i-1} a_jk c_k^4 = 1/210",
            _minus(_b_a_a_c(4, i_minus_1), F(1, 210)),
        ),
        PrintedCondition(
            "(4.21)",
            "sum_{i=7}^8 b_i sum_{j=6}^{i-1} a_ij sum_{k=5}^{i-1} a_jk sum_{l=4}^{k-1} a_kl c_k^3 = 1/840",
            _minus(_b_a_a_a_c(3, on_l=False), F(1, 840)),
            _minus(_b_a_a_a_c(3, on_l=True), F(1, 840)),
            "read with c_l^3 (the print puts the power on c_k)",
        ),
        PrintedCondition(
            "(4.22)", "sum_{i=6}^8 b_i sum_{j=5}^{i-1} a_ij c_j sum_{k=4}^{j-1} a_jk c_k^3 = 1/168", _4_22
        ),
    ]
