"""Closed-loop control: the 2024 paper's examples against an independent numpy
implementation of the paper's model and law (tests/reference/paper_pid.py) and
against adaptive DOP853; tau = M tau_hat; computed torque on a quintic; torque
limits; sampling; scenario files and their errors; divergence and Ctrl-C."""

from __future__ import annotations

import os
import signal
import threading
import warnings

import numpy as np
import pytest

import rkarm
from rkarm.control import PID, ComputedTorque, PaperPID, PDGravity, Quintic
from rkarm.errors import Interrupted, InvalidArgumentError
from rkarm.models import PlanarChain
from rkarm.scenarios import ScenarioError

NAMES = [n for n in rkarm.scenarios.names() if n.startswith("baccouch2024-")]


def test_the_papers_six_examples_ship() -> None:
    from reference import paper_pid

    assert NAMES == [f"baccouch2024-6.{k}" for k in range(1, 7)]
    # the reference script that prints docs/baccouch2024-examples.md's figures finds the same six files
    assert [paper_pid.load(p)["name"] for p in paper_pid.example_files()] == NAMES
    assert [rkarm.load_scenario(n).chain.n for n in NAMES] == [3, 3, 3, 4, 5, 6]


@pytest.mark.parametrize("name", NAMES)
def test_example_converges_and_agrees_with_dop853_and_the_reference(name: str) -> None:
    from reference import paper_pid

    sc = rkarm.load_scenario(name)
    tr = rkarm.simulate(sc)  # the scenario's RK4, h = 0.01
    assert tr.success and tr.t[-1] == 30.0 and tr.method == "RK4" and tr.h == 0.01
    assert np.max(np.abs(tr.error[-1])) < 1e-3
    tight = rkarm.simulate(sc, method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(tr.theta[-1] - tight.theta[-1])) < 1e-6
    # the same RK4 steps on the paper's formulas written out in numpy, sharing no code with rkarm
    params = paper_pid.load(sc.path)
    t_ref, u_ref = paper_pid.rk4(params, sc.initial_state, (0.0, 30.0), 0.01)
    n = sc.chain.n
    np.testing.assert_allclose(tr.t, t_ref, atol=1e-12)
    np.testing.assert_allclose(tr.theta, u_ref[:, n : 2 * n], atol=1e-9)
    np.testing.assert_allclose(tr.integral, u_ref[:, :n], atol=1e-9)


def test_applied_torque_is_m_tau_hat_along_the_run() -> None:
    tr = rkarm.simulate(rkarm.load_scenario("baccouch2024-6.4"))
    M = tr.chain.mass_matrix(tr.theta)  # (m, n, n)
    np.testing.assert_allclose(np.einsum("kij,kj->ki", M, tr.tau_hat), tr.tau, rtol=1e-12, atol=1e-9)
    # and theta'' = -M^-1 (c + G) + tau_hat, the paper's (5.2)
    free = tr.chain.forward_dynamics(tr.theta, tr.dtheta)
    np.testing.assert_allclose(tr.ddtheta, free + tr.tau_hat, rtol=1e-9, atol=1e-9)


def test_computed_torque_tracks_a_quintic_to_1e_8() -> None:
    arm = PlanarChain([1.0, 2.0, 1.5], [1.0, 0.8, 0.6])
    start = (-np.pi / 2, -np.pi / 2, -np.pi / 2)
    ct = ComputedTorque(target=(0.4, 0.1, -0.3), kp=100.0, kd=20.0, path=Quintic(duration=3.0))
    tr = rkarm.simulate(arm, ct, (0, 4), theta0=start, method="RK4", h=1e-3)
    assert np.max(np.abs(tr.error)) < 1e-8
    u = np.clip(tr.t / 3.0, 0, 1)[:, None]
    ref = np.array(start) + (np.array(ct.target) - np.array(start)) * (10 * u**3 - 15 * u**4 + 6 * u**5)
    np.testing.assert_allclose(tr.reference, ref, atol=1e-15)


