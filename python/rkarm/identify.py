"""Identification of reduced linear models from input/output data: the
2008-2012 papers' step from the nonlinear arm to one decoupled second-order
model per joint, G(s) = B0 / (s^2 + A1 s + A0) (their form (5.6)).

:func:`identify` fits, per joint, a transfer function of order (m, n)
(numerator degree m, denominator degree n, monic) to equally spaced samples.
Starts for the denominator come from equation error without differencing the
noisy data (the ODE integrated n times, and through state-variable filters),
from finite differences, and from data-free guesses; the output-error search
(the model's simulated response, initial state included, against the data,
SciPy's ``least_squares`` over the denominator with the numerator and the
initial state solved linearly) runs from the best three and keeps the best.
It reports the parameters, the fit (normalised RMS error of the response),
the noise level estimated from the data and, with several joints, the
decoupling error: how much of a joint's motion the other joints' inputs
account for. A fit the data do not support (not converged, NRMSE above 0.7,
residual more than 3 times the noise level, a coefficient's standard error
above half its size) is returned with an :class:`~rkarm.errors.IdentificationWarning`.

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
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import IdentificationWarning, InvalidArgumentError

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
        The fitted initial state at the first sample time (controllable canonical form of scipy.signal.tf2ss).
    nrmse : float
        ||y - y_model|| / ||y - mean(y)|| over the samples.
    decoupling_error : float
        With several joints (:func:`identify_joints`): the other joints' share of the input that moves this
        joint, sum_j!=i |b_ij| rms(u_j) / (|b_ii| rms(u_i)) of the equation-error fit with every input; NaN
        for a single joint.
    converged : bool
        Whether the output-error search converged (within its tolerances, not its evaluation limit).
    noise_level : float
        The noise standard deviation estimated from the output data alone (third differences).
    warning : str
        Empty for a fit the data support; otherwise the message of the
        :class:`~rkarm.errors.IdentificationWarning` that :func:`identify` gave.
    """

    numerator: Array
    denominator: Array
    x0: Array
    nrmse: float
    decoupling_error: float = float("nan")
    converged: bool = True
    noise_level: float = float("nan")
    warning: str = ""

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
        """The model's output for input samples u at times t (equally spaced), from the fitted initial
        state at t[0]."""
        return _simulate(self.numerator, self.denominator, self.x0, np.asarray(t, float), np.asarray(u, float))


def _signal() -> Any:
    """scipy.signal, imported when first needed (as SciPy's other modules here are): it takes most of a
    second, and `import rkarm` (every CLI command, every Dask worker) needs it only to identify a model."""
    import scipy.signal

    return scipy.signal


def _simulate(num: Array, den: Array, x0: Array, t: Array, u: Array) -> Array:
    """The response of num/den from the state x0 (tf2ss coordinates) at t[0], input u linearly interpolated."""
    signal = _signal()
    with warnings.catch_warnings():
        # a zero numerator (the free response from x0 alone) is legitimate here
        warnings.simplefilter("ignore", signal.BadCoefficients)
        A, B, C, D = signal.tf2ss(num, den)
    _, y, _ = signal.lsim((A, B, C, D), u, t - t[0], X0=x0)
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
    if not (0 <= m < n):
        raise InvalidArgumentError(f"order: need 0 <= m < n (a strictly proper model), got (m, n) = ({m}, {n})")
    params = m + 1 + 2 * n
    if t.size < 10 * params:
        raise InvalidArgumentError(
            f"t: {t.size} samples are too few for a model of order ({m}, {n}) with its initial state "
            f"({params} parameters); give at least {10 * params}"
        )
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise InvalidArgumentError("t: sample times must be strictly increasing")
    if np.ptp(steps) > 1e-6 * steps.mean():
        raise InvalidArgumentError(
            f"t: sample times must be equally spaced (steps from {steps.min():.6g} to {steps.max():.6g}); "
            "resample the data onto a uniform grid"
        )


# --- the discretised model -------------------------------------------------------------------
#
# Phase variables of 1/den(s): w, w', ..., w^(n-1) with den(s) w = u. With the input linearly
# interpolated between samples (SciPy's lsim), the sampled states obey x_{k+1} = F x_k + G0 u_k + G1 u_{k+1}
# exactly; as digital filters (scipy.signal.lfilter) they cost no Python loop per sample. The output
# of num/den is sum_j b_j w^(j) plus a free response of den: a model linear in (b, free part) once den
# is fixed (variable projection: the nonlinear search is over den alone).


