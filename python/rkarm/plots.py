"""Figures and animations of a closed-loop run (:class:`rkarm.Trajectory`).

The layouts follow Baccouch & Sun (2024): for every joint i one row of three
panels, θ_i(t) (with the set point dashed), e_i(t) and τ_i(t); and the arm at
its initial (left) and final (right) pose.

Example (not a doctest: it writes files)::

    import rkarm, rkarm.plots
    tr = rkarm.simulate(rkarm.load_scenario("baccouch2024-6.1"))
    fig = rkarm.plots.joint_figure(tr, 3)           # θ3, e3, τ3
    paths = rkarm.plots.save_all(tr, "out")         # joints.png, joint_<i>.png, poses.png
    rkarm.plots.animate(tr, "out/arm.gif")          # 10 s of video, 3x real time

Everything is drawn on :class:`matplotlib.figure.Figure` objects with an Agg
canvas attached, never through pyplot: no backend is selected, no figure is
registered globally, so the functions work headless and leave the caller's
matplotlib state alone. The returned figures need no ``plt.close``.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib import rcParams
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from . import _checks as checks
from .errors import InvalidArgumentError, NotSupportedError
from .models import reach
from .scenarios import ReducedArmRun, SystemRun
from .simulation import Trajectory

__all__ = [
    "BASE_COLOR",
    "LINK_COLOR",
    "MASS_COLOR",
    "MAX_VIDEO_SECONDS",
    "TARGET_COLOR",
    "TRACE_COLOR",
    "animate",
    "check_figure_path",
    "joint_figure",
    "joints_figure",
    "poses_figure",
    "save_all",
]

Array = NDArray[np.float64]

#: Colours of the arm drawings (public so that tests and callers can find them in the pixels).
LINK_COLOR = "#1f4e9c"
MASS_COLOR = "#d1495b"
BASE_COLOR = "#000000"
TARGET_COLOR = "#8c8c8c"
TRACE_COLOR = "#2a9d8f"

#: By default an animation plays in real time but lasts at most this many seconds of video.
MAX_VIDEO_SECONDS = 10.0

# One colour per quantity, the same in every joint figure, so rows can be compared at a glance.
_THETA_COLOR = "#1f77b4"
_ERROR_COLOR = "#d62728"
_TAU_COLOR = "#2ca02c"


# -- validation -------------------------------------------------------------------


def _check_trajectory(tr: object, what: str, min_records: int = 1) -> Trajectory:
    if not isinstance(tr, Trajectory):
        raise InvalidArgumentError(
            f"{what}: expected an rkarm.Trajectory (from rkarm.simulate), got {type(tr).__name__}"
        )
    m = int(tr.t.size)
    if m == 0:
        raise InvalidArgumentError(
            f"{what}: the trajectory {tr.name!r} has no records (the run stopped before the first one); nothing to draw"
        )
    if m < min_records:
        raise InvalidArgumentError(f"{what}: needs at least {min_records} records, the trajectory {tr.name!r} has {m}")
    return tr


def _check_joint(tr: Trajectory, joint: object) -> int:
    """The 0-based index of the 1-based ``joint`` (as in the paper's θ1..θn)."""
    n = tr.n
    # Python and numpy integers; bools are refused although they are ints, since True would
    # silently mean joint 1, and floats since 2.5 has no meaning.
    if isinstance(joint, bool) or not isinstance(joint, int | np.integer):
        raise InvalidArgumentError(f"joint: expected an integer from 1 to {n} (1-based), got {joint!r}")
    i = int(joint)
    if not 1 <= i <= n:
        raise InvalidArgumentError(f"joint: expected 1 to {n} (1-based, the arm has {n} joints), got {i}")
    return i - 1


def check_figure_path(path: str | Path, what: str = "path") -> Path:
    """``path`` as a figure file matplotlib can write: a known suffix (png, pdf, svg, ...) and an existing
    folder, checked before any drawing; otherwise an InvalidArgumentError naming ``what`` and the choices."""
    p = Path(path)
    formats = sorted(FigureCanvasAgg.get_supported_filetypes())
    suffix = p.suffix.lower().lstrip(".")
    if suffix not in formats:
        got = f"the suffix .{suffix}" if suffix else "no suffix"
        choices = ", .".join(formats)
        raise InvalidArgumentError(f"{what} {str(p)!r}: {got} is not a figure format; end it in one of .{choices}")
    if p.is_dir():
        raise InvalidArgumentError(f"{what} {str(p)!r}: is a directory; give a file name such as {p / 'figure.png'}")
    if not p.parent.is_dir():
        raise InvalidArgumentError(f"{what} {str(p)!r}: the folder {str(p.parent)!r} does not exist; create it first")
    return p


# -- shared pieces ----------------------------------------------------------------


def _figure(
    width: float, height: float, dpi: float = 100.0, layout: Literal["constrained"] | None = "constrained"
) -> Figure:
    """A pyplot-free figure with an Agg canvas, so ``fig.canvas.draw()`` and ``buffer_rgba()`` work."""
    fig = Figure(figsize=(width, height), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _suptitle(tr: Trajectory, what: str) -> str:
    s = f"{tr.name}: {what} ({tr.method}, {tr.controller.law}"
    if tr.sampling != "continuous":
        s += f", {tr.sampling}"
    s += ")"
    if not tr.success:
        # A stopped run keeps its records; say so, or the truncated time axis looks like a bug.
        s += f"\nstopped at t = {tr.t[-1]:.4g} s: {tr.message}"
    return s


def _draw_joint(axes: tuple[Axes, Axes, Axes], tr: Trajectory, i: int, xlabel: bool = True) -> None:
    """θ_i, e_i, τ_i (i 0-based) into three axes."""
    k = i + 1
    t = tr.t
    ax_th, ax_e, ax_tau = axes
    ax_th.plot(t, tr.theta[:, i], color=_THETA_COLOR, lw=1.4, label=f"θ{k}")
    # The reference, not just the final target: with a quintic path θ_d moves, and the
    # dashed line is what θ should follow; for a set point it is the target line.
    ax_th.plot(t, tr.reference[:, i], color="black", lw=1.0, ls="--", label=f"θd{k} = {tr.target[i]:.4g}")
    ax_th.legend(loc="best", fontsize="small", frameon=False)
    ax_th.set_title(f"θ{k}(t)")
    ax_th.set_ylabel(f"θ{k} (rad)")

    ax_e.axhline(0.0, color="0.6", lw=0.6)
    ax_e.plot(t, tr.error[:, i], color=_ERROR_COLOR, lw=1.4)
    ax_e.set_title(f"e{k}(t)")
    ax_e.set_ylabel(f"e{k} (rad)")

    ax_tau.axhline(0.0, color="0.6", lw=0.6)
    ax_tau.plot(t, tr.tau[:, i], color=_TAU_COLOR, lw=1.4)
    ax_tau.set_title(f"τ{k}(t)")
    ax_tau.set_ylabel(f"τ{k} (N·m)")

    for ax in axes:
        ax.set_xlim(float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
        ax.grid(True, lw=0.4, alpha=0.5)
        if xlabel:
            ax.set_xlabel("t (s)")


def _pose_points(tr: Trajectory, theta: Array) -> Array:
    """The base followed by the link ends for one pose, shape ``(n + 1, 2)``: the arm's
    ``frame_origins`` (what every arm model provides to be drawn) in the plane of the drawing."""
    return np.asarray(tr.chain.frame_origins(np.asarray(theta, dtype=np.float64)), dtype=np.float64)[:, :2]


def _mass_sizes(tr: Trajectory) -> Array:
    """Marker areas (points²) growing with the mass, shape ``(n,)``; the lightest stays visible."""
    m = np.asarray(tr.chain.masses, dtype=np.float64)
    return 25.0 + 110.0 * m / float(m.max())


def _arm_limits(tr: Trajectory, extra: Array | None = None) -> tuple[float, float, float, float]:
    """Bounds (x0, x1, y0, y1) enclosing the base, every recorded mass position and ``extra``
    points (shape (k, 2)), widened so that the width/height ratio lies in [0.75, 1.5].

    The recorded positions are used rather than the reach: a hanging or folded arm
    would otherwise occupy a small corner of the panel. The ratio bound keeps an arm that
    only swings in a thin strip (a vertical start, say) from giving a sliver of a panel;
    callers size their figures from the ratio, so the equal-aspect axes fill them.
    """
    pts = tr.positions.reshape(-1, 2)
    pts = np.vstack([pts, np.zeros((1, 2))] + ([extra] if extra is not None else []))
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    floor = 0.05 * reach(tr.chain)  # a degenerate (all-in-a-point) extent
    w, h = max(float(hi[0] - lo[0]), floor), max(float(hi[1] - lo[1]), floor)
    w, h = max(w, 0.75 * h), max(h, w / 1.5)
    cx, cy = float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2
    pad = 0.06 * max(w, h)
    return cx - w / 2 - pad, cx + w / 2 + pad, cy - h / 2 - pad, cy + h / 2 + pad


def _ratio(limits: tuple[float, float, float, float]) -> float:
    x0, x1, y0, y1 = limits
    return (x1 - x0) / (y1 - y0)


def _setup_arm_axes(ax: Axes, limits: tuple[float, float, float, float]) -> None:
    x0, x1, y0, y1 = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _draw_base(ax: Axes) -> None:
    ax.plot([0.0], [0.0], marker="s", ms=9, color=BASE_COLOR, ls="none", zorder=5, label="base")


def _draw_pose(ax: Axes, tr: Trajectory, points: Array, label: str) -> None:
    ax.plot(points[:, 0], points[:, 1], color=LINK_COLOR, lw=2.4, solid_capstyle="round", zorder=3, label=label)
    ax.scatter(points[1:, 0], points[1:, 1], s=_mass_sizes(tr), color=MASS_COLOR, edgecolors="#5a1a22", zorder=4)


# -- public figures ---------------------------------------------------------------


def joint_figure(tr: Trajectory, joint: int) -> Figure:
    """The paper's three panels for one joint: θ_i(t) (target dashed), e_i(t), τ_i(t).

    Parameters
    ----------
    tr : Trajectory
        A run with m >= 1 records; ``tr.theta``, ``tr.error``, ``tr.tau`` have shape (m, n).
    joint : int
        1-based joint number, 1 <= joint <= n (θ1 is the link at the base).

    Returns
    -------
    matplotlib.figure.Figure
        One row of three axes (``fig.axes[0:3]``), with an Agg canvas.

    Raises
    ------
    rkarm.errors.InvalidArgumentError
        ``joint`` out of range (the message gives the range), or no records.
    """
    tr = _check_trajectory(tr, "joint_figure")
    i = _check_joint(tr, joint)
    fig = _figure(13.0, 3.8)
    axes = fig.subplots(1, 3)
    _draw_joint((axes[0], axes[1], axes[2]), tr, i)
    fig.suptitle(_suptitle(tr, f"joint {i + 1}"))
    return fig


def joints_figure(tr: Trajectory) -> Figure:
    """Every joint, one row per joint with the columns θ_i(t), e_i(t), τ_i(t).

    Parameters
    ----------
    tr : Trajectory
        A run with m >= 1 records of n joints.

    Returns
    -------
    matplotlib.figure.Figure
        n rows by 3 columns of axes (``fig.axes[3 * (i - 1) + c]`` is joint i, column c),
        time axes shared within each column.
    """
    tr = _check_trajectory(tr, "joints_figure")
    n = tr.n
    fig = _figure(13.0, 2.3 * n + 0.9)
    axes = fig.subplots(n, 3, sharex=True, squeeze=False)
    for i in range(n):
        _draw_joint((axes[i, 0], axes[i, 1], axes[i, 2]), tr, i, xlabel=i == n - 1)
    fig.suptitle(_suptitle(tr, "θ_i(t) (left), e_i(t) (middle), τ_i(t) (right)"))
    return fig


def poses_figure(tr: Trajectory, *, target: bool = True, trace: bool = True) -> Figure:
    """The arm at its initial (left) and final (right) pose, as in the paper's pose figures.

    Links are lines from the base through each mass, masses are dots whose area grows
    with the mass, the base is a black square. Both panels share their (equal-aspect)
    bounds, which enclose every recorded position, so the two poses compare directly.

    Parameters
    ----------
    tr : Trajectory
        A run with m >= 1 records; ``tr.positions`` has shape (m, n, 2).
    target : bool
        Draw the target pose (``tr.target``, shape (n,)) dashed and faint on the right.
    trace : bool
        Draw the end-effector path (``tr.end_effector``, shape (m, 2)) thin on the right.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: ``fig.axes[0]`` the initial pose, ``fig.axes[1]`` the final one; 3-D axes
        (equal scales on x, y, z) for an arm that leaves the plane z = 0, such as a URDF arm.
    """
    tr = _check_trajectory(tr, "poses_figure")
    if _is_spatial(tr):
        return _poses_figure_3d(tr, target=target, trace=trace)
    goal = _pose_points(tr, tr.target)
    limits = _arm_limits(tr, goal)
    # Panel height 4.4 in; the width follows the bounds so the equal-aspect axes fill it.
    fig = _figure(2 * 4.4 * _ratio(limits) + 1.8, 5.9)
    left, right = fig.subplots(1, 2, sharex=True, sharey=True)
    for ax, k, name in ((left, 0, "initial"), (right, -1, "final")):
        _setup_arm_axes(ax, limits)
        _draw_base(ax)
        _draw_pose(ax, tr, _pose_points(tr, tr.theta[k]), f"{name} pose")
        ax.set_title(f"{name} position, t = {tr.t[k]:.4g} s")
    if target:
        right.plot(
            goal[:, 0],
            goal[:, 1],
            color=TARGET_COLOR,
            lw=1.6,
            ls="--",
            marker="o",
            mfc="none",
            ms=5,
            alpha=0.7,
            zorder=2,
            label="target pose",
        )
    if trace:
        ee = tr.end_effector
        right.plot(ee[:, 0], ee[:, 1], color=TRACE_COLOR, lw=0.9, alpha=0.9, zorder=1, label="end-effector path")
    right.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize="small", frameon=False)
    fig.suptitle(_suptitle(tr, "initial (left) and final (right) position"))
    return fig


def _is_spatial(tr: Trajectory) -> bool:
    """Whether the recorded poses leave the plane z = 0 (then they are drawn in 3-D)."""
    z = np.asarray(tr.chain.frame_origins(tr.theta), dtype=np.float64)[..., 2]
    z = z[np.isfinite(z)]
    return bool(z.size) and float(np.ptp(z)) > 1e-9 * reach(tr.chain)


def _spatial_points(tr: Trajectory) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every record's frame origins, shape (m, n + 1, 3), and the target pose's, (n + 1, 3)."""
    pts = np.asarray(tr.chain.frame_origins(tr.theta), dtype=np.float64)
    goal = np.asarray(tr.chain.frame_origins(np.asarray(tr.target, dtype=np.float64)), dtype=np.float64)
    return pts, goal


def _setup_3d_axes(ax: Any, tr: Trajectory, pts: NDArray[np.float64], goal: NDArray[np.float64]) -> None:
    """3-D axes with equal scales that enclose every recorded frame origin, the target pose and the
    base (drawn)."""
    every = np.vstack([pts.reshape(-1, 3), goal, np.zeros((1, 3))])
    every = every[np.all(np.isfinite(every), axis=1)]
    lo, hi = every.min(axis=0), every.max(axis=0)
    centre, half = (lo + hi) / 2, 1.08 * max(float((hi - lo).max()) / 2, 0.05 * reach(tr.chain))
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.plot([0.0], [0.0], [0.0], marker="s", ms=8, color=BASE_COLOR, ls="none", label="base")


def _poses_figure_3d(tr: Trajectory, *, target: bool, trace: bool) -> Figure:
    """:func:`poses_figure` in 3-D: the same marks on axes with equal scales that enclose every
    recorded frame origin and the target pose."""
    pts, goal = _spatial_points(tr)
    fig = _figure(12.5, 6.2)
    axes = [fig.add_subplot(1, 2, k, projection="3d") for k in (1, 2)]
    for ax, k, name in ((axes[0], 0, "initial"), (axes[1], -1, "final")):
        _setup_3d_axes(ax, tr, pts, goal)
        p = pts[k]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=LINK_COLOR, lw=2.4, label=f"{name} pose")
        ax.scatter(p[1:, 0], p[1:, 1], p[1:, 2], s=_mass_sizes(tr), color=MASS_COLOR, edgecolors="#5a1a22")
        ax.set_title(f"{name} position, t = {tr.t[k]:.4g} s")
    right = axes[1]
    if target:
        right.plot(goal[:, 0], goal[:, 1], goal[:, 2], color=TARGET_COLOR, lw=1.6, ls="--", marker="o",
                   mfc="none", ms=5, alpha=0.7, label="target pose")  # fmt: skip
    if trace:
        ee = pts[:, -1, :]
        right.plot(ee[:, 0], ee[:, 1], ee[:, 2], color=TRACE_COLOR, lw=0.9, alpha=0.9, label="end-effector path")
    right.legend(loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=2, fontsize="small", frameon=False)
    fig.suptitle(_suptitle(tr, "initial (left) and final (right) position"))
    return fig


def save_all(tr: Trajectory, out_dir: str | Path, *, dpi: float = 110.0) -> list[Path]:
    """Write the overview ``joints.png``, ``joint_<i>.png`` for i = 1..n and ``poses.png``.

    Parameters
    ----------
    tr : Trajectory
        A run with m >= 1 records of n joints.
    out_dir : str or Path
        Created (with parents) if missing; existing files of those names are replaced.
    dpi : float

    Returns
    -------
    list of Path
        The n + 2 files, in the order joints, joint_1 .. joint_n, poses.
    """
    tr = _check_trajectory(tr, "save_all")
    dpi = checks.positive("dpi", dpi, "150")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[tuple[str, Figure]] = [("joints.png", joints_figure(tr))]
    figures += [(f"joint_{k}.png", joint_figure(tr, k)) for k in range(1, tr.n + 1)]
    figures.append(("poses.png", poses_figure(tr)))
    paths = []
    for name, fig in figures:
        p = out / name
        fig.savefig(p, dpi=dpi)
        paths.append(p)
    return paths


# -- animation --------------------------------------------------------------------


def _frame_records(t: Array, n_frames: int) -> tuple[Array, NDArray[np.intp]]:
    """Frame times uniform over [t0, t_end] (shape (F,)) and the nearest record to each (shape (F,))."""
    times = np.linspace(float(t[0]), float(t[-1]), n_frames)
    j = np.clip(np.searchsorted(t, times), 1, t.size - 1)
    # Nearest rather than the record at or after: with a coarse output step the arm would
    # otherwise run up to one record ahead of the printed time.
    take_left = (times - t[j - 1]) <= (t[j] - times)
    return times, np.where(take_left, j - 1, j).astype(np.intp)


def _frame_renderer_3d(
    tr: Trajectory, speed: float, trace: bool, dpi: float
) -> Callable[[float, int], NDArray[np.uint8]]:
    """:func:`_frame_renderer` for an arm that leaves the plane: one 3-D view (the axes, the base
    and the target pose rendered once), the arm, the end-effector path and the clock blitted
    over it per frame."""
    pts, goal = _spatial_points(tr)
    fig = _figure(6.4, 6.0, dpi=dpi, layout=None)
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.04, top=0.93)
    ax = fig.add_subplot(projection="3d")
    _setup_3d_axes(ax, tr, pts, goal)
    ax.plot(goal[:, 0], goal[:, 1], goal[:, 2], color=TARGET_COLOR, lw=1.4, ls="--", alpha=0.6)
    rate = "real time" if abs(speed - 1.0) < 1e-9 else f"{speed:.3g}× real time"
    ax.set_title(f"{tr.name} ({rate})", fontsize="medium")
    (trace_line,) = ax.plot([], [], [], color=TRACE_COLOR, lw=0.9, animated=True)
    (links,) = ax.plot([], [], [], color=LINK_COLOR, lw=2.4, marker="o", ms=6, mfc=MASS_COLOR, mec="#5a1a22",
                       animated=True)  # fmt: skip
    clock = fig.text(0.03, 0.96, "", va="top", ha="left", family="monospace", animated=True)
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)
    canvas.draw()  # type: ignore[no-untyped-call]  # fixes the view's projection, which the blits reuse
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[no-untyped-call]
    ee = pts[:, -1, :]

    def render(t_frame: float, k: int) -> NDArray[np.uint8]:
        canvas.restore_region(background)  # type: ignore[no-untyped-call]
        links.set_data_3d(pts[k, :, 0], pts[k, :, 1], pts[k, :, 2])
        trace_line.set_data_3d(ee[: k + 1, 0], ee[: k + 1, 1], ee[: k + 1, 2])
        clock.set_text(f"t = {t_frame:6.2f} s")
        for a in [trace_line, links] if trace else [links]:
            ax.draw_artist(a)
        fig.draw_artist(clock)
        rgb: NDArray[np.uint8] = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[no-untyped-call]
        return rgb

    return render


def _frame_renderer(tr: Trajectory, speed: float, trace: bool, dpi: float) -> Callable[[float, int], NDArray[np.uint8]]:
    """A function (simulated time, record index) -> RGB frame of shape (H, W, 3), by blitting:
    the static parts (axes, grid, base, target) are rendered once, and per frame only the arm,
    the trace and the clock are drawn over a restored copy of that background. A full redraw
    per frame (what ``Animation.save`` does) is several times slower. Frames do not depend on
    the order they are asked for."""
    goal = _pose_points(tr, tr.target)
    limits = _arm_limits(tr, goal)
    # A 4.4 in tall data area plus fixed margins (in inches, so they do not scale with the width).
    width, height = 4.4 * _ratio(limits) + 1.0, 5.3
    fig = _figure(width, height, dpi=dpi, layout=None)
    fig.subplots_adjust(left=0.8 / width, right=1 - 0.2 / width, bottom=0.55 / height, top=1 - 0.35 / height)
    ax = fig.add_subplot()
    _setup_arm_axes(ax, limits)
    ax.plot(goal[:, 0], goal[:, 1], color=TARGET_COLOR, lw=1.4, ls="--", alpha=0.6, zorder=1)
    _draw_base(ax)
    rate = "real time" if abs(speed - 1.0) < 1e-9 else f"{speed:.3g}× real time"
    ax.set_title(f"{tr.name} ({rate})", fontsize="medium")

    pos = tr.positions
    ee = tr.end_effector
    (trace_line,) = ax.plot([], [], color=TRACE_COLOR, lw=0.9, zorder=2, animated=True)
    (links,) = ax.plot([], [], color=LINK_COLOR, lw=2.4, solid_capstyle="round", zorder=3, animated=True)
    masses = ax.scatter(
        pos[0, :, 0], pos[0, :, 1], s=_mass_sizes(tr), color=MASS_COLOR, edgecolors="#5a1a22", zorder=4, animated=True
    )
    clock = ax.text(
        0.03,
        0.96,
        "",
        transform=ax.transAxes,
        va="top",
        ha="left",
        family="monospace",
        animated=True,
        bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 2},  # readable over the trace
    )

    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)
    # FigureCanvasAgg has no annotations in matplotlib's stubs, hence the ignores below.
    canvas.draw()  # type: ignore[no-untyped-call]
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[no-untyped-call]
    artists = [trace_line, links, masses, clock] if trace else [links, masses, clock]

    def render(t_frame: float, k: int) -> NDArray[np.uint8]:
        canvas.restore_region(background)  # type: ignore[no-untyped-call]
        arm = np.vstack([np.zeros((1, 2)), pos[k]])
        links.set_data(arm[:, 0], arm[:, 1])
        masses.set_offsets(pos[k])
        # The trace uses every record up to the frame, not just the frame samples, so it stays
        # smooth when the video is sped up.
        trace_line.set_data(ee[: k + 1, 0], ee[: k + 1, 1])
        clock.set_text(f"t = {t_frame:6.2f} s")
        for a in artists:
            ax.draw_artist(a)
        rgb: NDArray[np.uint8] = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[no-untyped-call]
        return rgb

    return render


def _write_gif(
    render: Callable[[float, int], NDArray[np.uint8]], times: Array, idx: NDArray[np.intp], path: Path, fps: float
) -> None:
    from PIL import Image

    # One palette for the whole clip, from the first, middle and last frames (together they hold
    # every colour: the arm, the finished trace, the background). Per-frame adaptive palettes
    # are five times slower and make the background flicker. Frames are quantized as they are
    # rendered, so only the 8-bit images (a third of the RGB size) are held for Pillow.
    probe = [render(float(times[j]), int(idx[j])) for j in (0, len(times) // 2, len(times) - 1)]
    palette = Image.fromarray(np.concatenate(probe, axis=0)).quantize(colors=64, dither=Image.Dither.NONE)
    images = [
        Image.fromarray(render(float(tf), int(k))).quantize(palette=palette, dither=Image.Dither.NONE)
        for tf, k in zip(times, idx, strict=True)
    ]
    # GIF stores delays in hundredths of a second; Pillow rounds the milliseconds.
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)


def _ffmpeg() -> str | None:
    # Honour matplotlib's setting, so an ffmpeg configured for matplotlib's writers works here too.
    configured = str(rcParams["animation.ffmpeg_path"])
    return shutil.which(configured)


def _write_mp4(frames: Iterator[NDArray[np.uint8]], path: Path, fps: float, exe: str) -> None:
    first = next(frames)
    h, w = first.shape[:2]
    cmd = [
        exe,
        "-y",
        "-loglevel",
        "error",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgb24",
        "-s",
        f"{w}x{h}",
        "-r",
        f"{fps:g}",
        "-i",
        "-",
        # H.264 in yuv420p (what players accept) needs even dimensions.
        "-vf",
        "pad=ceil(iw/2)*2:ceil(ih/2)*2",
        "-c:v",
        "libx264",
        "-pix_fmt",
        "yuv420p",
        str(path),
    ]
    # stderr goes to a file, not a pipe: a chatty ffmpeg could fill a pipe and block while we write.
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log)
        assert proc.stdin is not None
        try:
            proc.stdin.write(first.tobytes())
            for f in frames:
                proc.stdin.write(f.tobytes())
            proc.stdin.close()
        except BrokenPipeError:
            pass  # ffmpeg exited early; its return code and log say why
        code = proc.wait()
        if code != 0:
            log.seek(0)
            msg = log.read().decode(errors="replace").strip()
            raise RuntimeError(f"animate: ffmpeg failed (exit {code}) writing {path}: {msg or 'no message'}")


def animate(
    tr: Trajectory,
    path: str | Path,
    fps: float = 25,
    duration: float | None = None,
    trace: bool = True,
    *,
    dpi: float = 80.0,
) -> Path:
    """Write an animation of the arm's motion: GIF (Pillow), or MP4 (ffmpeg) for a ``.mp4`` path.

    Frames are taken at uniformly spaced simulated times, each showing the nearest record;
    the simulated time is printed in the corner and the end-effector path drawn behind the
    arm. An arm that leaves the plane (a 3-D arm from URDF) is drawn on 3-D axes with equal
    scales, as :func:`poses_figure` draws it. By default the video plays in real time, capped
    at :data:`MAX_VIDEO_SECONDS` (10 s): a 30 s run plays three times faster.

    Parameters
    ----------
    tr : Trajectory
        A run with m >= 2 records (its arm's ``frame_origins``: (m, n + 1, 3)).
    path : str or Path
        Ends in ``.gif`` or ``.mp4``; its folder must exist.
    fps : float
        Frames per second of video.
    duration : float, optional
        Seconds of video (the run is scaled to fit); default min(t_end - t0, 10).
    trace : bool
        Draw the end-effector path up to the current time.
    dpi : float
        Resolution; the frame is 5.3 inches tall (424 pixels at the default 80), its width follows the arm's extent.

    Returns
    -------
    Path
        ``path``. About round(duration * fps) + 1 frames.

    Raises
    ------
    rkarm.errors.InvalidArgumentError
        Fewer than two records, a zero time span, bad ``fps``/``duration``/``dpi``, an
        unknown suffix or a missing folder.
    rkarm.errors.NotSupportedError
        A ``.mp4`` path without ffmpeg.
    """
    tr = _check_trajectory(tr, "animate", min_records=2)
    fps = checks.positive("fps", fps, "20")
    dpi = checks.positive("dpi", dpi, "150")
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InvalidArgumentError(f"path: expected a file ending in .gif or .mp4, got {str(p)!r}")
    if not p.parent.is_dir():
        raise InvalidArgumentError(f"path: the folder {str(p.parent)!r} does not exist")
    exe = None
    if suffix == ".mp4":
        # Checked before any rendering, so a missing ffmpeg fails at once.
        exe = _ffmpeg()
        if exe is None:
            raise NotSupportedError(
                f"animate: writing {p.name} needs ffmpeg, which was not found on PATH "
                f"(nor as matplotlib's rcParams['animation.ffmpeg_path'] = {rcParams['animation.ffmpeg_path']!r}); "
                "install ffmpeg or write a .gif instead"
            )
    span = float(tr.t[-1] - tr.t[0])
    if not span > 0:
        raise InvalidArgumentError(f"animate: the trajectory {tr.name!r} spans no time (t0 = t_end = {tr.t[0]:g})")
    video = min(span, MAX_VIDEO_SECONDS) if duration is None else checks.positive("duration", duration, "10 (s)")
    n_frames = max(2, round(video * fps) + 1)
    times, idx = _frame_records(tr.t, n_frames)
    renderer = _frame_renderer_3d if _is_spatial(tr) else _frame_renderer
    render = renderer(tr, span / video, trace, dpi)
    if exe is None:
        _write_gif(render, times, idx, p, fps)
    else:
        _write_mp4((render(float(tf), int(k)) for tf, k in zip(times, idx, strict=True)), p, fps, exe)
    return p


def system_figure(run: SystemRun) -> Figure:
    """A system scenario's run: each component of the state against t (one panel, up to 8 components
    labelled; a larger state is drawn without a legend).

    Parameters
    ----------
    run : rkarm.scenarios.SystemRun
        ``t`` (m,), ``y`` (m, n).
    """
    fig = _figure(7.0, 4.0)
    ax = fig.subplots()
    n = run.y.shape[1]
    for i in range(n):
        ax.plot(run.t, run.y[:, i], label=f"y{i + 1}", lw=1.2)
    ax.set(xlabel="t", ylabel="y", title="the state")
    if n <= 8:
        ax.legend(fontsize="small")
    step = f"h = {run.h:g}" if run.h is not None else "adaptive"
    fig.suptitle(f"{run.name}: {run.method}, {step}")
    return fig


def reduced_arm_figure(run: ReducedArmRun) -> Figure:
    """The reduced arm's run: joint errors e1, e3 (left) and the deviation from the closed form (right,
    log scale).

    Parameters
    ----------
    run : rkarm.scenarios.ReducedArmRun
        ``t`` (m,), ``e`` and ``exact`` (m, 4).
    """
    fig = _figure(10.0, 3.6)
    left, right = fig.subplots(1, 2)
    for k, label in ((0, "e1 (joint 1)"), (2, "e3 (joint 2)")):
        left.plot(run.t, run.e[:, k], label=f"{label}, {run.method}")
        left.plot(run.t, run.exact[:, k], "--", color=TARGET_COLOR, lw=1)
        right.semilogy(run.t[1:], np.abs(run.error[1:, k]) + 1e-300, label=label)
    left.set(xlabel="t (s)", ylabel="error state", title="states (dashed: closed form)")
    right.set(xlabel="t (s)", ylabel="|numerical - closed form|", title="error against the closed form")
    left.legend(fontsize="small")
    right.legend(fontsize="small")
    step = f"h = {run.h:g}" if run.h is not None else "adaptive"
    fig.suptitle(f"{run.name}: {run.method}, {step}")
    return fig
