"""The ``rkarm`` command line.

Every error is one line, ``rkarm: error: <what is wrong>; <what to change>``, never a traceback. The exit
codes are in :data:`EXIT_CODES` (and ``rkarm --help``). An unexpected exception is a bug in rkarm: it is
reported in one line as an internal error; ``RKARM_DEBUG=1`` prints its traceback as well.

Tables fit the terminal (or 80 columns in a pipe): names, which a user copies, are never cut; columns
of less use are left out (and named under the table) when the width is short.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from . import __version__
from .errors import InvalidArgumentError, RkarmError
from .methods import Method, method, methods

#: What ``rkarm`` returns to the shell.
EXIT_CODES = {
    0: "done",
    1: "a run did not finish (it diverged or stopped early; what it computed is written)",
    2: "bad input: an argument, a file or a value (the line says which and what to change)",
    3: "the system refused: a file or directory could not be read or written",
    4: "an internal error (a bug in rkarm; please report it, RKARM_DEBUG=1 shows the traceback)",
    130: "interrupted (Ctrl-C); a run keeps and writes what it computed",
}

#: Set to 1 to see the traceback of an internal error.
DEBUG_VARIABLE = "RKARM_DEBUG"


# --- tables that fit the terminal ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Column:
    """A column of :func:`print_table`. ``keep``: the smaller, the longer it stays when the width is short
    (0: never left out). ``wrap``: its cells may wrap at spaces (text); otherwise they are never wrapped
    nor cut, so the column is as wide as its widest cell."""

    header: str
    keep: int = 1
    wrap: bool = False
    justify: str = "left"
    min_width: int = 20


def _widths(columns: Sequence[Column], rows: Sequence[Sequence[str]], shown: list[int]) -> list[int]:
    """The narrowest each shown column may be: its widest cell (line) unless it wraps."""
    out = []
    for i in shown:
        c = columns[i]
        widest = max([len(c.header), *(len(line) for r in rows for line in r[i].splitlines() or [""])])
        out.append(min(c.min_width, widest) if c.wrap else widest)
    return out


def _build(title: str | None, columns: Sequence[Column], rows: Sequence[Sequence[str]], shown: list[int]) -> Table:
    # rows of several lines are set apart by a blank line, so that each reads as one
    tall = any("\n" in r[i] or (columns[i].wrap and len(r[i]) > columns[i].min_width) for r in rows for i in shown)
    table = Table(
        title=title, box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False, title_justify="left", show_lines=tall
    )
    for i, width in zip(shown, _widths(columns, rows, shown), strict=True):
        c = columns[i]
        justify: Any = c.justify
        if c.wrap:
            table.add_column(c.header, justify=justify, min_width=width, overflow="fold")
        else:
            table.add_column(c.header, justify=justify, no_wrap=True, min_width=width)
    for r in rows:
        table.add_row(*(r[i] for i in shown))
    return table


def print_table(
    console: Console, title: str | None, columns: Sequence[Column], rows: Sequence[Sequence[str]], hint: str = ""
) -> None:
    """Print ``rows`` as a table no wider than the console, leaving out the columns of largest ``keep`` first
    (they are named under the table, with ``hint`` on how to see them)."""
    shown = list(range(len(columns)))
    # one space of padding each side of a column divider (SIMPLE_HEAD without edges): 3 per divider
    while sum(_widths(columns, rows, shown)) + 3 * (len(shown) - 1) > console.width:
        droppable = [i for i in shown if columns[i].keep > 0]
        if not droppable:
            break
        shown.remove(max(droppable, key=lambda i: (columns[i].keep, i)))
    console.print(_build(title, columns, rows, shown))
    left_out = [columns[i].header for i in range(len(columns)) if i not in shown]
    if left_out:
        console.print(
            f"(left out at {console.width} columns: {', '.join(left_out)}{'; ' + hint if hint else ''})",
            markup=False,
            highlight=False,
        )


def _positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (what to give is in the one-line error)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _out_dir(given: str | None, default: Path) -> Path:
    """The output directory, created; an error naming ``--out`` when a file is in the way or it cannot
    be created or written."""
    out = Path(given) if given else default
    flag = f"--out {out}" if given else f"the output directory {out} (default; --out DIR chooses another)"
    if out.exists() and not out.is_dir():
        raise InvalidArgumentError(f"{flag}: is a file, not a directory; give a directory (new or existing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        why = exc.strerror or exc
        raise InvalidArgumentError(f"{flag}: cannot be created ({why}); give another directory") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InvalidArgumentError(f"{flag}: is not writable; give a directory you may write to")
    return out


def _load(name: str) -> Method:
    """A built-in method by name, or a method file (loaded leniently, so that
    misprinted methods can be analysed)."""
    if name.endswith(".toml") or "/" in name or Path(name).exists():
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
    columns = [
        Column("name", keep=0),
        Column("family", keep=4),
        Column("aliases", keep=8, wrap=True, min_width=16),
        Column("stages", keep=2, justify="right"),
        Column("order", keep=1, justify="right"),
        Column("embedded", keep=5, justify="right"),
        Column("FSAL", keep=6),
        Column("real interval", keep=3, justify="right"),
        Column("coefficients", keep=7),
    ]
    if args.sources:
        columns.append(Column("source", keep=2, wrap=True, min_width=24))
    cells = []
    for r in rows:
        row = [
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
            row.append(str(r["source"]))
        cells.append(row)
    hint = "a wider terminal shows them; `rkarm methods --json` gives everything"
    print_table(console, "rkarm methods (orders computed from the order conditions)", columns, cells, hint)
    if not args.sources:
        console.print("`rkarm methods --sources` adds the source of each method; `--json` gives everything.")
    return 0


def _cmd_compare(args: argparse.Namespace, console: Console) -> int:
    from .demo import run

    rows = run()
    columns = [Column("method", keep=0)]
    columns += [Column(f"h = {h}", keep=k, justify="right") for k, h in enumerate(("1/4", "1/8", "1/16", "1/32"), 2)]
    columns.append(Column("observed order", keep=1, justify="right"))
    cells = [
        [str(r["method"]), *(f"{e:.3e}" for e in r["errors"]), f"{r['observed_order']:.2f}"]  # type: ignore[attr-defined]
        for r in rows
    ]
    print_table(console, "Reduced 2-link arm (2008-2012 papers): max error at t = 1 vs the closed form", columns, cells)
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
    columns = [
        Column("tree", keep=0, wrap=True, min_width=12),
        Column("|t|", keep=0, justify="right"),
        Column("γ", keep=3, justify="right"),
        Column("σ", keep=4, justify="right"),
        Column("residual b·Φ(t) − 1/γ(t)", keep=0),
        Column("ok", keep=0, justify="right"),
    ]
    cells = []
    for c in conds:
        res = "0" if c.residual == 0 else (f"{float(c.residual):.3e}" if len(str(c.residual)) > 24 else str(c.residual))
        cells.append([c.tree.name, str(c.tree.order), str(c.tree.gamma), str(c.tree.sigma), res,
                      "✓" if c.satisfied else "✗"])  # fmt: skip
    title = f"{m.name}: order conditions (computed order {m.order}, claimed {m.claimed_order})"
    print_table(console, title, columns, cells, "`--json` gives everything")
    for d in m.defects:
        console.print(f"[yellow]defect:[/] {d}")
    if m.order < m.claimed_order:
        console.print(str(find_erratum(m)))
    return 0


def _cmd_stability(args: argparse.Namespace, console: Console) -> int:
    from .analysis import plot_stability_regions, stability_interval, stability_polynomial

    if args.plot:
        from .plots import check_figure_path

        check_figure_path(args.plot, "--plot")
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
    columns = [
        Column("method", keep=0),
        Column("R(z)", keep=0, wrap=True, min_width=20),
        Column("real interval", keep=0),
        Column("imaginary interval", keep=0, wrap=True, min_width=14),
    ]
    cells = []
    for r in rows:
        terms = [f"{c}·z^{k}" if k > 1 else (f"{c}·z" if k == 1 else c) for k, c in enumerate(r["polynomial"])]
        lo, _ = r["real_interval"]
        ilo, ihi = r["imag_interval"]
        cells.append([r["method"], " + ".join(terms), f"[{lo:.10f}, 0]", f"[{ilo:.10f}, {ihi:.10f}]"])
    print_table(console, "Linear stability on y' = λy (z = hλ)", columns, cells)
    if args.plot:
        console.print(f"figure written to {args.plot}")
    return 0


_METRIC_HEADERS = {
    "rise_time": "rise (s)",
    "settling_time": "settle 2% (s)",
    "overshoot_percent": "overshoot %",
    "steady_state_error": "final |e|",
    "peak_torque": "peak |τ|",
    "iae": "IAE",
}


def _print_metrics(tr: Any, console: Console) -> None:
    """The per-joint metrics as a table (metrics.md holds the same numbers as Markdown)."""
    from .simulation import METRIC_NAMES

    columns = [Column("joint", keep=0, justify="right")]
    columns += [Column(_METRIC_HEADERS.get(k, k), keep=i, justify="right") for i, k in enumerate(METRIC_NAMES, 1)]
    cells = [[str(i + 1), *(f"{r[k]:.4g}" for k in METRIC_NAMES)] for i, r in enumerate(tr.metrics())]
    print_table(console, f"{tr.name}: per-joint metrics", columns, cells, "all of them are in metrics.md")


def _report_run(report: Any, console: Console) -> None:
    if report.reduced is not None:
        run = report.reduced
        console.print(f"{run.name}: {run.method}, max |e - closed form| = {abs(run.error).max():.3e} ({run.message})")
    elif report.system is not None:
        srun = report.system
        console.print(f"{srun.name}: {srun.method}, {srun.nsteps} steps, {srun.nfev} evaluations ({srun.message})")
    else:
        tr = report.trajectory
        _print_metrics(tr, console)
        state = "[yellow]partial (interrupted)[/]" if report.interrupted else tr.message
        console.print(f"{tr.name}: {tr.method}, {tr.nsteps} steps, {tr.controller.law} ({tr.sampling}); {state}")
        console.print(f"max |e| at t = {tr.t[-1]:g}: {abs(tr.error[-1]).max():.3e} rad")
    console.print(f"wrote {len(report.files)} files to [bold]{report.out_dir}[/]:")
    for f in report.files:
        console.print(f"  {f}", soft_wrap=True, highlight=False)


def _cmd_run(args: argparse.Namespace, console: Console) -> int:
    from .runner import run_scenario
    from .scenarios import load_scenario

    sc = load_scenario(args.scenario)
    out = _out_dir(args.out, Path("rkarm-out") / sc.name)
    figures, animation = not args.no_figures, args.animate or None
    report = run_scenario(sc, out, method=args.method, h=args.h, figures=figures, animation=animation, console=console)
    _report_run(report, console)
    if report.reduced is not None:
        return 0 if report.reduced.status >= 0 else 1
    if report.system is not None:
        return 0 if report.system.status >= 0 else 1
    ok = report.trajectory is not None and report.trajectory.success
    return 130 if report.interrupted else (0 if ok else 1)


def _print_summary(markdown: str, console: Console, path: Path) -> None:
    """A sweep's summary (Markdown, as in summary.md) with its table fitted to the terminal: rank, run, the
    parameters and the ranking metric always shown, the other metrics as the width allows."""
    lines = markdown.splitlines()
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines if line.startswith("|")]
    for line in lines:
        if not line.startswith("|") and line.strip():
            console.print(line.lstrip("# "), markup=False, highlight=False)
    if len(rows) < 2:
        return
    head, body = rows[0], rows[2:]
    from .simulation import METRIC_NAMES

    # rank, run, the parameters' columns (several for a list) and the ranking metric: always shown
    fixed = next((i + 1 for i, h in enumerate(head) if h in METRIC_NAMES), len(head))
    columns = [Column(h, keep=max(0, i - fixed + 1), justify="right") for i, h in enumerate(head)]
    print_table(console, None, columns, body, f"all of them are in {path}")


def _cmd_sweep(args: argparse.Namespace, console: Console) -> int:
    from .errors import Interrupted
    from .sweep import load_sweep, run_sweep

    sw = load_sweep(args.file)
    out = _out_dir(args.out, Path("rkarm-out") / sw.name)
    where = args.scheduler or ("a local Dask cluster" if args.local_cluster else "the local cores")
    runs = f"{sw.n_runs} runs in {sw.n_chunks} chunks of {sw.chunk_size}"
    console.print(f"[bold]{escape(sw.name)}[/]: {runs}, on {where}")
    try:
        res = run_sweep(sw, out, workers=args.workers, scheduler=args.scheduler, local_cluster=args.local_cluster,
                        resume=args.resume)  # fmt: skip
    except Interrupted as exc:
        console.print(f"[yellow]{exc}[/]")
        return 130
    files = res.write_outputs(out)
    _print_summary(res.summary(), console, out / "summary.md")
    unfinished = int((res.table()["status"] != 0).sum())
    if unfinished:
        console.print(f"[yellow]{unfinished} of {sw.n_runs} runs stopped early (status != 0, see results.parquet)[/]")
    console.print(f"wrote the sweep to [bold]{out}[/]: sweep.json, chunks/ ({sw.n_chunks} chunk files) and")
    for f in files:
        console.print(f"  {f}", soft_wrap=True, highlight=False)
    return 0


def _cmd_reproduce(args: argparse.Namespace, console: Console) -> int:
    import time

    from .reproduce import BUILDERS, _resolve, write_report

    out = _out_dir(args.out, Path("rkarm-out") / "reproduce")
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

    out = _out_dir(args.out, Path("rkarm-out") / "demo")
    sc = load_scenario(DEMO_SCENARIO)
    console.print(f"[bold]{escape(sc.title)}[/]: RK4, h = {sc.h}, t in {list(sc.t_span)}")
    report = run_scenario(sc, out, animation=not args.no_animation, console=console)
    _report_run(report, console)
    console.print(
        "Next: `rkarm scenarios` lists the other examples, `rkarm run FILE` runs your own scenario file, "
        "`rkarm compare` shows the papers' methods on the reduced arm."
    )
    return 0 if report.trajectory is not None and report.trajectory.success else 1


def _cmd_scenarios(args: argparse.Namespace, console: Console) -> int:
    from .scenarios import Scenario, SystemScenario, load_scenario, names

    columns = [
        Column("name", keep=0),
        Column("links", keep=2, justify="right"),
        Column("controller, method", keep=1, wrap=True, min_width=15),
        Column("title", keep=3, wrap=True, min_width=20),
    ]
    cells = []
    for name in names():
        sc = load_scenario(name)
        if isinstance(sc, Scenario):
            cells.append([name, str(sc.n), f"{sc.controller.law}\n{sc.method}, h = {sc.h}", sc.title])
        elif isinstance(sc, SystemScenario):
            step = f"h = {sc.h}" if sc.h is not None else f"rtol = {sc.solver_options()['rtol']:g}"
            cells.append([name, "-", f"(system, n = {sc.n})\n{sc.method}, {step}", sc.title])
        else:
            cells.append([name, "2", f"(reduced arm)\n{sc.method}, h = {sc.h}", sc.title])
    print_table(console, "Shipped scenarios (rkarm run NAME)", columns, cells)
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse, with its usage errors in one line (what is wrong and where the help is)."""

    def error(self, message: str) -> NoReturn:
        _say(f"{self.prog}: error: {message}; see `{self.prog} --help`")
        sys.exit(2)


