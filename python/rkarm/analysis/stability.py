"""Linear stability: the stability polynomial R(z) of an explicit method on
y' = lambda y (z = h lambda), its intervals on the real and imaginary axes, and
pictures of the regions |R(z)| <= 1.

For an explicit tableau R(z) = 1 + sum_{k=1..s} (b^T A^(k-1) e) z^k, computed
here exactly with Fractions. The interval ends are roots of exact polynomials,
located with mpmath at 50 digits (no grids), so they are good to far better
than 1e-10.

Examples
--------
>>> import rkarm
>>> from rkarm.analysis import stability_polynomial, stability_interval
>>> [str(c) for c in stability_polynomial(rkarm.method("RK4"))]
['1', '1', '1/2', '1/6', '1/24']
>>> round(stability_interval(rkarm.method("RK4"))[0], 10)
-2.7852935634
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from fractions import Fraction
from itertools import pairwise
from typing import Any, Literal

import mpmath
import numpy as np

from ..errors import InvalidArgumentError, NotSupportedError
from ..methods import Method
from ..methods import method as lookup

__all__ = [
    "mean_stability_rational",
    "plot_stability_regions",
    "stability_function",
    "stability_interval",
    "stability_polynomial",
]

Poly = list[Fraction]  # coefficients, low to high


def stability_polynomial(m: Method | str) -> list[Fraction]:
    """Exact coefficients of R(z), low to high (trailing zeros dropped).

    For an explicit tableau R(z) = 1 + sum_k b^T A^(k-1) e z^k. For a limiting
    formula (y'' = lambda^2 y): the stages are y P_i with
    P_i = 1 + z sum_j a_ij P_j + alpha_i z^2 and R = 1 + z sum_j b_j P_j + beta2 z^2.
    A nonlinear-mean method other than the arithmetic one has no polynomial:
    see :func:`mean_stability_rational` and :func:`stability_function`.
    """
    m = lookup(m)
    if m.family == "nonlinear-mean" and m.mean != "arithmetic":
        raise NotSupportedError(
            f"{m.name}: on y' = λy the {m.mean} mean gives a rational or algebraic R(z), not a polynomial; "
            "use analysis.stability_function (numerical) or analysis.mean_stability_rational (exact, rational means)"
        )
    if m.family == "limiting":
        return _trim_poly(_limiting_polynomial(m))
    if m.family == "nonlinear-mean":
        P = _mean_stage_polys(m)
        return _trim_poly(
            _add(
                [Fraction(1)],
                _mul(
                    [Fraction(0), Fraction(1, 6)],
                    _add(_add(P[0], _mul([Fraction(2)], P[1])), _add(_mul([Fraction(2)], P[2]), P[3])),
                ),
            )
        )
    s = m.stages
    coeffs = [Fraction(1)]
    v = [Fraction(1)] * s  # A^(k-1) e
    for _ in range(s):
        coeffs.append(sum((bi * vi for bi, vi in zip(m.b, v, strict=True)), Fraction(0)))
        v = [sum((m.A[i][j] * v[j] for j in range(i)), Fraction(0)) for i in range(s)]
    return _trim_poly(coeffs)


def _trim_poly(coeffs: Poly) -> Poly:
    coeffs = list(coeffs)
    while len(coeffs) > 1 and coeffs[-1] == 0:
        coeffs.pop()
    return coeffs


def _limiting_polynomial(m: Method) -> Poly:
    z = [Fraction(0), Fraction(1)]
    z2 = [Fraction(0), Fraction(0), Fraction(1)]
    P: list[Poly] = []
    for i in range(len(m.c)):
        acc: Poly = [Fraction(1)]
        for j in range(i):
            acc = _add(acc, _mul([m.A[i][j]], _mul(z, P[j])))
        acc = _add(acc, _mul([m.alpha[i]], z2))
        P.append(acc)
    out: Poly = [Fraction(1)]
    for j, bj in enumerate(m.b):
        out = _add(out, _mul([bj], _mul(z, P[j])))
    assert m.beta2 is not None
    return _add(out, _mul([m.beta2], z2))


def _mean_stage_polys(m: Method) -> list[Poly]:
    """k_i = lambda y P_i(z) for a nonlinear-mean method (any mean)."""
    a1, a2, a3, a4, a5, a6 = m.mean_coefficients
    z = [Fraction(0), Fraction(1)]
    P1: Poly = [Fraction(1)]
    P2 = _add([Fraction(1)], _mul([a1], z))
    P3 = _add([Fraction(1)], _mul(z, _add([a2], _mul([a3], P2))))
    P4 = _add([Fraction(1)], _mul(z, _add(_add([a4], _mul([a5], P2)), _mul([a6], P3))))
    return [P1, P2, P3, P4]


def mean_stability_rational(m: Method | str) -> tuple[list[Fraction], list[Fraction]]:
    """R(z) = N(z)/D(z) exactly, for the rational means (harmonic, centroidal,
    contraharmonic; arithmetic gives D = 1), where every P_i P_{i+1} >= 0.

    With k_i = lambda y P_i(z) and the means positively homogeneous and odd,
    R = 1 + (z/3) sum_{i=1..3} M(P_i, P_{i+1}); here M(p, q) = n(p, q)/d(p, q)
    with d = 2 (arithmetic), p + q (harmonic, contraharmonic), 3 (p + q) (centroidal).
    """
    m = lookup(m)
    if m.family != "nonlinear-mean":
        raise InvalidArgumentError(f"{m.name} is not a nonlinear-mean method")
    P = _mean_stage_polys(m)
    parts: list[tuple[Poly, Poly]] = []
    for p, q in pairwise(P):
        if m.mean == "arithmetic":
            parts.append((_add(p, q), [Fraction(2)]))
        elif m.mean == "harmonic":
            parts.append((_mul([Fraction(2)], _mul(p, q)), _add(p, q)))
        elif m.mean == "centroidal":
            top = _mul([Fraction(2)], _add(_add(_mul(p, p), _mul(p, q)), _mul(q, q)))
            parts.append((top, _mul([Fraction(3)], _add(p, q))))
        elif m.mean == "contraharmonic":
            parts.append((_add(_mul(p, p), _mul(q, q)), _add(p, q)))
        else:
            raise NotSupportedError(f"the {m.mean} mean gives an algebraic (square-root) R(z), not a rational one")
    num: Poly = [Fraction(0)]
    den: Poly = [Fraction(1)]
    for n_i, d_i in parts:  # num/den + n_i/d_i
        num = _add(_mul(num, d_i), _mul(n_i, den))
        den = _mul(den, d_i)
    # R = 1 + (z/3) num/den = (3 den + z num) / (3 den)
    return _trim_poly(_add(_mul([Fraction(3)], den), _mul([Fraction(0), Fraction(1)], num))), _trim_poly(
        _mul([Fraction(3)], den)
    )


def _guarded_mean(mean: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The core's definitions (odd, with the "sign" guard), vectorised for real arrays."""
    am = np.asarray(0.5 * (a + b))
    if mean == "arithmetic":
        return am
    s = np.sign(a + b)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = {
            "geometric": lambda: s * np.sqrt(np.abs(a * b)),
            "harmonic": lambda: 2 * a * b / (a + b),
            "centroidal": lambda: 2 * (a * a + a * b + b * b) / (3 * (a + b)),
            "heronian": lambda: (a + b + s * np.sqrt(np.abs(a * b))) / 3,
            "contraharmonic": lambda: (a * a + b * b) / (a + b),
            "rms": lambda: s * np.sqrt(0.5 * (a * a + b * b)),
        }[mean]()
    value = np.where((a == 0) & (b == 0), 0.0, value)
    return np.asarray(np.where(a * b < 0, am, value))


