"""Simulation, control, trajectories and drawings take any arm model (rkarm.models.ArmModel),
not only the planar chain.

The arm here is a stand-in that has the protocol's members and nothing else: it delegates
them to a PlanarChain but is not one, and it has no ``lengths``, ``positions`` or
``end_effector``. A code path that still reaches for the chain's own members fails with an
AttributeError; one that uses the protocol gives the chain's numbers, which is what is
compared (the chain run directly is the reference, bit for bit).
"""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
import pytest

import rkarm
import rkarm.plots as plots
from rkarm.control import PID, ComputedTorque, PaperPID
from rkarm.errors import InvalidArgumentError
from rkarm.models import ArmModel, PlanarChain, check_arm, reach

matplotlib.use("Agg")


class ProtocolOnly:
    """An arm with the ArmModel members only (delegated to ``chain``)."""

    def __init__(self, chain: PlanarChain) -> None:
        self._chain = chain

    @property
    def n(self) -> int:
        return self._chain.n

    @property
    def masses(self) -> np.ndarray:
        return self._chain.masses

    @property
    def _core(self) -> Any:
        return self._chain._core

    def mass_matrix(self, theta):  # type: ignore[no-untyped-def]
        return self._chain.mass_matrix(theta)

    def bias(self, theta, dtheta):  # type: ignore[no-untyped-def]
        return self._chain.bias(theta, dtheta)

    def gravity(self, theta):  # type: ignore[no-untyped-def]
        return self._chain.gravity(theta)

    def forward_dynamics(self, theta, dtheta, tau):  # type: ignore[no-untyped-def]
        return self._chain.forward_dynamics(theta, dtheta, tau)

    def inverse_dynamics(self, theta, dtheta, ddtheta):  # type: ignore[no-untyped-def]
        return self._chain.inverse_dynamics(theta, dtheta, ddtheta)

    def energy(self, theta, dtheta):  # type: ignore[no-untyped-def]
        return self._chain.energy(theta, dtheta)

    def frame_origins(self, theta):  # type: ignore[no-untyped-def]
        return self._chain.frame_origins(theta)


CHAIN = PlanarChain([1.0, 1.5, 0.5], [2.0, 1.0, 1.0])
THETA0 = [-np.pi / 2, -np.pi / 2, 0.3]


def _run(arm: Any, **kw: Any) -> rkarm.Trajectory:
    ctl = ComputedTorque(target=[0.2, -0.1, 0.4], kp=100, kd=20, model=kw.pop("model", None))
    return rkarm.simulate(arm, ctl, (0.0, 1.0), theta0=THETA0, **kw)


def test_the_stand_in_is_an_arm_model_and_the_chain_is_one():
    assert isinstance(CHAIN, ArmModel)
    assert isinstance(ProtocolOnly(CHAIN), ArmModel)
    assert not hasattr(ProtocolOnly(CHAIN), "lengths")


@pytest.mark.parametrize("stepping", [{"h": 0.01}, {"rtol": 1e-8}], ids=["fixed", "adaptive"])
def test_a_run_of_any_arm_model_is_the_chains_run(stepping):
    ref, tr = _run(CHAIN, **stepping), _run(ProtocolOnly(CHAIN), **stepping)
    for name in ("t", "theta", "dtheta", "tau", "ddtheta", "reference"):
        np.testing.assert_array_equal(getattr(tr, name), getattr(ref, name), err_msg=name)
    assert tr.nfev == ref.nfev and tr.status == ref.status == 0
    # the trajectory's derived quantities, through the protocol's frame_origins and energy
    np.testing.assert_array_equal(tr.energy, ref.energy)
    np.testing.assert_array_equal(tr.positions, CHAIN.positions(ref.theta))
    np.testing.assert_array_equal(tr.end_effector, CHAIN.end_effector(ref.theta))


def test_a_controller_model_may_be_any_arm_model():
    believed = PlanarChain([1.1, 1.5, 0.5], [2.0, 1.0, 1.0])
    ref, tr = _run(CHAIN, h=0.01, model=believed), _run(ProtocolOnly(CHAIN), h=0.01, model=ProtocolOnly(believed))
    np.testing.assert_array_equal(tr.theta, ref.theta)
    # model error changes the run: the comparison could fail
    assert not np.array_equal(tr.theta, _run(CHAIN, h=0.01).theta)


def test_the_closed_loop_as_a_system_takes_any_arm_model():
    ctl = PaperPID(target=[0.2, -0.1, 0.4], kp=30, kd=10, ki=5)
    u0 = np.concatenate([np.zeros(3), THETA0, np.zeros(3)])
    a = rkarm.solve_ivp(ctl.system(CHAIN), (0.0, 0.5), u0, method="RK4", h=0.01)
    b = rkarm.solve_ivp(ctl.system(ProtocolOnly(CHAIN)), (0.0, 0.5), u0, method="RK4", h=0.01)
    np.testing.assert_array_equal(a.y, b.y)


def test_drawings_take_any_arm_model(tmp_path):
    ref, tr = _run(CHAIN, h=0.01), _run(ProtocolOnly(CHAIN), h=0.01)
    for draw in (plots.poses_figure, plots.joints_figure):
        fa, fb = draw(ref), draw(tr)
        limits = [np.array([ax.get_xlim() + ax.get_ylim() for ax in f.axes]) for f in (fa, fb)]
        np.testing.assert_allclose(limits[1], limits[0], rtol=0, atol=1e-12)
    assert plots.animate(tr, tmp_path / "arm.gif", fps=5).stat().st_size > 0


