"""Closed-loop simulation of the planar n-link arm: :func:`simulate` and the
:class:`Trajectory` it returns.

The whole run (the integration, the controller at every stage or every
sample, the torques at the recorded times) happens in the Rust core with the
GIL released; Python only assembles the arrays. Arrays of a trajectory are
time-major: ``theta[k, i]`` is joint i at ``t[k]``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _checks as checks
from . import _core
from .control import Controller, ExternalTorque
from .errors import Interrupted, InvalidArgumentError
from .ivp import CONTROLLERS, _as_span, _as_times, _resolve_method, output_limit
from .methods import Method
from .models import ArmModel, check_arm

if TYPE_CHECKING:
    from .scenarios import Scenario

__all__ = ["METRIC_NAMES", "LimitCrossing", "Trajectory", "limit_crossings", "simulate"]

Array = NDArray[np.float64]

#: The per-joint figures of :meth:`Trajectory.metrics` (docs/control.md defines them).
METRIC_NAMES = ("rise_time", "settling_time", "overshoot_percent", "steady_state_error", "peak_torque", "iae")


@dataclass(frozen=True)
class LimitCrossing:
    """A joint's first record outside the position limits its arm declares (a URDF ``<limit>``):
    the joint's index and name, the bound crossed ("lower" or "upper") and its value, and the
    time and position of that record."""

    joint: int
    name: str
    bound: str
    limit: float
    t: float
    value: float


def limit_crossings(chain: ArmModel, t: Array, theta: Array) -> list[LimitCrossing]:
    """Each joint's first record outside its declared position limits (arms without declared
    limits, such as the planar chain, have none). The run itself does not stop there: the
    dynamics have no joint stops."""
    joints = getattr(chain, "joints", None)
    out: list[LimitCrossing] = []
    if not joints or theta.size == 0:
        return out
    for i, j in enumerate(joints):
        for bound, limit, outside in (
            ("lower", j.lower, theta[:, i] < j.lower),
            ("upper", j.upper, theta[:, i] > j.upper),
        ):
            if math.isfinite(limit) and outside.any():
                k = int(np.argmax(outside))
                out.append(LimitCrossing(i, j.name, bound, float(limit), float(t[k]), float(theta[k, i])))
    return sorted(out, key=lambda c: (c.t, c.joint))


@dataclass
class Trajectory:
    """A closed-loop run. Arrays are time-major, shape ``(m, n)`` for m records of n joints.

    Attributes
    ----------
    t : (m,)
    theta, dtheta, ddtheta : (m, n)
        Absolute angles, their rates and accelerations (``ddtheta`` from the plant's
        forward dynamics under the torque that acts at ``t``).
    integral : (m, n)
        The integral state x (the PID's ``x``; it integrates the error for every law).
    reference : (m, n)
        ``theta_d(t)``.
    error : (m, n)
        ``theta_d(t) - theta``.
    tau : (m, n)
        The applied generalized forces (after any torque limit; the held torque of a
        sampled controller).
    tau_hat : (m, n) or None
        The paper's PID only: ``tau_hat``, with ``tau = M(theta) tau_hat`` when no limit binds.
    energy : (m,)
        Kinetic plus potential energy of the arm.
    end_effector : (m, 2)
        The tip of the last link.
    status, message, success
        0 finished, -1 stopped (divergence, non-finite state: the records up to there are
        kept), as in SciPy's results.
    limits_crossed : list of LimitCrossing
        Each joint's first record outside the position limits the arm declares (a URDF arm's
        ``<limit>``; a warning says so too). Empty when every record is within them.
    """

    chain: ArmModel
    controller: Controller
    method: str
    t: Array
    theta: Array
    dtheta: Array
    ddtheta: Array
    integral: Array
    reference: Array
    tau: Array
    tau_hat: Array | None
    status: int
    message: str
    nfev: int
    nsteps: int
    samples: int
    h: float | None = None
    rtol: float | None = None
    name: str = "simulation"
    extra: dict[str, Any] = field(default_factory=dict)
    limits_crossed: list[LimitCrossing] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.theta.shape[1])

    @property
    def success(self) -> bool:
        return self.status >= 0

    @property
    def error(self) -> Array:
        return self.reference - self.theta

    @property
    def target(self) -> Array:
        """The final reference value, shape ``(n,)``."""
        return np.asarray(self.controller.target, dtype=np.float64)

    @property
    def sampling(self) -> str:
        return self.controller.sampling

    @property
    def energy(self) -> Array:
        return np.asarray(self.chain.energy(self.theta, self.dtheta), dtype=np.float64)

    @property
    def positions(self) -> Array:
        """The far end of every link in the drawing's plane (x, y), shape ``(m, n, 2)``: the arm's
        frame origins after the base (the base is at the origin); for the planar chain, the masses."""
        return np.asarray(self.chain.frame_origins(self.theta), dtype=np.float64)[..., 1:, :2]

    @property
    def end_effector(self) -> Array:
        return np.asarray(self.chain.frame_origins(self.theta), dtype=np.float64)[..., -1, :2]

    def metrics(self) -> list[dict[str, float]]:
        """Per joint: rise time (10-90 %), 2 % settling time, overshoot (%), steady-state
        error |e(t_end)|, peak |tau|, IAE, from the records (computed in the core)."""
        rows: list[dict[str, float]] = _core.control_metrics(
            self.t, np.ascontiguousarray(self.theta), np.ascontiguousarray(self.tau), self.target.tolist()
        )
        return rows

    def metrics_table(self) -> str:
        """The metrics as a Markdown table, one row per joint."""
        head = "| joint | rise time (s) | settling 2 % (s) | overshoot (%) | steady-state error | peak abs(tau) | IAE |"
        lines = [head, "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for i, r in enumerate(self.metrics()):
            cells = [f"{r[k]:.4g}" for k in METRIC_NAMES]
            lines.append(f"| {i + 1} | " + " | ".join(cells) + " |")
        return "\n".join(lines)

    def columns(self) -> dict[str, Array]:
        """Flat columns: t, then theta_i, dtheta_i, ddtheta_i, x_i, e_i, tau_i (tau_hat_i), energy,
        end-effector x and y (i from 1)."""
        cols: dict[str, Array] = {"t": self.t}
        blocks = [("theta", self.theta), ("dtheta", self.dtheta), ("ddtheta", self.ddtheta)]
        blocks += [("x", self.integral), ("e", self.error), ("tau", self.tau)]
        if self.tau_hat is not None:
            blocks.append(("tau_hat", self.tau_hat))
        for name, a in blocks:
            for i in range(self.n):
                cols[f"{name}{i + 1}"] = a[:, i]
        cols["energy"] = self.energy
        ee = self.end_effector
        cols["end_x"], cols["end_y"] = ee[:, 0], ee[:, 1]
        return cols

    def to_dataframe(self) -> Any:
        """A pandas DataFrame of :meth:`columns` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas: pip install pandas") from None
        return pd.DataFrame(self.columns())

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`columns` as CSV (full double precision); returns the path."""
        p = Path(path)
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        np.savetxt(p, data, delimiter=",", header=",".join(cols), comments="", fmt="%.17g")
        return p

    def to_parquet(self, path: str | Path) -> Path:
        """Write :meth:`columns` as Parquet (needs pyarrow)."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ImportError("to_parquet needs pyarrow: pip install pyarrow") from None
        p = Path(path)
        pq.write_table(pa.table(self.columns()), p)
        return p

    def __repr__(self) -> str:
        span = f"[{self.t[0]:g}, {self.t[-1]:g}]" if self.t.size else "[]"
        return (
            f"Trajectory({self.name!r}, n={self.n}, t in {span}, {self.t.size} records, {self.method}, "
            f"{self.controller.law}, {self.sampling}, status={self.status})"
        )


