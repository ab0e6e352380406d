"""The ``rkarm`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from . import __version__
from .errors import RkarmError
from .methods import Method, method, methods


def _load(name: str) -> Method:
    """A built-in method by name, or a method file (loaded leniently, so that
    misprinted methods can be analysed)."""
    if name.endswith(".toml"):
        return Method.from_toml(name, strict=False)
    return method(name)


def _cmd_methods(args: argparse.Namespace, console: Console) -> int:
    from .analysis import stability_interval

    rows = []
    for name in methods():
        m = method(name)
        rows.append(
            {
                "family": m.family,
                "real_stability_interval": stability_interval(m)[0] if m.family == "explicit" else None,
                "name": m.name,
                "aliases": list(m.aliases),
                "stages": m.stages,
                "order": m.order,
                "claimed_order": m.claimed_order,
                "embedded_order": m.embedded_order,
                "fsal": m.fsal,
                "exact": m.is_exact,
                "source": m.source,
            }
        )
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    rows.sort(key=lambda r: (r["family"] != "explicit", r["family"], r["order"], r["stages"], str(r["name"]).lower()))
    table = Table(title="rkarm methods (orders computed from the order conditions)")
    table.add_column("name", no_wrap=True)
    table.add_column("family")
    table.add_column("aliases")
    for col in ("stages", "order", "embedded"):
        table.add_column(col, justify="right")
    table.add_column("FSAL")
    table.add_column("real interval", justify="right")
    table.add_column("coefficients")
    if args.sources:
        table.add_column("source")
    for r in rows:
        cells = [
            str(r["name"]),
            {"explicit": "", "nonlinear-mean": "mean", "limiting": "limiting"}[str(r["family"])],
            ", ".join(r["aliases"]),  # type: ignore[arg-type]
            str(r["stages"]),
            str(r["order"]),
            "" if r["embedded_order"] is None else str(r["embedded_order"]),
            "yes" if r["fsal"] else "",
            "" if r["real_stability_interval"] is None else f"[{r['real_stability_interval']:.4f}, 0]",
            "exact" if r["exact"] else "decimal",
        ]
        if args.sources:
            cells.append(str(r["source"]))
        table.add_row(*cells)
    console.print(table)
    if not args.sources:
        console.print("`rkarm methods --sources` adds the source of each method; `--json` gives everything.")
    return 0


def _cmd_compare(args: argparse.Namespace, console: Console) -> int:
    from .demo import run

    rows = run()
    table = Table(title="Reduced 2-link arm (2008-2012 papers), max error at t = 1 against the closed form")
    table.add_column("method")
    for h in ("1/4", "1/8", "1/16", "1/32"):
        table.add_column(f"h = {h}", justify="right")
    table.add_column("observed order", justify="right")
    for r in rows:
        errs = r["errors"]
        table.add_row(str(r["method"]), *(f"{e:.3e}" for e in errs), f"{r['observed_order']:.2f}")  # type: ignore[attr-defined]
    console.print(table)
    console.print(
        "Readings used: B10 = 0.0265; joint 2 uses the squares of its printed parameters "
        "(see docs/errata.md). RKCeM is second order on this system, not fourth "
        "(docs/nonlinear-means.md). Try `rkarm methods` for every method rkarm knows."
    )
    return 0


def _cmd_order(args: argparse.Namespace, console: Console) -> int:
    from .analysis import find_erratum, order_conditions

    m = _load(args.method)
    top = args.max_order or (max(m.order, m.claimed_order) + 1)
    conds = order_conditions(m, top)
    if args.json:
        out = {
            "method": m.name,
            "order": m.order,
            "claimed_order": m.claimed_order,
            "defects": list(m.defects),
            "conditions": [
                {"tree": c.tree.name, "order": c.tree.order, "gamma": c.tree.gamma, "sigma": c.tree.sigma,
                 "residual": str(c.residual), "satisfied": c.satisfied}
                for c in conds
            ],
        }  # fmt: skip
        if m.order < m.claimed_order:
            e = find_erratum(m)
            out["corrections"] = [
                {"coefficient": c.coefficient, "printed": str(c.printed), "corrected": str(c.corrected)}
                for c in e.corrections
            ]
        print(json.dumps(out, indent=2))
        return 0
    table = Table(title=f"{m.name}: order conditions (computed order {m.order}, claimed {m.claimed_order})")
    for col in ("tree", "|t|", "γ", "σ", "residual b·Φ(t) − 1/γ(t)", "ok"):
        table.add_column(col, justify="left" if col in ("tree", "residual b·Φ(t) − 1/γ(t)") else "right")
    for c in conds:
        res = "0" if c.residual == 0 else (f"{float(c.residual):.3e}" if len(str(c.residual)) > 24 else str(c.residual))
        table.add_row(c.tree.name, str(c.tree.order), str(c.tree.gamma), str(c.tree.sigma), res,
                      "✓" if c.satisfied else "✗")  # fmt: skip
    console.print(table)
    for d in m.defects:
        console.print(f"[yellow]defect:[/] {d}")
    if m.order < m.claimed_order:
        console.print(str(find_erratum(m)))
    return 0


def _cmd_stability(args: argparse.Namespace, console: Console) -> int:
    from .analysis import plot_stability_regions, stability_interval, stability_polynomial

    ms = [_load(name) for name in args.methods]
    rows: list[dict[str, Any]] = []
    for m in ms:
        poly = stability_polynomial(m)
        rows.append(
            {
                "method": m.name,
                "polynomial": [str(c) for c in poly],
                "real_interval": list(stability_interval(m, "real")),
                "imag_interval": list(stability_interval(m, "imag")),
            }
        )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ax = plot_stability_regions(ms)
        ax.figure.savefig(args.plot, dpi=150, bbox_inches="tight")
        plt.close(ax.figure)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    table = Table(title="Linear stability on y' = λy (z = hλ)")
    for col in ("method", "R(z)", "real interval", "imaginary interval"):
        table.add_column(col)
    for r in rows:
        terms = [f"{c}·z^{k}" if k > 1 else (f"{c}·z" if k == 1 else c) for k, c in enumerate(r["polynomial"])]
        lo, _ = r["real_interval"]
        ilo, ihi = r["imag_interval"]
        table.add_row(r["method"], " + ".join(terms), f"[{lo:.10f}, 0]", f"[{ilo:.10f}, {ihi:.10f}]")
    console.print(table)
    if args.plot:
        console.print(f"figure written to {args.plot}")
    return 0


def _report_run(report: Any, console: Console) -> None:
    if report.reduced is not None:
        run = report.reduced
        console.print(f"{run.name}: {run.method}, max |e - closed form| = {abs(run.error).max():.3e} ({run.message})")
        console.print(f"wrote {len(report.files)} files to [bold]{report.out_dir}[/]:")
        for f in report.files:
            console.print(f"  {f}")
        return
    tr = report.trajectory
    console.print(tr.metrics_table())
    state = "[yellow]partial (interrupted)[/]" if report.interrupted else tr.message
    console.print(f"{tr.name}: {tr.method}, {tr.nsteps} steps, {tr.controller.law} ({tr.sampling}); {state}")
    console.print(f"max |e| at t = {tr.t[-1]:g}: {abs(tr.error[-1]).max():.3e} rad")
    console.print(f"wrote {len(report.files)} files to [bold]{report.out_dir}[/]:")
    for f in report.files:
        console.print(f"  {f}")


def _cmd_run(args: argparse.Namespace, console: Console) -> int:
    from .runner import run_scenario
    from .scenarios import load_scenario

    sc = load_scenario(args.scenario)
    out = Path(args.out) if args.out else Path("rkarm-out") / sc.name
    figures, animation = not args.no_figures, args.animate or None
    report = run_scenario(sc, out, method=args.method, h=args.h, figures=figures, animation=animation, console=console)
    _report_run(report, console)
    if report.reduced is not None:
        return 0 if report.reduced.status >= 0 else 1
    ok = report.trajectory is not None and report.trajectory.success
    return 130 if report.interrupted else (0 if ok else 1)


def _cmd_sweep(args: argparse.Namespace, console: Console) -> int:
    from .errors import Interrupted
    from .sweep import load_sweep, run_sweep

    sw = load_sweep(args.file)
    out = Path(args.out) if args.out else Path("rkarm-out") / sw.name
    where = args.scheduler or ("a local Dask cluster" if args.local_cluster else "the local cores")
    console.print(f"[bold]{sw.name}[/]: {sw.n_runs} runs in {sw.n_chunks} chunks of {sw.chunk_size}, on {where}")
    try:
        res = run_sweep(sw, out, workers=args.workers, scheduler=args.scheduler, local_cluster=args.local_cluster,
                        resume=args.resume)  # fmt: skip
    except Interrupted as exc:
        console.print(f"[yellow]{exc}[/]")
        return 130
    files = res.write_outputs(out)
    console.print(res.summary(), markup=False, highlight=False, soft_wrap=True)
    unfinished = int((res.table()["status"] != 0).sum())
    if unfinished:
        console.print(f"[yellow]{unfinished} of {sw.n_runs} runs stopped early (status != 0, see results.parquet)[/]")
    console.print(f"wrote the sweep to [bold]{out}[/]: sweep.json, chunks/ ({sw.n_chunks} chunk files) and")
    for f in files:
        console.print(f"  {f}")
    return 0


def _cmd_reproduce(args: argparse.Namespace, console: Console) -> int:
    import time

    from .reproduce import BUILDERS, _resolve, write_report

    out = Path(args.out) if args.out else Path("rkarm-out") / "reproduce"
    for key in _resolve(args.paper):
        name, builder = BUILDERS[key]
        t0 = time.perf_counter()
        files = write_report(builder(), out / name)
        console.print(f"[bold]{key}[/] ({name}): {len(files)} files in {time.perf_counter() - t0:.1f} s")
        console.print(f"  {files[0]}", soft_wrap=True)
        console.print(f"  {files[1]}  (self-contained: figures embedded)", soft_wrap=True)
        console.print(f"  {len(files) - 2} figures (PNG) in {files[0].parent}", soft_wrap=True)
    return 0


def _cmd_demo(args: argparse.Namespace, console: Console) -> int:
    from .runner import DEMO_SCENARIO, run_scenario
    from .scenarios import load_scenario

    sc = load_scenario(DEMO_SCENARIO)
    console.print(f"[bold]{sc.title}[/]: RK4, h = {sc.h}, t in {list(sc.t_span)}")
    out = Path(args.out) if args.out else Path("rkarm-out") / "demo"
    report = run_scenario(sc, out, animation=not args.no_animation, console=console)
    _report_run(report, console)
    console.print(
        "Next: `rkarm scenarios` lists the other examples, `rkarm run FILE` runs your own scenario file, "
        "`rkarm compare` shows the papers' methods on the reduced arm."
    )
    return 0 if report.trajectory is not None and report.trajectory.success else 1


def _cmd_scenarios(args: argparse.Namespace, console: Console) -> int:
    from .scenarios import Scenario, load_scenario, names

    table = Table(title="Shipped scenarios (rkarm run NAME)")
    for col in ("name", "links", "controller", "method", "title"):
        table.add_column(col)
    for name in names():
        sc = load_scenario(name)
        if isinstance(sc, Scenario):
            table.add_row(name, str(sc.n), sc.controller.law, f"{sc.method}, h = {sc.h}", sc.title)
        else:
            table.add_row(name, "2 (reduced)", "(in the model)", f"{sc.method}, h = {sc.h}", sc.title)
    console.print(table)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rkarm",
        description="Runge-Kutta methods for robot-arm dynamics: methods as exact data, a Rust core.",
    )
    parser.add_argument("--version", action="version", version=f"rkarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("methods", help="list the built-in methods with their computed orders")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--sources", action="store_true", help="add the source (paper, table) of each method")
    p.set_defaults(func=_cmd_methods)
    p = sub.add_parser("order", help="the order conditions of a method (residual per rooted tree)")
    p.add_argument("method", help="a method name or alias, or a method file (.toml)")
    p.add_argument("--max-order", type=int, default=None, help="check trees up to this order (default: order + 1)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_order)
    p = sub.add_parser("stability", help="stability polynomials, intervals and regions")
    p.add_argument("methods", nargs="+", help="method names or method files (.toml)")
    p.add_argument("--plot", metavar="FILE", help="also draw the regions into FILE (png, pdf, svg)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=_cmd_stability)
    p = sub.add_parser("demo", help="the built-in default: the 2024 paper's 6-link arm under its PID, to files")
    p.add_argument("--out", metavar="DIR", help="output directory (default rkarm-out/demo)")
    p.add_argument("--no-animation", action="store_true", help="skip the GIF of the motion")
    p.set_defaults(func=_cmd_demo)
    p = sub.add_parser("run", help="simulate a scenario file (or a shipped scenario name) and write its outputs")
    p.add_argument("scenario", help="a scenario file (.toml) or a name from `rkarm scenarios`")
    p.add_argument("--method", help="override the scenario's method")
    p.add_argument("--h", type=float, help="override the step (fixed steps)")
    p.add_argument("--out", metavar="DIR", help="output directory (default rkarm-out/<scenario name>)")
    p.add_argument("--animate", action="store_true", help="also write motion.gif")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("sweep", help="run a sweep file: a scenario over grids of parameters, to Parquet chunks")
    p.add_argument("file", help="a sweep file (.toml) or a shipped sweep name (example-gains)")
    p.add_argument("--workers", type=int, help="threads (local) or worker processes (--local-cluster; default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786)")
    p.add_argument("--local-cluster", action="store_true", help="start a local Dask cluster for the sweep")
    p.add_argument("--out", metavar="DIR", help="output directory (default rkarm-out/<sweep name>)")
    p.add_argument("--resume", action="store_true", help="keep the chunks already written and run the rest")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("reproduce", help="reproduce a paper (2008, 2009, 2012, 2024 or all): Markdown + HTML reports")
    p.add_argument("paper", help="2008, 2009, 2012, 2024 (or senthilkumar2008, ...), or all")
    p.add_argument(
        "--out", metavar="DIR", help="output directory (default rkarm-out/reproduce); one subdirectory per paper"
    )
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("scenarios", help="list the shipped scenarios")
    p.set_defaults(func=_cmd_scenarios)
    p = sub.add_parser("compare", help="RK4, RK-Butcher, RK6, RKCeM on the papers' reduced arm vs. its exact solution")
    p.set_defaults(func=_cmd_compare)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    console = Console()
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args, console))
    except RkarmError as e:
        console.print(f"[bold red]error:[/] {e}")
        return 2
    except KeyboardInterrupt:
        console.print("[yellow]interrupted[/]")
        return 130


if __name__ == "__main__":
    sys.exit(main())
