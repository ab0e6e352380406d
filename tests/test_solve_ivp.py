"""rkarm.solve_ivp with fixed steps: SciPy's shapes and fields, output times,
backward integration, and clear errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest

import rkarm
from rkarm.errors import (
    Interrupted,
    InvalidArgumentError,
    NotSupportedError,
    RkarmError,
    ShapeError,
    UnknownMethodError,
)


def decay(t, y):
    return -y


def test_scipy_shapes_and_fields() -> None:
    res = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0, 2.0], method="RK4", h=0.1)
    assert res.y.shape == (2, 11) and res.t.shape == (11,)
    assert res.success and res.status == 0 and res.nfev == 40 and res.nsteps == 10
    assert res["t"] is res.t and "success" in res.keys()
    np.testing.assert_allclose(res.y[:, -1], [np.exp(-1), 2 * np.exp(-1)], rtol=1e-6)
    assert res.nreject == 0 and res.naccept == 10 and res.sol is None


def test_t_eval_values_are_method_values() -> None:
    every = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=0.125)
    picked = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=0.125, t_eval=[0.25, 0.5, 1.0])
    np.testing.assert_array_equal(picked.t, [0.25, 0.5, 1.0])
    np.testing.assert_array_equal(picked.y[0], every.y[0, [2, 4, 8]])


def rk4_factor(z: float) -> float:
    """RK4's stability function: one step on y' = lambda y multiplies y by R(h lambda)."""
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def test_last_step_is_shortened_to_land_on_t1() -> None:
    res = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], method="RK4", h=0.3)
    np.testing.assert_allclose(res.t, [0.0, 0.3, 0.6, 0.9, 1.0], atol=1e-15)
    # three steps of 0.3 and one of 0.1
    assert res.y[0, -1] == pytest.approx(rk4_factor(-0.3) ** 3 * rk4_factor(-0.1), rel=1e-14)


def test_backward_integration_and_args() -> None:
    res = rkarm.solve_ivp(lambda t, y, k: -k * y, (1.0, 0.0), [1.0], method="RK4", h=0.01, args=(2.0,))
    assert res.t[0] == 1.0 and res.t[-1] == 0.0
    # 100 steps of h = -0.01 on y' = -2y: each multiplies by R(0.02)
    assert res.y[0, -1] == pytest.approx(rk4_factor(0.02) ** 100, rel=1e-13)


def test_non_autonomous_problem_uses_the_abscissae() -> None:
    # y' = cos t, y(0) = 0 -> sin t; wrong c would give order 1
    for name in ("RK4", "RK6", "DOPRI5"):
        res = rkarm.solve_ivp(lambda t, y: np.array([np.cos(t)]), (0.0, 2.0), [0.0], method=name, h=0.1)
        assert abs(res.y[0, -1] - np.sin(2.0)) < 1e-6


def test_scipy_method_names_map_to_rkarm_pairs() -> None:
    for scipy_name, ours in (("RK23", "BS3"), ("RK45", "DOPRI5"), ("DOP853", "DOP853")):
        assert rkarm.solve_ivp(decay, (0, 1), [1.0], method=scipy_name, h=0.5).method == ours


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"h": 0.0}, InvalidArgumentError, "h: must be a positive finite step"),
        ({"h": -0.1}, InvalidArgumentError, "h: must be a positive"),
        ({"h": float("nan")}, InvalidArgumentError, "h: must be a positive"),
        ({"t_span": (0.0, 0.0)}, InvalidArgumentError, "t0 and t1 are equal"),
        ({"t_span": (0.0, float("inf"))}, InvalidArgumentError, "t_span: must be finite"),
        ({"t_span": (0.0,)}, InvalidArgumentError, "t_span: must be a pair"),
        ({"y0": [1.0, float("nan")]}, InvalidArgumentError, "y0: component 1 is NaN"),
        ({"y0": [[1.0]]}, ShapeError, "y0: must be one-dimensional"),
        ({"y0": [1j]}, InvalidArgumentError, "complex"),
        ({"method": "RK-Buthcer"}, UnknownMethodError, "did you mean RK-Butcher"),
        ({"t_eval": [0.5, 0.2]}, InvalidArgumentError, "t_eval: must be sorted"),
        ({"t_eval": [2.0]}, InvalidArgumentError, "outside t_span"),
        ({"events": [lambda t, y: y[0]]}, NotSupportedError, "events"),
    ],
)
def test_bad_input_gets_a_clear_error(kwargs, error, match) -> None:
    args = {"fun": decay, "t_span": (0.0, 1.0), "y0": [1.0], "h": 0.1} | kwargs
    with pytest.raises(error, match=match) as e:
        rkarm.solve_ivp(**args)
    assert isinstance(e.value, RkarmError)
    assert isinstance(e.value, ValueError | TypeError | NotImplementedError)


def test_fun_returning_the_wrong_shape() -> None:
    with pytest.raises(ShapeError, match=r"returned an array of shape \[3\]; it must return shape \(2,\)"):
        rkarm.solve_ivp(lambda t, y: np.zeros(3), (0, 1), [1.0, 2.0], h=0.1)
    with pytest.raises(ShapeError):
        rkarm.solve_ivp(lambda t, y: np.zeros((2, 1)), (0, 1), [1.0, 2.0], h=0.1)
    with pytest.raises(ValueError):
        rkarm.solve_ivp(lambda t, y: "no", (0, 1), [1.0], h=0.1)


def test_fun_returning_non_finite_at_the_start() -> None:
    with pytest.raises(InvalidArgumentError, match=r"fun\(t0, y0\) returned a non-finite value"):
        rkarm.solve_ivp(lambda t, y: y * np.nan, (0, 1), [1.0], h=0.1)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")
def test_blow_up_stops_with_status_minus_one_and_keeps_the_steps() -> None:
    res = rkarm.solve_ivp(lambda t, y: y**2, (0.0, 2.0), [1.0], method="Euler", h=0.01)
    assert res.status == -1 and not res.success
    assert "non-finite" in res.message
    assert len(res.t) > 10 and np.all(np.isfinite(res.y))
    assert res.t[-1] < 2.0


def test_an_exception_in_fun_propagates_with_the_partial_result() -> None:
    def f(t, y):
        if t > 0.5:
            raise RuntimeError("boom")
        return -y

    with pytest.raises(RuntimeError, match="boom") as e:
        rkarm.solve_ivp(f, (0.0, 1.0), [1.0], h=0.1)
    partial = e.value.partial  # type: ignore[attr-defined]
    assert partial["t"][-1] <= 0.5 + 1e-12 and len(partial["t"]) >= 5


def test_keyboard_interrupt_keeps_the_partial_result() -> None:
    def f(t, y):
        if t > 0.3:
            raise KeyboardInterrupt
        return -y

    with pytest.raises(Interrupted) as e:
        rkarm.solve_ivp(f, (0.0, 1.0), [1.0], h=0.1)
    assert isinstance(e.value, KeyboardInterrupt)
    assert len(e.value.partial["t"]) >= 3


@pytest.mark.parametrize("h", [0.1, None])
def test_fun_may_keep_change_or_reshape_the_y_it_is_given(h) -> None:
    # rkarm refills the array it passed as y when fun kept no reference to it;
    # whatever fun does with y, every call must see the right values and no
    # kept y may change afterwards
    kept: list[tuple[np.ndarray, np.ndarray]] = []
    calls = 0

    def f(t, y):
        nonlocal calls
        calls += 1
        assert y.shape == (2,) and y.dtype == np.float64 and y.flags.writeable
        out = np.array([y[1], -y[0]])
        y[0] = np.nan  # fun's own copy: must not leak into the integration
        if calls % 3 == 0:
            kept.append((y, y.copy()))  # keep y itself
        elif calls % 3 == 1:
            kept.append((y[::-1], y[::-1].copy()))  # keep only a view
        if calls % 5 == 0:
            y.shape = (1, 2)  # changed in place: must not be reused as a vector
        elif calls % 7 == 0:
            y.flags.writeable = False
        return out

    res = rkarm.solve_ivp(f, (0.0, 1.0), [1.0, 0.0], method="RK4", h=h, rtol=1e-10, atol=1e-12)
    assert res.success and calls == res.nfev
    np.testing.assert_allclose(res.y[:, -1], [np.cos(1.0), -np.sin(1.0)], atol=1e-5)
    for arr, at_the_call in kept:
        np.testing.assert_array_equal(arr.ravel(), at_the_call.ravel())


def test_fun_returning_its_own_y() -> None:
    res = rkarm.solve_ivp(lambda t, y: y, (0.0, 1.0), [1.0, 2.0], method="DOP853", rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res.y[:, -1], [np.e, 2 * np.e], rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs",
    [{"h": 0.1}, {}, {"dense_output": True}, {"events": lambda t, y: y[0] - 0.5}, {"method": "RK4"}],
)
def test_the_result_has_exactly_the_fields_of_oderesult(kwargs) -> None:
    # the core's dict becomes the result's attributes as it is: nothing may be
    # missing, nothing extra
    res = rkarm.solve_ivp(decay, (0.0, 1.0), [1.0], **kwargs)
    assert set(vars(res)) == set(rkarm.OdeResult.__dataclass_fields__)
    assert isinstance(res.nfev, int) and isinstance(res.message, str) and isinstance(res.extra, dict)
    assert set(res.extra) == {"step_doubling", "n_second_derivatives", "mean_fallbacks"}
    assert res.extra["step_doubling"] is (kwargs.get("method") == "RK4" and "h" not in kwargs)
    assert (res.t_events is None) is ("events" not in kwargs)
    assert (res.sol is None) is ("dense_output" not in kwargs)
    assert res.h == kwargs.get("h") and res.njev == 0 and res.nlu == 0
    assert repr(rkarm.OdeResult(**vars(res))) == repr(res)  # the same object as the dataclass would build


@pytest.mark.parametrize("h", [0.1, None])
def test_builtin_system_with_a_y0_of_the_wrong_size(h) -> None:
    with pytest.raises(ShapeError, match="y0 has 3 components but the system has dimension 4"):
        rkarm.solve_ivp(rkarm.systems.Kepler(), (0.0, 1.0), [1.0, 0.0, 0.0], h=h)


def _fits(value, annotation) -> bool:  # type: ignore[no-untyped-def]
    """Whether ``value`` is of ``annotation`` (the forms rkarm._raw uses: unions, list[...], NDArray, TypedDict)."""
    import types
    import typing

    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin in (types.UnionType, typing.Union):
        return any(_fits(value, a) for a in args)
    if annotation is type(None):
        return value is None
    if typing.is_typeddict(annotation):
        hints = typing.get_type_hints(annotation)
        return isinstance(value, dict) and set(value) == set(hints) and all(_fits(value[k], hints[k]) for k in hints)
    if origin is list:
        return isinstance(value, list) and all(_fits(v, args[0]) for v in value)
    if origin is np.ndarray:
        return isinstance(value, np.ndarray) and value.dtype == np.float64
    if annotation is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, annotation)


@pytest.mark.parametrize("kind", ["fixed", "adaptive", "adaptive with events and dense output"])
def test_the_cores_result_dict_is_the_declared_typeddict(kind):
    """The one dict the core returns (rkarm._raw.RawSolution, what the stub declares) has exactly the
    declared keys, each of its declared type: the stub and the binding cannot drift apart."""
    import typing

    from rkarm import _core, _raw

    hints = typing.get_type_hints(_raw.RawSolution)
    m, fun = rkarm.method("DOPRI5")._core, rkarm.systems.Kepler()._core
    y0 = np.array([0.4, 0.0, 0.0, 2.0])
    if kind == "fixed":
        raw = _core.solve_fixed(m, fun, 0.0, 1.0, y0, 0.01)
    elif kind == "adaptive":
        raw = _core.solve_adaptive(m, fun, 0.0, 1.0, y0, 1e-8, 1e-10, (0.9, 0.04, 0.2, 10.0))
    else:
        raw = _core.solve_adaptive(
            m,
            fun,
            0.0,
            1.0,
            y0,
            1e-8,
            1e-10,
            (0.9, 0.04, 0.2, 10.0),
            dense_output=True,
            events=[lambda t, y: t - 0.5],
            terminal=[0],
            direction=[0.0],
        )
        assert raw["sol"] is not None and raw["t_events"] is not None
    assert set(raw) == set(hints)
    # and the declaration is OdeResult's fields but the two solve_ivp adds
    assert set(hints) | {"method", "h"} == set(rkarm.OdeResult.__dataclass_fields__)
    for key, annotation in hints.items():
        assert _fits(raw[key], annotation), f"{key}: {raw[key]!r} is not {annotation}"
