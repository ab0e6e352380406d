"""Test reference: the n-link arm under the PID law of Baccouch & Sun (2024), in plain numpy.

M. Baccouch, J. Sun, "Proportional-integral-derivative controller for an n-link revolute robot
manipulator", Int. J. Robot. Eng. 7:038 (2024); transcription in ``../shared/seeds/003_*.txt``.

This module is the *test reference* for rkarm's paper-PID scenarios (``python/rkarm/scenarios/baccouch2024-*.toml``).
It imports nothing from rkarm: every formula is written again from the paper. Equation numbers are the
paper's own cross-references; the transcription labels the same equations two higher in the first
number ((2.8) is printed as (4.8), (3.2) as (5.2)):

* model, section "Dynamics Equations": planar chain, point mass m_i at the outer end of link i,
  absolute angles theta_i from the x-axis, positions (2.1), kinetic and potential energy (2.4)-(2.5),
  Lagrangian (2.6), Euler-Lagrange (2.7), equations of motion (2.8), M theta'' + c + G = tau (2.9);
  the entries of M, c and G are printed twice, after (2.8) and after (3.1);
* controller, section "PID Controller": theta'' = -M^{-1}(c + G) + tau_hat (3.2), tau_hat = M^{-1} tau;
  tau_hat_q = K_Pq (theta_qf - theta_q) - K_Dq theta'_q + K_Iq x_q (3.5)-(3.6), x'_q = theta_qf - theta_q;
  state u = [x, theta, theta'] and right-hand side g(t, u) (3.7)-(3.8);
* classical RK4 with a fixed step (3.8) (its first listing, after (2.12), has k4 at t_i + h/2, a typo
  that is harmless here because g does not depend on t).

One printed formula is not used as printed: the inertia entries are printed with a sum over
i = min(k, q)..n; the Lagrangian (and the paper's own (2.8)) gives i = max(k, q)..n, which is what
``mass_matrix`` uses. ``lagrange_residuals`` checks M, c and G against Euler-Lagrange (2.7) applied
numerically (complex-step derivatives) to the Lagrangian built from the positions (2.1), and checks
the printed Lagrangian (2.6) against it. Run this file as a script to print those checks and the
reference runs of the six examples (``--extended``: also the variants and sensitivities quoted in
``docs/baccouch2024-examples.md``).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]
Params = dict[str, Any]


def _carried(m: Array) -> Array:
    """S_j = sum_{i=j}^{n} m_i, the mass carried by link j (the sums over i in (2.8))."""
    return np.cumsum(m[::-1])[::-1]


def mass_matrix(m: ArrayLike, l: ArrayLike, theta: ArrayLike) -> Array:  # noqa: E741
    """Inertia matrix M(theta) of (2.9)/(3.1), max form.

    m_{qj} = sum_{i=max(q,j)}^{n} m_i l_q l_j cos(theta_q - theta_j). This is the coefficient of
    theta''_j in (2.8), whose double sum over {q <= i <= n, 1 <= j <= i} is the sum over
    i >= max(q, j); the paper prints the entries with i = min(k, q), which is wrong (for two aligned
    links with unit masses and lengths it gives [[2, 2], [2, 1]], an indefinite matrix).
    """
    m = np.asarray(m, dtype=float)
    l = np.asarray(l, dtype=float)  # noqa: E741
    theta = np.asarray(theta, dtype=float)
    s = _carried(m)
    n = m.size
    idx = np.arange(n)
    s_max = s[np.maximum.outer(idx, idx)]
    result: Array = s_max * np.outer(l, l) * np.cos(theta[:, None] - theta[None, :])
    return result


def bias(m: ArrayLike, l: ArrayLike, theta: ArrayLike, dtheta: ArrayLike) -> Array:  # noqa: E741
    """Centrifugal vector c(theta, theta') of (2.9)/(3.1), as printed.

    c_q = sum_{i=q}^{n} sum_{j=1}^{i} m_i l_j l_q theta'_j^2 sin(theta_q - theta_j). The index set
    {q <= i <= n, 1 <= j <= i} is {i >= max(q, j)}, so c_q = sum_j S_max(q,j) l_q l_j sin(.) theta'_j^2,
    which is how it is evaluated here. (With absolute angles there are no Coriolis products
    theta'_j theta'_k: they cancel in (2.8).) Agrees with Euler-Lagrange, see ``lagrange_residuals``.
    """
    m = np.asarray(m, dtype=float)
    l = np.asarray(l, dtype=float)  # noqa: E741
    theta = np.asarray(theta, dtype=float)
    dtheta = np.asarray(dtheta, dtype=float)
    s = _carried(m)
    n = m.size
    idx = np.arange(n)
    s_max = s[np.maximum.outer(idx, idx)]
    a = s_max * np.outer(l, l) * np.sin(theta[:, None] - theta[None, :])
    result: Array = a @ (dtheta * dtheta)
    return result


def gravity(m: ArrayLike, l: ArrayLike, g: float, theta: ArrayLike) -> Array:  # noqa: E741
    """Gravity vector G(theta) of (2.9)/(3.1), as printed: g_q = sum_{i=q}^{n} m_i g l_q cos(theta_q)."""
    m = np.asarray(m, dtype=float)
    l = np.asarray(l, dtype=float)  # noqa: E741
    theta = np.asarray(theta, dtype=float)
    result: Array = _carried(m) * g * l * np.cos(theta)
    return result


def tau_hat(params: Params, u: ArrayLike) -> Array:
    """The PID law (3.5)-(3.6): tau_hat = K_P (theta_f - theta) - K_D theta' + K_I x (per joint)."""
    u = np.asarray(u, dtype=float)
    n = params["n"]
    x, th, w = u[:n], u[n : 2 * n], u[2 * n :]
    result: Array = params["kp"] * (params["theta_f"] - th) - params["kd"] * w + params["ki"] * x
    return result


def torque(params: Params, u: ArrayLike) -> Array:
    """The joint torque tau = M(theta) tau_hat that the law applies ((3.2): tau_hat = M^{-1} tau)."""
    u = np.asarray(u, dtype=float)
    n = params["n"]
    result: Array = mass_matrix(params["m"], params["l"], u[n : 2 * n]) @ tau_hat(params, u)
    return result


def rhs(params: Params, t: float, u: ArrayLike) -> Array:
    """g(t, u) of (3.7)-(3.8) on u = [x_1..n, theta_1..n, theta'_1..n].

    x' = theta_f - theta, theta' = theta', theta'' = z = -M^{-1}(theta) [c + G] + tau_hat.
    ``params["inertia_form"] = "printed-min"`` swaps in the printed (wrong) inertia matrix, only to show
    what it would do; the default is the max form.
    """
    del t  # autonomous
    u = np.asarray(u, dtype=float)
    n = params["n"]
    m, l = params["m"], params["l"]  # noqa: E741
    th, w = u[n : 2 * n], u[2 * n :]
    form = params.get("inertia_form", "max")
    mm = mass_matrix(m, l, th) if form == "max" else printed_min_mass_matrix(m, l, th)
    rest = bias(m, l, th, w) + gravity(m, l, params["g"], th)
    z = -np.linalg.solve(mm, rest) + tau_hat(params, u)
    return np.concatenate((params["theta_f"] - th, w, z))


def rk4(params: Params, u0: ArrayLike, t_span: tuple[float, float], h: float) -> tuple[Array, Array]:
    """Classical fixed-step RK4 (3.8) on ``rhs``: returns t (N+1,) and U (N+1, 3n), t_i = t0 + i h.

    The span must be a whole number of steps (to 1e-9 relative); the last time is t_span[1] exactly.
    """
    t0, t1 = float(t_span[0]), float(t_span[1])
    steps_f = (t1 - t0) / h
    steps = round(steps_f)
    if steps < 1 or abs(steps_f - steps) > 1e-9 * max(1.0, steps_f):
        raise ValueError(f"t_span {t_span} is not a whole number of steps of h = {h}")
    u = np.array(u0, dtype=float)
    out = np.empty((steps + 1, u.size))
    out[0] = u
    t: Array = t0 + h * np.arange(steps + 1, dtype=float)
    t[-1] = t1
    for i in range(steps):
        ti = t[i]
        k1 = rhs(params, ti, u)
        k2 = rhs(params, ti + h / 2, u + (h / 2) * k1)
        k3 = rhs(params, ti + h / 2, u + (h / 2) * k2)
        k4 = rhs(params, ti + h, u + h * k3)
        u = u + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i + 1] = u
    return t, out


