"""Order conditions: the residual b . Phi(t) - 1/gamma(t) of every rooted tree,
the computed order, and the error coefficients.

A limiting formula (stage i: y + h sum_j a_ij f_j + h^2 alpha_i y''; update
y + h sum_j b_j f_j + h^2 beta2 y'') has the same trees: h^2 y'' = h^2 F([tau])
adds alpha_i to each stage's coefficient of [tau] and beta2 to the update's,
so its residuals and order are computed with alpha and beta2 (the core's
``ScaledTableau::with_alpha``). A nonlinear-mean RK4 is not a tableau: its
order (``Method.order``) comes from the conditions derived in
docs/nonlinear-means.md, and the per-tree functions here refuse it.

Normalisations of the error coefficients (both are offered, say which you use):

- ``"nodepy"``: tau(t) = (Phi(t) - 1/gamma(t)) / sigma(t), the coefficient of
  h^|t| F(t) in the local error (as nodepy's ``error_coefficient``); the error
  constant is the 2-norm of tau over the trees of order p + 1 (nodepy's
  ``principal_error_norm``).
- ``"hairer"``: e(t) = 1 - gamma(t) Phi(t) (Hairer, Norsett, Wanner, Solving
  ODEs I, sec. II.3), so that the local error is
  sum_{|t| = p+1} alpha(t) e(t) F(t) h^(p+1) / (p+1)!.

Examples
--------
>>> import rkarm
>>> from rkarm.analysis import order, error_coefficients
>>> order(rkarm.method("RK4"))
4
>>> [str(e) for e in error_coefficients(rkarm.method("RK4"))][:3]
['-1/120', '1/480', '-1/240']
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

import numpy as np

from .. import _core
from ..errors import InvalidArgumentError, NotSupportedError
from ..methods import Method
from ..methods import method as lookup
from .trees import MAX_TREE_ORDER, RootedTree, checked_order, interruptible, rooted_trees

__all__ = ["OrderCondition", "error_coefficients", "error_constant", "order", "order_conditions"]

Normalisation = Literal["nodepy", "hairer"]


@dataclass(frozen=True)
class OrderCondition:
    """One tree's condition b . Phi(t) = 1/gamma(t), and how far it is off."""

    tree: RootedTree
    residual: Fraction
    satisfied: bool

    @property
    def elementary_weight(self) -> Fraction:
        return self.residual + Fraction(1, self.tree.gamma)


def _big_int(digits: str) -> int:
    """int(digits) beyond Python's 4300-digit limit for str -> int (exact residuals of high orders
    have 9000 digits), in chunks below it."""
    sign, body = (-1, digits[1:]) if digits.startswith("-") else (1, digits)
    value = 0
    for k in range(0, len(body), 4000):
        chunk = body[k : k + 4000]
        value = value * 10 ** len(chunk) + int(chunk)
    return sign * value


def _fraction(text: str) -> Fraction:
    """A "p/q" or "p" string from the core as a Fraction, however many digits it has."""
    p, _, q = text.partition("/")
    return Fraction(_big_int(p), _big_int(q) if q else 1)


def _text(x: Fraction) -> str:
    return f"{x.numerator}/{x.denominator}"


def _full_a(method: Method) -> list[list[str]]:
    return [[_text(x) for x in row] for row in method.A]


def _embedded_index(method: Method, embedded: object) -> int | None:
    if embedded is None:
        return None
    n = len(method.embedded)
    if isinstance(embedded, bool) or not isinstance(embedded, numbers.Integral) or not 0 <= int(embedded) < n:
        which = f"an index 0..{n - 1}" if n else "None (it has none)"
        raise InvalidArgumentError(
            f"embedded: {method.name} has {n} embedded weight vectors; give {which}, got {embedded!r:.40}"
        )
    return int(embedded)


