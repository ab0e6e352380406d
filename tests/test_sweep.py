"""Sweeps: chunks equal simulate_batch and one-by-one runs exactly, a Dask cluster gives the same table, a killed
worker loses no row, an interrupted sweep resumes without recomputing or duplicating, bad files name the key."""

from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import threading
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import rkarm
from rkarm.errors import Interrupted
from rkarm.sweep import HERE, SweepError, load_sweep, open_sweep, run_sweep, sweep_from_dict

EXAMPLE = HERE / "example-gains.toml"
EXAMPLE_DATA = tomllib.loads(EXAMPLE.read_text())


def example(**changes: Any) -> rkarm.sweep.Sweep:
    """The shipped example with top-level keys changed (``overrides`` entries are added to its own)."""
    data = copy.deepcopy(EXAMPLE_DATA)
    for k, v in changes.items():
        if k == "overrides":
            data["overrides"].update(v)
        else:
            data[k] = v
    return sweep_from_dict(data, where=str(EXAMPLE), root=HERE)


def assert_tables_equal(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert list(a) == list(b)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)  # NaN == NaN here, everything else bit for bit


@pytest.fixture(scope="module")
def local_table(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    return run_sweep(EXAMPLE, tmp_path_factory.mktemp("local"), progress=False).table()


def test_local_sweep_rows_equal_batch_and_one_by_one_runs(local_table: dict[str, np.ndarray]) -> None:
    sw = load_sweep("example-gains")
    assert sw.n_runs == 25 and sw.n_chunks == 5 and sw.labels == ["controller.kp", "controller.kd"]
    t = local_table
    assert t["run"].tolist() == list(range(25))
    # row-major grid: the last parameter varies fastest
    assert t["controller.kp"].tolist() == [k for k in (20.0, 40.0, 60.0, 80.0, 100.0) for _ in range(5)]
    assert t["controller.kd"].tolist() == [5.0, 10.0, 15.0, 20.0, 25.0] * 5
    assert "steady_state_error_1" not in t and "iae_3" in t  # only the recorded metrics
    batch = rkarm.simulate_batch(sw.base, [sw.overrides(r) for r in range(25)], threads=1)
    for name in sw.metrics:
        for j in range(3):
            np.testing.assert_array_equal(t[f"{name}_{j + 1}"], batch.metrics[name][:, j])
    np.testing.assert_array_equal(np.column_stack([t[f"final_theta_{j}"] for j in (1, 2, 3)]), batch.final_theta)
    for r in (0, 12, 24):
        kp, kd = t["controller.kp"][r], t["controller.kd"][r]
        one = rkarm.simulate(sw.base.with_overrides({"controller.kp": [kp] * 3, "controller.kd": [kd] * 3}))
        for j, row in enumerate(one.metrics()):
            for name in sw.metrics:
                np.testing.assert_array_equal(t[f"{name}_{j + 1}"][r], row[name])
        np.testing.assert_array_equal([t[f"final_theta_{j}"][r] for j in (1, 2, 3)], one.theta[-1])
        assert t["nsteps"][r] == one.nsteps and t["status"][r] == 0


def test_trajectories_and_per_joint_parameters(tmp_path: Path) -> None:
    data = copy.deepcopy(EXAMPLE_DATA)
    data["parameter"] = [
        {"key": "controller.kp", "values": [25.0, 45.0], "joint": 2},
        {"key": "controller.kp", "values": [30.0, 50.0, 70.0], "joint": 3},
    ]
    data["record"] = {"metrics": ["iae"], "t_eval": {"start": 0.0, "stop": 10.0, "num": 6}}
    data["chunk_size"] = 4
    del data["summary"]  # it names settling_time, not recorded here
    sw = sweep_from_dict(data, where="inline", root=HERE)
    assert sw.labels == ["controller.kp_2", "controller.kp_3"] and sw.n_runs == 6
    assert sw.overrides(1) == {"controller.kp": [30.0, 25.0, 50.0]}  # joint 1 keeps the base value
    res = run_sweep(sw, tmp_path / "o", progress=False)
    t, theta = res.trajectories()
    batch = rkarm.simulate_batch(sw.base, [sw.overrides(r) for r in range(6)], t_eval=t)
    np.testing.assert_array_equal(theta, batch.theta)
    np.testing.assert_array_equal(res.table()["iae_2"], batch.metrics["iae"][:, 1])
    assert sorted(p.name for p in (tmp_path / "o" / "chunks").iterdir()) == [
        "chunk-00000.parquet", "chunk-00001.parquet", "traj-00000.parquet", "traj-00001.parquet",
    ]  # fmt: skip


def test_sweep_on_a_local_cluster_gives_the_same_table(tmp_path: Path, local_table: dict[str, np.ndarray]) -> None:
    res = run_sweep(EXAMPLE, tmp_path / "dask", local_cluster=True, workers=2, progress=False)
    assert_tables_equal(res.table(), local_table)


def test_a_worker_killed_mid_sweep_loses_no_row(tmp_path: Path) -> None:
    from distributed import Client, LocalCluster

    # slower chunks (h = 1e-4: ~0.1 s a run, 3 runs a chunk) so that the kill lands inside one
    sw = example(overrides={"simulation.h": 1e-4}, chunk_size=3)
    expected = run_sweep(sw, tmp_path / "local", progress=False).table()
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        first_done = threading.Event()
        outcome: dict[str, Any] = {}

        def sweep() -> None:
            try:
                outcome["result"] = run_sweep(
                    sw, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False,
                    on_chunk=lambda c, rows: first_done.set(),
                )  # fmt: skip
            except BaseException as exc:  # reported by the assertion below
                outcome["error"] = exc
                first_done.set()

        thread = threading.Thread(target=sweep)
        thread.start()
        assert first_done.wait(120)
        pids = client.run(os.getpid)
        busy = [addr for addr, keys in client.processing().items() if keys]
        assert busy, "no worker was running a chunk"
        victim = pids[busy[0]]
        os.kill(victim, signal.SIGKILL)
        thread.join(180)
        assert not thread.is_alive()
        assert "error" not in outcome, outcome.get("error")
        assert victim not in client.run(os.getpid).values()  # the nanny replaced the killed process
    table = outcome["result"].table()
    assert table["run"].tolist() == list(range(sw.n_runs))
    assert_tables_equal(table, expected)


def test_resume_after_an_interrupt_recomputes_nothing_and_duplicates_nothing(
    tmp_path: Path, local_table: dict[str, np.ndarray]
) -> None:
    out = tmp_path / "o"
    seen: list[int] = []

    def stop_after_two(chunk: int, rows: int) -> None:
        seen.append(chunk)
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted, match=r"2 of 5 chunks.*--resume") as info:
        run_sweep(EXAMPLE, out, progress=False, on_chunk=stop_after_two)
    assert isinstance(info.value.partial, rkarm.sweep.SweepResult)
    assert info.value.partial.missing_chunks() == [2, 3, 4]
    chunks = out / "chunks"
    files = sorted(p.name for p in chunks.iterdir())
    assert files == ["chunk-00000.parquet", "chunk-00001.parquet"]
    before = {f: ((chunks / f).stat().st_ino, (chunks / f).stat().st_mtime_ns) for f in files}
    (chunks / ".chunk-00002.parquet.dead.tmp").write_bytes(b"half a file from a killed process")
    with pytest.raises(SweepError, match="holds a different sweep"):
        run_sweep(example(chunk_size=4), out, progress=False, resume=True)
    seen.clear()
    res = run_sweep(EXAMPLE, out, progress=False, resume=True, on_chunk=lambda c, rows: seen.append(c))
    assert seen == [2, 3, 4]  # only the missing chunks ran
    assert {f: ((chunks / f).stat().st_ino, (chunks / f).stat().st_mtime_ns) for f in files} == before
    assert sorted(p.name for p in chunks.iterdir()) == [f"chunk-{c:05d}.parquet" for c in range(5)]  # no .tmp
    table = res.table()
    assert table["run"].tolist() == list(range(25))  # no run missing, none twice
    assert_tables_equal(table, local_table)
    # a damaged chunk file is not trusted: resume computes that chunk again
    (chunks / "chunk-00003.parquet").write_bytes(b"not parquet")
    seen.clear()
    run_sweep(EXAMPLE, out, progress=False, resume=True, on_chunk=lambda c, rows: seen.append(c))
    assert seen == [3]
    assert_tables_equal(open_sweep(out).table(), local_table)


