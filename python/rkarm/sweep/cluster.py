"""Running chunks on a Dask cluster: the scheduler address checked and probed before connecting, the
connection timeout, the futures, and the errors when the scheduler is lost."""

from __future__ import annotations

import contextlib
import math
import os
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._schema import is_number
from ..errors import RkarmError
from .chunks import _chunk_path, _job, _run_chunk
from .result import SweepResult
from .spec import Sweep, SweepError

if TYPE_CHECKING:
    pass


#: Seconds to wait for a Dask scheduler to answer when ``connect_timeout`` is not given and ``$RKARM_DASK_TIMEOUT``
#: is not set. Short, so that a wrong address fails at once; raise it for a scheduler behind a slow network.
DEFAULT_CONNECT_TIMEOUT = 5.0

# the schemes distributed connects to (distributed.comm.registry); bare HOST:PORT means tcp, as for distributed
_SCHEDULER_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss", "inproc")
_SCHEDULER_EXAMPLE = "tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786 (the address `dask scheduler` prints)"


class SchedulerError(RkarmError, ConnectionError):
    """The Dask scheduler does not answer, has no workers, or was lost mid-sweep: the message names the address
    and what to do. ``partial`` is the :class:`SweepResult` of the chunks kept when the sweep had started."""

    def __init__(self, message: str, partial: SweepResult | None = None) -> None:
        super().__init__(message)
        self.partial = partial


def _check_scheduler(scheduler: Any) -> None:
    """A scheduler is an address (checked by :func:`_check_scheduler_address`) or a ``distributed.Client``."""
    from ..errors import InvalidArgumentError

    if isinstance(scheduler, str):
        _check_scheduler_address(scheduler)
    elif not (callable(getattr(scheduler, "submit", None)) and hasattr(scheduler, "nthreads")):
        raise InvalidArgumentError(
            f"scheduler must be an address ({_SCHEDULER_EXAMPLE}) or a distributed.Client, got {scheduler!r}"
        )


def _check_scheduler_address(address: str) -> None:
    """Raise InvalidArgumentError unless ``address`` has the form distributed connects to: ``[SCHEME://]HOST:PORT``
    (``inproc://NAME`` for a scheduler in this process)."""
    from ..errors import InvalidArgumentError

    def bad(why: str) -> InvalidArgumentError:
        return InvalidArgumentError(
            f"scheduler address {address!r} is malformed: {why}; give it as {_SCHEDULER_EXAMPLE}"
        )

    if not address:
        raise bad("it is empty")
    if any(ch.isspace() for ch in address):
        raise bad("it contains white space")
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in _SCHEDULER_SCHEMES:
        raise bad(f"unknown scheme {scheme + '://'!r} (the schemes are {', '.join(_SCHEDULER_SCHEMES)})")
    if scheme == "inproc":
        if not rest:
            raise bad("no name after inproc://")
        return
    host, colon, port = rest.rpartition(":")
    if not colon:
        raise bad(f"no port after the host {rest!r}" if rest else "no host and port")
    if host.startswith("[") and host.endswith("]"):  # an IPv6 address
        ok_host = len(host) > 2 and all(ch in "0123456789abcdefABCDEF:." for ch in host[1:-1])
    else:
        ok_host = bool(host) and all(ch.isalnum() or ch in ".-_" for ch in host)
    if not ok_host:
        raise bad(f"{host!r} is not a host name or IP address" if host else "no host before the port")
    if not (port.isdigit() and 1 <= int(port) <= 65535):
        raise bad(f"the port {port!r} is not a number from 1 to 65535")


def _dask_connect_timeout(value: float | None) -> float:
    """The connect timeout in seconds: the argument, else ``$RKARM_DASK_TIMEOUT``, else the default."""
    from ..errors import InvalidArgumentError

    where = "connect_timeout"
    if value is None:
        env = os.environ.get("RKARM_DASK_TIMEOUT")
        if env is None:
            return DEFAULT_CONNECT_TIMEOUT
        where = "RKARM_DASK_TIMEOUT"
        try:
            value = float(env)
        except ValueError:
            value = math.nan
    if not (is_number(value) and math.isfinite(value) and value > 0):
        shown = os.environ.get("RKARM_DASK_TIMEOUT") if where == "RKARM_DASK_TIMEOUT" else value
        raise InvalidArgumentError(f"{where} must be a number of seconds > 0 (e.g. 5), got {shown!r}")
    return float(value)


def _probe_scheduler(address: str, timeout: float) -> None:
    """Connect to the scheduler and complete distributed's handshake within ``timeout``, or raise SchedulerError.
    ``Client`` alone would wait forever on a port that accepts connections but never answers (its handshake read
    has no timeout), so the probe runs under its own deadline, in a thread (the caller may be inside an event
    loop, as in Jupyter)."""
    import asyncio
    import threading

    import distributed

    dd: Any = distributed  # untyped; imports distributed.comm and distributed.security

    async def probe() -> None:
        args = dd.security.Security().get_connection_args("client")
        comm = await asyncio.wait_for(dd.comm.connect(address, timeout=timeout, **args), timeout)
        await comm.close()

    failure: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(probe())
        except BaseException as exc:  # reported to the caller's thread below
            failure.append(exc)

    thread = threading.Thread(target=target, name="rkarm-probe-scheduler", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if thread.is_alive() or failure:
        why = "no answer" if thread.is_alive() else _describe(failure[0])
        raise SchedulerError(
            f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({why}). Check the address (the one "
            f"`dask scheduler` prints) and that the scheduler runs and is reachable from here; a slow network needs "
            f"a longer timeout (RKARM_DASK_TIMEOUT=30 or run_sweep(..., connect_timeout=30))"
        )


def _describe(exc: BaseException) -> str:
    if isinstance(exc, TimeoutError):
        return "timed out"
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1]}" if text else type(exc).__name__


