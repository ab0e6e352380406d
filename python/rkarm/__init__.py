"""rkarm: Runge-Kutta methods for robot-arm dynamics.

Methods are exact data (``rkarm.methods()``, ``rkarm.method(name)``,
``rkarm.Method.from_toml(path)``), stepped by a Rust core through
:func:`rkarm.solve_ivp`, which takes SciPy's arguments, or one step at a time by
:class:`rkarm.Solver`, SciPy's ``OdeSolver``.
"""

from . import control, errors, events, models, scenarios, systems
from ._core import __version__
from .batch import BatchResult, simulate_batch
from .compiled import CompiledSystem, compile_rhs
from .ensemble import EnsembleResult, solve_ivp_batch
from .errors import RkarmError
from .identify import identify, identify_joints
from .ivp import OdeResult, solve_ivp
from .methods import Method, method, methods
from .scenarios import Scenario, load_scenario
from .simulation import Trajectory, simulate
from .solver import Solver

__all__ = [
    "BatchResult",
    "CompiledSystem",
    "EnsembleResult",
    "Method",
    "OdeResult",
    "RkarmError",
    "Scenario",
    "Solver",
    "Trajectory",
    "__version__",
    "compile_rhs",
    "control",
    "errors",
    "events",
    "identify",
    "identify_joints",
    "load_scenario",
    "method",
    "methods",
    "models",
    "scenarios",
    "simulate",
    "simulate_batch",
    "solve_ivp",
    "solve_ivp_batch",
    "systems",
]
