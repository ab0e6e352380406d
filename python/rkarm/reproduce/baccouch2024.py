"""Baccouch & Sun (2024), the n-link arm under the paper's PID: examples 6.1-6.6 with their figures and
metrics, and the free-arm energy check that rules out the printed inertia matrix (min form)."""

from __future__ import annotations

import warnings
from fractions import Fraction
from typing import Any

import numpy as np

from .. import plots
from ..ivp import solve_ivp
from ..models import PlanarChain
from ..scenarios import Scenario, load_scenario
from ..simulation import simulate
from ._common import new_figure, sci
from .data import load
from .report import Figure, Report

EXAMPLES = ("6.1", "6.2", "6.3", "6.4", "6.5", "6.6")
ENERGY_T = 3.0


def _chain(sc: Scenario) -> PlanarChain:
    """The paper's arm of a scenario of its examples (planar chains all)."""
    assert isinstance(sc.chain, PlanarChain), sc.name
    return sc.chain


def mass_matrix_min(chain: PlanarChain, theta: np.ndarray) -> np.ndarray:
    """The inertia matrix as printed: M_qk = sum_{i >= min(k, q)} m_i l_k l_q cos(theta_q - theta_k)."""
    m, ln = chain.masses, chain.lengths
    tail = np.cumsum(m[::-1])[::-1]  # S_j = sum_{i >= j} m_i
    n = chain.n
    idx = np.minimum.outer(np.arange(n), np.arange(n))
    return np.asarray(tail[idx] * np.outer(ln, ln) * np.cos(np.subtract.outer(theta, theta)), dtype=np.float64)


def printed_energy(chain: PlanarChain, theta: np.ndarray, dtheta: np.ndarray) -> float:
    """The energy that the printed M would conserve, 1/2 theta'^T M_min theta' + V."""
    v = float(chain.potential_energy(theta))
    return float(0.5 * dtheta @ mass_matrix_min(chain, theta) @ dtheta) + v


def energy_check(chain: PlanarChain, theta0: np.ndarray, t_end: float = ENERGY_T) -> dict[str, Any]:
    """The free arm (tau = 0) from rest at theta0, with the Lagrangian's M (rkarm) and with the printed M.

    Both runs use DOP853 at rtol = atol = 1e-11; the bias c and gravity G are the same (rkarm's, which match the
    printed c_q and g_q). Returns the largest relative energy drift of each, and the lowest eigenvalue of the
    printed M at theta0 (negative: the 'kinetic energy' is indefinite).
    """
    n = chain.n
    y0 = np.concatenate([theta0, np.zeros(n)])
    t_eval = np.linspace(0.0, t_end, 301)
    res = solve_ivp(chain.system(), (0.0, t_end), y0, method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t_eval)
    e = np.asarray(chain.energy(res.y[:n].T, res.y[n:].T), dtype=np.float64)
    scale = max(abs(float(e[0])), 1.0)

    def f_min(t: float, y: np.ndarray) -> np.ndarray:
        th, dth = y[:n], y[n:]
        rhs = -(chain.bias(th, dth) + chain.gravity(th))
        return np.concatenate([dth, np.linalg.solve(mass_matrix_min(chain, th), rhs)])

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            r2 = solve_ivp(f_min, (0.0, t_end), y0, method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t_eval,
                           max_steps=200_000)  # fmt: skip
            ok2, t2, y2 = r2.success, np.asarray(r2.t), np.asarray(r2.y)
        except (np.linalg.LinAlgError, FloatingPointError):
            ok2, t2, y2 = False, np.zeros(1), y0[:, None]
    e_true = np.asarray([float(chain.energy(y2[:n, k], y2[n:, k])) for k in range(y2.shape[1])])
    e_printed = np.asarray([printed_energy(chain, y2[:n, k], y2[n:, k]) for k in range(y2.shape[1])])
    return {
        "t": np.asarray(res.t),
        "drift_max": float(np.max(np.abs(e - e[0]))) / scale,
        "drift_max_series": (e - e[0]) / scale,
        "t_min": t2,
        "min_ok": bool(ok2) and bool(np.all(np.isfinite(y2))),
        "min_t_end": float(t2[-1]),
        "min_message": str(r2.message) if ok2 or t2.size > 1 else "linear algebra error",
        "drift_min_true": float(np.nanmax(np.abs(e_true - e_true[0]))) / scale,
        "drift_min_printed": float(np.nanmax(np.abs(e_printed - e_printed[0]))) / scale,
        "drift_min_series": (e_true - e_true[0]) / scale,
        "min_eig": float(np.linalg.eigvalsh(mass_matrix_min(chain, theta0)).min()),
    }


