"""Issue 16, solve_ivp, the drivers and simulate: every bad input gets a clear answer
(docs/reliability.md, sections "Arguments of solve_ivp and the drivers" and "Interrupts")."""

from __future__ import annotations

import math
import os
import signal
import threading

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rkarm
from rkarm.control import PID
from rkarm.errors import Interrupted, InvalidArgumentError, RkarmError, ShapeError
from rkarm.models import PlanarChain


def decay(t: float, y: np.ndarray) -> np.ndarray:
    return -y


def decay_jac(t: float, y: np.ndarray) -> np.ndarray:
    """The Jacobian of decay (in one dimension), for the y'' of the limiting formulas."""
    return -np.eye(y.size)


def solve(*args, **kwargs):
    """solve_ivp with decay's exact Jacobian, which the limiting formulas (LF5) need."""
    kwargs.setdefault("jac", decay_jac)
    return rkarm.solve_ivp(*args, **kwargs)


# --- a step longer than the span is one step landing on t1 ----------------------------------------

FIXED_METHODS = ["RK4", "Euler", "DOPRI5", "RKCeM", "LF5"]


@pytest.mark.parametrize("method", FIXED_METHODS)
@pytest.mark.parametrize("span", [(0.0, 1.0), (1.0, 0.0), (0.0, 1e-12), (3.0, 3.0 + 1e-9)])
def test_a_step_longer_than_the_span_is_one_step_equal_to_the_step_of_the_span(method, span) -> None:
    length = abs(span[1] - span[0])
    exact = solve(decay, span, [1.0], method=method, h=length)
    assert exact.nsteps == 1 and exact.t.tolist() == [span[0], span[1]]
    for h in (1e9, 2 * length, length * (1 + 1e-12)):
        res = solve(decay, span, [1.0], method=method, h=h)
        assert res.success and res.nsteps == 1
        assert res.t.tolist() == [span[0], span[1]]
        assert res.y[0, -1] == exact.y[0, -1]
    assert exact.y[0, -1] != 1.0


@pytest.mark.parametrize("method", FIXED_METHODS)
def test_output_times_inside_a_long_step_are_values_of_the_method(method) -> None:
    res = solve(decay, (0.0, 1.0), [1.0], method=method, h=1e9, t_eval=[0.5, 1.0])
    assert res.t.tolist() == [0.5, 1.0] and res.nsteps == 2
    two = solve(decay, (0.0, 1.0), [1.0], method=method, h=0.5)
    assert res.y[0].tolist() == two.y[0, 1:].tolist()
    back = solve(decay, (1.0, 0.0), [1.0], method=method, h=1e9, t_eval=[0.5, 0.0])
    assert back.t.tolist() == [0.5, 0.0] and back.y[0, 0] > 1.0


def test_a_step_below_the_resolution_of_the_times_is_refused() -> None:
    # t + h would round to t: the run would take 1e12 steps that do not advance time
    with pytest.raises(InvalidArgumentError, match=r"h: 0\.0+1 is below the resolution of the times near t = 1000001"):
        rkarm.solve_ivp(decay, (1e6, 1e6 + 1), [1.0], method="RK4", h=1e-12, t_eval=[1e6 + 1])


def test_a_step_slightly_shorter_than_the_span_takes_two_steps() -> None:
    res = solve(decay, (0.0, 1.0), [1.0], method="RK4", h=1.0 - 1e-6)
    assert res.nsteps == 2 and res.t[-1] == 1.0


@pytest.mark.parametrize("method", ["DOPRI5", "RK4", "RKCeM", "LF5"])
@pytest.mark.parametrize("extra", [{"first_step": 1e9}, {"max_step": 1e9}, {"first_step": 5.0, "max_step": 5.0}])
def test_adaptive_steps_larger_than_the_span_land_on_t1(method, extra) -> None:
    for span in [(0.0, 1.0), (1.0, 0.0)]:
        res = solve(decay, span, [1.0], method=method, rtol=1e-6, atol=1e-9, dense_output=True, **extra)
        assert res.success and res.t[0] == span[0] and res.t[-1] == span[1]
        assert abs(res.y[0, -1] - math.exp(-(span[1] - span[0]))) < 1e-4
        assert abs(res.sol(0.5)[0] - math.exp(-(0.5 - span[0]))) < 1e-4


