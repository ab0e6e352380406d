"""The nonlinear 2-link arm of the 2008/2009/2012 papers, built on the chain.

Senthilkumar 2008 eqs. (5.2)-(5.3), Ponalagusamy & Senthilkumar 2009 eq. (2),
Muthukrishnan et al. 2012 eq. (2.2), after Warwick & Pugh and Taha: point
masses M1, M2 at the ends of massless links d1, d2 ("lumped equivalent
masses and massless links"), q1 the angle of link 1 from the vertical, q2
the angle of link 2 relative to link 1, "simply a double inverted pendulum":

    T1 = D11 q1'' + D12 q2'' + D122 q2'^2 + D112 q1' q2' + D1,
    T2 = D21 q1'' + D22 q2'' + D211 q1'^2 + D2.

:class:`TwoLinkArm` computes every term from :class:`~rkarm.models.PlanarChain`
through the explicit conversions (absolute angles theta_1 = base + q1,
theta_2 = base + q1 + q2 with base = pi/2 upright, -pi/2 hanging; joint
torques T_k = sum_{j >= k} tau_j), and :func:`printed_terms` evaluates the
papers' printed formulas, so that the two can be compared term by term
(``docs/models.md`` lists which printed terms are misprints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import flag
from ..errors import ShapeError
from ._checks import finite_result, floats, number
from .chain import Algorithm, ArmSystem, PlanarChain

__all__ = ["TwoLinkArm", "TwoLinkTerms", "printed_terms"]

Value = float | NDArray[np.float64]


@dataclass(frozen=True)
class TwoLinkTerms:
    """The terms of ``T = D q'' + h(q, q') + G(q)`` in the papers' names.

    ``D11, D12, D21, D22``: the inertia matrix; ``Dijk``: the coefficient of
    ``q_j' q_k'`` in the velocity term of joint i (``D111``, ``D212``,
    ``D222`` vanish for this arm and are absent from the papers); ``D1, D2``:
    the gravity terms. Each is a float for one configuration or an array of
    shape (B,) for a batch.
    """

    D11: Value
    D12: Value
    D21: Value
    D22: Value
    D111: Value
    D112: Value
    D122: Value
    D211: Value
    D212: Value
    D222: Value
    D1: Value
    D2: Value

    def as_dict(self) -> dict[str, Value]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _pair(name: str, x: ArrayLike) -> NDArray[np.float64]:
    v = floats(name, x)
    if v.ndim not in (1, 2) or v.shape[-1] != 2:
        raise ShapeError(f"{name}: expected shape (2,) for one state or (B, 2) for a batch, got shape {v.shape}")
    return v


def _positive(name: str, x: float) -> float:
    return number(name, x, positive=True)


def _value(x: NDArray[np.float64]) -> Value:
    return float(x) if x.ndim == 0 else x


def printed_terms(
    q: ArrayLike, M1: float = 2.0, M2: float = 5.0, d1: float = 1.0, d2: float = 1.0, g: float = 9.81
) -> TwoLinkTerms:
    """The papers' D terms exactly as printed ([2009] eq. 2; [2008] 5.2-5.3 alike).

    ``D11 = (M1 + M2) d2^2 + 2 M2 d1 d2 cos q2``, ``D12 = D21 = M2 d2^2 + M2 d1 d2 cos q2``,
    ``D22 = M2 d2^2``, ``D112 = -2 M2 d1 d2 sin q2``, ``D122 = -M2 d1 d2 sin q2``,
    ``D211 = D122``, ``D1 = [(M1 + M2) d1 sin q1 + M2 d2 sin(q1 + q2)] g``,
    ``D2 = M2 d2 sin(q1 + q2) g``; ``D111 = D212 = D222 = 0`` (not printed).
    Misprints included; see :meth:`TwoLinkArm.terms` for the computed ones.
    """
    qq = _pair("q", q)
    M1, M2, d1, d2 = (_positive(k, v) for k, v in (("M1", M1), ("M2", M2), ("d1", d1), ("d2", d2)))
    g = number("g", g)
    q1, q2 = qq[..., 0], qq[..., 1]
    c2, s2 = np.cos(q2), np.sin(q2)
    d12 = M2 * d2**2 + M2 * d1 * d2 * c2
    d122 = -M2 * d1 * d2 * s2
    zero = np.zeros_like(q1)
    return TwoLinkTerms(
        D11=_value((M1 + M2) * d2**2 + 2 * M2 * d1 * d2 * c2),
        D12=_value(d12),
        D21=_value(d12),
        D22=_value(M2 * d2**2 + zero),
        D111=_value(zero),
        D112=_value(-2 * M2 * d1 * d2 * s2),
        D122=_value(d122),
        D211=_value(d122),
        D212=_value(zero),
        D222=_value(zero),
        D1=_value(((M1 + M2) * d1 * np.sin(q1) + M2 * d2 * np.sin(q1 + q2)) * g),
        D2=_value(M2 * d2 * np.sin(q1 + q2) * g),
    )


class TwoLinkArm:
    """The papers' nonlinear 2-link arm on the chain: a double (inverted) pendulum.

    Joint coordinates as in the papers: ``q1`` is the angle of link 1 from the
    vertical (upward when ``upright``), ``q2`` the angle of link 2 from link
    1, both counter-clockwise; ``T1, T2`` are the motor torques at the
    joints. The chain underneath (:attr:`chain`, masses ``(M1, M2)``, lengths
    ``(d1, d2)``) uses absolute angles from the x-axis:
    ``theta_1 = base + q1``, ``theta_2 = base + q1 + q2`` with
    ``base = pi/2`` (upright) or ``-pi/2`` (hanging), and absolute
    generalized forces ``tau_1 = T1 - T2``, ``tau_2 = T2``.

    Parameters
    ----------
    M1, M2 : float, default 2 kg and 5 kg
        The point masses (the papers' values).
    d1, d2 : float, default 1 m
        The link lengths.
    g : float, default 9.81
    upright : bool, default True
        Angles from the upward vertical (the papers' "double inverted
        pendulum"); False: from the downward vertical (a hanging arm).

    Examples
    --------
    >>> import numpy as np
    >>> from rkarm.models import TwoLinkArm
    >>> arm = TwoLinkArm()
    >>> t = arm.terms([0.3, 0.5])
    >>> bool(np.isclose(t.D11, 7.0 + 5.0 + 10.0 * np.cos(0.5)))  # (M1+M2) d1^2 + M2 d2^2 + 2 M2 d1 d2 cos q2
    True
    >>> T = arm.inverse_dynamics([0.3, 0.5], [0.1, -0.2], [1.0, 2.0])
    >>> bool(np.allclose(arm.forward_dynamics([0.3, 0.5], [0.1, -0.2], T), [1.0, 2.0]))
    True
    """

    def __init__(
        self, M1: float = 2.0, M2: float = 5.0, d1: float = 1.0, d2: float = 1.0, g: float = 9.81, upright: bool = True
    ) -> None:
        self.M1, self.M2 = _positive("M1", M1), _positive("M2", M2)
        self.d1, self.d2 = _positive("d1", d1), _positive("d2", d2)
        self.g = number("g", g)
        self.chain = PlanarChain([self.M1, self.M2], [self.d1, self.d2], self.g)
        self.upright = flag("upright", upright)
        #: The absolute angle of link 1 at q1 = 0.
        self.base_angle = math.pi / 2 if self.upright else -math.pi / 2

    def __repr__(self) -> str:
        return f"TwoLinkArm(M1={self.M1}, M2={self.M2}, d1={self.d1}, d2={self.d2}, g={self.g}, upright={self.upright})"

    # -- conversions ------------------------------------------------------------

    def to_chain(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint angles ``(q1, q2)`` to the chain's absolute angles ``(base + q1, base + q1 + q2)``.

        Shape (2,) or (B, 2). For rates and accelerations use :meth:`rates_to_chain` (no base angle).
        """
        return _core.chain_convert("relative-to-absolute", floats("q", q), 2, "q") + self.base_angle

    def rates_to_chain(self, dq: ArrayLike) -> NDArray[np.float64]:
        """Joint rates (or accelerations) to absolute ones: ``(q1', q1' + q2')``."""
        return _core.chain_convert("relative-to-absolute", floats("dq", dq), 2, "dq")

    def from_chain(self, theta: ArrayLike) -> NDArray[np.float64]:
        """The chain's absolute angles to joint angles ``(theta_1 - base, theta_2 - theta_1)``."""
        theta = floats("theta", theta) - self.base_angle
        return _core.chain_convert("absolute-to-relative", theta, 2, "theta")

    def rates_from_chain(self, dtheta: ArrayLike) -> NDArray[np.float64]:
        """Absolute rates (or accelerations) to joint ones ``(theta_1', theta_2' - theta_1')``."""
        return _core.chain_convert("absolute-to-relative", floats("dtheta", dtheta), 2, "dtheta")

    def torques_to_chain(self, T: ArrayLike) -> NDArray[np.float64]:
        """Joint torques ``(T1, T2)`` to the chain's generalized forces ``(T1 - T2, T2)``."""
        return _core.chain_convert("torque-relative-to-absolute", floats("T", T), 2, "T")

    def torques_from_chain(self, tau: ArrayLike) -> NDArray[np.float64]:
        """The chain's generalized forces to joint torques ``(tau_1 + tau_2, tau_2)``."""
        return _core.chain_convert("torque-absolute-to-relative", floats("tau", tau), 2, "tau")

    # -- dynamics in joint coordinates ------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """``D(q) = J^T M(theta) J`` with ``J = [[1, 0], [1, 1]]``, shape (2, 2) or (B, 2, 2)."""
        m = self.chain.mass_matrix(self.to_chain(q))
        j = np.array([[1.0, 0.0], [1.0, 1.0]])
        return finite_result("mass_matrix", "q", np.asarray(np.einsum("ki,...kl,lj->...ij", j, m, j)))

    def inverse_dynamics(self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike) -> NDArray[np.float64]:
        """Joint torques ``T = D q'' + h + G``, from the chain's inverse dynamics. Shape (2,) or (B, 2)."""
        tau = self.chain.inverse_dynamics(self.to_chain(q), self.rates_to_chain(dq), self.rates_to_chain(ddq))
        return self.torques_from_chain(tau)

    def forward_dynamics(
        self, q: ArrayLike, dq: ArrayLike, T: ArrayLike | None = None, algorithm: Algorithm = "auto"
    ) -> NDArray[np.float64]:
        """Joint accelerations ``q''`` under joint torques ``T`` (default zero). Shape (2,) or (B, 2)."""
        theta = self.to_chain(q)
        tau = None if T is None else self.torques_to_chain(T)
        dd = self.chain.forward_dynamics(theta, self.rates_to_chain(dq), tau, algorithm)
        return self.rates_from_chain(dd)

    def energy(self, q: ArrayLike, dq: ArrayLike) -> float | NDArray[np.float64]:
        """Kinetic plus potential energy (zero potential at the base height)."""
        return self.chain.energy(self.to_chain(q), self.rates_to_chain(dq))

    def terms(self, q: ArrayLike) -> TwoLinkTerms:
        """The papers' terms computed from the chain at ``q`` (shape (2,) or (B, 2)).

        ``D = J^T M J``; the velocity coefficients from the chain's bias
        converted to joint torques, ``h(q') = J^T c(theta, J q')``, read off by
        polarisation (``h(e1)``, ``h(e2)``, ``h(e1 + e2) - h(e1) - h(e2)``);
        ``(D1, D2) = J^T G(theta)``.
        """
        qq = _pair("q", q)
        theta = self.to_chain(qq)
        d = self.mass_matrix(qq)

        def h(rates: tuple[float, float]) -> NDArray[np.float64]:
            dq = np.broadcast_to(np.array(rates), qq.shape)
            return self.torques_from_chain(self.chain.bias(theta, self.rates_to_chain(dq)))

        h1, h2, h12 = h((1.0, 0.0)), h((0.0, 1.0)), h((1.0, 1.0))
        mixed = h12 - h1 - h2
        grav = self.torques_from_chain(self.chain.gravity(theta))
        return TwoLinkTerms(
            D11=_value(d[..., 0, 0]),
            D12=_value(d[..., 0, 1]),
            D21=_value(d[..., 1, 0]),
            D22=_value(d[..., 1, 1]),
            D111=_value(h1[..., 0]),
            D112=_value(mixed[..., 0]),
            D122=_value(h2[..., 0]),
            D211=_value(h1[..., 1]),
            D212=_value(mixed[..., 1]),
            D222=_value(h2[..., 1]),
            D1=_value(grav[..., 0]),
            D2=_value(grav[..., 1]),
        )

    def printed_terms(self, q: ArrayLike) -> TwoLinkTerms:
        """The papers' printed formulas (:func:`printed_terms`) with this arm's parameters."""
        return printed_terms(q, self.M1, self.M2, self.d1, self.d2, self.g)

    # -- as a system ------------------------------------------------------------

    def system(self, T: ArrayLike | None = None, algorithm: Algorithm = "auto") -> ArmSystem:
        """The arm under constant joint torques ``T`` (default zero) for :func:`rkarm.solve_ivp`.

        State ``y = (q1, q2, q1', q2')`` (the papers order theirs as
        ``(q1 - q1d, q1', q2 - q2d, q2')``). Runs in Rust, no Python per step.
        """
        return ArmSystem(self.chain, T, algorithm=algorithm, relative=True, base_angle=self.base_angle)