def _vector(name: str, v: ArrayLike | None, n: int) -> Array:
    if v is None:
        return np.zeros(n)
    raw = np.asarray(v)
    if raw.dtype.kind not in "biuf":
        raise InvalidArgumentError(f"{name}: must be {n} real numbers (one per joint, rad), got {v!r}")
    a = raw.astype(np.float64).reshape(-1)
    if a.shape != (n,):
        raise InvalidArgumentError(f"{name}: expected {n} entries (one per joint), got {a.size}")
    if not np.all(np.isfinite(a)):
        raise InvalidArgumentError(f"{name}: entries must be finite, got {a.tolist()}")
    return a


def adaptive_spec(
    rtol: float | None,
    atol: float | ArrayLike | None,
    dim: int,
    first_step: float | None = None,
    max_step: float = math.inf,
    max_steps: int = 10_000_000,
) -> tuple[Any, ...]:
    """The core's adaptive options for a closed loop of ``dim`` states (defaults rtol 1e-6, atol 1e-9,
    Hairer's PI controller); shared by :func:`simulate` and :func:`rkarm.simulate_batch`."""
    r = 1e-6 if rtol is None else checks.positive("rtol", rtol, "1e-6")
    raw = np.asarray(1e-9 if atol is None else atol)
    if raw.dtype.kind not in "iuf" or not np.all(np.isfinite(raw)) or np.any(raw < 0):
        raise InvalidArgumentError(f"atol: must be a non-negative real number such as 1e-9 (or {dim}), got {atol!r}")
    try:
        a = np.broadcast_to(raw.astype(np.float64), (dim,))
    except ValueError:
        raise InvalidArgumentError(
            f"atol: must be one number, or one per state component ({dim}: [x, theta, theta']), got shape {raw.shape}"
        ) from None
    first = None if first_step is None else checks.positive("first_step", first_step, "1e-3")
    top = checks.positive("max_step", max_step, "0.01 (or inf, the default)", allow_inf=True)
    return (r, a.tolist(), CONTROLLERS["hairer"], first, top, checks.count("max_steps", max_steps, "10_000_000"))


