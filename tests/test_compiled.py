"""Compiled right-hand sides (rkarm.compile_rhs, rkarm.CompiledSystem) and ensembles (rkarm.solve_ivp_batch).

References: the built-in ThreeBody and Kepler systems (the same formulas in Rust), SciPy's DOP853 with the
same Python function at tight tolerance, closed forms (exponential decay), and each run of an ensemble
against the same run alone through rkarm.solve_ivp.
"""

from __future__ import annotations

import ctypes
import fractions
import os
import pickle
import signal
import threading
import time

import numpy as np
import pytest
import scipy
import scipy.integrate

import rkarm
from rkarm.errors import Interrupted, InvalidArgumentError, NotSupportedError, RkarmError, ShapeError

numba = pytest.importorskip("numba")  # declared in the test extra; absent only where rkarm[numba] is not

MU = 0.012277471
Y0 = rkarm.systems.ARENSTORF_Y0
PERIOD = rkarm.systems.ARENSTORF_PERIOD
TIGHT = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-10}


def three_body(t, y, dydt, p):
    """The restricted three-body problem as crates/rkarm-core's ThreeBody writes it, p = [mu]."""
    mu = p[0]
    mu1 = 1.0 - mu
    r1 = (y[0] + mu) * (y[0] + mu) + y[1] * y[1]
    r2 = (y[0] - mu1) * (y[0] - mu1) + y[1] * y[1]
    d1 = r1 * np.sqrt(r1)
    d2 = r2 * np.sqrt(r2)
    dydt[0] = y[2]
    dydt[1] = y[3]
    dydt[2] = y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2
    dydt[3] = y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2


three_body_jit = numba.njit(three_body)  # what a compiled function calls must be compiled too


def three_body_returning(t, y, p):
    out = np.empty(4)
    three_body_jit(t, y, out, p)
    return out


def decay(t, y, p):
    return -p[0] * y


@pytest.fixture(scope="module")
def arenstorf() -> rkarm.CompiledSystem:
    return rkarm.compile_rhs(three_body, n=4, params=[MU])


def test_compiled_three_body_runs_as_the_builtin_does(arenstorf: rkarm.CompiledSystem) -> None:
    builtin = rkarm.solve_ivp(rkarm.systems.ThreeBody(MU), (0.0, PERIOD), Y0, **TIGHT)
    compiled = rkarm.solve_ivp(arenstorf, (0.0, PERIOD), Y0, **TIGHT)
    # the same formula in numba and in Rust: the same steps, the states equal to rounding
    assert compiled.nfev == builtin.nfev and compiled.t.shape == builtin.t.shape
    assert np.abs(compiled.y - builtin.y).max() < 1e-9
    assert np.abs(compiled.y[:, -1] - Y0).max() < 1e-5  # the orbit closes after one period
    returning = rkarm.compile_rhs(three_body_returning, n=4, params=[MU])
    assert not returning._source[3]  # three arguments: the returning form
    again = rkarm.solve_ivp(returning, (0.0, PERIOD), Y0, **TIGHT)
    assert np.array_equal(again.y, compiled.y)


def test_every_returning_form_gives_the_same_numbers(arenstorf: rkarm.CompiledSystem) -> None:
    def as_tuple(t, y, p):
        out = np.empty(4)
        three_body_jit(t, y, out, p)
        return (out[0], out[1], out[2], out[3])

    def mixed(t, y, p):  # an int among floats: stored through numpy
        return (y[1], 0)

    ref = rkarm.solve_ivp(arenstorf, (0.0, 1.0), Y0, **TIGHT)
    again = rkarm.solve_ivp(rkarm.compile_rhs(as_tuple, 4, [MU]), (0.0, 1.0), Y0, **TIGHT)
    assert np.array_equal(again.y, ref.y)
    assert rkarm.compile_rhs(mixed, 2)(0.0, [1.0, 2.0]).tolist() == [2.0, 0.0]


def test_compiled_agrees_with_scipy_on_the_python_function(arenstorf: rkarm.CompiledSystem) -> None:
    # the same Python function under SciPy (args=(p,)), at tight tolerance, as the independent reference
    mu = 0.02
    ref = scipy.integrate.solve_ivp(
        three_body_returning, (0.0, 2.0), Y0, method="DOP853", rtol=1e-13, atol=1e-13, args=(np.array([mu]),)
    )
    # the parameters through solve_ivp's args (SciPy's way), and through with_params
    for res in (
        rkarm.solve_ivp(arenstorf, (0.0, 2.0), Y0, args=(mu,), method="DOP853", rtol=1e-12, atol=1e-12),
        rkarm.solve_ivp(arenstorf.with_params([mu]), (0.0, 2.0), Y0, method="DOP853", rtol=1e-12, atol=1e-12),
    ):
        assert np.abs(res.y[:, -1] - ref.y[:, -1]).max() < 1e-8
    assert arenstorf.params.tolist() == [MU]  # with_params made a new system
    with pytest.raises(ShapeError, match="compiled for 1 parameters"):
        arenstorf.with_params([0.1, 0.2])


def _sig() -> object:
    t = numba.types
    return t.void(t.float64, t.CPointer(t.float64), t.CPointer(t.float64), t.CPointer(t.float64))


@pytest.fixture(scope="module")
def hand_made() -> object:
    @numba.cfunc(_sig())
    def f(t, y, dydt, p):  # pragma: no cover (compiled)
        dydt[0] = -p[0] * y[0]

    return f


def _ctypes_decay() -> object:
    proto = ctypes.CFUNCTYPE(None, ctypes.c_double, *[ctypes.POINTER(ctypes.c_double)] * 3)

    @proto
    def f(t, y, dydt, p):
        dydt[0] = -p[0] * y[0]

    return f


