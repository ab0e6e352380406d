"""rkarm.plots: the figures and the animation, checked in their pixels.

Figures are rendered to arrays and probed where the data says something must
be drawn (a curve point, a mass, a link), so a figure with the right axes but
nothing (or the wrong thing) in them fails.
"""

from __future__ import annotations

import dataclasses
import itertools
import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

import rkarm
import rkarm.plots as plots
from rkarm.errors import InvalidArgumentError, NotSupportedError

# -- fixtures and pixel helpers ------------------------------------------------------


@pytest.fixture(scope="module")
def tr3() -> rkarm.Trajectory:
    """Example 6.1, 3 links, the full 30 s."""
    return rkarm.simulate(rkarm.load_scenario("baccouch2024-6.1"))


@pytest.fixture(scope="module")
def tr4() -> rkarm.Trajectory:
    return rkarm.simulate(rkarm.load_scenario("baccouch2024-6.4"))


@pytest.fixture(scope="module")
def short3() -> rkarm.Trajectory:
    """Example 6.1 over [0, 2] only: the arm is still moving fast."""
    sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 2.0]})
    return rkarm.simulate(sc)


def _empty(tr: rkarm.Trajectory) -> rkarm.Trajectory:
    arrays = ["t", "theta", "dtheta", "ddtheta", "integral", "reference", "tau", "tau_hat"]
    return dataclasses.replace(tr, **{k: getattr(tr, k)[:0] for k in arrays if getattr(tr, k) is not None})


def _render(fig) -> np.ndarray:
    """The figure's pixels, shape (H, W, 3), uint8."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()


def _panel(img: np.ndarray, ax) -> np.ndarray:
    """The pixels inside an axes' frame (display y runs up, image rows down)."""
    h = img.shape[0]
    b = ax.get_window_extent()
    return img[int(h - b.y1) + 2 : int(h - b.y0) - 2, int(b.x0) + 2 : int(b.x1) - 2]


def _colored(img: np.ndarray) -> np.ndarray:
    """Mask of saturated pixels: curves and arm parts, not white, black text or gray grid."""
    c = img.astype(int)
    return (c.max(axis=2) - c.min(axis=2)) > 60


def _near(img: np.ndarray, ax, xy: np.ndarray, color: str, radius: int = 4, tol: float = 60.0) -> np.ndarray:
    """For each data point (rows of xy, shape (k, 2)): is a pixel of ``color`` within ``radius``
    pixels of where the axes draws it?"""
    h, w = img.shape[:2]
    rgb = np.array(to_rgb(color)) * 255
    disp = ax.transData.transform(np.asarray(xy, dtype=float))
    found = []
    for x, y in disp:
        col, row = round(x), round(h - y)
        patch = img[max(row - radius, 0) : min(row + radius + 1, h), max(col - radius, 0) : min(col + radius + 1, w)]
        dist = np.linalg.norm(patch.astype(float) - rgb, axis=2)
        found.append(bool(patch.size) and float(dist.min()) < tol)
    return np.array(found)


# -- joint figures -------------------------------------------------------------------


def test_joint_figure_draws_theta_error_and_torque(tr3):
    fig = plots.joint_figure(tr3, 2)
    img = _render(fig)
    assert len(fig.axes) == 3
    assert [ax.get_title() for ax in fig.axes] == ["θ2(t)", "e2(t)", "τ2(t)"]
    assert "(rad)" in fig.axes[0].get_ylabel() and "(rad)" in fig.axes[1].get_ylabel()
    assert "(N·m)" in fig.axes[2].get_ylabel()
    assert tr3.name in fig.get_suptitle()
    series = [tr3.theta[:, 1], tr3.error[:, 1], tr3.tau[:, 1]]
    crops = []
    for ax, y in zip(fig.axes, series, strict=True):
        crop = _panel(img, ax)
        crops.append(crop)
        assert _colored(crop).sum() > 300, ax.get_title()
        # The curve passes through its data: probe 12 points along the run (inside the frame,
        # and before the settled part where the dashed target lies over θ).
        k = np.linspace(0.02 * tr3.t.size, 0.7 * tr3.t.size, 12).astype(int)
        pts = np.column_stack([tr3.t[k], y[k]])
        curve = max(ax.lines, key=lambda ln: len(ln.get_xdata()))  # the first full-length line, not a zero line
        assert _near(img, ax, pts, curve.get_color()).all()
    # The three panels hold different curves.
    for a in range(3):
        for b in range(a + 1, 3):
            s = tuple(min(x, y) for x, y in zip(crops[a].shape, crops[b].shape, strict=True))
            diff = np.abs(crops[a][: s[0], : s[1]].astype(int) - crops[b][: s[0], : s[1]].astype(int))
            assert diff.mean() > 1.0