@pytest.mark.parametrize("law", [PaperPID, PID, ComputedTorque, PDGravity])
def test_torque_limits_hold_for_every_law(law) -> None:
    arm = rkarm.load_scenario("baccouch2024-6.1").chain
    kw = {"ki": 5.0} if law is not PDGravity else {}
    limit = (30.0, 15.0, 5.0)
    c = law(target=(np.pi / 2, 0, 0), kp=30.0, kd=10.0, torque_limit=limit, **kw)
    tr = rkarm.simulate(arm, c, (0, 5), theta0=[-np.pi / 2] * 3, method="RK4", h=0.01)
    assert np.all(np.abs(tr.tau) <= np.array(limit))
    assert np.any(np.abs(tr.tau) == np.array(limit)), "no limit bound: the test would show nothing"


def test_sampled_control_differs_from_continuous_and_says_so() -> None:
    sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
    cont = rkarm.simulate(sc)
    held = rkarm.simulate(sc.with_overrides({"controller.period": 0.05}))
    assert cont.sampling == "continuous" and held.sampling == "sampled-and-held every 0.05 s"
    assert held.samples == 100 and cont.samples == 0
    # the torque is constant over each period (records every h = 0.01: 5 per period)
    k = np.arange(held.t.size - 1)
    same_period = np.floor(held.t[k] / 0.05 + 1e-9) == np.floor(held.t[k + 1] / 0.05 + 1e-9)
    np.testing.assert_array_equal(held.tau[k[same_period]], held.tau[k[same_period] + 1])
    gap = np.max(np.abs(held.theta - cont.theta))
    assert 1e-4 < gap < 0.5, gap


def test_solve_ivp_on_the_closed_loop_equals_simulate() -> None:
    sc = rkarm.load_scenario("baccouch2024-6.3")
    sysm = sc.controller.system(sc.chain)
    y0 = sc.initial_state
    r = rkarm.solve_ivp(sysm, (0, 30), y0, method="RK4", h=0.01)
    tr = rkarm.simulate(sc)
    np.testing.assert_allclose(r.y[3:6].T, tr.theta, atol=1e-13)


def test_metrics_against_a_linear_closed_loop() -> None:
    """PD with gravity compensation on one link with g = 0 is e'' + kd e' + kp e = 0 scaled by the
    inertia m l^2: kp = m l^2 w^2, kd = 2 zeta w m l^2 gives a damped oscillator with known overshoot."""
    m, length, w, zeta = 2.0, 0.5, 4.0, 0.3
    inertia = m * length**2
    arm = PlanarChain([m], [length], g=0.0)
    c = PDGravity(target=(1.0,), kp=inertia * w**2, kd=2 * zeta * w * inertia)
    ts = np.linspace(0, 20, 40001)
    tr = rkarm.simulate(arm, c, (0, 20), theta0=[0.0], method="DOP853", rtol=1e-11, atol=1e-12, t_eval=ts)
    met = tr.metrics()[0]
    assert abs(met["overshoot_percent"] - 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))) < 1e-3
    assert met["steady_state_error"] < 1e-6
    assert abs(met["peak_torque"] - inertia * w**2) < 1e-9  # at t = 0: kp * e(0)


def test_trajectory_files(tmp_path) -> None:
    tr = rkarm.simulate(rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 1.0]}))
    path = tr.to_csv(tmp_path / "tr.csv")
    data = np.genfromtxt(path, delimiter=",", names=True)
    np.testing.assert_array_equal(data["theta2"], tr.theta[:, 1])
    np.testing.assert_array_equal(data["tau_hat3"], tr.tau_hat[:, 2])
    np.testing.assert_allclose(data["energy"], tr.energy)
    try:
        import pyarrow.parquet as pq
    except ImportError:
        with pytest.raises(ImportError, match="pip install pyarrow"):
            tr.to_parquet(tmp_path / "tr.parquet")
    else:
        back = pq.read_table(tr.to_parquet(tmp_path / "tr.parquet"))
        np.testing.assert_array_equal(back.column("theta2").to_numpy(), tr.theta[:, 1])
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            tr.to_dataframe()
    else:
        np.testing.assert_array_equal(tr.to_dataframe()["tau1"].to_numpy(), tr.tau[:, 0])


