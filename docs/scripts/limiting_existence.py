"""Decide exactly whether a limiting formula of the 2008 paper's form (4.1) with m evaluations of f and one y''
reaches order p: the order conditions are polynomial equations in the coefficients, and a Groebner basis over Q
equal to {1} proves that they have no solution, real or complex.

The conditions are generated here from scratch (rooted trees, elementary weights of the class (4.1) as
docs/limiting-formulas.md section 2 writes them), without rkarm, and handed to Singular (Debian: `apt-get
install singular`), whose `slimgb` over Q computes in exact rational arithmetic.

    python docs/scripts/limiting_existence.py 5 6       # no 5 f + y'' formula of order 6 (under a second)
    python docs/scripts/limiting_existence.py 6 7 --char 32003   # 6 f + y'', order 7, modulo a prime (24 s)
    python docs/scripts/limiting_existence.py --check methods/limiting/lf7.toml 7 7   # the generator, checked

A formula with fewer evaluations of f is one with more whose extra stages have weight 0, so "none with m"
settles every smaller m as well. `--check FILE` evaluates the conditions at a shipped formula's coefficients
instead (exact rationals: all zero for LF5, LF6-7, LF7 at their orders).

Unknowns, f-stages numbered 0 .. m-1 (stage 0 at c = 0): c_i, alpha_i (i >= 1), a_ij (1 <= j < i), b_i, beta2.
The row sums a_i0 = c_i - sum_j a_ij are eliminated (a_i0 enters only the tree tau).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from functools import cache
from math import prod
from pathlib import Path

import sympy as sp

Tree = tuple["Tree", ...]  # a rooted tree: the sorted tuple of its children's subtrees
LEAF: Tree = ()
TAU_TAU: Tree = (LEAF,)  # [tau], the tree whose stage coefficient alpha_i adds to


@cache
def trees(n: int) -> tuple[Tree, ...]:
    """All rooted trees with n nodes, each once (children as a sorted tuple)."""
    if n == 1:
        return (LEAF,)
    return tuple(sorted(set(forests(n - 1))))


@cache
def forests(n: int) -> tuple[Tree, ...]:
    """All multisets of rooted trees with n nodes in all, each as a sorted tuple."""
    if n == 0:
        return ((),)
    out = {tuple(sorted((t, *f))) for k in range(1, n + 1) for t in trees(k) for f in forests(n - k)}
    return tuple(sorted(out))


def _size(t: Tree) -> int:
    return 1 + sum(_size(c) for c in t)


def gamma(t: Tree) -> int:
    return _size(t) * prod(gamma(c) for c in t)


def conditions(m: int, p: int) -> tuple[list[sp.Expr], list[sp.Symbol]]:
    """The order conditions through order p of an m-f-stage limiting formula: (polynomials, unknowns)."""
    c = [sp.Integer(0), *sp.symbols(f"c1:{m}")]
    al = [sp.Integer(0), *sp.symbols(f"al1:{m}")]
    b = list(sp.symbols(f"b0:{m}"))
    beta2 = sp.Symbol("beta2")
    a = {(i, j): sp.Symbol(f"a{i}_{j}") for i in range(1, m) for j in range(1, i)}

    @cache
    def phi(i: int, t: Tree) -> sp.Expr:
        """Stage i's coefficient of tree t (its value x_i)."""
        if t == LEAF:
            return c[i]
        s = sum((a[(i, j)] * slope(j, t) for j in range(1, i)), sp.Integer(0))
        return sp.expand(s + (al[i] if t == TAU_TAU else 0))

    @cache
    def slope(j: int, t: Tree) -> sp.Expr:
        """Stage j's slope f_j, coefficient of tree t."""
        if t == LEAF:
            return sp.Integer(1)
        return sp.expand(prod((phi(j, ch) for ch in t), start=sp.Integer(1)))

    eqs = []
    for n in range(1, p + 1):
        for t in trees(n):
            w = sum((b[j] * slope(j, t) for j in range(m)), sp.Integer(0)) + (beta2 if t == TAU_TAU else 0)
            eqs.append(sp.expand(w - sp.Rational(1, gamma(t))))
    unknowns = [*c[1:], *al[1:], *a.values(), *b, beta2]
    return eqs, unknowns