def _epilog() -> str:
    codes = "\n".join(f"  {code:>3}  {text}" for code, text in EXIT_CODES.items())
    return f"exit codes:\n{codes}\n\nErrors are one line. {DEBUG_VARIABLE}=1 adds the traceback of an internal error."


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rkarm",
        description="Runge-Kutta methods for robot-arm dynamics: methods as exact data, a Rust core.",
        epilog=_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"rkarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("methods", help="list the built-in methods with their computed orders")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--sources", action="store_true", help="add the source (paper, table) of each method")
    p.set_defaults(func=_cmd_methods)
    p = sub.add_parser("order", help="the order conditions of a method (residual per rooted tree)")
    p.add_argument("method", help="a method name or alias, or a method file (.toml)")
    p.add_argument(
        "--max-order", type=_positive_int, default=None, help="check trees up to this order >= 1 (default: order + 1)"
    )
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
    p.add_argument("--h", type=_positive_float, help="override the step (fixed steps; a number > 0)")
    p.add_argument("--out", metavar="DIR", help="output directory (default rkarm-out/<scenario name>)")
    p.add_argument("--animate", action="store_true", help="also write motion.gif")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("sweep", help="run a sweep file: a scenario over grids of parameters, to Parquet chunks")
    p.add_argument("file", help="a sweep file (.toml) or a shipped sweep name (example-gains)")
    p.add_argument(
        "--workers", type=_positive_int, help="threads (local) or worker processes (--local-cluster; default 2)"
    )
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


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _say(text: str) -> None:
    """One line on stdout, where the rest of the command's output goes (not wrapped, no markup)."""
    print(_one_line(text), flush=True)


