"""Parameter sweeps: a TOML sweep file varies a base scenario over grids, lists or seeded random draws;
:func:`run_sweep` runs it in chunks on the local cores or on a Dask cluster, each chunk written to its own
Parquet file with an atomic rename, so an interrupted sweep resumes where it stopped.

>>> import rkarm.sweep
>>> sw = rkarm.sweep.load_sweep(rkarm.sweep.HERE / "example-gains.toml")
>>> sw.n_runs, sw.n_chunks, sw.labels
(25, 5, ['controller.kp', 'controller.kd'])

The format, the modes, resume and fault tolerance are described in ``docs/sweeps.md``.
"""

from .cluster import DEFAULT_CONNECT_TIMEOUT, SchedulerError
from .result import SweepResult, open_sweep
from .run import run_sweep
from .spec import HERE, MAX_RUNS, Parameter, Sweep, SweepError, load_sweep, sweep_from_dict

__all__ = [
    "DEFAULT_CONNECT_TIMEOUT",
    "HERE",
    "MAX_RUNS",
    "Parameter",
    "SchedulerError",
    "Sweep",
    "SweepError",
    "SweepResult",
    "load_sweep",
    "open_sweep",
    "run_sweep",
    "sweep_from_dict",
]