def test_every_door_takes_a_compiled_function(hand_made: object) -> None:
    """A numba cfunc, a LowLevelCallable, a ctypes callback and a cffi callback: y' = -p y, closed form."""
    cffi = pytest.importorskip("cffi")
    ffi = cffi.FFI()

    @ffi.callback("void(double, const double *, double *, const double *)")
    def with_cffi(t, y, dydt, p):
        dydt[0] = -p[0] * y[0]

    doors = {
        "numba": hand_made,
        "LowLevelCallable": scipy.LowLevelCallable(hand_made.ctypes),
        "ctypes": _ctypes_decay(),
        "cffi": with_cffi,
    }
    for name, fun in doors.items():
        res = rkarm.solve_ivp(fun, (0.0, 1.0), [1.0], args=(3.0,), method="DOP853", rtol=1e-12, atol=1e-14)
        assert abs(res.y[0, -1] - np.exp(-3.0)) < 1e-11, name
        system = rkarm.CompiledSystem(fun, 1, [3.0])
        assert abs(system(0.0, [2.0])[0] + 6.0) < 1e-15, name


def test_wrong_signatures_are_named() -> None:
    t = numba.types

    @numba.cfunc(t.float64(t.float64, t.CPointer(t.float64)))
    def scalar(x, y):  # pragma: no cover (compiled)
        return x

    with pytest.raises(InvalidArgumentError, match=r"signature .*float64.*rkarm calls void fun\(double t"):
        rkarm.solve_ivp(scalar, (0.0, 1.0), [1.0])
    bare = ctypes.CFUNCTYPE(None, ctypes.c_double)(lambda x: None)
    with pytest.raises(InvalidArgumentError, match="c_double"):
        rkarm.CompiledSystem(bare, 1)
    lib = ctypes.CDLL(None)
    with pytest.raises(InvalidArgumentError, match="without argtypes"):
        rkarm.CompiledSystem(lib.printf, 1)
    with pytest.raises(InvalidArgumentError, match="compile_rhs"):
        rkarm.CompiledSystem(lambda t, y: y, 1)
    with pytest.raises(InvalidArgumentError, match="params"):
        rkarm.compile_rhs(decay, 1, [np.nan])


def test_numba_errors_and_wrong_shapes_are_reported() -> None:
    def not_numba(t, y, p):
        return fractions.Fraction(1, 3) * y

    with pytest.raises(InvalidArgumentError, match="numba could not compile 'not_numba'"):
        rkarm.compile_rhs(not_numba, 1)

    def too_short(t, y, p):
        return y[:1]

    rhs = rkarm.compile_rhs(too_short, 2)
    with pytest.raises(ShapeError, match=r"returned shape \(1,\); it must return \(2,\)"):
        rkarm.solve_ivp(rhs, (0.0, 1.0), [1.0, 2.0])
    with pytest.raises(ShapeError, match="y0 has 3 components but the compiled system has n = 2"):
        rkarm.solve_ivp(rkarm.compile_rhs(decay, 2, [1.0]), (0.0, 1.0), [1.0, 2.0, 3.0])


def test_nan_written_by_a_compiled_function_stops_the_run_with_the_component_named() -> None:
    def root(t, y, dydt, p):
        dydt[0] = np.sqrt(p[0] - t)

    rhs = rkarm.compile_rhs(root, 1, [1.0])
    fixed = rkarm.solve_ivp(rhs, (0.0, 2.0), [0.0], method="RK4", h=0.1)
    assert fixed.status == -1 and "wrote NaN into component 0" in fixed.message
    assert abs(fixed.t[-1] - 1.0) < 1e-12  # what was computed before is kept
    with pytest.raises(RkarmError, match="wrote NaN into component 0") as info:
        rkarm.solve_ivp(rhs, (0.0, 2.0), [0.0], method="DOP853")
    part = info.value.partial
    assert part["t"][-1] <= 1.0 and part["status"] == -1


def test_a_compiled_jacobian_gives_the_limiting_formulas_their_order() -> None:
    # y' = A y through a compiled f and jac, against the built-in LinearSystem with its exact y'' = A f
    a = np.array([[0.0, 1.0], [-4.0, -0.3]])

    def linear(t, y, p):
        return np.array([p[0] * y[0] + p[1] * y[1], p[2] * y[0] + p[3] * y[1]])

    def jac(t, y, p):
        return np.array([[p[0], p[1]], [p[2], p[3]]])

    rhs = rkarm.compile_rhs(linear, 2, a.ravel(), jac=jac)
    builtin = rkarm.systems.LinearSystem(a)
    for name in ("LF5", "LF7"):
        ours = rkarm.solve_ivp(rhs, (0.0, 2.0), [1.0, 0.0], method=name, h=0.05)
        ref = rkarm.solve_ivp(builtin, (0.0, 2.0), [1.0, 0.0], method=name, h=0.05)
        assert ours.extra["n_second_derivatives"] > 0
        assert np.abs(ours.y - ref.y).max() < 1e-12, name
    no_jac = rkarm.compile_rhs(linear, 2, a.ravel())
    refused = rkarm.solve_ivp(no_jac, (0.0, 2.0), [1.0, 0.0], method="LF5", h=0.05)
    assert refused.status == -1 and "no exact y''" in refused.message


