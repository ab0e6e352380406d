"""Benchmark: a user's own right-hand side compiled by numba, against SciPy
with the same function in Python and against rkarm's built-in system, and
ensembles of it on all cores. Not a test.

Problem: Arenstorf's orbit (the restricted three-body problem, mu =
0.012277471) over one period, DOP853 at rtol = atol = 1e-10, in every row.

Single run (targets of issue 21: >= 100x SciPy's DOP853 with the Python f,
and within 1.5x of the built-in ``ThreeBody``):

- SciPy: ``scipy.integrate.solve_ivp(f, ..., method="DOP853", args=(p,))``,
  f the plain Python function ``three_body(t, y, p)``;
- rkarm, compiled: ``rkarm.compile_rhs`` of that same function (it returns
  ``np.array([...])``, which compile_rhs compiles as the tuple of its entries:
  ``rkarm._tuple_return``), of the same function compiled as written (numba
  allocates an array per call: the A/B of that rewrite), of the same formula
  returning a tuple (``three_body_tuple``: SciPy takes it too), and written in
  place (``three_body_inplace(t, y, dydt, p)``); SciPy is timed on the array
  and on the tuple form;
- rkarm, built-in: ``rkarm.systems.ThreeBody``, the same formula in Rust.

The final errors against the initial state (the orbit is periodic) are
printed beside the times, so that the ratios are at equal tolerance and
visibly at equal error.

Ensemble (targets: 10^4 runs with perturbed initial states on 2 threads at
>= 85 % parallel efficiency, and >= 500x a loop of SciPy solve_ivp calls with
the Python f, scaled from a sample):

- ``rkarm.solve_ivp_batch`` of the compiled in-place f on 1 thread and on 2;
  efficiency = t(1 thread) / (2 t(2 threads));
- SciPy's loop timed on a sample of runs and scaled to 10^4.

Closed loop ("at built-in speed" in simulate): the 2024 paper's three-link arm
(scenario baccouch2024-6.1's arm) under a joint PID towards its target, RK4
at h = 1e-3 over 10 s, with a viscous damper b on every joint:

- built-in: ``rkarm.control.PID`` with Kd + b (the damper folded into the law);
- a compiled external torque: ``PID`` with Kd, and the damper as
  ``rkarm.control.ExternalTorque`` (in place);
- a compiled law: the same PID + damper as ``rkarm.control.CompiledLaw`` (in place).

The three give the same motion to rounding; the times are printed with their
ratio to the built-in's.

Every time is the best of several repeats (the machine is shared).

    python benches/bench_compiled.py [--quick]
"""

from __future__ import annotations

import argparse
import gc
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.integrate

import rkarm
from rkarm.systems import ARENSTORF_PERIOD, ARENSTORF_Y0, ThreeBody

MU = 0.012277471
TOL = {"rtol": 1e-10, "atol": 1e-10}
TARGET_SCIPY = 100.0
TARGET_BUILTIN = 1.5
TARGET_EFFICIENCY = 0.85
TARGET_ENSEMBLE = 500.0


