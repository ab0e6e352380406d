"""Running a scenario to files: what ``rkarm run`` and ``rkarm demo`` do.

One run writes, into its output directory: the trajectory (``trajectory.csv``
or ``.parquet``), the per-joint metrics (``metrics.md``, ``metrics.csv``), a
``summary.txt`` (scenario, method, step, sampling, status), the figures
(``joints.png``, ``joint_<i>.png``, ``poses.png``) and, when asked, the
animation (``motion.gif``). Ctrl-C during the run keeps and writes what was
computed, marked as partial in the summary.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from .errors import Interrupted, InvalidArgumentError
from .scenarios import ReducedArmRun, ReducedArmScenario, Scenario, SystemRun, SystemScenario
from .simulation import METRIC_NAMES, Trajectory, simulate

__all__ = ["DEMO_SCENARIO", "RunReport", "run_scenario"]

#: The built-in default of ``rkarm demo``: the 2024 paper's six-link example.
DEMO_SCENARIO = "baccouch2024-6.6"

#: Fixed-step runs longer than this many steps show a progress bar.
PROGRESS_STEPS = 200_000


@dataclass
class RunReport:
    """What a run wrote. ``trajectory`` for a chain scenario, ``reduced`` for a reduced-arm one, ``system``
    for a system."""

    trajectory: Trajectory | None
    out_dir: Path
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False
    reduced: ReducedArmRun | None = None
    system: SystemRun | None = None


def _write_metrics(tr: Trajectory, out: Path) -> list[Path]:
    md = out / "metrics.md"
    md.write_text(f"# {tr.name}: per-joint metrics\n\n{tr.metrics_table()}\n")
    path = out / "metrics.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["joint", *METRIC_NAMES])
        for i, row in enumerate(tr.metrics()):
            w.writerow([i + 1, *(repr(row[k]) for k in METRIC_NAMES)])
    return [md, path]


def _summary(tr: Trajectory, sc: Scenario, interrupted: bool) -> str:
    step = f"h = {tr.h:g}" if tr.h is not None else f"adaptive, rtol = {tr.rtol:g}"
    lines = [
        f"scenario: {sc.name} - {sc.title}",
        f"arm: {tr.n} links, {tr.chain!r}",
        f"controller: {tr.controller.law}, {tr.sampling}",
        f"method: {tr.method}, {step}; {tr.nsteps} steps, {tr.nfev} evaluations",
        f"span: [{tr.t[0]:g}, {tr.t[-1]:g}], {tr.t.size} records",
        f"status: {tr.status} ({'partial: interrupted' if interrupted else tr.message})",
        f"max |e| at the end: {abs(tr.error[-1]).max():.3e} rad",
    ]
    lines += [f"limit crossed: joint '{c.name}' {c.bound} {c.limit:g} at t = {c.t:g}" for c in tr.limits_crossed]
    return "\n".join(lines) + "\n"


def _run_reduced(sc: ReducedArmScenario, out: Path, method: str | None, h: float | None, figures: bool) -> RunReport:
    run = sc.simulate(method=method, h=h)
    files = [run.to_csv(out / "trajectory.csv")]
    summary = out / "summary.txt"
    step = f"h = {run.h:g}" if run.h is not None else "adaptive"
    summary.write_text(
        f"scenario: {sc.name} - {sc.title}\nmethod: {run.method}, {step}; {run.t.size} records\n"
        f"status: {run.status} ({run.message})\nmax |e - closed form|: {abs(run.error).max():.3e}\n"
    )
    files.append(summary)
    if figures:
        from .plots import reduced_arm_figure

        fig = reduced_arm_figure(run)
        fig.savefig(out / "reduced-arm.png", dpi=110)
        files.append(out / "reduced-arm.png")
    return RunReport(None, out, files, reduced=run)


def _run_system(sc: SystemScenario, out: Path, method: str | None, h: float | None, figures: bool) -> RunReport:
    run = sc.simulate(method=method, h=h)
    files = [run.to_csv(out / "trajectory.csv")]
    summary = out / "summary.txt"
    step = f"h = {run.h:g}" if run.h is not None else f"adaptive, rtol = {sc.solver_options()['rtol']:g}"
    end = ", ".join(f"{v:.10g}" for v in run.y[-1]) if run.t.size else "none"
    summary.write_text(
        f"scenario: {sc.name} - {sc.title}\nsystem: {sc.n} components\nmethod: {run.method}, {step}; "
        f"{run.nsteps} steps, {run.nfev} evaluations, {run.t.size} records\n"
        f"status: {run.status} ({run.message})\ny at t = {run.t[-1] if run.t.size else float('nan'):g}: [{end}]\n"
    )
    files.append(summary)
    if figures and run.t.size:
        from .plots import system_figure

        fig = system_figure(run)
        fig.savefig(out / "system.png", dpi=110)
        files.append(out / "system.png")
    return RunReport(None, out, files, system=run)


def run_scenario(
    sc: Scenario | ReducedArmScenario | SystemScenario,
    out_dir: str | Path,
    *,
    method: str | None = None,
    h: float | None = None,
    figures: bool | None = None,
    animation: bool | None = None,
    console: Console | None = None,
) -> RunReport:
    """Simulate ``sc`` and write everything into ``out_dir`` (created if needed)."""
    if not isinstance(sc, Scenario | ReducedArmScenario | SystemScenario):
        raise InvalidArgumentError(
            f"run_scenario: expected a scenario from rkarm.load_scenario(...), got {type(sc).__name__}"
        )
    console = console or Console()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(sc, ReducedArmScenario):
        return _run_reduced(sc, out, method, h, sc.outputs["figures"] if figures is None else figures)
    if isinstance(sc, SystemScenario):
        return _run_system(sc, out, method, h, sc.outputs["figures"] if figures is None else figures)
    kwargs: dict[str, Any] = {}
    if method is not None:
        kwargs["method"] = method
    if h is not None:
        kwargs["h"] = h
    step = h if h is not None else sc.h
    t0, t1 = sc.t_span
    progress = step is not None and (t1 - t0) / step > PROGRESS_STEPS
    interrupted = False
    try:
        tr = simulate(sc, progress=progress, **kwargs)
    except Interrupted as exc:
        if not isinstance(exc.partial, Trajectory) or exc.partial.t.size == 0:
            raise
        tr, interrupted = exc.partial, True
        console.print(f"[yellow]interrupted at t = {tr.t[-1]:g}; writing what was computed[/]")
    report = RunReport(tr, out, interrupted=interrupted)
    outputs = sc.outputs
    fmt = outputs["format"]
    written = tr.to_parquet(out / "trajectory.parquet") if fmt == "parquet" else tr.to_csv(out / "trajectory.csv")
    report.files.append(written)
    report.files += _write_metrics(tr, out)
    summary = out / "summary.txt"
    summary.write_text(_summary(tr, sc, interrupted))
    report.files.append(summary)
    if (outputs["figures"] if figures is None else figures) and tr.t.size > 1:
        from .plots import save_all

        report.files += save_all(tr, out)
    if (outputs["animation"] if animation is None else animation) and tr.t.size > 1:
        from .plots import animate

        report.files.append(animate(tr, out / "motion.gif"))
    return report