def test_the_gil_is_released_while_compiled_code_runs(arenstorf: rkarm.CompiledSystem) -> None:
    # this thread wakes from a short sleep while a long compiled run goes on in another: it needs the GIL
    # to wake, so with the GIL held by the run it could only wake after the run ended
    started, times = threading.Event(), {}

    def run() -> None:
        started.set()
        rkarm.solve_ivp(arenstorf, (0.0, 3000 * PERIOD), Y0, method="DOP853", rtol=1e-12, atol=1e-12)
        times["run"] = time.perf_counter()

    worker = threading.Thread(target=run)
    worker.start()
    started.wait()
    time.sleep(0.05)
    times["awake"] = time.perf_counter()
    worker.join()
    assert times["awake"] < times["run"] - 0.05


def test_a_compiled_system_from_python_pickles_and_one_from_a_pointer_says_why_not(
    arenstorf: rkarm.CompiledSystem, hand_made: object
) -> None:
    again = pickle.loads(pickle.dumps(arenstorf.with_params([0.02])))
    assert again.params.tolist() == [0.02]
    assert np.array_equal(again(0.0, Y0), arenstorf.with_params([0.02])(0.0, Y0))
    with pytest.raises(NotSupportedError, match="compile_rhs"):
        pickle.dumps(rkarm.CompiledSystem(hand_made, 1))