def pi_multiple(x: float) -> str:
    """``x`` as a multiple of pi ("pi/2", "3pi/2", "0") where it is one to 1e-12 (denominators up to 12), else
    the number."""
    f = Fraction(x / np.pi).limit_denominator(12)
    if abs(float(f) * np.pi - x) > 1e-12:
        return f"{x:.6g}"
    if f == 0:
        return "0"
    num = "pi" if abs(f.numerator) == 1 else f"{abs(f.numerator)}pi"
    return ("-" if f < 0 else "") + num + ("" if f.denominator == 1 else f"/{f.denominator}")


def initial_rows(sc: Scenario, initial: dict[str, Any], gains: dict[str, Any]) -> list[list[str]]:
    """The printed initial conditions and gains of an example (data file) beside the scenario's values."""
    used_theta = [pi_multiple(float(x)) for x in sc.theta0]
    alt = initial.get("alternative")
    rows = [
        [
            "θ(0)",
            initial["value_column"],
            ", ".join(used_theta),
            ("the reading: " + ", ".join(initial["theta"]) + ("" if used_theta == initial["theta"] else " (DIFFERS)"))
            + (f"; the other reading the text allows: {', '.join(alt)}" if alt else ""),
        ]
    ]
    for name, key, start in (("θ'(0)", "dtheta", sc.dtheta0), ("x(0)", "integral", sc.integral0)):
        printed = initial[key]
        used = np.zeros(sc.n) if start is None else np.asarray(start, dtype=np.float64)
        same = [float(v) for v in printed] == used.tolist()
        note = initial.get(f"{key}_note")
        verdict = ("same" if same else "DIFFERS") + (f" ({note})" if note else "")
        rows.append([name, ", ".join(printed), ", ".join(f"{v:g}" for v in used), verdict])
    used_gains = sc.controller.gains
    for name, key in (("K_P", "kp"), ("K_D", "kd"), ("K_I", "ki")):
        used = np.broadcast_to(np.asarray(used_gains[key], dtype=np.float64), (sc.n,)).tolist()
        same = [float(v) for v in gains[key]] == used
        rows.append([name, ", ".join(f"{v:g}" for v in gains[key]), ", ".join(f"{v:g}" for v in used),
                     "same" if same else "DIFFERS"])  # fmt: skip
    return rows


#: The arm of the schematic (Figure 1): example 6.3's, drawn at its initial and its target position.
SCHEMATIC_EXAMPLE = "6.3"


def schematic_figure(sc: Scenario) -> Figure:
    """Figure 1 of the paper, redrawn: the planar n-link arm of the model, point masses m_i at the link ends,
    link lengths l_i, absolute angles theta_i from the x-axis (arcs at the target position), gravity -g y; the
    initial position grey, the target position black. Positions from ``PlanarChain.positions`` (eq. 2.1)."""
    chain = _chain(sc)
    fig = new_figure(6.4, 5.2)
    ax = fig.subplots()
    target = np.asarray(sc.controller.target, dtype=np.float64)
    for theta, color, label in ((np.asarray(sc.theta0), "0.65", "initial θ(0)"), (target, "k", "target θ_f")):
        pts = np.vstack([np.zeros(2), chain.positions(theta)])
        ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=2.5, label=label)
        ax.plot(pts[1:, 0], pts[1:, 1], "o", color=color, ms=9)
    pts = np.vstack([np.zeros(2), chain.positions(target)])
    reach = float(np.sum(chain.lengths))
    for i in range(chain.n):
        (x0, y0), (x1, y1) = pts[i], pts[i + 1]
        r = 0.28 * chain.lengths[i]
        ax.plot([x0, x0 + 1.4 * r], [y0, y0], ":", color="0.4", lw=0.8)
        if abs(target[i]) > 1e-9:
            arc = np.linspace(0.0, target[i], 40)
            ax.plot(x0 + r * np.cos(arc), y0 + r * np.sin(arc), color="#1f77b4", lw=1.0)
            mid = 0.5 * target[i]
            at, label = (x0 + 1.3 * r * np.cos(mid), y0 + 1.3 * r * np.sin(mid)), f"θ{i + 1}"
        else:
            at, label = (x0 + 0.9 * r, y0 - 0.05 * reach), f"θ{i + 1} = 0"
        ax.annotate(label, at, color="#1f77b4", fontsize="small", ha="center", va="center")
        nx, ny = -(y1 - y0), x1 - x0  # the normal of the link, for the length label
        norm = np.hypot(nx, ny) or 1.0
        ax.annotate(f"ℓ{i + 1}", ((x0 + x1) / 2 + 0.06 * reach * nx / norm, (y0 + y1) / 2 + 0.06 * reach * ny / norm),
                    fontsize="small", ha="center", va="center")  # fmt: skip
        ax.annotate(f"m{i + 1}", (x1, y1), xytext=(8, 6), textcoords="offset points", fontsize="small")
    ax.plot([0.0], [0.0], "s", color="k", ms=10)
    ax.annotate("g", xy=(0.9 * reach, 0.0), xytext=(0.9 * reach, 0.25 * reach), color="#d62728", ha="center",
                arrowprops={"arrowstyle": "-|>", "color": "#d62728"})  # fmt: skip
    ax.axhline(0.0, color="0.8", lw=0.6)
    ax.axvline(0.0, color="0.8", lw=0.6)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal")
    ax.set_title(f"The n-link arm (n = {chain.n}, example {SCHEMATIC_EXAMPLE}'s arm)")
    ax.legend(loc="upper left", fontsize="small")
    return fig


