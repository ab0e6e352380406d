"""The special families: nonlinear-mean RK4 and limiting formulas, through
solve_ivp with fixed steps and step doubling; exact order of the limiting class
over rooted trees; the three routes to y''; the means' odd symmetry and guards."""

from __future__ import annotations

import warnings
from fractions import Fraction

import numpy as np
import pytest

import rkarm
from conftest import REPO
from rkarm.errors import RkarmError
from rkarm.systems import LinearSystem

DATA = REPO / "tests" / "data"


def test_arithmetic_mean_member_is_classical_rk4() -> None:
    am = rkarm.Method.from_toml(DATA / "am-mean-test.toml")
    assert am.family == "nonlinear-mean" and am.mean == "arithmetic"
    f = lambda t, y: np.array([y[1], -np.sin(y[0]) + np.cos(t)])  # noqa: E731
    a = rkarm.solve_ivp(f, (0, 3), [1.0, 0.0], method=am, h=0.05)
    b = rkarm.solve_ivp(f, (0, 3), [1.0, 0.0], method="RK4", h=0.05)
    np.testing.assert_allclose(a.y, b.y, rtol=1e-13, atol=1e-14)
    assert a.nfev == b.nfev


def test_means_are_odd_symmetric_on_an_odd_problem() -> None:
    # f(-y) = -f(y): the solution from -y0 is minus the one from y0 exactly
    cem = rkarm.Method.from_toml(DATA / "cem-test.toml")
    f = lambda t, y: -(y**3) - y  # noqa: E731
    up = rkarm.solve_ivp(f, (0, 2), [0.7, 1.3], method=cem, h=0.1)
    down = rkarm.solve_ivp(f, (0, 2), [-0.7, -1.3], method=cem, h=0.1)
    np.testing.assert_array_equal(up.y, -down.y)
    assert up.extra["mean_fallbacks"] == 0


def test_mean_guard_counts_and_warns() -> None:
    # an oscillator: the slopes change sign, so k_i + k_{i+1} = 0 is met... and
    # for the geometric-type means opposite signs are met all the time
    cem = rkarm.Method.from_toml(DATA / "cem-test.toml")
    sys = LinearSystem([[0.0, 1.0], [-1.0, 0.0]])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = rkarm.solve_ivp(sys, (0, 20), [0.0, 1.0], method=cem, h=np.pi / 8)
    assert np.all(np.isfinite(r.y))
    if r.extra["mean_fallbacks"]:
        assert any("arithmetic mean instead" in str(w.message) for w in caught)


def test_limiting_formula_order_is_computed_over_trees() -> None:
    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")
    assert m.family == "limiting" and m.order == 3 and m.stages == 3
    assert m.alpha == (Fraction(0), Fraction(1, 2)) and m.beta2 == Fraction(1, 6)
    # beta2 = 1/5 breaks the condition of [τ]: b.c + beta2 = 1/2, so the order drops to 1
    broken = (DATA / "lf3-test.toml").read_text().replace('beta2 = "1/6"', 'beta2 = "1/5"')
    path = DATA.parent / "lf3-broken.toml"
    try:
        path.write_text(broken)
        assert rkarm.Method.from_toml(path).order == 1
    finally:
        path.unlink()


@pytest.mark.parametrize("mode", ["exact", "forward", "central"])
def test_limiting_convergence_with_each_route_to_y2(mode: str) -> None:
    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")
    sys = LinearSystem([[0.0, 1.0], [-1.0, 0.0]])  # y'' = A f exactly in the core
    errs = []
    hs = [0.1, 0.05, 0.025, 0.0125]
    for h in hs:
        r = rkarm.solve_ivp(sys, (0, 2), [1.0, 0.0], method=m, h=h, second_derivative=mode)
        errs.append(abs(r.y[0, -1] - np.cos(2.0)))
        assert r.extra["n_second_derivatives"] == r.nsteps
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - 3) < 0.2, (slope, errs)


