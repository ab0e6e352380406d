"""rkarm.models: the planar chain, the papers' linear and nonlinear 2-link arms.

Independent references used here (none shares code with the core's dynamics):
- M from the position Jacobians, M = sum_i m_i J_i^T J_i, written in numpy below;
- the textbook closed form of the 2-link arm (Spong, Hutchinson & Vidyasagar,
  *Robot Modeling and Control*, sec. 7.4.1, point masses at the link ends),
  in relative and in absolute angles, written out below;
- Pinocchio (``pin``): its articulated-body algorithm, RNEA and CRBA on the
  same chain built from revolute joints;
- the linear arm: SciPy's ``expm`` of the augmented matrix and a DOP853
  integration at rtol = atol = 1e-12;
- the papers' printed exact solution (rkarm.models.PRINTED) and D terms.
"""

from __future__ import annotations

import doctest
import importlib
import itertools
import math
import re
from fractions import Fraction

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import expm

import rkarm
from rkarm.errors import InvalidArgumentError, ShapeError
from rkarm.models import (
    PRINTED,
    LinearArm,
    PlanarChain,
    TwoLinkArm,
    absolute_to_relative,
    compare_printed,
    printed_terms,
    relative_to_absolute,
    torque_absolute_to_relative,
    torque_relative_to_absolute,
)

ALGS = ("auto", "recursive", "cholesky")  # "auto": the closed form for two links, else "recursive"


def random_chain(rng: np.random.Generator, n: int, g: float = 9.81) -> PlanarChain:
    return PlanarChain(rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 1.5, n), g)


def random_states(rng: np.random.Generator, n: int, b: int | None = None):
    shape = (n,) if b is None else (b, n)
    return rng.uniform(-np.pi, np.pi, shape), rng.uniform(-2, 2, shape), rng.uniform(-5, 5, shape)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def mass_matrix_from_jacobians(m: np.ndarray, lens: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Reference M: mass i sits at p_i = sum_{j<=i} l_j (cos, sin) theta_j, so its
    Jacobian has columns l_j (-sin, cos) theta_j for j <= i, and T = 1/2 sum m_i |J_i theta'|^2."""
    n = len(m)
    M = np.zeros((n, n))
    for i in range(n):
        J = np.zeros((2, n))
        J[0, : i + 1] = -lens[: i + 1] * np.sin(theta[: i + 1])
        J[1, : i + 1] = lens[: i + 1] * np.cos(theta[: i + 1])
        M += m[i] * J.T @ J
    return M


# -- the free arm: energy ---------------------------------------------------------


def test_energy_of_the_free_arm_is_conserved_at_the_methods_order() -> None:
    """RK4 with fixed h: the energy error falls like h^4 (ratio 16 per halving)
    once h is in the asymptotic range (h = 0.02 -> 0.01 still gives a ratio of 24)."""
    arm = PlanarChain([1.0, 0.7, 0.4], [1.0, 0.8, 0.6])
    y0 = arm.state([0.3, -0.5, 1.0], [0.5, -1.0, 0.8])
    e0 = arm.energy(y0[:3], y0[3:])
    drifts = []
    for h in (0.005, 0.0025, 0.00125):
        res = rkarm.solve_ivp(arm.system(), (0.0, 4.0), y0, method="RK4", h=h)
        assert res.status == 0
        e = arm.energy(res.y[:3].T, res.y[3:].T)
        drifts.append(float(np.max(np.abs(e - e0))))
    slopes = [math.log2(a / b) for a, b in itertools.pairwise(drifts)]
    assert all(3.6 < s < 4.4 for s in slopes), (drifts, slopes)
    assert drifts[-1] < 1e-7 * abs(e0)


def test_free_arm_system_equals_forward_dynamics_and_a_python_callable() -> None:
    rng = np.random.default_rng(1)
    arm = random_chain(rng, 4)
    tau = rng.uniform(-2, 2, 4)
    theta, dtheta, _ = random_states(rng, 4)
    y = arm.state(theta, dtheta)
    for alg in ALGS:
        f = arm.system(tau, algorithm=alg)(0.0, y)
        assert np.array_equal(f[:4], dtheta)
        assert np.array_equal(f[4:], arm.forward_dynamics(theta, dtheta, tau, algorithm=alg))

    def py(t, y):
        return np.concatenate([y[4:], arm.forward_dynamics(y[:4], y[4:], tau)])

    built = rkarm.solve_ivp(arm.system(tau), (0.0, 1.0), y, method="RK4", h=0.01)
    called = rkarm.solve_ivp(py, (0.0, 1.0), y, method="RK4", h=0.01)
    assert np.array_equal(built.y, called.y)


# -- the mass matrix ----------------------------------------------------------------


def test_mass_matrix_is_symmetric_positive_definite_over_random_arms() -> None:
    """A seeded property test: 300 random arms and states, including aligned
    links (where the paper's printed min-form is indefinite)."""
    rng = np.random.default_rng(2)
    for case in range(300):
        n = int(rng.integers(1, 13))
        m, lens = rng.uniform(0.05, 10.0, n), rng.uniform(0.05, 3.0, n)
        arm = PlanarChain(m, lens, g=float(rng.uniform(-10, 10)))
        theta = np.full(n, rng.uniform(-np.pi, np.pi)) if case % 5 == 0 else rng.uniform(-4 * np.pi, 4 * np.pi, n)
        M = arm.mass_matrix(theta)
        assert np.array_equal(M, M.T)
        eig = np.linalg.eigvalsh(M)
        assert eig[0] > 1e-12 * eig[-1], (case, eig)
        np.linalg.cholesky(M)
        assert rel_err(M, mass_matrix_from_jacobians(m, lens, theta)) < 1e-12
        dtheta = rng.uniform(-3, 3, n)
        assert math.isclose(0.5 * dtheta @ M @ dtheta, arm.kinetic_energy(theta, dtheta), rel_tol=1e-12)


def test_two_link_chain_matches_the_textbook_closed_form() -> None:
    """Spong et al., sec. 7.4.1 (point masses at the link ends, q relative, from the x-axis):
    M11 = m1 l1^2 + m2 (l1^2 + l2^2 + 2 l1 l2 cos q2), M12 = m2 (l2^2 + l1 l2 cos q2), M22 = m2 l2^2,
    c = (-m2 l1 l2 sin q2 (2 q1' q2' + q2'^2), m2 l1 l2 sin q2 q1'^2),
    G = ((m1 + m2) g l1 cos q1 + m2 g l2 cos(q1 + q2), m2 g l2 cos(q1 + q2));
    and in absolute angles M = [[(m1+m2) l1^2, m2 l1 l2 cos(t1-t2)], [., m2 l2^2]],
    c = (m2 l1 l2 sin(t1-t2) t2'^2, -m2 l1 l2 sin(t1-t2) t1'^2), G = ((m1+m2) g l1 cos t1, m2 g l2 cos t2)."""
    rng = np.random.default_rng(3)
    J = np.array([[1.0, 0.0], [1.0, 1.0]])
    for _ in range(50):
        (m1, m2), (l1, l2), g = rng.uniform(0.2, 5, 2), rng.uniform(0.2, 3, 2), rng.uniform(0, 20)
        arm = PlanarChain([m1, m2], [l1, l2], g)
        theta, dtheta = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)
        t1, t2 = theta
        s12, c12 = math.sin(t1 - t2), math.cos(t1 - t2)
        M_abs = np.array([[(m1 + m2) * l1**2, m2 * l1 * l2 * c12], [m2 * l1 * l2 * c12, m2 * l2**2]])
        c_abs = np.array([m2 * l1 * l2 * s12 * dtheta[1] ** 2, -m2 * l1 * l2 * s12 * dtheta[0] ** 2])
        G_abs = np.array([(m1 + m2) * g * l1 * math.cos(t1), m2 * g * l2 * math.cos(t2)])
        assert rel_err(arm.mass_matrix(theta), M_abs) < 1e-13
        assert np.max(np.abs(arm.bias(theta, dtheta) - c_abs)) < 1e-12 * (1 + np.max(np.abs(c_abs)))
        assert np.max(np.abs(arm.gravity(theta) - G_abs)) < 1e-12 * (1 + np.max(np.abs(G_abs)))
        # relative angles: q = (t1, t2 - t1), D = J^T M J, torques T = J^T tau
        q, dq = arm.to_relative(theta), arm.to_relative(dtheta)
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        M_rel = np.array(
            [
                [m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * c2), m2 * (l2**2 + l1 * l2 * c2)],
                [m2 * (l2**2 + l1 * l2 * c2), m2 * l2**2],
            ]
        )
        c_rel = np.array([-m2 * l1 * l2 * s2 * (2 * dq[0] * dq[1] + dq[1] ** 2), m2 * l1 * l2 * s2 * dq[0] ** 2])
        G_rel = np.array(
            [
                (m1 + m2) * g * l1 * math.cos(q[0]) + m2 * g * l2 * math.cos(q[0] + q[1]),
                m2 * g * l2 * math.cos(q[0] + q[1]),
            ]
        )
        assert rel_err(J.T @ arm.mass_matrix(theta) @ J, M_rel) < 1e-12
        assert np.max(np.abs(arm.torque_to_relative(arm.bias(theta, dtheta)) - c_rel)) < 1e-12 * (1 + abs(c_rel).max())
        assert np.max(np.abs(arm.torque_to_relative(arm.gravity(theta)) - G_rel)) < 1e-12 * (1 + abs(G_rel).max())


