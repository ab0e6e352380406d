"""Scenario files: one TOML file holds the arm, the controller, the initial
state, the target, the method and step, the time span and the outputs.

>>> import rkarm
>>> "baccouch2024-6.6" in rkarm.scenarios.names()
True
>>> sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"controller.kp": [40, 40, 40]})
>>> sc.controller.kp
(40.0, 40.0, 40.0)

The format (every key, its type and default) is in ``docs/scenarios.md``; the
shipped files live beside this module. Errors name the file, the key and the
expected form.
"""

from .files import key_line, parse_toml
from .load import HERE, load_scenario, names
from .scenario import ReducedArmRun, ReducedArmScenario, Scenario, SystemScenario
from .schema import MAX_RECORDS, ScenarioError
from .system import SystemRun

__all__ = [
    "HERE",
    "MAX_RECORDS",
    "ReducedArmRun",
    "ReducedArmScenario",
    "Scenario",
    "ScenarioError",
    "SystemRun",
    "SystemScenario",
    "key_line",
    "load_scenario",
    "names",
    "parse_toml",
]
