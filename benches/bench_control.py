"""Benchmark: the 2024 paper's 6-link example (30 s, RK4, h = 0.01 and 0.001)
in rkarm against MuJoCo (the same chain in MJCF, its RK4 integrator, the same
law applied through motor actuators) and against numpy / SciPy, in the same
run: µs per RK4 step and the ratios. Not a test.

    pip install ".[bench]"          # mujoco
    python benches/bench_control.py [--repeats 5] [--quick]

Target (issue 7): at most 1 µs per RK4 step and at least 10x faster than
MuJoCo. The MuJoCo variants (benches/peers/README.md): "stage" evaluates the
law as a Python callback at every RK4 stage (what rkarm's continuous control
does), "stage_c" the same law compiled in C (the like-for-like comparison),
"rollout" replays recorded controls through mujoco.rollout in C (MuJoCo's
floor for this model). The numpy peers: a plain RK4 loop and solve_ivp's
RK45 held at step h (6 evaluations per step, a different method).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rkarm
from peers.scipy_chain import time_numpy_rk4, time_solve_ivp_fixed

SCENARIO = "baccouch2024-6.6"


def time_rkarm(h: float, repeats: int, record: bool) -> float:
    """Best-of-N µs per RK4 step: the whole 30 s run in the core, recording every step
    (``record``) or only the end state."""
    sc = rkarm.load_scenario(SCENARIO)
    m = rkarm.method("RK4")
    loop = sc.controller._core_loop(sc.chain)
    u0 = sc.initial_state
    t1 = sc.t_span[1]
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        if record:
            tr = rkarm.simulate(sc, h=h)
            steps = tr.nsteps
        else:
            raw = loop.simulate(m._core, 0.0, t1, u0, h, None, np.array([t1]))
            steps = raw.nsteps
        best = min(best, time.perf_counter() - start)
    return 1e6 * best / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="numpy/SciPy peers over 3 s instead of 30 s")
    args = parser.parse_args()
    rows: list[tuple[str, float, float]] = []
    peer_span = 3.0 if args.quick else None
    for label, fn in [
        ("rkarm (core, end state only)", lambda h: time_rkarm(h, args.repeats, record=False)),
        ("rkarm.simulate (every step recorded)", lambda h: time_rkarm(h, args.repeats, record=True)),
    ]:
        rows.append((label, fn(0.01), fn(0.001)))
    try:
        from peers.mujoco_chain import native_available, time_rk4_step
    except ImportError as exc:
        print(f"MuJoCo not available ({exc}); pip install mujoco", file=sys.stderr)
    else:
        modes = ["stage", "held"] + (["stage_c", "held_c"] if native_available() else []) + ["rollout"]
        for mode in modes:
            rows.append((f"MuJoCo {mode}", *(time_rk4_step(h, mode, repeats=args.repeats) for h in (0.01, 0.001))))
    rows.append(("numpy RK4 loop", *(time_numpy_rk4(h, t_end=peer_span, repeats=3) for h in (0.01, 0.001))))
    scipy_times = [time_solve_ivp_fixed(h, t_end=peer_span, repeats=3)[0] for h in (0.01, 0.001)]
    rows.append(("SciPy solve_ivp RK45 at step h", *scipy_times))
    ours = rows[0]
    print(f"{SCENARIO}: 6 links, t in [0, 30], RK4 (peers' variants as in benches/peers/README.md)")
    print(f"{'':40s} {'us/step h=0.01':>15s} {'ratio':>8s} {'us/step h=0.001':>16s} {'ratio':>8s}")
    for label, a, b in rows:
        print(f"{label:40s} {a:15.3f} {a / ours[1]:8.1f} {b:16.3f} {b / ours[2]:8.1f}")
    like = [r for r in rows if r[0] in ("MuJoCo stage_c", "MuJoCo rollout", "MuJoCo stage")]
    print("ratio = peer / rkarm (core). Target: <= 1 us per step and >= 10x faster than MuJoCo.")
    for label, a, b in like:
        verdict = "met" if min(a / ours[1], b / ours[2]) >= 10 else "NOT met"
        print(f"  vs {label}: {a / ours[1]:.1f}x and {b / ours[2]:.1f}x -> 10x target {verdict}")
    per_step = "met" if max(ours[1], ours[2]) <= 1.0 else "NOT met"
    print(f"  rkarm {max(ours[1], ours[2]):.3f} us per step -> 1 us target {per_step}")


if __name__ == "__main__":
    main()
