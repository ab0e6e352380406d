"""Issue 10: sliding-mode control under model error, identification of reduced
models, and the papers' printed model examined."""

from __future__ import annotations

import numpy as np
import pytest

import rkarm
from rkarm.control import PDGravity, SlidingMode
from rkarm.errors import InvalidArgumentError
from rkarm.identify import identify, identify_joints, papers_case
from rkarm.models import LinearArm, PlanarChain

# Taha's arm as the 2008-2012 papers give it; the plant carries a 20 % payload on link 2 that the
# controllers' model does not know
NOMINAL = PlanarChain([2.0, 5.0], [1.0, 1.0])
PLANT = PlanarChain([2.0, 6.0], [1.0, 1.0])
TARGET = (0.5, 1.0)


def _run(controller):
    return rkarm.simulate(PLANT, controller, (0, 10), theta0=[0.0, 0.0], method="RK4", h=1e-3)


def test_sliding_mode_reaches_the_set_point_under_payload_error_where_pd_does_not() -> None:
    pd = _run(PDGravity(target=TARGET, kp=100.0, kd=20.0, model=NOMINAL))
    smc = _run(SlidingMode(target=TARGET, lam=5.0, k=20.0, phi=0.01, model=NOMINAL))
    assert np.max(np.abs(pd.error[-1])) > 1e-2  # the unknown payload's gravity: e = dG / Kp
    assert np.max(np.abs(smc.error[-1])) < 1e-3
    # the PD error is the model's gravity error over Kp (an independent static computation; the loop
    # is still settling at t = 10 s, by about 0.15 %)
    dG = PLANT.gravity(pd.theta[-1]) - NOMINAL.gravity(pd.theta[-1])
    np.testing.assert_allclose(pd.error[-1] * 100.0, dG, rtol=5e-3)


def test_the_boundary_layer_bounds_chattering() -> None:
    """Torque total variation per second after t = 5 s: below 1e-3 N m/s with phi = 0.01; with the sign
    function (phi = 0) above 1e4 N m/s at h = 1 ms."""

    def tv_per_second(phi: float) -> float:
        tr = _run(SlidingMode(target=TARGET, lam=5.0, k=20.0, phi=phi, model=NOMINAL))
        late = tr.t >= 5.0
        return float(np.max(np.sum(np.abs(np.diff(tr.tau[late], axis=0)), axis=0)) / 5.0)

    assert tv_per_second(0.01) < 1e-3
    assert tv_per_second(0.0) > 1e4


def test_sliding_mode_scenario_keys() -> None:
    text = (rkarm.scenarios.HERE / "baccouch2024-6.1.toml").read_text()
    smc = text.replace('law = "paper-pid"', 'law = "sliding-mode"')
    smc = smc.replace("kp = [30.0, 30.0, 30.0]", "lambda = 5.0\nk = 20.0\nphi = 0.05")
    for key in ("kd", "ki"):
        smc = "\n".join(line for line in smc.splitlines() if not line.startswith(f"{key} ="))
    sc = rkarm.scenarios.Scenario(__import__("tomllib").loads(smc))
    rkarm.scenarios.schema.validate("smc.toml", sc.data)
    c = sc.controller
    assert isinstance(c, SlidingMode) and c.lam == 5.0 and c.phi == 0.05
    # inside the layer the loop has the rate k / phi = 400 1/s: RK4 needs h k / phi < 2.78
    tr = rkarm.simulate(sc.with_overrides({"simulation.t_span": [0.0, 10.0], "simulation.h": 1e-3}))
    assert np.max(np.abs(tr.error[-1])) < 1e-3
    with pytest.raises(rkarm.scenarios.ScenarioError, match="does not belong to the law 'sliding-mode'"):
        rkarm.scenarios.schema.validate("x.toml", {**sc.data, "controller": {**sc.data["controller"], "kp": 1.0}})


# --- identification -----------------------------------------------------------------------


