"""The chunks of a sweep on disk as a result: the table, the best runs, heat maps (:func:`open_sweep`)."""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..scenarios import Scenario, ScenarioError, SystemScenario
from .chunks import _chunk_ok, _chunk_path, _traj_path
from .spec import PER_RUN_METRICS, Parameter, Sweep, SweepError, _require_pyarrow, load_sweep

if TYPE_CHECKING:
    from matplotlib.figure import Figure


# --- results ------------------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """The chunks of a sweep in ``out_dir``: the table, a summary of the best runs, heat maps.

    Attributes
    ----------
    sweep : Sweep
    out_dir : Path
    """

    sweep: Sweep
    out_dir: Path

    @property
    def chunks_dir(self) -> Path:
        return self.out_dir / "chunks"

    def missing_chunks(self) -> list[int]:
        """The chunks without a valid file."""
        return [c for c in range(self.sweep.n_chunks) if not _chunk_ok(self.sweep, self.chunks_dir, c)]

    def arrow(self) -> Any:
        """All chunks as one ``pyarrow.Table``, sorted by run (one row per run). Read once: a result is
        the snapshot of a finished sweep (resuming one returns a new result)."""
        return self._arrow

    @functools.cached_property
    def _arrow(self) -> Any:
        pa = _require_pyarrow()
        missing = self.missing_chunks()
        if missing:
            raise SweepError(
                f"{self.chunks_dir}: {len(missing)} of {self.sweep.n_chunks} chunks are missing or invalid "
                f"(first: {missing[0]}); finish the sweep with resume=True (--resume)"
            )
        tables = [pa.parquet.read_table(_chunk_path(self.chunks_dir, c)) for c in range(self.sweep.n_chunks)]
        table = pa.concat_tables(tables).sort_by("run").replace_schema_metadata(None)
        runs = table.column("run").to_numpy()
        if not np.array_equal(runs, np.arange(self.sweep.n_runs)):
            raise SweepError(f"{self.chunks_dir}: the chunks do not hold every run exactly once")
        return table

    def table(self) -> dict[str, NDArray[Any]]:
        """All chunks as a dict of numpy columns, sorted by run: ``run``, the parameters (by
        :attr:`Sweep.labels`; a list-valued parameter as ``key[i]``), the recorded metrics per joint
        (``settling_time_1`` ...), ``final_theta_i``, ``status``, ``nsteps``, ``message``; for a system
        ``y_end_i``, ``t_end``, ``status``, ``nfev``, ``nsteps``, ``message``."""
        return dict(self._table)

    @functools.cached_property
    def _table(self) -> dict[str, NDArray[Any]]:
        t = self.arrow()
        return {name: np.asarray(t.column(name).to_numpy(zero_copy_only=False)) for name in t.column_names}

    def trajectories(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """With ``record.t_eval``: the times ``(m,)`` and the angles ``(runs, m, n)`` (a system's states)."""
        if self.sweep.t_eval is None:
            raise SweepError(f"{self.sweep.where}: no trajectories were recorded: add record.t_eval to the sweep file")
        pa = _require_pyarrow()
        self.arrow()  # checks that every chunk is there
        tables = [pa.parquet.read_table(_traj_path(self.chunks_dir, c)) for c in range(self.sweep.n_chunks)]
        t = pa.concat_tables(tables).sort_by([("run", "ascending"), ("t", "ascending")])
        n, m = self.sweep.n_joints, len(self.sweep.t_eval)
        prefix = "y" if self.sweep.is_system else "theta"
        states = np.stack([t.column(f"{prefix}_{i + 1}").to_numpy() for i in range(n)], axis=-1)
        return np.asarray(self.sweep.t_eval), states.reshape(self.sweep.n_runs, m, n)

    @property
    def _default_metric(self) -> str:
        """What a summary ranks by when neither it nor the sweep file says: settling time, or nfev for a system."""
        return "nfev" if self.sweep.is_system else "settling_time"

    def _which(self, metric: str, joint: int | None) -> str:
        """`` (joint 2)``, `` (max over joints)``, or nothing for a metric of one number per run."""
        if metric in PER_RUN_METRICS and self.sweep.is_system:
            return ""
        entry = self.sweep.entry
        return f" ({entry} {joint})" if joint is not None else f" (max over {entry}s)"

    def _score(self, cols: dict[str, NDArray[Any]], metric: str, joint: int | None) -> NDArray[np.float64]:
        if metric not in self.sweep.metrics:
            raise SweepError(f"metric {metric!r} is not recorded; the recorded metrics are: {list(self.sweep.metrics)}")
        if metric in PER_RUN_METRICS and self.sweep.is_system:
            return np.asarray(cols[metric], dtype=np.float64)
        n = self.sweep.n_joints
        if joint is not None:
            if not 1 <= joint <= n:
                raise SweepError(f"{self.sweep.entry} must be from 1 to {n}, got {joint}")
            return np.asarray(cols[f"{metric}_{joint}"], dtype=np.float64)
        # NaN in any joint (e.g. never settled) makes the run's score NaN: it is not ranked
        per_joint = np.stack([np.asarray(cols[f"{metric}_{i + 1}"], dtype=np.float64) for i in range(n)])
        return np.asarray(np.max(per_joint, axis=0), dtype=np.float64)

    def summary(
        self,
        metric: str | None = None,
        *,
        joint: int | None = None,
        peak_torque_below: float | None = None,
        top: int | None = None,
    ) -> str:
        """A Markdown table of the best runs: the smallest ``metric`` (max over the joints, or of one joint),
        among finished runs with a finite value whose peak torque (max over joints) stays below the limit.

        Parameters default to the sweep file's ``[summary]`` (metric ``settling_time``, or ``nfev`` for a
        system, top 10). ``joint`` is one entry: a joint of an arm, or a component of a system's end state.
        """
        opts = self.sweep.summary
        metric = metric or opts.get("metric", self._default_metric)
        joint = joint if joint is not None else opts.get("joint")
        limit = peak_torque_below if peak_torque_below is not None else opts.get("peak_torque_below")
        top = top or opts.get("top", 10)
        assert metric is not None and top is not None
        cols = self.table()
        score = self._score(cols, metric, joint)
        ok = (cols["status"] == 0) & np.isfinite(score)
        if limit is not None:
            ok &= self._score(cols, "peak_torque", None) < limit
        order = np.flatnonzero(ok)[np.argsort(score[ok], kind="stable")][:top]
        lines = [f"# {self.sweep.name}: best runs by {metric}{self._which(metric, joint)}", ""]
        cond = f", peak torque < {limit:g}" if limit is not None else ""
        lines.append(f"{int(ok.sum())} of {self.sweep.n_runs} runs finished with a finite {metric}{cond}.")
        lines.append("")
        if order.size == 0:
            lines.append("No run qualifies.")
            return "\n".join(lines) + "\n"
        params = [c for c in cols if c == "run" or any(c == lb or c.startswith(lb + "[") for lb in self.sweep.labels)]
        params.remove("run")
        shown = [metric] + [m for m in self.sweep.metrics if m != metric]
        head = ["rank", "run", *params, *(f"{m}" for m in shown)]
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join(" ---: " for _ in head) + "|")
        agg = {m: self._score(cols, m, joint) for m in shown}
        for rank, i in enumerate(order, 1):
            cells = [str(rank), str(int(cols["run"][i]))]
            cells += [_fmt(cols[p][i]) for p in params]
            cells += [_fmt(agg[m][i]) for m in shown]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def heatmap(
        self,
        metric: str | None = None,
        x_key: str | None = None,
        y_key: str | None = None,
        *,
        joint: int | None = None,
        path: str | Path | None = None,
    ) -> Figure:
        """A metric over two swept parameters as a heat map (max over the joints unless ``joint`` is given).

        Parameters
        ----------
        metric : str, optional
            Default the ``[summary]`` metric.
        x_key, y_key : str, optional
            Parameter labels (:attr:`Sweep.labels`); default ``[summary].heatmap`` or the first two parameters.
        joint : int, optional
            One joint (1-based) instead of the max over the joints.
        path : path, optional
            Also save the figure there (PNG, PDF, SVG by the suffix).

        Returns
        -------
        matplotlib.figure.Figure
            Drawn without pyplot (an Agg canvas). Cells of runs that did not finish, or whose metric is NaN
            (never settled, say), are grey. With more than two parameters each cell shows the smallest value
            over the others.
        """
        from ..plots import _figure

        labels = self.sweep.labels
        default = self.sweep.summary.get("heatmap", labels[:2])
        metric = metric or self.sweep.summary.get("metric", self._default_metric)
        assert metric is not None
        x_key = x_key or (default[0] if len(default) > 0 else None)
        y_key = y_key or (default[1] if len(default) > 1 else None)
        if x_key is None or y_key is None or x_key == y_key:
            raise SweepError(f"a heat map needs two different swept parameters; this sweep has {labels}")
        cols = self.table()
        for k in (x_key, y_key):
            if k not in cols or k not in labels:
                raise SweepError(f"{k!r} is not a swept parameter with one number per run; the parameters are {labels}")
            if not np.issubdtype(cols[k].dtype, np.number):
                raise SweepError(f"parameter {k!r} is not numeric, so it cannot be an axis of a heat map")
        score = self._score(cols, metric, joint)
        score = np.where(cols["status"] == 0, score, np.nan)
        xs, xi = np.unique(cols[x_key], return_inverse=True)
        ys, yi = np.unique(cols[y_key], return_inverse=True)
        grid = np.full((ys.size, xs.size), np.nan)
        for x, y, s in zip(xi, yi, score, strict=True):
            if np.isfinite(s) and not s >= grid[y, x]:  # NaN cell or a smaller value
                grid[y, x] = s
        fig = _figure(width=6.4, height=5.0, dpi=110)
        ax = fig.subplots()
        import matplotlib

        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
        im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap)
        ax.set_xticks(range(xs.size), [f"{v:.4g}" for v in xs], rotation=45 if xs.size > 8 else 0)
        ax.set_yticks(range(ys.size), [f"{v:.4g}" for v in ys])
        ax.set_xlabel(x_key)
        ax.set_ylabel(y_key)
        ax.set_title(f"{self.sweep.name}: {metric}{self._which(metric, joint)}")
        fig.colorbar(im, ax=ax, label=metric)
        if xs.size * ys.size <= 144:
            finite = grid[np.isfinite(grid)]
            mid = float(np.mean([finite.min(), finite.max()])) if finite.size else 0.0
            for (y, x), v in np.ndenumerate(grid):
                text = "–" if not np.isfinite(v) else f"{v:.3g}"
                ax.text(x, y, text, ha="center", va="center", fontsize=7, color="black" if v > mid else "white")
        if path is not None:
            fig.savefig(Path(path))
        return fig

    def write_outputs(self, out_dir: str | Path | None = None) -> list[Path]:
        """Write ``results.parquet`` (the whole table), ``summary.md`` and, with two or more numeric parameters
        with one number per run, ``heatmap.png``.

        Parameters
        ----------
        out_dir : path, optional
            Default the sweep's out dir.

        Returns
        -------
        list of Path
            The files written.
        """
        pq = _require_pyarrow().parquet
        out = Path(out_dir) if out_dir is not None else self.out_dir
        out.mkdir(parents=True, exist_ok=True)
        results = out / "results.parquet"
        pq.write_table(self.arrow(), results)
        summary = out / "summary.md"
        summary.write_text(self.summary())
        files = [results, summary]
        cols = self.table()
        numeric = [lb for lb in self.sweep.labels if lb in cols and np.issubdtype(cols[lb].dtype, np.number)]
        if len(numeric) >= 2 or "heatmap" in self.sweep.summary:
            keys = self.sweep.summary.get("heatmap", numeric[:2])
            png = out / "heatmap.png"
            self.heatmap(x_key=keys[0], y_key=keys[1], path=png)
            files.append(png)
        if self.sweep.t_eval is not None:
            files.append(self.chunks_dir)
        return files