def energy_theta0(n: int) -> np.ndarray:
    """The test pose: angles spread over [0.2, 1.2] rad (no link aligned, not an equilibrium)."""
    return np.linspace(0.2, 1.2, n)


def build() -> Report:
    data = load("2024")
    rep = Report(
        "baccouch2024",
        "Baccouch & Sun 2024: PID controller for an n-link revolute robot manipulator",
        f"{data['paper']['citation']}. Reproduced by `rkarm reproduce 2024`. Printed values: "
        "`python/rkarm/reproduce/data/baccouch2024.toml`; the examples are the shipped scenarios "
        "`baccouch2024-6.k`; each example's table puts the printed initial conditions and gains (the data file "
        "keeps the printed blocks verbatim) beside the scenario's values (the readings of the garbled initial "
        "conditions are argued in docs/baccouch2024-examples.md). The "
        "model uses the Lagrangian's inertia matrix (max form), not the printed min form (last section).",
    )
    s = rep.section("Figure 1: the model")
    sc = load_scenario(f"baccouch2024-{SCHEMATIC_EXAMPLE}")
    assert isinstance(sc, Scenario)
    s.text(
        "The paper's Figure 1 (not in the transcription) shows the n-link arm moving 'from an initial position to a "
        "target position on a plane'. Redrawn from the model of section 2: n weightless links of lengths l_i from "
        "a base at the origin, a point mass m_i at the outer end of link i at x_i = sum_{j<=i} l_j cos theta_j, "
        "y_i = sum_{j<=i} l_j sin theta_j (2.1), every angle theta_i measured from the x-axis (absolute, not "
        "relative to the previous link), gravity -g y. Drawn for example "
        f"{SCHEMATIC_EXAMPLE}'s arm at its initial and target positions."
    )
    s.figure("fig1_schematic", schematic_figure(sc), "Figure 1 (redrawn): the planar n-link arm of the model")
    metrics_rows: list[list[str]] = []
    for ex in EXAMPLES:
        sc = load_scenario(f"baccouch2024-{ex}")
        assert isinstance(sc, Scenario)
        tr = simulate(sc)
        s = rep.section(f"Example {ex} ({sc.n} links)")
        vals = {v["name"]: v for v in data["value"] if v["example"] == ex}
        rows = []
        for i in range(sc.n):
            for letter, arr in (("m", _chain(sc).masses), ("l", _chain(sc).lengths)):
                v = vals.get(f"{letter}{i + 1}")
                printed = v["printed"] if v else "(not printed)"
                note = v.get("note", "") if v else ""
                rows.append([f"{letter}{i + 1}", printed, f"{arr[i]:g}", note])
        tgt = next(t for t in data["target"] if t["example"] == ex)
        rows.append(["target", tgt["printed"], ", ".join(f"{x:.6g}" for x in sc.controller.target), ""])
        initial = next(e for e in data["initial"] if e["example"] == ex)
        rows += initial_rows(sc, initial, next(g for g in data["gains"] if g["example"] == ex))
        s.table(f"Example {ex}: printed parameters and the scenario's", ["quantity", "printed", "used", "note"], rows)
        s.text(
            f"RK4, h = {sc.h}, t in [0, 30]; {tr.nsteps} steps; "
            f"max abs(e(30)) = {sci(float(np.abs(tr.error[-1]).max()))} rad."
        )
        s.text(f"Metrics (rkarm `Trajectory.metrics_table()`):\n\n{tr.metrics_table()}")
        for i, r in enumerate(tr.metrics()):
            metrics_rows.append([ex, str(i + 1), *(f"{r[k]:.4g}" for k in r)])
        key = ex.replace(".", "_")
        s.figure(
            f"ex{key}_poses",
            plots.poses_figure(tr),
            f"{tgt['poses_figure']} of the paper: initial (left) and final (right) position, example {ex}",
        )
        figs = ", ".join(f"Figure {k}" for k in tgt["joint_figures"])
        s.figure(
            f"ex{key}_joints",
            plots.joints_figure(tr),
            f"{figs} of the paper: θ_i(t), e_i(t), τ_i(t), t in [0, 30], example {ex}",
        )
    s = rep.section("Metrics of all examples")
    from ..simulation import METRIC_NAMES

    s.table(
        "Per joint (rise time 10-90 %, settling 2 %, overshoot %, steady-state error, peak abs(τ), IAE)",
        ["example", "joint", *METRIC_NAMES],
        metrics_rows,
    )

    s = rep.section("The free-arm energy check: the printed inertia matrix cannot be right")
    inertia = data["inertia"]
    s.text(
        "Printed, after (2.8) and in (3.1): `" + inertia[0]["quote"] + "` (and `m_qk` likewise). The kinetic "
        "energy T = 1/2 sum m_i abs(v_i)^2 gives the sum over i >= max(k, q). Check: the unactuated arm from rest "
        f"at θ(0) = linspace(0.2, 1.2, n) for t in [0, {ENERGY_T:g}], DOP853 at rtol = atol = 1e-11, with each "
        "example's masses and lengths; the energy is E = T + V, relative drift "
        "max abs(E(t) - E(0)) / max(abs(E(0)), 1)."
    )
    rows = []
    stops: list[str] = []
    first: dict[str, Any] | None = None
    for ex in EXAMPLES:
        sc = load_scenario(f"baccouch2024-{ex}")
        assert isinstance(sc, Scenario)
        chk = energy_check(_chain(sc), energy_theta0(sc.n))
        first = first or chk
        end = "" if chk["min_ok"] else f" (run stopped at t = {chk['min_t_end']:.3g})"
        stops.append(f"{ex}: {chk['min_message']}")
        rows.append([ex, str(sc.n), sci(chk["drift_max"]), sci(chk["drift_min_true"]) + end,
                     sci(chk["drift_min_printed"]) + end, f"{chk['min_eig']:.4g}"])  # fmt: skip
    s.table(
        "Relative energy drift of the free arm",
        [
            "example arm",
            "n",
            "max form (rkarm)",
            "min form: E = T + V",
            "min form: its own 1/2 θ'ᵀ M_min θ' + V",
            "lowest eigenvalue of M_min at θ(0)",
        ],
        rows,
    )
    aligned = mass_matrix_min(PlanarChain([1.0, 1.0], [1.0, 1.0]), np.zeros(2))
    s.text(
        "With the max form the energy is conserved to the integration tolerance; with the printed min form it is "
        "not conserved, neither the true energy nor the quadratic form the min matrix defines, and the matrix is "
        f"indefinite (for two aligned unit links with unit masses it is {aligned.tolist()}, determinant "
        f"{np.linalg.det(aligned):.3g}), so it is no kinetic energy's matrix. Where the min-form runs stopped, "
        "the integrator's message: " + "; ".join(stops) + "."
    )
    assert first is not None
    fig = new_figure(7.0, 4.2)
    ax = fig.subplots()
    ax.semilogy(first["t"], np.abs(first["drift_max_series"]) + 1e-18, label="max form (rkarm)")
    ax.semilogy(first["t_min"], np.abs(first["drift_min_series"]) + 1e-18, label="printed min form")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("abs(E(t) - E(0)) / max(abs(E(0)), 1)")
    ax.set_title("Free 3-link arm of example 6.1: energy drift")
    ax.legend()
    ax.grid(True, which="both", lw=0.3)
    s.figure(
        "energy_check",
        fig,
        "Energy drift of the free arm (example 6.1's arm): the Lagrangian's M against the printed one",
    )
    return rep
