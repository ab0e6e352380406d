"""Batches: N runs in the core in parallel equal the same runs one by one, bit for bit."""

from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

import rkarm
from rkarm.errors import Interrupted, InvalidArgumentError

BASE = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
# 17 runs: one pack of runs in SIMD lanes (24 wide with AVX-512, 12 with AVX2), padded or followed by runs
# one by one; tests in the Rust core (control::tests) check that the packs are really formed
GAINS = [[k, k, k] for k in np.linspace(15.0, 90.0, 17)]


def test_batch_equals_one_by_one_exactly() -> None:
    ts = np.linspace(0.0, 5.0, 11)
    res = rkarm.simulate_batch(BASE, {"controller.kp": GAINS}, t_eval=ts, threads=2)
    assert res.n_runs == 17 and res.metrics["iae"].shape == (17, 3) and res.theta.shape == (17, 11, 3)
    for i, kp in enumerate(GAINS):
        one = rkarm.simulate(BASE.with_overrides({"controller.kp": kp}))
        np.testing.assert_array_equal(res.final_theta[i], one.theta[-1])
        np.testing.assert_array_equal(res.final_dtheta[i], one.dtheta[-1])
        for name in rkarm.simulation.METRIC_NAMES:
            np.testing.assert_array_equal(res.metrics[name][i], [m[name] for m in one.metrics()])
        sampled = rkarm.simulate(BASE.with_overrides({"controller.kp": kp}), t_eval=ts)
        np.testing.assert_array_equal(res.theta[i], sampled.theta)
        np.testing.assert_array_equal(res.tau[i], sampled.tau)
    assert np.all(res.status == 0)


def test_batch_of_initial_states_and_masses_and_a_diverging_run() -> None:
    runs = [
        {"initial.theta": [0.0, 0.0, 0.0]},
        {"arm.masses": [1.0, 1.0, 2.0]},
        {"controller.kp": [-80.0, -80.0, -80.0], "controller.kd": [-20.0, -20.0, -20.0]},  # unstable
    ]
    res = rkarm.simulate_batch(BASE, runs, threads=1)
    assert list(res.status) == [0, 0, -1] and "diverged" in res.message[2]
    one = rkarm.simulate(BASE.with_overrides(runs[1]))
    np.testing.assert_array_equal(res.final_theta[1], one.theta[-1])
    table = res.table()
    assert table["status"].tolist() == [0, 0, -1] and "settling_time_3" in table
    assert res.best("steady_state_error") in (0, 1)


def _sliding_mode(tmp_path) -> rkarm.Scenario:  # type: ignore[no-untyped-def]
    text = (rkarm.scenarios.HERE / "two-link-computed-torque.toml").read_text()
    gains = 'law = "computed-torque"\nkp = [100.0, 100.0]\nkd = [20.0, 20.0]'
    text = text.replace(gains, 'law = "sliding-mode"\nlambda = 8.0\nk = 30.0\nphi = 0.05')
    assert "sliding-mode" in text
    (tmp_path / "smc.toml").write_text(text.replace("t_span = [0.0, 10.0]", "t_span = [0.0, 1.0]"))
    return rkarm.load_scenario(tmp_path / "smc.toml")


