"""Benchmark: batches of closed-loop runs in rkarm's core (simulate_batch) on 1
and 2 threads, against numpy vectorised over the batch and a loop of SciPy's
solve_ivp, in the same run. Not a test.

    python benches/bench_batch.py [--runs6 10000] [--quick]

1. 1000 gain sets (Kp, Kd on a 40 x 25 grid) of the 2-link arm under computed
   torque along a quintic (python/rkarm/scenarios/two-link-computed-torque.toml),
   10 s at h = 1 ms with RK4 (10 million steps in all).
2. Runs of the 2024 paper's 6-link example (30 s, h = 0.01, RK4) over a grid
   of gains (10 000 by default).

Targets (issue 9): the first under 0.2 s on 2 threads; parallel efficiency on
2 threads (T1 / (2 T2)) at least 85 %. The numpy peer integrates all runs at
once with the same RK4 and the same model (closed-form M, c, G of the planar
chain, batched linear solves), and once more with the two-link closed forms
written out (the strongest numpy found); the SciPy loop runs a few runs with RK45 held at
step h and is scaled to the batch (stated).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import rkarm

ROOT = Path(__file__).resolve().parents[1]
TWO_LINK = ROOT / "python" / "rkarm" / "scenarios" / "two-link-computed-torque.toml"


def chain_terms(theta: np.ndarray, dtheta: np.ndarray, m: np.ndarray, l: np.ndarray, g: float):  # noqa: E741
    """Batched M (B, n, n), c (B, n), G (B, n) of the planar chain (absolute angles, S_max form)."""
    tail = np.cumsum(m[::-1])[::-1]
    s = tail[np.maximum.outer(np.arange(m.size), np.arange(m.size))]
    diff = theta[:, :, None] - theta[:, None, :]
    M = np.cos(diff) * (l[:, None] * l[None, :] * s)
    c = np.einsum("bkq,bq->bk", np.sin(diff) * (l[:, None] * l[None, :] * s), dtheta**2)
    G = g * l * tail * np.cos(theta)
    return M, c, G


def quintic(sc: rkarm.Scenario):  # type: ignore[no-untyped-def]
    """The scenario's quintic path: t -> (theta_d, theta_d', theta_d''), each of shape (n,)."""
    target = np.array(sc.controller.target)
    start = np.array(sc.theta0)
    duration = sc.controller.path.duration  # type: ignore[union-attr]

    def reference(t: float):
        u = min(max(t / duration, 0.0), 1.0)
        inside = 0.0 < t < duration
        s = u**3 * (10 + u * (-15 + 6 * u))
        ds = u**2 * (30 + u * (-60 + 30 * u)) if inside else 0.0
        dds = u * (60 + u * (-180 + 120 * u)) if inside else 0.0
        d = target - start
        return start + d * s, d * ds / duration, d * dds / duration**2

    return reference


def two_link_ct_rhs(kp: np.ndarray, kd: np.ndarray, sc: rkarm.Scenario):  # type: ignore[no-untyped-def]
    """Computed torque on the nominal model along the scenario's quintic, in numpy for B runs at once
    (gains (B, 2)): f(t, u) with u of shape (B, 6) = [x, theta, theta'] as in rkarm. M, c, G from the
    n-link formulas, batched linear solves."""
    chain = sc.chain
    m, lengths, g = chain.masses, chain.lengths, chain.g
    reference = quintic(sc)

    def rhs(t: float, u: np.ndarray) -> np.ndarray:
        th, dth = u[:, 2:4], u[:, 4:6]
        q, dq, ddq = reference(t)
        M, c, G = chain_terms(th, dth, m, lengths, g)
        v = ddq + kd * (dq - dth) + kp * (q - th)
        tau = np.einsum("bij,bj->bi", M, v) + c + G
        acc = np.linalg.solve(M, (tau - c - G)[:, :, None])[:, :, 0]
        return np.concatenate([q - th, dth, acc], axis=1)

    return rhs


def two_link_ct_closed_rhs(kp: np.ndarray, kd: np.ndarray, sc: rkarm.Scenario):  # type: ignore[no-untyped-def]
    """:func:`two_link_ct_rhs` with the two-link closed forms written out (what rkarm's core uses; see
    docs/models.md): one column per joint, Cramer's rule, no einsum or solve; the fastest numpy found."""
    (m1, m2), (l1, l2), g = sc.chain.masses, sc.chain.lengths, sc.chain.g
    k, s1m = m2 * l1 * l2, m1 + m2
    m11, m22, det0 = s1m * l1 * l1, m2 * l2 * l2, k * k * (m1 / m2)
    reference = quintic(sc)

    def rhs(t: float, u: np.ndarray) -> np.ndarray:
        q, dq, ddq = reference(t)
        th, dth = u[:, 2:4], u[:, 4:6]
        c, s = np.cos(th), np.sin(th)
        m12 = k * (c[:, 0] * c[:, 1] + s[:, 0] * s[:, 1])
        ksd = k * (s[:, 0] * c[:, 1] - c[:, 0] * s[:, 1])
        b1 = ksd * dth[:, 1] ** 2 + g * l1 * s1m * c[:, 0]
        b2 = -ksd * dth[:, 0] ** 2 + g * l2 * m2 * c[:, 1]
        v = ddq + kd * (dq - dth) + kp * (q - th)
        tau1 = m11 * v[:, 0] + m12 * v[:, 1] + b1  # the law: tau = M v + c + G
        tau2 = m12 * v[:, 0] + m22 * v[:, 1] + b2
        r1, r2 = tau1 - b1, tau2 - b2  # the plant: M theta'' = tau - c - G
        det = det0 + ksd * ksd
        out = np.empty_like(u)
        out[:, :2] = q - th
        out[:, 2:4] = dth
        out[:, 4] = (m22 * r1 - m12 * r2) / det
        out[:, 5] = (m11 * r2 - m12 * r1) / det
        return out

    return rhs


def numpy_two_link_ct(
    kp: np.ndarray, kd: np.ndarray, sc: rkarm.Scenario, h: float, t1: float, closed: bool = False
) -> np.ndarray:
    """RK4 over the whole batch with :func:`two_link_ct_rhs` (or the closed forms). Returns the final
    theta (B, 2)."""
    rhs = (two_link_ct_closed_rhs if closed else two_link_ct_rhs)(kp, kd, sc)
    B = kp.shape[0]
    start = np.array(sc.theta0)
    u = np.zeros((B, 6))
    u[:, 2:4] = start
    steps = round(t1 / h)
    for k in range(steps):
        t = k * h
        k1 = rhs(t, u)
        k2 = rhs(t + h / 2, u + h / 2 * k1)
        k3 = rhs(t + h / 2, u + h / 2 * k2)
        k4 = rhs(t + h, u + h * k3)
        u = u + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return u[:, 2:4]


def scipy_loop_two_link(kp: np.ndarray, kd: np.ndarray, sc: rkarm.Scenario, h: float, t1: float) -> float:
    """Seconds for these runs, one solve_ivp each (RK45 held at step h), with the numpy right-hand side of
    :func:`two_link_ct_rhs` for one run (what a SciPy user writes; no rkarm code in the loop)."""
    start = time.perf_counter()
    for i in range(kp.shape[0]):
        batched = two_link_ct_rhs(kp[i : i + 1], kd[i : i + 1], sc)

        def rhs(t: float, y: np.ndarray, f=batched) -> np.ndarray:  # type: ignore[no-untyped-def]
            return f(t, y[None, :])[0]

        y0 = np.concatenate([[0.0, 0.0], sc.theta0, [0.0, 0.0]])
        solve_ivp(rhs, (0, t1), y0, method="RK45", first_step=h, max_step=h, rtol=1e10, atol=1e10)
    return time.perf_counter() - start


def timed(fn, repeats: int = 1) -> tuple[float, object]:  # type: ignore[no-untyped-def]
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs6", type=int, default=10_000, help="runs of the 6-link example")
    parser.add_argument("--quick", action="store_true", help="fewer runs everywhere (a smoke run)")
    args = parser.parse_args()
    sc2 = rkarm.load_scenario(TWO_LINK)
    grid = [(a, b) for a in np.linspace(20, 400, 40) for b in np.linspace(5, 60, 25)]
    if args.quick:
        grid = grid[::20]
    kp = np.array([[a, a] for a, _ in grid])
    kd = np.array([[b, b] for _, b in grid])
    overrides = {"controller.kp": kp.tolist(), "controller.kd": kd.tolist()}
    h2, t2 = sc2.h or 1e-3, sc2.t_span[1]
    print(f"1. {len(grid)} gain sets, 2-link computed torque, {t2:g} s at h = {h2:g} (RK4)")
    one, r1 = timed(lambda: rkarm.simulate_batch(sc2, overrides, threads=1), repeats=5)
    two, r2 = timed(lambda: rkarm.simulate_batch(sc2, overrides, threads=2), repeats=5)
    np.testing.assert_array_equal(r1.final_theta, r2.final_theta)  # type: ignore[attr-defined]
    numpy_time, final = timed(lambda: numpy_two_link_ct(kp, kd, sc2, h2, t2))
    closed_time, final_closed = timed(lambda: numpy_two_link_ct(kp, kd, sc2, h2, t2, closed=True))
    diff = float(np.max(np.abs(np.asarray(final) - r1.final_theta)))  # type: ignore[attr-defined]
    diff_closed = float(np.max(np.abs(np.asarray(final_closed) - r1.final_theta)))  # type: ignore[attr-defined]
    few = 3
    scipy_time = scipy_loop_two_link(kp[:few], kd[:few], sc2, h2, t2) * len(grid) / few
    rows = [
        ("rkarm simulate_batch, 1 thread", one),
        ("rkarm simulate_batch, 2 threads", two),
        ("numpy vectorised over the batch (RK4, one run)", numpy_time),
        ("numpy, the same with the 2-link closed forms", closed_time),
        (f"SciPy solve_ivp loop (RK45 at h; {few} runs, scaled)", scipy_time),
    ]
    for label, sec in rows:
        print(f"  {label:52s} {sec:9.3f} s   {sec / two:7.1f}x rkarm on 2 threads")
    print(f"  numpy and rkarm final angles agree to {diff:.1e} (closed forms: {diff_closed:.1e})")
    eff = one / (2 * two)
    if args.quick:
        print(f"  parallel efficiency on 2 threads: {100 * eff:.0f} % (--quick: the targets are for 1000 runs)")
    else:
        print(f"  target: < 0.2 s on 2 threads: {two:.3f} s -> {'met' if two < 0.2 else 'NOT met'}")
        verdict = "met" if eff >= 0.85 else "NOT met"
        print(f"  parallel efficiency on 2 threads: {100 * eff:.0f} % -> {verdict} (target 85 %)")

    sc6 = rkarm.load_scenario("baccouch2024-6.6")
    runs = 200 if args.quick else args.runs6
    kps = np.linspace(20, 60, runs)
    ov6 = {"controller.kp": [[k] * 6 for k in kps]}
    print(f"\n2. {runs} runs of the 6-link example (30 s, h = 0.01, RK4), Kp swept")
    # best of 2 each, in alternating order, so that neither thread count gets the cold first run alone
    two6, _ = timed(lambda: rkarm.simulate_batch(sc6, ov6, threads=2))
    one6, _ = timed(lambda: rkarm.simulate_batch(sc6, ov6, threads=1), repeats=2)
    two6 = min(two6, timed(lambda: rkarm.simulate_batch(sc6, ov6, threads=2))[0])
    print(f"  rkarm 1 thread {one6:.2f} s, 2 threads {two6:.2f} s: efficiency {100 * one6 / (2 * two6):.0f} %")
    print(f"  per run {1e3 * two6 / runs:.2f} ms on 2 threads ({1e6 * two6 / runs / 3000:.2f} us per step)")


if __name__ == "__main__":
    main()