def _fmt(v: Any) -> str:
    if isinstance(v, float | np.floating):
        return f"{float(v):.4g}"
    return str(v)


def open_sweep(out_dir: str | Path, sweep: str | Path | Sweep | None = None) -> SweepResult:
    """The results of a sweep already run into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        A directory written by :func:`run_sweep`.
    sweep : path or Sweep, optional
        The sweep file; by default the spec recorded in ``out_dir/sweep.json`` is used.
    """
    out = Path(out_dir)
    info_path = out / "sweep.json"
    try:
        info = json.loads(info_path.read_text())
    except (OSError, ValueError) as exc:
        raise SweepError(f"{info_path}: cannot read the sweep record: {exc}") from None
    if sweep is not None:
        sw = sweep if isinstance(sweep, Sweep) else load_sweep(sweep)
        if sw.digest != info.get("digest"):
            raise SweepError(f"{out} holds a different sweep than {sw.where} (hash {str(info.get('digest'))[:12]})")
        return SweepResult(sw, out)
    spec = info["spec"]
    kind = SystemScenario if spec["base"].get("kind") == "system" else Scenario
    try:
        base = kind({"name": info["name"], **spec["base"]}, None)
    except ScenarioError as exc:  # a compiled function's file moved, say: it is loaded to check the scenario
        raise SweepError(f"{info_path}: the recorded base scenario no longer loads: {exc}") from None
    params = [Parameter(p["key"], p["values"], p["broadcast"], p["joint"]) for p in spec["parameters"]]
    sw = Sweep(
        info["name"], str(info.get("source", info_path)), base, params, spec["combine"], spec["chunk_size"],
        tuple(spec["metrics"]), spec["t_eval"], dict(info.get("summary", {})), str(info.get("title", "")),
    )  # fmt: skip
    if sw.digest != info["digest"]:
        raise SweepError(
            f"{info_path}: the recorded spec does not match its hash; the file, or a function file the scenario "
            "names, was edited since the sweep ran"
        )
    return SweepResult(sw, out)