def test_three_routes_to_y2_agree() -> None:
    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")

    def f(t, y):
        return np.array([y[1], -np.sin(y[0]) + 0.3 * np.cos(2 * t)])

    def jac(t, y):
        return np.array([[0.0, 1.0], [-np.cos(y[0]), 0.0]])

    def jvp(t, y, v):
        return jac(t, y) @ v

    def dfdt(t, y):
        return np.array([0.0, -0.6 * np.sin(2 * t)])

    kw = dict(method=m, h=0.05)
    a = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], jvp=jvp, dfdt=dfdt, **kw)
    b = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], jac=jac, dfdt=dfdt, **kw)
    c = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], second_derivative="central", **kw)
    d = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], second_derivative="forward", **kw)
    e = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], jvp=jvp, **kw)  # f_t by a difference in t
    np.testing.assert_allclose(a.y, b.y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(c.y, a.y, atol=1e-9)  # central: y'' to ~1e-11, times h^2
    np.testing.assert_allclose(d.y, a.y, atol=1e-7)  # forward: y'' to ~1e-8
    np.testing.assert_allclose(e.y, a.y, atol=1e-7)
    assert np.max(np.abs(d.y - a.y)) > np.max(np.abs(c.y - a.y))


def test_exact_y2_needs_a_jacobian_for_a_python_function() -> None:
    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")
    with pytest.raises(RkarmError, match="no exact y''"):
        rkarm.solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=m, h=0.1)
    with pytest.raises(ValueError, match="second_derivative: 'sideways'"):
        rkarm.solve_ivp(lambda t, y: -y, (0, 1), [1.0], method=m, h=0.1, second_derivative="sideways")


def test_special_methods_under_step_doubling() -> None:
    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")
    sys = LinearSystem([[0.0, 1.0], [-1.0, 0.0]])
    r = rkarm.solve_ivp(sys, (0, 10), [1.0, 0.0], method=m, rtol=1e-10, atol=1e-12, dense_output=True)
    assert r.success and r.extra["step_doubling"]
    assert abs(r.y[0, -1] - np.cos(10.0)) < 1e-6
    assert abs(r.sol(5.0)[0] - np.cos(5.0)) < 1e-5
    am = rkarm.Method.from_toml(DATA / "am-mean-test.toml")
    r = rkarm.solve_ivp(sys, (0, 10), [1.0, 0.0], method=am, rtol=1e-10, atol=1e-12)
    assert r.success and abs(r.y[0, -1] - np.cos(10.0)) < 1e-6


MEAN_FILES = sorted((REPO / "methods" / "means").glob("*.toml"))