def example_files() -> list[Path]:
    """The 2024 paper's examples as shipped with the package (python/rkarm/scenarios/)."""
    root = Path(__file__).resolve().parents[2]
    return sorted((root / "python" / "rkarm" / "scenarios").glob("baccouch2024-*.toml"))


def load(path: str | Path) -> Params:
    """Read a scenario TOML (``python/rkarm/scenarios/baccouch2024-*.toml``) into the params dict used above.

    Keys: name, n, m, l, g, kp, kd, ki, theta_f (arrays of length n), u0 = [x(0), theta(0), theta'(0)]
    (length 3n), t_span, h, method.
    """
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    arm, ctl, tgt, ini, sim = doc["arm"], doc["controller"], doc["target"], doc["initial"], doc["simulation"]
    if ctl["law"] != "paper-pid":
        raise ValueError(f"{path}: controller law {ctl['law']!r} is not 'paper-pid'")
    m = np.asarray(arm["masses"], dtype=float)
    n = m.size
    fields = {
        "l": arm["lengths"],
        "kp": ctl["kp"],
        "kd": ctl["kd"],
        "ki": ctl["ki"],
        "theta_f": tgt["theta"],
        "theta0": ini["theta"],
        "dtheta0": ini["dtheta"],
        "x0": ini["integral"],
    }
    arrays = {k: np.asarray(v, dtype=float) for k, v in fields.items()}
    for k, v in arrays.items():
        if v.shape != (n,):
            raise ValueError(f"{path}: {k} has shape {v.shape}, expected ({n},)")
    t_span = (float(sim["t_span"][0]), float(sim["t_span"][1]))
    return {
        "name": doc["name"],
        "n": n,
        "m": m,
        "l": arrays["l"],
        "g": float(arm["gravity"]),
        "kp": arrays["kp"],
        "kd": arrays["kd"],
        "ki": arrays["ki"],
        "theta_f": arrays["theta_f"],
        "u0": np.concatenate((arrays["x0"], arrays["theta0"], arrays["dtheta0"])),
        "t_span": t_span,
        "h": float(sim["h"]),
        "method": sim["method"],
    }


