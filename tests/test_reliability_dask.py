"""The distributed path for real: a Dask scheduler and workers as separate processes on 127.0.0.1, the sweep run
by the ``rkarm sweep`` command as a user runs it. A worker killed mid-sweep loses no row; a scheduler killed
mid-sweep stops the sweep with a clear message, keeps the finished chunks, and ``--resume`` finishes the rest
without redoing them; a malformed or unreachable scheduler address fails at once, through the API and the CLI."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rkarm.errors import InvalidArgumentError
from rkarm.sweep import SchedulerError, run_sweep

distributed = pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

HOST = "127.0.0.1"

# The shipped example's 5 x 5 gain grid at h = 1e-4: each run takes about 0.15 s on one thread, so a chunk of two
# runs lasts long enough for the kill to land while chunks are still running, and the 13 chunks stay a few seconds.
SLOW_SWEEP = """
name = "slow-gains"
base = "baccouch2024-6.1"
chunk_size = 2

[overrides]
"simulation.t_span" = [0.0, 10.0]
"simulation.h" = 1e-4
"initial.theta" = [0.0, 1.5707963267948966, 1.5707963267948966]

[[parameter]]
key = "controller.kp"
grid = { start = 20.0, stop = 100.0, num = 5 }
broadcast = true

[[parameter]]
key = "controller.kd"
grid = { start = 5.0, stop = 25.0, num = 5 }
broadcast = true

[record]
metrics = ["settling_time", "peak_torque", "iae"]
"""
N_RUNS, N_CHUNKS = 25, 13


def free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return int(s.getsockname()[1])


def wait_until(condition: Any, timeout: float, what: str, step: float = 0.05) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(step)


def stop(proc: subprocess.Popen[Any]) -> None:
    """SIGKILL a process this test started and reap it."""
    if proc.poll() is None:
        proc.kill()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:  # a zombie the kernel has not reaped: nothing more to do
        pass


class Cluster:
    """A ``dask scheduler`` and ``dask worker`` processes (no nanny: a killed worker stays dead), logs in ``logs``."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.scheduler: subprocess.Popen[Any] | None = None
        self.workers: list[subprocess.Popen[Any]] = []
        self.address = ""

    def _spawn(self, module: str, args: list[str], log: str) -> subprocess.Popen[Any]:
        with open(self.logs / log, "wb") as out:
            return subprocess.Popen(
                [sys.executable, "-m", f"distributed.cli.{module}", *args],
                stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=os.environ.copy(),
            )  # fmt: skip

    def start(self, n_workers: int) -> str:
        info = self.logs / "scheduler.json"
        self.scheduler = self._spawn(
            "dask_scheduler",
            ["--host", HOST, "--port", "0", "--no-dashboard", "--scheduler-file", str(info)],
            "scheduler.log",
        )
        wait_until(lambda: (info.exists() and info.stat().st_size > 0) or self.scheduler.poll() is not None, 60,
                   "the scheduler to write its address")  # fmt: skip
        assert self.scheduler.poll() is None, (self.logs / "scheduler.log").read_text()
        wait_until(lambda: "address" in json.loads(info.read_text() or "{}"), 10, "scheduler.json")
        self.address = json.loads(info.read_text())["address"]
        assert self.address.startswith(f"tcp://{HOST}:")
        for i in range(n_workers):
            args = [self.address, "--nthreads", "1", "--nworkers", "1", "--no-nanny", "--no-dashboard",
                    "--host", HOST, "--name", f"w{i}", "--death-timeout", "30"]  # fmt: skip
            self.workers.append(self._spawn("dask_worker", args, f"worker-{i}.log"))
        if n_workers:
            with distributed.Client(self.address, timeout="30s", set_as_default=False) as client:
                client.wait_for_workers(n_workers, timeout=60)
        return self.address

    def worker_pids(self) -> dict[str, int]:
        """The worker processes the scheduler knows, by address."""
        with distributed.Client(self.address, timeout="30s", set_as_default=False) as client:
            return {addr: int(pid) for addr, pid in client.run(os.getpid).items()}

    def busy_worker_pids(self) -> list[int]:
        """The processes of the workers running (or holding) a task."""
        with distributed.Client(self.address, timeout="30s", set_as_default=False) as client:
            pids = client.run(os.getpid)
            return [int(pids[addr]) for addr, keys in client.processing().items() if keys]

    def close(self) -> None:
        for proc in self.workers:
            stop(proc)
        if self.scheduler is not None:
            stop(self.scheduler)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    logs = tmp_path / "logs"
    logs.mkdir()
    c = Cluster(logs)
    try:
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def slow_sweep(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, np.ndarray]]:
    """The sweep file and its table run on the local cores (the reference)."""
    root = tmp_path_factory.mktemp("slow")
    path = root / "slow-gains.toml"
    path.write_text(SLOW_SWEEP)
    res = run_sweep(path, root / "local", progress=False)
    assert res.sweep.n_runs == N_RUNS and res.sweep.n_chunks == N_CHUNKS
    return path, res.table()