# --- scenario files: errors name the file, the key and the form ------------------------------


def _write(tmp_path, text: str):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


GOOD = (rkarm.scenarios.HERE / "baccouch2024-6.1.toml").read_text()


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda s: s.replace("[controller]", "[controller]\nkq = 3"), r"unknown key 'controller.kq'"),
        (lambda s: s.replace('law = "paper-pid"', "law = 3"), r"'controller.law' must be a string"),
        (lambda s: s.replace('law = "paper-pid"', 'law = "fuzzy"'), r"'controller.law' must be one of"),
        (lambda s: s.replace("h = 0.01", 'h = "small"'), r"'simulation.h' must be a number"),
        (lambda s: s.replace('method = "RK4"', 'method = "RK44"'), r"'simulation\.method': unknown method 'RK44'"),
        (lambda s: s.replace("t_span = [0.0, 30.0]", "t_span = [30.0, 0.0]"), r"t1 > t0"),
        (lambda s: s.replace("lengths = [2.0, 1.0, 1.0]", "lengths = [2.0, 1.0]"), r"'arm.lengths' has 2 entries"),
        (lambda s: s.split("[initial]")[0] + "[simulation]" + s.split("[simulation]")[1], r"missing key 'initial'"),
    ],
)
def test_scenario_errors_name_the_file_and_key(tmp_path, edit, match) -> None:
    text = edit(GOOD)
    assert text != GOOD
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=match) as info:
        rkarm.load_scenario(p)
    assert str(p) in str(info.value)


def test_scenario_lookup_and_overrides(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="the shipped ones are"):
        rkarm.load_scenario("baccouch2024-9.9")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        rkarm.load_scenario(_write(tmp_path, "name = ["))
    with pytest.raises(ScenarioError, match="no such file"):
        rkarm.load_scenario(tmp_path / "missing.toml")
    sc = rkarm.load_scenario("baccouch2024-6.2")
    sc2 = sc.with_overrides({"controller.kp": [50, 40, 30], "simulation.h": 0.005})
    assert sc2.controller.kp == (50.0, 40.0, 30.0) and sc2.h == 0.005 and sc.h == 0.01
    with pytest.raises(ScenarioError, match=r"unknown key 'controller\.kpp'"):
        sc.with_overrides({"controller.kpp": 1})


# --- bad runs -------------------------------------------------------------------------------