# --- what fun returns -----------------------------------------------------------------------------


@pytest.mark.parametrize("h", [None, 0.1])
@pytest.mark.parametrize(
    ("fun", "error", "words"),
    [
        (lambda t, y: 1j * y, InvalidArgumentError, "complex values; rkarm integrates real systems"),
        (lambda t, y: np.array([1 + 2j]), InvalidArgumentError, "split the state into real and imaginary"),
        (lambda t, y: None, InvalidArgumentError, "returned None"),
        (lambda t, y: "abc", InvalidArgumentError, "not an array of numbers"),
        (lambda t, y: ["x"], InvalidArgumentError, "not an array of numbers"),
        (lambda t, y: [[1.0], [2.0]], ShapeError, "must return shape (1,)"),
        (lambda t, y: [1.0, 2.0], ShapeError, "must return shape (1,)"),
        (lambda t, y: [np.nan], InvalidArgumentError, "non-finite value"),
        (lambda t, y: [math.inf], InvalidArgumentError, "non-finite value"),
    ],
)
def test_what_fun_returns_is_checked(fun, error, words, h) -> None:
    with pytest.raises(error) as info:
        rkarm.solve_ivp(fun, (0.0, 1.0), [1.0], method="RK4", h=h)
    assert words in str(info.value) and "fun(t" in str(info.value)


def test_a_list_of_ints_or_bools_is_a_valid_right_hand_side() -> None:
    res = rkarm.solve_ivp(lambda t, y: [1, True], (0.0, 1.0), [0.0, 0.0], method="RK4", h=0.5)
    np.testing.assert_allclose(res.y[:, -1], [1.0, 1.0], rtol=1e-15)


def test_complex_y0_is_refused() -> None:
    with pytest.raises(InvalidArgumentError, match=r"y0: complex.*split into real and imaginary"):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1 + 1j])


# --- output size ----------------------------------------------------------------------------------


def test_a_fixed_step_output_above_the_limit_is_refused_up_front_with_its_size() -> None:
    sys = rkarm.systems.LinearSystem([[-1.0]])
    with pytest.raises(InvalidArgumentError) as info:
        rkarm.solve_ivp(sys, (0.0, 1.0), [1.0], method="RK4", h=1e-11)  # 1e11 records
    text = str(info.value)
    assert text.startswith("output: ") and "GiB" in text and "t_eval" in text and "larger step h" in text
    with pytest.raises(InvalidArgumentError, match=r"output: .*max_output_bytes"):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=1e-3, max_output_bytes=1000)
    only_end = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=1e-3, t_eval=[1.0], max_output_bytes=1000)
    assert only_end.success and only_end.t.tolist() == [1.0]


def test_the_limit_is_read_from_the_environment(monkeypatch) -> None:
    monkeypatch.setenv("RKARM_MAX_OUTPUT_BYTES", "1KiB")
    assert rkarm.ivp.output_limit() == 1024
    with pytest.raises(InvalidArgumentError, match="output: "):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=1e-3)
    monkeypatch.setenv("RKARM_MAX_OUTPUT_BYTES", "lots")
    with pytest.raises(InvalidArgumentError, match="RKARM_MAX_OUTPUT_BYTES='lots'"):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=0.1)
    monkeypatch.delenv("RKARM_MAX_OUTPUT_BYTES")
    assert 0 < rkarm.ivp.output_limit() <= 4 << 30


def test_an_adaptive_run_known_to_exceed_the_limit_is_refused_up_front() -> None:
    with pytest.raises(InvalidArgumentError, match=r"output: at least .*max_step"):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], max_step=1e-12)
    with pytest.raises(InvalidArgumentError, match="output: "):
        rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], t_eval=np.linspace(0, 1, 1000), max_output_bytes=1000)