def _discretise(den: Array, h: float) -> tuple[Array, Array, Array]:
    n = den.size - 1
    M = np.zeros((n + 2, n + 2))
    M[: n - 1, 1:n] = np.eye(n - 1) * h
    M[n - 1, :n] = -den[1:][::-1] * h
    M[n - 1, n] = h
    M[n, n + 1] = 1.0
    from scipy.linalg import expm

    E = expm(M)
    F, G1 = E[:n, :n], E[:n, n + 1]
    return F, E[:n, n] - G1, G1


def _filtered(den: Array, h: float, x: Array, count: int) -> Array:
    """Columns w^(0..count-1) of den(s) w = x from rest, and the n free responses of den: (N, count + n)."""
    n = den.size - 1
    F, G0, G1 = _discretise(den, h)
    signal = _signal()
    # xi_k = x_k - G1 u_k obeys xi_{k+1} = F xi_k + (F G1 + G0) u_k: a standard discrete system
    num_z, den_z = signal.ss2tf(F, (F @ G1 + G0)[:, None], np.eye(n)[:count], G1[:count, None])
    cols = [signal.lfilter(num_z[j], den_z, x) for j in range(count)]
    impulse = np.zeros(x.size)
    impulse[0] = 1.0
    cols += [signal.lfilter(np.eye(n)[j], den_z, impulse) for j in range(n)]
    return np.column_stack(cols)


def _scaled_lstsq(X: Array, y: Array) -> Array:
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0] = 1.0
    coef, *_ = np.linalg.lstsq(X / scale, y, rcond=None)
    return np.asarray(coef / scale, dtype=np.float64)


class _Problem:
    """The output-error problem of one data set: the residual as a function of the denominator alone."""

    def __init__(self, t: Array, u: Array, y: Array, m: int, n: int) -> None:
        self.t, self.u, self.y, self.m, self.n = t, u, y, m, n
        self.h = float(t[1] - t[0])
        self.spread = float(np.linalg.norm(y - y.mean())) or 1.0

    def basis(self, a: Array) -> Array:
        """The columns of the model's response for the denominator coefficients a (a NaN column where the
        discretisation itself overflows: a denominator far outside what the record can show)."""
        with np.errstate(all="ignore"):
            try:
                return _filtered(np.r_[1.0, a[::-1]], self.h, self.u, self.m + 1)
            except (np.linalg.LinAlgError, ValueError):
                return np.full((self.y.size, self.m + 1 + self.n), np.nan)

    def residual(self, a: Array) -> Array:
        B = self.basis(a)
        if not np.all(np.isfinite(B)):
            # a denominator whose response overflows over the record: a large, finite cost that
            # the search steps back from
            return np.full(self.y.size, 10.0)
        with np.errstate(all="ignore"):
            r = (B @ _scaled_lstsq(B, self.y) - self.y) / self.spread
        return r if np.all(np.isfinite(r)) else np.full(self.y.size, 10.0)

    def cost(self, a: Array) -> float:
        return float(np.sum(self.residual(a) ** 2))

    def numerator(self, a: Array) -> Array:
        return _scaled_lstsq(self.basis(a), self.y)[: self.m + 1]


# --- equation-error starts ---------------------------------------------------------------------


def _integrals(t: Array, x: Array, k: int) -> list[Array]:
    """x, I x, I^2 x, ..., I^k x: repeated cumulative trapezoidal integrals from t[0]."""
    import scipy.integrate

    out = [x]
    for _ in range(k):
        out.append(scipy.integrate.cumulative_trapezoid(out[-1], t, initial=0.0))
    return out


def _integral_start(t: Array, u: Array, y: Array, m: int, n: int) -> Array:
    """The ODE integrated n times: y + sum a_k I^(n-k) y = sum b_j I^(n-j) u + a polynomial of degree n-1
    (the initial conditions); only integrals of the data appear, so the noise is averaged, not amplified."""
    iy, iu = _integrals(t, y, n), _integrals(t, u, n)
    tau = (t - t[0]) / (t[-1] - t[0])
    X = np.column_stack([-iy[n - k] for k in range(n)] + [iu[n - j] for j in range(m + 1)] + [tau**i for i in range(n)])
    return _scaled_lstsq(X, y)[:n]