def test_compile_rhs_without_numba_says_how_to_get_it(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real_import = builtins.__import__

    def no_numba(name: str, *args: object, **kwargs: object) -> object:
        if name == "numba":
            raise ImportError("no numba here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_numba)
    with pytest.raises(NotSupportedError, match=r"rkarm\[numba\]"):
        rkarm.compile_rhs(decay, 1)


# ensembles


def _perturbed(count: int, seed: int = 1) -> np.ndarray:
    return Y0 + np.random.default_rng(seed).normal(0.0, 1e-4, (count, 4))


@pytest.mark.parametrize("stepping", [dict(TIGHT), {"method": "RK4", "h": 1e-3}])
def test_every_run_of_an_ensemble_is_the_run_alone(arenstorf: rkarm.CompiledSystem, stepping: dict) -> None:
    starts = _perturbed(7)
    ts = np.linspace(0.0, 3.0, 5)
    for system in (arenstorf, rkarm.systems.ThreeBody(MU)):
        ens = rkarm.solve_ivp_batch(system, (0.0, 3.0), starts, t_eval=ts, threads=2, **stepping)
        assert len(ens) == 7 and ens.y.shape == (7, 4, 5) and np.array_equal(ens.t, ts)
        assert ens.success.all()
        for k, y0 in enumerate(starts):
            alone = rkarm.solve_ivp(system, (0.0, 3.0), y0, t_eval=ts, **stepping)
            assert np.array_equal(ens.y[k], alone.y)
            assert np.array_equal(ens.y_end[k], alone.y[:, -1])
            assert ens.nfev[k] == alone.nfev and ens[k].naccept == alone.naccept
        # without t_eval only the end states, the same
        ends = rkarm.solve_ivp_batch(system, (0.0, 3.0), starts, **stepping)
        assert ends.y is None and np.array_equal(ends.y_end, ens.y_end) and (ends.t_end == 3.0).all()


def test_one_compiled_function_serves_a_parameter_sweep(arenstorf: rkarm.CompiledSystem) -> None:
    mus = np.array([[0.01], [MU], [0.03]])
    ens = rkarm.solve_ivp_batch(arenstorf, (0.0, 2.0), Y0, params=mus, **TIGHT)
    for k, mu in enumerate(mus[:, 0]):
        alone = rkarm.solve_ivp(rkarm.systems.ThreeBody(mu), (0.0, 2.0), Y0, **TIGHT)
        assert np.abs(ens.y_end[k] - alone.y[:, -1]).max() < 1e-9
    # built-in systems vary through a list of systems
    listed = rkarm.solve_ivp_batch([rkarm.systems.ThreeBody(mu) for mu in mus[:, 0]], (0.0, 2.0), Y0, **TIGHT)
    assert np.abs(listed.y_end - ens.y_end).max() < 1e-9
    with pytest.raises(InvalidArgumentError, match="only a compiled system takes parameters"):
        rkarm.solve_ivp_batch(rkarm.systems.ThreeBody(), (0.0, 2.0), Y0, params=mus)
    with pytest.raises(ShapeError, match=r"3 systems .* for 2 initial states"):
        rkarm.solve_ivp_batch(arenstorf, (0.0, 2.0), _perturbed(2), params=mus)


def test_a_failing_run_has_its_status_and_the_others_go_on() -> None:
    def root(t, y, dydt, p):
        dydt[0] = np.sqrt(p[0] - t)

    rhs = rkarm.compile_rhs(root, 1, [3.0])
    ens = rkarm.solve_ivp_batch(rhs, (0.0, 2.0), [0.0], params=[[3.0], [1.0], [5.0]], method="RK4", h=0.01)
    assert ens.status.tolist() == [0, -1, 0]
    assert "wrote NaN into component 0" in ens.message[1]
    assert ens.t_end[1] < 1.0 < ens.t_end[0]
    exact = [2 / 3 * (p**1.5 - (p - 2.0) ** 1.5) for p in (3.0, 5.0)]  # y(2) = integral of sqrt(p - t)
    assert abs(ens.y_end[0, 0] - exact[0]) < 1e-8 and abs(ens.y_end[2, 0] - exact[1]) < 1e-8
    with pytest.raises(InvalidArgumentError, match="run 1, component 0 is nan"):
        rkarm.solve_ivp_batch(rhs, (0.0, 1.0), [[0.0], [np.nan]])


def test_python_functions_are_refused_with_the_way_out() -> None:
    with pytest.raises(InvalidArgumentError, match=r"compile it with rkarm.compile_rhs"):
        rkarm.solve_ivp_batch(lambda t, y: -y, (0.0, 1.0), [1.0])


LONG = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-12}


def test_ctrl_c_keeps_the_finished_runs(arenstorf: rkarm.CompiledSystem) -> None:
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(Interrupted) as info:
            rkarm.solve_ivp_batch(arenstorf, (0.0, 20 * PERIOD), _perturbed(400), threads=1, **LONG)
    finally:
        timer.cancel()
    part = info.value.partial
    assert isinstance(part, rkarm.EnsembleResult) and len(part) == 400
    assert np.any(part.status == -2)
    finished = np.flatnonzero(part.status == 0)
    assert finished.size > 0  # a run takes about 10 ms: some finished in the half second
    for k in finished[:2]:
        alone = rkarm.solve_ivp(
            arenstorf, (0.0, 20 * PERIOD), _perturbed(400)[k], method="DOP853", rtol=1e-12, atol=1e-12
        )
        assert np.array_equal(part.y_end[k], alone.y[:, -1])


# compiled control laws in rkarm.simulate


def pid_law(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p):
    return p[0] * (theta_d - theta) + p[1] * (dtheta_d - dtheta) + p[2] * x


def pid_law_inplace(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, tau, p):
    for i in range(theta.size):
        tau[i] = p[0] * (theta_d[i] - theta[i]) + p[1] * (dtheta_d[i] - dtheta[i]) + p[2] * x[i]


ARM = rkarm.models.PlanarChain([1.0, 1.0, 1.0], [2.0, 1.0, 1.0])
TARGET = (np.pi / 2, 0.3, -0.2)
THETA0 = [0.1, 0.2, 0.3]


def test_a_compiled_law_runs_as_the_builtin_law_it_writes() -> None:
    # the built-in PID (Rust) as the second implementation of the same law; both forms of the Python law
    builtin = rkarm.simulate(
        ARM, rkarm.control.PID(TARGET, kp=60.0, kd=20.0, ki=5.0), (0, 3), theta0=THETA0, method="RK4", h=0.005
    )
    for fun in (pid_law, pid_law_inplace):
        law = rkarm.control.CompiledLaw(target=TARGET, fun=fun, params=(60.0, 20.0, 5.0))
        ours = rkarm.simulate(ARM, law, (0, 3), theta0=THETA0, method="RK4", h=0.005)
        assert ours.status == 0 and law.law == "compiled"
        assert np.abs(ours.theta - builtin.theta).max() < 1e-11
        assert np.abs(ours.tau - builtin.tau).max() < 1e-8 * np.abs(builtin.tau).max()
    # a quintic path and a torque limit apply to it as to every law
    path = rkarm.control.Quintic(duration=2.0, start=THETA0)
    limited = {"path": path, "torque_limit": 80.0}
    ours = rkarm.simulate(
        ARM,
        rkarm.control.CompiledLaw(target=TARGET, fun=pid_law, params=(60.0, 20.0, 5.0), **limited),
        (0, 3),
        theta0=THETA0,
        method="RK4",
        h=0.005,
    )
    theirs = rkarm.simulate(
        ARM,
        rkarm.control.PID(TARGET, kp=60.0, kd=20.0, ki=5.0, **limited),
        (0, 3),
        theta0=THETA0,
        method="RK4",
        h=0.005,
    )
    assert np.abs(ours.theta - theirs.theta).max() < 1e-11 and np.abs(ours.tau).max() <= 80.0


def test_a_compiled_law_against_scipy_on_the_closed_loop_in_numpy() -> None:
    # the closed loop written out: x' = theta_d - theta, theta'' = forward dynamics of the law's torque
    p = (40.0, 12.0, 0.0)
    law = rkarm.control.CompiledLaw(target=TARGET, fun=pid_law, params=p)
    ours = rkarm.simulate(ARM, law, (0, 2), theta0=THETA0, method="DOP853", rtol=1e-11, atol=1e-11, t_eval=[2.0])

    def loop(t, u):
        x, th, w = u[:3], u[3:6], u[6:]
        tau = pid_law(t, th, w, np.array(TARGET), np.zeros(3), np.zeros(3), x, np.array(p))
        return np.concatenate([np.array(TARGET) - th, w, ARM.forward_dynamics(th, w, tau)])

    u0 = np.concatenate([np.zeros(3), THETA0, np.zeros(3)])
    ref = scipy.integrate.solve_ivp(loop, (0, 2), u0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.abs(ours.theta[-1] - ref.y[3:6, -1]).max() < 1e-8


def test_a_hand_compiled_law_and_a_bad_one() -> None:
    @numba.cfunc(_sig())
    def pd(t, s, tau, p):  # pragma: no cover (compiled)
        for i in range(3):
            tau[i] = p[0] * (s[6 + i] - s[i]) + p[1] * (s[9 + i] - s[3 + i])

    ours = rkarm.simulate(
        ARM,
        rkarm.control.CompiledLaw(target=TARGET, fun=pd, params=(60.0, 20.0)),
        (0, 2),
        theta0=THETA0,
        method="RK4",
        h=0.005,
    )
    theirs = rkarm.simulate(
        ARM, rkarm.control.PID(TARGET, kp=60.0, kd=20.0), (0, 2), theta0=THETA0, method="RK4", h=0.005
    )
    assert np.abs(ours.theta - theirs.theta).max() < 1e-11

    def late_nan(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p):
        return np.sqrt(p[0] - t) * (theta_d - theta)

    with pytest.warns(RuntimeWarning, match="compiled law wrote NaN"):
        bad = rkarm.simulate(
            ARM,
            rkarm.control.CompiledLaw(target=TARGET, fun=late_nan, params=(1.0,)),
            (0, 2),
            theta0=THETA0,
            method="RK4",
            h=0.01,
        )
    assert bad.status == -1 and "compiled law wrote nan into tau[0]" in bad.message.lower()
    assert 0.9 < bad.t[-1] <= 1.0  # the run up to there is kept

    def wrong_size(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p):
        return theta[:2]

    with pytest.raises(ShapeError, match=r"returned shape \(2,\) at rest; it must return \(3,\)"):
        rkarm.simulate(
            ARM, rkarm.control.CompiledLaw(target=TARGET, fun=wrong_size), (0, 1), theta0=THETA0, method="RK4", h=0.01
        )
    with pytest.raises(InvalidArgumentError, match="fun must be a function"):
        rkarm.control.CompiledLaw(target=TARGET, fun=3.0)


# compiled laws in scenario files, batches and the CLI

LAW_FILE = """
def pid(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p):
    return p[0] * (theta_d - theta) + p[1] * (dtheta_d - dtheta) + p[2] * x
"""

SCENARIO = """
name = "compiled-pid"
[arm]
masses = [1.0, 1.0, 1.0]
lengths = [2.0, 1.0, 1.0]
[controller]
{controller}
[target]
theta = [1.5707963267948966, 0.3, -0.2]
[initial]
theta = [0.1, 0.2, 0.3]
[simulation]
t_span = [0.0, 2.0]
method = "RK4"
h = 0.005
"""


def _scenario_files(tmp_path, controller: str):
    (tmp_path / "laws").mkdir(exist_ok=True)
    (tmp_path / "laws" / "mine.py").write_text(LAW_FILE)
    path = tmp_path / "compiled.toml"
    path.write_text(SCENARIO.format(controller=controller))
    return path


def test_a_scenario_file_names_a_compiled_law(tmp_path, monkeypatch) -> None:
    path = _scenario_files(tmp_path, 'law = "compiled"\nfunction = "laws/mine.py:pid"\nparams = [60.0, 20.0, 5.0]')
    monkeypatch.chdir("/")  # the law's file is found relative to the scenario file, not the working folder
    sc = rkarm.load_scenario(path)
    assert isinstance(sc.controller, rkarm.control.CompiledLaw)
    ours = sc.simulate()
    builtin = rkarm.simulate(
        ARM, rkarm.control.PID(TARGET, kp=60.0, kd=20.0, ki=5.0), (0, 2), theta0=THETA0, method="RK4", h=0.005
    )
    assert np.abs(ours.theta - builtin.theta).max() < 1e-11
    # a batch over its parameters: each run as the run alone
    kps = [[40.0, 20.0, 5.0], [60.0, 20.0, 5.0], [80.0, 20.0, 5.0]]
    batch = rkarm.simulate_batch(sc, {"controller.params": kps})
    for k, p in enumerate(kps):
        alone = sc.with_overrides({"controller.params": p}).simulate()
        assert np.array_equal(batch.final_theta[k], alone.theta[-1])
    assert np.array_equal(batch.final_theta[1], ours.theta[-1])


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        ('law = "compiled"', "missing key 'controller.function'"),
        ('law = "compiled"\nfunction = "laws/none.py:pid"', "laws/none.py: cannot read the file"),
        ('law = "compiled"\nfunction = "laws/mine.py:pd"', "has no function 'pd'"),
        ('law = "compiled"\nfunction = "pid"', "is not 'file.py:function'"),
        ('law = "compiled"\nfunction = "laws/mine.py:pid"\nkp = 3.0', "does not belong to a compiled law"),
        ('law = "compiled"\nfunction = "laws/mine.py:pid"\nparams = [1.0, nan]', "entry 1 is nan"),
        ('law = "pid"\nkp = 1.0\nkd = 1.0\nparams = [1.0]', "belongs to law = 'compiled' only"),
    ],
)
def test_a_bad_compiled_law_in_a_file_is_named(tmp_path, controller: str, match: str) -> None:
    with pytest.raises(rkarm.scenarios.ScenarioError, match=match):
        rkarm.load_scenario(_scenario_files(tmp_path, controller))