def stability_function(m: Method | str) -> Any:
    """R(z) for evaluation: a numpy Polynomial (explicit tableaux, limiting
    formulas, the arithmetic mean), or, for the other nonlinear means, a
    vectorised function of real z with the core's guarded definitions."""
    m = lookup(m)
    if m.family == "nonlinear-mean" and m.mean != "arithmetic":
        polys = [np.polynomial.Polynomial([float(c) for c in p]) for p in _mean_stage_polys(m)]
        mean = str(m.mean)

        def R(z: Any) -> Any:
            zz = np.asarray(z)
            if np.iscomplexobj(zz):
                raise NotSupportedError(f"{m.name}: R(z) is defined for real z only (the means have no complex branch)")
            P = [p(zz) for p in polys]
            total = sum(_guarded_mean(mean, P[i], P[i + 1]) for i in range(3))
            return 1 + zz / 3 * total

        return R
    return np.polynomial.Polynomial([float(c) for c in stability_polynomial(m)])


def _mul(p: Poly, q: Poly) -> Poly:
    out = [Fraction(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def _add(p: Poly, q: Poly) -> Poly:
    n = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0) + (q[i] if i < len(q) else 0) for i in range(n)]  # type: ignore[misc]


def _real_roots(p: Poly) -> list[mpmath.mpf]:
    """The nonzero real roots of an exact polynomial, to 50 digits."""
    while len(p) > 1 and p[-1] == 0:
        p = p[:-1]
    while len(p) > 1 and p[0] == 0:  # the roots at 0 are not wanted: divide them out
        p = p[1:]
    if len(p) < 2:
        return []
    with mpmath.workdps(50):
        coeffs = [mpmath.mpf(c.numerator) / c.denominator for c in reversed(p)]
        try:
            roots = mpmath.polyroots(coeffs, maxsteps=800, extraprec=400)
            return sorted(mpmath.re(r) for r in roots if abs(mpmath.im(r)) < mpmath.mpf(10) ** -25)
        except mpmath.libmp.libhyper.NoConvergence:
            # multiple roots slow Durand-Kerner down: start from numpy's roots
            # and polish the real ones by Newton's method on the exact polynomial
            approx = np.roots([float(c) for c in reversed(p)])
            out = []
            for r in approx[np.abs(approx.imag) < 1e-6 * np.maximum(1, np.abs(approx))]:
                try:
                    out.append(mpmath.findroot(lambda x: _eval(p, x), mpmath.mpf(float(r.real))))
                except (ValueError, ZeroDivisionError):
                    out.append(mpmath.mpf(float(r.real)))
            return sorted(out)


