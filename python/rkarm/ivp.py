"""``rkarm.solve_ivp``: SciPy's interface, rkarm's methods.

Without ``h`` the step size is controlled adaptively (every method: an
embedded pair where the method has one, step doubling otherwise). With
``h=`` the integration uses fixed steps (the last one shortened to land on
``t_span[1]``); output times in ``t_eval`` that fall between steps are then
inserted as extra step boundaries, so every returned value is a value of the
method itself, not of an interpolant.
"""

from __future__ import annotations

import difflib
import math
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import FunctionType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _checks as checks
from . import _core
from ._checks import shown
from ._raw import RawSolution
from .compiled import JAC_SIGNATURE, CompiledSystem, is_compiled_function
from .errors import InvalidArgumentError, NotSupportedError, ShapeError
from .events import LinearEvent
from .methods import Method
from .methods import method as lookup_method
from .systems import BuiltinSystem

__all__ = ["CONTROLLERS", "DEFAULT_MAX_OUTPUT_BYTES", "OdeResult", "output_limit", "solve_ivp"]

#: Step-size controller presets: (safety, beta, fac_min, fac_max), the core's
#: (``PiController::PRESETS``). "hairer" uses dopri5.f's constants (PI, beta =
#: 0.04), and dop853.f's for DOP853; "scipy" and "I" are SciPy's I controller.
CONTROLLERS: dict[str, tuple[float, float, float, float]] = dict(_core.STEP_SIZE_CONTROLLERS)

_EPS = float(np.finfo(float).eps)
#: The smallest rtol used (a smaller one is raised to it, with a warning).
_RTOL_FLOOR = 100 * _EPS
_INF = math.inf

#: SciPy's method names, mapped to rkarm's canonical names.
SCIPY_NAMES = {"RK23": "BS3", "RK45": "DOPRI5", "DOP853": "DOP853"}


