"""Identification of reduced linear models from input/output data: the
2008-2012 papers' step from the nonlinear arm to one decoupled second-order
model per joint, G(s) = B0 / (s^2 + A1 s + A0) (their form (5.6)).

:func:`identify` fits, per joint, a transfer function of order (m, n)
(numerator degree m, denominator degree n, monic) to sampled data: first by
equation error (least squares on y^(n) + a_{n-1} y^(n-1) + ... + a_0 y =
b_m u^(m) + ... + b_0 u with derivatives by finite differences), then by
output error (the model's simulated response, initial state included, against
the data, by SciPy's ``least_squares``). It reports the parameters, the fit
(normalised RMS error of the response) and, with several joints, the
decoupling error: how much of a joint's motion the other joints' inputs
account for.

>>> import numpy as np
>>> from rkarm.models import LinearArm
>>> arm = LinearArm.paper()
>>> t = np.linspace(0.0, 20.0, 2001)
>>> e = arm.exact(t)  # joint 1: e1'' + A11 e1' + A10 e1 = B10 T1
>>> fit = identify(t, np.full_like(t, arm.T1), e[0])
>>> bool(abs(fit.A0 - arm.A10) < 1e-6 and abs(fit.A1 - arm.A11) < 1e-6 and abs(fit.B0 - arm.B10) < 1e-6)
True
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal
from scipy.optimize import least_squares

from .errors import InvalidArgumentError

__all__ = ["LtiFit", "identify", "identify_joints"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class LtiFit:
    """A fitted G(s) = num(s) / den(s), coefficients highest power first, den monic.

    Attributes
    ----------
    numerator : (m + 1,)
    denominator : (n + 1,)
    x0 : (n,)
        The fitted initial state (controllable canonical form of scipy.signal.tf2ss).
    nrmse : float
        ||y - y_model|| / ||y - mean(y)|| over the samples.
    decoupling_error : float
        With several joints (:func:`identify_joints`): the other joints' share of the input that moves this
        joint, sum_j!=i |b_ij| rms(u_j) / (|b_ii| rms(u_i)) of the equation-error fit with every input; NaN
        for a single joint.
    """

    numerator: Array
    denominator: Array
    x0: Array
    nrmse: float
    decoupling_error: float = float("nan")

    @property
    def order(self) -> tuple[int, int]:
        return self.numerator.size - 1, self.denominator.size - 1

    def _second(self, what: str) -> None:
        if self.order != (0, 2):
            raise InvalidArgumentError(f"{what}: defined for the papers' form (m, n) = (0, 2), not {self.order}")

    @property
    def A0(self) -> float:  # the papers' names
        self._second("A0")
        return float(self.denominator[2])

    @property
    def A1(self) -> float:
        self._second("A1")
        return float(self.denominator[1])

    @property
    def B0(self) -> float:
        self._second("B0")
        return float(self.numerator[0])

    @property
    def poles(self) -> NDArray[np.complex128]:
        return np.asarray(np.roots(self.denominator), dtype=np.complex128)

    @property
    def stable(self) -> bool:
        return bool(np.all(self.poles.real < 0))

    def response(self, t: ArrayLike, u: ArrayLike) -> Array:
        """The model's output for input samples u at times t, from the fitted initial state."""
        return _simulate(self.numerator, self.denominator, self.x0, np.asarray(t, float), np.asarray(u, float))


def _simulate(num: Array, den: Array, x0: Array, t: Array, u: Array) -> Array:
    with warnings.catch_warnings():
        # a zero numerator (the free response from x0 alone) is legitimate here
        warnings.simplefilter("ignore", signal.BadCoefficients)
        A, B, C, D = signal.tf2ss(num, den)
    _, y, _ = signal.lsim((A, B, C, D), u, t, X0=x0)
    return np.asarray(y, dtype=np.float64)


def _derivatives(t: Array, y: Array, k: int) -> list[Array]:
    """y, y', ..., y^(k) by repeated second-order finite differences on the sample grid."""
    out = [y]
    for _ in range(k):
        out.append(np.gradient(out[-1], t, edge_order=2))
    return out


