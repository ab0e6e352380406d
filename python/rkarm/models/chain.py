"""The planar n-link chain (Baccouch & Sun 2024): point masses at the ends of
massless links, absolute angles from the x-axis, gravity along -y.

Shapes: every state argument (``theta``, ``dtheta``, ``ddtheta``, ``tau``) is
``(n,)`` for one state or ``(B, n)`` for a batch of B states; all state
arguments of one call have the same shape, and the result has the same
leading axis. Batches are computed in Rust with the GIL released.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import flag
from ..errors import InvalidArgumentError, ShapeError
from ..systems import BuiltinSystem
from ._checks import algorithm as _algorithm
from ._checks import core_floats, finite_result, floats, number, optional_floats, result_size

__all__ = [
    "ALGORITHMS",
    "ArmSystem",
    "PlanarChain",
    "absolute_to_relative",
    "relative_to_absolute",
    "torque_absolute_to_relative",
    "torque_relative_to_absolute",
]

Algorithm = Literal["auto", "recursive", "cholesky"]

#: Forward-dynamics algorithms: "recursive" is the O(n) articulated-body
#: recursion, "cholesky" forms M and solves by Cholesky (O(n^3)); "auto" is
#: the closed form for two links and the recursion otherwise (the fastest at
#: every n the core measured, 1 to 1000).
ALGORITHMS: tuple[str, ...] = ("auto", "recursive", "cholesky")


def _vector(name: str, x: ArrayLike) -> NDArray[np.float64]:
    # non-finite entries are left to the core, whose message names the entry and the rule (> 0, finite)
    v = floats(name, x, finite=False)
    if v.ndim != 1:
        raise ShapeError(f"{name}: expected a 1-d array (one entry per link), got shape {v.shape}")
    return v


def absolute_to_relative(x: ArrayLike) -> NDArray[np.float64]:
    """Absolute angles (or rates, or accelerations) to relative joint ones.

    ``q[..., 0] = theta[..., 0]``, ``q[..., k] = theta[..., k] - theta[..., k-1]``.
    Shape ``(n,)`` or ``(B, n)``, returned alike.
    """
    return _core.chain_convert("absolute-to-relative", floats("x", x))


def relative_to_absolute(x: ArrayLike) -> NDArray[np.float64]:
    """Relative joint angles (or rates, or accelerations) to absolute ones:
    ``theta[..., k] = q[..., 0] + ... + q[..., k]``. Shape ``(n,)`` or ``(B, n)``."""
    return _core.chain_convert("relative-to-absolute", floats("x", x))


def torque_relative_to_absolute(x: ArrayLike) -> NDArray[np.float64]:
    """Joint (motor) torques T to the absolute generalized forces tau:
    ``tau[k] = T[k] - T[k+1]`` (``tau[n-1] = T[n-1]``), by virtual work
    ``sum tau . dtheta = sum T . dq``. Shape ``(n,)`` or ``(B, n)``."""
    return _core.chain_convert("torque-relative-to-absolute", floats("x", x))


def torque_absolute_to_relative(x: ArrayLike) -> NDArray[np.float64]:
    """Absolute generalized forces tau to joint torques T:
    ``T[k] = tau[k] + ... + tau[n-1]``. Shape ``(n,)`` or ``(B, n)``."""
    return _core.chain_convert("torque-absolute-to-relative", floats("x", x))


class PlanarChain:
    """A planar chain of n massless links with a point mass at the end of each.

    The model of Baccouch & Sun, *PID controller for an n-link revolute robot
    manipulator*, Int. J. Robot. Eng. 2024: link i has length ``l_i`` and
    carries the point mass ``m_i`` at its outer end; the base is at the
    origin; ``theta_i`` is the ABSOLUTE angle of link i from the x-axis;
    gravity ``g`` acts along -y. Lagrange's equations give

    ``M(theta) theta'' + c(theta, theta') + G(theta) = tau`` with
    ``M_kq = l_k l_q cos(theta_k - theta_q) S_max(k,q)``,
    ``c_k = sum_q l_k l_q sin(theta_k - theta_q) S_max(k,q) theta'_q^2``,
    ``G_k = g l_k cos(theta_k) S_k`` and ``S_j = sum_{i >= j} m_i``.

    (The paper prints ``S_min(k,q)``; only ``S_max`` is the kinetic energy's
    matrix, see ``docs/models.md``.) ``tau`` are the generalized forces of the
    absolute angles; motor torques at the joints convert with
    :meth:`torque_to_absolute`.

    Parameters
    ----------
    masses : array_like, shape (n,)
        Point masses m_i > 0 (finite), n >= 1.
    lengths : array_like, shape (n,)
        Link lengths l_i > 0 (finite).
    g : float, default 9.81
        Gravitational acceleration along -y (any finite value, 0 for none).

    Raises
    ------
    InvalidArgumentError
        A non-positive or non-finite mass or length (the message names
        ``masses`` or ``lengths`` and the entry), a non-finite ``g``.
    ShapeError
        ``masses`` and ``lengths`` of different lengths, or not 1-d.

    Examples
    --------
    >>> import numpy as np
    >>> from rkarm.models import PlanarChain
    >>> arm = PlanarChain([1.0, 0.5], [1.0, 0.8])
    >>> theta, dtheta = np.array([0.3, 1.2]), np.array([0.0, 0.5])
    >>> dd = arm.forward_dynamics(theta, dtheta, [2.0, 0.0])
    >>> bool(np.allclose(arm.inverse_dynamics(theta, dtheta, dd), [2.0, 0.0]))
    True
    >>> arm.forward_dynamics(np.zeros((5, 2)), np.zeros((5, 2))).shape  # a batch
    (5, 2)
    """

    def __init__(self, masses: ArrayLike, lengths: ArrayLike, g: float = 9.81) -> None:
        m = _vector("masses", masses)
        lens = _vector("lengths", lengths)
        if m.size == 0:
            raise InvalidArgumentError("masses: the chain needs at least one link")
        if lens.shape != m.shape:
            raise ShapeError(f"lengths: has {lens.size} entries but masses has {m.size}; give one length per link")
        self._core = _core.CorePlanarChain(m.tolist(), lens.tolist(), number("g", g))

    # -- parameters -------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of links."""
        return int(self._core.n)

    @property
    def masses(self) -> NDArray[np.float64]:
        """Point masses m_i, shape (n,)."""
        return np.array(self._core.masses)

    @property
    def lengths(self) -> NDArray[np.float64]:
        """Link lengths l_i, shape (n,)."""
        return np.array(self._core.lengths)

    @property
    def g(self) -> float:
        """Gravitational acceleration (along -y)."""
        return float(self._core.g)

    def __repr__(self) -> str:
        return f"PlanarChain(masses={self.masses.tolist()}, lengths={self.lengths.tolist()}, g={self.g})"

    # -- kinematics and energy --------------------------------------------------

    def positions(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Positions of the masses, shape ``(n, 2)`` (or ``(B, n, 2)``).

        Row i is the outer end of link i: rows 0..n-2 are the joints after the
        base (which is at the origin), row n-1 is the end effector.
        """
        return finite_result("positions", "theta", self._core.positions(core_floats("theta", theta)))

    def frame_origins(self, theta: ArrayLike) -> NDArray[np.float64]:
        """The points to draw the arm through, in 3-D: the base, then the far end of every link,
        shape ``(n + 1, 3)`` (or ``(B, n + 1, 3)``); z = 0 for the planar chain. What the core's
        ``ArmModel`` trait asks every arm for, so that a drawing made from it serves any arm.

        >>> import numpy as np
        >>> from rkarm.models import PlanarChain
        >>> PlanarChain(masses=[1.0, 1.0], lengths=[1.0, 0.5]).frame_origins([0.0, np.pi / 2]).round(12)
        array([[0. , 0. , 0. ],
               [1. , 0. , 0. ],
               [1. , 0.5, 0. ]])
        """
        return finite_result("frame_origins", "theta", self._core.frame_origins(core_floats("theta", theta)))

    def end_effector(self, theta: ArrayLike) -> NDArray[np.float64]:
        """The end effector ``sum_j l_j (cos theta_j, sin theta_j)``, shape ``(2,)`` (or ``(B, 2)``)."""
        return finite_result("end_effector", "theta", self._core.end_effector(core_floats("theta", theta)))

    def velocities(self, theta: ArrayLike, dtheta: ArrayLike) -> NDArray[np.float64]:
        """Velocities of the masses, shape ``(n, 2)`` (or ``(B, n, 2)``)."""
        return finite_result(
            "velocities", "dtheta", self._core.velocities(core_floats("theta", theta), core_floats("dtheta", dtheta))
        )

    def kinetic_energy(self, theta: ArrayLike, dtheta: ArrayLike) -> float | NDArray[np.float64]:
        """``sum_i m_i |v_i|^2 / 2``: a float, or shape ``(B,)``."""
        return finite_result(
            "kinetic_energy",
            "dtheta",
            self._core.kinetic_energy(core_floats("theta", theta), core_floats("dtheta", dtheta)),
        )

    def potential_energy(self, theta: ArrayLike) -> float | NDArray[np.float64]:
        """``g sum_i m_i y_i`` (zero at the base height): a float, or shape ``(B,)``."""
        return finite_result("potential_energy", "theta", self._core.potential_energy(core_floats("theta", theta)))

    def energy(self, theta: ArrayLike, dtheta: ArrayLike) -> float | NDArray[np.float64]:
        """Kinetic plus potential energy: a float, or shape ``(B,)``."""
        return finite_result(
            "energy", "dtheta", self._core.energy(core_floats("theta", theta), core_floats("dtheta", dtheta))
        )

    # -- the terms of the equations of motion -----------------------------------

    def mass_matrix(self, theta: ArrayLike) -> NDArray[np.float64]:
        """``M(theta)``, symmetric positive definite, shape ``(n, n)`` (or ``(B, n, n)``)."""
        th = core_floats("theta", theta)
        result_size("mass_matrix", th, self.n * self.n)
        return finite_result("mass_matrix", "theta", self._core.mass_matrix(th))

    def bias(self, theta: ArrayLike, dtheta: ArrayLike) -> NDArray[np.float64]:
        """Coriolis/centrifugal ``c(theta, theta')``, shape ``(n,)`` (or ``(B, n)``)."""
        return finite_result(
            "bias", "dtheta", self._core.bias(core_floats("theta", theta), core_floats("dtheta", dtheta))
        )

    def gravity(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Gravity ``G(theta)``, shape ``(n,)`` (or ``(B, n)``)."""
        return finite_result("gravity", "theta", self._core.gravity(core_floats("theta", theta)))

    def forward_dynamics(
        self, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike | None = None, algorithm: Algorithm = "auto"
    ) -> NDArray[np.float64]:
        """``theta'' = M^-1 (tau - c - G)``, shape ``(n,)`` (or ``(B, n)``).

        Parameters
        ----------
        theta, dtheta : array_like, shape (n,) or (B, n)
            Absolute angles and their rates.
        tau : array_like, shape (n,) or (B, n), optional
            Generalized forces of the absolute angles (default zero).
        algorithm : {"auto", "recursive", "cholesky"}
            "recursive": the O(n) articulated-body recursion; "cholesky": M
            and a Cholesky solve, O(n^3). "auto": the closed form for two
            links, the recursion otherwise (the fastest at every n measured,
            ``docs/models.md``).
        """
        th, alg = core_floats("theta", theta), _algorithm(algorithm, ALGORITHMS)
        if alg == "cholesky":
            result_size("forward_dynamics (cholesky)", th, self.n * self.n)
        dd = self._core.forward_dynamics(
            th, core_floats("dtheta", dtheta), optional_floats("tau", tau, finite=False), alg
        )
        return finite_result("forward_dynamics", "dtheta and tau", dd)

    def inverse_dynamics(self, theta: ArrayLike, dtheta: ArrayLike, ddtheta: ArrayLike) -> NDArray[np.float64]:
        """``tau = M theta'' + c + G`` by the O(n) Newton-Euler recursion (in closed form for two links),
        shape ``(n,)`` (or ``(B, n)``)."""
        tau = self._core.inverse_dynamics(
            core_floats("theta", theta), core_floats("dtheta", dtheta), core_floats("ddtheta", ddtheta)
        )
        return finite_result("inverse_dynamics", "dtheta and ddtheta", tau)

    # -- linearisation ----------------------------------------------------------

    def state_jacobian(
        self, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike | None = None, algorithm: Algorithm = "auto"
    ) -> NDArray[np.float64]:
        """``df/dy`` of ``y' = f(y) = [theta', theta'']`` at ``y = [theta, theta']``,
        exact (dual numbers), shape ``(2n, 2n)`` (or ``(B, 2n, 2n)``)."""
        return self._jacobian("state_jacobian", 4 * self.n * self.n, theta, dtheta, tau, algorithm)

    def input_jacobian(
        self, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike | None = None, algorithm: Algorithm = "auto"
    ) -> NDArray[np.float64]:
        """``df/dtau``: zero above, ``M^-1`` below; shape ``(2n, n)`` (or ``(B, 2n, n)``)."""
        return self._jacobian("input_jacobian", 2 * self.n * self.n, theta, dtheta, tau, algorithm)

    def linearize(
        self, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike | None = None, algorithm: Algorithm = "auto"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(A, B)`` of ``dy' = A dy + B dtau`` about the given state (see
        :meth:`state_jacobian`, :meth:`input_jacobian`)."""
        return (
            self._jacobian("state_jacobian", 4 * self.n * self.n, theta, dtheta, tau, algorithm),
            self._jacobian("input_jacobian", 2 * self.n * self.n, theta, dtheta, tau, algorithm),
        )

    def _jacobian(
        self, which: str, size: int, theta: ArrayLike, dtheta: ArrayLike, tau: ArrayLike | None, algorithm: str
    ) -> NDArray[np.float64]:
        th, alg = core_floats("theta", theta), _algorithm(algorithm, ALGORITHMS)
        result_size(which, th, size)
        core_jacobian = getattr(self._core, which)
        jac: NDArray[np.float64] = core_jacobian(
            th, core_floats("dtheta", dtheta), optional_floats("tau", tau, finite=False), alg
        )
        return finite_result(which, "dtheta and tau", jac)

    # -- coordinates ------------------------------------------------------------

    def to_relative(self, theta: ArrayLike) -> NDArray[np.float64]:
        """Absolute angles (rates, accelerations) to relative joint ones, see :func:`absolute_to_relative`."""
        return _core.chain_convert("absolute-to-relative", core_floats("theta", theta), self.n, "theta")

    def to_absolute(self, q: ArrayLike) -> NDArray[np.float64]:
        """Relative joint angles (rates, accelerations) to absolute ones, see :func:`relative_to_absolute`."""
        return _core.chain_convert("relative-to-absolute", core_floats("q", q), self.n, "q")

    def torque_to_absolute(self, torque: ArrayLike) -> NDArray[np.float64]:
        """Joint torques to absolute generalized forces, see :func:`torque_relative_to_absolute`."""
        return _core.chain_convert("torque-relative-to-absolute", core_floats("torque", torque), self.n, "torque")

    def torque_to_relative(self, tau: ArrayLike) -> NDArray[np.float64]:
        """Absolute generalized forces to joint torques, see :func:`torque_absolute_to_relative`."""
        return _core.chain_convert("torque-absolute-to-relative", core_floats("tau", tau), self.n, "tau")

    # -- as a system ------------------------------------------------------------

    def state(self, theta: ArrayLike, dtheta: ArrayLike) -> NDArray[np.float64]:
        """The system state ``y = [theta, theta']``, shape ``(2n,)``."""
        th, dth = floats("theta", theta), floats("dtheta", dtheta)
        if th.shape != (self.n,) or dth.shape != (self.n,):
            raise ShapeError(f"theta, dtheta: expected shape ({self.n},) each, got {th.shape} and {dth.shape}")
        return np.concatenate([th, dth])

    def system(self, tau: ArrayLike | None = None, algorithm: Algorithm = "auto") -> ArmSystem:
        """The free arm under constant ``tau`` as a built-in system for :func:`rkarm.solve_ivp`.

        State ``y = [theta_1..n, theta'_1..n]`` (shape ``(2n,)``), ``tau``
        the constant absolute generalized forces (default zero: the
        unactuated arm). The right-hand side runs in Rust, with no Python call
        per step.

        Examples
        --------
        >>> import numpy as np, rkarm
        >>> arm = rkarm.models.PlanarChain([1.0, 1.0], [1.0, 1.0])
        >>> y0 = arm.state([0.0, 0.5], [0.0, 0.0])
        >>> res = rkarm.solve_ivp(arm.system(), (0.0, 1.0), y0, method="DOP853", rtol=1e-10, atol=1e-10)
        >>> e = arm.energy(res.y[:2].T, res.y[2:].T)
        >>> bool(np.ptp(e) < 1e-8)
        True
        """
        return ArmSystem(self, tau, algorithm=algorithm)


class ArmSystem(BuiltinSystem):
    """A :class:`PlanarChain` under constant torque, integrated in Rust.

    Absolute coordinates: state ``[theta, theta']``, ``tau`` the absolute
    generalized forces. With ``relative=True``: state ``[q, q']`` with
    ``theta_k = base_angle + q_1 + ... + q_k`` and ``tau`` the joint torques
    (what :class:`rkarm.models.TwoLinkArm` uses).

    Parameters
    ----------
    chain : PlanarChain
    tau : array_like, shape (n,), optional
        Constant forces (default zero).
    algorithm : {"auto", "recursive", "cholesky"}
    relative : bool, default False
    base_angle : float, default 0.0
        Only with ``relative``: the absolute angle of the zero joint angle of link 1.
    """

    def __init__(
        self,
        chain: PlanarChain,
        tau: ArrayLike | None = None,
        *,
        algorithm: Algorithm = "auto",
        relative: bool = False,
        base_angle: float = 0.0,
    ) -> None:
        if not isinstance(chain, PlanarChain):
            raise InvalidArgumentError(f"chain: expected a PlanarChain, got {type(chain).__name__}")
        _algorithm(algorithm, ALGORITHMS)
        t = np.zeros(chain.n) if tau is None else _vector("tau", tau)
        if t.shape != (chain.n,):
            raise ShapeError(f"tau: expected shape ({chain.n},), one entry per link, got {t.shape}")
        self.chain = chain
        self.tau = t
        self.relative = flag("relative", relative)
        self.base_angle = number("base_angle", base_angle)
        self._core = _core.CoreSystem.planar_arm(
            chain._core, np.ascontiguousarray(t), algorithm, self.relative, self.base_angle
        )