def scenario_stepping(
    sc: Scenario, h: float | None, rtol: float | None, atol: float | ArrayLike | None
) -> tuple[float | None, float | None, float | ArrayLike | None]:
    """(h, rtol, atol) of a run of ``sc`` given these overrides; h None means adaptive. A given ``h``
    fixes the step; a given ``rtol`` or ``atol`` (either alone) makes the run adaptive, the other
    tolerance taken from the scenario; with neither, the scenario's own stepping. Shared by
    :func:`simulate` and :func:`rkarm.simulate_batch`, so that both read the same arguments alike."""
    if h is not None:
        return h, None, None
    if rtol is None and atol is None:
        return sc.h, sc.rtol, sc.atol
    return None, sc.rtol if rtol is None else rtol, sc.atol if atol is None else atol


def simulate(
    arm: ArmModel | Scenario,
    controller: Controller | None = None,
    t_span: Sequence[float] | None = None,
    *,
    theta0: ArrayLike | None = None,
    dtheta0: ArrayLike | None = None,
    integral0: ArrayLike | None = None,
    method: str | Method | None = None,
    h: float | None = None,
    rtol: float | None = None,
    atol: float | ArrayLike | None = None,
    t_eval: ArrayLike | None = None,
    first_step: float | None = None,
    max_step: float = math.inf,
    max_steps: int = 10_000_000,
    progress: bool = False,
    max_output_bytes: int | None = None,
    external_torque: ExternalTorque | None = None,
) -> Trajectory:
    """Simulate the arm under a controller.

    ``simulate(arm, controller, t_span, theta0=..., method=..., h=...)``, or
    ``simulate(scenario)`` with a :class:`rkarm.scenarios.Scenario` (its arm,
    controller, initial state, method and step; keyword arguments override them).

    Parameters
    ----------
    arm : ArmModel or Scenario
        Any arm model (:class:`rkarm.models.ArmModel`: a ``PlanarChain``, say).
    controller : Controller
        :class:`rkarm.control.PaperPID`, ``PID``, ``PDGravity``, ``ComputedTorque``.
    t_span : (t0, t1), t1 > t0
    theta0, dtheta0, integral0 : array_like, shape (n,)
        The initial state [x, theta, theta'] (default zeros for rates and integral).
    method : str or Method, default "RK4"
    h : float
        Fixed step. Without it the run is adaptive with ``rtol`` (default 1e-6) and
        ``atol`` (default 1e-9). With a scenario, ``h`` or a tolerance (``rtol`` or
        ``atol``, either alone) replaces the scenario's stepping; otherwise its own is used.
    t_eval : array_like, optional
        Record only at these times (default: every step).
    progress : bool
        Show a progress bar (rich); the result is the same run's.
    max_output_bytes : int, optional
        The largest output the run may record (t, the state, the torques, theta''
        and the reference at each record; 8 bytes a value). Default: the
        environment variable ``RKARM_MAX_OUTPUT_BYTES``, else 4 GiB (half the
        machine's memory where that is less). A run known to need more (fixed
        steps, ``t_eval``, ``max_step``) is refused before it starts
        (:class:`rkarm.errors.InvalidArgumentError`, naming the size); an
        adaptive run that reaches it stops with status -1, keeping its records.
    external_torque : rkarm.control.ExternalTorque, optional
        A torque of your own on the arm besides the controller's (friction, a disturbance;
        docs/compiled.md). With a scenario, its ``[external_torque]`` unless given here. The
        recorded torque stays the controller's.

    Returns
    -------
    Trajectory
        If the arm diverges or the state becomes non-finite, the run stops there with
        ``status = -1`` and a message (also issued as a RuntimeWarning); the records up
        to that point are kept.

    Raises
    ------
    rkarm.errors.InvalidArgumentError, rkarm.errors.ShapeError
        An argument rkarm cannot use; the message names it and what to change.
    rkarm.errors.Interrupted
        On Ctrl-C, with the trajectory so far in ``.partial``.
    """
    from .scenarios import ReducedArmScenario, Scenario

    if isinstance(arm, dict | str):
        raise InvalidArgumentError(
            f"simulate: the first argument is a {type(arm).__name__}; give a Scenario (rkarm.load_scenario(...) "
            "takes a file, a shipped name or a dict and checks it) or an arm model (a PlanarChain, say) with a "
            "controller and t_span"
        )
    if isinstance(arm, ReducedArmScenario):
        raise InvalidArgumentError(
            f"{arm.name}: a reduced-arm scenario has no controller; use its .simulate() (or `rkarm run`)"
        )
    name = "simulation"
    if isinstance(arm, Scenario):
        sc = arm
        name = sc.name
        controller = controller or sc.controller
        t_span = t_span or sc.t_span
        theta0 = sc.theta0 if theta0 is None else theta0
        dtheta0 = sc.dtheta0 if dtheta0 is None else dtheta0
        integral0 = sc.integral0 if integral0 is None else integral0
        h, rtol, atol = scenario_stepping(sc, h, rtol, atol)
        method = method or sc.method
        t_eval = sc.t_eval if t_eval is None else t_eval
        external_torque = sc.external_torque if external_torque is None else external_torque
        arm = sc.chain
    if controller is None or t_span is None:
        raise InvalidArgumentError("simulate: give a controller and t_span (or a Scenario)")
    chain = check_arm("simulate: arm", arm)
    n = chain.n
    th0 = _vector("theta0", theta0, n) if theta0 is not None else None
    if th0 is None:
        raise InvalidArgumentError("theta0: the initial pose is required (one angle per joint, rad)")
    u0 = np.concatenate([_vector("integral0", integral0, n), th0, _vector("dtheta0", dtheta0, n)])
    t0, t1 = _as_span(t_span)
    m = _resolve_method("RK4" if method is None else method)
    if h is not None:
        h = checks.positive("h", h, "0.001", noun="step")
    loop = controller._core_loop(chain, th0, external_torque)
    adaptive = None if h is not None else adaptive_spec(rtol, atol, 3 * n, first_step, max_step, max_steps)
    te = None if t_eval is None else _as_times(t_eval)
    rt = None if adaptive is None else float(adaptive[0])
    limit = output_limit(max_output_bytes)
    try:
        if progress:
            raw = _run_with_progress(loop, m, (t0, t1), u0, h, adaptive, te, limit)
        else:
            raw = loop.simulate(m._core, t0, t1, u0, h, adaptive, te, limit)
    except Interrupted as exc:
        partial = exc.partial
        if isinstance(partial, _core.CoreTrajectory):
            partial = _trajectory(partial, chain, controller, m, h, rt, name, warn=False)
        raise Interrupted(str(exc), partial) from None
    try:
        return _trajectory(raw, chain, controller, m, h, rt, name)
    except KeyboardInterrupt:
        # Ctrl-C while the arrays are assembled: the run is complete, and kept
        whole = _trajectory(raw, chain, controller, m, h, rt, name, warn=False)
        message = "interrupted after the run; the whole trajectory is in the exception's .partial"
        raise Interrupted(message, whole) from None