# -- forward and inverse dynamics ------------------------------------------------------


@pytest.mark.parametrize("alg", ALGS)
def test_inverse_dynamics_undoes_forward_dynamics(alg: str) -> None:
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 7, 50, 200):
        arm = random_chain(rng, n)
        theta, dtheta, tau = random_states(rng, n, 8)
        dd = arm.forward_dynamics(theta, dtheta, tau, algorithm=alg)
        back = arm.inverse_dynamics(theta, dtheta, dd)
        scale = max(1.0, np.max(np.abs(tau)), np.max(np.abs(arm.bias(theta, dtheta) + arm.gravity(theta))))
        assert np.max(np.abs(back - tau)) / scale < 1e-10, (alg, n)
        # and M theta'' + c + G = tau with the separately formed terms
        M = arm.mass_matrix(theta)
        lhs = np.einsum("bij,bj->bi", M, dd) + arm.bias(theta, dtheta) + arm.gravity(theta)
        assert np.max(np.abs(lhs - tau)) / scale < 1e-9, (alg, n)


def test_recursive_and_cholesky_agree_up_to_n_500() -> None:
    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 6, 20, 100, 500):
        arm = random_chain(rng, n)
        theta, dtheta, tau = random_states(rng, n, 3)
        fast = arm.forward_dynamics(theta, dtheta, tau, algorithm="recursive")
        dense = arm.forward_dynamics(theta, dtheta, tau, algorithm="cholesky")
        for b in range(3):
            assert rel_err(fast[b], dense[b]) < 1e-10, n
        if n != 2:  # "auto" is the recursion but for two links
            assert np.array_equal(arm.forward_dynamics(theta, dtheta, tau), fast)