@pytest.mark.parametrize("dense", [False, True])
def test_an_adaptive_run_at_the_limit_stops_and_keeps_its_records(dense) -> None:
    res = rkarm.solve_ivp(decay, (0.0, 10.0), [1.0], rtol=1e-10, atol=1e-12, dense_output=dense, max_output_bytes=2000)
    assert res.status == -1 and "output limit" in res.message and "max_output_bytes" in res.message
    assert 2 < res.t.size and res.t[-1] < 10.0
    np.testing.assert_allclose(res.y[0], np.exp(-res.t), rtol=1e-8)


def two_link() -> tuple[PlanarChain, PID]:
    return PlanarChain([1.0, 2.0], [1.0, 0.8]), PID(target=(0.3, 0.1), kp=30.0, kd=10.0)


@pytest.mark.parametrize("progress", [False, True])
def test_simulate_refuses_a_run_too_large_to_record_up_front(progress) -> None:
    arm, c = two_link()
    with pytest.raises(InvalidArgumentError) as info:
        rkarm.simulate(arm, c, (0, 1e7), theta0=[0, 0], h=0.01, progress=progress)
    assert "GiB" in str(info.value) and "t_eval" in str(info.value) and "larger step h" in str(info.value)
    sampled = PID(target=(0.3, 0.1), kp=30.0, kd=10.0, period=0.01)
    with pytest.raises(InvalidArgumentError, match="output: "):
        rkarm.simulate(arm, sampled, (0, 1e6), theta0=[0, 0], h=0.001)
    with pytest.raises(InvalidArgumentError, match="output: "):
        rkarm.simulate(arm, c, (0, 1e7), theta0=[0, 0], max_step=0.01)


def test_an_adaptive_simulation_at_the_limit_stops_and_keeps_its_records() -> None:
    arm, c = two_link()
    with pytest.warns(RuntimeWarning, match="output limit"):
        tr = rkarm.simulate(arm, c, (0, 100), theta0=[0, 0], max_output_bytes=10_000)
    assert tr.status == -1 and 1 < tr.t.size and tr.t[-1] < 100
    assert tr.tau.shape == (tr.t.size, 2)


# --- arguments ------------------------------------------------------------------------------------

