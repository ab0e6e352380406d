"""Scenario files of a bare system (``kind = "system"``) and sweeps over them (issue 21: "a sweep file can name a
compiled or built-in system as well as a scenario").

References: Arenstorf's orbit is periodic (Hairer, Norsett, Wanner I, II.0), so y(T) = y(0), and SciPy's DOP853 at
1e-12 on the same formula in numpy; the harmonic oscillator y'' = -k y has the closed form y = cos(sqrt(k) t); the
linear system's is scipy.linalg.expm. Each sweep row is checked against the same run made alone.
"""

from __future__ import annotations

import math
import textwrap
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import rkarm
from rkarm.scenarios import ScenarioError, SystemScenario
from rkarm.sweep import HERE, SweepError, load_sweep, open_sweep, run_sweep, sweep_from_dict

pytest.importorskip("numba")
pytest.importorskip("pyarrow")

MU = 0.012277471

OSCILLATOR = """
def oscillator(t, y, p):
    return (y[1], -p[0] * y[0])


def oscillator_jac(t, y, p):
    return ((0.0, 1.0), (-p[0], 0.0))
"""


def three_body_numpy(t: float, y: np.ndarray) -> np.ndarray:
    """The restricted three-body problem (HNW I, II.0, eq. (0.1)), written out in numpy for SciPy."""
    x, v, dx, dv = y
    r1 = ((x + MU) ** 2 + v**2) ** 1.5
    r2 = ((x - 1 + MU) ** 2 + v**2) ** 1.5
    return np.array([
        dx, dv,
        x + 2 * dv - (1 - MU) * (x + MU) / r1 - MU * (x - 1 + MU) / r2,
        v - 2 * dx - (1 - MU) * v / r1 - MU * v / r2,
    ])  # fmt: skip


def write_oscillator(tmp_path: Path, system: str = "", extra: str = "") -> Path:
    (tmp_path / "model.py").write_text(OSCILLATOR)
    text = textwrap.dedent(f"""
        name = "oscillator"
        kind = "system"
        {extra}
        [system]
        function = "model.py:oscillator"
        params = [4.0]
        {system}
        [initial]
        y = [1.0, 0.0]
        [simulation]
        t_span = [0.0, 3.0]
        method = "RK4"
        h = 0.001
    """)
    path = tmp_path / "oscillator.toml"
    path.write_text(text)
    return path


# --- the scenario kind ----------------------------------------------------------------------------------------


def test_the_shipped_arenstorf_scenario_closes_its_orbit_and_agrees_with_scipy() -> None:
    sc = rkarm.load_scenario("arenstorf")
    assert isinstance(sc, SystemScenario) and sc.n == 4 and sc.method == "DOP853"
    run = sc.simulate()
    assert run.status == 0 and run.t[-1] == sc.t_span[1]
    assert np.abs(run.y[-1] - sc.y0).max() < 1e-5  # periodic: back at the start after one period
    ref = scipy.integrate.solve_ivp(three_body_numpy, sc.t_span, sc.y0, method="DOP853", rtol=1e-12, atol=1e-12,
                                    t_eval=run.t)  # fmt: skip
    assert np.abs(ref.y.T - run.y).max() < 1e-5
    # the same settings through solve_ivp on the built-in system, as a user would call it
    direct = rkarm.solve_ivp(rkarm.systems.ThreeBody(MU), sc.t_span, sc.y0, method="DOP853", rtol=1e-10, atol=1e-10)
    np.testing.assert_array_equal(direct.y.T, run.y)


def test_a_function_of_ones_own_in_a_file_is_compiled_and_integrated(tmp_path: Path) -> None:
    sc = rkarm.load_scenario(write_oscillator(tmp_path))
    run = sc.simulate()
    assert run.status == 0 and run.y.shape == (3001, 2)
    exact = np.cos(2.0 * run.t)  # y'' = -4 y, y(0) = 1, y'(0) = 0
    assert np.abs(run.y[:, 0] - exact).max() < 1e-10  # RK4 at h = 1e-3: error ~ h^4
    # other parameters through overrides: the same compiled code, k = 9
    run9 = sc.with_overrides({"system.params": [9.0]}).simulate()
    assert np.abs(run9.y[:, 0] - np.cos(3.0 * run9.t)).max() < 1e-9


