"""Adaptive integration: Hairer's counts, errors that follow the tolerance,
agreement with SciPy, dense output of the interpolant's order, events, and
clear errors for bad input."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import scipy.integrate
from scipy.linalg import expm

import rkarm
from conftest import METHOD_FILES
from reference import butcher_trees as ref
from reference import mp_stepper
from rkarm.errors import InvalidArgumentError, RkarmError, ShapeError
from rkarm.systems import ARENSTORF_PERIOD, ARENSTORF_Y0, Kepler, LinearSystem, ThreeBody

ARENSTORF = ThreeBody(0.012277471)


def arenstorf_py(t, y):
    mu, mu1 = 0.012277471, 1 - 0.012277471
    d1 = ((y[0] + mu) ** 2 + y[1] ** 2) ** 1.5
    d2 = ((y[0] - mu1) ** 2 + y[1] ** 2) ** 1.5
    return np.array(
        [
            y[2],
            y[3],
            y[0] + 2 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2,
            y[1] - 2 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2,
        ]
    )


@pytest.mark.parametrize("fun", [ARENSTORF, arenstorf_py], ids=["built-in", "callable"])
def test_dopri5_reproduces_hairers_counts_on_arenstorf(fun) -> None:
    # Hairer's dr_dopri5 run: rtol = atol = 1e-7, H = 1e-4 given, his default
    # constants (rkarm's controller="hairer"). dopri5.f adds 2 to NFCN for the
    # start whether or not its HINIT runs, hence 1430 = 1429 evaluations + 1.
    res = rkarm.solve_ivp(
        fun, (0.0, ARENSTORF_PERIOD), ARENSTORF_Y0, method="DOPRI5", rtol=1e-7, atol=1e-7, first_step=1e-4
    )
    assert (res.nfev + 1, res.nsteps, res.naccept, res.nreject) == (1430, 238, 217, 21)
    # dopri5.f's final state of that run (as printed by its driver)
    np.testing.assert_allclose(
        res.y[:, -1],
        [0.9940021704030663, 9.040891036151961e-06, 1.459758305600828e-03, -2.001245515834718],
        atol=1e-9,
    )


def errors_over_tolerances(method, fun, span, y0, exact, tols):
    out = []
    for tol in tols:
        res = rkarm.solve_ivp(fun, span, y0, method=method, rtol=tol, atol=tol)
        assert res.success, res.message
        out.append(float(np.max(np.abs(res.y[:, -1] - exact))))
    return np.array(out)


def linear_problem():
    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4)) - 1.5 * np.eye(4)
    b = rng.normal(size=4)
    y0 = rng.normal(size=4)
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = A, b
    return LinearSystem(A, b), (0.0, 3.0), y0, (expm(3.0 * M) @ np.append(y0, 1))[:4]


def logistic_problem():
    # y' = y (1 - y): y = 1 / (1 + 9 e^{-t}) from y(0) = 0.1
    return (lambda t, y: y * (1 - y)), (0.0, 8.0), [0.1], np.array([1 / (1 + 9 * np.exp(-8.0))])


def reduced_arm_problem():
    from rkarm.demo import Y0, exact_linear, reduced_arm

    sys = reduced_arm()
    return sys, (0.0, 5.0), Y0, exact_linear(sys, Y0, 5.0)


PROBLEMS = {
    "arenstorf": lambda: (ARENSTORF, (0.0, ARENSTORF_PERIOD), ARENSTORF_Y0, ARENSTORF_Y0),
    "linear": linear_problem,
    "logistic": logistic_problem,
    "reduced-arm": reduced_arm_problem,
}


@pytest.mark.parametrize("problem", PROBLEMS)
@pytest.mark.parametrize("method", ["DOPRI5", "DOP853", "Tsit5", "Vern7", "BS3", "RK-Butcher"])
def test_error_falls_with_the_tolerance(problem, method) -> None:
    fun, span, y0, exact = PROBLEMS[problem]()
    top = 1e-9 if (method == "BS3" and problem == "arenstorf") else 1e-10  # BS3: ~1e6 steps at 1e-10
    tols = np.geomspace(1e-3, top, 8)
    errs = errors_over_tolerances(method, fun, span, y0, exact, tols)
    # the error follows the tolerance: a clear trend on log-log axes (a loose
    # tolerance may be lucky, so no step-by-step monotonicity), and the
    # tightest tolerances give a far smaller error than the loosest ones
    trend = np.polyfit(np.log(tols), np.log(np.maximum(errs, 1e-16)), 1)[0]
    assert trend > 0.5, (trend, errs)
    assert errs[-2:].max() < 1e-3 * errs[:2].max(), errs


@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK23"])
def test_agrees_with_scipy_at_tight_tolerance(method) -> None:
    tol = 1e-12 if method != "RK23" else 1e-9
    ours = rkarm.solve_ivp(arenstorf_py, (0.0, 6.0), ARENSTORF_Y0, method=method, rtol=tol, atol=tol)
    theirs = scipy.integrate.solve_ivp(arenstorf_py, (0.0, 6.0), ARENSTORF_Y0, method=method, rtol=tol, atol=tol)
    assert ours.y.shape[0] == theirs.y.shape[0] == 4
    np.testing.assert_allclose(ours.y[:, -1], theirs.y[:, -1], atol=2e3 * tol)


def test_scipy_code_runs_unchanged() -> None:
    kwargs = dict(method="RK45", t_eval=np.linspace(0, 2, 11), dense_output=True, rtol=1e-8, atol=1e-10, args=(0.5,))

    def f(t, y, k):
        return -k * y

    for solver in (scipy.integrate.solve_ivp, rkarm.solve_ivp):
        res = solver(f, (0.0, 2.0), [1.0, 2.0], **kwargs)
        assert res.success and res.status == 0
        assert res.y.shape == (2, 11) and res.t.shape == (11,)
        np.testing.assert_allclose(res.y[:, -1], [np.exp(-1.0), 2 * np.exp(-1.0)], rtol=1e-7)
        assert res.sol(1.0).shape == (2,) and res.sol(np.array([0.5, 1.5])).shape == (2, 2)
        assert res.nfev > 0 and res.njev == 0 and res.nlu == 0
        assert res.t_events is None


def test_every_method_is_adaptive_and_step_doubling_costs_what_the_docs_say() -> None:
    sys, span, y0, exact = linear_problem()
    for name in rkarm.methods():
        res = rkarm.solve_ivp(sys, span, y0, method=name, rtol=1e-6, atol=1e-9)
        assert res.success, (name, res.message)
        assert np.max(np.abs(res.y[:, -1] - exact)) < 1e-3, name
    res = rkarm.solve_ivp(sys, span, y0, method="RK4", rtol=1e-6, atol=1e-9)
    assert res.extra["step_doubling"]
    # f(t0, y0) + the starting-step probe + (3s - 2) per trial step + 1 per accepted step
    assert res.nfev == 2 + 10 * res.nsteps + res.naccept


def test_extrapolated_step_doubling_is_more_accurate() -> None:
    fun, span, y0, exact = logistic_problem()
    plain = rkarm.solve_ivp(fun, span, y0, method="RK4", rtol=1e-6, atol=1e-9, first_step=0.1, max_step=0.1)
    extra = rkarm.solve_ivp(
        fun, span, y0, method="RK4", rtol=1e-6, atol=1e-9, first_step=0.1, max_step=0.1,
        error_estimate="doubling-extrapolate",
    )  # fmt: skip
    assert abs(extra.y[0, -1] - exact[0]) < 0.2 * abs(plain.y[0, -1] - exact[0])


def _dense_problem(k: float = 1.0):
    """y1' = -k y1^2 (y1 = 1/(1 + k t)) and y2' = cos(t) y2 (y2 = exp(sin t))."""

    def f(t, y):
        return np.array([-k * y[0] ** 2, np.cos(t) * y[1]])

    def exact(t):
        return np.array([1 / (1 + k * t), np.exp(np.sin(t))])

    return f, exact


@pytest.mark.parametrize(
    ("method", "order", "hs"),
    [
        ("DOPRI5", 4, [0.1, 0.07, 0.05, 0.035]),
        ("Tsit5", 4, [0.1, 0.07, 0.05, 0.035]),
        ("RK4", 3, [0.1, 0.07, 0.05, 0.035]),  # no own interpolant: cubic Hermite
        ("RK6", 3, [0.1, 0.07, 0.05, 0.035]),
    ],
)
def test_dense_output_reaches_the_interpolant_order(method, order, hs) -> None:
    """rkarm's sol(t) after one step of size h from the exact state: at
    theta = 0.4 it differs from the solution by O(h^(q+1)). (Higher-order
    interpolants reach f64 round-off too soon here: see the next test.)"""
    f, exact = _dense_problem()
    errs = []
    for h in hs:
        res = rkarm.solve_ivp(
            f, (0.0, h), [1.0, 1.0], method=method, first_step=h, rtol=1e3, atol=1e3, dense_output=True
        )
        assert res.nsteps == 1
        errs.append(np.max(np.abs(res.sol(0.4 * h) - exact(0.4 * h))))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - (order + 1)) < 0.4, (slope, errs)


DENSE_FILES = [p for p in METHOD_FILES if ref.load_tableau(p)["dense"] is not None]


@pytest.mark.parametrize("path", DENSE_FILES, ids=lambda p: p.stem)
def test_every_interpolant_has_its_order(path) -> None:
    """Exactly (the continuous order conditions, by the independent Fraction
    implementation) and empirically (slope of the interpolation error of one
    step, 40-digit reference arithmetic), and rkarm's f64 sol(t) agrees with
    the 40-digit interpolant to double precision."""
    tab = ref.load_tableau(path)
    q = tab["dense"]["order"]
    assert ref.dense_order(tab, q + 1) == q
    mp.mp.dps = 50
    try:
        A_ext, c_ext = ref.extended(tab)
        k = mp.mpf("0.3")

        def f(t, y):
            return [-k * y[0] ** 2, mp.cos(t) * y[1]]

        theta = mp.mpf("0.4")
        # small steps: at h ~ 0.02 the leading error terms of some interpolants
        # (Vern6) still nearly cancel at this theta
        hs = [mp.mpf(x) for x in ("0.004", "0.003", "0.002", "0.0015")]
        errs = []
        for h in hs:
            y = mp_stepper.dense_step(tab, A_ext, c_ext, f, mp.mpf(0), [mp.mpf(1), mp.mpf(1)], h, theta)
            t = theta * h
            errs.append(float(max(abs(y[0] - 1 / (1 + k * t)), abs(y[1] - mp.exp(mp.sin(t))))))
        slope = np.polyfit(np.log([float(h) for h in hs]), np.log(errs), 1)[0]
        assert abs(slope - (q + 1)) < 0.3, (slope, errs)
        results = {}
        for prec in (53, 160):  # double precision, and the exact-arithmetic stand-in
            mp.mp.prec = prec
            k = mp.mpf("0.3")
            y = mp_stepper.dense_step(
                tab, A_ext, c_ext, f, mp.mpf(0), [mp.mpf(1), mp.mpf(1)], mp.mpf("0.3"), mp.mpf("0.4")
            )
            results[prec] = np.array([float(v) for v in y])
    finally:
        mp.mp.dps = 15
    fk, _ = _dense_problem(0.3)
    res = rkarm.solve_ivp(fk, (0.0, 0.3), [1.0, 1.0], method=rkarm.Method.from_toml(path), first_step=0.3,
                          rtol=1e3, atol=1e3, dense_output=True)  # fmt: skip
    roundoff = float(np.max(np.abs(results[53] - results[160])))
    assert np.max(np.abs(res.sol(0.12) - results[160])) <= 10 * max(roundoff, 1e-15)


def test_events_are_located_to_1e_10() -> None:
    # harmonic oscillator y'' = -y from (1, 0): y1 = cos t crosses zero at pi/2 + k pi
    sys = LinearSystem([[0.0, 1.0], [-1.0, 0.0]])

    def down(t, y):
        return y[0]

    down.direction = -1
    res = rkarm.solve_ivp(sys, (0.0, 10.0), [1.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12, events=down)
    np.testing.assert_allclose(res.t_events[0], [np.pi / 2, 5 * np.pi / 2], atol=1e-10)
    assert res.y_events[0].shape == (2, 2)
    np.testing.assert_allclose(res.y_events[0][:, 0], 0.0, atol=1e-10)


def test_terminal_event_stops_the_run_at_the_event() -> None:
    # a ball thrown up at 10 m/s under g = 9.81 lands at t = 2 * 10 / 9.81
    def ground(t, y):
        return y[0]

    ground.terminal = True
    ground.direction = -1
    res = rkarm.solve_ivp(
        lambda t, y: np.array([y[1], -9.81]), (0.0, 10.0), [0.0, 10.0], method="Tsit5", events=ground,
        rtol=1e-10, atol=1e-12, dense_output=True,
    )  # fmt: skip
    assert res.status == 1 and "termination event" in res.message
    assert res.t[-1] == pytest.approx(20 / 9.81, abs=1e-10)
    assert res.t_events[0][0] == pytest.approx(20 / 9.81, abs=1e-10)
    assert abs(res.y[0, -1]) < 1e-9
    assert res.sol.t_max == pytest.approx(20 / 9.81, abs=1e-10)


def test_terminal_after_k_occurrences_and_kepler_builtin() -> None:
    sys = Kepler()
    y0 = Kepler.initial_state(0.5)

    def crossing(t, y):
        return y[1]

    # as in SciPy, a function that is zero at t0 reports t0 as its first event
    crossing.terminal = 3  # so the third occurrence is t = 2 pi
    res = rkarm.solve_ivp(sys, (0.0, 20.0), y0, method="Vern8", rtol=1e-12, atol=1e-12, events=crossing)
    assert res.status == 1
    np.testing.assert_allclose(res.t_events[0], [0.0, np.pi, 2 * np.pi], atol=1e-9)
    assert res.t[-1] == pytest.approx(2 * np.pi, abs=1e-9)


def test_t_eval_uses_the_dense_output() -> None:
    sys, span, y0, _ = linear_problem()
    te = np.linspace(0.0, 3.0, 31)
    res = rkarm.solve_ivp(sys, span, y0, method="DOP853", t_eval=te, rtol=1e-11, atol=1e-12)
    np.testing.assert_array_equal(res.t, te)
    full = rkarm.solve_ivp(sys, span, y0, method="DOP853", dense_output=True, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(res.y, full.sol(te), atol=1e-12)
    A, b = sys.A, sys.b
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = A, b
    for k in (7, 19):
        np.testing.assert_allclose(res.y[:, k], (expm(te[k] * M) @ np.append(y0, 1))[:4], atol=1e-9)


def test_backward_adaptive_integration() -> None:
    res = rkarm.solve_ivp(
        lambda t, y: -y, (2.0, 0.0), [1.0], method="DOPRI5", rtol=1e-10, atol=1e-12, dense_output=True
    )
    assert res.y[0, -1] == pytest.approx(np.exp(2.0), rel=1e-8)
    assert res.sol(1.0)[0] == pytest.approx(np.exp(1.0), rel=1e-7)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"rtol": 0.0}, InvalidArgumentError, "rtol: must be positive"),
        ({"rtol": -1.0}, InvalidArgumentError, "rtol: must be positive"),
        ({"rtol": [1e-3, 1e-3]}, ShapeError, "rtol: must be a scalar"),
        ({"atol": [1e-6, 1e-6, 1e-6]}, ShapeError, r"atol: must be a scalar or have shape \(2,\)"),
        ({"atol": -1e-6}, InvalidArgumentError, "atol: must be non-negative"),
        ({"max_step": 0.0}, InvalidArgumentError, "max_step: must be positive"),
        ({"first_step": -0.1}, InvalidArgumentError, "first_step: must be positive"),
        ({"t_eval": [0.5, 0.2]}, InvalidArgumentError, "t_eval: must be sorted"),
        ({"t_eval": [-1.0]}, InvalidArgumentError, "outside t_span"),
        ({"controller": "bang-bang"}, InvalidArgumentError, "controller: 'bang-bang'"),
        ({"controller": {"safety": 2.0}}, InvalidArgumentError, "controller: needs 0 < safety <= 1"),
        ({"error_estimate": "guess"}, InvalidArgumentError, "error_estimate: 'guess'"),
        ({"events": [3.0]}, InvalidArgumentError, r"events\[0\]: must be callable"),
    ],
)
def test_bad_adaptive_input(kwargs, error, match) -> None:
    args = {"fun": lambda t, y: -y, "t_span": (0.0, 1.0), "y0": [1.0, 1.0]} | kwargs
    with pytest.raises(error, match=match) as e:
        rkarm.solve_ivp(**args)
    assert isinstance(e.value, RkarmError | ValueError)


def test_event_functions_that_raise_or_return_arrays() -> None:
    def bad(t, y):
        raise ZeroDivisionError("in the event")

    with pytest.raises(ZeroDivisionError):
        rkarm.solve_ivp(lambda t, y: -y, (0, 1), [1.0], events=bad)

    def vector(t, y):
        return y

    with pytest.raises(ShapeError, match="event function 0 returned"):
        rkarm.solve_ivp(lambda t, y: -y, (0, 1), [1.0, 2.0], events=vector)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_blow_up_stops_with_status_minus_one_keeping_accepted_steps() -> None:
    # y' = y^2, y(0) = 1 blows up at t = 1
    res = rkarm.solve_ivp(lambda t, y: y**2, (0.0, 2.0), [1.0], method="DOPRI5", rtol=1e-8, atol=1e-8)
    assert res.status == -1 and not res.success
    assert "step size" in res.message
    assert 0.99 < res.t[-1] < 1.01 and np.all(np.isfinite(res.y))
    assert len(res.t) == res.naccept + 1


def test_max_steps_stops_the_run_without_hanging() -> None:
    res = rkarm.solve_ivp(lambda t, y: -y, (0.0, 100.0), [1.0], method="RK45", max_step=1e-3, max_steps=50)
    assert res.status == -1 and "step limit" in res.message and res.nsteps == 50


def test_builtin_events_run_without_python_and_match_python_events() -> None:
    from rkarm.events import LinearEvent, crossing

    sys = Kepler()
    y0 = Kepler.initial_state(0.5)
    native = crossing(1, 0.0, direction=1)
    py_event = lambda t, y: y[1]  # noqa: E731
    py_event.direction = 1
    a = rkarm.solve_ivp(sys, (0.0, 20.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, events=native)
    b = rkarm.solve_ivp(sys, (0.0, 20.0), y0, method="DOP853", rtol=1e-12, atol=1e-12, events=py_event)
    # rising crossings of the x-axis: t = 2 pi k (and t0, where y1 = 0 and rises)
    np.testing.assert_allclose(a.t_events[0], [0.0, 2 * np.pi, 4 * np.pi, 6 * np.pi], atol=1e-9)
    np.testing.assert_allclose(a.t_events[0], b.t_events[0], atol=1e-12)
    assert native(0.0, y0) == y0[1]
    stop = LinearEvent({0: 1.0, 1: 1.0}, 0.0, terminal=True)  # q1 + q2 = 0
    c = rkarm.solve_ivp(sys, (0.0, 20.0), y0, method="DOPRI5", rtol=1e-10, atol=1e-12, events=stop)
    assert c.status == 1 and abs(c.y[0, -1] + c.y[1, -1]) < 1e-8
    with pytest.raises(ShapeError, match="component 7"):
        rkarm.solve_ivp(sys, (0.0, 1.0), y0, events=crossing(7))


def test_controller_presets_are_the_published_constants():
    """The presets come from the core (PiController::PRESETS); the reference values are those printed in
    Hairer's codes (dopri5.f: SAFE=0.9, BETA=0.04, FAC1=0.2, FAC2=10; dop853.f: SAFE=0.9, BETA=0, FAC1=0.333,
    FAC2=6) and SciPy's own module constants for its I controller."""
    from scipy.integrate._ivp import rk as scipy_rk

    from rkarm.ivp import CONTROLLERS

    scipy = (scipy_rk.SAFETY, 0.0, scipy_rk.MIN_FACTOR, scipy_rk.MAX_FACTOR)
    assert CONTROLLERS == {
        "hairer": (0.9, 0.04, 0.2, 10.0),
        "hairer-dop853": (0.9, 0.0, 0.333, 6.0),
        "scipy": scipy,
        "I": scipy,
    }