def test_two_link_closed_form_against_60_digit_arithmetic() -> None:
    """ "auto" for two links (the closed form) against M^-1 (tau - c - G) in 60-digit arithmetic (mpmath,
    from the model's formulas and the same double inputs), on random chains and on the ill-conditioned
    pose: a light inner mass (1e-6) with the links within 1e-3 rad of alignment."""
    mp = pytest.importorskip("mpmath").mp
    mp.dps = 60
    rng = np.random.default_rng(21)
    worst = {alg: {False: 0.0, True: 0.0} for alg in ALGS}
    for case in range(200):
        ill = case % 2 == 1
        lengths = rng.uniform(0.5, 1.5, 2)
        masses = np.array([1e-6, 1.0]) if ill else rng.uniform(0.5, 2.0, 2)
        theta = rng.uniform(-np.pi, np.pi, 2)
        if ill:
            theta[1] = theta[0] + rng.uniform(-1e-3, 1e-3)
        dtheta, tau = rng.uniform(-2, 2, 2), rng.uniform(-5, 5, 2)
        arm = rkarm.models.PlanarChain(masses, lengths, 9.81)
        th, w, u, ln, m = ([mp.mpf(float(x)) for x in v] for v in (theta, dtheta, tau, lengths, masses))
        g, s1, k, d = mp.mpf(9.81), m[0] + m[1], m[1] * ln[0] * ln[1], th[0] - th[1]
        M = mp.matrix([[s1 * ln[0] ** 2, k * mp.cos(d)], [k * mp.cos(d), m[1] * ln[1] ** 2]])
        r = mp.matrix(
            [
                u[0] - k * mp.sin(d) * w[1] ** 2 - g * s1 * ln[0] * mp.cos(th[0]),
                u[1] + k * mp.sin(d) * w[0] ** 2 - g * m[1] * ln[1] * mp.cos(th[1]),
            ]
        )
        x = mp.lu_solve(M, r)
        exact = np.array([float(x[0]), float(x[1])])
        for alg in ALGS:
            got = arm.forward_dynamics(theta, dtheta, tau, algorithm=alg)
            worst[alg][ill] = max(worst[alg][ill], float(np.max(np.abs(got - exact)) / np.max(np.abs(exact))))
    assert worst["auto"][False] < 1e-14 and worst["auto"][True] < 1e-12, worst
    # the ill-conditioned pose is where the closed form's det M = k^2 (m1/m2 + sin^2 d) pays
    assert worst["auto"][True] < worst["recursive"][True] / 10 and worst["auto"][True] < worst["cholesky"][True] / 10


def pin_chain(m: np.ndarray, lens: np.ndarray, g: float):
    """The same chain in Pinocchio: revolute-Z joints, a point mass at each link end."""
    model = pin.Model()
    parent = 0
    for k in range(len(m)):
        offset = np.array([lens[k - 1] if k else 0.0, 0.0, 0.0])
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), offset), f"j{k}")
        model.appendBodyToJoint(
            jid, pin.Inertia(m[k], np.array([lens[k], 0.0, 0.0]), np.zeros((3, 3))), pin.SE3.Identity()
        )
        parent = jid
    model.gravity.linear = np.array([0.0, -g, 0.0])
    return model, model.createData()


def test_dynamics_match_pinocchio() -> None:
    """Pinocchio's ABA, RNEA and CRBA on the chain, in relative joint angles
    and joint torques, converted with rkarm's conversions."""
    rng = np.random.default_rng(6)
    for n in (1, 2, 6, 30):
        m, lens = rng.uniform(0.5, 2, n), rng.uniform(0.5, 1.5, n)
        arm = PlanarChain(m, lens, 9.81)
        model, data = pin_chain(m, lens, 9.81)
        L = np.tril(np.ones((n, n)))  # theta = L q
        for _ in range(5):
            theta, dtheta, tau = random_states(rng, n)
            q, v, T = arm.to_relative(theta), arm.to_relative(dtheta), arm.torque_to_relative(tau)
            ours = arm.forward_dynamics(theta, dtheta, tau)
            assert rel_err(ours, arm.to_absolute(pin.aba(model, data, q, v, T))) < 1e-10, n
            assert (
                rel_err(
                    arm.torque_to_relative(arm.inverse_dynamics(theta, dtheta, ours)),
                    pin.rnea(model, data, q, v, arm.to_relative(ours)),
                )
                < 1e-10
            )
            crba = pin.crba(model, data, q)
            crba = np.triu(crba) + np.triu(crba, 1).T
            assert rel_err(L.T @ arm.mass_matrix(theta) @ L, crba) < 1e-12
            grav = pin.computeGeneralizedGravity(model, data, q)
            assert np.max(np.abs(arm.torque_to_relative(arm.gravity(theta)) - grav)) < 1e-10 * (1 + abs(grav).max())


# -- batches, conversions, Jacobians ------------------------------------------------------