# --- checks of the printed formulas against the paper's Lagrangian --------------------------------


def lagrangian(m: Array, l: Array, g: float, theta: NDArray[Any], dtheta: NDArray[Any]) -> Any:  # noqa: E741
    """L = KE - PE of (2.6), literally the printed triple and double sums (complex arguments allowed)."""
    n = m.size
    ke = 0.0
    pe = 0.0
    for i in range(n):
        for j in range(i + 1):
            pe = pe + m[i] * g * l[j] * np.sin(theta[j])
            for k in range(i + 1):
                ke = ke + 0.5 * m[i] * l[j] * l[k] * dtheta[j] * dtheta[k] * np.cos(theta[j] - theta[k])
    return ke - pe


def lagrangian_cartesian(m: Array, l: Array, g: float, theta: NDArray[Any], dtheta: NDArray[Any]) -> Any:  # noqa: E741
    """L = sum_i m_i (|p_i'|^2 / 2 - g y_i) straight from the positions (2.1), p_i = sum_{j<=i} l_j (cos, sin)."""
    vx = np.cumsum(-l * dtheta * np.sin(theta))
    vy = np.cumsum(l * dtheta * np.cos(theta))
    y = np.cumsum(l * np.sin(theta))
    return np.sum(m * (0.5 * (vx * vx + vy * vy) - g * y))


