"""Print the figures of docs/control.md that no test prints: the sliding-mode table (the papers' arm with
an unknown 20 % payload on link 2) and the gaps between continuous and sampled-and-held control.

    python docs/scripts/control_tables.py
"""

from __future__ import annotations

import numpy as np

import rkarm
from rkarm.control import PDGravity, SlidingMode
from rkarm.models import PlanarChain

# the 2008-2012 papers' arm (M1 = 2 kg, M2 = 5 kg, d1 = d2 = 1 m); the plant carries a payload the model lacks
NOMINAL = PlanarChain([2.0, 5.0], [1.0, 1.0])
PLANT = PlanarChain([2.0, 6.0], [1.0, 1.0])
TARGET = (0.5, 1.0)


def sliding_mode_rows() -> list[tuple[str, float, float]]:
    """(controller, max |e(10)| in rad, torque total variation per second after t = 5 s in N m/s)."""

    def smc(phi: float) -> SlidingMode:
        return SlidingMode(target=TARGET, lam=5.0, k=20.0, phi=phi, model=NOMINAL)

    controllers = {
        "PD + gravity compensation of the model, Kp = 100, Kd = 20": PDGravity(
            target=TARGET, kp=100.0, kd=20.0, model=NOMINAL
        ),
        "sliding mode, λ = 5, k = 20, φ = 0.01": smc(0.01),
        "sliding mode, λ = 5, k = 20, φ = 0 (sign)": smc(0.0),
    }
    rows = []
    for label, controller in controllers.items():
        tr = rkarm.simulate(PLANT, controller, (0, 10), theta0=[0.0, 0.0], method="RK4", h=1e-3)
        late = tr.t >= 5.0
        variation = float(np.max(np.sum(np.abs(np.diff(tr.tau[late], axis=0)), axis=0)) / 5.0)
        rows.append((label, float(np.max(np.abs(tr.error[-1]))), variation))
    return rows


def sampled_gaps(periods: tuple[float, ...] = (0.1, 0.05, 0.02, 0.01)) -> list[tuple[float, float]]:
    """(period, max |theta_sampled - theta_continuous|) on the 2024 paper's example 6.1 over 5 s, h = 0.01."""
    sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
    continuous = rkarm.simulate(sc)
    gaps = []
    for period in periods:
        sampled = rkarm.simulate(sc.with_overrides({"controller.period": period}))
        gaps.append((period, float(np.max(np.abs(sampled.theta - continuous.theta)))))
    return gaps


def sci(x: float) -> str:
    """1.3e-4, 5.3e4: two digits, the exponent without padding (the docs' style)."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def main() -> None:
    print("| controller | max abs(e(10)) (rad) | torque variation after 5 s (N·m/s) |")
    print("| --- | ---: | ---: |")
    for label, err, variation in sliding_mode_rows():
        print(f"| {label} | {sci(err)} | {f'{variation:.2g}' if 1e-2 <= variation < 1e3 else sci(variation)} |")
    print()
    print("continuous against sampled-and-held control, example 6.1, 5 s, h = 0.01:")
    gaps = sampled_gaps()
    for period, gap in gaps:
        print(f"  period {period:g} s: max |Δθ| = {gap:.2g} rad")
    print("  as docs/control.md puts it: " + ", ".join(f"{gap:.2g}" for _, gap in gaps) + " rad")


if __name__ == "__main__":
    main()