def _os_error(exc: OSError) -> str:
    what = exc.strerror or type(exc).__name__
    where = exc.filename if exc.filename is not None else ""
    change = {
        "PermissionError": "choose a place you may write to (or fix its permissions)",
        "FileNotFoundError": "check the path",
        "IsADirectoryError": "give a file, not a directory",
        "NotADirectoryError": "a part of the path is a file; choose another path",
        "FileExistsError": "a file of that name is in the way; choose another path",
    }.get(type(exc).__name__, "check the path, the permissions and the free space")
    return f"{where}: {what}; {change}" if where else f"{what}; {change}"


def _internal(exc: BaseException) -> str:
    return (
        f"internal error (a bug in rkarm {__version__}; please report it with this line): "
        f"{type(exc).__name__}: {exc}; run again with {DEBUG_VARIABLE}=1 to see the traceback"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (:data:`EXIT_CODES`)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    console = Console()
    if args.command is None:
        parser.print_help()
        return 0
    try:
        return int(args.func(args, console))
    except RkarmError as e:
        _say(f"rkarm: error: {e}")
        return 2
    except KeyboardInterrupt:
        _say("rkarm: interrupted")
        return 130
    except BrokenPipeError:
        # the reader of a pipe (`rkarm methods | head`) left: nothing more to say to it
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except OSError as e:
        _say(f"rkarm: error: {_os_error(e)}")
        return 3
    except ImportError as e:
        _say(f"rkarm: error: {e}")
        return 2
    except Exception as e:
        if os.environ.get(DEBUG_VARIABLE, "") not in ("", "0"):
            traceback.print_exc()
        _say(f"rkarm: {_internal(e)}")
        return 4


if __name__ == "__main__":
    sys.exit(main())