def test_a_diverging_controller_keeps_the_run_and_warns() -> None:
    arm = PlanarChain([1.0, 1.0], [1.0, 1.0])
    bad = PID(target=(0.0, 0.0), kp=-50.0, kd=-5.0, ki=0.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        tr = rkarm.simulate(arm, bad, (0, 30), theta0=[0.1, 0.0], method="RK4", h=0.01)
    assert tr.status == -1 and not tr.success and "diverged" in tr.message
    assert any("diverged" in str(w.message) for w in caught)
    assert 0 < tr.t[-1] < 30 and np.all(np.isfinite(tr.theta))


def test_bad_arguments_are_named() -> None:
    arm = PlanarChain([1.0, 1.0], [1.0, 1.0])
    with pytest.raises(rkarm.errors.ShapeError, match="kp: expected 2 entries"):
        rkarm.simulate(arm, PID(target=(0, 0), kp=(1, 2, 3), kd=1), (0, 1), theta0=[0, 0], h=0.01)
    with pytest.raises(InvalidArgumentError, match="theta0"):
        rkarm.simulate(arm, PID(target=(0, 0), kp=1, kd=1), (0, 1), h=0.01)
    with pytest.raises(InvalidArgumentError, match=r"controller\.period"):
        rkarm.simulate(arm, PID(target=(0, 0), kp=1, kd=1, period=-1.0), (0, 1), theta0=[0, 0], h=0.01)
    with pytest.raises(InvalidArgumentError, match="ki: PD with gravity"):
        PDGravity(target=(0, 0), kp=1, kd=1, ki=1)


def test_ctrl_c_keeps_the_trajectory_so_far() -> None:
    sc = rkarm.load_scenario("baccouch2024-6.6")
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(Interrupted) as info:
            # 15 million steps: far longer than the timer; their records (7 GB) exceed the default
            # output limit, which would refuse the run before it starts
            rkarm.simulate(sc, h=2e-6, max_output_bytes=16 << 30)
    finally:
        timer.cancel()
    part = info.value.partial
    assert isinstance(part, rkarm.Trajectory)
    assert 0 < part.t[-1] < 30 and part.t.size > 1000


def test_progress_shows_the_same_run_step_for_step() -> None:
    # the bar reads the time the core reports while it runs: fixed, sampled and adaptive runs are the
    # runs without it, bit for bit (the adaptive one too: no restart of the step-size selection)
    sc = rkarm.load_scenario("baccouch2024-6.2").with_overrides({"simulation.t_span": [0.0, 3.0]})
    for case, kw in ((sc, {}), (sc.with_overrides({"controller.period": 0.05}), {}), (sc, {"rtol": 1e-8})):
        plain, shown = rkarm.simulate(case, **kw), rkarm.simulate(case, progress=True, **kw)
        for name in ("t", "theta", "tau", "tau_hat"):
            np.testing.assert_array_equal(getattr(shown, name), getattr(plain, name), err_msg=name)


def test_the_core_reports_progress_in_time_and_a_raising_callback_stops_the_run() -> None:
    arm = rkarm.models.PlanarChain(masses=[1.0, 1.0], lengths=[1.0, 1.0])
    loop = PDGravity([0.5, 0.0], kp=[50.0, 50.0], kd=[10.0, 10.0])._core_loop(arm, np.zeros(2))
    u0 = np.zeros(6)
    seen: list[float] = []
    rk4 = rkarm.method("RK4")._core
    raw = loop.simulate(rk4, 0.0, 20.0, u0, 1e-4, None, np.array([0.0, 20.0]), 1 << 30, seen.append)
    assert raw.status == 0 and seen  # the first poll reports at once
    assert all(0.0 <= t <= 20.0 for t in seen)
    assert np.isclose(raw.t_stop, 20.0)

    def refuse(t: float) -> None:
        raise ValueError(f"stop at {t}")

    with pytest.raises(ValueError, match="stop at"):
        loop.simulate(rk4, 0.0, 20.0, u0, 1e-4, None, None, 1 << 30, refuse)

    def ctrl_c(t: float) -> None:
        if t > 0:
            raise KeyboardInterrupt

    # Ctrl-C arriving while the bar is drawn: an interrupt, with the run so far kept
    with pytest.raises(Interrupted) as info:
        loop.simulate(rk4, 0.0, 20.0, u0, 1e-4, None, None, 1 << 30, ctrl_c)
    part = info.value.partial
    assert isinstance(part, rkarm._core.CoreTrajectory) and 0 < part.t[-1] < 20.0 and part.t.size > 1000


def test_rkarm_run_writes_what_was_computed_on_ctrl_c(tmp_path) -> None:
    from rkarm.runner import run_scenario

    sc = rkarm.load_scenario("baccouch2024-6.6").with_overrides({"simulation.output_step": 0.001})
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        report = run_scenario(sc, tmp_path, h=2e-6, figures=False, animation=False)  # 15 million steps, shown
    finally:
        timer.cancel()
    assert report.interrupted
    data = np.genfromtxt(tmp_path / "trajectory.csv", delimiter=",", names=True)
    assert 0 < data["t"][-1] < 30 and data.size > 10
    assert "partial: interrupted" in (tmp_path / "summary.txt").read_text()