def test_joint_figure_dashes_the_target(tr3):
    fig = plots.joint_figure(tr3, 1)
    img = _render(fig)
    ax = fig.axes[0]
    ref = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
    assert len(ref) == 1
    np.testing.assert_allclose(ref[0].get_ydata(), tr3.target[0])
    # Probe the late part of the dashed line, where θ has settled, at many points: a dashed
    # line is drawn at most of them.
    t = np.linspace(tr3.t[-1] * 0.5, tr3.t[-1] * 0.98, 30)
    hits = _near(img, ax, np.column_stack([t, np.full_like(t, tr3.target[0])]), "black", radius=3, tol=120)
    assert hits.mean() > 0.5


@pytest.mark.parametrize("bad", [0, 4, -1, 1.5, True, "2"])
def test_joint_out_of_range_names_the_range(tr3, bad):
    with pytest.raises(InvalidArgumentError, match="1 to 3"):
        plots.joint_figure(tr3, bad)


def test_joint_accepts_numpy_integers(tr3):
    assert len(plots.joint_figure(tr3, np.int64(3)).axes) == 3


def test_joints_figure_one_row_per_joint(tr4):
    fig = plots.joints_figure(tr4)
    img = _render(fig)
    assert len(fig.axes) == 3 * 4
    for i in range(4):
        row = fig.axes[3 * i : 3 * i + 3]
        assert [ax.get_title() for ax in row] == [f"θ{i + 1}(t)", f"e{i + 1}(t)", f"τ{i + 1}(t)"]
        for ax in row:
            assert _colored(_panel(img, ax)).sum() > 100, ax.get_title()
        k = np.linspace(0.02 * tr4.t.size, 0.9 * tr4.t.size, 8).astype(int)
        assert _near(img, row[2], np.column_stack([tr4.t[k], tr4.tau[k, i]]), row[2].lines[-1].get_color()).all()
    # Rows are positioned top to bottom in joint order.
    tops = [fig.axes[3 * i].get_window_extent().y1 for i in range(4)]
    assert tops == sorted(tops, reverse=True)


# -- poses ------------------------------------------------------------------------


def test_poses_figure_draws_the_arm_where_it_is(tr4):
    fig = plots.poses_figure(tr4)
    img = _render(fig)
    left, right = fig.axes[:2]
    for ax, k in ((left, 0), (right, -1)):
        pts = np.vstack([[0.0, 0.0], tr4.positions[k]])
        assert _near(img, ax, pts[1:], plots.MASS_COLOR).all()
        assert _near(img, ax, (pts[1:] + pts[:-1]) / 2, plots.LINK_COLOR).all()  # link midpoints
        assert _near(img, ax, pts[:1], plots.BASE_COLOR, tol=30).all()
        assert ax.get_aspect() == 1.0
    crop_l, crop_r = _panel(img, left), _panel(img, right)
    s = tuple(min(a, b) for a, b in zip(crop_l.shape, crop_r.shape, strict=True))
    assert np.abs(crop_l[: s[0], : s[1]].astype(int) - crop_r[: s[0], : s[1]].astype(int)).mean() > 1.0
    for crop in (crop_l, crop_r):
        assert _colored(crop).sum() > 500