def test_rkarm_run_takes_a_compiled_law(tmp_path) -> None:
    from rkarm.cli import main

    path = _scenario_files(tmp_path, 'law = "compiled"\nfunction = "laws/mine.py:pid"\nparams = [60.0, 20.0, 5.0]')
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    assert any((tmp_path / "out").rglob("*.csv"))


def test_a_sweep_over_a_compiled_laws_parameters(tmp_path) -> None:
    import rkarm.sweep

    path = _scenario_files(tmp_path, 'law = "compiled"\nfunction = "laws/mine.py:pid"\nparams = [60.0, 20.0, 5.0]')
    values = [[40.0, 20.0, 5.0], [80.0, 20.0, 5.0]]
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "compiled.toml"\n[[parameter]]\nkey = "controller.params"\nvalues = {values}\n')
    table = rkarm.sweep.run_sweep(sweep, tmp_path / "out", progress=False).table()
    sc = rkarm.load_scenario(path)
    for k, p in enumerate(values):
        alone = sc.with_overrides({"controller.params": p}).simulate()
        assert [table[f"final_theta_{i + 1}"][k] for i in range(3)] == alone.theta[-1].tolist()


# external torques: a torque of the user's own on the plant (rkarm.control.ExternalTorque)


def spring_damper(t, theta, dtheta, p):
    return -p[0] * theta - p[1] * dtheta


def spring_damper_inplace(t, theta, dtheta, tau, p):
    for i in range(theta.size):
        tau[i] = -p[0] * theta[i] - p[1] * dtheta[i]


ZERO_PID = {"kp": 0.0, "kd": 0.0, "ki": 0.0}