BAD_ARGUMENTS = [
    ({"h": "small"}, InvalidArgumentError, "h: must be a real number"),
    ({"h": True}, InvalidArgumentError, "h: must be a real number"),
    ({"h": 10**400}, InvalidArgumentError, "h: must be a real number such as 0.01, got an integer of 401 digits"),
    ({"atol": 10**400}, InvalidArgumentError, "atol: must be a real number such as 1e-9, got an integer of 401"),
    ({"h": -0.1}, InvalidArgumentError, "h: must be a positive finite step"),
    ({"h": math.nan}, InvalidArgumentError, "h: must be a positive finite step"),
    ({"h": math.inf}, InvalidArgumentError, "h: must be a positive finite step"),
    ({"rtol": "tight"}, InvalidArgumentError, "rtol: must be a real number"),
    ({"rtol": [1e-3, 1e-3]}, ShapeError, "rtol: must be a scalar"),
    ({"rtol": -1.0}, InvalidArgumentError, "rtol: must be positive"),
    ({"atol": "x"}, InvalidArgumentError, "atol: must be a real number"),
    ({"atol": [1e-6, 1e-6]}, ShapeError, "atol: must be a scalar or have shape (1,)"),
    ({"atol": -1.0}, InvalidArgumentError, "atol: must be non-negative"),
    ({"first_step": "x"}, InvalidArgumentError, "first_step: must be a real number"),
    ({"first_step": 0.0}, InvalidArgumentError, "first_step: must be positive"),
    ({"max_step": "x"}, InvalidArgumentError, "max_step: must be a real number"),
    ({"max_step": math.nan}, InvalidArgumentError, "max_step: must be positive"),
    ({"min_step": "x"}, InvalidArgumentError, "min_step: must be a real number"),
    ({"max_steps": math.nan}, InvalidArgumentError, "max_steps: must be a positive whole number"),
    ({"max_steps": -1}, InvalidArgumentError, "max_steps: must be at least 1"),
    ({"max_steps": 2.5}, InvalidArgumentError, "max_steps: must be a positive whole number"),
    ({"max_steps": "many"}, InvalidArgumentError, "max_steps: must be a positive whole number"),
    ({"t_span": (5.0,)}, InvalidArgumentError, "t_span: must be a pair of numbers"),
    ({"t_span": (0.0, 1.0, 2.0)}, InvalidArgumentError, "t_span: must be a pair of numbers"),
    ({"t_span": 3}, InvalidArgumentError, "t_span: must be a pair of numbers"),
    ({"t_span": ("0", "1")}, InvalidArgumentError, "t_span: must be a pair of numbers"),
    ({"t_span": (0.0, math.nan)}, InvalidArgumentError, "t_span: must be finite"),
    ({"t_span": (0.0, math.inf)}, InvalidArgumentError, "t_span: must be finite"),
    ({"t_span": (1.0, 1.0)}, InvalidArgumentError, "t_span: t0 and t1 are equal"),
    ({"t_eval": [2.0]}, InvalidArgumentError, "t_eval: t_eval[0] = 2 lies outside t_span"),
    ({"t_eval": [0.5, 0.2]}, InvalidArgumentError, "t_eval: must be sorted"),
    ({"t_eval": [math.nan]}, InvalidArgumentError, "t_eval: t_eval[0] = NaN"),
    ({"t_eval": ["a"]}, InvalidArgumentError, "t_eval: must be an array of real times"),
    ({"t_eval": [[0.5]]}, ShapeError, "t_eval: must be one-dimensional"),
    ({"y0": []}, ShapeError, "y0: must have at least one component"),
    ({"y0": [[1.0]]}, ShapeError, "y0: must be one-dimensional"),
    ({"y0": [math.nan]}, InvalidArgumentError, "y0: component 0 is NaN"),
    ({"y0": ["a"]}, InvalidArgumentError, "y0: must be an array of numbers"),
    ({"method": 123}, InvalidArgumentError, "method: must be a method name"),
    ({"method": "RK99"}, rkarm.errors.UnknownMethodError, "unknown method 'RK99'"),
    ({"controller": {"safety": "x"}}, InvalidArgumentError, "controller['safety']: must be a real number"),
    ({"controller": 3}, InvalidArgumentError, "controller: must be one of"),
    ({"dense_output": "yes"}, InvalidArgumentError, "dense_output: must be True or False"),
    ({"max_output_bytes": -5}, InvalidArgumentError, "max_output_bytes: must be at least 1"),
    ({"rtoll": 1e-6}, InvalidArgumentError, "unknown keyword argument 'rtoll'; did you mean rtol"),
]


@pytest.mark.parametrize(("change", "error", "words"), BAD_ARGUMENTS, ids=[str(c) for c, _, _ in BAD_ARGUMENTS])
@pytest.mark.parametrize("fixed", [False, True])
def test_a_bad_argument_is_named_with_what_to_change(change, error, words, fixed) -> None:
    kwargs = {"t_span": (0.0, 1.0), "y0": [1.0], "method": "RK4"}
    adaptive_only = ("rtol", "atol", "first_step", "max_step", "min_step", "max_steps", "controller")
    if fixed and not any(k in change for k in adaptive_only):
        kwargs["h"] = 0.1
    kwargs.update(change)
    if fixed and "dense_output" in change:
        return  # fixed steps refuse dense_output anyway
    with pytest.raises(error) as info:
        rkarm.solve_ivp(decay, **kwargs)
    assert words in str(info.value)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"h": "small"}, "h: must be a real number"),
        ({"h": 0.0}, "h: must be a positive finite step"),
        ({"rtol": "tight"}, "rtol: must be a real number"),
        ({"atol": "x"}, "atol: must be a non-negative real number"),
        ({"atol": [1e-9] * 3}, "atol: must be one number, or one per state component (6"),
        ({"t_span": (5.0,)}, "t_span: must be a pair of numbers"),
        ({"t_span": (0.0, math.nan)}, "t_span: needs finite t0 < t1"),
        ({"t_span": (1.0, 0.0)}, "t_span: needs finite t0 < t1"),
        ({"method": 123}, "method: must be a method name"),
        ({"theta0": ["a", "b"]}, "theta0: must be 2 real numbers"),
        ({"t_eval": ["a"]}, "t_eval: must be an array of real times"),
        ({"max_steps": math.nan}, "max_steps: must be a positive whole number"),
        ({"first_step": "x"}, "first_step: must be a real number"),
    ],
)
def test_simulate_names_a_bad_keyword_argument(change, words) -> None:
    arm, c = two_link()
    kwargs = {"t_span": (0.0, 1.0), "theta0": [0.0, 0.0], "h": 0.01}
    if any(k in change for k in ("rtol", "atol", "max_steps", "first_step")):
        del kwargs["h"]
    kwargs.update(change)
    with pytest.raises(RkarmError) as info:
        rkarm.simulate(arm, c, **kwargs)
    assert words in str(info.value)