@pytest.mark.parametrize("path", MEAN_FILES, ids=lambda p: p.stem)
def test_each_mean_method_matches_the_independent_reference(path) -> None:
    """rkarm's core against tests/reference/mean_rk4.py (plain mpmath, the same
    "sign" guard), run at 53 bits, on a system whose slopes change sign."""
    import mpmath as mp

    from reference import mean_rk4

    m = rkarm.method(rkarm.Method.from_toml(path).name)
    assert m.family == "nonlinear-mean"
    a = mean_rk4.load_coefficients(path)
    assert tuple(m.mean_coefficients) == tuple(a)

    def f_np(t, y):
        return np.array([y[1], -y[0] + 0.2 * np.cos(t)])

    def f_mp(t, y):
        return [y[1], -y[0] + mp.mpf("0.2") * mp.cos(t)]

    ours = rkarm.solve_ivp(f_np, (0.0, 3.0), [1.0, 0.5], method=m, h=0.1)
    with mp.workprec(53):
        y = [mp.mpf(1), mp.mpf("0.5")]
        for j in range(30):
            y = mean_rk4.step(m.mean, f_mp, mp.mpf(j) * mp.mpf("0.1"), y, mp.mpf("0.1"), a)
    np.testing.assert_allclose(ours.y[:, -1], [float(v) for v in y], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("path", MEAN_FILES, ids=lambda p: p.stem)
def test_mean_methods_reach_their_measured_orders_in_double(path) -> None:
    m = rkarm.Method.from_toml(path)
    # scalar autonomous with positive slopes: y' = exp(-y) (y = log(1 + t)): fourth order
    errs_scalar, errs_system = [], []
    ns = [10, 14, 20, 28]
    for n in ns:
        r = rkarm.solve_ivp(lambda t, y: np.exp(-y), (0, 2), [0.0], method=m, h=2 / n)
        errs_scalar.append(abs(r.y[0, -1] - np.log(3.0)))
        # a coupled linear system with positive slopes: second order except for the arithmetic mean
        s = rkarm.solve_ivp(lambda t, y: np.array([y[1], y[0]]), (0, 1), [1.0, 0.5], method=m, h=2 / n)
        exact = np.array([np.cosh(1) + 0.5 * np.sinh(1), np.sinh(1) + 0.5 * np.cosh(1)])
        errs_system.append(np.max(np.abs(s.y[:, -1] - exact)))
    slope_scalar = -np.polyfit(np.log(ns), np.log(errs_scalar), 1)[0]
    slope_system = -np.polyfit(np.log(ns), np.log(errs_system), 1)[0]
    assert abs(slope_scalar - 4) < 0.3, slope_scalar
    expected = 4 if m.mean == "arithmetic" else 2
    assert abs(slope_system - expected) < 0.3, slope_system
    assert m.order == expected


@pytest.mark.parametrize("relative", [False, True])
def test_exact_second_derivative_of_the_builtin_arm(relative: bool) -> None:
    """The chain's y'' by dual numbers (exact) against the central difference
    quotient, through a limiting formula run both ways."""
    from rkarm.models import PlanarChain, TwoLinkArm

    m = rkarm.Method.from_toml(DATA / "lf3-test.toml")
    if relative:
        arm = TwoLinkArm()
        sys = arm.system([0.0, 0.0])
        y0 = np.array([0.1, -0.2, 0.0, 0.0])
    else:
        sys = PlanarChain([1.0, 2.0, 0.5], [1.0, 0.7, 0.4]).system()
        y0 = np.array([0.3, -0.4, 0.9, 0.0, 0.1, -0.2])
    exact = rkarm.solve_ivp(sys, (0, 0.5), y0, method=m, h=0.01, second_derivative="exact")
    central = rkarm.solve_ivp(sys, (0, 0.5), y0, method=m, h=0.01, second_derivative="central")
    assert exact.nfev == 2 * exact.nsteps and central.nfev == 4 * central.nsteps
    np.testing.assert_allclose(exact.y, central.y, atol=1e-9)
    errs, hs = [], [0.04, 0.02, 0.01]
    ref = rkarm.solve_ivp(sys, (0, 0.8), y0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
    for h in hs:
        r = rkarm.solve_ivp(sys, (0, 0.8), y0, method=m, h=h)
        errs.append(np.max(np.abs(r.y[:, -1] - ref)))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - 3) < 0.3, (slope, errs)


# --- the shipped limiting formulas LF5, LF6-7, LF7 ----------------------------------------------

LIMITING_FILES = sorted((REPO / "methods" / "limiting").glob("*.toml"))


def _spiral_f(t, y):
    """r' = r (1 - r^2), theta' = 1 + cos t in Cartesian form: nonlinear, coupled, non-autonomous."""
    r2 = y[0] ** 2 + y[1] ** 2
    w = 1 + np.cos(t)
    return np.array([y[0] * (1 - r2) - w * y[1], y[1] * (1 - r2) + w * y[0]])


def _spiral_jvp(t, y, v):
    r2 = y[0] ** 2 + y[1] ** 2
    w = 1 + np.cos(t)
    J = np.array([[1 - r2 - 2 * y[0] ** 2, -2 * y[0] * y[1] - w], [-2 * y[0] * y[1] + w, 1 - r2 - 2 * y[1] ** 2]])
    return J @ v


def _spiral_dfdt(t, y):
    return np.array([np.sin(t) * y[1], -np.sin(t) * y[0]])


def _spiral_exact(t, r0=0.5):
    """Closed form: r = 1 / sqrt(1 + (1/r0^2 - 1) e^{-2t}), angle t + sin t."""
    r = 1 / np.sqrt(1 + (1 / r0**2 - 1) * np.exp(-2 * t))
    return np.array([r * np.cos(t + np.sin(t)), r * np.sin(t + np.sin(t))])


@pytest.mark.parametrize("path", LIMITING_FILES, ids=lambda p: p.stem)
def test_shipped_limiting_formulas_have_their_order_by_an_independent_check(path) -> None:
    """The core's order of each file against tests/reference/butcher_trees.py (Fractions, no rkarm code),
    one order above the claim so that "exactly p" is checked, not just "at least p"."""
    from reference import butcher_trees as ref

    tab = ref.load_limiting(path)
    p = tab["claimed_order"]
    assert ref.limiting_order(tab, p + 1) == p
    m = rkarm.Method.from_toml(path)
    assert (m.family, m.order, m.stages) == ("limiting", p, len(tab["b"]) + 1)
    assert rkarm.method(tab["name"]).order == p


def test_lf7_satisfies_the_papers_assumptions() -> None:
    """The 2008 paper's setting for its 7th-order formula: c8 = 1, b3 = 0 (paper's stage numbering, whose
    stage 2 is the y'' evaluation), (4.2) alpha3 = c3^2/2, (4.3) C(2) at every stage, (4.4) C(3) at 4..8."""
    from reference import butcher_trees as ref

    t = ref.load_limiting(REPO / "methods" / "limiting" / "lf7.toml")
    A, c, alpha, b = t["A"], t["c"], t["alpha"], t["b"]
    assert t["stages"] == 8 and c[-1] == 1 and b[1] == 0
    assert alpha[1] == c[1] ** 2 / 2
    for i in range(len(c)):
        assert sum((A[i][j] * c[j] for j in range(i)), Fraction(0)) + alpha[i] == c[i] ** 2 / 2
        if i >= 2:
            assert sum((A[i][j] * c[j] ** 2 for j in range(i)), Fraction(0)) == c[i] ** 3 / 3


def test_printed_limiting_coefficients_fail_at_order_one() -> None:
    """(4.23)-(4.24) as printed, read as the ordinary RK method they look like: the weights do not
    even sum to 1 (independent Fraction check beside the core's)."""
    from reference import butcher_trees as ref

    path = REPO / "methods" / "printed" / "lf7-senthilkumar2008-printed.toml"
    m = rkarm.Method.from_toml(path, strict=False)
    t = ref.load_tableau(path)
    assert m.order == ref.computed_order(t["A"], t["b"], 7) == 0
    assert abs(float(sum(t["b"])) - 3.5577) < 1e-4
    assert min(t["c"]) < -10 and max(t["c"]) > 19


@pytest.mark.parametrize("path", LIMITING_FILES, ids=lambda p: p.stem)
def test_limiting_formulas_converge_at_their_order_in_40_digits(path) -> None:
    """Fitted slopes by the 40-digit reference stepper (tests/reference/mp_stepper.py) on the spiral
    problem with its closed form, with y'' = f_t + f_y f written out by hand."""
    import mpmath as mp

    from reference import butcher_trees as ref
    from reference import mp_stepper

    tab = ref.load_limiting(path)

    def f(t, y):
        r2 = y[0] ** 2 + y[1] ** 2
        w = 1 + mp.cos(t)
        return [y[0] * (1 - r2) - w * y[1], y[1] * (1 - r2) + w * y[0]]

    def y2(t, y):
        r2 = y[0] ** 2 + y[1] ** 2
        w = 1 + mp.cos(t)
        k = f(t, y)
        jac = [[1 - r2 - 2 * y[0] ** 2, -2 * y[0] * y[1] - w], [-2 * y[0] * y[1] + w, 1 - r2 - 2 * y[1] ** 2]]
        ft = [mp.sin(t) * y[1], -mp.sin(t) * y[0]]
        return [ft[i] + jac[i][0] * k[0] + jac[i][1] * k[1] for i in range(2)]

    with mp.workdps(40):
        T = mp.mpf(1)
        r = 1 / mp.sqrt(1 + 3 * mp.exp(-2 * T))
        exact = [r * mp.cos(T + mp.sin(T)), r * mp.sin(T + mp.sin(T))]
        ns = [40, 80, 160]
        errs = []
        for n in ns:
            y = mp_stepper.integrate_limiting(tab, f, y2, mp.mpf(0), T, [mp.mpf("0.5"), mp.mpf(0)], n)
            errs.append(float(max(abs(y[i] - exact[i]) for i in range(2))))
    slope = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert abs(slope - tab["claimed_order"]) < 0.3, (slope, errs)


@pytest.mark.parametrize("path", LIMITING_FILES, ids=lambda p: p.stem)
def test_core_limiting_stepper_matches_the_reference_and_converges(path) -> None:
    """rkarm's f64 stepper equals the mpmath reference run at 53 bits, step for step; and LF5's slope is
    measured in double directly (LF6-7 and LF7 reach round-off before their asymptotic range)."""
    import mpmath as mp

    from reference import butcher_trees as ref
    from reference import mp_stepper

    tab = ref.load_limiting(path)
    m = rkarm.Method.from_toml(path)
    kw = dict(method=m, jvp=_spiral_jvp, dfdt=_spiral_dfdt)
    ours = rkarm.solve_ivp(_spiral_f, (0, 2), [0.5, 0.0], h=0.1, **kw)
    assert ours.extra["n_second_derivatives"] == ours.nsteps == 20

    def f(t, y):
        return [mp.mpf(v) for v in _spiral_f(float(t), np.array([float(v) for v in y]))]

    def y2(t, y):
        ty, yy = float(t), np.array([float(v) for v in y])
        return [mp.mpf(v) for v in _spiral_dfdt(ty, yy) + _spiral_jvp(ty, yy, _spiral_f(ty, yy))]

    with mp.workprec(53):
        y = mp_stepper.integrate_limiting(tab, f, y2, mp.mpf(0), mp.mpf(2), [mp.mpf("0.5"), mp.mpf(0)], 20)
    np.testing.assert_allclose(ours.y[:, -1], [float(v) for v in y], rtol=1e-13, atol=1e-14)
    if tab["claimed_order"] == 5:
        hs = [0.1, 0.075, 0.05]
        errs = [
            np.max(np.abs(rkarm.solve_ivp(_spiral_f, (0, 3), [0.5, 0.0], h=h, **kw).y[:, -1] - _spiral_exact(3)))
            for h in hs
        ]
        slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
        assert abs(slope - 5) < 0.3, (slope, errs)


def test_builtin_ad_second_derivative_equals_the_jacobian_route() -> None:
    """The built-in 6-link arm's y'' (dual-number Jacobian-vector product in the core, once per step) against
    the same arm as a Python function with jac= its full Jacobian (y'' = J f formed in the driver) and the
    dynamics computed by the Cholesky route: the same LF7 trajectory to 1e-12."""
    from rkarm.models import PlanarChain

    chain = PlanarChain([6.0, 5.0, 4.0, 3.0, 2.0, 1.0], [6.0, 5.0, 4.0, 3.0, 2.0, 1.0])
    n = chain.n
    y0 = np.concatenate([np.linspace(0.3, -0.9, n), 0.1 * np.ones(n)])

    def f(t, y):
        return np.concatenate([y[n:], chain.forward_dynamics(y[:n], y[n:], algorithm="cholesky")])

    def jac(t, y):
        return chain.state_jacobian(y[:n], y[n:], algorithm="cholesky")

    ad = rkarm.solve_ivp(chain.system(), (0, 1), y0, method="LF7", h=0.01)
    viajac = rkarm.solve_ivp(f, (0, 1), y0, method="LF7", h=0.01, jac=jac, dfdt=lambda t, y: np.zeros(2 * n))
    assert ad.extra["n_second_derivatives"] == viajac.extra["n_second_derivatives"] == 100
    np.testing.assert_allclose(viajac.y, ad.y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("adaptive", [False, True])
@pytest.mark.parametrize("route", ["jac", "jvp"])
def test_njev_counts_the_calls_of_the_users_jacobian(adaptive: bool, route: str) -> None:
    """njev (SciPy's field) is the number of calls of the user's jac or jvp, counted here by the callable
    itself; 0 when y'' comes from difference quotients (no Jacobian is evaluated)."""
    calls = {"n": 0}

    def f(t: float, y: np.ndarray) -> np.ndarray:
        return np.array([y[1], -np.sin(y[0])])

    def jac(t: float, y: np.ndarray) -> np.ndarray:
        calls["n"] += 1
        return np.array([[0.0, 1.0], [-np.cos(y[0]), 0.0]])

    def jvp(t: float, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        return jac(t, y) @ v

    steps = {"rtol": 1e-8, "atol": 1e-10} if adaptive else {"h": 0.1}
    routes = {"jac": {"jac": jac}, "jvp": {"jvp": jvp}}[route]
    res = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], method="LF5", dfdt=lambda t, y: np.zeros(2), **routes, **steps)
    assert res.success and calls["n"] > 0
    assert res.njev == calls["n"]
    fd = rkarm.solve_ivp(f, (0, 2), [1.0, 0.0], method="LF5", second_derivative="central", **steps)
    assert fd.njev == 0


@pytest.mark.parametrize("path", sorted((REPO / "methods" / "limiting").glob("*.toml")), ids=lambda p: p.stem)
def test_analysis_of_a_limiting_formula_includes_its_second_derivative(path) -> None:
    """rkarm.analysis takes a limiting formula's alpha and beta2: every residual up to order p + 1 equals
    the independent Fraction recursion of tests/reference/butcher_trees.py (the file read with tomllib),
    and analysis.order equals the method's computed and claimed order (it was 1: the y'' part ignored)."""
    from reference import butcher_trees as ref
    from rkarm import analysis

    tab = ref.load_limiting(path)
    m = rkarm.method(tab["name"])
    assert analysis.order(m) == m.order == tab["claimed_order"]
    conds = analysis.order_conditions(m)
    trees = [c.tree for c in conds]

    def nested(k: int) -> tuple:
        return tuple(sorted(nested(c) for c in trees[k].children))

    for c in conds:
        assert c.residual == ref.limiting_residual(nested(c.tree.index), tab), c.tree.name
    p = m.order
    assert all(c.satisfied for c in conds if c.tree.order <= p)
    assert not all(c.satisfied for c in conds if c.tree.order == p + 1)


def test_analysis_refuses_tree_residuals_of_a_nonlinear_mean() -> None:
    """A nonlinear mean has no tableau residuals: order() reports Method.order, the per-tree functions say why."""
    from rkarm import analysis
    from rkarm.errors import NotSupportedError

    m = rkarm.method("RKCeM")
    # 2 for systems (docs/nonlinear-means.md, section 1.4), the slope that
    # test_mean_methods_reach_their_measured_orders_in_double measures on a coupled system
    assert analysis.order(m) == 2
    with pytest.raises(NotSupportedError, match="nonlinear-mean"):
        analysis.order_conditions(m)
    with pytest.raises(NotSupportedError, match="nonlinear-mean"):
        analysis.error_coefficients(m)