@pytest.mark.parametrize("joint", [1, 2])
def test_identification_recovers_the_linear_arm(joint: int) -> None:
    """Data from the reduced arm's closed form (an independent formula, not an integration): both
    joints' (A0, A1, B0) to 1e-6."""
    arm = LinearArm(0.8, 0.6, 0.5, 0.3, 0.9, 0.2, T1=1.0, T2=2.0)
    t = np.linspace(0.0, 20.0, 2001)
    e = arm.exact(t)
    y = e[0] if joint == 1 else e[2]
    u = np.full_like(t, arm.T1 if joint == 1 else arm.T2)
    fit = identify(t, u, y)
    expected = (arm.A10, arm.A11, arm.B10) if joint == 1 else (arm.A20, arm.A21, arm.B20)
    np.testing.assert_allclose((fit.A0, fit.A1, fit.B0), expected, atol=1e-6)
    assert fit.nrmse < 1e-8 and fit.stable


def test_identification_with_noise_is_within_its_stated_tolerance() -> None:
    """Gaussian noise of 1 % of the response's range (seeded): parameters within 3 % (stated in
    docs/identification.md)."""
    arm = LinearArm(0.8, 0.6, 0.5, 0.3, 0.9, 0.2)
    t = np.linspace(0.0, 20.0, 2001)
    y = arm.exact(t)[0]
    rng = np.random.default_rng(12345)
    noisy = y + 0.01 * np.ptp(y) * rng.standard_normal(t.size)
    fit = identify(t, np.ones_like(t), noisy)
    np.testing.assert_allclose((fit.A0, fit.A1, fit.B0), (0.8, 0.6, 0.5), rtol=0.03)


def test_identification_errors() -> None:
    t = np.linspace(0, 10, 1001)
    with pytest.raises(InvalidArgumentError, match="too few"):
        identify(t[:20], np.ones(20), np.ones(20))
    bad = np.sin(t)
    bad[5] = np.nan
    with pytest.raises(InvalidArgumentError, match="NaN or infinite"):
        identify(t, np.ones_like(t), bad)
    with pytest.raises(InvalidArgumentError, match="cannot determine"):
        identify(t, np.ones_like(t), np.zeros_like(t))  # a system at rest under a constant input
    with pytest.raises(InvalidArgumentError, match="0 <= m < n"):
        identify(t, np.ones_like(t), np.sin(t), order=(2, 2))


def test_decoupling_error_is_zero_for_decoupled_joints_and_not_for_the_arm() -> None:
    arm = LinearArm(0.8, 0.6, 0.5, 0.3, 0.9, 0.2, T1=1.0, T2=2.0)
    t = np.linspace(0.0, 20.0, 2001)
    e = arm.exact(t)
    # varying inputs, so that the regressions can tell the joints apart: drive the closed form's ODE
    u1, u2 = 1.0 + 0.5 * np.sin(0.7 * t), 2.0 + np.cos(0.3 * t)
    from scipy.integrate import solve_ivp

    A = np.array([[0, 1, 0, 0], [-0.8, -0.6, 0, 0], [0, 0, 0, 1], [0, 0, -0.3, -0.9]])

    def f(s, y):
        return A @ y + np.array([0, 0.5 * (1.0 + 0.5 * np.sin(0.7 * s)), 0, 0.2 * (2.0 + np.cos(0.3 * s))])

    y = solve_ivp(f, (0, 20), e[:, 0], t_eval=t, rtol=1e-12, atol=1e-12).y
    fits = identify_joints(t, np.column_stack([u1, u2]), np.column_stack([y[0], y[2]]))
    assert all(f.decoupling_error < 1e-3 for f in fits)
    rows = papers_case(t1=10.0)
    assert all(f.decoupling_error > 0.1 for r in rows for f in r.fits)  # the nonlinear arm is coupled


def test_the_papers_printed_model_fits_no_stabilised_response() -> None:
    """docs/identification.md: every stabilising controller gives stable identified models (A1 > 0),
    while the printed joint-1 model (A11 = -0.214 < 0, growing like e^{0.107 t}) driven by the same
    torque misses the response by far (NRMSE > 10)."""
    printed = LinearArm.paper()
    assert (
        printed.A11 < 0
        and not identify(np.linspace(0, 30, 601), np.ones(601), printed.exact(np.linspace(0, 30, 601))[0]).stable
    )
    for row in papers_case(t1=10.0):
        assert all(f.stable and f.A1 > 0 for f in row.fits), row.controller
        assert row.closed_loop.stable
        assert row.printed_nrmse > 10, row.controller