def _check(t: Array, u: Array, y: Array, m: int, n: int) -> None:
    if t.ndim != 1 or u.shape != t.shape or y.shape != t.shape:
        shapes = f"{t.shape}, {u.shape}, {y.shape}"
        raise InvalidArgumentError(f"t, u, y: expected three 1-d arrays of one length, got {shapes}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u)) and np.all(np.isfinite(y))):
        raise InvalidArgumentError("t, u, y: the data contain NaN or infinite values; remove or repair those samples")
    if np.any(np.diff(t) <= 0):
        raise InvalidArgumentError("t: sample times must be strictly increasing")
    if not (0 <= m < n):
        raise InvalidArgumentError(f"order: need 0 <= m < n (a strictly proper model), got (m, n) = ({m}, {n})")
    params = m + 1 + 2 * n
    if t.size < 10 * params:
        raise InvalidArgumentError(
            f"t: {t.size} samples are too few for a model of order ({m}, {n}) with its initial state "
            f"({params} parameters); give at least {10 * params}"
        )


def identify(t: ArrayLike, u: ArrayLike, y: ArrayLike, order: tuple[int, int] = (0, 2)) -> LtiFit:
    """Fit G(s) of ``order = (m, n)`` to the input ``u`` and output ``y`` sampled at ``t`` (1-d, same length).

    Raises
    ------
    InvalidArgumentError
        Too few samples for the order, non-finite data, times not increasing, or an order the data cannot
        determine (the regression is rank deficient, e.g. a constant input on a system at rest).
    """
    tt, uu, yy = (np.asarray(a, dtype=np.float64) for a in (t, u, y))
    m, n = order
    _check(tt, uu, yy, m, n)
    dy = _derivatives(tt, yy, n)
    du = _derivatives(tt, uu, m)
    # equation error: y^(n) = -sum a_k y^(k) + sum b_k u^(k)
    X = np.column_stack([-dy[k] for k in range(n)] + [du[k] for k in range(m + 1)])
    scale = np.linalg.norm(X, axis=0)
    if np.any(scale == 0) or np.linalg.matrix_rank(X / np.where(scale == 0, 1, scale), tol=1e-9) < X.shape[1]:
        raise InvalidArgumentError(
            f"order ({m}, {n}): the data cannot determine this model (rank-deficient regression); excite the "
            "system with an input that varies, or lower the order"
        )
    coef, *_ = np.linalg.lstsq(X, dy[n], rcond=None)
    a0, b0 = np.asarray(coef[:n], dtype=np.float64), np.asarray(coef[n:], dtype=np.float64)
    x_init = _initial_state(b0, a0, tt, uu, yy)
    spread = float(np.linalg.norm(yy - yy.mean())) or 1.0

    def residual(p: Array) -> Array:
        a, b, x0 = p[:n], p[n : n + m + 1], p[n + m + 1 :]
        return (_simulate(b[::-1], np.r_[1.0, a[::-1]], x0, tt, uu) - yy) / spread

    p0 = np.concatenate([a0, b0, x_init])
    # the equation-error start is close: a few Gauss-Newton steps suffice (at most 60 evaluations)
    sol = least_squares(residual, p0, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=60)
    a, b, x0 = sol.x[:n], sol.x[n : n + m + 1], sol.x[n + m + 1 :]
    num, den = b[::-1].copy(), np.r_[1.0, a[::-1]]
    nrmse = float(np.linalg.norm(_simulate(num, den, x0, tt, uu) - yy) / spread)
    return LtiFit(num, den, x0, nrmse)


def _initial_state(b: Array, a: Array, t: Array, u: Array, y: Array) -> Array:
    """The initial state that best matches the first samples, given the equation-error model (linear in x0)."""
    num, den = b[::-1], np.r_[1.0, a[::-1]]
    n = den.size - 1
    k = min(t.size, 200)
    base = _simulate(num, den, np.zeros(n), t[:k], u[:k])
    cols = [_simulate(np.zeros_like(num), den, np.eye(n)[i], t[:k], np.zeros(k)) for i in range(n)]
    x0, *_ = np.linalg.lstsq(np.column_stack(cols), y[:k] - base, rcond=None)
    return np.asarray(x0, dtype=np.float64)


def identify_joints(t: ArrayLike, U: ArrayLike, Y: ArrayLike, order: tuple[int, int] = (0, 2)) -> list[LtiFit]:
    """One model per joint from ``U``, ``Y`` of shape (m, n) (times x joints): joint i from its own input,
    with the decoupling error of each (see :class:`LtiFit`)."""
    tt = np.asarray(t, dtype=np.float64)
    uu, yy = np.asarray(U, dtype=np.float64), np.asarray(Y, dtype=np.float64)
    if uu.ndim != 2 or uu.shape != yy.shape or uu.shape[0] != tt.size:
        raise InvalidArgumentError(f"U, Y: expected two (len(t), joints) arrays, got {uu.shape}, {yy.shape}")
    fits = []
    n = order[1]
    rms = np.sqrt(np.mean(uu**2, axis=0))
    for i in range(uu.shape[1]):
        fit = identify(tt, uu[:, i], yy[:, i], order)
        dy = _derivatives(tt, yy[:, i], n)
        X = np.column_stack([-dy[k] for k in range(n)] + [uu[:, j] for j in range(uu.shape[1])])
        coef, *_ = np.linalg.lstsq(X, dy[n], rcond=None)
        bj = coef[n:]
        own = abs(bj[i]) * rms[i]
        others = sum(abs(bj[j]) * rms[j] for j in range(uu.shape[1]) if j != i)
        fits.append(replace(fit, decoupling_error=float(others / own) if own > 0 else float("inf")))
    return fits


@dataclass(frozen=True)
class CaseRow:
    """One closed-loop experiment of :func:`papers_case`."""

    controller: str
    fits: list[LtiFit]
    closed_loop: LtiFit
    printed_nrmse: float


def papers_case(t1: float = 30.0) -> list[CaseRow]:
    """The 2008-2012 papers' case examined: Taha's 2-link arm (M1 = 2 kg, M2 = 5 kg, d1 = d2 = 1 m) under
    four stabilising controllers (PD with gravity compensation, two gain sets; sliding mode; a torque PID),
    from rest to a set point; per run the torque -> angle models of both joints identified
    (:func:`identify_joints`), the reference -> angle model of joint 1, and how well the papers' printed
    joint-1 model (A10 = 0.1730, A11 = -0.2140, B10 = 0.0265) driven by the same torque fits joint 1
    (its NRMSE). docs/identification.md reports the table."""
    from .control import PID, PDGravity, SlidingMode
    from .models import LinearArm, PlanarChain
    from .simulation import simulate

    arm = PlanarChain([2.0, 5.0], [1.0, 1.0])
    printed = LinearArm.paper()
    controllers = [
        ("PD + gravity, Kp = 20, Kd = 10", PDGravity(target=(0.5, 1.0), kp=20.0, kd=10.0)),
        ("PD + gravity, Kp = 5, Kd = 3", PDGravity(target=(0.2, 0.4), kp=5.0, kd=3.0)),
        ("sliding mode, lam = 2, k = 5, phi = 0.5", SlidingMode(target=(0.5, 1.0), lam=2.0, k=5.0, phi=0.5)),
        ("PID on torque, Kp = 60, Kd = 30, Ki = 10", PID(target=(0.5, 1.0), kp=60.0, kd=30.0, ki=10.0)),
    ]
    ts = np.linspace(0.0, t1, int(100 * t1) + 1)
    rows = []
    for label, c in controllers:
        tr = simulate(arm, c, (0.0, t1), theta0=[0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12, t_eval=ts)
        fits = identify_joints(tr.t, tr.tau, tr.theta)
        step = np.full(tr.t.size, c.target[0])
        closed = identify(tr.t, step, tr.theta[:, 0])
        num, den = np.array([printed.B10]), np.array([1.0, printed.A11, printed.A10])
        y = _simulate(num, den, np.zeros(2), tr.t, tr.tau[:, 0])
        spread = float(np.linalg.norm(tr.theta[:, 0] - tr.theta[:, 0].mean()))
        rows.append(CaseRow(label, fits, closed, float(np.linalg.norm(y - tr.theta[:, 0]) / spread)))
    return rows
