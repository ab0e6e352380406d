"""A second, deliberately simple implementation of the order conditions.

It shares no code with the Rust core: rooted trees are generated as nested
sorted tuples (a tree is the sorted tuple of its children), elementary weights
are evaluated with ``fractions.Fraction`` by direct recursion. The tests use it
to check the core's trees, densities and computed orders.
"""

from __future__ import annotations

import tomllib
from fractions import Fraction
from functools import cache
from itertools import combinations_with_replacement
from pathlib import Path

Tree = tuple  # a tree is the sorted tuple of its subtrees; the leaf is ()


@cache
def trees_of_order(n: int) -> tuple[Tree, ...]:
    """All rooted trees with n nodes, as canonical nested tuples."""
    if n == 1:
        return ((),)
    found: set[Tree] = set()
    for parts in _partitions(n - 1):
        pools = [trees_of_order(k) for k in parts]
        for choice in _product(pools):
            found.add(tuple(sorted(choice)))
    return tuple(sorted(found))


def _partitions(n: int, largest: int | None = None) -> list[tuple[int, ...]]:
    largest = n if largest is None else largest
    if n == 0:
        return [()]
    out = []
    for k in range(min(n, largest), 0, -1):
        out += [(k, *rest) for rest in _partitions(n - k, k)]
    return out


def _product(pools: list[tuple[Tree, ...]]) -> list[tuple[Tree, ...]]:
    # group equal orders so that multisets are not repeated
    result: list[tuple[Tree, ...]] = [()]
    i = 0
    while i < len(pools):
        j = i
        while j < len(pools) and pools[j] is pools[i]:
            j += 1
        combos = list(combinations_with_replacement(pools[i], j - i))
        result = [r + c for r in result for c in combos]
        i = j
    return result


def order_of(t: Tree) -> int:
    return 1 + sum(order_of(u) for u in t)


def density(t: Tree) -> int:
    g = order_of(t)
    for u in t:
        g *= density(u)
    return g


def stage_vector(t: Tree, A: list[list[Fraction]]) -> list[Fraction]:
    """Phi_i(t): 1 for the leaf, prod over children u of (A Phi(u))_i."""
    s = len(A)
    v = [Fraction(1)] * s
    for u in t:
        w = stage_vector(u, A)
        Aw = [sum((A[i][j] * w[j] for j in range(s)), Fraction(0)) for i in range(s)]
        v = [v[i] * Aw[i] for i in range(s)]
    return v


def residual(t: Tree, A: list[list[Fraction]], b: list[Fraction]) -> Fraction:
    v = stage_vector(t, A)
    return sum((bi * vi for bi, vi in zip(b, v, strict=True)), Fraction(0)) - Fraction(1, density(t))


def computed_order(A, b, max_order: int, tol: Fraction = Fraction(0)) -> int:
    for p in range(1, max_order + 1):
        if any(abs(residual(t, A, b)) > tol for t in trees_of_order(p)):
            return p - 1
    return max_order


def load_tableau(path: Path) -> dict:
    """Read a method file straight from TOML into Fractions (no rkarm code)."""
    data = tomllib.loads(Path(path).read_text())
    s = int(data["stages"])
    A = [[Fraction(0)] * s for _ in range(s)]
    for i, row in enumerate(data["A"]):
        for j, x in enumerate(row[:i]):
            A[i][j] = Fraction(x)
    return {
        "name": data["name"],
        "A": A,
        "b": [Fraction(x) for x in data["b"]],
        "c": [Fraction(x) for x in data["c"]],
        "claimed_order": int(data["claimed_order"]),
        "embedded": [(int(e["order"]), [Fraction(x) for x in e["b"]]) for e in data.get("embedded", [])],
        "tol": Fraction(data.get("tolerance", "0")),
        "dense": _load_dense(data.get("dense"), s),
    }


def _load_dense(d: dict | None, s: int) -> dict | None:
    """The extended tableau (stages, then extra stages) and P of a dense output."""
    if d is None:
        return None
    c_extra = [Fraction(x) for x in d.get("c_extra", [])]
    total = s + len(c_extra)
    A = [[Fraction(0)] * total for _ in range(total)]
    for j, row in enumerate(d.get("A_extra", [])):
        for k, x in enumerate(row[: s + j]):
            A[s + j][k] = Fraction(x)
    return {
        "order": int(d["order"]),
        "P": [[Fraction(x) for x in row] for row in d["P"]],
        "c_extra": c_extra,
        "A_extra_rows": A[s:],
    }