def _second_derivative_part(method: Method) -> tuple[list[str] | None, str | None]:
    """(alpha, beta2) that make the core's exact check that of a limiting formula ((None, None) for a tableau);
    a nonlinear mean has no tree residuals of its own."""
    if method.family == "nonlinear-mean":
        raise NotSupportedError(
            f"{method.name} is a nonlinear-mean RK4 ({method.mean} mean), not a tableau: its B-series is not "
            f"b . Phi(t) of one tableau, so it has no per-tree residuals here. Its order ({method.order}) is "
            "Method.order, from the conditions derived in docs/nonlinear-means.md"
        )
    if method.family != "limiting":
        return None, None
    assert method.beta2 is not None
    return [_text(x) for x in method.alpha], _text(method.beta2)


def _weights(method: Method, embedded: int | None) -> tuple[Fraction, ...]:
    k = _embedded_index(method, embedded)
    return method.b if k is None else method.embedded[k].b


@interruptible("order_conditions")
def order_conditions(
    method: Method, max_order: int | None = None, *, embedded: int | None = None, exact: bool = True
) -> list[OrderCondition]:
    """The residual of every tree up to ``max_order`` (default: the method's
    order + 1), exactly (``Fraction``) or in floating point (``exact=False``,
    much faster, residuals as Fractions of the float values)."""
    method = lookup(method)
    b = _weights(method, embedded)
    top = min(method.order + 1, MAX_TREE_ORDER) if max_order is None else checked_order(max_order)
    trees = rooted_trees(top)
    tol = method.tolerance or Fraction(0)
    alpha, beta2 = _second_derivative_part(method)
    if exact:
        res = [_fraction(r) for r in _core.exact_residuals(_full_a(method), [_text(x) for x in b], top, alpha, beta2)]
    elif alpha is not None:
        raise NotSupportedError(f"{method.name} is a limiting formula: its residuals are computed exactly only")
    else:
        A = np.array([[float(x) for x in row] for row in method.A])
        vals = _core.float_residuals(A, np.array([float(x) for x in b]), top)
        res = [Fraction(float(v)) for v in vals]
        tol = max(tol, Fraction(1, 10**12))
    return [OrderCondition(tree=t, residual=r, satisfied=abs(r) <= tol) for t, r in zip(trees, res, strict=True)]


@interruptible("order")
def order(method: Method, *, embedded: int | None = None, max_order: int = 14) -> int:
    """The order computed from the order conditions (exact, within the method
    file's tolerance for decimal coefficients)."""
    method = lookup(method)
    b = _weights(method, embedded)
    max_order = checked_order(max_order)
    tol = method.tolerance or Fraction(0)
    if method.family == "nonlinear-mean":
        return method.order
    alpha, beta2 = _second_derivative_part(method)
    return int(_core.exact_order(_full_a(method), [_text(x) for x in b], max_order, _text(tol), alpha, beta2))


@interruptible("error_coefficients")
def error_coefficients(
    method: Method,
    tree_order: int | None = None,
    *,
    normalisation: Normalisation = "nodepy",
    embedded: int | None = None,
) -> list[Fraction]:
    """Error coefficients of the trees of order ``tree_order`` (default: the
    principal ones, order p + 1), in the given normalisation (module docstring)."""
    if normalisation not in ("nodepy", "hairer"):
        raise InvalidArgumentError(f"normalisation: '{normalisation}' is not 'nodepy' or 'hairer'")
    method = lookup(method)
    k = _embedded_index(method, embedded)
    p = method.order if k is None else method.embedded[k].order
    q = min(p + 1, MAX_TREE_ORDER) if tree_order is None else checked_order(tree_order, "tree_order")
    conds = [c for c in order_conditions(method, q, embedded=embedded) if c.tree.order == q]
    if normalisation == "nodepy":
        return [c.residual / c.tree.sigma for c in conds]
    if normalisation == "hairer":
        return [-c.residual * c.tree.gamma for c in conds]
    raise InvalidArgumentError(f"normalisation: '{normalisation}' is not 'nodepy' or 'hairer'")


def error_constant(method: Method, *, embedded: int | None = None) -> float:
    """The 2-norm of the principal error coefficients, nodepy's normalisation
    (its ``principal_error_norm``)."""
    return math.sqrt(float(sum(e * e for e in error_coefficients(method, embedded=embedded))))