@dataclass
class OdeResult:
    """The result of :func:`solve_ivp`, with SciPy's fields (and ``res["t"]`` access).

    Attributes
    ----------
    t : ndarray, shape (n_points,)
    y : ndarray, shape (n, n_points)
        ``y[:, k]`` is the state at ``t[k]``.
    nfev : int
        Evaluations of the right-hand side.
    nsteps, naccept, nreject : int
        Steps taken, accepted and rejected (fixed steps: all accepted).
    status : int
        0 reached the end, -1 failed (see ``message``).
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    nfev: int
    nsteps: int
    status: int
    message: str
    method: str
    sol: Any = None
    t_events: list[NDArray[np.float64]] | None = None
    y_events: list[NDArray[np.float64]] | None = None
    njev: int = 0
    nlu: int = 0
    naccept: int = 0
    nreject: int = 0
    h: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status >= 0

    def __getitem__(self, key: str) -> Any:
        return getattr(self, key)

    def keys(self) -> list[str]:
        return [*self.__dataclass_fields__, "success"]


#: Methods already resolved by the name a caller gave (a dict lookup, where
#: resolving again goes through SciPy's names, type checks and a cache).
_RESOLVED: dict[str, Method] = {}


def _resolve_method(m: str | Method) -> Method:
    if not isinstance(m, str | Method):
        raise InvalidArgumentError(
            f"method: must be a method name such as 'RK45' or 'RK4' (rkarm.methods() lists them) or a "
            f"rkarm.Method, got {m!r} ({type(m).__name__})"
        )
    if isinstance(m, str):
        found = _RESOLVED.get(m)
        if found is None:
            found = _RESOLVED[m] = lookup_method(SCIPY_NAMES.get(m, m))
        return found
    return lookup_method(m)


#: The dtype of a state the core can take as it is.
_FLOAT64 = np.dtype(np.float64)


def _as_state(y0: ArrayLike) -> NDArray[np.float64]:
    # a 1-d float64 array, the common case, is passed on as it is: the core
    # copies it (through its strides), checks it is finite, and never writes
    if type(y0) is np.ndarray and y0.dtype is _FLOAT64 and y0.ndim == 1 and y0.size > 0:
        return y0
    arr = np.asarray(y0)
    if np.iscomplexobj(arr):
        raise InvalidArgumentError("y0: complex states are not supported; split into real and imaginary parts")
    try:
        arr = arr.astype(np.float64)
    except (TypeError, ValueError) as e:
        raise InvalidArgumentError(f"y0: must be an array of numbers ({e})") from e
    if arr.ndim != 1:
        raise ShapeError(f"y0: must be one-dimensional, got shape {arr.shape}")
    if arr.size == 0:
        raise ShapeError("y0: must have at least one component")
    return np.ascontiguousarray(arr)


def _as_span(t_span: Sequence[float]) -> tuple[float, float]:
    try:
        t0, t1 = t_span
        if isinstance(t0, str | bytes) or isinstance(t1, str | bytes):
            raise TypeError("a string is not a time")
        return float(t0), float(t1)
    except (TypeError, ValueError) as e:
        raise InvalidArgumentError(f"t_span: must be a pair of numbers (t0, t1), got {t_span!r}") from e


def _as_times(t_eval: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(t_eval)
    if arr.dtype.kind not in "biuf":
        raise InvalidArgumentError(
            f"t_eval: must be an array of real times inside t_span, got {shown(t_eval, 60)} (dtype {arr.dtype})"
        )
    te = np.ascontiguousarray(arr, dtype=np.float64)
    if te.ndim != 1:
        raise ShapeError(f"t_eval: must be one-dimensional, got shape {te.shape}")
    return te


#: The output limit when neither the argument nor the environment sets one:
#: 4 GiB, or half the machine's memory where that is less.
DEFAULT_MAX_OUTPUT_BYTES: int = _core.DEFAULT_MAX_OUTPUT_BYTES
#: The environment variable that sets the output limit (bytes; 8e9 or 8GiB also read).
OUTPUT_LIMIT_VARIABLE = "RKARM_MAX_OUTPUT_BYTES"
_UNITS = {"": 1, "B": 1, "KB": 10**3, "MB": 10**6, "GB": 10**9, "KIB": 2**10, "MIB": 2**20, "GIB": 2**30}


def _physical_memory() -> int | None:
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


_MEMORY = _physical_memory()
_DEFAULT_LIMIT = DEFAULT_MAX_OUTPUT_BYTES if _MEMORY is None else min(DEFAULT_MAX_OUTPUT_BYTES, _MEMORY // 2)


def _parse_bytes(text: str) -> int:
    cleaned = text.strip().upper().replace(" ", "")
    digits = cleaned.rstrip("KMGIB")
    value = float(digits)  # ValueError for anything else
    unit = _UNITS[cleaned[len(digits) :]]
    if not (math.isfinite(value) and value > 0):
        raise ValueError(text)
    return int(value * unit)


def output_limit(max_output_bytes: int | float | None = None) -> int:
    """The largest output (recorded times and states, 8 bytes a value) a run may make, in bytes:
    ``max_output_bytes`` when given, else the environment variable ``RKARM_MAX_OUTPUT_BYTES``
    (``8000000000``, ``8e9`` or ``8GiB``), else 4 GiB (half the machine's memory where that is less)."""
    if max_output_bytes is not None:
        return checks.count("max_output_bytes", max_output_bytes, "8 * 2**30 (8 GiB)")
    env = os.environ.get(OUTPUT_LIMIT_VARIABLE)
    if env is None or not env.strip():
        return _DEFAULT_LIMIT
    try:
        return _parse_bytes(env)
    except (ValueError, KeyError) as e:
        raise InvalidArgumentError(
            f"{OUTPUT_LIMIT_VARIABLE}={env!r}: must be a positive number of bytes such as 8000000000, 8e9 or 8GiB"
        ) from e


def _result(raw: RawSolution, m: Method, h: float | None) -> OdeResult:
    # The core's dict holds every field of OdeResult but these, already of
    # the right types (crates/rkarm-py/src/solve.rs, result_dict; t_events
    # and y_events None unless events were given), so it becomes the
    # result's __dict__ as it is: the dataclass __init__ would cost about as
    # much as a short built-in run itself.
    fields: dict[str, Any] = raw  # type: ignore[assignment]  # (adopted as it is: see rkarm._raw)
    fields["method"] = m.name
    fields["h"] = h
    res = _new_object(OdeResult)
    res.__dict__ = fields
    if raw["extra"]["mean_fallbacks"]:
        _warn_fallbacks(res)
    return res


#: object.__new__, looked up once (a short run is a few microseconds).
_new_object = object.__new__


def _warn_fallbacks(res: OdeResult) -> None:
    warnings.warn(
        f"{res.method}: the {res.extra['mean_fallbacks']} pairs of slopes where its mean is undefined or "
        "ill-conditioned (opposite signs, or a sum near zero) used the arithmetic mean instead; the count is in "
        "result.extra['mean_fallbacks']",
        RuntimeWarning,
        stacklevel=4,
    )


def _controller(spec: str | dict[str, float] | tuple[float, ...], m: Method) -> tuple[float, float, float, float]:
    if isinstance(spec, str):
        key = "hairer-dop853" if spec == "hairer" and m.name == "DOP853" else spec
        found = CONTROLLERS.get(key)
        if found is None:
            raise InvalidArgumentError(f"controller: '{spec}' is not one of {sorted(CONTROLLERS)} (or a dict)")
        return found
    if isinstance(spec, dict):
        base = dict(zip(("safety", "beta", "fac_min", "fac_max"), CONTROLLERS["hairer"], strict=True))
        unknown = set(spec) - set(base)
        if unknown:
            raise InvalidArgumentError(
                f"controller: unknown keys {sorted(unknown)}; use safety, beta, fac_min, fac_max"
            )
        base.update({k: checks.real(f"controller['{k}']", v, "0.9") for k, v in spec.items()})
        return (base["safety"], base["beta"], base["fac_min"], base["fac_max"])
    if not isinstance(spec, list | tuple):
        raise InvalidArgumentError(
            f"controller: must be one of {sorted(CONTROLLERS)}, a dict or a tuple (safety, beta, fac_min, fac_max), "
            f"got {spec!r}"
        )
    values = tuple(checks.real(f"controller[{i}]", v, "0.9") for i, v in enumerate(spec))
    if len(values) != 4:
        raise InvalidArgumentError("controller: give (safety, beta, fac_min, fac_max)")
    return (values[0], values[1], values[2], values[3])


def _events(events: Any) -> tuple[list[Callable[..., float]], list[int], list[float]]:
    """SciPy's event convention: callables with optional .terminal, .direction."""
    if events is None:
        return [], [], []
    funcs = list(events) if isinstance(events, list | tuple) else [events]
    terminal, direction = [], []
    for i, g in enumerate(funcs):
        if not callable(g):
            raise InvalidArgumentError(f"events[{i}]: must be callable g(t, y), not {type(g).__name__}")
        term = getattr(g, "terminal", False)
        if isinstance(term, bool | np.bool_):
            terminal.append(1 if term else 0)
        elif isinstance(term, int | np.integer) and term >= 0:
            terminal.append(int(term))
        else:
            raise InvalidArgumentError(f"events[{i}].terminal: must be a bool or a non-negative int, got {term!r}")
        d = float(getattr(g, "direction", 0.0))
        if not np.isfinite(d):
            raise InvalidArgumentError(f"events[{i}].direction: must be finite")
        direction.append(float(np.sign(d)))
    return funcs, terminal, direction


def _event_args(events: Any, n: int) -> tuple[list[Any] | None, list[int] | None, list[float] | None, Any]:
    """(funcs, terminal, direction, linear events) for the core: when every
    event is a built-in one (rkarm.events.LinearEvent), they go as linear
    events, evaluated in Rust; otherwise each is called as a Python function."""
    event_list = events if isinstance(events, list | tuple) else [events]
    if event_list and all(isinstance(e, LinearEvent) for e in event_list):
        _, terminal, direction = _events(event_list)
        native = [
            (e.vector(n).tolist(), e.offset, t, d) for e, t, d in zip(event_list, terminal, direction, strict=True)
        ]
        return None, None, None, native
    funcs, terminal, direction = _events(events)
    return funcs, terminal, direction, None


def _tolerances(rtol: float, atol: float | ArrayLike, n: int) -> tuple[float, float | NDArray[np.float64]]:
    """rtol as a float, atol as a float or an array of shape (n,)."""
    if type(rtol) is float and _RTOL_FLOOR <= rtol < _INF and type(atol) is float and 0.0 <= atol < _INF:
        return rtol, atol  # the common case, valid as given
    if isinstance(rtol, list | tuple | np.ndarray) and np.ndim(rtol) != 0:
        raise ShapeError(f"rtol: must be a scalar, got shape {np.shape(rtol)}")
    rr = checks.real("rtol", rtol, "1e-6")
    if not (math.isfinite(rr) and rr > 0):
        raise InvalidArgumentError(f"rtol: must be positive and finite, got {rr}")
    if rr < _RTOL_FLOOR:
        warnings.warn(f"rtol={rr} is below 100*eps; using {_RTOL_FLOOR:.3g}", stacklevel=3)
        rr = _RTOL_FLOOR
    if checks.is_real(atol):
        scalar = checks.real("atol", atol, "1e-9")
        if not (math.isfinite(scalar) and scalar >= 0):
            raise InvalidArgumentError(
                f"atol: must be non-negative and finite, got {scalar}; give a number such as 1e-9"
            )
        return rr, scalar
    raw = np.asarray(atol)
    if raw.dtype.kind not in "iuf":
        raise InvalidArgumentError(
            f"atol: must be a real number such as 1e-9, or one per component of y0, got {shown(atol, 60)}"
        )
    a = raw.astype(np.float64)
    if a.ndim > 1 or (a.ndim == 1 and a.shape != (n,)):
        raise ShapeError(f"atol: must be a scalar or have shape ({n},), got {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise InvalidArgumentError("atol: must be non-negative and finite")
    return rr, np.ascontiguousarray(np.atleast_1d(a))


def solve_ivp(
    fun: Callable[..., ArrayLike] | BuiltinSystem,
    t_span: Sequence[float],
    y0: ArrayLike,
    method: str | Method = "RK45",
    t_eval: ArrayLike | None = None,
    dense_output: bool = False,
    events: Any = None,
    vectorized: bool = False,
    args: tuple[Any, ...] | None = None,
    *,
    h: float | None = None,
    rtol: float = 1e-3,
    atol: float | ArrayLike = 1e-6,
    first_step: float | None = None,
    max_step: float = np.inf,
    min_step: float = 0.0,
    max_steps: int = 1_000_000,
    controller: str | dict[str, float] | tuple[float, ...] = "hairer",
    error_estimate: str = "auto",
    second_derivative: str = "exact",
    jac: Callable[..., ArrayLike] | None = None,
    jvp: Callable[..., ArrayLike] | None = None,
    dfdt: Callable[..., ArrayLike] | None = None,
    max_output_bytes: int | None = None,
    **options: Any,
) -> OdeResult:
    """Solve y' = fun(t, y), y(t0) = y0, with a Runge-Kutta method of rkarm.

    The signature and the result are SciPy's (``scipy.integrate.solve_ivp``),
    so code written for SciPy with an explicit method runs unchanged.

    Parameters
    ----------
    fun : callable ``fun(t, y, *args) -> array (n,)``, a built-in system, or a compiled function
        A built-in system (``rkarm.systems``) is integrated entirely in Rust:
        the adaptive loop, the dense output and the event search make no
        Python call per step (Python event functions are still called).
        So is a compiled right-hand side (``rkarm.compile_rhs``, a
        ``rkarm.CompiledSystem``, or a bare numba ``@cfunc``,
        ``scipy.LowLevelCallable``, ctypes or cffi function of the C signature
        ``void f(double t, const double *y, double *dydt, const double *p)``);
        its ``args`` are its parameters p, flattened and joined
        (docs/compiled.md).
    t_span : (t0, t1)
        Interval of integration; t1 < t0 integrates backwards.
    y0 : array_like, shape (n,)
    method : str or Method, default "RK45"
        Any rkarm name or alias (``rkarm.methods()``), SciPy's ``"RK23"``,
        ``"RK45"``, ``"DOP853"``, or a :class:`Method` (e.g. from a file).
    t_eval : array_like, optional
        Times at which to store the solution (sorted, inside ``t_span``).
        Default: every step.
    dense_output : bool
        Keep a continuous solution ``sol(t)``: the method's own continuous
        extension where it has one (DOPRI5, DOP853, Tsit5, Verner), the cubic
        Hermite interpolant otherwise.
    events : callable or list of callables ``g(t, y, *args) -> float``
        Zeros are located on the dense output; ``g.terminal`` (bool, or the
        number of occurrences) stops the run, ``g.direction`` selects rising
        (+1) or falling (-1) crossings, as in SciPy.
    vectorized : bool
        As in SciPy: ``fun`` takes and returns column arrays of shape (n, k).
    args : tuple, optional
        Extra arguments passed to ``fun`` and the event functions.
    h : float, optional
        A fixed step size: no error control (``rtol``, ``atol`` unused).
    rtol, atol : float, and float or array (n,)
        Tolerances of the weighted RMS error norm
        ``err_i / (atol_i + rtol * max(|y_i|, |y_new_i|))``.
    first_step, max_step, min_step : float
        The first step (default: Hairer's starting-step selection), the
        largest step, and the step below which the run stops with status -1.
    max_steps : int
        The run stops with status -1 after this many steps.
    controller : "hairer" (default), "scipy", "I", or dict/tuple
        ``"hairer"``: the PI controller with dopri5.f's constants (safety 0.9,
        beta 0.04, step ratio in [0.2, 10]; dop853.f's for DOP853);
        ``"scipy"``/``"I"``: the I controller; or give ``safety``, ``beta``,
        ``fac_min``, ``fac_max``.
    error_estimate : "auto", "doubling", "doubling-extrapolate"
        ``"auto"``: the embedded pair, or step doubling for methods without
        one (every nonlinear-mean method and limiting formula). Step doubling
        compares one step of h with two of h/2 and costs
        3s - 2 evaluations per trial step (s stages), plus one per accepted
        step; ``"doubling-extrapolate"`` propagates the Richardson-extrapolated
        solution (one order higher) instead of the two half steps.

    second_derivative : "exact", "forward", "central" (or "forward:1e-7")
        How a limiting formula gets y'' = f_t + f_y f: ``"exact"`` from a
        built-in system (exactly) or from ``jvp``/``jac`` (+ ``dfdt``) for a
        Python callable; ``"forward"``: the difference quotient
        (f(t + d, y + d f) - f(t, y))/d, d = sqrt(eps)(1 + |t| + |y|)/(1 + |f|),
        one extra evaluation, y'' good to about 1e-8 (H. Ono's numerical
        variants); ``"central"``: two extra evaluations, d = eps^(1/3), about 1e-11.
    jac, jvp, dfdt : callables, optional
        ``jac(t, y) -> (n, n)``, ``jvp(t, y, v) -> J v``, ``dfdt(t, y) -> f_t``
        for the exact y'' of a Python right-hand side (without ``dfdt``, f_t is
        a forward difference in t).
    max_output_bytes : int, optional
        The largest output (recorded times and states, dense output, events;
        8 bytes a value) the run may make. Default: the environment variable
        ``RKARM_MAX_OUTPUT_BYTES``, else 4 GiB (half the machine's memory
        where that is less). A fixed-step run that would record more, or an
        adaptive run known to (``t_eval``, ``max_step``), is refused before
        its first step (:class:`rkarm.errors.InvalidArgumentError`, with the
        size); an adaptive run that reaches the limit stops with status -1,
        keeping its records.

    Raises
    ------
    rkarm.errors.InvalidArgumentError, rkarm.errors.ShapeError
        An argument (or what ``fun`` returns) rkarm cannot use; the message
        names it and what to change. An unknown keyword argument too.
    rkarm.errors.Interrupted
        On Ctrl-C, with the result so far in ``.partial``.

    Returns
    -------
    OdeResult
        SciPy's fields ``t, y, sol, t_events, y_events, nfev, njev, nlu,
        status, message, success`` and ``nsteps, naccept, nreject``.

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> res = rkarm.solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method="RK4", h=0.1)
    >>> bool(abs(res.y[0, -1] - np.exp(-1.0)) < 1e-6)
    True
    >>> res = rkarm.solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method="DOP853", rtol=1e-10, atol=1e-12)
    >>> bool(abs(res.y[0, -1] - np.exp(-1.0)) < 1e-10)
    True
    """
    if options:
        _unknown_options(options)
    m = _resolve_method(method)
    t0, t1 = _as_span(t_span)
    y = _as_state(y0)
    limit = output_limit(max_output_bytes)
    if args is not None and not isinstance(args, tuple):
        args = tuple(args) if isinstance(args, list) else (args,)
    te = None if t_eval is None else _as_times(t_eval)
    fun, args, jac = _compiled(fun, y, t0, args, jac)
    target = _target(fun, vectorized)

    if h is not None:
        if dense_output or events is not None:
            raise NotSupportedError(
                "dense_output and events need the adaptive integrator (leave h unset); "
                "with a fixed step h, use t_eval to choose output times"
            )
        step = checks.positive("h", h, "0.01", noun="step")
        raw = _core.solve_fixed(m._core, target, t0, t1, y, step, te, args, second_derivative, jac, jvp, dfdt, limit)
        return _result(raw, m, step)

    rr, aa = _tolerances(rtol, atol, y.size)
    funcs = terminal = direction = native = None  # no events: the result's t_events, y_events are None
    if events is not None:
        funcs, terminal, direction, native = _event_args(events, y.size)
    max_step = checks.positive("max_step", max_step, "0.1 (or inf, the default)", allow_inf=True)
    min_step = checks.real("min_step", min_step, "0.0")
    first = None if first_step is None else checks.positive("first_step", first_step, "1e-3")
    steps = checks.count("max_steps", max_steps, "1_000_000")
    # positional: keyword arguments cost the binding a lookup each
    raw = _core.solve_adaptive(
        m._core,
        target,
        t0,
        t1,
        y,
        rr,
        aa,
        _controller(controller, m),
        error_estimate,
        first,
        max_step,
        min_step,
        steps,
        te,
        checks.flag("dense_output", dense_output),
        funcs,
        terminal,
        direction,
        args,
        native,
        second_derivative,
        jac,
        jvp,
        dfdt,
        limit,
    )
    return _result(raw, m, None)


def _compiled(
    fun: Any, y0: NDArray[np.float64], t0: float, args: tuple[Any, ...] | None, jac: Any
) -> tuple[Any, Any, Any]:
    """A compiled right-hand side as the :class:`~rkarm.compiled.CompiledSystem` to run (a bare compiled
    function is wrapped, of dimension len(y0); ``args`` become its parameters p, flattened and joined; a
    compiled ``jac`` goes with it), with the args and jac left for the core (None); anything else unchanged."""
    if type(fun) is FunctionType or (isinstance(fun, BuiltinSystem) and not isinstance(fun, CompiledSystem)):
        return fun, args, jac  # the common cases, first
    bare = is_compiled_function(fun)
    if not (bare or isinstance(fun, CompiledSystem)):
        return fun, args, jac
    if jac is not None and not is_compiled_function(jac):
        raise InvalidArgumentError(
            "jac: a compiled fun takes a compiled Jacobian (rkarm.compile_rhs(fun, n, jac=...), or a compiled "
            f"function of the signature {JAC_SIGNATURE}), not a Python callable"
        )
    params = None if not args else np.concatenate([np.ravel(np.asarray(a, dtype=np.float64)) for a in args])
    if bare:
        system = CompiledSystem(fun, y0.size, params, jac=jac)
    elif jac is not None:
        raise InvalidArgumentError("jac: give a CompiledSystem its Jacobian when it is made (jac=...), not here")
    else:
        system = fun if params is None else fun.with_params(params)
    system.check_call(t0, y0)
    return system, None, None


def _target(fun: Callable[..., ArrayLike] | BuiltinSystem, vectorized: bool) -> Any:
    """What the core integrates: a built-in system's core (which checks its dimension against y0), or the
    callable, wrapped to take and return columns when it is vectorized."""
    if isinstance(fun, BuiltinSystem):
        return fun._core
    if not callable(fun):
        raise InvalidArgumentError(f"fun: must be callable fun(t, y) or a built-in system, not {type(fun).__name__}")
    if not vectorized:
        return fun
    user = fun

    def columns(t: float, yy: NDArray[np.float64], *a: Any) -> NDArray[np.float64]:
        return np.asarray(user(t, yy[:, None], *a)).ravel()

    return columns


#: The keyword arguments of solve_ivp, for the message on a misspelt one.
_KEYWORDS = (
    "method t_eval dense_output events vectorized args h rtol atol first_step max_step min_step max_steps "
    "controller error_estimate second_derivative jac jvp dfdt max_output_bytes"
).split()


def _unknown_options(options: dict[str, Any]) -> None:
    name = next(iter(options))
    close = difflib.get_close_matches(name, _KEYWORDS, n=3)
    hint = f"did you mean {', '.join(close)}? " if close else ""
    raise InvalidArgumentError(
        f"solve_ivp: unknown keyword argument {name!r}; {hint}the options are {', '.join(_KEYWORDS)}"
    )