def test_batch_results_equal_one_by_one_results_exactly() -> None:
    rng = np.random.default_rng(7)
    n, B = 5, 7
    arm = random_chain(rng, n)
    theta, dtheta, tau = random_states(rng, n, B)
    ddtheta = rng.uniform(-3, 3, (B, n))
    calls = {
        "positions": lambda *a: arm.positions(a[0]),
        "end_effector": lambda *a: arm.end_effector(a[0]),
        "velocities": lambda *a: arm.velocities(a[0], a[1]),
        "kinetic_energy": lambda *a: arm.kinetic_energy(a[0], a[1]),
        "potential_energy": lambda *a: arm.potential_energy(a[0]),
        "energy": lambda *a: arm.energy(a[0], a[1]),
        "mass_matrix": lambda *a: arm.mass_matrix(a[0]),
        "bias": lambda *a: arm.bias(a[0], a[1]),
        "gravity": lambda *a: arm.gravity(a[0]),
        "fd recursive": lambda *a: arm.forward_dynamics(a[0], a[1], a[2], "recursive"),
        "fd cholesky": lambda *a: arm.forward_dynamics(a[0], a[1], a[2], "cholesky"),
        "fd no tau": lambda *a: arm.forward_dynamics(a[0], a[1]),
        "inverse_dynamics": lambda *a: arm.inverse_dynamics(a[0], a[1], a[3]),
        "state_jacobian": lambda *a: arm.state_jacobian(a[0], a[1], a[2]),
        "input_jacobian": lambda *a: arm.input_jacobian(a[0], a[1], a[2], "cholesky"),
        "to_relative": lambda *a: arm.to_relative(a[0]),
        "to_absolute": lambda *a: arm.to_absolute(a[0]),
        "torque_to_relative": lambda *a: arm.torque_to_relative(a[2]),
        "torque_to_absolute": lambda *a: arm.torque_to_absolute(a[2]),
    }
    for name, call in calls.items():
        batched = np.asarray(call(theta, dtheta, tau, ddtheta))
        assert batched.shape[0] == B, name
        for b in range(B):
            single = np.asarray(call(theta[b], dtheta[b], tau[b], ddtheta[b]))
            assert single.shape == batched.shape[1:], name
            assert np.array_equal(batched[b], single), name
    assert isinstance(arm.energy(theta[0], dtheta[0]), float)
    assert np.array_equal(arm.forward_dynamics(theta, dtheta), arm.forward_dynamics(theta, dtheta, np.zeros((B, n))))
    # lists and other dtypes are converted; non-contiguous views too
    assert np.array_equal(arm.mass_matrix(theta[0].tolist()), arm.mass_matrix(theta[0]))
    assert np.array_equal(arm.mass_matrix(np.asfortranarray(theta)), arm.mass_matrix(theta))
    two = TwoLinkArm()
    q = rng.uniform(-3, 3, (B, 2))
    tb = two.terms(q).as_dict()
    for b in range(B):
        for k, v in two.terms(q[b]).as_dict().items():
            assert tb[k][b] == v, k


def test_concurrent_batches_from_threads_give_the_serial_results() -> None:
    """Batches release the GIL; a second thread inside the same chain works with
    its own scratch space (the shared one is taken), and the results are unchanged."""
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(13)
    arm = random_chain(rng, 60)
    batches = [random_states(rng, 60, 2000) for _ in range(8)]
    serial = [arm.forward_dynamics(*b) for b in batches]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(lambda b: arm.forward_dynamics(*b), batches))
    assert all(np.array_equal(a, b) for a, b in zip(serial, threaded, strict=True))


def test_conversions_are_inverse_and_conserve_virtual_work() -> None:
    rng = np.random.default_rng(8)
    theta, dtheta, tau = random_states(rng, 6, 4)
    q, dq = absolute_to_relative(theta), absolute_to_relative(dtheta)
    assert np.allclose(relative_to_absolute(q), theta, rtol=0, atol=1e-14)
    assert np.array_equal(q[:, 1:], theta[:, 1:] - theta[:, :-1]) and np.array_equal(q[:, 0], theta[:, 0])
    T = torque_absolute_to_relative(tau)
    assert np.allclose(torque_relative_to_absolute(T), tau, rtol=0, atol=1e-13)
    # virtual work: tau . dtheta = T . dq
    assert np.allclose(np.sum(tau * dtheta, axis=1), np.sum(T * dq, axis=1), rtol=1e-13, atol=0)
    assert np.allclose(T[:, 0], tau.sum(axis=1), rtol=1e-13)


def test_jacobians_match_finite_differences_and_the_inverse_mass_matrix() -> None:
    rng = np.random.default_rng(9)
    n = 4
    arm = random_chain(rng, n)
    theta, dtheta, tau = random_states(rng, n)

    def f(y):
        return np.concatenate([y[n:], arm.forward_dynamics(y[:n], y[n:], tau)])

    y = arm.state(theta, dtheta)
    A = arm.state_jacobian(theta, dtheta, tau)
    h = 1e-6
    fd = np.column_stack([(f(y + h * e) - f(y - h * e)) / (2 * h) for e in np.eye(2 * n)])
    assert A.shape == (2 * n, 2 * n) and np.max(np.abs(A - fd)) < 1e-6 * (1 + np.max(np.abs(A)))
    assert np.array_equal(A[:n, :n], np.zeros((n, n))) and np.array_equal(A[:n, n:], np.eye(n))
    A2, Bm = arm.linearize(theta, dtheta, tau, algorithm="cholesky")
    assert rel_err(A2, A) < 1e-10
    assert Bm.shape == (2 * n, n) and np.array_equal(Bm[:n], np.zeros((n, n)))
    assert rel_err(Bm[n:], np.linalg.inv(arm.mass_matrix(theta))) < 1e-10


# -- the linear arm --------------------------------------------------------------------------

ROOT_CASES = {
    # (A10, A11, B10, A20, A21, B20, T1, T2, y0), the kinds expected at joints 1 and 2
    "paper": (
        (0.1730, -0.2140, 0.0265, 0.00191844, 0.130321, 0.00935089, 1, 1, (-1, 0, -1, 0)),
        ("complex", "distinct"),
    ),
    "stable complex, repeated": ((4.0, 0.5, 1.0, 1.0, 2.0, 0.5, 1.0, -2.0, (0.3, -1, 2, 0.5)), ("complex", "repeated")),
    "zero stiffness, none at all": (
        (0.0, 0.7, 0.3, 0.0, 0.0, 0.2, 2.0, 1.5, (1, -0.5, -1, 0.25)),
        ("zero-stiffness", "free"),
    ),
    "negative damping, unstable real": (
        (0.0, -0.3, 1.0, -0.5, 0.3, 1.0, 1.0, 1.0, (0, 1, 1, 0)),
        ("zero-stiffness", "distinct"),
    ),
    "near-double root, undamped": (
        (1.0, 2.0 + 1e-7, 1.0, 2.0, 0.0, 0.0, 1.0, 1.0, (1, 0, 0.5, -1)),
        ("distinct", "complex"),
    ),
}