def extended(tab: dict) -> tuple[list[list[Fraction]], list[Fraction]]:
    """(A, c) of the method followed by its dense output's extra stages."""
    d = tab["dense"]
    s = len(tab["b"])
    total = s + len(d["c_extra"])
    A = [list(row) + [Fraction(0)] * (total - s) for row in tab["A"]] + [list(r) for r in d["A_extra_rows"]]
    return A, list(tab["c"]) + list(d["c_extra"])


def dense_order(tab: dict, max_order: int) -> int:
    """Continuous order conditions: sum_i P[i][k] Phi_i(t) = [|t| = k+1] / gamma(t)."""
    A, _ = extended(tab)
    P = tab["dense"]["P"]
    tol = tab["tol"]
    for p in range(1, max_order + 1):
        for t in trees_of_order(p):
            v = stage_vector(t, A)
            for k in range(len(P[0])):
                w = sum((P[i][k] * v[i] for i in range(len(P))), Fraction(0))
                goal = Fraction(1, density(t)) if k + 1 == p else Fraction(0)
                if abs(w - goal) > tol:
                    return p - 1
    return max_order


def symmetry(t: Tree) -> int:
    """sigma(t): the order of the automorphism group of t."""
    from collections import Counter
    from math import factorial

    s = 1
    for child, mult in Counter(t).items():
        s *= symmetry(child) ** mult * factorial(mult)
    return s


def bracket(t: Tree) -> str:
    """Butcher's bracket name, written independently of the core."""
    if not t:
        return "τ"
    return "[" + " ".join(sorted(bracket(u) for u in t)) + "]"


# --- limiting formulas (the 2008 paper's form (4.1)) -------------------------------------------
#
# Y_i = y + h sum_j a_ij f(Y_j) + h^2 alpha_i y''(y),  y_1 = y + h sum_i b_i f(Y_i) + h^2 beta2 y''(y).
# y'' = f'f is the elementary differential of the two-node tree [tau], so alpha and beta2 add to the
# B-series coefficient of that one tree, in the stages and in the update; every other tree is as usual.

TWO_NODE: Tree = ((),)


def limiting_stage_vector(t: Tree, A: list[list[Fraction]], alpha: list[Fraction]) -> list[Fraction]:
    """Phi_i(t) of a limiting formula: the product over children u of (A Phi(u) + alpha [u = [tau]])_i."""
    s = len(A)
    v = [Fraction(1)] * s
    for u in t:
        w = limiting_stage_vector(u, A, alpha)
        Aw = [sum((A[i][j] * w[j] for j in range(s)), Fraction(0)) for i in range(s)]
        if u == TWO_NODE:
            Aw = [x + a for x, a in zip(Aw, alpha, strict=True)]
        v = [v[i] * Aw[i] for i in range(s)]
    return v


def limiting_residual(t: Tree, tab: dict) -> Fraction:
    v = limiting_stage_vector(t, tab["A"], tab["alpha"])
    weight = sum((bi * vi for bi, vi in zip(tab["b"], v, strict=True)), Fraction(0))
    if t == TWO_NODE:
        weight += tab["beta2"]
    return weight - Fraction(1, density(t))


def limiting_order(tab: dict, max_order: int) -> int:
    for p in range(1, max_order + 1):
        if any(limiting_residual(t, tab) != 0 for t in trees_of_order(p)):
            return p - 1
    return max_order


def load_limiting(path: Path) -> dict:
    """Read a limiting-formula file (family = "limiting") into Fractions, without rkarm code.

    A, b, c, alpha refer to the f-evaluations only; ``stages`` in the file counts the y'' evaluation too."""
    data = tomllib.loads(Path(path).read_text())
    m = len(data["b"])
    A = [[Fraction(0)] * m for _ in range(m)]
    for i, row in enumerate(data["A"]):
        for j, x in enumerate(row[:i]):
            A[i][j] = Fraction(x)
    return {
        "name": data["name"],
        "stages": int(data["stages"]),
        "claimed_order": int(data["claimed_order"]),
        "A": A,
        "b": [Fraction(x) for x in data["b"]],
        "c": [Fraction(x) for x in data["c"]],
        "alpha": [Fraction(x) for x in data["alpha"]],
        "beta2": Fraction(data["beta2"]),
    }
