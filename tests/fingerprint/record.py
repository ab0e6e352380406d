"""The numbers of rkarm's public API on a fixed set of problems (issue 17: refactors keep the numbers).

:func:`fingerprint` runs, through ``import rkarm`` only:

- ``fixed/<problem>/<method>``: every registry method at a fixed step with output at every step, on
  the Kepler problem (built-in, e = 0.3), the Riccati equation x' = -2 t x^2 (a Python f, x = 1/(1 + t^2),
  with ``jac`` and ``dfdt`` so that the limiting formulas get an exact y'') and the free two-link chain
  (built-in, exact y'' by dual numbers); ``fixed-quotient/``: the limiting formulas on Kepler, which has
  no exact y'', with the central and the forward difference quotient;
- ``adaptive/<problem>/<method>``: every method with error control (rtol 1e-6, atol 1e-9, a given first
  step: FIRST_STEP says why), dense output and one event (a built-in linear event on Kepler, a Python
  event on Riccati): counts, event times and states, the end state, the dense solution at a few times;
- ``fixed-options/``, ``adaptive-options/<label>/<method>``: t_eval (fixed and adaptive), backward, step
  doubling, another controller, max_step, a terminal event, and Hairer's starting step (counts only);
- ``scenario/<name>``: every shipped scenario over its own span (``rkarm.simulate``; the reduced arm and
  a system through their ``.simulate()``, since ``rkarm.simulate`` takes neither), ``scenario-variant/``:
  example 6.1 sampled-and-held, and ``adaptive-scenario/``: example 6.1 with error control;
- ``batch/``: ``rkarm.simulate_batch`` over three gains of example 6.1;
- ``models/``: the planar chain (n = 2, 3, 6; every algorithm), the two-link arm, the reduced linear arm;
- ``analysis/<method>``: computed order, stages, stability polynomial (exact), intervals, error constant.

The result has sections by how tests/test_fingerprint.py compares them: ``float`` (repr strings, or nested
lists of them, so that nothing is lost; 1e-12 relative, looser for adaptive runs and difference quotients:
the test's LOOSER), ``int`` (counts and statuses, exactly) and ``exact`` (fractions, exception class
names, exactly). ``scale`` gives, for the float keys whose entries can be differences of nearly equal
numbers, the magnitude they are differences of, and the tolerance is relative to it: a state on the
largest entry of its run (a component passing near 0, a settled loop's rates and torques of 1e-14 ..
1e-11), a steady-state error on 1 rad, an overshoot on 100 %, the two-link terms on the largest term
(D111, D212, D222 are 0 by cancellation). These choices were measured: perturbing the initial states by
2e-16 .. 1e-14 (relative) moves no float by more than the test allows, and no count. ``slow`` lists the
keys that the test recomputes only with ``RKARM_FINGERPRINT_FULL=1`` (mpmath root finding on the stability
polynomials of DOP853 and Vern9, Vern9's exact error constant: tens of seconds on their own).

Nothing recorded here varies from run to run: two recordings are byte for byte the same (a batch runs on
all cores, and its results do not depend on the schedule). Wall times and progress bars are not recorded.

``python tests/fingerprint/record.py --write`` writes ``tests/data/fingerprint.json``; do it only in a
commit of its own whose message says why the numbers moved.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

import rkarm
from rkarm import analysis
from rkarm.models import ALGORITHMS, LinearArm, PlanarChain, TwoLinkArm
from rkarm.models.chain import Algorithm

DATA = Path(__file__).resolve().parent.parent / "data" / "fingerprint.json"
FORMAT = 1

#: (method, what) pairs whose analysis takes seconds (exact polynomials of degree 24-32, 40-digit tableaux).
SLOW_ANALYSIS = {
    ("DOP853", "stability_interval_real"),
    ("DOP853", "stability_interval_imag"),
    ("Vern9", "stability_interval_real"),
    ("Vern9", "stability_interval_imag"),
    ("Vern9", "error_constant"),
}


class Recorder:
    """Collects values under slash-separated keys, by kind."""

    def __init__(self, full: bool) -> None:
        self.full = full
        self.sections: dict[str, dict[str, Any]] = {"float": {}, "int": {}, "exact": {}, "scale": {}}
        self.slow: list[str] = []

    def float(self, key: str, value: Any, *, scale: float | None = None) -> None:
        self.sections["float"][key] = _float_reprs(value)
        if scale is not None:
            self.sections["scale"][key] = repr(float(scale))

    def int(self, key: str, value: Any) -> None:
        arr = np.asarray(value)
        self.sections["int"][key] = int(arr) if arr.ndim == 0 else arr.astype(np.int64).tolist()

    def exact(self, key: str, value: Any) -> None:
        self.sections["exact"][key] = str(value) if isinstance(value, str) else [str(v) for v in value]

    def attempt(self, kind: str, key: str, compute: Callable[[], Any]) -> None:
        """Record ``compute()``, or the class of the exception it raises (under ``exact``)."""
        try:
            value = compute()
        except rkarm.errors.RkarmError as e:
            self.exact(key + "/raises", type(e).__name__)
            return
        getattr(self, kind)(key, value)

    def result(self) -> dict[str, Any]:
        return {"format": FORMAT, **self.sections, "slow": sorted(self.slow)}


def _float_reprs(value: Any) -> Any:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return repr(float(arr))
    return np.vectorize(lambda x: repr(float(x)), otypes=[object])(arr).tolist()


def _largest(values: Any) -> float:
    """The largest magnitude in an array: the scale of its entries that are differences of large numbers."""
    return float(np.nanmax(np.abs(values)))


def _samples(n: int) -> list[int]:
    """A few record indices: the first step, the middle, the last."""
    return sorted({min(1, n - 1), n // 2, n - 1})


# -- the problems -------------------------------------------------------------------------------------------


def _riccati(t: float, y: np.ndarray) -> np.ndarray:
    return np.asarray(-2.0 * t * y * y, dtype=np.float64)


def _riccati_jac(t: float, y: np.ndarray) -> np.ndarray:
    return np.array([[-4.0 * t * y[0]]])


def _riccati_dfdt(t: float, y: np.ndarray) -> np.ndarray:
    return np.asarray(-2.0 * y * y, dtype=np.float64)


def _riccati_event(t: float, y: np.ndarray) -> float:
    return float(y[0] - 0.5)  # x = 1/2 at t = 1


_CHAIN2 = PlanarChain([1.0, 0.8], [1.0, 0.7])


def _problems() -> dict[str, dict[str, Any]]:
    """name -> solve_ivp arguments (shared by every method), the y'' route of the limiting formulas, and
    which families run on it at fixed steps (``only`` or ``skip``) under which key (``prefix``)."""
    kepler = rkarm.systems.Kepler()
    y0 = kepler.initial_state(0.3)
    # Kepler has no exact y'': at fixed steps the limiting formulas run on it with a difference quotient,
    # whose round-off (eps/d, d = eps^(1/2) or eps^(1/3)) makes them reproducible to about 1e-10 only
    # under changes of rounding, so they have keys of their own ("fixed-quotient/")
    quotient = {"fun": kepler, "y0": y0, "only": "limiting", "prefix": "fixed-quotient"}
    return {
        "kepler": {"fun": kepler, "y0": y0, "second_derivative": "central", "skip": "limiting"},
        "kepler-central": {**quotient, "second_derivative": "central"},
        "kepler-forward": {**quotient, "second_derivative": "forward"},
        "riccati": {"fun": _riccati, "y0": np.array([1.0]), "jac": _riccati_jac, "dfdt": _riccati_dfdt},
        "chain2": {"fun": _CHAIN2.system(), "y0": _CHAIN2.state([0.3, -0.2], [0.0, 0.5])},
    }


FIXED = {name: ((0.0, 2.0), 0.05) for name in ("kepler", "kepler-central", "kepler-forward")}
FIXED["riccati"] = ((0.0, 2.0), 0.1)
FIXED["chain2"] = ((0.0, 1.0), 0.02)
ADAPTIVE = {"kepler": (0.0, 4.0), "riccati": (0.0, 2.0)}
DENSE_TIMES = {"kepler": [0.5, 1.7, 3.3], "riccati": [0.3, 1.1, 1.9]}


def _call_args(problem: dict[str, Any], m: rkarm.Method) -> dict[str, Any]:
    kw: dict[str, Any] = {k: problem[k] for k in ("jac", "dfdt") if k in problem}
    if m.family == "limiting" and "second_derivative" in problem:
        kw["second_derivative"] = problem["second_derivative"]
    return kw


def _applies(problem: dict[str, Any], m: rkarm.Method) -> bool:
    return problem.get("only", m.family) == m.family and problem.get("skip") != m.family


def _record_counts(rec: Recorder, key: str, r: rkarm.OdeResult) -> None:
    for name in ("nfev", "njev", "nsteps", "naccept", "nreject", "status"):
        rec.int(f"{key}/{name}", getattr(r, name))
    rec.int(f"{key}/n_points", len(r.t))
    for name in ("n_second_derivatives", "mean_fallbacks", "step_doubling"):
        rec.int(f"{key}/extra/{name}", int(r.extra[name]))


def record_fixed(rec: Recorder, names: Iterable[str]) -> None:
    for pname, problem in _problems().items():
        span, h = FIXED[pname]
        for name in names:
            m = rkarm.method(name)
            if not _applies(problem, m):
                continue
            key = f"{problem.get('prefix', 'fixed')}/{pname}/{name}"
            r = rkarm.solve_ivp(problem["fun"], span, problem["y0"], method=name, h=h, **_call_args(problem, m))
            _record_counts(rec, key, r)
            idx = _samples(len(r.t))
            rec.float(f"{key}/t_samples", r.t[idx])
            # a component passing near 0 (Kepler's q2 = -0.02) is compared on the size of the state: the
            # stage sums of a tableau with large coefficients (Vern6) leave round-off of that size
            scale = _largest(r.y)
            rec.float(f"{key}/y_samples", r.y[:, idx], scale=scale)
            rec.float(f"{key}/y_final", r.y[:, -1], scale=scale)


def record_adaptive(rec: Recorder, names: Iterable[str]) -> None:
    problems = _problems()
    events = {"kepler": rkarm.events.crossing(0, 0.0), "riccati": _riccati_event}
    for pname, span in ADAPTIVE.items():
        problem = problems[pname]
        for name in names:
            m = rkarm.method(name)
            key = f"adaptive/{pname}/{name}"
            r = rkarm.solve_ivp(
                problem["fun"],
                span,
                problem["y0"],
                method=name,
                rtol=1e-6,
                atol=1e-9,
                first_step=FIRST_STEP[pname],
                dense_output=True,
                events=events[pname],
                **_call_args(problem, m),
            )
            _record_counts(rec, key, r)
            assert r.t_events is not None and r.y_events is not None
            rec.int(f"{key}/n_events", len(r.t_events[0]))
            rec.float(f"{key}/t_events", r.t_events[0])
            # the crossing component is 0 to round-off at the event: compare it on the state's scale
            rec.float(f"{key}/y_events", r.y_events[0], scale=_largest(r.y_events[0]))
            rec.float(f"{key}/t_final", r.t[-1])
            rec.float(f"{key}/y_final", r.y[:, -1], scale=_largest(r.y))
            rec.float(f"{key}/dense", r.sol(np.array(DENSE_TIMES[pname])), scale=_largest(r.y))


#: The first step of the adaptive runs. Hairer's starting step (HINIT) is tiny at rtol 1e-6 (5.8e-4 on
#: Kepler), so the error estimates of the first steps are round-off, and a perturbation of y0 by 1e-14
#: moves the later step sizes by up to 1e-3 relative (RK6, LF7) and can change the step counts (Vern6,
#: Vern9). From a first step of 0.1 (0.05 on Riccati) the step sequence is a smooth function of the data.
#: HINIT itself is recorded by "adaptive-options/hinit": its counts and the step it chooses.
FIRST_STEP = {"kepler": 0.1, "riccati": 0.05}

#: solve_ivp options beside the defaults, on Kepler: (method, keyword arguments). Fixed steps with t_eval
#: insert the times as step boundaries; adaptive t_eval evaluates the dense output. The tolerances are
#: ones at which round-off moves these runs by less than 1e-9 (Vern7 with a terminal event at rtol 1e-8,
#: or Tsit5 with step doubling, move by up to 6e-7 and 5e-8 under perturbations of y0 by 1e-15).
OPTIONS: dict[str, tuple[str, dict[str, Any]]] = {
    "fixed-options/t_eval": ("RK4", {"h": 0.1, "t_eval": [0.25, 1.0, 1.33, 3.0]}),
    "adaptive-options/t_eval": ("DOP853", {"rtol": 1e-8, "atol": 1e-10, "t_eval": [0.25, 1.0, 1.33, 3.0]}),
    "adaptive-options/backward": ("DOPRI5", {"rtol": 1e-6, "atol": 1e-9, "backward": True}),
    "adaptive-options/doubling": ("DOPRI5", {"rtol": 1e-5, "atol": 1e-8, "error_estimate": "doubling"}),
    "adaptive-options/doubling-extrapolate": (
        "RK4",
        {"rtol": 1e-6, "atol": 1e-9, "error_estimate": "doubling-extrapolate"},
    ),
    "adaptive-options/scipy-controller": ("DOPRI5", {"rtol": 1e-6, "atol": 1e-9, "controller": "scipy"}),
    "adaptive-options/max-step": ("Tsit5", {"rtol": 1e-6, "atol": 1e-9, "max_step": 0.2}),
    "adaptive-options/terminal-event": ("DOPRI5", {"rtol": 1e-6, "atol": 1e-8, "terminal": True}),
}
HINIT_METHODS = ("DOPRI5", "DOP853", "RK4")


def record_options(rec: Recorder) -> None:
    kepler = rkarm.systems.Kepler()
    y0 = kepler.initial_state(0.3)
    for label, (name, options) in OPTIONS.items():
        kw = dict(options)
        span = (4.0, 0.0) if kw.pop("backward", False) else (0.0, 4.0)
        if kw.pop("terminal", False):
            kw["events"] = rkarm.events.crossing(0, 0.0, terminal=True, direction=-1.0)
        if "h" not in kw:
            kw["first_step"] = FIRST_STEP["kepler"]
        key = f"{label}/{name}"
        r = rkarm.solve_ivp(kepler, span, y0, method=name, **kw)
        _record_counts(rec, key, r)
        idx = _samples(len(r.t)) if "t_eval" not in kw else slice(None)
        rec.float(f"{key}/t", r.t[idx])
        # on the size of the state, as in record_fixed (and a terminal event ends the run on the crossing,
        # whose component is then 0 to round-off)
        rec.float(f"{key}/y", r.y[:, idx], scale=_largest(r.y))
    for name in HINIT_METHODS:
        key = f"adaptive-options/hinit/{name}"
        r = rkarm.solve_ivp(kepler, (0.0, 4.0), y0, method=name, rtol=1e-6, atol=1e-9)
        _record_counts(rec, key, r)
        rec.float(f"{key}/first_step", r.t[1] - r.t[0])


# -- scenarios and batches ----------------------------------------------------------------------------------


def _record_trajectory(rec: Recorder, key: str, tr: rkarm.Trajectory) -> None:
    for name in ("status", "nfev", "nsteps", "samples"):
        rec.int(f"{key}/{name}", getattr(tr, name))
    for name in ("naccept", "nreject"):
        rec.int(f"{key}/{name}", tr.extra[name])
    rec.float(f"{key}/t_stop", tr.extra["t_stop"])
    rec.int(f"{key}/n_records", len(tr.t))
    idx = _samples(len(tr.t))
    rec.float(f"{key}/t_samples", tr.t[idx])
    series = {name: getattr(tr, name) for name in ("theta", "dtheta", "integral", "tau", "tau_hat", "energy")}
    # a settled loop's rates and torques are round-off (1e-14 .. 1e-11) late in the run: compare them on
    # the largest value of the run; the integral of an error that is round-off all along (computed torque
    # on its path) on the scale of the angles it integrates the differences of, times the duration
    scales = {name: _largest(v) for name, v in series.items() if v is not None}
    scales["integral"] = max(scales["integral"], scales["theta"] * float(tr.t[-1] - tr.t[0]))
    for name, values in series.items():
        if values is not None:
            rec.float(f"{key}/{name}_samples", values[idx], scale=scales[name])
    rec.float(f"{key}/theta_final", tr.theta[-1], scale=_largest(tr.theta))
    rec.float(f"{key}/tau_final", tr.tau[-1], scale=_largest(tr.tau))
    # the IAE of a joint held where it starts (its error round-off all along) on the integral's scale
    metrics = {k: [row[k] for row in tr.metrics()] for k in tr.metrics()[0]}
    _record_metrics(rec, f"{key}/metrics", metrics, {"iae": scales["integral"]})


#: Metrics that are differences of nearly equal numbers, and the magnitude they are differences of:
#: |theta_f - theta| of a settled joint is about 1e-12 rad, an overshoot of a monotone approach 0 %.
METRIC_SCALES = {"steady_state_error": 1.0, "overshoot_percent": 100.0}


def _record_metrics(rec: Recorder, key: str, metrics: dict[str, Any], scales: dict[str, float] | None = None) -> None:
    scales = {**METRIC_SCALES, **(scales or {})}
    for name, values in metrics.items():
        rec.float(f"{key}/{name}", values, scale=scales.get(name))


def record_scenarios(rec: Recorder) -> None:
    for name in rkarm.scenarios.names():
        sc = rkarm.load_scenario(name)
        key = f"scenario/{name}"
        if isinstance(sc, rkarm.scenarios.ReducedArmScenario):
            run = sc.simulate()
            rec.int(f"{key}/status", run.status)
            rec.int(f"{key}/n_records", len(run.t))
            idx = _samples(len(run.t))
            rec.float(f"{key}/t_samples", run.t[idx])
            rec.float(f"{key}/e_samples", run.e[idx])
            rec.float(f"{key}/exact_samples", run.exact[idx])
            continue
        if isinstance(sc, rkarm.scenarios.SystemScenario):
            srun = sc.simulate()
            rec.int(f"{key}/status", srun.status)
            rec.int(f"{key}/nfev", srun.nfev)
            rec.int(f"{key}/n_records", len(srun.t))
            idx = _samples(len(srun.t))
            rec.float(f"{key}/t_samples", srun.t[idx])
            rec.float(f"{key}/y_samples", srun.y[idx], scale=float(np.abs(srun.y).max()))
            continue
        _record_trajectory(rec, key, rkarm.simulate(sc))
    base = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
    # a first step of its own, as for the adaptive runs of solve_ivp (FIRST_STEP)
    adaptive = rkarm.simulate(base, rtol=1e-6, atol=1e-9, first_step=0.01)
    _record_trajectory(rec, "adaptive-scenario/baccouch2024-6.1", adaptive)
    sampled = base.with_overrides({"controller.period": 0.05})
    _record_trajectory(rec, "scenario-variant/6.1-sampled", rkarm.simulate(sampled))


def record_batch(rec: Recorder) -> None:
    base = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 5.0]})
    gains = {"controller.kp": [[k] * 3 for k in (20.0, 30.0, 40.0)]}
    b = rkarm.simulate_batch(base, gains, t_eval=[1.0, 2.5, 5.0])
    key = "batch/6.1-kp"
    rec.int(f"{key}/status", b.status)
    rec.int(f"{key}/nsteps", b.nsteps)
    rec.float(f"{key}/t_stop", b.t_stop)
    rec.float(f"{key}/final_state", b.final_state, scale=_largest(b.final_state))
    assert b.theta is not None and b.tau is not None
    rec.float(f"{key}/theta", b.theta, scale=_largest(b.theta))
    rec.float(f"{key}/tau", b.tau, scale=_largest(b.tau))
    _record_metrics(rec, f"{key}/metrics", b.metrics)


# -- models -------------------------------------------------------------------------------------------------


def _chain_state(n: int) -> tuple[PlanarChain, dict[str, np.ndarray]]:
    k = np.arange(n, dtype=np.float64)
    arm = PlanarChain(1.0 + 0.25 * k[::-1], 1.0 - 0.1 * k)
    state = {
        "theta": 0.3 + 0.45 * np.sin(1.0 + 1.7 * k),
        "dtheta": 0.2 - 0.35 * np.cos(0.5 + 2.3 * k),
        "tau": 1.5 * np.cos(0.7 * k) - 0.5,
        "ddtheta": 0.4 * np.sin(2.0 - k),
    }
    return arm, state


#: Every algorithm of the chain (rkarm.models.ALGORITHMS), typed; a new one fails the assertion below.
CHAIN_ALGORITHMS: tuple[Algorithm, ...] = ("auto", "recursive", "cholesky")


def record_models(rec: Recorder) -> None:
    assert set(CHAIN_ALGORITHMS) == set(ALGORITHMS), f"add the new algorithms of {ALGORITHMS} to CHAIN_ALGORITHMS"
    for n in (2, 3, 6):
        arm, s = _chain_state(n)
        th, dth, tau = s["theta"], s["dtheta"], s["tau"]
        key = f"models/chain{n}"
        rec.float(f"{key}/mass_matrix", arm.mass_matrix(th))
        rec.float(f"{key}/bias", arm.bias(th, dth))
        rec.float(f"{key}/gravity", arm.gravity(th))
        rec.float(f"{key}/inverse_dynamics", arm.inverse_dynamics(th, dth, s["ddtheta"]))
        rec.float(f"{key}/energy", arm.energy(th, dth))
        rec.float(f"{key}/positions", arm.positions(th))
        rec.float(f"{key}/velocities", arm.velocities(th, dth))
        for alg in CHAIN_ALGORITHMS:
            rec.float(f"{key}/forward_dynamics/{alg}", arm.forward_dynamics(th, dth, tau, algorithm=alg))
            rec.float(f"{key}/state_jacobian/{alg}", arm.state_jacobian(th, dth, tau, algorithm=alg))
            rec.float(f"{key}/input_jacobian/{alg}", arm.input_jacobian(th, dth, tau, algorithm=alg))
        batch = np.stack([th, th[::-1]]), np.stack([dth, -dth])
        rec.float(f"{key}/batch/forward_dynamics", arm.forward_dynamics(*batch))
        rec.float(f"{key}/batch/mass_matrix", arm.mass_matrix(batch[0]))
    two = TwoLinkArm()
    q, dq, T = np.array([0.3, 0.5]), np.array([-0.4, 0.9]), np.array([12.0, -3.0])
    rec.float("models/two-link/mass_matrix", two.mass_matrix(q))
    rec.float("models/two-link/forward_dynamics", two.forward_dynamics(q, dq, T))
    rec.float("models/two-link/inverse_dynamics", two.inverse_dynamics(q, dq, np.array([0.7, -1.1])))
    rec.float("models/two-link/energy", two.energy(q, dq))
    for which, terms in (("terms", two.terms(q)), ("printed_terms", two.printed_terms(q))):
        values = terms.as_dict()
        # D111, D212, D222 vanish for this arm by cancellation: compare them on the scale of the terms
        scale = max(abs(float(v)) for v in values.values())
        for name, v in values.items():
            rec.float(f"models/two-link/{which}/{name}", v, scale=scale)
    lin = LinearArm.paper()
    rec.float("models/linear-arm/exact", lin.exact(np.array([0.0, 0.5, 1.0, 2.5, 5.0])))
    for name, v in lin.closed_form().values().items():
        rec.float(f"models/linear-arm/closed_form/{name}", v)


# -- analysis -----------------------------------------------------------------------------------------------


def record_analysis(rec: Recorder, names: Iterable[str]) -> None:
    for name in names:
        _record_method_analysis(rec, name)


def _record_method_analysis(rec: Recorder, name: str) -> None:
    m = rkarm.method(name)
    key = f"analysis/{name}"
    rec.exact(f"{key}/family", m.family)
    rec.int(f"{key}/stages", m.stages)
    rec.int(f"{key}/order", m.order)
    rec.int(f"{key}/claimed_order", m.claimed_order)
    rec.int(f"{key}/embedded_orders", [e.order for e in m.embedded])
    rec.int(f"{key}/fsal", int(m.fsal))
    rec.attempt("int", f"{key}/analysis_order", lambda: analysis.order(m))
    rec.attempt("exact", f"{key}/stability_polynomial", lambda: analysis.stability_polynomial(m))
    if m.family == "nonlinear-mean":
        rec.attempt("exact", f"{key}/mean_stability_rational", lambda: _rational(m))
    slow: dict[str, tuple[str, Callable[[], Any]]] = {
        "stability_interval_real": ("float", lambda: analysis.stability_interval(m, "real")),
        "stability_interval_imag": ("float", lambda: analysis.stability_interval(m, "imag")),
        "error_constant": ("float", lambda: analysis.error_constant(m)),
    }
    for what, (kind, compute) in slow.items():
        if (name, what) in SLOW_ANALYSIS:
            rec.slow.append(f"{key}/{what}")
            if not rec.full:
                continue
        rec.attempt(kind, f"{key}/{what}", compute)


def _rational(m: rkarm.Method) -> list[str]:
    num, den = analysis.mean_stability_rational(m)
    return [f"num:{c}" for c in num] + [f"den:{c}" for c in den]


def fingerprint(full: bool = True) -> dict[str, Any]:
    """The numbers (module docstring). ``full=False`` skips the keys listed under ``slow``."""
    rec = Recorder(full)
    names = rkarm.methods()
    with warnings.catch_warnings():
        # the nonlinear means' fallbacks warn; their count is recorded (extra/mean_fallbacks)
        warnings.simplefilter("ignore", RuntimeWarning)
        record_fixed(rec, names)
        record_adaptive(rec, names)
        record_options(rec)
        record_scenarios(rec)
        record_batch(rec)
    record_models(rec)
    record_analysis(rec, names)
    return rec.result()


def dumps(fp: dict[str, Any]) -> str:
    return json.dumps(fp, sort_keys=True, indent=1) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="write tests/data/fingerprint.json")
    parser.add_argument("--out", type=Path, help="write to this file instead")
    args = parser.parse_args(argv)
    text = dumps(fingerprint())
    if args.write or args.out:
        path = args.out or DATA
        path.write_text(text)
        print(f"wrote {path}")
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
