"""A sweep's chunks: the job of one chunk (picklable, for Dask workers), running it, the Parquet files with their
atomic renames, and which chunks are done (resume)."""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..batch import simulate_batch
from ..ensemble import solve_ivp_batch
from ..scenarios import Scenario, SystemScenario
from .spec import FORMAT, Sweep, SweepError, _compose, _require_pyarrow

if TYPE_CHECKING:
    pass


@dataclass(frozen=True)
class _ChunkJob:
    """Everything a worker needs for one chunk (picklable: it travels to Dask workers)."""

    chunk: int
    runs: tuple[int, int]
    base: Scenario | SystemScenario
    overrides: list[dict[str, Any]]
    columns: list[tuple[str, list[Any]]]
    metrics: tuple[str, ...]
    t_eval: list[float] | None
    threads: int
    digest: str
    directory: str


def _chunk_path(directory: Path, chunk: int) -> Path:
    return directory / f"chunk-{chunk:05d}.parquet"


def _traj_path(directory: Path, chunk: int) -> Path:
    return directory / f"traj-{chunk:05d}.parquet"


def _write_atomic(table: Any, path: Path) -> None:
    """Write a Parquet file under a temporary name in the same directory, flush it to disk, then rename it
    (``os.replace`` is atomic): a reader, or a resumed sweep, sees the whole file or none."""
    pq = _require_pyarrow().parquet
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def _parameter_columns(job: _ChunkJob) -> dict[str, Any]:
    """``run`` and the swept values of the chunk's runs (a list-valued parameter as ``key[i]``)."""
    start, stop = job.runs
    cols: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    for label, values in job.columns:
        if isinstance(values[0], list):
            arr = np.asarray(values, dtype=np.float64)
            for i in range(arr.shape[1]):
                cols[f"{label}[{i}]"] = arr[:, i]
        else:
            cols[label] = np.asarray(values)
    return cols


def _run_chunk(job: _ChunkJob) -> int:
    """Run one chunk and write its files; returns the number of rows. Runs in a Dask worker or locally."""
    if isinstance(job.base, SystemScenario):
        cols, traj = _system_chunk(job, job.base)
    else:
        cols, traj = _chain_chunk(job, job.base)
    pa = _require_pyarrow()
    meta = {"rkarm.sweep": job.digest, "rkarm.chunk": str(job.chunk)}
    directory = Path(job.directory)
    if traj is not None:
        _write_atomic(pa.table(traj).replace_schema_metadata(meta), _traj_path(directory, job.chunk))
    _write_atomic(pa.table(cols).replace_schema_metadata(meta), _chunk_path(directory, job.chunk))
    return job.runs[1] - job.runs[0]


def _trajectory_columns(job: _ChunkJob, prefix: str, states: Any) -> dict[str, Any]:
    """The rows of a trajectory file: ``run``, ``t`` and ``<prefix>_i``; ``states`` is (runs, m, n)."""
    start, stop = job.runs
    assert job.t_eval is not None
    m = len(job.t_eval)
    traj: dict[str, Any] = {
        "run": np.repeat(np.arange(start, stop, dtype=np.int64), m),
        "t": np.tile(np.asarray(job.t_eval), stop - start),
    }
    for i in range(states.shape[2]):
        traj[f"{prefix}_{i + 1}"] = states[:, :, i].reshape(-1)
    return traj


def _system_chunk(job: _ChunkJob, base: SystemScenario) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """A chunk of a system's sweep: its runs as one :func:`rkarm.solve_ivp_batch` (each run's system and
    initial state from its overrides; a compiled function is compiled once)."""
    runs = [base.with_overrides(o) for o in job.overrides]
    res = solve_ivp_batch(
        [sc.system for sc in runs], base.t_span, np.array([sc.y0 for sc in runs]), method=base.method,
        t_eval=job.t_eval, threads=job.threads or None, **base.solver_options(),
    )  # fmt: skip
    cols = _parameter_columns(job)
    for i in range(base.n):
        cols[f"y_end_{i + 1}"] = res.y_end[:, i]
    cols["t_end"] = res.t_end
    cols["status"] = res.status.astype(np.int32)
    cols["nfev"] = res.nfev.astype(np.int64)
    cols["nsteps"] = res.nsteps.astype(np.int64)
    cols["message"] = res.message
    traj = None
    if job.t_eval is not None and res.y is not None:
        traj = _trajectory_columns(job, "y", np.swapaxes(res.y, 1, 2))
    return cols, traj