def singular_input(eqs: list[sp.Expr], unknowns: list[sp.Symbol], characteristic: int = 0) -> str:
    """A Singular program: the ideal of the conditions over Q (or GF(p)), its standard basis, the verdict."""
    ring = ",".join(str(u) for u in unknowns)
    polys = ",\n  ".join(str(e).replace("**", "^") for e in eqs)
    return (
        f"ring r = {characteristic}, ({ring}), dp;\noption(redSB);\nideal I =\n  {polys};\n"
        "ideal G = slimgb(I);\n"
        'if (G[1] == 1) { print("UNIT"); }\n'
        'else { print("NOT_UNIT: a basis of " + string(size(G)) + " polynomials, dimension " + string(dim(G))); }\n'
        "quit;\n"
    )


def check(path: Path, m: int, p: int) -> int:
    """The number of conditions through order p that a method file's coefficients (read with tomllib) violate."""
    import tomllib

    d = tomllib.loads(path.read_text())
    if len(d["c"]) != m:
        sys.exit(f"{path}: {len(d['c'])} f-stages, not {m}")
    rows = [[sp.Rational(x) for x in row] for row in d["A"]]
    c = [sp.Rational(x) for x in d["c"]]
    # the generator eliminates a_i0 by the row sums and puts stage 0 at c = 0: hold the file to both
    if c[0] != 0 or any(sum(rows[i]) != c[i] for i in range(1, m)):
        return len(conditions(m, p)[0])
    eqs, _ = conditions(m, p)
    sub = {sp.Symbol(f"b{i}"): sp.Rational(d["b"][i]) for i in range(m)} | {sp.Symbol("beta2"): sp.Rational(d["beta2"])}
    for i in range(1, m):
        sub |= {sp.Symbol(f"c{i}"): sp.Rational(d["c"][i]), sp.Symbol(f"al{i}"): sp.Rational(d["alpha"][i])}
        sub |= {sp.Symbol(f"a{i}_{j}"): sp.Rational(d["A"][i][j]) for j in range(1, i)}
    return sum(e.subs(sub) != 0 for e in eqs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("m", type=int, help="evaluations of f (f-stages)")
    parser.add_argument("p", type=int, help="order")
    parser.add_argument("--char", type=int, default=0, help="compute over GF(CHAR), a quick indication (default 0: Q)")
    parser.add_argument("--write", type=Path, help="also write the Singular program to this file")
    parser.add_argument("--check", type=Path, help="evaluate the conditions at this method file's coefficients")
    args = parser.parse_args()
    if args.check:
        bad = check(args.check, args.m, args.p)
        print(f"{args.check}: {bad} of the conditions through order {args.p} fail")
        sys.exit(1 if bad else 0)
    eqs, unknowns = conditions(args.m, args.p)
    print(f"{args.m} f + y'', order {args.p}: {len(eqs)} conditions in {len(unknowns)} unknowns")
    exe = shutil.which("Singular")
    if exe is None:
        sys.exit("Singular not found: apt-get install singular")
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "lf.sing"
        src.write_text(singular_input(eqs, unknowns, args.char))
        if args.write:
            args.write.write_text(src.read_text())
        t0 = time.perf_counter()
        out = subprocess.run([exe, "-q", str(src)], capture_output=True, text=True, check=True).stdout
    verdict = out.split()[0] if out.split() else "?"
    field = "Q" if args.char == 0 else f"GF({args.char})"
    print(f"Singular slimgb over {field} ({time.perf_counter() - t0:.1f} s): {' '.join(out.split())}")
    if verdict == "UNIT" and args.char == 0:
        print("=> the Groebner basis is {1}: no such formula exists, over the reals or the complex numbers")


if __name__ == "__main__":
    main()