def _eval(p: Poly, x: mpmath.mpf) -> mpmath.mpf:
    acc = mpmath.mpf(0)
    for c in reversed(p):
        acc = acc * x + mpmath.mpf(c.numerator) / c.denominator
    return acc


def _first_exit(g: Poly, roots: list[mpmath.mpf], direction: int) -> float:
    """Walking from 0 in `direction`, the first root of g after which g > 0
    (g < 0 means inside the region)."""
    ahead = sorted((r for r in roots if r * direction > mpmath.mpf(10) ** -30), key=lambda r: abs(r))
    with mpmath.workdps(50):
        prev = mpmath.mpf(0)
        for i, r in enumerate(ahead):
            nxt = ahead[i + 1] if i + 1 < len(ahead) else r + direction * (abs(r) + 1)
            probe = (r + nxt) / 2
            if _eval(g, probe) > 0:
                # make sure we were inside just before this root
                return float(r)
            prev = r
        del prev
    return 0.0


def stability_interval(m: Method | str, axis: Literal["real", "imag"] = "real") -> tuple[float, float]:
    """The interval of linear stability on an axis, as (lower, upper).

    ``axis="real"``: (x, 0) with x < 0 the first point left of the origin where
    |R(x)| exceeds 1. ``axis="imag"``: (-y, y), with y the first height where
    |R(iy)| exceeds 1 (0 if it does so at once, as for Euler).
    """
    if axis not in ("real", "imag"):
        raise InvalidArgumentError(f"axis: must be 'real' or 'imag', got {axis!r}")
    m = lookup(m)
    if m.family == "nonlinear-mean" and m.mean != "arithmetic":
        if axis != "real":
            raise NotSupportedError(f"{m.name}: only the real axis (R(z) has no complex branch for this mean)")
        return (_scan_real_interval(stability_function(m)), 0.0)
    p = stability_polynomial(m)
    if axis == "real":
        g = _add(_mul(p, p), [Fraction(-1)])  # R(x)^2 - 1
        if _eval(g, mpmath.mpf("-1e-8")) > 0:
            return (0.0, 0.0)
        return (_first_exit(g, _real_roots(g), -1), 0.0)
    if axis == "imag":
        # R(iy) = sum c_k i^k y^k: real part from even k, imaginary from odd k
        re = [c * (1 if k % 4 == 0 else -1) if k % 2 == 0 else Fraction(0) for k, c in enumerate(p)]
        im = [c * (1 if k % 4 == 1 else -1) if k % 2 == 1 else Fraction(0) for k, c in enumerate(p)]
        g = _add(_add(_mul(re, re), _mul(im, im)), [Fraction(-1)])  # |R(iy)|^2 - 1
        if all(c == 0 for c in g):
            return (-float("inf"), float("inf"))
        small = mpmath.mpf("1e-6")
        if _eval(g, small) > 0:
            return (0.0, 0.0)
        y = _first_exit(g, _real_roots(g), +1)
        return (-y, y)
    raise InvalidArgumentError(f"axis: must be 'real' or 'imag', got {axis!r}")


def _scan_real_interval(R: Any, lo: float = -20.0, step: float = 1e-3) -> float:
    """The first x < 0 with |R(x)| > 1, by a scan (step 1e-3) then bisection to
    1e-13: for the nonlinear means, whose guarded R is only piecewise smooth."""
    xs = np.arange(0.0, lo, -step)[1:]
    outside = np.abs(R(xs)) > 1
    if not outside.any():
        return float(lo)
    k = int(np.argmax(outside))
    a, b = (xs[k - 1] if k > 0 else -1e-12), xs[k]  # |R(a)| <= 1 < |R(b)|
    while a - b > 1e-13:
        mid = 0.5 * (a + b)
        if abs(float(R(np.array([mid]))[0])) > 1:
            b = mid
        else:
            a = mid
    return float(b)