def test_a_compiled_jacobian_from_the_file_reaches_the_limiting_formulas(tmp_path: Path) -> None:
    sc = rkarm.load_scenario(write_oscillator(tmp_path, system='jac = "model.py:oscillator_jac"'))
    errors = []
    for h in (0.02, 0.01):
        run = sc.with_overrides({"simulation.method": "LF5", "simulation.h": h}).simulate()
        errors.append(abs(run.y[-1, 0] - math.cos(6.0)))
    assert 20 < errors[0] / errors[1] < 45  # order 5 (2^5 = 32) with the exact y'' = J f


def test_the_builtin_linear_system_matches_its_matrix_exponential(tmp_path: Path) -> None:
    a = [[0.0, 1.0, 0.0], [-2.0, -0.3, 0.5], [0.0, 0.0, -1.0]]
    sc = rkarm.load_scenario({
        "name": "lin", "kind": "system", "system": {"builtin": "linear", "A": a},
        "initial": {"y": [1.0, 0.0, 2.0]}, "simulation": {"t_span": [0.0, 2.0], "method": "RK6", "h": 0.01},
    })  # fmt: skip
    run = sc.simulate()
    exact = scipy.linalg.expm(2.0 * np.array(a)) @ np.array([1.0, 0.0, 2.0])
    assert np.abs(run.y[-1] - exact).max() < 1e-11


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ({"system": {"builtin": "three-body", "function": "m.py:f"}}, "exactly one of 'builtin'"),
        ({"system": {}}, "exactly one of 'builtin'"),
        ({"system": {"builtin": "pendulum"}}, "must be one of three-body, kepler, linear"),
        ({"system": {"builtin": "kepler", "mu": 0.1}}, "does not belong to the built-in system 'kepler'"),
        ({"system": {"builtin": "three-body", "mu": 1.5}}, "must lie in (0, 1)"),
        ({"system": {"builtin": "three-body"}, "initial": {"y": [1.0, 0.0]}}, "has a state of 4"),
        ({"system": {"builtin": "linear", "A": [[1.0, 2.0]]}}, "must be a 4 x 4 matrix"),
        ({"system": {"builtin": "linear"}}, "needs 'A'"),
        ({"system": {"function": "nowhere.py:f"}}, "cannot read the file"),
        ({"system": {"function": "m.py:f", "mu": 0.1}}, "belongs to a built-in system"),
        ({"system": {"function": "m.py:f", "params": [float("nan")]}}, "entry 0 is nan"),
        ({"initial": {"y": [1.0, float("inf"), 0.0, 0.0]}}, "entry 1 is inf"),
        ({"initial": {"y": []}}, "at least one entry"),
        ({"initial": {"theta": [1.0]}}, "unknown key 'initial.theta'"),
        ({"controller": {"law": "pid"}}, "unknown key 'controller'"),
        ({"simulation": {"t_span": [1.0, 0.0]}}, "t1 > t0"),
        ({"simulation": {"t_span": [0.0, 1.0], "method": "RK99"}}, "simulation.method"),
    ],
)
def test_a_bad_system_scenario_names_the_key(change: dict[str, Any], says: str) -> None:
    data: dict[str, Any] = {
        "name": "bad", "kind": "system", "system": {"builtin": "three-body"},
        "initial": {"y": [0.994, 0.0, 0.0, -2.0]}, "simulation": {"t_span": [0.0, 1.0]},
    }  # fmt: skip
    data.update(change)
    with pytest.raises(ScenarioError) as err:
        rkarm.load_scenario(data)
    assert says in str(err.value)


def test_rkarm_run_writes_a_systems_trajectory(tmp_path: Path) -> None:
    from rkarm.cli import main

    path = write_oscillator(tmp_path)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    rows = np.loadtxt(tmp_path / "out" / "trajectory.csv", delimiter=",", skiprows=1)
    assert rows.shape == (3001, 3)
    assert np.abs(rows[:, 1] - np.cos(2.0 * rows[:, 0])).max() < 1e-10
    summary = (tmp_path / "out" / "summary.txt").read_text()
    assert "system: 2 components" in summary and "RK4, h = 0.001" in summary