@pytest.mark.parametrize("name", list(ROOT_CASES))
def test_linear_arm_exact_solution_matches_integration_and_expm(name: str) -> None:
    params, kinds = ROOT_CASES[name]
    arm = LinearArm(*params[:8], y0=params[8])
    form = arm.closed_form()
    assert (form.joint1.kind, form.joint2.kind) == kinds
    t = np.linspace(0.0, 5.0, 51)
    exact = arm.exact(t)
    assert exact.shape == (4, 51) and arm.exact(2.0).shape == (4,)
    assert np.allclose(exact[:, 0], arm.y0, rtol=1e-15, atol=1e-15)
    # DOP853 at rtol = atol = 1e-12, rkarm's built-in linear system (no closed form involved)
    res = rkarm.solve_ivp(arm.system(), (0.0, 5.0), arm.y0, method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t)
    scale = max(1.0, float(np.max(np.abs(exact))))
    assert np.max(np.abs(res.y - exact)) < 1e-9 * scale, name
    # the matrix exponential of [[A, b], [0, 0]]
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = arm.A, arm.b
    ref = np.column_stack([(expm(tk * aug) @ np.append(arm.y0, 1.0))[:4] for tk in t])
    assert np.max(np.abs(ref - exact)) < 1e-12 * scale, name


def test_repeated_root_is_the_limit_of_distinct_and_complex_ones() -> None:
    # a critically damped joint written in decimals: 0.2^2 - 4 (0.01) = 6.9e-18 in binary,
    # within its rounding error, so the root is taken as repeated (not two roots 2.6e-9 apart)
    critical = LinearArm(0.01, 0.2, 1.0, 0.0, 0.0, 0.0)
    sol = critical.closed_form().joint1
    assert sol.kind == "repeated" and sol.coefficients["r"] == -0.1
    t = np.linspace(0, 8, 33)
    aug = np.zeros((5, 5))
    aug[:4, :4], aug[:4, 4] = critical.A, critical.b
    ref = np.column_stack([(expm(tk * aug) @ np.append(critical.y0, 1.0))[:4] for tk in t])
    assert np.max(np.abs(critical.exact(t) - ref)) < 1e-11
    base = LinearArm(1.0, 2.0, 1.0, 1.0, 2.0, 1.0).exact(t)
    for eps in (1e-4, 1e-8, -1e-8, -1e-4):
        near = LinearArm(1.0 + eps, 2.0, 1.0, 1.0 - eps, 2.0, 1.0).exact(t)
        assert np.max(np.abs(near - base)) < 20 * abs(eps)


def test_paper_preset_reproduces_the_printed_exact_solution() -> None:
    """Tolerances, and why: the papers print truncated decimals, and their
    joint-2 coefficients were computed from the rounded rates.
    - A number computed directly from the parameters (rates, frequency, the
      joint-1 coefficients, the constants) must agree to 2 units in the last
      printed decimal (one for truncation, one for products of rounded factors:
      0.463502009 = 1.15317919 x 0.401934074, truncated): about 1e-8 or better.
    - c1, c2 of e3 and the e4 coefficients: recomputed from the PRINTED rates
      they agree to 1e-9; from the exact rates they differ by what rounding the
      rates moves them (about 5e-8), which bounds the tolerance below.
    - Two misprints must show: [2008]/[2009]'s rate 0.113404416 (the root is
      0.1134041603; [2012] prints 0.11340416) and [2008]'s 0.463502099."""
    arm = LinearArm.paper()
    values = arm.closed_form().values()
    rows = {(r["key"], r["printed"]): r for r in compare_printed()}
    assert len(rows) == len(PRINTED)

    def unit(printed: str) -> float:
        return 10.0 ** -len(printed.split(".")[1])

    derived = {"e3.fast_coefficient", "e3.slow_coefficient", "e4.fast_coefficient", "e4.slow_coefficient"}
    misprints = {("e3.fast_rate", "-0.113404416"), ("e2.sin", "0.463502099")}
    for (key, printed), row in rows.items():
        diff = abs(float(row["difference"]))
        if (key, printed) in misprints:
            assert diff > 5e-8, (key, printed, diff)
        elif key not in derived:
            assert diff <= 2 * unit(printed), (key, printed, diff)
    # the derived coefficients from the printed, rounded rates and constant
    r1, r2, p = Fraction("-0.11340416"), Fraction("-0.016916839"), Fraction("4.874215508")
    c = -1 - p
    c1, c2 = -r2 * c / (r1 - r2), r1 * c / (r1 - r2)
    assert abs(float(c1) - 1.029908976) < 1e-9 and abs(float(c2) + 6.904124484) < 1e-9
    assert abs(float(r1 * c1) + 0.116795962) < 1e-9 and abs(float(r2 * c2) - 0.116795962) < 1e-9
    # ... and from the exact rates, within the effect of the rounding of the rates
    dr1, dr2 = values["e3.fast_rate"] - float(r1), values["e3.slow_rate"] - float(r2)
    R1, R2, C = values["e3.fast_rate"], values["e3.slow_rate"], -1 - values["e3.constant"]
    # c1 = -R2 C / (R1 - R2): dc1/dR1 = R2 C / (R1-R2)^2, dc1/dR2 = -R1 C / (R1-R2)^2
    bound = (abs(R2 * C) * abs(dr1) + abs(R1 * C) * abs(dr2)) / (R1 - R2) ** 2
    assert 1e-8 < bound < 1e-7
    for key, printed in (("e3.fast_coefficient", 1.029908976), ("e3.slow_coefficient", -6.904124484)):
        assert abs(values[key] - printed) < 1.5 * bound + 1e-9, key
    assert abs(values["e4.fast_coefficient"] + 0.116795962) < 1e-8
    assert abs(values["e4.slow_coefficient"] - 0.116795962) < 1e-8
    assert abs(values["e4.fast_coefficient"] + values["e4.slow_coefficient"]) < 1e-15  # e4(0) = 0