def test_an_external_torque_moves_the_arm_as_the_law_that_commands_it() -> None:
    # the independent fact: a spring-damper on the plant is the PD law toward 0 commanding the same torque
    target = (0.0, 0.0, 0.0)
    by_law = rkarm.simulate(
        ARM, rkarm.control.PID(target, kp=40.0, kd=6.0), (0, 2), theta0=THETA0, method="RK4", h=0.005
    )
    for fun in (spring_damper, spring_damper_inplace):
        ext = rkarm.control.ExternalTorque(fun, params=(40.0, 6.0))
        ours = rkarm.simulate(
            ARM,
            rkarm.control.PID(target, **ZERO_PID),
            (0, 2),
            theta0=THETA0,
            method="RK4",
            h=0.005,
            external_torque=ext,
        )
        assert ours.status == 0
        assert np.abs(ours.theta - by_law.theta).max() < 1e-11
        assert np.abs(ours.ddtheta - by_law.ddtheta).max() < 1e-8
        assert not ours.tau.any()  # the recorded torque is the controller's alone
    # between a sampled controller's samples the external torque still acts at every stage
    sampled = rkarm.control.PID(target, period=0.05, **ZERO_PID)
    ext = rkarm.control.ExternalTorque(spring_damper, params=(40.0, 6.0))
    held = rkarm.simulate(ARM, sampled, (0, 2), theta0=THETA0, method="RK4", h=0.005, external_torque=ext)
    assert np.abs(held.theta[-1] - by_law.theta[-1]).max() < 1e-10
    # Controller.system takes it too, for rkarm.solve_ivp
    sys = rkarm.control.PID(target, **ZERO_PID).system(ARM, external_torque=ext)
    u0 = np.concatenate([np.zeros(3), THETA0, np.zeros(3)])
    r = rkarm.solve_ivp(sys, (0, 2), u0, method="RK4", h=0.005)
    assert np.abs(r.y[3:6, -1] - by_law.theta[-1]).max() < 1e-11


def viscous(t, theta, dtheta, p):
    return -p[0] * dtheta + p[1] * np.sin(p[2] * t)