def test_reach_is_the_stretched_out_length():
    # independent: the chain's link lengths, summed
    assert reach(CHAIN) == pytest.approx(float(np.sum(CHAIN.lengths)), rel=1e-15)
    assert reach(ProtocolOnly(CHAIN)) == reach(CHAIN)


def test_what_is_not_an_arm_model_gets_a_clear_error():
    with pytest.raises(InvalidArgumentError, match=r"not an arm model.*lacks.*frame_origins"):
        rkarm.simulate(object(), PID(target=[0.0], kp=1, kd=1), (0.0, 1.0), theta0=[0.0])

    class NoCore(ProtocolOnly):
        @property
        def _core(self) -> Any:
            return "a model the core does not know"

    with pytest.raises(InvalidArgumentError, match=r"_core \(str\) is not one of the core's arm models"):
        _run(NoCore(CHAIN), h=0.01)
    with pytest.raises(InvalidArgumentError, match=r"model \(the arm the controller believes in"):
        PID(target=[0.0, 0.0, 0.0], kp=1, kd=1, model=object())  # type: ignore[arg-type]
    assert check_arm("arm", CHAIN) is CHAIN


def test_the_binding_refuses_an_arm_it_has_no_core_model_for():
    # below check_arm: the binding's own extraction (crates/rkarm-py/src/arms.rs) names the argument
    from rkarm import _core

    gains = {"kp": [1.0], "kd": [1.0]}
    with pytest.raises(InvalidArgumentError, match=r"arm: a str is not one of the core's arm models"):
        _core.CoreClosedLoop("a chain", "pid", gains, [0.0])  # type: ignore[arg-type]
    chain = PlanarChain([1.0], [1.0])._core
    with pytest.raises(InvalidArgumentError, match=r"controller.model: a int is not one of the core's arm models"):
        _core.CoreClosedLoop(chain, "pid", gains, [0.0], model=3)  # type: ignore[arg-type]
    assert _core.CoreClosedLoop(chain, "pid", gains, [0.0], model=chain).dim == 3


# -- scenarios: an arm table is read through its kind (rkarm.scenarios.arms.ARM_KINDS) ----------


def _scenario_data(arm: dict[str, Any], model: dict[str, Any] | None = None) -> dict[str, Any]:
    data = rkarm.load_scenario("baccouch2024-6.1").data
    data = {**data, "arm": arm, "controller": dict(data["controller"])}
    data["controller"].pop("model", None)
    if model is not None:
        data["controller"]["model"] = model
    return data


def test_a_scenario_reads_its_arm_through_the_kinds_registry(monkeypatch):
    from rkarm.scenarios import arms
    from rkarm.scenarios.schema import ScenarioError

    # a second kind, registered in the one place a kind is: n equal links of one mass and length
    def build(t: dict[str, Any]) -> Any:
        return ProtocolOnly(PlanarChain([t["mass"]] * t["links"], [t["length"]] * t["links"]))

    uniform = arms.ArmKind(
        keys={"links": ("integer", True), "mass": ("number", True), "length": ("number", True)},
        joints=lambda t: t["links"],
        per_joint=(),
        check=lambda where, table, t, rules: None,
        build=build,
    )
    monkeypatch.setitem(arms.ARM_KINDS, "uniform", uniform)
    sc = rkarm.load_scenario(_scenario_data({"kind": "uniform", "links": 3, "mass": 1.0, "length": 1.0}))
    assert sc.n == 3 and isinstance(sc.chain, ProtocolOnly)
    # the same arm as a planar table: the same run, bit for bit
    planar = rkarm.load_scenario(_scenario_data({"masses": [1.0] * 3, "lengths": [1.0] * 3}))
    a, b = rkarm.simulate(sc, t_span=(0.0, 0.5)), rkarm.simulate(planar, t_span=(0.0, 0.5))
    np.testing.assert_array_equal(a.theta, b.theta)
    # the kind's keys are its table's schema, and its joint count is what the other tables must match
    with pytest.raises(ScenarioError, match=r"unknown key 'arm.masses'; the keys of this table are: kind, length"):
        rkarm.load_scenario(_scenario_data({"kind": "uniform", "links": 3, "mass": 1.0, "length": 1.0, "masses": []}))
    with pytest.raises(ScenarioError, match=r"key 'target.theta' has 3 entries; the arm has 2 links"):
        rkarm.load_scenario(_scenario_data({"kind": "uniform", "links": 2, "mass": 1.0, "length": 1.0}))


def test_an_unknown_arm_kind_is_refused_with_the_known_ones():
    from rkarm.scenarios.schema import ScenarioError

    known = r"key 'arm.kind' must be one of planar, urdf \(default planar\), got 'mjcf'"
    with pytest.raises(ScenarioError, match=known):
        rkarm.load_scenario(_scenario_data({"kind": "mjcf", "masses": [1.0] * 3, "lengths": [1.0] * 3}))
    # a kind that is no name at all (found by the loader fuzz: it once raised a bare TypeError)
    with pytest.raises(ScenarioError, match=r"key 'arm.kind' must be one of planar, urdf"):
        rkarm.load_scenario(_scenario_data({"kind": [[[]]], "urdf": "x.urdf"}))
    model = {"kind": 3, "masses": [1.0] * 3, "lengths": [1.0] * 3}
    with pytest.raises(ScenarioError, match=r"key 'controller.model.kind' must be one of planar, urdf"):
        rkarm.load_scenario(_scenario_data({"masses": [1.0] * 3, "lengths": [1.0] * 3}, model=model))
    explicit = rkarm.load_scenario(_scenario_data({"kind": "planar", "masses": [1.0] * 3, "lengths": [1.0] * 3}))
    assert isinstance(explicit.chain, PlanarChain)