def test_gain_studies_take_a_lean_path_with_the_same_results_and_errors(tmp_path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Overrides of the law's gains alone ({key: values}) are copied into the base's core loop without a
    scenario per run; the same runs given as a list of dicts take the general path. Both must agree
    bit for bit (scalars broadcast to every joint as in a scenario file), and bad values must fail the
    same way (the lean path hands them to the general one)."""
    two = rkarm.load_scenario("two-link-computed-torque").with_overrides({"simulation.t_span": [0.0, 1.0]})
    cases = [
        (two, {"controller.kp": [50.0, [60.0, 70.0], 80], "controller.ki": np.array([0.0, 1.0, 2.0])}),
        (_sliding_mode(tmp_path), {"controller.phi": [0.0, 0.05, 0.2], "controller.k": [[20, 25], [30, 35], [40, 40]]}),
    ]
    general_path = rkarm.batch._scenario_runs
    calls: list[int] = []
    monkeypatch.setattr(rkarm.batch, "_scenario_runs", lambda *a: calls.append(1) or general_path(*a))
    for base, gains in cases:
        as_list = [{k: v[i] for k, v in gains.items()} for i in range(3)]
        lean = rkarm.simulate_batch(base, gains)
        assert not calls, "the gain overrides did not take the lean path"
        general = rkarm.simulate_batch(base, as_list)
        assert calls == [1]
        calls.clear()
        np.testing.assert_array_equal(lean.final_state, general.final_state)
        for name in rkarm.simulation.METRIC_NAMES:
            np.testing.assert_array_equal(lean.metrics[name], general.metrics[name])
        assert lean.overrides == general.overrides
        one = rkarm.simulate(base.with_overrides(as_list[1]))
        np.testing.assert_array_equal(lean.final_theta[1], one.theta[-1])
    bad = [
        ({"controller.kp": [np.nan, 1.0]}, InvalidArgumentError, "entries must be finite"),
        ({"controller.kp": [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]}, rkarm.scenarios.ScenarioError, "has 3 entries"),
        ({"controller.kp": [True, False]}, rkarm.scenarios.ScenarioError, "must be a number or a list"),
        ({"controller.lambda": [1.0, 2.0]}, rkarm.scenarios.ScenarioError, "does not belong to the law"),
    ]
    for overrides, error, match in bad:
        with pytest.raises(error, match=match):
            rkarm.simulate_batch(two, overrides)
    with pytest.raises(InvalidArgumentError, match=r"controller\.phi: entry 0 is -1"):
        rkarm.simulate_batch(_sliding_mode(tmp_path), {"controller.phi": [-1.0, 0.1]})


def test_simulate_and_batches_read_the_stepping_arguments_alike() -> None:
    """h fixes the step; rtol or atol, either alone, makes the run adaptive (the other tolerance the
    scenario's); neither keeps the scenario's own stepping. simulate and simulate_batch agree on each."""
    base = BASE.with_overrides({"simulation.t_span": [0.0, 1.0]})
    steps = {}
    for name, kwargs in {"scenario": {}, "h": {"h": 0.005}, "atol": {"atol": 1e-8}, "rtol": {"rtol": 1e-5}}.items():
        one = rkarm.simulate(base, **kwargs)  # type: ignore[arg-type]
        batch = rkarm.simulate_batch(base, [{}], **kwargs)  # type: ignore[arg-type]
        np.testing.assert_array_equal(batch.final_theta[0], one.theta[-1], err_msg=name)
        assert batch.nsteps[0] == one.nsteps, name
        steps[name] = one.nsteps
    assert steps["scenario"] == 100 and steps["h"] == 200  # the scenario's h = 0.01, and h = 0.005
    assert steps["atol"] not in (100, 200) and steps["rtol"] not in (100, 200)  # adaptive: other counts


def test_batch_errors() -> None:
    with pytest.raises(InvalidArgumentError, match="same number of values"):
        rkarm.simulate_batch(BASE, {"controller.kp": GAINS, "controller.kd": [1.0]})
    with pytest.raises(InvalidArgumentError, match="same number of links"):
        rkarm.simulate_batch(rkarm.load_scenario("baccouch2024-6.4"), [{}, {"simulation.t_span": [0.0, 1.0]}])
    with pytest.raises(rkarm.scenarios.ScenarioError, match=r"unknown key 'controller\.kpp'"):
        rkarm.simulate_batch(BASE, {"controller.kpp": GAINS})


def test_ctrl_c_stops_a_batch_and_keeps_what_finished() -> None:
    long = BASE.with_overrides({"simulation.t_span": [0.0, 30.0], "simulation.h": 1e-4})
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(Interrupted) as info:
            rkarm.simulate_batch(long, {"controller.kp": GAINS * 20}, threads=1)
    finally:
        timer.cancel()
    part = info.value.partial
    assert isinstance(part, rkarm.BatchResult)
    assert np.any(part.status == -2) and part.n_runs == 20 * len(GAINS)


def test_ctrl_c_while_the_progress_callback_runs_keeps_what_finished() -> None:
    # the batch's poll calls the callback with the runs done; Ctrl-C landing inside it stops the batch
    # as any Ctrl-C does (an Interrupted with the finished runs), and another exception is raised as it is
    arm = rkarm.models.PlanarChain(masses=[1.0, 1.0, 1.0], lengths=[1.0, 1.0, 1.0])
    loops = [rkarm.control.PDGravity([0.1, 0.2, 0.3], kp=[40.0] * 3, kd=[10.0] * 3)._core_loop(arm)] * 40
    u0 = np.zeros((40, 9))
    rk4 = rkarm.method("RK4")._core

    def ctrl_c(done: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        rkarm._core.simulate_batch(rk4, loops, 0.0, 30.0, u0, 1e-4, threads=1, progress=ctrl_c)
    part = info.value.partial
    assert isinstance(part, rkarm._core.CoreBatch) and np.any(part.status == -2)

    def broken(done: int) -> None:
        raise ValueError("a broken progress bar")

    with pytest.raises(ValueError, match="broken progress bar"):
        rkarm._core.simulate_batch(rk4, loops, 0.0, 30.0, u0, 1e-4, threads=1, progress=broken)