def test_printed_formulas_against_the_exact_solution() -> None:
    """The printed e1..e4 of [2008] (5.9)-(5.10) evaluated as printed, on 0 <= t <= 1:
    e1 and e4 agree to 1e-7; e2 only with the factor 0.107 on its second term
    (the printed [2008]/[2009] form lacks it); e3 to 1e-7 with [2012]'s rate
    0.11340416, to 3e-7 (the misprinted digit times t) with 0.113404416."""
    t = np.linspace(0.0, 1.0, 21)
    ex = LinearArm.paper().exact(t)
    w = 0.401934074
    e, cs, sn = np.exp(0.107 * t), np.cos(w * t), np.sin(w * t)
    bracket = e * (-1.15317919 * cs + 0.306991074 * sn)
    e1 = bracket + 0.15317919
    e2_printed = e * (0.463502009 * sn + 0.123390173 * cs) + bracket
    e2_fixed = e * (0.463502009 * sn + 0.123390173 * cs) + 0.107 * bracket
    assert np.max(np.abs(e1 - ex[0])) < 1e-7
    assert np.max(np.abs(e2_fixed - ex[1])) < 1e-7
    assert np.max(np.abs(e2_printed - ex[1])) > 0.5
    for rate, tol in ((0.11340416, 1e-7), (0.113404416, 3e-7)):
        e3 = 1.029908976 * np.exp(-rate * t) - 6.904124484 * np.exp(-0.016916839 * t) + 4.874215508
        assert np.max(np.abs(e3 - ex[2])) < tol
    e4 = -0.116795962 * np.exp(-0.11340416 * t) + 0.116795962 * np.exp(-0.016916839 * t)
    assert np.max(np.abs(e4 - ex[3])) < 1e-8


def test_other_readings_of_the_parameters_do_not_give_the_printed_solution() -> None:
    printed_b10 = LinearArm(0.1730, -0.2140, 0.00265, 0.00191844, 0.130321, 0.00935089)
    assert abs(printed_b10.closed_form().joint1.coefficients["P"] - 0.15317919) > 0.1
    unsquared = LinearArm(0.1730, -0.2140, 0.0265, 0.0438, 0.3610, 0.0967).closed_form()
    assert unsquared.joint2.kind == "complex"  # no real exponents at all
    a11_2008 = LinearArm(0.1730, -0.240, 0.0265, 0.00191844, 0.130321, 0.00935089).closed_form()
    assert abs(a11_2008.joint1.coefficients["sigma"] - 0.107) > 0.01


def test_linear_arm_system_and_formula() -> None:
    arm = LinearArm.paper()
    sys = arm.system()
    assert np.array_equal(sys(0.0, arm.y0), arm.A @ arm.y0 + arm.b)
    text = arm.closed_form().joint1.formula
    assert "0.107" in text and "0.401934074" in text and "-1.15317919" in text
    assert "4.87421551" in arm.closed_form().joint2.formula


# -- the nonlinear 2-link arm ----------------------------------------------------------------


def test_two_link_terms_against_the_printed_formulas() -> None:
    """Term by term, at random configurations, the papers' M1 = 2, M2 = 5, d1 = d2 = 1
    and a general arm (d1 != d2). Printed and computed agree for D12, D21, D22,
    D112, D122; they differ, as docs/models.md records, for D11 (the printed
    one lacks M2 d2^2 and has d2^2 for d1^2), D211 (sign), D1, D2 (sign: the
    printed ones are the hanging arm's, not the inverted pendulum's)."""
    rng = np.random.default_rng(10)
    q = rng.uniform(-np.pi, np.pi, (40, 2))
    for M1, M2, d1, d2 in ((2.0, 5.0, 1.0, 1.0), (1.3, 0.7, 0.9, 1.6)):
        for upright in (True, False):
            arm = TwoLinkArm(M1, M2, d1, d2, upright=upright)
            got, printed = arm.terms(q), arm.printed_terms(q)
            again = printed_terms(q, M1, M2, d1, d2).as_dict()
            assert all(np.array_equal(v, again[k]) for k, v in printed.as_dict().items())
            for name in ("D12", "D21", "D22", "D112", "D122"):
                assert np.allclose(getattr(got, name), getattr(printed, name), rtol=0, atol=1e-12), name
            for name in ("D111", "D212", "D222"):
                assert np.max(np.abs(getattr(got, name))) < 1e-12, name
            q2 = q[:, 1]
            assert np.allclose(got.D11, (M1 + M2) * d1**2 + M2 * d2**2 + 2 * M2 * d1 * d2 * np.cos(q2), atol=1e-12)
            assert np.allclose(got.D11 - printed.D11, (M1 + M2) * (d1**2 - d2**2) + M2 * d2**2, atol=1e-12)
            assert np.allclose(got.D211, -printed.D211, atol=1e-12)
            assert np.allclose(got.D211, M2 * d1 * d2 * np.sin(q2), atol=1e-12)
            sign = -1.0 if upright else 1.0
            assert np.allclose(got.D1, sign * printed.D1, atol=1e-11)
            assert np.allclose(got.D2, sign * printed.D2, atol=1e-11)
            if upright:
                assert np.max(np.abs(got.D1 - printed.D1)) > 1.0