# --- sweeps of systems ----------------------------------------------------------------------------------------


def test_the_shipped_system_sweep_rows_equal_their_runs_alone(tmp_path: Path) -> None:
    sw = load_sweep("example-arenstorf")
    assert sw.is_system and sw.n_runs == 36 and sw.labels == ["system.mu", "initial.y_4"]
    res = run_sweep(sw, tmp_path / "o", progress=False)
    t = res.table()
    assert t["run"].tolist() == list(range(36)) and (t["status"] == 0).all()
    for r in (0, 7, 35):
        alone = sw.base.with_overrides(sw.overrides(r))
        assert alone.data["initial"]["y"][3] == t["initial.y_4"][r]
        assert alone.data["initial"]["y"][:3] == sw.base.data["initial"]["y"][:3]  # the others keep the base
        one = rkarm.solve_ivp(rkarm.systems.ThreeBody(t["system.mu"][r]), alone.t_span, alone.y0,
                              method="DOP853", rtol=1e-10, atol=1e-10)  # fmt: skip
        np.testing.assert_array_equal([t[f"y_end_{i + 1}"][r] for i in range(4)], one.y[:, -1])
        assert t["nfev"][r] == one.nfev and t["t_end"][r] == one.t[-1]
    summary = res.summary()
    assert "best runs by nfev" in summary and "36 of 36 runs" in summary
    ranked = [int(line.split("|")[5]) for line in summary.splitlines()[6:]]  # | rank | run | mu | y_4 | nfev
    assert ranked == sorted(ranked) and ranked[0] == t["nfev"].min()
    files = res.write_outputs()
    assert {f.name for f in files} >= {"results.parquet", "summary.md", "heatmap.png"}
    again = open_sweep(tmp_path / "o")  # from sweep.json alone: the base is a system again
    assert again.sweep.is_system and again.sweep.digest == sw.digest
    np.testing.assert_array_equal(again.table()["y_end_1"], t["y_end_1"])


def sweep_of_oscillator(tmp_path: Path, *, write: bool = True, **extra: Any) -> rkarm.sweep.Sweep:
    base = write_oscillator(tmp_path) if write else tmp_path / "oscillator.toml"
    data = {
        "name": "k-sweep", "base": str(base), "chunk_size": 3,
        "parameter": [{"key": "system.params", "component": 1, "values": [1.0, 4.0, 9.0, 16.0, 25.0]}],
        "record": {"t_eval": {"start": 0.0, "stop": 3.0, "num": 7}},
        **extra,
    }  # fmt: skip
    return sweep_from_dict(data, where="k.toml", root=tmp_path)


def test_a_sweep_over_a_compiled_functions_parameters_against_the_closed_form(tmp_path: Path) -> None:
    sw = sweep_of_oscillator(tmp_path)
    res = run_sweep(sw, tmp_path / "o", progress=False, workers=2)
    t = res.table()
    k = t["system.params_1"]
    assert k.tolist() == [1.0, 4.0, 9.0, 16.0, 25.0]
    assert np.abs(t["y_end_1"] - np.cos(np.sqrt(k) * 3.0)).max() < 1e-8
    times, y = res.trajectories()
    assert y.shape == (5, 7, 2)
    assert np.abs(y[:, :, 0] - np.cos(np.sqrt(k)[:, None] * times[None, :])).max() < 1e-8
    alone = rkarm.load_scenario(tmp_path / "oscillator.toml").with_overrides({"system.params": [16.0]}).simulate()
    assert t["y_end_2"][3] == alone.y[-1, 1]  # bit for bit: the batch runs each row as it runs alone


def test_a_system_sweep_on_a_local_dask_cluster_compiles_there_and_gives_the_same_table(tmp_path: Path) -> None:
    sw = sweep_of_oscillator(tmp_path)
    local = run_sweep(sw, tmp_path / "local", progress=False).table()
    dask = run_sweep(sw, tmp_path / "dask", local_cluster=True, workers=2, progress=False).table()
    assert list(local) == list(dask)
    for key in local:
        np.testing.assert_array_equal(local[key], dask[key], err_msg=key)