def test_simulate_takes_a_step_longer_than_the_span() -> None:
    arm, c = two_link()
    tr = rkarm.simulate(arm, c, (0.0, 0.5), theta0=[0.0, 0.0], h=1e9)
    same = rkarm.simulate(arm, c, (0.0, 0.5), theta0=[0.0, 0.0], h=0.5)
    assert tr.t.tolist() == [0.0, 0.5] and tr.theta.tolist() == same.theta.tolist()


# --- interrupts -----------------------------------------------------------------------------------


def interrupt_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("delay", [0.2, 0.6, 1.0])
def test_ctrl_c_during_simulate_raises_interrupted_with_the_records(delay) -> None:
    # the delays land in the integration or in the torque pass over the records that follows it:
    # each gives Interrupted with the trajectory computed so far
    arm = PlanarChain([1.0] * 6, [1.0] * 6)
    c = PID(target=(0.1,) * 6, kp=30.0, kd=10.0)
    timer = interrupt_after(delay)
    try:
        with pytest.raises(Interrupted) as info:
            rkarm.simulate(arm, c, (0.0, 1e3), theta0=[0.0] * 6, h=2e-4)  # 5 million steps
    finally:
        timer.cancel()
    part = info.value.partial
    assert isinstance(part, rkarm.Trajectory) and part.t.size > 1 and part.t[-1] < 1e3
    assert part.tau.shape == (part.t.size, 6) and np.all(np.isfinite(part.tau))


def test_ctrl_c_during_a_sampled_simulation_with_short_periods_raises_interrupted() -> None:
    # two steps per control period: the driver's own poll (every 4096 steps of a period) is never
    # reached, so the loop over the periods polls
    arm = PlanarChain([1.0] * 6, [1.0] * 6)
    c = PID(target=(0.1,) * 6, kp=30.0, kd=10.0, period=4e-4)
    timer = interrupt_after(0.3)
    try:
        with pytest.raises(Interrupted) as info:
            rkarm.simulate(arm, c, (0.0, 1e3), theta0=[0.0] * 6, h=2e-4, t_eval=[1e3])  # 2.5 million periods
    finally:
        timer.cancel()
    part = info.value.partial
    assert isinstance(part, rkarm.Trajectory) and part.status == -2 and 0 < part.samples < 2_500_000


@pytest.mark.parametrize("h", [None, 1e-7])
def test_ctrl_c_during_solve_ivp_of_a_builtin_system_keeps_the_result(h) -> None:
    sys = rkarm.systems.LinearSystem([[0.0, 1.0], [-1.0, 0.0]])
    rkarm.method("RK4")  # the registry is built on first use: not inside the timer's window
    # 10^11 fixed steps, or a minute of adaptive ones: the signal at 0.3 s always lands inside the run
    t1 = 1e4 if h else 1e6
    timer = interrupt_after(0.3)
    try:
        with pytest.raises(Interrupted) as info:
            rkarm.solve_ivp(
                sys, (0.0, t1), [1.0, 0.0], method="RK4", h=h, rtol=1e-12, atol=1e-12, t_eval=[t1], max_steps=10**9
            )
    finally:
        timer.cancel()
    part = info.value.partial
    assert part["status"] == -2 and part["nsteps"] > 0


# --- properties -----------------------------------------------------------------------------------

