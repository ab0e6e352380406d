"""Issue 16: identification that does not lie. Over many noise draws the fit recovers the system's own
parameters (an independent reference: the LinearArm's closed form generates the data, its parameters
are the truth); data that cannot determine the model give an IdentificationWarning, not a confident fit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import signal

from rkarm.errors import IdentificationWarning, InvalidArgumentError
from rkarm.identify import identify
from rkarm.models import LinearArm

ARM = LinearArm(0.8, 0.6, 0.5, 0.3, 0.9, 0.2)
TRUTH = np.array([ARM.A10, ARM.A11, ARM.B10])
T = np.linspace(0.0, 20.0, 2001)
Y = ARM.exact(T)[0]  # the step response from e(0) = (-1, 0), in closed form

# Seeds 25, 27, 41, 42 and 47 of the 1 % sweep gave, before the fix, A0 from 9 to 21 (truth 0.8),
# A1 < 0 and NRMSE 1.0 with no warning.
FAILED_BEFORE = (25, 27, 41, 42, 47)


def _fit_quietly(t, u, y, order=(0, 2)):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = identify(t, u, y, order)
    return fit, [w for w in caught if issubclass(w.category, IdentificationWarning)]


@pytest.mark.parametrize(("level", "rtol"), [(0.01, 0.02), (0.05, 0.10)])
def test_fifty_noise_draws_recover_the_parameters(level: float, rtol: float) -> None:
    """Gaussian noise of `level` times the response's range, 50 seeds: (A0, A1, B0) within rtol of the
    truth, NRMSE within 20 % of the noise's own share (sigma / std(y), what a perfect model leaves), and
    no warning."""
    sigma = level * np.ptp(Y)
    floor = sigma / np.std(Y)
    for seed in range(50):
        noisy = Y + sigma * np.random.default_rng(seed).standard_normal(T.size)
        fit, warned = _fit_quietly(T, np.ones_like(T), noisy)
        assert not warned, (seed, warned[0].message)
        np.testing.assert_allclose((fit.A0, fit.A1, fit.B0), TRUTH, rtol=rtol, err_msg=f"seed {seed}")
        assert fit.nrmse < 1.2 * floor, (seed, fit.nrmse, floor)
        assert fit.converged and fit.stable and not fit.warning


@pytest.mark.parametrize("seed", FAILED_BEFORE)
def test_the_seeds_that_failed_before(seed: int) -> None:
    """The response of the fit against scipy.signal.lsim of the true model (an independent simulation):
    within 3 noise standard deviations at every sample."""
    sigma = 0.01 * np.ptp(Y)
    noisy = Y + sigma * np.random.default_rng(seed).standard_normal(T.size)
    fit, warned = _fit_quietly(T, np.ones_like(T), noisy)
    assert not warned
    true = signal.lsim(([ARM.B10], [1.0, ARM.A11, ARM.A10]), np.ones_like(T), T, X0=[0.0, -1.0 / ARM.B10])[1]
    np.testing.assert_allclose(true, Y, atol=1e-9)  # the closed form and lsim agree
    assert np.max(np.abs(fit.response(T, np.ones_like(T)) - true)) < 3 * sigma


def test_noise_level_is_estimated_from_the_data() -> None:
    sigma = 0.02 * np.ptp(Y)
    fit, _ = _fit_quietly(T, np.ones_like(T), Y + sigma * np.random.default_rng(3).standard_normal(T.size))
    assert 0.8 < fit.noise_level / sigma < 1.25


def test_pure_noise_warns() -> None:
    rng = np.random.default_rng(0)
    u = np.sin(0.7 * T)
    fit, warned = _fit_quietly(T, u, rng.standard_normal(T.size))
    assert warned and "NRMSE" in str(warned[0].message) and fit.warning == str(warned[0].message)


def test_constant_input_at_rest_with_noise_warns() -> None:
    """A system at rest under a constant input shows nothing but its noise."""
    rng = np.random.default_rng(1)
    fit, warned = _fit_quietly(T, np.ones_like(T), 0.625 + 0.01 * rng.standard_normal(T.size))
    assert warned and fit.warning


def test_too_short_a_record_warns() -> None:
    """0.5 s of a response whose time constant is about 3 s, with 1 % noise: the data do not determine
    (A0, A1, B0)."""
    t = T[:51]
    rng = np.random.default_rng(2)
    fit, warned = _fit_quietly(t, np.ones_like(t), Y[:51] + 0.01 * np.ptp(Y) * rng.standard_normal(t.size))
    assert warned and "standard error" in fit.warning


def test_wrong_model_order_warns() -> None:
    """A third-order response (the arm's joint behind a first-order lag at 0.5 1/s, lsim) fitted at order
    (0, 1): the residual is far above the noise level."""
    den = np.polymul([1.0, 0.6, 0.8], [1.0, 0.5])
    y = signal.lsim(([0.25], den), np.ones_like(T), T)[1]
    rng = np.random.default_rng(4)
    fit, warned = _fit_quietly(T, np.ones_like(T), y + 0.001 * np.ptp(y) * rng.standard_normal(T.size), order=(0, 1))
    assert warned and "noise level" in fit.warning


def test_the_warning_can_be_an_error() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentificationWarning)
        with pytest.raises(IdentificationWarning, match="NRMSE"):
            identify(T, np.sin(T), np.random.default_rng(5).standard_normal(T.size))


def test_unequal_sample_times_are_refused() -> None:
    t = np.sort(np.random.default_rng(6).uniform(0, 20, 2001))
    with pytest.raises(InvalidArgumentError, match="equally spaced"):
        identify(t, np.ones_like(t), np.sin(t))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((T, "ab", Y), "u: cannot be read"),
        ((T, np.ones_like(T), [True] * T.size), "y: cannot be read"),
        ((T, np.ones_like(T), Y, ("a", 2)), "order: expected two integers"),
        ((T, np.ones_like(T), Y, (0, 2, 1)), "order: expected two integers"),
        ((T, np.ones_like(T), np.column_stack([Y, Y])), "three 1-d arrays"),
    ],
)
def test_bad_arguments_name_themselves(args, match) -> None:
    with pytest.raises(InvalidArgumentError, match=match):
        identify(*args)
