"""The reduced linear 2-link arm of the 2008/2009/2012 papers and its exact solution.

Senthilkumar, J. KSCAM 2008, eq. (5.7); Ponalagusamy & Senthilkumar, JAMRIS
2009, eq. (5); Muthukrishnan, Subbulakshmi & Sekar, Elixir 2012, eq. (3.2):
each joint is a decoupled second-order system

    e1' = e2,  e2' = B10 T1 - A11 e2 - A10 e1,
    e3' = e4,  e4' = B20 T2 - A21 e4 - A20 e3,

with e1 = q1 - q1d, e2 = q1', e3 = q2 - q2d, e4 = q2' (the set-point errors
and rates). :meth:`LinearArm.paper` is the papers' case with the readings of
``docs/models.md`` (B10 = 0.0265; joint 2 uses the squares of its printed
parameters), and :data:`PRINTED` keeps the papers' printed exact solution
beside what rkarm computes (:func:`compare_printed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidArgumentError, ShapeError
from ..systems import LinearSystem
from ._checks import finite_result, floats, number

__all__ = ["PRINTED", "ClosedForm", "JointSolution", "LinearArm", "PrintedValue", "compare_printed"]

Kind = Literal["complex", "distinct", "repeated", "zero-stiffness", "free"]

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class JointSolution:
    """The closed-form solution of one joint, ``x'' + A1 x' + A0 x = B0 T``,
    ``x(0) = x0``, ``x'(0) = v0``, in the papers' printed form.

    ``kind`` and ``coefficients`` (a dict of floats) by the roots of
    ``s^2 + A1 s + A0``:

    - "complex" (``A1^2 < 4 A0``): ``x = e^(sigma t) (C cos(omega t) + S sin(omega t)) + P``
      with keys sigma, omega, C, S, P (the papers' joint 1);
    - "distinct" real roots ``r1 < r2``: ``x = c1 e^(r1 t) + c2 e^(r2 t) + P``,
      keys r1, r2, c1, c2, P (the papers' joint 2);
    - "repeated" root r: ``x = (c0 + c1 t) e^(r t) + P``, keys r, c0, c1, P;
    - "zero-stiffness" (``A0 = 0``, ``A1 != 0``): ``x = c0 + c1 e^(r t) + v t``
      with ``r = -A1``, keys r, c0, c1, v;
    - "free" (``A0 = A1 = 0``): ``x = x0 + v0 t + a t^2 / 2``, keys x0, v0, a.

    ``P = B0 T / A0`` is the equilibrium. The repeated case is taken when
    ``|A1^2 - 4 A0| <= 8 eps (A1^2 + 4 |A0|)``, where the sign of the
    discriminant is within its rounding error.

    Calling it, ``sol(t)``, evaluates ``(x, x')`` in a cancellation-free
    form: ``e^(r2 t) (C + (V - r2 C) expm1((r1 - r2) t) / (r1 - r2))`` for
    real roots (continuous through the repeated case), the trigonometric
    form for complex ones. Near a double root the printed-form coefficients
    ``c1, c2`` grow like ``1/(r2 - r1)`` while the evaluation stays accurate.
    For ``0 < |A0| << A1^2`` the equilibrium ``P`` is large and about
    ``log10(|P| / |x|)`` digits are lost (``A0 = 0`` itself is exact).
    """

    kind: Kind
    coefficients: dict[str, float]
    A0: float
    A1: float
    forcing: float
    x0: float
    v0: float

    @staticmethod
    def solve(A0: float, A1: float, forcing: float, x0: float, v0: float) -> JointSolution:
        """The solution for stiffness A0, damping A1, constant forcing ``B0 T``, ``x(0) = x0``, ``x'(0) = v0``."""
        a0, a1, f = float(A0), float(A1), float(forcing)
        coef: dict[str, float]
        kind: Kind
        if a0 == 0.0 and a1 == 0.0:
            kind, coef = "free", {"x0": x0, "v0": v0, "a": f}
        elif a0 == 0.0:
            r, v = -a1, f / a1
            c1 = (v0 - v) / r
            kind, coef = "zero-stiffness", {"r": r, "c0": x0 - c1, "c1": c1, "v": v}
        else:
            p = f / a0
            c = x0 - p
            disc = a1 * a1 - 4.0 * a0
            if abs(disc) <= 8.0 * _EPS * (a1 * a1 + 4.0 * abs(a0)):
                r = -a1 / 2.0
                kind, coef = "repeated", {"r": r, "c0": c, "c1": v0 - r * c, "P": p}
            elif disc < 0.0:
                sigma, omega = -a1 / 2.0, math.sqrt(-disc) / 2.0
                kind, coef = "complex", {"sigma": sigma, "omega": omega, "C": c, "S": (v0 - sigma * c) / omega, "P": p}
            else:
                # roots without cancellation: q = -(A1 + sign(A1) sqrt(disc)) / 2, roots q and A0 / q
                q = -(a1 + math.copysign(math.sqrt(disc), a1)) / 2.0
                r1, r2 = sorted((q, a0 / q))
                c1 = (v0 - r2 * c) / (r1 - r2)
                kind, coef = "distinct", {"r1": r1, "r2": r2, "c1": c1, "c2": c - c1, "P": p}
        return JointSolution(kind, coef, a0, a1, f, float(x0), float(v0))

    @property
    def formula(self) -> str:
        """The solution as a formula with the computed numbers (the papers' printed form)."""
        k = self.coefficients
        if self.kind == "complex":
            return (
                f"x(t) = exp({k['sigma']:.9g} t) ({k['C']:.9g} cos({k['omega']:.9g} t) "
                f"+ {k['S']:.9g} sin({k['omega']:.9g} t)) + {k['P']:.9g}"
            )
        if self.kind == "distinct":
            return f"x(t) = {k['c1']:.9g} exp({k['r1']:.9g} t) + {k['c2']:.9g} exp({k['r2']:.9g} t) + {k['P']:.9g}"
        if self.kind == "repeated":
            return f"x(t) = ({k['c0']:.9g} + {k['c1']:.9g} t) exp({k['r']:.9g} t) + {k['P']:.9g}"
        if self.kind == "zero-stiffness":
            return f"x(t) = {k['c0']:.9g} + {k['c1']:.9g} exp({k['r']:.9g} t) + {k['v']:.9g} t"
        return f"x(t) = {k['x0']:.9g} + {k['v0']:.9g} t + {k['a'] / 2:.9g} t^2"

    def __call__(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(x(t), x'(t))``, each of the shape of ``t``."""
        tt = np.asarray(t, dtype=np.float64)
        k = self.coefficients
        if self.kind == "free":
            return self.x0 + self.v0 * tt + 0.5 * self.forcing * tt * tt, self.v0 + self.forcing * tt
        if self.kind == "zero-stiffness":
            r, c1, v = k["r"], k["c1"], k["v"]
            # x = x0 + v t + c1 (e^{rt} - 1)
            em1 = np.expm1(r * tt)
            return self.x0 + v * tt + c1 * em1, v + r * c1 * (em1 + 1.0)
        if self.kind == "complex":
            sigma, omega, c, s, p = k["sigma"], k["omega"], k["C"], k["S"], k["P"]
            e, cs, sn = np.exp(sigma * tt), np.cos(omega * tt), np.sin(omega * tt)
            x = e * (c * cs + s * sn) + p
            dx = e * ((sigma * c + omega * s) * cs + (sigma * s - omega * c) * sn)
            return x, dx
        p = k["P"]
        c = self.x0 - p
        if self.kind == "repeated":
            r1 = r2 = k["r"]
        else:
            r1, r2 = k["r1"], k["r2"]
        d = r1 - r2  # <= 0: r2 is the larger root
        w = self.v0 - r2 * c
        e2 = np.exp(r2 * tt)
        if d == 0.0:
            phi, dphi = tt, np.ones_like(tt)
        else:
            phi, dphi = np.expm1(d * tt) / d, np.exp(d * tt)
        x = e2 * (c + w * phi) + p
        dx = e2 * (r2 * (c + w * phi) + w * dphi)
        return x, dx


@dataclass(frozen=True)
class ClosedForm:
    """The closed-form solution of both joints (see :class:`JointSolution`)."""

    joint1: JointSolution
    joint2: JointSolution

    def values(self) -> dict[str, float]:
        """The numbers of the papers' printed exact solution, under the keys of :data:`PRINTED`.

        Joint 1 must have complex roots and joint 2 distinct real ones (the
        papers' case); otherwise :class:`InvalidArgumentError`.
        """
        if self.joint1.kind != "complex" or self.joint2.kind != "distinct":
            raise InvalidArgumentError(
                f"the papers' form needs complex roots at joint 1 and distinct real roots at joint 2, "
                f"found {self.joint1.kind} and {self.joint2.kind}"
            )
        j1, j2 = self.joint1.coefficients, self.joint2.coefficients
        return {
            "e1.exponent": j1["sigma"],
            "e1.frequency": j1["omega"],
            "e1.cos": j1["C"],
            "e1.sin": j1["S"],
            "e1.constant": j1["P"],
            "e2.sin": -j1["C"] * j1["omega"],
            "e2.cos": j1["S"] * j1["omega"],
            "e3.fast_coefficient": j2["c1"],
            "e3.fast_rate": j2["r1"],
            "e3.slow_coefficient": j2["c2"],
            "e3.slow_rate": j2["r2"],
            "e3.constant": j2["P"],
            "e4.fast_coefficient": j2["r1"] * j2["c1"],
            "e4.slow_coefficient": j2["r2"] * j2["c2"],
        }


@dataclass(frozen=True)
class PrintedValue:
    """One number of the papers' printed exact solution, as printed.

    ``key`` names the computed value in :meth:`ClosedForm.values`; ``printed``
    is the decimal string as printed (the sign as it enters the formula);
    ``where`` the papers and equations; ``note`` what rkarm finds.
    """

    key: str
    printed: str
    where: str
    note: str = ""


_ALL = "[2008] (5.9)-(5.10), [2009] (6), [2012] (3.8)"

#: The papers' printed exact solution (eqs. 5.9-5.10 of [2008], 6 of [2009],
#: 3.8 of [2012]) for e(0) = (-1, 0, -1, 0), T1 = T2 = 1:
#: e1 = exp(0.107 t)(-1.15317919 cos(0.401934074 t) + 0.306991074 sin(0.401934074 t)) + 0.15317919,
#: e2 = e1' = exp(0.107 t)(0.463502009 sin + 0.123390173 cos) + 0.107 exp(0.107 t)(...),
#: e3 = 1.029908976 exp(-0.113404416 t) - 6.904124484 exp(-0.016916839 t) + 4.874215508,
#: e4 = -0.116795962 exp(-0.113404416 t) + 0.116795962 exp(-0.016916839 t).
PRINTED: tuple[PrintedValue, ...] = (
    PrintedValue("e1.exponent", "0.107", _ALL),
    PrintedValue("e1.frequency", "0.401934074", _ALL),
    PrintedValue("e1.cos", "-1.15317919", _ALL),
    PrintedValue("e1.sin", "0.306991074", _ALL, "truncated (0.3069910747...)"),
    PrintedValue("e1.constant", "0.15317919", _ALL, "B10/A10: needs B10 = 0.0265"),
    PrintedValue("e2.sin", "0.463502009", "[2009] (6), [2012] (3.8)", "the product of the rounded -C and omega"),
    PrintedValue("e2.sin", "0.463502099", "[2008] (5.10)", "misprint (digit 9 for 0)"),
    PrintedValue("e2.cos", "0.123390173", _ALL),
    PrintedValue("e3.fast_coefficient", "1.029908976", _ALL, "computed from the rounded rates"),
    PrintedValue("e3.fast_rate", "-0.113404416", "[2008] (5.10), [2009] (6)", "misprint: the root is -0.1134041603"),
    PrintedValue("e3.fast_rate", "-0.11340416", "[2012] (3.8)"),
    PrintedValue("e3.slow_coefficient", "-6.904124484", _ALL, "computed from the rounded rates"),
    PrintedValue("e3.slow_rate", "-0.016916839", _ALL, "truncated (-0.01691683969...)"),
    PrintedValue("e3.constant", "4.874215508", _ALL, "B20/A20 with the squared parameters"),
    PrintedValue("e4.fast_coefficient", "-0.116795962", "[2008] (5.10), [2009] (6)", "computed from the rounded rates"),
    PrintedValue("e4.slow_coefficient", "0.116795962", "[2008] (5.10), [2009] (6)", "computed from the rounded rates"),
)


def compare_printed(arm: LinearArm | None = None) -> list[dict[str, object]]:
    """Every entry of :data:`PRINTED` beside rkarm's value (for ``arm``,
    default :meth:`LinearArm.paper`): dicts with key, printed, where, note,
    computed and difference (computed - printed)."""
    values = (arm or LinearArm.paper()).closed_form().values()
    return [
        {
            "key": p.key,
            "printed": p.printed,
            "where": p.where,
            "note": p.note,
            "computed": values[p.key],
            "difference": values[p.key] - float(p.printed),
        }
        for p in PRINTED
    ]


def _finite(name: str, x: float) -> float:
    return number(name, x)


class LinearArm:
    """The papers' reduced linear 2-link arm: two decoupled second-order joints.

    ``e1' = e2``, ``e2' = B10 T1 - A11 e2 - A10 e1``, ``e3' = e4``,
    ``e4' = B20 T2 - A21 e4 - A20 e3``; state ``e = (e1, e2, e3, e4)``
    (joint-1 error and rate, joint-2 error and rate: the papers' X).

    Sources: Senthilkumar 2008 eq. (5.7); Ponalagusamy & Senthilkumar 2009
    eq. (5); Muthukrishnan et al. 2012 eq. (3.2), after Warwick & Pugh.

    Parameters
    ----------
    A10, A11, B10 : float
        Joint 1: stiffness, damping and input gain (any finite values).
    A20, A21, B20 : float
        Joint 2, likewise, as they enter the equation (the papers' printed
        joint-2 numbers are to be squared, see :meth:`paper`).
    T1, T2 : float, default 1.0
        Constant joint torques.
    y0 : array_like, shape (4,), default (-1, 0, -1, 0)
        Initial state, the papers' (q(0) = 0, q_d = 1).

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> arm = rkarm.models.LinearArm.paper()
    >>> arm.exact([0.0, 1.0]).shape  # (4, len(t)), the layout of OdeResult.y
    (4, 2)
    >>> res = rkarm.solve_ivp(arm.system(), (0.0, 5.0), arm.y0, method="DOP853", rtol=1e-12, atol=1e-12)
    >>> bool(np.max(np.abs(res.y[:, -1] - arm.exact(5.0))) < 1e-10)
    True
    >>> round(arm.closed_form().values()["e3.constant"], 9)
    4.874215508
    """

    def __init__(
        self,
        A10: float,
        A11: float,
        B10: float,
        A20: float,
        A21: float,
        B20: float,
        T1: float = 1.0,
        T2: float = 1.0,
        y0: ArrayLike = (-1.0, 0.0, -1.0, 0.0),
    ) -> None:
        self.A10 = _finite("A10", A10)
        self.A11 = _finite("A11", A11)
        self.B10 = _finite("B10", B10)
        self.A20 = _finite("A20", A20)
        self.A21 = _finite("A21", A21)
        self.B20 = _finite("B20", B20)
        self.T1 = _finite("T1", T1)
        self.T2 = _finite("T2", T2)
        y = floats("y0", y0)
        if y.shape != (4,):
            raise ShapeError(f"y0: expected shape (4,), (e1, e2, e3, e4), got {y.shape}")
        self.y0 = y

    @classmethod
    def paper(cls) -> LinearArm:
        """The papers' case, as rkarm reads it (``docs/models.md``).

        A10 = 0.1730, A11 = -0.2140 ([2009], [2012]; [2008] prints -0.240),
        B10 = 0.0265 ([2012]; [2008], [2009] print 0.00265); joint 2 uses the
        squares of its printed A20 = 0.0438, A21 = 0.3610, B20 = 0.0967, as
        [2008] eq. (5.7) writes them and [2012] prints them (0.00191844,
        0.130321, 0.00935089); T1 = T2 = 1; e(0) = (-1, 0, -1, 0). Only this
        reading reproduces the printed exact solution (:data:`PRINTED`).
        """
        return cls(0.1730, -0.2140, 0.0265, 0.00191844, 0.130321, 0.00935089, 1.0, 1.0, (-1.0, 0.0, -1.0, 0.0))

    def __repr__(self) -> str:
        return (
            f"LinearArm(A10={self.A10}, A11={self.A11}, B10={self.B10}, A20={self.A20}, A21={self.A21}, "
            f"B20={self.B20}, T1={self.T1}, T2={self.T2}, y0={self.y0.tolist()})"
        )

    @property
    def A(self) -> NDArray[np.float64]:
        """The 4 x 4 matrix of ``e' = A e + b``."""
        return np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-self.A10, -self.A11, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -self.A20, -self.A21],
            ]
        )

    @property
    def b(self) -> NDArray[np.float64]:
        """The constant input ``b = (0, B10 T1, 0, B20 T2)``."""
        return np.array([0.0, self.B10 * self.T1, 0.0, self.B20 * self.T2])

    def system(self) -> LinearSystem:
        """``e' = A e + b`` as a built-in :class:`rkarm.systems.LinearSystem` (no Python per step)."""
        return LinearSystem(self.A, self.b)

    def closed_form(self, y0: ArrayLike | None = None) -> ClosedForm:
        """The closed-form solution of both joints from ``y0`` (default ``self.y0``)."""
        y = self.y0 if y0 is None else floats("y0", y0)
        if y.shape != (4,):
            raise ShapeError(f"y0: expected shape (4,), (e1, e2, e3, e4), got {y.shape}")
        j1 = JointSolution.solve(self.A10, self.A11, self.B10 * self.T1, float(y[0]), float(y[1]))
        j2 = JointSolution.solve(self.A20, self.A21, self.B20 * self.T2, float(y[2]), float(y[3]))
        return ClosedForm(j1, j2)

    def exact(self, t: ArrayLike, y0: ArrayLike | None = None) -> NDArray[np.float64]:
        """The exact state at the times ``t``: shape ``(4,)`` for a scalar t,
        ``(4, m)`` for m times (the layout of :attr:`rkarm.OdeResult.y`)."""
        form = self.closed_form(y0)
        tt = floats("t", t)
        if tt.ndim > 1:
            raise ShapeError(f"t: expected a scalar or a 1-d array of times, got shape {tt.shape}")
        with np.errstate(over="ignore", invalid="ignore"):
            x1, v1 = form.joint1(tt)
            x3, v3 = form.joint2(tt)
        return finite_result(
            "exact", "t (the solution grows beyond the floating-point range)", np.stack([x1, v1, x3, v3])
        )