def test_an_external_torque_against_scipy_on_the_closed_loop_in_numpy() -> None:
    # the closed loop written out with the plant's torque tau + tau_ext, integrated by SciPy at tight tolerance;
    # PD + gravity, whose fast path (no mass matrix) must step aside for the external torque
    p = (2.0, 3.0, 5.0)
    law = rkarm.control.PDGravity(TARGET, kp=40.0, kd=12.0)
    ext = rkarm.control.ExternalTorque(viscous, params=p)
    ours = rkarm.simulate(ARM, law, (0, 2), theta0=THETA0, rtol=1e-11, atol=1e-11, t_eval=[2.0], external_torque=ext)

    def loop(t, u):
        th, w = u[3:6], u[6:]
        tau = 40.0 * (np.array(TARGET) - th) - 12.0 * w + ARM.gravity(th)
        tau_ext = viscous(t, th, w, np.array(p))
        return np.concatenate([np.array(TARGET) - th, w, ARM.forward_dynamics(th, w, tau + tau_ext)])

    u0 = np.concatenate([np.zeros(3), THETA0, np.zeros(3)])
    ref = scipy.integrate.solve_ivp(loop, (0, 2), u0, method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.abs(ours.theta[-1] - ref.y[3:6, -1]).max() < 1e-8
    alone = rkarm.simulate(ARM, law, (0, 2), theta0=THETA0, rtol=1e-11, atol=1e-11, t_eval=[2.0])
    assert np.abs(alone.theta[-1] - ours.theta[-1]).max() > 1e-4  # it did act


def test_a_hand_compiled_external_torque_and_bad_ones() -> None:
    @numba.cfunc(_sig())
    def damper(t, s, tau, p):  # pragma: no cover (compiled)
        for i in range(3):
            tau[i] = -p[0] * s[3 + i]

    law = rkarm.control.PID(TARGET, kp=60.0, kd=20.0)
    ours = rkarm.simulate(
        ARM, law, (0, 2), theta0=THETA0, h=0.005, external_torque=rkarm.control.ExternalTorque(damper, (4.0,))
    )
    theirs = rkarm.simulate(ARM, rkarm.control.PID(TARGET, kp=60.0, kd=24.0), (0, 2), theta0=THETA0, h=0.005)
    assert np.abs(ours.theta - theirs.theta).max() < 1e-11  # a damper b on the plant adds b to Kd

    def late_nan(t, theta, dtheta, p):
        return np.sqrt(p[0] - t) * dtheta

    with pytest.warns(RuntimeWarning, match="external torque wrote NaN"):
        bad = rkarm.simulate(
            ARM, law, (0, 2), theta0=THETA0, h=0.01, external_torque=rkarm.control.ExternalTorque(late_nan, (1.0,))
        )
    assert bad.status == -1 and "tau_ext[0]" in bad.message and 0.9 < bad.t[-1] <= 1.0

    def wrong_size(t, theta, dtheta, p):
        return theta[:2]

    with pytest.raises(ShapeError, match=r"external torque returned shape \(2,\) at rest; it must return \(3,\)"):
        rkarm.simulate(
            ARM, law, (0, 1), theta0=THETA0, h=0.01, external_torque=rkarm.control.ExternalTorque(wrong_size)
        )
    with pytest.raises(InvalidArgumentError, match=r"it must take \(t, theta, dtheta, p\)"):
        rkarm.simulate(ARM, law, (0, 1), theta0=THETA0, h=0.01, external_torque=rkarm.control.ExternalTorque(pid_law))
    with pytest.raises(InvalidArgumentError, match="fun must be a function"):
        rkarm.control.ExternalTorque(3.0)
    with pytest.raises(InvalidArgumentError, match=r"expected an rkarm\.control\.ExternalTorque"):
        rkarm.simulate(ARM, law, (0, 1), theta0=THETA0, h=0.01, external_torque=spring_damper)
    with pytest.raises(InvalidArgumentError, match="must be finite"):
        rkarm.simulate(
            ARM, law, (0, 1), theta0=THETA0, h=0.01, external_torque=rkarm.control.ExternalTorque(damper, (np.nan,))
        )


def test_an_external_torque_on_a_tree_acts_as_the_law_that_commands_it() -> None:
    # a URDF arm (the shipped PUMA 560): the same fact as on the planar chain, joint coordinates for angles
    sc = rkarm.load_scenario("puma560-pd-gravity")
    arm = sc.chain
    n = arm.n
    target = np.zeros(n)
    theta0 = np.full(n, 0.2)
    zero = rkarm.control.PID(target, kp=0.0, kd=0.0, ki=0.0)
    ext = rkarm.control.ExternalTorque(spring_damper, params=(1.0, 0.05))  # the wrist is light: soft
    ours = rkarm.simulate(arm, zero, (0, 0.5), theta0=theta0, h=0.002, external_torque=ext)
    theirs = rkarm.simulate(arm, rkarm.control.PID(target, kp=1.0, kd=0.05), (0, 0.5), theta0=theta0, h=0.002)
    assert ours.status == 0 and np.abs(ours.theta - theirs.theta).max() < 1e-10
    falling = rkarm.simulate(arm, zero, (0, 0.5), theta0=theta0, h=0.002)
    assert np.abs(falling.theta[-1] - ours.theta[-1]).max() > 1e-3  # it did act


EXTERNAL_FILE = """
def spring(t, theta, dtheta, p):
    return -p[0] * theta - p[1] * dtheta
"""

ZERO_LAW = 'law = "pid"\nkp = 0.0\nkd = 0.0\nki = 0.0'


def _external_files(tmp_path, table: str, controller: str = ZERO_LAW):
    path = _scenario_files(tmp_path, controller)
    (tmp_path / "plant").mkdir(exist_ok=True)
    (tmp_path / "plant" / "spring.py").write_text(EXTERNAL_FILE)
    path.write_text(path.read_text().replace("theta = [1.5707963267948966, 0.3, -0.2]", "theta = [0.0, 0.0, 0.0]"))
    path.write_text(path.read_text() + "\n" + table)
    return path


def test_a_scenario_file_names_an_external_torque(tmp_path, monkeypatch) -> None:
    import rkarm.sweep

    path = _external_files(tmp_path, '[external_torque]\nfunction = "plant/spring.py:spring"\nparams = [40.0, 6.0]')
    monkeypatch.chdir("/")  # the function's file is found relative to the scenario file
    sc = rkarm.load_scenario(path)
    assert isinstance(sc.external_torque, rkarm.control.ExternalTorque)
    ours = sc.simulate()
    by_law = rkarm.simulate(ARM, rkarm.control.PID((0.0, 0.0, 0.0), kp=40.0, kd=6.0), (0, 2), theta0=THETA0, h=0.005)
    assert np.abs(ours.theta - by_law.theta).max() < 1e-11
    # a batch and a sweep over its parameters: each run as the run alone
    values = [[10.0, 2.0], [40.0, 6.0], [80.0, 3.0]]
    batch = rkarm.simulate_batch(sc, {"external_torque.params": values})
    alone = [sc.with_overrides({"external_torque.params": p}).simulate() for p in values]
    for k, run in enumerate(alone):
        assert np.array_equal(batch.final_theta[k], run.theta[-1])
        assert batch.metrics["peak_torque"][k].max() == 0.0  # the controller's torque, not the world's
    assert np.array_equal(batch.final_theta[1], ours.theta[-1])
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'base = "compiled.toml"\n[[parameter]]\nkey = "external_torque.params"\nvalues = {values}\n')
    table = rkarm.sweep.run_sweep(sweep, tmp_path / "out", progress=False).table()
    for k, run in enumerate(alone):
        assert [table[f"final_theta_{i + 1}"][k] for i in range(3)] == run.theta[-1].tolist()
    # and a gain study under it keeps it
    gains = rkarm.simulate_batch(sc, {"controller.kp": [0.0, 5.0]})
    assert np.array_equal(gains.final_theta[0], ours.theta[-1])


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ("[external_torque]\nparams = [1.0]", "missing key 'external_torque.function'"),
        ('[external_torque]\nfunction = "plant/none.py:spring"', "plant/none.py: cannot read the file"),
        ('[external_torque]\nfunction = "plant/spring.py:damper"', "has no function 'damper'"),
        ('[external_torque]\nfunction = "plant/spring.py:spring"\nparams = [1.0, inf]', "entry 1 is inf"),
        ('[external_torque]\nfunction = "plant/spring.py:spring"\nkp = 1.0', "external_torque"),
    ],
)
def test_a_bad_external_torque_in_a_file_is_named(tmp_path, table: str, match: str) -> None:
    with pytest.raises(rkarm.scenarios.ScenarioError, match=match):
        rkarm.load_scenario(_external_files(tmp_path, table))


# --- np.array([...]) returned: compiled as the tuple of its entries ---------------------------------------------


def three_body_array(t, y, p):
    """three_body written as SciPy users write it: a new array of the four derivatives returned."""
    mu = p[0]
    mu1 = 1.0 - mu
    r1 = (y[0] + mu) * (y[0] + mu) + y[1] * y[1]
    r2 = (y[0] - mu1) * (y[0] - mu1) + y[1] * y[1]
    d1 = r1 * np.sqrt(r1)
    d2 = r2 * np.sqrt(r2)
    return np.array([
        y[2],
        y[3],
        y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2,
        y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2,
    ])  # fmt: skip