def euler_lagrange_tau(
    m: Array,
    l: Array,  # noqa: E741
    g: float,
    theta: Array,
    dtheta: Array,
    ddtheta: Array,
    eps: float = 1e-4,
) -> Array:
    """tau_q = d/dt dL/dtheta'_q - dL/dtheta_q (2.7) evaluated numerically, independent of (2.8).

    L is ``lagrangian_cartesian`` (from the positions (2.1) only, not from the printed sums).

    dL/dtheta'_q and dL/dtheta_q by complex step (exact to rounding); d/dt along the quadratic path
    theta(s) = theta + s theta' + s^2/2 theta'', theta'(s) = theta' + s theta'' by a fourth-order
    central difference in s. Error about 1e-9 relative for eps = 1e-4.
    """
    n = m.size
    step = 1e-30

    def p(s: float) -> Array:
        th = theta + s * dtheta + 0.5 * s * s * ddtheta
        w = dtheta + s * ddtheta
        out = np.empty(n)
        for q in range(n):
            wc = w.astype(complex)
            wc[q] += 1j * step
            out[q] = np.imag(lagrangian_cartesian(m, l, g, th.astype(complex), wc)) / step
        return out

    dpdt = (-p(2 * eps) + 8 * p(eps) - 8 * p(-eps) + p(-2 * eps)) / (12 * eps)
    dldth = np.empty(n)
    for q in range(n):
        thc = theta.astype(complex)
        thc[q] += 1j * step
        dldth[q] = np.imag(lagrangian_cartesian(m, l, g, thc, dtheta.astype(complex))) / step
    result: Array = dpdt - dldth
    return result


def printed_min_mass_matrix(m: ArrayLike, l: ArrayLike, theta: ArrayLike) -> Array:  # noqa: E741
    """The inertia matrix exactly as printed after (2.8) and (3.1): sum over i = min(k, q)..n. Not used."""
    m = np.asarray(m, dtype=float)
    l = np.asarray(l, dtype=float)  # noqa: E741
    theta = np.asarray(theta, dtype=float)
    s = _carried(m)
    idx = np.arange(m.size)
    result: Array = s[np.minimum.outer(idx, idx)] * np.outer(l, l) * np.cos(theta[:, None] - theta[None, :])
    return result


def printed_bias_loops(m: Array, l: Array, theta: Array, dtheta: Array) -> Array:  # noqa: E741
    """c_q with the printed index ranges, as literal loops (checks the vectorised ``bias``)."""
    n = m.size
    c = np.zeros(n)
    for q in range(n):
        for i in range(q, n):
            for j in range(i + 1):
                c[q] += m[i] * l[j] * l[q] * dtheta[j] ** 2 * np.sin(theta[q] - theta[j])
    return c


def lagrange_residuals(n: int = 5, trials: int = 20, seed: int = 0) -> dict[str, float]:
    """Max relative residual of M theta'' + c + G (max form, printed min form) against ``euler_lagrange_tau``.

    Random masses and lengths in [0.5, 3], angles in [-pi, pi], rates and accelerations in [-2, 2].
    Also the max difference between ``bias`` and the printed literal loops, and the max relative
    difference between the printed Lagrangian (2.6) and the one built from the positions (2.1).
    """
    rng = np.random.default_rng(seed)
    worst = {"max_form": 0.0, "printed_min_form": 0.0, "bias_vs_printed_loops": 0.0, "lagrangian_2_6": 0.0}
    for _ in range(trials):
        m = rng.uniform(0.5, 3.0, n)
        l = rng.uniform(0.5, 3.0, n)  # noqa: E741
        th = rng.uniform(-np.pi, np.pi, n)
        w = rng.uniform(-2.0, 2.0, n)
        a = rng.uniform(-2.0, 2.0, n)
        g = 9.81
        ref = euler_lagrange_tau(m, l, g, th, w, a)
        scale = np.max(np.abs(ref))
        cg = bias(m, l, th, w) + gravity(m, l, g, th)
        worst["max_form"] = max(worst["max_form"], np.max(np.abs(mass_matrix(m, l, th) @ a + cg - ref)) / scale)
        res_min = np.max(np.abs(printed_min_mass_matrix(m, l, th) @ a + cg - ref)) / scale
        worst["printed_min_form"] = max(worst["printed_min_form"], res_min)
        diff = np.max(np.abs(bias(m, l, th, w) - printed_bias_loops(m, l, th, w)))
        worst["bias_vs_printed_loops"] = max(worst["bias_vs_printed_loops"], diff)
        lc = lagrangian_cartesian(m, l, g, th, w)
        worst["lagrangian_2_6"] = max(worst["lagrangian_2_6"], abs(lagrangian(m, l, g, th, w) - lc) / abs(lc))
    return worst