def _filter_start(t: Array, u: Array, y: Array, m: int, n: int, lam: float) -> Array:
    """State-variable filter: the ODE through 1/(s + lam)^n, so that s^k/(s + lam)^n y (k <= n) are
    filtered derivatives; the filter's own free responses absorb the initial conditions."""
    L = np.asarray(np.poly(np.full(n, -lam)), dtype=np.float64)
    h = float(t[1] - t[0])
    fy, fu = _filtered(L, h, y, n), _filtered(L, h, u, m + 1)
    top = y - fy[:, :n] @ L[1:][::-1]  # s^n/L y = y - sum l_j s^j/L y
    X = np.column_stack([-fy[:, :n], fu[:, : m + 1], fy[:, n:]])
    return _scaled_lstsq(X, top)[:n]


def _difference_start(t: Array, u: Array, y: Array, m: int, n: int) -> Array:
    """The former start: derivatives by finite differences (exact on smooth data, noisy on noisy data)."""
    dy, du = _derivatives(t, y, n), _derivatives(t, u, m)
    X = np.column_stack([-dy[k] for k in range(n)] + [du[k] for k in range(m + 1)])
    return _scaled_lstsq(X, dy[n])[:n]


def _starts(t: Array, u: Array, y: Array, m: int, n: int) -> list[Array]:
    span, h = float(t[-1] - t[0]), float(t[1] - t[0])
    rates = [r for r in (3.0 / span, 30.0 / span, 300.0 / span) if r < 0.2 / h]
    found = [_integral_start(t, u, y, m, n), _difference_start(t, u, y, m, n)]
    found += [_filter_start(t, u, y, m, n, lam) for lam in rates]
    # data-free guesses: n poles at one rate, over the time scales the record can show
    found += [np.asarray(np.poly(np.full(n, -r))[1:][::-1], dtype=np.float64) for r in rates]
    return [a for a in found if np.all(np.isfinite(a))]


# --- the quality of a fit -------------------------------------------------------------------------


def _noise_level(y: Array) -> float:
    """The noise standard deviation from the data alone: third differences of a smooth sampled signal
    are nearly zero, those of white noise have variance 20 sigma^2 (median-based, so steps and
    outliers do not count)."""
    d3 = np.diff(y, 3)
    return float(np.median(np.abs(d3)) / 0.6745 / np.sqrt(20.0))


def _relative_stderr(problem: _Problem, a: Array) -> Array:
    """Standard errors of (den, num) coefficients from the Jacobian at the fit, relative to their size
    (a denominator coefficient's size at least 5 % of its value for n equal poles of the fit's scale)."""
    B = problem.basis(a)
    c = _scaled_lstsq(B, problem.y)
    r = B @ c - problem.y
    cols = []
    for k in range(a.size):
        da = np.zeros_like(a)
        da[k] = 1e-6 * max(abs(a[k]), 1e-3)
        cols.append((problem.basis(a + da) @ c - B @ c) / da[k])
    J = np.column_stack([*cols, B])
    dof = max(problem.y.size - J.shape[1], 1)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    Js = J / scale
    cov = np.linalg.pinv(Js.T @ Js) * (float(r @ r) / dof)
    se = np.sqrt(np.abs(np.diag(cov))) / scale
    n, m = a.size, problem.m
    omega = abs(a[0]) ** (1.0 / n) if a[0] != 0 else 1.0
    size_a = np.maximum(np.abs(a), 0.05 * omega ** (n - np.arange(n)))
    b = c[: m + 1]
    size_b = np.maximum(np.abs(b), 0.05 * np.max(np.abs(b)) + 1e-300)
    return np.concatenate([se[:n] / size_a, se[n : n + m + 1] / size_b])