def test_summary_and_heatmap_follow_the_table(tmp_path: Path, local_table: dict[str, np.ndarray]) -> None:
    res = run_sweep(EXAMPLE, tmp_path / "o", progress=False)
    t = local_table
    settle = np.max([t[f"settling_time_{j}"] for j in (1, 2, 3)], axis=0)
    torque = np.max([t[f"peak_torque_{j}"] for j in (1, 2, 3)], axis=0)
    ok = np.flatnonzero(np.isfinite(settle) & (torque < 800.0))
    best = ok[np.argsort(settle[ok])][:3]
    text = res.summary(peak_torque_below=800.0, top=3)
    rows = [line for line in text.splitlines() if line.startswith("|") and line.split("|")[1].strip().isdigit()]
    assert [int(r.split("|")[2]) for r in rows] == best.tolist()
    assert f"{len(ok)} of 25 runs" in text
    fig = res.heatmap("settling_time", "controller.kp", "controller.kd")
    shown = np.ma.filled(fig.axes[0].images[0].get_array(), np.nan)
    np.testing.assert_array_equal(shown, settle.reshape(5, 5).T)  # rows kd, columns kp
    one = res.heatmap("peak_torque", "controller.kp", "controller.kd", joint=2)
    np.testing.assert_array_equal(np.asarray(one.axes[0].images[0].get_array()), t["peak_torque_2"].reshape(5, 5).T)
    files = res.write_outputs()
    assert [f.name for f in files] == ["results.parquet", "summary.md", "heatmap.png"]
    assert (tmp_path / "o" / "heatmap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SweepError, match="not recorded"):
        res.summary("steady_state_error")


def test_random_parameters_are_seeded(tmp_path: Path) -> None:
    def draws(seed: int, dist: dict[str, Any]) -> list[float]:
        data = copy.deepcopy(EXAMPLE_DATA)
        data["seed"] = seed
        data["combine"] = "zip"
        del data["summary"]  # its heat map names kd, not swept here
        data["parameter"] = [{"key": "controller.kp", "random": {**dist, "count": 6}, "broadcast": True}]
        return sweep_from_dict(data, where="inline", root=HERE).parameters[0].values

    log = {"distribution": "loguniform", "low": 5.0, "high": 500.0}
    assert draws(1, log) == draws(1, log) and draws(1, log) != draws(2, log)
    assert all(5.0 <= v <= 500.0 for v in draws(3, log))
    assert len(set(draws(3, {"distribution": "normal", "mean": 40.0, "std": 5.0}))) == 6


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


GOOD = """base = "baccouch2024-6.1"
[[parameter]]
key = "controller.kp"
values = [10.0, 20.0]
broadcast = true
"""


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (GOOD + "chunksize = 3\n", r"parameter 1 \(controller.kp\): unknown key 'chunksize'"),
        ("chunksize = 3\n" + GOOD, r"unknown key 'chunksize'; the keys of a sweep file are: base, chunk_size"),
        # the forms of the schema (rkarm._schema), each named with its dotted key
        ("chunk_size = 1.5\n" + GOOD, r"key 'chunk_size' must be an integer, got 1.5"),
        ("record = 3\n" + GOOD, r"key 'record' must be a table"),
        (GOOD.replace("values = [10.0, 20.0]", "grid = {start = 1.0, stop = 2.0}"), r"missing key 'grid.num'"),
        (GOOD.replace("broadcast = true", 'broadcast = "yes"'), r"key 'broadcast' must be true or false"),
        (GOOD + '[summary]\ntop = "x"\n', r"key 'summary.top' must be an integer"),
        (GOOD.replace('base = "baccouch2024-6.1"', "title = 3"), r"key 'title' must be a string"),
        (GOOD.replace("values =", "vals ="), r"parameter 1 \(controller.kp\): unknown key 'vals'"),
        (GOOD.replace("controller.kp", "controller.kq"), r"unknown key 'controller.kq'"),
        (
            GOOD.replace(
                "values = [10.0, 20.0]", 'random = {distribution = "gauss", mean = 1.0, std = 1.0, count = 3}'
            ),
            r"key 'random.distribution' must be one of uniform, loguniform, normal, got 'gauss'",
        ),
        (
            GOOD.replace(
                "values = [10.0, 20.0]", 'random = {distribution = "uniform", low = 1.0, high = 2.0, count = 3}'
            ),
            r"top-level key 'seed'",
        ),
        (
            'combine = "zip"\n'
            + GOOD
            + '[[parameter]]\nkey = "controller.kd"\nvalues = [1.0, 2.0, 3.0]\nbroadcast = true\n',
            r"key 'combine' is \"zip\".*'controller.kp': 2, 'controller.kd': 3",
        ),
        (
            GOOD.replace("controller.kp", "simulation.h").replace("broadcast = true\n", ""),
            r"'simulation.h'.*\[overrides\]",
        ),
        (GOOD.replace("broadcast = true", "joint = 4"), r"key 'joint' must be an integer from 1 to 3"),
        (GOOD.replace("controller.kp", "initial.theta").replace("broadcast = true\n", ""), r"broadcast = true"),
        (GOOD + '[record]\nmetrics = ["settle"]\n', r"key 'record.metrics': unknown metric 'settle'"),
        (GOOD + "[summary]\ntop = 0\n", r"key 'summary.top'"),
        (GOOD.replace("baccouch2024-6.1", "nope.toml"), r"key 'base': 'nope.toml' is neither a file"),
    ],
)
def test_errors_name_the_file_and_the_key(tmp_path: Path, text: str, match: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(SweepError, match=match) as info:
        load_sweep(path)
    assert str(path) in str(info.value)


def test_the_command_line_runs_a_sweep_and_says_where(tmp_path: Path) -> None:
    out = tmp_path / "cli"
    run = subprocess.run(
        [sys.executable, "-m", "rkarm.cli", "sweep", "example-gains", "--out", str(out)],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert str(out / "summary.md") in run.stdout.replace("\n", "")  # rich wraps long paths
    assert "best runs by settling_time" in run.stdout
    assert {"sweep.json", "chunks", "results.parquet", "summary.md", "heatmap.png"} <= {p.name for p in out.iterdir()}
    again = subprocess.run(
        [sys.executable, "-m", "rkarm.cli", "sweep", str(write(tmp_path, GOOD)), "--out", str(out)],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert again.returncode == 2 and "holds a different sweep" in " ".join(again.stdout.split())