METHODS = ["RK4", "DOPRI5", "Euler", "BS3", "RKCeM", "LF5", "DOP853", "RK45"]
numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=1e-6, max_value=10.0),
    st.integers(-3, 10),
    st.just("x"),
    st.none(),
)
steps = st.one_of(
    st.floats(min_value=1e-3, max_value=100.0),
    st.sampled_from([0.0, -1.0, math.nan, math.inf, "x", True, None]),
)
spans = st.one_of(
    st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
    st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True)),
    st.lists(st.floats(-1, 1), max_size=3).map(tuple),
)


def check_result(res: rkarm.OdeResult, t_span, with_t_eval: bool) -> None:
    t0, t1 = (float(t) for t in t_span)
    assert res.status in (-1, 0, 1)
    lo, hi = min(t0, t1), max(t0, t1)
    span = hi - lo
    assert np.all((res.t >= lo - 1e-9 * span) & (res.t <= hi + 1e-9 * span))
    if res.status == 0 and not with_t_eval:
        assert res.t[0] == t0 and res.t[-1] == t1
    assert res.y.shape == (1, res.t.size)


@settings(max_examples=150, deadline=None)
@given(
    t_span=spans,
    h=st.one_of(st.none(), steps),
    rtol=numbers,
    atol=numbers,
    method=st.one_of(st.sampled_from(METHODS), st.integers()),
    t_eval=st.one_of(st.none(), st.lists(st.one_of(st.floats(-10, 10), st.just(math.nan)), max_size=4)),
    y0=st.one_of(st.lists(st.floats(-5, 5), min_size=1, max_size=1), st.just([]), st.just([math.nan])),
    max_step=st.one_of(st.just(math.inf), steps),
    first_step=st.one_of(st.none(), numbers),
)
def test_solve_ivp_gives_a_result_or_an_rkarm_error(t_span, h, rtol, atol, method, t_eval, y0, max_step, first_step):
    kwargs = {"method": method, "t_eval": t_eval, "max_output_bytes": 1 << 20, "max_steps": 20_000}
    if h is None:
        kwargs.update(rtol=rtol, atol=atol, max_step=max_step, first_step=first_step)
    else:
        kwargs["h"] = h
    try:
        with np.errstate(all="ignore"):
            res = solve(decay, t_span, y0, **kwargs)
    except RkarmError:
        return
    check_result(res, t_span, t_eval is not None)


short_spans = st.one_of(
    st.tuples(st.floats(-1, 2), st.floats(-1, 2)),
    st.tuples(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True)),
    st.lists(st.floats(-1, 1), max_size=3).map(tuple),
)


@settings(max_examples=30, deadline=None)
@given(
    t_span=short_spans,
    h=st.one_of(st.none(), st.floats(min_value=1e-2, max_value=10.0), st.sampled_from([0.0, -1.0, math.nan, "x"])),
    rtol=st.one_of(st.none(), numbers),
    method=st.one_of(st.sampled_from(["RK4", "DOPRI5", "Euler", "RKCeM"]), st.integers()),
    t_eval=st.one_of(st.none(), st.lists(st.one_of(st.floats(-10, 10), st.just(math.nan)), max_size=3)),
    period=st.one_of(st.none(), st.floats(1e-2, 1.0)),
)
def test_simulate_gives_a_trajectory_or_an_rkarm_error(t_span, h, rtol, method, t_eval, period):
    arm = PlanarChain([1.0, 2.0], [1.0, 0.8])
    c = PID(target=(0.3, 0.1), kp=30.0, kd=10.0, period=period)
    try:
        with np.errstate(all="ignore"):
            tr = rkarm.simulate(
                arm,
                c,
                t_span,
                theta0=[0.0, 0.0],
                h=h,
                rtol=rtol,
                method=method,
                t_eval=t_eval,
                max_output_bytes=1 << 20,
                max_steps=5_000,
            )
    except RkarmError:
        return
    t0, t1 = (float(t) for t in t_span)
    assert tr.status in (-1, 0) and t0 < t1
    # output times within rounding of an end (the core allows 1e-12 of the span) are taken as given, at either end
    slack = 1e-9 * (t1 - t0)
    assert np.all((tr.t >= t0 - slack) & (tr.t <= t1 + slack))
    if tr.status == 0 and t_eval is None:
        assert tr.t[0] == t0 and tr.t[-1] == t1
    assert tr.theta.shape == (tr.t.size, 2)