def test_two_link_equation_with_the_corrected_terms_is_the_chains() -> None:
    """Eq. (2) with the computed terms and q2'^2 (not the printed (q2'')^2)
    reproduces the chain's inverse dynamics; the state-space form (eq. 4)
    corrected likewise reproduces its forward dynamics; the printed forms do not."""
    rng = np.random.default_rng(11)
    arm = TwoLinkArm()
    q, dq, ddq = rng.uniform(-3, 3, (30, 2)), rng.uniform(-2, 2, (30, 2)), rng.uniform(-2, 2, (30, 2))
    t = arm.terms(q)
    T = arm.inverse_dynamics(q, dq, ddq)
    T1 = t.D11 * ddq[:, 0] + t.D12 * ddq[:, 1] + t.D122 * dq[:, 1] ** 2 + t.D112 * dq[:, 0] * dq[:, 1] + t.D1
    T2 = t.D21 * ddq[:, 0] + t.D22 * ddq[:, 1] + t.D211 * dq[:, 0] ** 2 + t.D2
    assert np.allclose(T, np.column_stack([T1, T2]), rtol=0, atol=1e-10)
    T1_printed = t.D11 * ddq[:, 0] + t.D12 * ddq[:, 1] + t.D122 * ddq[:, 1] ** 2 + t.D112 * dq[:, 0] * dq[:, 1] + t.D1
    assert np.max(np.abs(T1_printed - T[:, 0])) > 1e-2
    # T is affine in q'': the (q2'')^2 of the printed eq. (2) cannot be right
    zero = arm.inverse_dynamics(q, dq, np.zeros_like(ddq))
    assert np.allclose(arm.inverse_dynamics(q, dq, 2 * ddq) - zero, 2 * (T - zero), rtol=0, atol=1e-10)
    # the state-space form: x = (q1, q1', q2, q2'), d = D11 D22 - D12^2
    x2, x4 = dq[:, 0], dq[:, 1]
    d = t.D11 * t.D22 - t.D12**2
    r1 = T[:, 0] - (t.D122 * x4**2 + t.D112 * x2 * x4 + t.D1)
    r2 = T[:, 1] - (t.D211 * x2**2 + t.D2)
    acc = arm.forward_dynamics(q, dq, T)
    assert np.allclose(acc[:, 0], (t.D22 * r1 - t.D12 * r2) / d, atol=1e-9)
    assert np.allclose(acc[:, 1], (-t.D12 * r1 + t.D11 * r2) / d, atol=1e-9)
    assert np.allclose(acc, ddq, atol=1e-9)
    p1 = t.D122 * x2**2 + t.D112 * x2 * x4 + t.D1 + T[:, 0]
    p2 = t.D211 * x4**2 + t.D2 + T[:, 1]
    printed_x2 = t.D22 / d * p1 - t.D12 / d * p2
    printed_x4 = -t.D12 / d * p1 - t.D12 / d * p2  # [2008] (5.5), [2009] (4)
    assert np.max(np.abs(printed_x2 - acc[:, 0])) > 1e-2 and np.max(np.abs(printed_x4 - acc[:, 1])) > 1e-2


def test_two_link_system_and_conversions() -> None:
    rng = np.random.default_rng(12)
    arm = TwoLinkArm()
    q, dq, T = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-20, 20, 2)
    theta = arm.to_chain(q)
    assert np.allclose(theta, [np.pi / 2 + q[0], np.pi / 2 + q[0] + q[1]], rtol=0, atol=1e-15)
    assert np.allclose(arm.from_chain(theta), q, atol=1e-15)
    assert np.allclose(arm.torques_to_chain(T), [T[0] - T[1], T[1]], atol=1e-15)
    # upright: link 1 straight up at q = 0; the potential is largest there
    assert np.allclose(arm.chain.end_effector(arm.to_chain([0.0, 0.0])), [0.0, 2.0], atol=1e-15)
    hanging = TwoLinkArm(upright=False)
    assert np.allclose(hanging.chain.end_effector(hanging.to_chain([0.0, 0.0])), [0.0, -2.0], atol=1e-15)
    sys = arm.system(T)
    y = np.concatenate([q, dq])
    f = sys(0.0, y)
    assert np.array_equal(f[:2], dq) and np.array_equal(f[2:], arm.forward_dynamics(q, dq, T))
    # unactuated upright arm near q = 0 falls over; energy is conserved on the way
    y0 = np.array([0.01, 0.0, 0.0, 0.0])
    res = rkarm.solve_ivp(arm.system(), (0.0, 2.0), y0, method="DOP853", rtol=1e-11, atol=1e-11)
    e = arm.energy(res.y[:2].T, res.y[2:].T)
    assert abs(res.y[0, -1]) > 0.5 and np.ptp(e) < 1e-7 * abs(e[0])
    # the hanging arm near q = 0 oscillates about it
    res = rkarm.solve_ivp(hanging.system(), (0.0, 5.0), y0, method="DOP853", rtol=1e-11, atol=1e-11)
    assert np.max(np.abs(res.y[:2])) < 0.05


# -- bad input ---------------------------------------------------------------------------------


def raises(exc: type[Exception], arg: str, call) -> None:
    with pytest.raises(exc, match=rf"^{re.escape(arg)}\b") as info:
        call()
    assert isinstance(info.value, ValueError)


