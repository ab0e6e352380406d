""":func:`run_sweep`: a sweep in chunks on the local cores or on a Dask cluster, with a progress bar and resume."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._schema import is_integer
from ..errors import Interrupted
from .chunks import _chunk_ok, _chunk_path, _job, _prepare, _run_chunk
from .cluster import _check_scheduler, _dask_connect_timeout, _run_dask
from .result import SweepResult
from .spec import Sweep, SweepError, _require_pyarrow, load_sweep

if TYPE_CHECKING:
    pass


class _Progress:
    """A rich progress bar of runs with runs/s and the time left (or nothing)."""

    def __init__(self, enabled: bool, total: int, done: int) -> None:
        self.enabled, self.total, self.done, self.start_done = enabled, total, done, done
        self.start = time.perf_counter()
        self.bar: Any = None

    def __enter__(self) -> _Progress:
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

            columns = (TextColumn("runs"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[rate]}"),
                       TimeRemainingColumn())  # fmt: skip
            self.bar = Progress(*columns)
            self.bar.__enter__()
            self.task = self.bar.add_task("sweep", total=self.total, completed=self.done, rate="")
        return self

    def advance(self, rows: int) -> None:
        self.done += rows
        if self.bar is not None:
            rate = (self.done - self.start_done) / max(time.perf_counter() - self.start, 1e-9)
            self.bar.update(self.task, completed=self.done, rate=f"{rate:.0f} runs/s")

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.__exit__(None, None, None)


def run_sweep(
    path_or_spec: str | Path | Sweep,
    out_dir: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    local_cluster: bool = False,
    resume: bool = False,
    progress: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    connect_timeout: float | None = None,
) -> SweepResult:
    """Run a sweep, chunk by chunk, into ``out_dir``.

    Parameters
    ----------
    path_or_spec : path or Sweep
        A sweep file, a shipped sweep's name, or a :class:`Sweep` (:func:`load_sweep`, :func:`sweep_from_dict`).
    out_dir : path
        Receives ``sweep.json`` and ``chunks/chunk-00000.parquet`` ... (and ``chunks/traj-*.parquet`` with
        ``record.t_eval``). Must be empty, absent, or hold this same sweep.
    workers : int, optional
        Local mode: the threads of each chunk (default all cores). With ``local_cluster``: the worker processes
        (default 2).
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster (``"tcp://host:8786"``, or a connected client): one task per chunk, each written
        by its worker, so ``out_dir`` must be on a filesystem every worker sees at the same path.
    local_cluster : bool
        Start a ``distributed.LocalCluster`` of ``workers`` single-threaded processes for this sweep.
    resume : bool
        Keep the chunks already written by an earlier run of this sweep (each checked: its sweep hash, its rows)
        and run only the others. Without it every chunk is computed again.
    progress : bool
        Show a progress bar (runs, runs/s, time left), updated as chunks finish.
    on_chunk : callable(chunk, rows), optional
        Called in this process after each chunk has been written.
    connect_timeout : float, optional
        Seconds to wait for the scheduler to answer (default ``$RKARM_DASK_TIMEOUT``, else
        :data:`DEFAULT_CONNECT_TIMEOUT`), and for it to have a worker.

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepError
        A bad sweep file, an out dir holding another sweep, a chunk that failed on every retry.
    rkarm.errors.InvalidArgumentError
        A malformed scheduler address or connect timeout (checked before anything is written).
    SchedulerError
        The scheduler does not answer within the timeout, has no workers, or was lost mid-sweep (the finished
        chunks stay; ``.partial`` is the :class:`SweepResult` and the message says how to resume).
    rkarm.errors.Interrupted
        On Ctrl-C (or a ``KeyboardInterrupt`` from ``on_chunk``): no new chunk is started, the finished chunks
        stay; ``.partial`` is the :class:`SweepResult` and the message says how to resume.
    """
    sweep = path_or_spec if isinstance(path_or_spec, Sweep) else load_sweep(path_or_spec)
    if scheduler is not None and local_cluster:
        raise SweepError("run_sweep: give a scheduler address or local_cluster=True, not both")
    if scheduler is not None and workers is not None:
        raise SweepError("run_sweep: workers applies to local runs and local clusters; a scheduler has its workers")
    if workers is not None and (not is_integer(workers) or workers < 1):
        raise SweepError(f"run_sweep: workers must be an integer >= 1, got {workers!r}")
    _require_pyarrow()
    timeout = _dask_connect_timeout(connect_timeout) if scheduler is not None or connect_timeout is not None else 0.0
    if scheduler is not None:
        _check_scheduler(scheduler)
    out = Path(out_dir)
    _prepare(sweep, out, resume)
    chunks_dir = out / "chunks"
    todo = [c for c in range(sweep.n_chunks) if not (resume and _chunk_ok(sweep, chunks_dir, c))]
    done_rows = sweep.n_runs - sum(len(sweep.chunk_runs(c)) for c in todo)
    result = SweepResult(sweep, out)
    try:
        with _Progress(progress, sweep.n_runs, done_rows) as bar:

            def finished(chunk: int, rows: int) -> None:
                bar.advance(rows)
                if on_chunk is not None:
                    on_chunk(chunk, rows)

            if scheduler is None and not local_cluster:
                for c in todo:
                    finished(c, _run_chunk(_job(sweep, c, workers or 0, chunks_dir)))
            else:
                _run_dask(sweep, todo, chunks_dir, scheduler, local_cluster, workers, finished, timeout)
    except KeyboardInterrupt:
        have = sum(_chunk_path(chunks_dir, c).exists() for c in range(sweep.n_chunks))
        raise Interrupted(
            f"sweep {sweep.name!r} interrupted: {have} of {sweep.n_chunks} chunks are in {chunks_dir}; "
            f"run it again with resume (rkarm sweep {sweep.where} --out {out} --resume) to finish it",
            result,
        ) from None
    for stale in chunks_dir.glob(".*.tmp"):
        stale.unlink(missing_ok=True)
    return result