def rkarm_sweep(*args: str) -> list[str]:
    return [sys.executable, "-m", "rkarm.cli", "sweep", *args]


def start_rkarm_sweep(args: list[str], log: Path) -> subprocess.Popen[Any]:
    with open(log, "wb") as out:
        return subprocess.Popen(rkarm_sweep(*args), stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def chunk_files(out: Path) -> list[Path]:
    return sorted((out / "chunks").glob("chunk-*.parquet"))


def squeezed(text: str) -> str:
    """Without white space: rich wraps the CLI's one-line messages at 80 columns when not on a terminal, even
    inside a long path."""
    return "".join(text.split())


def says(output: str, message: str) -> bool:
    return squeezed(message) in squeezed(output)


def assert_same_table(got: dict[str, np.ndarray], expected: dict[str, np.ndarray]) -> None:
    """Every run exactly once, every column equal bit for bit (NaN where the reference has NaN): the runs are
    deterministic and the table holds no timing column."""
    assert got["run"].tolist() == list(range(N_RUNS))
    assert list(got) == list(expected)
    for k in expected:
        np.testing.assert_array_equal(got[k], expected[k], err_msg=k)


def read_results(out: Path) -> dict[str, np.ndarray]:
    t = pq.read_table(out / "results.parquet")
    return {name: np.asarray(t.column(name).to_numpy(zero_copy_only=False)) for name in t.column_names}


def sweep_on_the_cluster(tmp_path: Path, cluster: Cluster, path: Path) -> tuple[str, Path, subprocess.Popen[Any]]:
    """A scheduler and two workers, and `rkarm sweep --scheduler` on them writing to tmp_path/dask (its log in
    tmp_path/sweep.log): (the address, the out dir, the sweep's process)."""
    address = cluster.start(n_workers=2)
    out = tmp_path / "dask"
    return (
        address,
        out,
        start_rkarm_sweep([str(path), "--scheduler", address, "--out", str(out)], tmp_path / "sweep.log"),
    )


def wait_for_two_chunks(out: Path, sweep: subprocess.Popen[Any]) -> None:
    wait_until(lambda: len(chunk_files(out)) >= 2 or sweep.poll() is not None, 60, "two chunks to finish")


def test_a_worker_process_killed_mid_sweep_loses_no_row(
    tmp_path: Path, cluster: Cluster, slow_sweep: tuple[Path, dict[str, np.ndarray]]
) -> None:
    path, expected = slow_sweep
    address, out, sweep = sweep_on_the_cluster(tmp_path, cluster, path)
    try:
        wait_for_two_chunks(out, sweep)
        busy = cluster.busy_worker_pids()
        done_at_kill = len(chunk_files(out))
        assert sweep.poll() is None, (tmp_path / "sweep.log").read_text()
        assert busy, "no worker was running a chunk"
        assert done_at_kill < N_CHUNKS
        victim_pid = busy[0]
        victim = next(p for p in cluster.workers if p.pid == victim_pid)
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=10)
        assert sweep.wait(timeout=120) == 0, (tmp_path / "sweep.log").read_text()
    finally:
        stop(sweep)
    log = (tmp_path / "sweep.log").read_text()
    assert says(log, f"on {address}") and says(log, "wrote the sweep to"), log
    assert victim_pid not in cluster.worker_pids().values()  # it stayed dead: the other worker finished the sweep
    assert_same_table(read_results(out), expected)


def test_a_scheduler_killed_mid_sweep_keeps_the_finished_chunks_and_resume_redoes_none(
    tmp_path: Path, cluster: Cluster, slow_sweep: tuple[Path, dict[str, np.ndarray]]
) -> None:
    path, expected = slow_sweep
    address, out, sweep = sweep_on_the_cluster(tmp_path, cluster, path)
    log = tmp_path / "sweep.log"
    try:
        wait_for_two_chunks(out, sweep)
        assert sweep.poll() is None, log.read_text()
        assert cluster.scheduler is not None
        cluster.scheduler.send_signal(signal.SIGKILL)
        returncode = sweep.wait(timeout=60)
    finally:
        stop(sweep)
    text = log.read_text()
    assert returncode == 2, text
    assert says(text, f"error: sweep 'slow-gains' stopped: lost the connection to the Dask scheduler at {address}")
    assert says(text, f"chunks are kept in {out / 'chunks'}")
    assert says(text, f"rkarm sweep {path} --out {out} --scheduler {address} --resume"), text
    assert "Traceback" not in text
    for worker in cluster.workers:  # a worker busy when the scheduler died may still write its chunk: stop them
        stop(worker)
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in chunk_files(out)}
    assert 2 <= len(kept) < N_CHUNKS  # the finished chunks stay, the sweep is not complete
    resumed = subprocess.run(
        rkarm_sweep(str(path), "--out", str(out), "--resume"), capture_output=True, text=True, timeout=120
    )
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in chunk_files(out)}
    assert len(after) == N_CHUNKS
    assert {name: after[name] for name in kept} == kept  # not one finished chunk was written again
    assert_same_table(read_results(out), expected)