def test_bad_chains_name_the_argument() -> None:
    raises(InvalidArgumentError, "masses", lambda: PlanarChain([1.0, -2.0], [1.0, 1.0]))
    with pytest.raises(InvalidArgumentError, match="entry 1"):
        PlanarChain([1.0, -2.0], [1.0, 1.0])
    raises(InvalidArgumentError, "masses", lambda: PlanarChain([0.0], [1.0]))
    raises(InvalidArgumentError, "masses", lambda: PlanarChain([np.nan], [1.0]))
    raises(InvalidArgumentError, "masses", lambda: PlanarChain([np.inf], [1.0]))
    raises(InvalidArgumentError, "masses", lambda: PlanarChain([], []))
    raises(InvalidArgumentError, "masses", lambda: PlanarChain(["a"], [1.0]))
    raises(ShapeError, "masses", lambda: PlanarChain([[1.0, 2.0]], [1.0, 2.0]))
    raises(InvalidArgumentError, "lengths", lambda: PlanarChain([1.0], [0.0]))
    raises(InvalidArgumentError, "lengths", lambda: PlanarChain([1.0, 1.0], [1.0, -np.inf]))
    raises(ShapeError, "lengths", lambda: PlanarChain([1.0, 2.0], [1.0]))
    raises(ShapeError, "lengths", lambda: PlanarChain([1.0], [1.0, 2.0]))
    raises(InvalidArgumentError, "g", lambda: PlanarChain([1.0], [1.0], g=np.nan))
    raises(InvalidArgumentError, "g", lambda: PlanarChain([1.0], [1.0], g="x"))  # type: ignore[arg-type]
    for name, kwargs in (("M1", {"M1": 0.0}), ("M2", {"M2": -1.0}), ("d1", {"d1": np.nan}), ("d2", {"d2": np.inf})):
        raises(InvalidArgumentError, name, lambda kw=kwargs: TwoLinkArm(**kw))
    raises(InvalidArgumentError, "A10", lambda: LinearArm(np.nan, 0, 0, 0, 0, 0))
    raises(InvalidArgumentError, "B20", lambda: LinearArm(0, 0, 0, 0, 0, "b"))  # type: ignore[arg-type]
    raises(InvalidArgumentError, "T2", lambda: LinearArm(0, 0, 0, 0, 0, 0, T2=np.inf))
    raises(ShapeError, "y0", lambda: LinearArm(0, 0, 0, 0, 0, 0, y0=[1.0, 2.0]))
    raises(InvalidArgumentError, "y0", lambda: LinearArm(0, 0, 0, 0, 0, 0, y0=[1.0, 2.0, np.nan, 0.0]))
    raises(InvalidArgumentError, "t", lambda: LinearArm.paper().exact([0.0, np.nan]))


def test_wrongly_shaped_states_name_the_argument() -> None:
    arm = PlanarChain([1.0, 1.0], [1.0, 1.0])
    z2, z3, zb = np.zeros(2), np.zeros(3), np.zeros((4, 2))
    raises(ShapeError, "theta", lambda: arm.forward_dynamics(z3, z2, z2))
    raises(ShapeError, "dtheta", lambda: arm.forward_dynamics(z2, z3, z2))
    raises(ShapeError, "tau", lambda: arm.forward_dynamics(z2, z2, z3))
    raises(ShapeError, "tau", lambda: arm.forward_dynamics(z2, z2, zb))
    raises(ShapeError, "dtheta", lambda: arm.inverse_dynamics(zb, z2, zb))
    raises(ShapeError, "ddtheta", lambda: arm.inverse_dynamics(z2, z2, np.zeros((2, 3))))
    raises(ShapeError, "theta", lambda: arm.mass_matrix(np.zeros((2, 2, 2))))
    raises(ShapeError, "theta", lambda: arm.energy(1.0, 1.0))
    raises(InvalidArgumentError, "theta", lambda: arm.gravity(["a", "b"]))
    raises(InvalidArgumentError, "algorithm", lambda: arm.forward_dynamics(z2, z2, z2, "fast"))  # type: ignore[arg-type]
    raises(ShapeError, "theta", lambda: arm.to_relative(z3))
    raises(ShapeError, "tau", lambda: arm.system([1.0, 2.0, 3.0]))
    raises(InvalidArgumentError, "tau", lambda: arm.system([1.0, np.nan]))
    raises(InvalidArgumentError, "algorithm", lambda: arm.system(algorithm="fast"))  # type: ignore[arg-type]
    raises(ShapeError, "theta", lambda: arm.state(z3, z2))
    raises(ShapeError, "q", lambda: TwoLinkArm().terms(np.zeros(3)))
    raises(ShapeError, "q", lambda: TwoLinkArm().forward_dynamics(np.zeros(3), z2))
    raises(ShapeError, "y0", lambda: rkarm.solve_ivp(arm.system(), (0, 1), np.zeros(3), method="RK4", h=0.1))
    # the batch entry is named when one state of a batch fails (NaN breaks the Cholesky factorization)
    bad = np.zeros((3, 2))
    bad[2, 0] = np.nan
    with pytest.raises(InvalidArgumentError, match=r"theta.*batch entry 2"):
        arm.forward_dynamics(bad, np.zeros((3, 2)), algorithm="cholesky")


# -- documentation -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["rkarm.models.chain", "rkarm.models.linear", "rkarm.models.twolink"])
def test_docstring_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0 and result.attempted > 0


def test_models_doc_examples_run(repo) -> None:
    text = (repo / "docs" / "models.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "docs/models.md", "exec"), {})


def test_frame_origins_are_the_base_and_the_link_ends_in_3d() -> None:
    # reference: p_i = sum_{j <= i} l_j (cos theta_j, sin theta_j), written here in numpy
    rng = np.random.default_rng(5)
    chain = PlanarChain(masses=[1.0, 2.0, 0.5], lengths=[1.0, 0.7, 1.3])
    thetas = rng.uniform(-np.pi, np.pi, size=(4, 3))
    lengths = np.array([1.0, 0.7, 1.3])
    expected = np.zeros((4, 4, 3))
    expected[:, 1:, 0] = np.cumsum(lengths * np.cos(thetas), axis=1)
    expected[:, 1:, 1] = np.cumsum(lengths * np.sin(thetas), axis=1)
    np.testing.assert_allclose(chain.frame_origins(thetas), expected, atol=1e-14)
    np.testing.assert_allclose(chain.frame_origins(thetas[0]), expected[0], atol=1e-14)
    np.testing.assert_array_equal(chain.frame_origins(thetas[0])[1:, :2], chain.positions(thetas[0]))
    with pytest.raises(ShapeError):
        chain.frame_origins([0.0, 1.0])