def _run_with_progress(
    loop: _core.CoreClosedLoop,
    m: Method,
    span: tuple[float, float],
    u0: Array,
    h: float | None,
    adaptive: tuple[Any, ...] | None,
    t_eval: Array | None,
    limit: int,
) -> _core.CoreTrajectory:
    """The whole run with a progress bar: the core reports the time it has reached about every
    0.1 s, so the result is the run without the bar, step for step."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    t0, t1 = span
    columns = (TextColumn("simulating"), BarColumn(), TextColumn("t = {task.fields[t]:.3g}"), TimeRemainingColumn())
    with Progress(*columns) as bar:
        task = bar.add_task("run", total=t1 - t0, t=t0)
        reached = [t0]

        def advance(t: float) -> None:
            # the records' pass after the integration reports its times again: the bar never goes back
            reached[0] = max(reached[0], t)
            bar.update(task, completed=reached[0] - t0, t=reached[0])

        raw = loop.simulate(m._core, t0, t1, u0, h, adaptive, t_eval, limit, advance)
        bar.update(task, completed=raw.t_stop - t0, t=raw.t_stop)
    return raw


def _trajectory(
    raw: _core.CoreTrajectory,
    chain: ArmModel,
    controller: Controller,
    m: Method,
    h: float | None,
    rtol: float | None,
    name: str,
    warn: bool = True,
) -> Trajectory:
    n = chain.n
    u = raw.u
    tr = Trajectory(
        chain=chain,
        controller=controller,
        method=m.name,
        t=raw.t,
        integral=u[:n].T.copy(),
        theta=u[n : 2 * n].T.copy(),
        dtheta=u[2 * n :].T.copy(),
        ddtheta=raw.ddtheta.T.copy(),
        reference=raw.reference.T.copy(),
        tau=raw.tau.T.copy(),
        tau_hat=raw.tau_hat.T.copy() if controller.law == "paper-pid" else None,
        status=raw.status,
        message=raw.message,
        nfev=raw.nfev,
        nsteps=raw.nsteps,
        samples=raw.samples,
        h=h,
        rtol=rtol,
        name=name,
        extra={"naccept": raw.naccept, "nreject": raw.nreject, "t_stop": raw.t_stop},
    )
    if tr.status < 0 and warn:
        kept = f"the trajectory up to t = {tr.extra['t_stop']:g} is kept"
        warnings.warn(f"{name}: {tr.message} ({kept})", RuntimeWarning, stacklevel=3)
    tr.limits_crossed.extend(limit_crossings(chain, tr.t, tr.theta))
    if tr.limits_crossed and warn:
        first = tr.limits_crossed[0]
        more = f" (and {len(tr.limits_crossed) - 1} more: see limits_crossed)" if len(tr.limits_crossed) > 1 else ""
        warnings.warn(
            f"{name}: joint '{first.name}' crossed its {first.bound} limit {first.limit:g} at t = {first.t:g} "
            f"(position {first.value:.6g}){more}; the arm model has no joint stops, so the run went on",
            RuntimeWarning,
            stacklevel=3,
        )
    return tr