def _region_mask(R: np.polynomial.Polynomial, X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """|R| <= 1 on the grid, keeping only the connected part next to the origin."""
    from scipy import ndimage

    inside = np.abs(R(X + 1j * Y)) <= 1.0
    labels, _ = ndimage.label(inside)
    # the grid point just left of the origin on the real axis
    iy = int(np.argmin(np.abs(Y[:, 0])))
    row = X[iy]
    candidates = np.where((row < 0) & inside[iy])[0]
    if candidates.size == 0:
        return np.zeros(np.shape(inside), dtype=bool)
    ix = candidates[np.argmax(row[candidates])]
    return np.asarray(labels == labels[iy, ix])


def plot_stability_regions(
    methods: Sequence[Method | str],
    ax: Any = None,
    *,
    bounds: tuple[float, float, float, float] | None = None,
    resolution: int = 600,
    fill: bool = True,
) -> Any:
    """Draw the stability region containing the origin for several methods in
    one matplotlib axes: boundaries labelled in a legend, axes Re(λh), Im(λh).

    Parameters
    ----------
    methods : names or Methods
    ax : matplotlib Axes, optional (a new figure if None)
    bounds : (xmin, xmax, ymin, ymax), optional; by default they enclose every region
    resolution : grid points per axis

    Returns
    -------
    the matplotlib Axes
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    if isinstance(methods, str | Method):
        methods = [methods]
    ms = [lookup(m) for m in methods]
    if isinstance(resolution, bool) or not isinstance(resolution, numbers.Integral) or not 2 <= resolution <= 10_000:
        raise InvalidArgumentError(f"resolution: expected an integer between 2 and 10000, got {resolution!r:.40}")
    if bounds is not None:
        bounds = _checked_bounds(bounds)
    if not ms:
        raise InvalidArgumentError("methods: give at least one method")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 6))
    if bounds is None:
        lo = min(stability_interval(m)[0] for m in ms)
        bounds = _enclosing_bounds(ms, lo)
    xmin, xmax, ymin, ymax = bounds
    x = np.linspace(xmin, xmax, resolution)
    y = np.linspace(ymin, ymax, resolution)
    X, Y = np.meshgrid(x, y)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = []
    for k, m in enumerate(ms):
        color = colors[k % len(colors)]
        mask = _region_mask(stability_function(m), X, Y).astype(float)
        if fill:
            ax.contourf(X, Y, mask, levels=[0.5, 1.5], colors=[color], alpha=0.12)
        ax.contour(X, Y, mask, levels=[0.5], colors=[color], linewidths=1.6)
        lo, _ = stability_interval(m)
        handles.append(Line2D([0], [0], color=color, lw=1.6, label=f"{m.name} (real interval [{lo:.4f}, 0])"))
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlabel("Re(λh)")
    ax.set_ylabel("Im(λh)")
    ax.set_aspect("equal")
    ax.set_title("Regions of absolute stability |R(λh)| ≤ 1")
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize="small", frameon=False)
    return ax


def _checked_bounds(bounds: Any) -> tuple[float, float, float, float]:
    try:
        xmin, xmax, ymin, ymax = (float(v) for v in bounds)
    except (TypeError, ValueError):
        raise InvalidArgumentError(
            f"bounds: expected four numbers (xmin, xmax, ymin, ymax), got {bounds!r:.60}"
        ) from None
    if not all(math.isfinite(v) for v in (xmin, xmax, ymin, ymax)) or not (xmin < xmax and ymin < ymax):
        raise InvalidArgumentError(f"bounds: need finite xmin < xmax and ymin < ymax, got {bounds!r:.60}")
    return (xmin, xmax, ymin, ymax)


def _enclosing_bounds(ms: list[Method], lo: float) -> tuple[float, float, float, float]:
    """A box around every region: found on a coarse grid first."""
    x = np.linspace(1.3 * lo - 0.5, 2.0, 300)
    y = np.linspace(-8.0, 8.0, 300)
    X, Y = np.meshgrid(x, y)
    xs, ys = [lo], [1.0]
    for m in ms:
        mask = _region_mask(stability_function(m), X, Y)
        if mask.any():
            xs += [float(X[mask].min()), float(X[mask].max())]
            ys.append(float(np.abs(Y[mask]).max()))
    pad = 0.1 * (max(xs) - min(xs))
    top = max(ys) * 1.1
    return (min(xs) - pad, max(max(xs) + pad, 0.5), -top, top)
