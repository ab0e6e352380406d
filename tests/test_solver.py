"""rkarm.Solver, the adaptive run stepped from Python: Hairer's counts (dopri5.f), closed-form accuracy step
by step, the steps and polynomials of solve_ivp's whole run, SciPy's OdeSolver interface, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

import rkarm
from rkarm.errors import InvalidArgumentError, ShapeError
from rkarm.systems import ARENSTORF_PERIOD, ARENSTORF_Y0, Kepler, ThreeBody


def oscillator(t, y):
    return np.array([y[1], -y[0]])


def kepler(t, y):
    r3 = np.hypot(y[0], y[1]) ** 3
    return np.array([y[2], y[3], -y[0] / r3, -y[1] / r3])


def run_to_end(s: rkarm.Solver) -> tuple[list[float], list[np.ndarray]]:
    ts, ys = [s.t], [s.y]
    while s.status == "running":
        assert s.step() is None or s.status == "failed"
        ts.append(s.t)
        ys.append(s.y)
    return ts, ys


@pytest.mark.parametrize("fun", [ThreeBody(0.012277471), None], ids=["built-in", "callable"])
def test_dopri5_stepped_from_python_reproduces_hairers_counts(fun) -> None:
    # dr_dopri5's run (rtol = atol = 1e-7, H = 1e-4): dopri5.f reports NFCN 1430 (2 more than
    # it evaluates, one of them for our f(t0, y0) counted once), 238 steps, 217 accepted, 21 rejected
    if fun is None:
        from test_adaptive import arenstorf_py as fun
    s = rkarm.Solver(fun, 0.0, ARENSTORF_Y0, ARENSTORF_PERIOD, "DOPRI5", rtol=1e-7, atol=1e-7, first_step=1e-4)
    run_to_end(s)
    assert (s.status, s.nfev + 1, s.nsteps, s.naccept, s.nreject) == ("finished", 1430, 238, 217, 21)
    # dopri5.f's final state for this run
    ref = [9.940021704030663e-01, 9.040891036151961e-06, 1.459758305600828e-03, -2.001245515834718e00]
    np.testing.assert_allclose(s.y, ref, atol=1e-9)


@pytest.mark.parametrize("method", ["DOP853", "DOPRI5", "Tsit5", "RK4", "RKCeM", "LF5"])
def test_every_step_and_its_polynomial_follow_the_closed_form(method) -> None:
    # y = (cos t, -sin t); RK4, RKCeM and LF5 have no embedded pair (step doubling, Hermite output)
    jvp = lambda t, y, v: np.array([v[1], -v[0]])  # noqa: E731
    s = rkarm.Solver(oscillator, 0.0, [1.0, 0.0], 6.0, method, rtol=1e-9, atol=1e-9, jvp=jvp)
    own_extension = method in ("DOP853", "DOPRI5", "Tsit5")
    exact = lambda t: np.array([np.cos(t), -np.sin(t)])  # noqa: E731
    worst = err_old = 0.0
    while s.status == "running":
        s.step()
        err = np.abs(s.y - exact(s.t)).max()
        worst = max(worst, err)
        sol = s.dense_output()
        mid = s.t_old + 0.5 * (s.t - s.t_old)
        assert sol.t_min <= mid <= sol.t_max
        # the interpolant errs by the ends' errors (the Hermite weights of the end values sum to one; those
        # of the slopes, errors of f(y) of the same size, are at most h/4) plus, for cubic Hermite
        # interpolation, at most h^4 max|y| / 384 (here max|y| = 1)
        ends = 2 * max(err, err_old)
        bound = ends + (1e-7 if own_extension else s.step_size**4 / 384 + 1e-12)
        assert np.abs(sol(mid) - exact(mid)).max() < bound
        err_old = err
    assert s.status == "finished" and s.t == 6.0
    assert worst < 1e-5  # rtol = atol = 1e-9; RKCeM's step-doubling estimate lets it drift to about 1e-6


@pytest.mark.filterwarnings("ignore:RKHM:RuntimeWarning")  # its mean's fallbacks, counted in both runs
@pytest.mark.parametrize("method", ["RK45", "DOP853", "RK4", "RKHM", "LF7"])
@pytest.mark.parametrize("builtin", [False, True], ids=["callable", "built-in"])
def test_the_solver_takes_the_steps_of_solve_ivps_whole_run(method, builtin) -> None:
    # the same core loop, stepped from Python or run to the end in Rust: equal to the bit
    fun = Kepler() if builtin else kepler
    y0 = Kepler.initial_state(0.5)
    opts = {"rtol": 1e-8, "atol": 1e-8, "second_derivative": "central"}  # y'' for LF7
    whole = rkarm.solve_ivp(fun, (0.0, 7.0), y0, method, dense_output=True, **opts)
    s = rkarm.Solver(fun, 0.0, y0, 7.0, method, **opts)
    ts, ys = [s.t], [s.y]
    probes = []
    while s.status == "running":
        s.step()
        ts.append(s.t)
        ys.append(s.y)
        t_mid = s.t_old + 0.37 * s.step_size
        probes.append((t_mid, s.dense_output()(t_mid)))
    np.testing.assert_array_equal(ts, whole.t)
    np.testing.assert_array_equal(np.array(ys).T, whole.y)
    assert (s.nsteps, s.naccept, s.nreject, s.nfev) == (whole.nsteps, whole.naccept, whole.nreject, whole.nfev)
    for t_mid, y_mid in probes:
        np.testing.assert_array_equal(y_mid, whole.sol(t_mid))


def test_backward_and_scipy_interface() -> None:
    s = rkarm.Solver(lambda t, y: -y, 1.0, [np.exp(-1.0)], 0.0, "DOP853", rtol=1e-11, atol=1e-13)
    theirs = scipy.integrate.DOP853(lambda t, y: -y, 1.0, [np.exp(-1.0)], 0.0, rtol=1e-11, atol=1e-13)
    assert (s.direction, s.n, s.t_old, s.step_size, s.t_bound) == (theirs.direction, theirs.n, None, None, 0.0)
    run_to_end(s)
    assert s.t == 0.0 and abs(s.y[0] - 1.0) < 1e-11
    assert s.t_old > s.t and s.step_size > 0
    with pytest.raises(RuntimeError, match="finished"):
        s.step()


def test_bad_input_and_failures_say_what_to_change() -> None:
    with pytest.raises(InvalidArgumentError, match="rtol"):
        rkarm.Solver(oscillator, 0.0, [1.0, 0.0], 1.0, rtol=-1.0)
    with pytest.raises(ShapeError):
        rkarm.Solver(lambda t, y: np.zeros(3), 0.0, [1.0, 0.0], 1.0)
    with pytest.raises(InvalidArgumentError, match="fun"):
        rkarm.Solver(42, 0.0, [1.0], 1.0)
    with pytest.raises(InvalidArgumentError, match="y0"):
        rkarm.Solver(Kepler(), 0.0, [1.0, 0.0], 1.0)
    s = rkarm.Solver(oscillator, 0.0, [1.0, 0.0], 1.0)
    with pytest.raises(InvalidArgumentError, match="step"):
        s.dense_output()

    calls = []

    def breaks_later(t, y):
        calls.append(t)
        if len(calls) > 20:
            raise ValueError("the model broke")
        return -y

    s = rkarm.Solver(breaks_later, 0.0, [1.0], 100.0, "RK45")
    with pytest.raises(ValueError, match="the model broke"):
        run_to_end(s)
    assert s.status == "failed" and 0.0 < s.t < 100.0  # the last accepted state is kept

    # y' = y^2 from y(0) = 1 blows up at t = 1: the step that fails there returns the message
    s = rkarm.Solver(lambda t, y: y * y, 0.0, [1.0], 2.0, rtol=1e-6, atol=1e-9)
    messages = [s.step() for _ in iter(lambda: s.status == "running", False)]
    assert s.status == "failed" and messages[-1] == s.message and "step size" in s.message
    assert abs(s.t - 1.0) < 1e-3
    assert all(m is None for m in messages[:-1])


def test_a_vectorized_right_hand_side_gives_the_same_steps() -> None:
    # SciPy's vectorized convention: fun takes and returns columns (n, k)
    columns = lambda t, y: np.vstack([y[1], -y[0]])  # noqa: E731
    a = rkarm.Solver(oscillator, 0.0, [1.0, 0.0], 3.0, "Tsit5", rtol=1e-8)
    b = rkarm.Solver(columns, 0.0, [1.0, 0.0], 3.0, "Tsit5", rtol=1e-8, vectorized=True)
    for s in (a, b):
        run_to_end(s)
    assert (a.t, a.naccept, a.nfev) == (b.t, b.naccept, b.nfev)
    np.testing.assert_array_equal(a.y, b.y)


def test_a_solver_made_in_one_thread_steps_in_another() -> None:
    # the solver owns its run (no thread-bound state): another thread may step it
    import threading

    s = rkarm.Solver(oscillator, 0.0, [1.0, 0.0], 2.0, "DOP853", rtol=1e-10, atol=1e-10)
    errors: list[BaseException] = []

    def finish() -> None:
        try:
            run_to_end(s)
        except BaseException as e:  # any, reported below
            errors.append(e)

    worker = threading.Thread(target=finish)
    worker.start()
    worker.join()
    assert not errors and s.status == "finished"
    np.testing.assert_allclose(s.y, [np.cos(2.0), -np.sin(2.0)], atol=1e-9)