def equilibrium_eigenvalues(params: Params, eps: float = 1e-6) -> NDArray[np.complex128]:
    """Eigenvalues of the closed loop linearised at its equilibrium (sorted by real part, slowest first).

    Equilibrium: theta = theta_f, theta' = 0 and K_I x = M^{-1}(theta_f) G(theta_f) (the integral holds the
    arm against gravity). Jacobian of ``rhs`` by central differences. For a decoupled joint the
    characteristic polynomial is s^3 + K_D s^2 + K_P s + K_I; the gravity terms couple the joints.
    """
    n = params["n"]
    thf = params["theta_f"]
    mm = mass_matrix(params["m"], params["l"], thf)
    x_eq = np.linalg.solve(mm, gravity(params["m"], params["l"], params["g"], thf)) / params["ki"]
    u_eq = np.concatenate((x_eq, thf, np.zeros(n)))
    jac = np.empty((3 * n, 3 * n))
    for k in range(3 * n):
        d = np.zeros(3 * n)
        d[k] = eps
        jac[:, k] = (rhs(params, 0.0, u_eq + d) - rhs(params, 0.0, u_eq - d)) / (2 * eps)
    ev = np.linalg.eigvals(jac)
    result: NDArray[np.complex128] = ev[np.argsort(-ev.real)].astype(complex)
    return result


def printed_derivation_residuals(n: int = 5, seed: int = 1) -> dict[str, float]:
    """Max absolute residual of the printed intermediate formulas of the derivation of (2.8), one random state.

    dL/dtheta'_q, dL/dtheta_q and d/dt dL/dtheta'_q as printed before (2.8), and the third/fourth lines of
    the display that leads to (2.8), which carry theta''_q cos(theta_q - theta_j) where theta''_j belongs;
    all against the numerical derivatives of ``lagrangian_cartesian``. Also returns the size of tau.
    """
    rng = np.random.default_rng(seed)
    m, l = rng.uniform(0.5, 3.0, n), rng.uniform(0.5, 3.0, n)  # noqa: E741
    th, w, a = rng.uniform(-3.0, 3.0, n), rng.uniform(-2.0, 2.0, n), rng.uniform(-2.0, 2.0, n)
    g, step = 9.81, 1e-30
    eye = np.eye(n)
    d_th = np.array([np.imag(lagrangian_cartesian(m, l, g, th + 1j * step * eye[q], w + 0j)) / step for q in range(n)])
    d_w = np.array([np.imag(lagrangian_cartesian(m, l, g, th + 0j, w + 1j * step * eye[q])) / step for q in range(n)])
    tau = euler_lagrange_tau(m, l, g, th, w, a)
    pairs = [(q, i, j) for q in range(n) for i in range(q, n) for j in range(i + 1)]
    p_dw, p_dth, p_ddt, p_line = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    for q, i, j in pairs:
        k = m[i] * l[j] * l[q]
        sn, cs = np.sin(th[q] - th[j]), np.cos(th[q] - th[j])
        p_dw[q] += k * w[j] * cs
        p_dth[q] -= k * w[j] * w[q] * sn
        p_ddt[q] += k * (a[j] * cs - w[j] * (w[q] - w[j]) * sn)
        p_line[q] += k * (a[q] * cs + w[j] ** 2 * sn)
    grav = _carried(m) * g * l * np.cos(th)
    p_dth -= grav
    p_line += grav
    return {
        "dL/dtheta_dot": float(np.max(np.abs(p_dw - d_w))),
        "dL/dtheta": float(np.max(np.abs(p_dth - d_th))),
        "d/dt dL/dtheta_dot": float(np.max(np.abs(p_ddt - (tau + d_th)))),
        "line with theta''_q": float(np.max(np.abs(p_line - tau))),
        "max|tau|": float(np.max(np.abs(tau))),
    }


def _run(p: Params, h: float | None = None) -> tuple[Array, Array]:
    return rk4(p, p["u0"], p["t_span"], p["h"] if h is None else h)


def _dop853(p: Params, tol: float = 1e-12, t_eval: Array | None = None) -> Any:
    from scipy.integrate import solve_ivp

    return solve_ivp(
        lambda tt, yy: rhs(p, tt, yy), p["t_span"], p["u0"], method="DOP853", rtol=tol, atol=tol, t_eval=t_eval
    )


def _max_e30(p: Params, u: Array) -> float:
    n = p["n"]
    return float(np.max(np.abs(p["theta_f"] - u[-1, n : 2 * n])))