MALFORMED = [
    ("not a url", "it contains white space"),
    ("", "it is empty"),
    ("tcp://", "no host and port"),
    ("tcp://127.0.0.1:notaport", "the port 'notaport' is not a number from 1 to 65535"),
    ("tcp://127.0.0.1", "no port after the host '127.0.0.1'"),
    ("http://127.0.0.1:8786", "unknown scheme 'http://'"),
]


@pytest.mark.parametrize(("address", "why"), MALFORMED)
def test_a_malformed_scheduler_address_is_refused_before_anything_runs(tmp_path: Path, address: str, why: str) -> None:
    out = tmp_path / "out"
    with pytest.raises(InvalidArgumentError, match="give it as tcp://HOST:PORT") as info:
        run_sweep("example-gains", out, scheduler=address, progress=False)
    assert f"scheduler address {address!r} is malformed: {why}" in str(info.value)
    assert not out.exists()  # refused before the out dir was touched
    cli = subprocess.run(rkarm_sweep("example-gains", "--scheduler", address, "--out", str(out)),
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert cli.returncode == 2, cli.stdout + cli.stderr
    assert says(cli.stdout, f"error: scheduler address {address!r} is malformed: {why}"), cli.stdout
    assert "Traceback" not in cli.stdout + cli.stderr


@pytest.mark.parametrize("scheduler", [8786, b"tcp://127.0.0.1:8786", ("127.0.0.1", 8786)])
def test_a_scheduler_that_is_neither_an_address_nor_a_client_is_refused(tmp_path: Path, scheduler: Any) -> None:
    with pytest.raises(InvalidArgumentError, match=r"scheduler must be an address .* or a distributed\.Client, got"):
        run_sweep("example-gains", tmp_path / "out", scheduler=scheduler, progress=False)
    assert not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_fails_after_the_connect_timeout(tmp_path: Path) -> None:
    address = f"tcp://{HOST}:{free_port()}"  # nothing listens there
    with pytest.raises(SchedulerError, match="Check the address") as info:
        run_sweep("example-gains", tmp_path / "api", scheduler=address, connect_timeout=1.0, progress=False)
    assert f"cannot reach the Dask scheduler at {address} within 1 s" in str(info.value)
    cli = subprocess.run(rkarm_sweep("example-gains", "--scheduler", address, "--out", str(tmp_path / "cli")),
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert cli.returncode == 2, cli.stdout + cli.stderr
    # the default timeout, DEFAULT_CONNECT_TIMEOUT
    assert says(cli.stdout, f"error: cannot reach the Dask scheduler at {address} within 5 s"), cli.stdout
    assert "RKARM_DASK_TIMEOUT" in cli.stdout and "Traceback" not in cli.stdout + cli.stderr


def test_a_port_that_accepts_but_never_answers_fails_after_the_timeout(tmp_path: Path) -> None:
    # distributed's Client alone would wait forever for the handshake on such a port
    with socket.socket() as silent:
        silent.bind((HOST, 0))
        silent.listen(8)
        address = f"tcp://{HOST}:{silent.getsockname()[1]}"
        env = {**os.environ, "RKARM_DASK_TIMEOUT": "1.5"}
        cli = subprocess.run(rkarm_sweep("example-gains", "--scheduler", address, "--out", str(tmp_path / "cli")),
                             capture_output=True, text=True, timeout=60, env=env)  # fmt: skip
    assert cli.returncode == 2, cli.stdout + cli.stderr
    assert says(cli.stdout, f"error: cannot reach the Dask scheduler at {address} within 1.5 s (timed out)"), cli.stdout


@pytest.mark.parametrize("value", ["0", "-1", "soon", "nan"])
def test_a_bad_connect_timeout_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv("RKARM_DASK_TIMEOUT", value)
    with pytest.raises(InvalidArgumentError, match=f"RKARM_DASK_TIMEOUT must be a number of seconds > 0.*{value!r}"):
        run_sweep("example-gains", tmp_path / "out", scheduler=f"tcp://{HOST}:8786", progress=False)


@pytest.mark.parametrize("value", [0, -2.0, float("inf"), "5", True])
def test_a_bad_connect_timeout_argument_is_refused(tmp_path: Path, value: Any) -> None:
    with pytest.raises(InvalidArgumentError, match=r"connect_timeout must be a number of seconds > 0"):
        run_sweep("example-gains", tmp_path / "out", scheduler=f"tcp://{HOST}:8786", connect_timeout=value)
    assert not (tmp_path / "out").exists()


def test_a_scheduler_without_workers_is_named(tmp_path: Path, cluster: Cluster) -> None:
    address = cluster.start(n_workers=0)
    with pytest.raises(SchedulerError, match="has no workers") as info:
        run_sweep("example-gains", tmp_path / "out", scheduler=address, connect_timeout=1.0, progress=False)
    assert f"dask worker {address}" in str(info.value)