def _annotated(t: float, y: NotDefinedHere, p: NotDefinedHere) -> NotDefinedHere:  # noqa: F821 (never evaluated)
    return np.array([y[1], -y[0]])


def _kept_closure(scale):
    def f(t, y, p):
        return np.array([scale * y[0], y[1]])

    return f


def _kept_default(t, y, p, k=2.0):
    return np.array([k * y[0], y[1]])


def _kept_assigned(t, y, p):
    out = np.array([y[1], -y[0]])
    return out


def _kept_int_dtype(t, y, p):
    return np.array([y[1], -y[0]], dtype=np.int64)


def _kept_starred(t, y, p):
    return np.array([*y])


def _rewritten_with_nested(t, y, p):
    def inner(a):
        return np.array([a, a])

    if y[0] > 0:
        return np.asarray([y[1], -y[0]], dtype=np.float64)
    return np.array([y[1], -y[0] + inner(0.0)[0]])


def test_an_array_returned_from_a_list_display_is_rewritten_as_a_tuple_and_only_then() -> None:
    from rkarm._tuple_return import returning_tuple

    fast = returning_tuple(three_body_array, 4)
    assert fast is not None and fast is not three_body_array
    y, p = np.array([0.3, -0.2, 0.1, 0.4]), np.array([MU])
    value = fast(0.0, y, p)
    assert isinstance(value, tuple)
    np.testing.assert_array_equal(np.array(value), three_body_array(0.0, y, p))  # the same expressions
    nested = returning_tuple(_rewritten_with_nested, 2)
    assert nested is not None
    for y0 in ([1.0, 2.0], [-1.0, 2.0]):  # both returns rewritten, the nested function's left alone
        assert nested(0.0, np.array(y0), p) == tuple(_rewritten_with_nested(0.0, np.array(y0), p))
    annotated = returning_tuple(_annotated, 2)  # the module's lazy annotations stay unevaluated
    assert annotated is not None and annotated(0.0, np.array([1.0, 2.0]), p) == (2.0, -1.0)
    assert returning_tuple(three_body_array, 3) is None  # not n entries
    for kept in (_kept_closure(2.0), _kept_default, _kept_assigned, _kept_int_dtype, _kept_starred, decay):
        assert returning_tuple(kept, 2) is None, kept
    assert returning_tuple(lambda t, y, p: np.array([y[1], -y[0]]), 2) is None


def test_the_array_form_compiles_to_the_tuple_forms_numbers(arenstorf: rkarm.CompiledSystem) -> None:
    array_form = rkarm.compile_rhs(three_body_array, n=4, params=[MU])
    a = rkarm.solve_ivp(array_form, (0.0, PERIOD), Y0, **TIGHT)
    b = rkarm.solve_ivp(arenstorf, (0.0, PERIOD), Y0, **TIGHT)  # the in-place form
    np.testing.assert_array_equal(a.y, b.y)
    assert a.nfev == b.nfev


def test_a_rewrite_that_does_not_compile_falls_back_to_the_function_as_written(monkeypatch) -> None:
    import rkarm.compiled

    def broken(t, y, p):
        return (undefined_name, y[0])  # noqa: F821 (numba cannot type it: the rewrite's compile fails)

    monkeypatch.setattr(rkarm.compiled, "returning_tuple", lambda fun, n: broken)
    rhs = rkarm.compile_rhs(decay, n=2, params=[0.5])
    res = rkarm.solve_ivp(rhs, (0.0, 1.0), [1.0, 2.0], method="RK4", h=0.01)
    np.testing.assert_allclose(res.y[:, -1], np.exp(-0.5) * np.array([1.0, 2.0]), rtol=1e-9)


def _local_np(t, y, p):
    import numpy as np  # a local name np: not the module's (the check reads the function's locals)

    return np.array([y[1], -y[0]])


def test_the_rewrite_needs_the_functions_own_source(tmp_path, monkeypatch) -> None:
    import functools
    import importlib
    import sys

    from rkarm._tuple_return import returning_tuple

    module = tmp_path / "edited_rhs.py"
    module.write_text("import numpy as np\n\ndef f(t, y, p):\n    return np.array([y[1], -y[0]])\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    f = importlib.import_module("edited_rhs").f
    assert returning_tuple(f, 2) is not None
    module.write_text("import numpy as np\n\ndef f(t, y, p):\n    return np.array([y[1], -100.0 * y[0]])\n")
    assert returning_tuple(f, 2) is None  # the file no longer holds f's code: compiled as f is
    del sys.modules["edited_rhs"]

    @functools.wraps(three_body_array)
    def wrapper(t, y, p):
        return np.array([0.0, 0.0, 0.0, 0.0])

    assert returning_tuple(wrapper, 4) is None  # inspect would read three_body_array's source
    assert returning_tuple(_local_np, 2) is None


def test_an_ensemble_calls_a_compiled_function_once_from_python_before_it_runs() -> None:
    def three_entries(t, y, p):
        return (y[1], -y[0], 0.0)  # n = 2 compiled, three values returned

    rhs = rkarm.compile_rhs(three_entries, n=2)
    with pytest.raises(ShapeError, match=r"returned shape \(3,\); it must return \(2,\)"):
        rkarm.solve_ivp_batch(rhs, (0.0, 1.0), [[1.0, 0.0], [0.5, 0.0]], method="RK4", h=0.1)
    with pytest.raises(ShapeError, match=r"returned shape \(3,\)"):
        rkarm.solve_ivp_batch([rhs, rhs], (0.0, 1.0), [1.0, 0.0], method="RK4", h=0.1)
