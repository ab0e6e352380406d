"""The control-law registry (the core's control/law.rs, read as rkarm.control.LAW_SPECS): the generic
Controller(target, law, gains) runs every registered law to the bit as its named convenience does, the
gains are checked by the registry's rules, and scenario files and batches take each law's gains from it."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import rkarm
from rkarm.control import LAW_SPECS, LAWS, Controller
from rkarm.errors import InvalidArgumentError
from rkarm.models import PlanarChain
from rkarm.scenarios import ScenarioError

ARM = PlanarChain([1.0, 1.0], [1.0, 1.0])
TARGET = (0.5, 1.0)
# a stable set of gains for every law (rad, 1/s, ...); the same numbers are given both ways
GAINS = {"kp": (100.0, 80.0), "kd": 20.0, "ki": 5.0, "lambda": 5.0, "k": 20.0, "phi": 0.1}


def law_gains(law: str) -> dict[str, object]:
    return {g: GAINS[g] for g in LAW_SPECS[law].gain_names}


def run(controller: Controller) -> rkarm.simulation.Trajectory:
    return rkarm.simulate(ARM, controller, (0.0, 3.0), theta0=[0.0, 0.0], method="RK4", h=1e-3)


def test_the_registry_describes_every_named_law() -> None:
    assert set(LAW_SPECS) == {"paper-pid", "pid", "pd-gravity", "computed-torque", "sliding-mode"}
    for name, spec in LAW_SPECS.items():
        assert spec.doc and all(g.doc and g.rule in ("finite", "nonnegative") for g in spec.gains)
        cls = LAWS[name]
        # a named convenience has a field for each of its law's gains, no more
        assert set(cls._FIELDS) == set(spec.gain_names), name
    assert LAW_SPECS["pid"].required == ("kp", "kd")  # ki: zeros if left out
    assert [g.rule for g in LAW_SPECS["sliding-mode"].gains] == ["finite", "finite", "nonnegative"]


@pytest.mark.parametrize("law", sorted(LAW_SPECS))
def test_the_generic_controller_runs_each_law_as_its_named_class(law: str) -> None:
    generic = Controller(TARGET, law, law_gains(law))
    named = rkarm.control.controller_for(law, law_gains(law), TARGET)
    assert type(named) is LAWS[law] and named.law == generic.law == law
    assert dict(named.gains) == dict(generic.gains)
    a, b = run(generic), run(named)
    assert a.success and np.array_equal(a.theta, b.theta) and np.array_equal(a.tau, b.tau)
    assert np.max(np.abs(a.error[-1])) < 0.2 * np.max(np.abs(a.error[0]))  # it controls


def test_an_integral_gain_left_out_is_zero() -> None:
    without = run(Controller(TARGET, "pid", {"kp": 60.0, "kd": 20.0}))
    zero = run(Controller(TARGET, "pid", {"kp": 60.0, "kd": 20.0, "ki": 0.0}))
    assert np.array_equal(without.theta, zero.theta) and np.array_equal(without.tau, zero.tau)


@pytest.mark.parametrize(
    ("law", "gains", "match"),
    [
        ("fuzzy", {"kp": 1.0}, r"law: 'fuzzy' is not one of 'paper-pid', 'pid'"),
        ("pd-gravity", {"kp": 1.0, "kd": 1.0, "ki": 1.0}, r"gain 'ki': the law 'pd-gravity' takes only kp, kd"),
        ("sliding-mode", {"lambda": 1.0, "k": 1.0}, r"gain 'phi' is missing; the law 'sliding-mode' needs lambda"),
        ("sliding-mode", {"lambda": 1.0, "k": 1.0, "phi": -0.1}, r"phi must be >= 0 \(0 is the sign function\)"),
        ("pid", {"kp": float("nan"), "kd": 1.0}, r"kp must be finite"),
        ("pid", {"kp": "high", "kd": 1.0}, r"kp must be a number or a sequence of numbers"),
        ("pid", [("kp", 1.0)], r"gains must be a dict of gain name -> value"),
    ],
)
def test_bad_laws_and_gains_are_refused_by_the_registry(law: str, gains: object, match: str) -> None:
    with pytest.raises(InvalidArgumentError, match=match):
        Controller(TARGET, law, gains)  # type: ignore[arg-type]


def test_named_classes_report_their_own_field_names() -> None:
    with pytest.raises(InvalidArgumentError, match=r"SlidingMode: lam must be finite"):
        rkarm.control.SlidingMode(target=TARGET, lam=float("inf"))


def scenario_text(law: str) -> str:
    """A two-link scenario under ``law`` with its gains (one line per gain)."""
    gains = "\n".join(f"{g} = {list(v) if isinstance(v, tuple) else v}" for g, v in law_gains(law).items())
    return f"""
name = "law-{law}"
[arm]
masses = [1.0, 1.0]
lengths = [1.0, 1.0]
[controller]
law = "{law}"
{gains}
[target]
theta = [0.5, 1.0]
[initial]
theta = [0.0, 0.0]
[simulation]
t_span = [0.0, 3.0]
method = "RK4"
h = 0.001
"""


@pytest.mark.parametrize("law", sorted(LAW_SPECS))
def test_a_scenario_takes_each_law_with_the_gains_the_registry_names(law: str) -> None:
    sc = rkarm.scenarios.Scenario(tomllib.loads(scenario_text(law)))
    rkarm.scenarios.schema.validate("law.toml", sc.data)
    assert sc.controller == rkarm.control.controller_for(law, law_gains(law), TARGET)
    assert np.array_equal(rkarm.simulate(sc).theta, run(Controller(TARGET, law, law_gains(law))).theta)
    # a gain of another law is refused with this law's gains
    foreign = next(g for g in rkarm.scenarios.schema.GAIN_KEYS if g not in LAW_SPECS[law].gain_names)
    bad = tomllib.loads(scenario_text(law).replace(f'law = "{law}"', f'law = "{law}"\n{foreign} = 1.0'))
    names = ", ".join(LAW_SPECS[law].gain_names)
    with pytest.raises(ScenarioError, match=f"does not belong to the law '{law}'; its gains are {names}"):
        rkarm.scenarios.schema.validate("law.toml", bad)


@pytest.mark.parametrize("law", sorted(LAW_SPECS))
def test_a_gain_study_of_each_law_is_the_runs_one_by_one(law: str) -> None:
    sc = rkarm.scenarios.Scenario(tomllib.loads(scenario_text(law)))
    gain = LAW_SPECS[law].gains[0].name
    values = [1.0, 3.0]
    batch = rkarm.simulate_batch(sc, {f"controller.{gain}": values})
    for r, v in enumerate(values):
        one = rkarm.simulate(sc.with_overrides({f"controller.{gain}": v}))
        final = np.concatenate([one.integral[-1], one.theta[-1], one.dtheta[-1]])
        assert np.array_equal(batch.final_state[r], final), (law, v)
