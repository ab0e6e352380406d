"""Issue 16: the arm models' inputs. Generated models and states give a finite result or an rkarm.errors
exception, nothing else; on valid input forward(inverse(qdd)) = qdd and M is symmetric positive definite
(independent cross-checks: the O(n) recursions against each other and against a Cholesky factorisation)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rkarm.errors import InvalidArgumentError, RkarmError, ShapeError
from rkarm.models import LinearArm, PlanarChain, TwoLinkArm

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

any_float = st.floats(allow_nan=True, allow_infinity=True)
hostile = st.one_of(
    any_float,
    st.text(max_size=3),
    st.booleans(),
    st.none(),
    st.lists(any_float, max_size=5),
    st.lists(st.lists(any_float, min_size=1, max_size=3), min_size=1, max_size=3),
    st.lists(st.text(max_size=2), min_size=1, max_size=3),
    st.complex_numbers(allow_nan=False, allow_infinity=False),
    st.integers(),  # beyond 2**1024 no float holds it
    st.lists(st.integers(), min_size=1, max_size=3),
)


def _finite_or_rkarm(call) -> None:
    """The call returns something finite or raises an rkarm.errors exception; anything else fails."""
    try:
        r = call()
    except RkarmError:
        return
    values = r if isinstance(r, tuple) else (r,)
    for v in values:
        if isinstance(v, float | np.ndarray):  # models and systems are checked through their methods
            assert np.all(np.isfinite(v)), r


@SETTINGS
@given(masses=hostile, lengths=hostile, g=hostile)
def test_chain_constructor_hostile(masses, lengths, g) -> None:
    _finite_or_rkarm(lambda: PlanarChain(masses, lengths, g))


@SETTINGS
@given(
    n=st.integers(1, 5),
    scale=st.floats(1e-300, 1e300),
    theta=hostile,
    dtheta=hostile,
    tau=st.one_of(st.none(), hostile),
    algorithm=st.sampled_from(["auto", "recursive", "cholesky", "foo", 3, None]),
)
def test_chain_methods_hostile(n, scale, theta, dtheta, tau, algorithm) -> None:
    arm = PlanarChain(np.full(n, scale), np.full(n, 1.0))
    for call in (
        lambda: arm.mass_matrix(theta),
        lambda: arm.gravity(theta),
        lambda: arm.positions(theta),
        lambda: arm.end_effector(theta),
        lambda: arm.bias(theta, dtheta),
        lambda: arm.energy(theta, dtheta),
        lambda: arm.forward_dynamics(theta, dtheta, tau, algorithm),
        lambda: arm.inverse_dynamics(theta, dtheta, tau),
        lambda: arm.state_jacobian(theta, dtheta, tau, algorithm),
        lambda: arm.input_jacobian(theta, dtheta, tau, algorithm),
        lambda: arm.state(theta, dtheta),
        lambda: arm.to_relative(theta),
        lambda: arm.system(tau, algorithm),
    ):
        _finite_or_rkarm(call)


@SETTINGS
@given(
    n=st.integers(1, 4),
    masses=st.lists(st.floats(1e-300, 1e300), min_size=4, max_size=4),
    lengths=st.lists(st.floats(1e-300, 1e300), min_size=4, max_size=4),
    state=st.lists(st.floats(-1e300, 1e300), min_size=12, max_size=12),
)
def test_extreme_but_valid_numbers_give_finite_results_or_overflow_errors(n, masses, lengths, state) -> None:
    arm = PlanarChain(masses[:n], lengths[:n])
    th, dth, tau = (np.array(state[4 * i : 4 * i + n]) for i in range(3))
    for call in (
        lambda: arm.mass_matrix(th),
        lambda: arm.forward_dynamics(th, dth, tau),
        lambda: arm.forward_dynamics(th, dth, tau, "cholesky"),
        lambda: arm.inverse_dynamics(th, dth, tau),
        lambda: arm.kinetic_energy(th, dth),
        lambda: arm.linearize(th, dth, tau),
    ):
        _finite_or_rkarm(call)


@SETTINGS
@given(M1=hostile, M2=hostile, d1=hostile, g=hostile, upright=hostile, q=hostile, dq=hostile)
def test_two_link_arm_hostile(M1, M2, d1, g, upright, q, dq) -> None:
    _finite_or_rkarm(lambda: TwoLinkArm(M1, M2, d1, 1.0, g, upright))
    arm = TwoLinkArm()
    for call in (
        lambda: arm.mass_matrix(q),
        lambda: arm.forward_dynamics(q, dq, None),
        lambda: arm.inverse_dynamics(q, dq, dq),
        lambda: arm.terms(q).D11,
        lambda: arm.printed_terms(q).D1,
        lambda: arm.energy(q, dq),
    ):
        _finite_or_rkarm(call)


@SETTINGS
@given(params=st.lists(hostile, min_size=6, max_size=6), y0=hostile, t=hostile)
def test_linear_arm_hostile(params, y0, t) -> None:
    _finite_or_rkarm(lambda: LinearArm(*params))
    _finite_or_rkarm(lambda: LinearArm(*params, y0=y0))
    arm = LinearArm(0.8, 0.6, 0.5, 0.3, 0.9, 0.2)
    _finite_or_rkarm(lambda: arm.exact(t))
    _finite_or_rkarm(lambda: arm.exact([1.0], y0=y0))


@SETTINGS
@given(
    n=st.integers(1, 7),
    data=st.data(),
)
def test_forward_inverts_inverse_and_M_is_spd(n, data) -> None:
    masses = data.draw(st.lists(st.floats(0.1, 10.0), min_size=n, max_size=n))
    lengths = data.draw(st.lists(st.floats(0.1, 2.0), min_size=n, max_size=n))
    vec = st.lists(st.floats(-3.0, 3.0), min_size=n, max_size=n)
    th, dth, ddth = (np.array(data.draw(vec)) for _ in range(3))
    arm = PlanarChain(masses, lengths)
    M = arm.mass_matrix(th)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.max(np.abs(M)))
    np.linalg.cholesky(M)  # raises LinAlgError unless positive definite
    assert np.min(np.linalg.eigvalsh(M)) > 0
    tau = arm.inverse_dynamics(th, dth, ddth)
    # M qdd + c + G from the matrix form (independent of the Newton-Euler recursion)
    np.testing.assert_allclose(tau, M @ ddth + arm.bias(th, dth) + arm.gravity(th), atol=1e-9 * (1 + np.abs(tau).max()))
    cond = np.linalg.cond(M)
    for algorithm in ("recursive", "cholesky", "auto"):
        back = arm.forward_dynamics(th, dth, tau, algorithm)
        np.testing.assert_allclose(back, ddth, atol=1e-11 * cond * (1 + np.abs(ddth).max()), err_msg=algorithm)


@SETTINGS
@given(q=st.lists(st.floats(-3, 3), min_size=2, max_size=2), dq=st.lists(st.floats(-3, 3), min_size=2, max_size=2))
def test_two_link_forward_inverts_inverse(q, dq) -> None:
    arm = TwoLinkArm()
    ddq = np.array([0.3, -0.7])
    np.testing.assert_allclose(arm.forward_dynamics(q, dq, arm.inverse_dynamics(q, dq, ddq)), ddq, atol=1e-9)
    D = arm.mass_matrix(q)
    assert np.allclose(D, D.T) and np.min(np.linalg.eigvalsh(D)) > 0


# --- the classes, one example each (docs/reliability.md) ----------------------------------------------


def test_examples_name_the_argument() -> None:
    arm = PlanarChain([1.0, 2.0], [1.0, 0.5])
    cases = [
        (lambda: PlanarChain([float("nan"), 1.0], [1.0, 1.0]), InvalidArgumentError, "masses: entry 0 is NaN"),
        (lambda: PlanarChain([1.0, -1.0], [1.0, 1.0]), InvalidArgumentError, "masses: entry 1 is -1"),
        (lambda: PlanarChain([1.0], [0.0]), InvalidArgumentError, "lengths: entry 0 is 0"),
        (lambda: PlanarChain("ab", [1.0]), InvalidArgumentError, "masses: expected real numbers, got text"),
        (lambda: PlanarChain([True], [1.0]), InvalidArgumentError, "masses: expected real numbers, got booleans"),
        (lambda: PlanarChain([], []), InvalidArgumentError, "at least one link"),
        (lambda: PlanarChain([[1.0, 1.0]], [[1.0, 1.0]]), ShapeError, "masses: expected a 1-d array"),
        (lambda: PlanarChain([1.0], [1.0], g="9.81"), InvalidArgumentError, "g: must be a finite number"),
        (lambda: arm.mass_matrix([0.0, float("nan")]), InvalidArgumentError, "theta: entries must be finite"),
        (lambda: arm.bias([0.0, 0.0], [0.0, float("inf")]), InvalidArgumentError, "dtheta: entries must be finite"),
        (lambda: arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], "ab"), InvalidArgumentError, "tau: expected real"),
        (lambda: arm.forward_dynamics([0.0, 0.0, 0.0], [0.0, 0.0]), ShapeError, r"theta: expected shape \(2,\)"),
        (lambda: arm.forward_dynamics([0.0, 0.0], [0.0, 0.0], None, 3), InvalidArgumentError, "algorithm"),
        (lambda: arm.inverse_dynamics(np.zeros((3, 2)), np.zeros(2), np.zeros(2)), ShapeError, "dtheta: has shape"),
        (lambda: arm.state([0.0, 0.0], "x"), InvalidArgumentError, "dtheta: expected real numbers"),
        (lambda: arm.kinetic_energy([0.0, 0.0], [1e200, 0.0]), InvalidArgumentError, "kinetic_energy: the result"),
        (lambda: TwoLinkArm(M1=float("nan")), InvalidArgumentError, "M1: must be a finite number > 0"),
        (lambda: TwoLinkArm(upright="no"), InvalidArgumentError, "upright: must be True or False"),
        (lambda: TwoLinkArm().forward_dynamics([0.0, float("nan")], [0.0, 0.0]), InvalidArgumentError, "q: entries"),
        (lambda: LinearArm(1, 1, 1, 1, 1, "x"), InvalidArgumentError, "B20: must be a finite number"),
        (lambda: LinearArm(1, 1, 1, 1, 1, 1).exact([[0.0, 1.0]]), ShapeError, "t: expected a scalar or a 1-d"),
        (lambda: LinearArm(1, -100, 1, 1, 1, 1).exact([100.0]), InvalidArgumentError, "exact: the result overflows"),
    ]
    for call, cls, match in cases:
        with pytest.raises(cls, match=match):
            call()


def test_huge_n_is_refused_before_allocating() -> None:
    n = 20_000
    arm = PlanarChain(np.ones(n), np.ones(n))
    with pytest.raises(InvalidArgumentError, match=r"mass_matrix: the result would have 4e\+08 entries"):
        arm.mass_matrix(np.zeros(n))
    with pytest.raises(InvalidArgumentError, match="state_jacobian"):
        arm.state_jacobian(np.zeros(n), np.zeros(n))
    with pytest.raises(InvalidArgumentError, match="cholesky"):
        arm.forward_dynamics(np.zeros(n), np.zeros(n), None, "cholesky")
    assert np.all(np.isfinite(arm.forward_dynamics(np.zeros(n), np.zeros(n))))  # O(n): no (n, n) matrix