@pytest.mark.parametrize(
    ("parameter", "extra", "says"),
    [
        ({"key": "initial.y", "values": [0.5, 1.0]}, {}, "one entry per component; give lists of 2 numbers"),
        ({"key": "initial.y", "joint": 1, "values": [0.5]}, {}, "a system (kind = \"system\") has components"),
        ({"key": "initial.y", "component": 3, "values": [0.5]}, {}, "from 1 to 2 (the 2 entries of the base's"),
        ({"key": "system.params", "component": 2, "values": [0.5]}, {}, "from 1 to 1 (the 1 entries of the base's"),
        ({"key": "initial.y", "values": [[1.0, 0.0, 0.0]]}, {}, "has 3 entries; the base's 'initial.y' has 2"),
        ({"key": "simulation.h", "values": [0.1]}, {}, "cannot be swept"),
        ({"key": "system.params", "values": [[float("nan")]]}, {}, "entry 0 is nan"),
        ({"key": "initial.y", "component": 1, "values": [0.5]}, {"summary": {"peak_torque_below": 1.0}},
         "a system has no torque"),
        ({"key": "initial.y", "component": 1, "values": [0.5]}, {"record": {"metrics": ["iae"]}},
         "unknown metric 'iae'; the metrics are: y_end, t_end, nfev, nsteps"),
        ({"key": "initial.y", "component": 1, "values": [0.5]}, {"summary": {"joint": 1}},
         "this sweep's entries are components"),
    ],
)  # fmt: skip
def test_a_bad_system_sweep_names_the_key(
    tmp_path: Path, parameter: dict[str, Any], extra: dict[str, Any], says: str
) -> None:
    base = write_oscillator(tmp_path)
    data = {"base": str(base), "parameter": [parameter], **extra}
    with pytest.raises(SweepError) as err:
        sweep_from_dict(data, where="bad.toml", root=tmp_path)
    assert says in str(err.value)


def test_an_arm_sweep_refuses_component_and_the_shipped_system_sweep_parses() -> None:
    data = tomllib.loads((HERE / "example-gains.toml").read_text())
    data["parameter"][0] = {"key": "controller.kp", "component": 1, "values": [1.0]}
    with pytest.raises(SweepError, match="an arm has joints; use joint = N"):
        sweep_from_dict(data, where="gains.toml", root=HERE)
    assert load_sweep(HERE / "example-arenstorf.toml").summary["metric"] == "nfev"


def test_broadcast_fills_a_list_of_its_own_length_not_the_states(tmp_path: Path) -> None:
    base = write_oscillator(tmp_path)
    data = {"base": str(base), "parameter": [{"key": "system.params", "broadcast": True, "values": [9.0]}]}
    sw = sweep_from_dict(data, where="b.toml", root=tmp_path)
    assert sw.overrides(0) == {"system.params": [9.0]}  # one parameter, whatever the state's length


def test_an_edited_function_file_makes_another_sweep(tmp_path: Path) -> None:
    sw = sweep_of_oscillator(tmp_path)
    run_sweep(sw, tmp_path / "o", progress=False)
    model = tmp_path / "model.py"
    model.write_text(model.read_text().replace("-p[0] * y[0]", "-2.0 * p[0] * y[0]"))
    edited = sweep_of_oscillator(tmp_path, write=False)
    assert edited.digest != sw.digest
    with pytest.raises(SweepError, match="holds a different sweep"):
        run_sweep(edited, tmp_path / "o", resume=True, progress=False)  # no chunk of the old model is kept


def test_a_scenarios_kind_cannot_be_overridden() -> None:
    with pytest.raises(ScenarioError, match="kind cannot be overridden"):
        rkarm.load_scenario("arenstorf").with_overrides({"kind": "chain"})


def test_a_sweep_checks_each_compiled_runs_output_shape_before_it_runs(tmp_path: Path) -> None:
    before = sweep_of_oscillator(tmp_path).digest
    (tmp_path / "model.py").write_text("def oscillator(t, y, p):\n    return (y[1], -p[0] * y[0], 0.0)\n")
    wrong = sweep_of_oscillator(tmp_path, write=False)
    assert wrong.digest != before
    with pytest.raises(rkarm.errors.ShapeError, match=r"returned shape \(3,\); it must return \(2,\)"):
        run_sweep(wrong, tmp_path / "o", progress=False)