#: A fit is flagged (:class:`~rkarm.errors.IdentificationWarning`) when its NRMSE exceeds this: the model
#: then explains less than half of the data's variance (NRMSE 1 is predicting the mean).
NRMSE_LIMIT = 0.7
#: ... or when its residual RMS exceeds this many times the noise level estimated from the data (and the
#: NRMSE is above RESIDUAL_FLOOR, below which a fit is good whatever the noise estimate says) ...
NOISE_FACTOR = 3.0
RESIDUAL_FLOOR = 1e-3
#: ... or when a coefficient's standard error exceeds this fraction of its size.
STDERR_LIMIT = 0.5


def _verdict(converged: bool, nrmse: float, residual: float, noise: float, stderr: Array) -> str:
    problems = []
    if not converged:
        problems.append("the output-error search did not converge")
    if nrmse > NRMSE_LIMIT:
        problems.append(
            f"NRMSE {nrmse:.3g} > {NRMSE_LIMIT}: the model explains {100 * max(0.0, 1 - nrmse**2):.1f} % of the "
            "data's variance (NRMSE 1 is no better than the mean)"
        )
    if residual > NOISE_FACTOR * noise and nrmse > RESIDUAL_FLOOR:
        problems.append(
            f"the residual RMS {residual:.3g} is {residual / noise if noise > 0 else float('inf'):.3g} times the "
            f"noise level {noise:.3g} estimated from the data: the model's order or structure does not fit"
        )
    worst = float(np.max(stderr)) if stderr.size else 0.0
    if not np.isfinite(worst) or worst > STDERR_LIMIT:
        problems.append(
            f"a coefficient's standard error is {100 * worst:.3g} % of its size: the data do not determine the model"
        )
    if not problems:
        return ""
    return (
        "identify: the fit is not supported by the data: "
        + "; ".join(problems)
        + ". Excite the system with an input that moves the output well above the noise, record longer, or "
        "change the order"
    )


def identify(t: ArrayLike, u: ArrayLike, y: ArrayLike, order: tuple[int, int] = (0, 2)) -> LtiFit:
    """Fit G(s) of ``order = (m, n)`` to the input ``u`` and output ``y`` sampled at ``t`` (1-d, same length,
    equally spaced).

    Raises
    ------
    InvalidArgumentError
        Too few samples for the order, non-finite data, times not increasing or not equally spaced, or an
        order the data cannot determine (the regression is rank deficient, e.g. a constant input on a
        system at rest).

    Warns
    -----
    IdentificationWarning
        The fit is returned but the data do not support it (``fit.warning`` keeps the message): the search
        did not converge, the NRMSE exceeds :data:`NRMSE_LIMIT`, the residual is more than
        :data:`NOISE_FACTOR` times the noise level estimated from the data, or a coefficient's standard
        error exceeds :data:`STDERR_LIMIT` of its size.
    """
    tt, uu, yy = (_data(name, a) for name, a in (("t", t), ("u", u), ("y", y)))
    m, n = _order(order)
    _check(tt, uu, yy, m, n)
    _check_rank(tt, uu, yy, m, n)
    # the search runs in the time unit of the record's length, so that its scaling does not depend on
    # the data's time unit; s = sigma / span turns the coefficients back (a_k span^(k-n), b_k likewise)
    span = float(tt[-1] - tt[0])
    tau = (tt - tt[0]) / span
    problem = _Problem(tau, uu, yy, m, n)
    a_tau, converged = _output_error(problem, _starts(tau, uu, yy, m, n))
    a = a_tau * span ** (np.arange(n) - n)
    num = (problem.numerator(a_tau) * span ** (np.arange(m + 1) - n))[::-1].copy()
    den = np.r_[1.0, a[::-1]]
    x0 = _initial_state(num, den, tt, uu, yy)
    y_fit = _simulate(num, den, x0, tt, uu)
    nrmse = float(np.linalg.norm(y_fit - yy) / problem.spread)
    residual = float(np.linalg.norm(y_fit - yy) / np.sqrt(max(tt.size - (m + 1 + 2 * n), 1)))
    noise = _noise_level(yy)
    with np.errstate(all="ignore"):
        stderr = _relative_stderr(problem, a_tau)
    message = _verdict(converged, nrmse, residual, noise, stderr)
    if message:
        warnings.warn(message, IdentificationWarning, stacklevel=2)
    return LtiFit(num, den, x0, nrmse, converged=converged, noise_level=noise, warning=message)