def _connect(stack: contextlib.ExitStack, address: str, timeout: float) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, closed by ``stack``; SchedulerError if it does not
    answer within ``timeout`` or has no worker."""
    import distributed

    dd: Any = distributed
    _probe_scheduler(address, timeout)
    try:
        client = dd.Client(address, set_as_default=False, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"cannot connect to the Dask scheduler at {address}: {_describe(exc)}") from None
    stack.callback(_close_client, client)
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise SchedulerError(
            f"the Dask scheduler at {address} has no workers (waited {timeout:g} s): start some with "
            f"`dask worker {address}` on machines that see the out dir, then run the sweep again"
        ) from None
    return client


def _close_client(client: Any) -> None:
    """Close a client; if it lost its scheduler, without the traceback distributed logs when the close cancels the
    client's attempts to reconnect (the sweep's own error already says what happened)."""
    if client.status == "running":
        client.close()
        return
    import logging

    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        client.close()
    finally:
        log.setLevel(level)


def _run_dask(
    sweep: Sweep,
    todo: list[int],
    directory: Path,
    scheduler: str | Any | None,
    local_cluster: bool,
    workers: int | None,
    finished: Callable[[int, int], None],
    timeout: float = DEFAULT_CONNECT_TIMEOUT,
) -> None:
    """Chunks as Dask tasks: at most twice as many in flight as the cluster has threads; each task writes its
    chunk; a task whose worker dies is run again by the scheduler, one that raises is retried twice. Losing the
    scheduler stops the sweep with SchedulerError; the chunks already written stay for a resume."""
    try:
        import distributed
    except ImportError:
        raise ImportError("Dask sweeps need distributed: pip install 'rkarm[sweep]'") from None
    from concurrent.futures import CancelledError

    dd: Any = distributed  # its annotations are partial; the calls below are checked by the tests
    Client, LocalCluster, as_completed = dd.Client, dd.LocalCluster, dd.as_completed
    with contextlib.ExitStack() as stack:
        if local_cluster:
            cluster = stack.enter_context(
                LocalCluster(n_workers=workers or 2, threads_per_worker=1, processes=True, dashboard_address=None)
            )
            client = stack.enter_context(Client(cluster, set_as_default=False))
        elif isinstance(scheduler, str):
            client = _connect(stack, scheduler, timeout)
        else:
            client = scheduler
        address = str(client.scheduler.address) if client.scheduler is not None else str(scheduler)
        threads = sum(client.nthreads().values())
        window = max(4, 2 * threads)
        token = uuid.uuid4().hex[:8]
        pending: Iterator[int] = iter(todo)
        chunk_of: dict[str, int] = {}

        def submit() -> Any:
            c = next(pending, None)
            if c is None:
                return None
            job = _job(sweep, c, 1, directory)
            fut = client.submit(_run_chunk, job, key=f"rkarm-sweep-{token}-chunk-{c:05d}", pure=False, retries=2)
            chunk_of[fut.key] = c
            return fut

        queue = as_completed([f for f in (submit() for _ in range(window)) if f is not None], loop=client.loop)
        try:
            for fut in queue:
                c = chunk_of[fut.key]
                try:
                    rows = int(fut.result())
                except CancelledError as exc:
                    raise _cancelled(sweep, directory, address, c, exc) from None
                except OSError as exc:
                    # distributed's CommClosedError (an OSError): the result could not be gathered because the
                    # connection to the scheduler is gone, which (depending on timing) comes instead of the
                    # cancellation of every task
                    raise _cancelled(sweep, directory, address, c, exc, lost=True) from None
                except Exception as exc:
                    raise SweepError(
                        f"chunk {c} (runs {sweep.chunk_runs(c).start}-{sweep.chunk_runs(c).stop - 1}) failed: {exc!r}"
                    ) from exc
                fut.release()  # done: the scheduler need not keep (or recompute, if its worker dies) the count
                if not _chunk_path(directory, c).exists():
                    raise SweepError(
                        f"a worker wrote {_chunk_path(directory, c)}, but it is not visible here: the out dir must "
                        "be on a filesystem shared by every worker, at the same path"
                    )
                finished(c, rows)
                nxt = submit()
                if nxt is not None:
                    queue.add(nxt)
        except BaseException:
            if client.status == "running":  # a lost scheduler has nothing left to cancel
                with contextlib.suppress(Exception):
                    client.cancel([f for f in queue.futures if not f.done()], force=True)
            raise


def _cancelled(
    sweep: Sweep, directory: Path, address: str, chunk: int, exc: BaseException, *, lost: bool = False
) -> SchedulerError:
    """The error for a chunk whose task was cancelled or whose result could not be gathered: mostly because the
    connection to the scheduler was lost (the scheduler died or the network failed), which cancels every task
    of the sweep."""
    have = sum(_chunk_path(directory, c).exists() for c in range(sweep.n_chunks))
    out = directory.parent
    reason = getattr(exc, "reason", "")
    what = (
        f"lost the connection to the Dask scheduler at {address}"
        if lost or reason == "scheduler-connection-lost"
        else f"the task of chunk {chunk} was cancelled on the Dask scheduler at {address} ({reason or exc!r})"
    )
    return SchedulerError(
        f"sweep {sweep.name!r} stopped: {what}. {have} of {sweep.n_chunks} chunks are kept in {directory}; start "
        f"the scheduler and workers again and finish with: rkarm sweep {sweep.where} --out {out} --scheduler "
        f"{address} --resume (or leave out --scheduler to finish on the local cores)",
        SweepResult(sweep, out),
    )