def _chain_chunk(job: _ChunkJob, base: Scenario) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """A chunk of an arm's sweep: one :func:`rkarm.simulate_batch` over its overrides."""
    res = simulate_batch(base, job.overrides, t_eval=job.t_eval, threads=job.threads or None)
    n = res.n
    cols = _parameter_columns(job)
    for name in job.metrics:
        for i in range(n):
            cols[f"{name}_{i + 1}"] = res.metrics[name][:, i]
    for i in range(n):
        cols[f"final_theta_{i + 1}"] = res.final_theta[:, i]
    cols["status"] = res.status.astype(np.int32)
    cols["nsteps"] = res.nsteps.astype(np.int64)
    cols["message"] = res.message
    traj = None
    if job.t_eval is not None and res.theta is not None:
        traj = _trajectory_columns(job, "theta", res.theta)
    return cols, traj


def _chunk_ok(sweep: Sweep, directory: Path, chunk: int) -> bool:
    """Whether a chunk's files exist and hold this sweep's rows of this chunk."""
    pq = _require_pyarrow().parquet
    files = [_chunk_path(directory, chunk)] + ([_traj_path(directory, chunk)] if sweep.t_eval is not None else [])
    runs = sweep.chunk_runs(chunk)
    for i, path in enumerate(files):
        if not path.exists():
            return False
        try:
            meta = pq.read_metadata(path)
            digest = (meta.metadata or {}).get(b"rkarm.sweep", b"").decode()
            rows = len(runs) * (1 if i == 0 else len(sweep.t_eval or []))
            if digest != sweep.digest or meta.num_rows != rows:
                return False
            if i == 0:
                got = pq.read_table(path, columns=["run"]).column("run").to_numpy()
                if not np.array_equal(got, np.arange(runs.start, runs.stop)):
                    return False
        except (OSError, ValueError, KeyError):
            return False
    return True


def _prepare(sweep: Sweep, out: Path, resume: bool) -> None:
    """Check the output directory against the sweep (``sweep.json``), record the sweep, clear stale files."""
    info_path = out / "sweep.json"
    chunks = out / "chunks"
    if info_path.exists():
        try:
            info = json.loads(info_path.read_text())
            old = str(info["digest"])
        except (ValueError, KeyError, TypeError):
            raise SweepError(
                f"{info_path}: not a sweep record (sweep.json); remove {out} or choose another out dir"
            ) from None
        if old != sweep.digest:
            raise SweepError(
                f"{out} holds a different sweep ({info.get('name')!r}, {old[:12]} from {info.get('source')}); this "
                f"one ({sweep.name!r} from {sweep.where}) is {sweep.digest[:12]}. Choose another out dir (--out) "
                "or remove that one"
            )
    elif out.exists() and any(out.iterdir()):
        raise SweepError(f"{out} is not empty and holds no sweep.json: choose another out dir (--out) or empty it")
    chunks.mkdir(parents=True, exist_ok=True)
    for stale in chunks.glob(".*.tmp"):  # left by a process killed while writing
        stale.unlink(missing_ok=True)
    if not resume:
        for old_file in itertools.chain(chunks.glob("chunk-*.parquet"), chunks.glob("traj-*.parquet")):
            old_file.unlink()
    record = {
        "format": FORMAT,
        "name": sweep.name,
        "title": sweep.title,
        "source": sweep.where,
        "digest": sweep.digest,
        "rkarm_version": __version__,
        "n_runs": sweep.n_runs,
        "n_chunks": sweep.n_chunks,
        "parameters": sweep.labels,
        "summary": sweep.summary,
        "spec": sweep.canonical(),
    }
    tmp = info_path.with_name(f".sweep.json.{uuid.uuid4().hex}.tmp")
    tmp.write_text(json.dumps(record, indent=1, allow_nan=True) + "\n")
    os.replace(tmp, info_path)


def _job(sweep: Sweep, chunk: int, threads: int, directory: Path) -> _ChunkJob:
    runs = sweep.chunk_runs(chunk)
    combos = [sweep.combination(r) for r in runs]
    overrides = [_compose(sweep.base, sweep.parameters, c) for c in combos]
    columns = [(p.label, [c[k] for c in combos]) for k, p in enumerate(sweep.parameters)]
    return _ChunkJob(
        chunk, (runs.start, runs.stop), sweep.base, overrides, columns, sweep.metrics, sweep.t_eval, threads,
        sweep.digest, str(directory),
    )  # fmt: skip