def _data(name: str, x: ArrayLike) -> Array:
    try:
        raw = np.asarray(x)
        if raw.dtype.kind not in "fiuO":
            raise TypeError(f"got {raw.dtype}")
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise InvalidArgumentError(f"{name}: cannot be read as an array of real numbers ({e}); give floats") from None


def _order(order: object) -> tuple[int, int]:
    if (
        not isinstance(order, tuple | list)
        or len(order) != 2
        or not all(isinstance(k, int | np.integer) and not isinstance(k, bool) for k in order)
    ):
        raise InvalidArgumentError(f"order: expected two integers (m, n), got {order!r}")
    return int(order[0]), int(order[1])


def _check_rank(t: Array, u: Array, y: Array, m: int, n: int) -> None:
    dy, du = _derivatives(t, y, n), _derivatives(t, u, m)
    X = np.column_stack([-dy[k] for k in range(n)] + [du[k] for k in range(m + 1)])
    scale = np.linalg.norm(X, axis=0)
    if np.any(scale == 0) or np.linalg.matrix_rank(X / np.where(scale == 0, 1, scale), tol=1e-9) < X.shape[1]:
        raise InvalidArgumentError(
            f"order ({m}, {n}): the data cannot determine this model (rank-deficient regression); excite the "
            "system with an input that varies, or lower the order"
        )


#: Output-error searches from the best starts (by their cost): more than one, so that one poor
#: equation-error start does not decide the fit.
SEARCHES = 3


def _output_error(problem: _Problem, starts: list[Array]) -> tuple[Array, bool]:
    import scipy.optimize

    ranked = sorted(starts, key=problem.cost)
    best: tuple[float, Array, bool] | None = None
    for a0 in ranked[:SEARCHES]:
        if not np.all(np.isfinite(problem.basis(a0))):  # a response that overflows: no search from there
            continue
        sol = scipy.optimize.least_squares(
            problem.residual,
            a0,
            method="lm",
            x_scale="jac",
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=200 * (problem.n + 1),
        )
        cost = float(np.sum(sol.fun**2))
        if best is None or cost < best[0]:
            best = (cost, np.asarray(sol.x, dtype=np.float64), bool(sol.status > 0))
    if best is None:
        raise InvalidArgumentError(
            f"order ({problem.m}, {problem.n}): no start gives a response that stays finite over the record; "
            "check the data's scale and sample times, or lower the order"
        )
    return best[1], best[2]


def _initial_state(num: Array, den: Array, t: Array, u: Array, y: Array) -> Array:
    """The initial state (tf2ss coordinates, at t[0]) that best matches the data, given num/den (linear in x0)."""
    n = den.size - 1
    base = _simulate(num, den, np.zeros(n), t, u)
    zero = np.zeros_like(u)
    cols = [_simulate(num, den, np.eye(n)[i], t, zero) for i in range(n)]
    return _scaled_lstsq(np.column_stack(cols), y - base)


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
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", IdentificationWarning)
            fit = identify(tt, uu[:, i], yy[:, i], order)
        for w in caught:  # say which joint (other warnings pass on as they came)
            category = IdentificationWarning if issubclass(w.category, IdentificationWarning) else w.category
            text = f"joint {i}: {w.message}" if category is IdentificationWarning else str(w.message)
            warnings.warn(text, category, stacklevel=2)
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
        with warnings.catch_warnings():
            # the reduced models are meant to miss the coupled nonlinear arm: that is the finding, and each
            # fit's warning attribute keeps the figures
            warnings.simplefilter("ignore", IdentificationWarning)
            fits = identify_joints(tr.t, tr.tau, tr.theta)
            step = np.full(tr.t.size, c.target[0])
            closed = identify(tr.t, step, tr.theta[:, 0])
        num, den = np.array([printed.B10]), np.array([1.0, printed.A11, printed.A10])
        y = _simulate(num, den, np.zeros(2), tr.t, tr.tau[:, 0])
        spread = float(np.linalg.norm(tr.theta[:, 0] - tr.theta[:, 0].mean()))
        rows.append(CaseRow(label, fits, closed, float(np.linalg.norm(y - tr.theta[:, 0]) / spread)))
    return rows