def three_body(t: float, y: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The restricted three-body problem, p = [mu]: numba-compatible, and SciPy's f with args=(p,)."""
    mu = p[0]
    mu1 = 1.0 - mu
    r1 = (y[0] + mu) * (y[0] + mu) + y[1] * y[1]
    r2 = (y[0] - mu1) * (y[0] - mu1) + y[1] * y[1]
    d1 = r1 * np.sqrt(r1)
    d2 = r2 * np.sqrt(r2)
    return np.array(
        [
            y[2],
            y[3],
            y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2,
            y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2,
        ]
    )


def three_body_tuple(t: float, y: np.ndarray, p: np.ndarray) -> tuple[float, float, float, float]:
    """The same formula, returning a tuple (SciPy takes it as it takes an array; numba makes no array)."""
    mu = p[0]
    mu1 = 1.0 - mu
    r1 = (y[0] + mu) * (y[0] + mu) + y[1] * y[1]
    r2 = (y[0] - mu1) * (y[0] - mu1) + y[1] * y[1]
    d1 = r1 * np.sqrt(r1)
    d2 = r2 * np.sqrt(r2)
    return (
        y[2],
        y[3],
        y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2,
        y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2,
    )


def three_body_inplace(t: float, y: np.ndarray, dydt: np.ndarray, p: np.ndarray) -> None:
    """The same formula, written into dydt."""
    mu = p[0]
    mu1 = 1.0 - mu
    r1 = (y[0] + mu) * (y[0] + mu) + y[1] * y[1]
    r2 = (y[0] - mu1) * (y[0] - mu1) + y[1] * y[1]
    d1 = r1 * np.sqrt(r1)
    d2 = r2 * np.sqrt(r2)
    dydt[0] = y[2]
    dydt[1] = y[3]
    dydt[2] = y[0] + 2.0 * y[3] - mu1 * (y[0] + mu) / d1 - mu * (y[0] - mu1) / d2
    dydt[3] = y[1] - 2.0 * y[2] - mu1 * y[1] / d1 - mu * y[1] / d2


def best(run: Callable[[], Any], repeats: int, budget: float = 0.3) -> tuple[float, Any]:
    """The best time of ``repeats`` rounds (more calls per round while one call is short), and a result."""
    out = run()
    t = time.perf_counter()
    run()
    once = max(time.perf_counter() - t, 1e-9)
    calls = max(1, int(budget / once))
    times = []
    gc.disable()
    try:
        for _ in range(repeats):
            t = time.perf_counter()
            for _ in range(calls):
                run()
            times.append((time.perf_counter() - t) / calls)
    finally:
        gc.enable()
    return min(times), out


def as_written(f: Callable[..., Any], p: np.ndarray) -> rkarm.CompiledSystem:
    """``f`` compiled without compile_rhs's rewrite of ``return np.array([...])`` to a tuple."""
    saved = rkarm.compiled.returning_tuple
    rkarm.compiled.returning_tuple = lambda fun, n: None
    try:
        return rkarm.compile_rhs(f, 4, p)
    finally:
        rkarm.compiled.returning_tuple = saved


def single_runs(repeats: int) -> dict[str, float]:
    p = np.array([MU])
    span = (0.0, ARENSTORF_PERIOD)
    forms = {"returns an array": three_body, "returns a tuple": three_body_tuple, "in place": three_body_inplace}
    compiled = {form: rkarm.compile_rhs(f, 4, p) for form, f in forms.items()}
    compiled["returns an array, as written"] = as_written(three_body, p)
    rows: dict[str, Callable[[], np.ndarray]] = {}
    for form in ("returns an array", "returns a tuple"):
        rows[f"SciPy DOP853, Python f ({form})"] = lambda f=forms[form]: scipy.integrate.solve_ivp(
            f, span, ARENSTORF_Y0, method="DOP853", args=(p,), **TOL
        ).y[:, -1]
    for form, system in compiled.items():
        rows[f"rkarm DOP853, compiled f ({form})"] = lambda s=system: rkarm.solve_ivp(
            s, span, ARENSTORF_Y0, method="DOP853", **TOL
        ).y[:, -1]
    builtin = ThreeBody(MU)
    rows["rkarm DOP853, built-in ThreeBody"] = lambda: rkarm.solve_ivp(
        builtin, span, ARENSTORF_Y0, method="DOP853", **TOL
    ).y[:, -1]
    times = {}
    print("single run, Arenstorf over one period, DOP853 at rtol = atol = 1e-10")
    print(f"{'':58} {'time':>11} {'error':>9}")
    for name, run in rows.items():
        times[name], y_end = best(run, repeats if "SciPy" not in name else max(3, repeats // 2))
        print(f"{name:58} {times[name] * 1e3:8.3f} ms {np.abs(y_end - ARENSTORF_Y0).max():9.2e}")
    builtin_t = times["rkarm DOP853, built-in ThreeBody"]
    for form in compiled:
        t = times[f"rkarm DOP853, compiled f ({form})"]
        # the in-place form does not run under SciPy: its Python twin is the array form
        twin = "returns a tuple" if form == "returns a tuple" else "returns an array"
        scipy_t = times[f"SciPy DOP853, Python f ({twin})"]
        print(
            f"compiled f ({form}): {scipy_t / t:6.1f}x SciPy (target >= {TARGET_SCIPY:.0f}x: "
            f"{'met' if scipy_t / t >= TARGET_SCIPY else 'NOT met'}), {t / builtin_t:4.2f}x the built-in's time "
            f"(target <= {TARGET_BUILTIN}x: {'met' if t / builtin_t <= TARGET_BUILTIN else 'NOT met'})"
        )
    return times


def ensemble(count: int, sample: int, repeats: int) -> None:
    rng = np.random.default_rng(21)
    starts = ARENSTORF_Y0 + rng.normal(0.0, 1e-6, (count, 4))
    p = np.array([MU])
    span = (0.0, ARENSTORF_PERIOD)
    inplace = rkarm.compile_rhs(three_body_inplace, 4, p)

    def batch(threads: int) -> rkarm.EnsembleResult:
        return rkarm.solve_ivp_batch(inplace, span, starts, method="DOP853", threads=threads, **TOL)

    t1, res = best(lambda: batch(1), repeats, budget=0.0)
    t2, _ = best(lambda: batch(2), repeats, budget=0.0)
    picked = starts[:: max(1, count // sample)][:sample]
    scipy_t, _ = best(
        lambda: [scipy.integrate.solve_ivp(three_body, span, y0, method="DOP853", args=(p,), **TOL) for y0 in picked],
        max(1, repeats // 2),
        budget=0.0,
    )
    scipy_scaled = scipy_t / len(picked) * count
    efficiency = t1 / (2 * t2)
    print(f"\nensemble of {count} runs, perturbed initial states (sigma 1e-6), DOP853 at 1e-10, {os.cpu_count()} cores")
    print(f"  rkarm.solve_ivp_batch, 1 thread : {t1:8.3f} s ({t1 / count * 1e6:.1f} us per run)")
    print(f"  rkarm.solve_ivp_batch, 2 threads: {t2:8.3f} s; parallel efficiency {efficiency * 100:.0f} %")
    print(f"  SciPy solve_ivp loop, Python f  : {scipy_scaled:8.1f} s (scaled from {len(picked)} runs)")
    print(f"  statuses: {np.bincount(res.status + 2, minlength=3)[::-1].tolist()} (finished, failed, interrupted)")
    print(
        f"efficiency {efficiency * 100:.0f} % (target >= {TARGET_EFFICIENCY * 100:.0f} %: "
        f"{'met' if efficiency >= TARGET_EFFICIENCY else 'NOT met'}); "
        f"{scipy_scaled / t2:.0f}x SciPy's loop on 2 threads (target >= {TARGET_ENSEMBLE:.0f}x: "
        f"{'met' if scipy_scaled / t2 >= TARGET_ENSEMBLE else 'NOT met'})"
    )


def pid_damped_law(
    t: float,
    theta: np.ndarray,
    dtheta: np.ndarray,
    theta_d: np.ndarray,
    dtheta_d: np.ndarray,
    ddtheta_d: np.ndarray,
    x: np.ndarray,
    tau: np.ndarray,
    p: np.ndarray,
) -> None:
    for i in range(theta.size):
        tau[i] = p[0] * (theta_d[i] - theta[i]) + p[1] * (dtheta_d[i] - dtheta[i]) + p[2] * x[i] - p[3] * dtheta[i]


def damper(t: float, theta: np.ndarray, dtheta: np.ndarray, tau: np.ndarray, p: np.ndarray) -> None:
    for i in range(theta.size):
        tau[i] = -p[0] * dtheta[i]


def closed_loop(repeats: int) -> None:
    sc = rkarm.load_scenario("baccouch2024-6.1")
    arm, target, theta0 = sc.chain, sc.controller.target, sc.theta0
    kp, kd, ki, b = 60.0, 20.0, 5.0, 4.0
    run = {"theta0": theta0, "method": "RK4", "h": 1e-3}
    span = (0.0, 10.0)
    rows: dict[str, Callable[[], Any]] = {
        "built-in PID, Kd + b": lambda: rkarm.simulate(
            arm, rkarm.control.PID(target, kp=kp, kd=kd + b, ki=ki), span, **run
        ),
        "built-in PID + compiled external damper": lambda: rkarm.simulate(
            arm,
            rkarm.control.PID(target, kp=kp, kd=kd, ki=ki),
            span,
            external_torque=rkarm.control.ExternalTorque(damper, (b,)),
            **run,
        ),
        "compiled law (PID + damper)": lambda: rkarm.simulate(
            arm, rkarm.control.CompiledLaw(target=target, fun=pid_damped_law, params=(kp, kd, ki, b)), span, **run
        ),
    }
    print(f"\nclosed loop, the 2024 paper's 3-link arm under PID with a damper, RK4 h = 1e-3 over {span[1]:g} s")
    times, ends = {}, {}
    for name, f in rows.items():
        times[name], tr = best(f, repeats, budget=0.0)
        ends[name] = tr.theta[-1]
    base = "built-in PID, Kd + b"
    for name in rows:
        diff = np.abs(ends[name] - ends[base]).max()
        ratio = times[name] / times[base]
        print(f"  {name:42} {times[name] * 1e3:8.2f} ms  {ratio:4.2f}x built-in  (|dtheta| {diff:.1e})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer repeats and a smaller ensemble")
    args = parser.parse_args()
    repeats = 3 if args.quick else 7
    single_runs(repeats)
    closed_loop(repeats)
    ensemble(1000 if args.quick else 10_000, 10 if args.quick else 40, 2 if args.quick else 3)


if __name__ == "__main__":
    main()
