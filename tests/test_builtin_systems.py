"""Every built-in system of ``rkarm.systems`` against its formula, written here in numpy from
the source the system cites. A new built-in system needs its entry in ``FORMULAS`` (the test
of the table fails until it has one): docs/architecture.md, "How to add a built-in system"."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

import rkarm
from rkarm.systems import ARENSTORF_PERIOD, ARENSTORF_Y0, BuiltinSystem, Kepler, LinearSystem, ThreeBody

RNG = np.random.default_rng(17)
Formula = Callable[[float, np.ndarray], np.ndarray]


def kepler(t: float, y: np.ndarray) -> np.ndarray:
    # q'' = -q / |q|^3 (Hairer, Norsett, Wanner, Solving ODEs I, sec. II.10)
    q, p = y[:2], y[2:]
    return np.concatenate([p, -q / np.linalg.norm(q) ** 3])


def three_body(mu: float) -> Formula:
    # Solving ODEs I, sec. II.0, eq. (0.1): the Earth (1 - mu) at -mu, the Moon (mu) at 1 - mu
    def f(t: float, y: np.ndarray) -> np.ndarray:
        x, yy, dx, dy = y
        d1 = np.hypot(x + mu, yy) ** 3
        d2 = np.hypot(x - (1 - mu), yy) ** 3
        ddx = x + 2 * dy - (1 - mu) * (x + mu) / d1 - mu * (x - (1 - mu)) / d2
        ddy = yy - 2 * dx - (1 - mu) * yy / d1 - mu * yy / d2
        return np.array([dx, dy, ddx, ddy])

    return f


A = np.array([[-0.5, 1.0, 0.0], [-1.0, -0.2, 0.3], [0.0, 0.4, -1.0]])
B = np.array([0.1, 0.0, -0.2])

#: name -> (the system, its formula, a state to start from, a span over which the run is smooth)
FORMULAS: dict[str, tuple[BuiltinSystem, Formula, np.ndarray, tuple[float, float]]] = {
    "Kepler": (Kepler(), kepler, Kepler.initial_state(0.6), (0.0, 2 * np.pi)),
    "ThreeBody": (ThreeBody(0.012277471), three_body(0.012277471), ARENSTORF_Y0, (0.0, ARENSTORF_PERIOD)),
    "LinearSystem": (LinearSystem(A, B), lambda t, y: A @ y + B, np.array([1.0, -1.0, 0.5]), (0.0, 5.0)),
}


def subclasses(cls: type) -> set[type]:
    return {s for c in cls.__subclasses__() for s in {c, *subclasses(c)}}


def test_every_builtin_system_has_its_formula_here() -> None:
    shipped = {c.__name__ for c in subclasses(BuiltinSystem) if c.__module__ == "rkarm.systems"}
    assert shipped == set(FORMULAS), f"add the formula of {shipped - set(FORMULAS)} to FORMULAS"


@pytest.mark.parametrize("name", sorted(FORMULAS))
def test_a_builtin_system_is_its_formula(name: str) -> None:
    system, formula, y0, span = FORMULAS[name]
    assert system.dim == y0.size
    # the right-hand side at the start and at states around it (to round-off: another operation order)
    for y in [y0, *(y0 + 0.1 * RNG.normal(size=y0.size) for _ in range(5))]:
        np.testing.assert_allclose(system(0.3, y), formula(0.3, y), rtol=1e-13, atol=1e-13)
    # a whole adaptive run: the core's system and the Python formula take the same steps, and end
    # together to the rounding the run amplifies (the Arenstorf orbit passes close to the Moon)
    built_in = rkarm.solve_ivp(system, span, y0, method="DOP853", rtol=1e-10, atol=1e-12)
    python = rkarm.solve_ivp(formula, span, y0, method="DOP853", rtol=1e-10, atol=1e-12)
    assert built_in.success and python.success
    assert built_in.nfev == python.nfev
    np.testing.assert_allclose(built_in.y[:, -1], python.y[:, -1], rtol=1e-8, atol=1e-8)