def _away_from(points: np.ndarray, pose: np.ndarray, distance: float) -> np.ndarray:
    """The rows of points (k, 2) farther than ``distance`` from every link of pose (n + 1, 2)."""
    a, b = pose[:-1], pose[1:]
    d = b - a
    u = np.clip(np.einsum("kij,ij->ki", points[:, None, :] - a, d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    closest = a + u[..., None] * d
    return points[np.linalg.norm(points[:, None, :] - closest, axis=2).min(axis=1) > distance]


def test_poses_figure_trace_only_when_asked(tr3):
    # Probe the trace where neither pose covers it.
    final = np.vstack([[0.0, 0.0], tr3.positions[-1]])
    initial = np.vstack([[0.0, 0.0], tr3.positions[0]])
    ee = tr3.end_effector[:: tr3.t.size // 200]
    probe = _away_from(_away_from(ee, final, 0.25), initial, 0.25)
    assert len(probe) >= 5
    with_trace = plots.poses_figure(tr3)
    img = _render(with_trace)
    assert _near(img, with_trace.axes[1], probe, plots.TRACE_COLOR, radius=3).mean() > 0.9
    assert not _near(img, with_trace.axes[0], probe, plots.TRACE_COLOR, radius=3).any()
    without = plots.poses_figure(tr3, trace=False, target=False)
    img2 = _render(without)
    assert not _near(img2, without.axes[1], probe, plots.TRACE_COLOR, radius=3).any()


def test_poses_figure_shows_the_target_faintly():
    # Stop early, before the arm arrives, so the dashed target pose is not hidden under it.
    sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({"simulation.t_span": [0.0, 0.3]})
    tr = rkarm.simulate(sc)
    fig = plots.poses_figure(tr, trace=False)
    img = _render(fig)
    goal = np.vstack([[0.0, 0.0], tr.chain.positions(tr.target)])
    # Points along the target's links, away from both drawn poses.
    along = np.concatenate([a + np.linspace(0.1, 0.9, 9)[:, None] * (b - a) for a, b in itertools.pairwise(goal)])
    for k in (0, -1):
        along = _away_from(along, np.vstack([[0.0, 0.0], tr.positions[k]]), 0.2)
    assert len(along) >= 5
    hits = _near(img, fig.axes[1], along, plots.TARGET_COLOR, radius=3, tol=50)
    assert hits.mean() > 0.6  # dashed: most probes land on a dash
    assert not _near(img, fig.axes[0], along, plots.TARGET_COLOR, radius=3, tol=50).any()


# -- save_all -------------------------------------------------------------------


def test_save_all_writes_every_figure(tr3, tmp_path):
    out = tmp_path / "figs" / "nested"
    paths = plots.save_all(tr3, out)
    names = [p.name for p in paths]
    assert names == ["joints.png", "joint_1.png", "joint_2.png", "joint_3.png", "poses.png"]
    for p in paths:
        assert p.parent == out and p.is_file()
        with Image.open(p) as im:
            a = np.asarray(im.convert("RGB"))
        assert a.shape[0] > 300 and a.shape[1] > 600
        assert _colored(a).mean() > 0.005, p.name
    with Image.open(out / "joint_1.png") as a, Image.open(out / "joint_2.png") as b:
        assert not np.array_equal(np.asarray(a), np.asarray(b))


# -- animation -------------------------------------------------------------------


def _gif_frames(path: Path) -> tuple[list[np.ndarray], int]:
    with Image.open(path) as im:
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
        return frames, int(im.info["duration"])


def test_animate_gif_shows_the_arm_moving(short3, tmp_path):
    p = plots.animate(short3, tmp_path / "arm.gif", fps=10)
    assert p == tmp_path / "arm.gif"
    frames, delay = _gif_frames(p)
    assert len(frames) == 21  # 2 s of run in real time at 10 fps, both ends included
    assert delay == 100
    link = np.array(to_rgb(plots.LINK_COLOR)) * 255
    masks = []
    for f in frames:
        assert _colored(f).sum() > 200  # not blank: the arm is drawn
        mask = np.linalg.norm(f.astype(float) - link, axis=2) < 40
        assert mask.sum() > 50
        masks.append(mask)
    for a, b in itertools.pairwise(frames):
        assert not np.array_equal(a, b)
    # The links themselves move (not just the clock): their pixels differ between frames.
    moved = [np.logical_xor(a, b).sum() for a, b in itertools.pairwise(masks[:11])]
    assert min(moved) > 20


def test_animate_default_speed_caps_the_video(tr3, tmp_path):
    # A 30 s run plays in 10 s of video: at 2 fps that is 21 frames.
    frames, delay = _gif_frames(plots.animate(tr3, tmp_path / "a.gif", fps=2))
    assert len(frames) == 21 and delay == 500
    frames, _ = _gif_frames(plots.animate(tr3, tmp_path / "b.gif", fps=5, duration=1.0, trace=False))
    assert len(frames) == 6


def test_animate_rejects_bad_input(tr3, short3, tmp_path):
    with pytest.raises(InvalidArgumentError, match=r"\.gif or \.mp4"):
        plots.animate(short3, tmp_path / "arm.avi")
    with pytest.raises(InvalidArgumentError, match="does not exist"):
        plots.animate(short3, tmp_path / "missing" / "arm.gif")
    with pytest.raises(InvalidArgumentError, match="fps"):
        plots.animate(short3, tmp_path / "arm.gif", fps=0)
    with pytest.raises(InvalidArgumentError, match="duration"):
        plots.animate(short3, tmp_path / "arm.gif", duration=-1.0)
    one = dataclasses.replace(_empty(tr3), t=tr3.t[:1], theta=tr3.theta[:1])
    with pytest.raises(InvalidArgumentError, match="at least 2 records"):
        plots.animate(one, tmp_path / "arm.gif")


def test_empty_trajectory_is_a_clear_error(tr3, tmp_path):
    empty = _empty(tr3)
    calls = [
        lambda: plots.joint_figure(empty, 1),
        lambda: plots.joints_figure(empty),
        lambda: plots.poses_figure(empty),
        lambda: plots.save_all(empty, tmp_path),
        lambda: plots.animate(empty, tmp_path / "a.gif"),
    ]
    for call in calls:
        with pytest.raises(InvalidArgumentError, match="no records"):
            call()
    with pytest.raises(InvalidArgumentError, match="Trajectory"):
        plots.joints_figure("not a trajectory")


def test_mp4_without_ffmpeg_says_so(short3, tmp_path):
    with matplotlib.rc_context({"animation.ffmpeg_path": str(tmp_path / "no-such-ffmpeg")}):
        with pytest.raises(NotSupportedError, match="ffmpeg"):
            plots.animate(short3, tmp_path / "arm.mp4")
    assert not (tmp_path / "arm.mp4").exists()


def test_mp4_pipes_raw_frames_to_ffmpeg(short3, tmp_path):
    # A stand-in ffmpeg that checks the arguments rkarm passes and records what it was fed,
    # so the MP4 path is exercised without a real ffmpeg on the machine.
    fake = tmp_path / "ffmpeg"
    fake.write_text(
        f"#!{sys.executable}\n"
        + textwrap.dedent(
            """
            import sys
            args = sys.argv[1:]
            w, h = map(int, args[args.index("-s") + 1].split("x"))
            assert args[args.index("-pix_fmt") + 1] == "rgb24" and args[args.index("-i") + 1] == "-"
            data = sys.stdin.buffer.read()
            assert len(data) % (w * h * 3) == 0
            with open(args[-1], "w") as f:
                f.write(f"{w} {h} {len(data) // (w * h * 3)} {args[args.index('-r') + 1]}")
            """
        )
    )
    fake.chmod(0o755)
    with matplotlib.rc_context({"animation.ffmpeg_path": str(fake)}):
        p = plots.animate(short3, tmp_path / "arm.mp4", fps=5)
    w, h, n, rate = p.read_text().split()
    assert int(n) == 11 and rate == "5" and int(w) > 200 and int(h) > 200


def test_mp4_reports_an_ffmpeg_failure(short3, tmp_path):
    fake = tmp_path / "ffmpeg"
    fake.write_text(f"#!{sys.executable}\nimport sys\nsys.stderr.write('Unknown encoder libx264')\nsys.exit(1)\n")
    fake.chmod(0o755)
    with matplotlib.rc_context({"animation.ffmpeg_path": str(fake)}):
        with pytest.raises(RuntimeError, match="Unknown encoder libx264"):
            plots.animate(short3, tmp_path / "arm.mp4", fps=5)


# -- headless ---------------------------------------------------------------------


def test_plots_leave_pyplot_alone(tmp_path):
    # In a fresh interpreter: drawing and animating must not import pyplot (which would pick
    # a GUI backend on a desktop and register figures globally).
    code = textwrap.dedent(
        f"""
        import sys
        import rkarm
        import rkarm.plots as plots
        sc = rkarm.load_scenario("baccouch2024-6.1").with_overrides({{"simulation.t_span": [0.0, 0.5]}})
        tr = rkarm.simulate(sc)
        plots.save_all(tr, {str(tmp_path)!r}, dpi=40)
        plots.animate(tr, {str(tmp_path / "a.gif")!r}, fps=4, dpi=40)
        print("matplotlib.pyplot" in sys.modules)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == "False"