def _main(extended: bool) -> None:
    import time

    for n in (2, 3, 6):
        res = lagrange_residuals(n=n)
        print(f"n = {n}: max relative residuals", ", ".join(f"{k} {v:.1e}" for k, v in res.items()))
    print("printed derivation (5 links)", printed_derivation_residuals())
    scenarios = {}
    for path in example_files():
        p = load(path)
        scenarios[p["name"]] = p
        n = p["n"]
        start = time.perf_counter()
        t, u = _run(p)
        elapsed = time.perf_counter() - start
        e_rk4 = p["theta_f"] - u[-1, n : 2 * n]
        sol = _dop853(p)
        th_dop = sol.y[n : 2 * n, -1]
        print(
            f"{p['name']}: RK4 {len(t) - 1} steps in {elapsed:.2f} s; max|e(30)| RK4 {np.max(np.abs(e_rk4)):.3e}, "
            f"DOP853 {np.max(np.abs(p['theta_f'] - th_dop)):.3e}; "
            f"max|theta_RK4 - theta_DOP853| at 30 = {np.max(np.abs(u[-1, n : 2 * n] - th_dop)):.3e} "
            f"(DOP853 nfev {sol.nfev})"
        )
        print(
            f"    |e_i(30)| {np.array2string(np.abs(e_rk4), precision=2)}; slowest linearised pole "
            f"{equilibrium_eigenvalues(p)[0].real:.4f} 1/s"
        )
        if not extended:
            continue
        _, u2 = _run(p, p["h"] / 2)
        dense = _dop853(p, t_eval=t)
        tight = _dop853(p, tol=1e-13)
        tau_max = max(float(np.max(np.abs(torque(p, ui)))) for ui in u)
        print(
            f"    RK4 h vs h/2 at 30: {np.max(np.abs(u[-1, n : 2 * n] - u2[-1, n : 2 * n])):.1e}; "
            f"DOP853 1e-12 vs 1e-13 at 30: {np.max(np.abs(th_dop - tight.y[n : 2 * n, -1])):.1e}; "
            f"max over the grid |theta_RK4 - theta_DOP853|: "
            f"{np.max(np.abs(u[:, n : 2 * n] - dense.y[n : 2 * n].T)):.1e}"
        )
        print(
            f"    max theta_i {np.array2string(u[:, n : 2 * n].max(axis=0), precision=2)}; "
            f"max|theta'| {np.max(np.abs(u[:, 2 * n :])):.2f}; max|tau_i| {tau_max:.3e}"
        )
        for g in (9.8, 9.80665):
            print(f"    g = {g}: max|e(30)| {_max_e30({**p, 'g': g}, _run({**p, 'g': g})[1]):.4e}")
        pm = {**p, "inertia_form": "printed-min"}
        low = np.linalg.eigvalsh(printed_min_mass_matrix(p["m"], p["l"], p["u0"][n : 2 * n]))[0]
        with np.errstate(all="ignore"):
            _, um = _run(pm)
        print(f"    printed min-form M: lowest eigenvalue at t = 0 {low:.4g}; max|e(30)| {_max_e30(pm, um):.3e}")
    if extended:
        pi = np.pi
        variants = {
            "6.2 theta(0) = (pi/2, 0, 0)": ("baccouch2024-6.2", {"theta0": [pi / 2, 0.0, 0.0]}),
            "6.3 theta(0) = (pi, pi/6, pi/5)": ("baccouch2024-6.3", {"theta0": [pi, pi / 6, pi / 5]}),
            "6.5 l5 = 1": ("baccouch2024-6.5", {"l": [5.0, 4.0, 3.0, 2.0, 1.0]}),
        }
        for label, (name, change) in variants.items():
            p = dict(scenarios[name])
            n = p["n"]
            if "theta0" in change:
                p["u0"] = p["u0"].copy()
                p["u0"][n : 2 * n] = change["theta0"]
            if "l" in change:
                p["l"] = np.asarray(change["l"], dtype=float)
            print(f"variant {label}: max|e(30)| {_max_e30(p, _run(p)[1]):.2e}")


if __name__ == "__main__":
    import sys

    _main(extended="--extended" in sys.argv[1:])
