"""Your own right-hand side at native speed: a function compiled by numba (or
written in C) that the core calls through a C function pointer, with the GIL
released and no Python per evaluation.

The C signatures (``p`` is the parameter array, so that one compiled
function serves a whole sweep; ``J`` is row-major, ``J[i*n + j] = df_i/dy_j``)::

    void fun(double t, const double *y, double *dydt, const double *p);
    void jac(double t, const double *y, double *J, const double *p);

:func:`compile_rhs` compiles a plain numba-compatible Python function for
you; :class:`CompiledSystem` takes what you compiled yourself: a numba
``@cfunc``, a ``scipy.LowLevelCallable``, a ctypes function pointer or a
cffi function. Either is a built-in system for :func:`rkarm.solve_ivp` and
:func:`rkarm.solve_ivp_batch`.

>>> import numpy as np, rkarm
>>> def decay(t, y, p):                      # also runs under SciPy with args=(p,)
...     return -p[0] * y
>>> rhs = rkarm.compile_rhs(decay, n=1, params=[2.0])   # doctest: +SKIP
>>> res = rkarm.solve_ivp(rhs, (0.0, 1.0), [1.0], method="DOP853", rtol=1e-10)   # doctest: +SKIP
"""

from __future__ import annotations

import ctypes
import functools
import importlib
import importlib.util
import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _checks as checks
from . import _core
from ._tuple_return import returning_tuple
from .errors import InvalidArgumentError, NotSupportedError, ShapeError
from .systems import BuiltinSystem

__all__ = ["C_SIGNATURE", "JAC_SIGNATURE", "CompiledSystem", "compile_rhs", "is_compiled_function", "load_function"]

#: The C signature rkarm calls a compiled right-hand side with.
C_SIGNATURE = "void fun(double t, const double *y, double *dydt, const double *p)"
#: The C signature of a compiled Jacobian (row-major n x n).
JAC_SIGNATURE = "void jac(double t, const double *y, double *J, const double *p)"

#: The base class of every ctypes function pointer (CFUNCTYPE instances, functions of a loaded library).
_CTYPES_FUNCTION: type = ctypes.CFUNCTYPE(None).__mro__[1]
_DOUBLE_P = ctypes.POINTER(ctypes.c_double)
_CTYPES_ARGS = (ctypes.c_double, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P)
#: The signature as a LowLevelCallable or cffi spells it, without const and blanks.
_C_TYPES = ("double", "double*", "double*", "double*")

_NUMBA_HINT = (
    "with numba: @numba.cfunc(numba.types.void(numba.types.float64, numba.types.CPointer(numba.types.float64), "
    "numba.types.CPointer(numba.types.float64), numba.types.CPointer(numba.types.float64))), or let "
    "rkarm.compile_rhs(fun, n) compile a plain Python function"
)


def is_compiled_function(obj: Any) -> bool:
    """Whether ``obj`` is a compiled function rkarm can take the address of (numba CFunc, LowLevelCallable,
    ctypes function pointer, cffi function)."""
    return _kind(obj) is not None


def _kind(obj: Any) -> str | None:
    module = type(obj).__module__ or ""
    if module.startswith("numba") and hasattr(obj, "address") and hasattr(obj, "ctypes"):
        return "numba"
    if isinstance(obj, _CTYPES_FUNCTION):
        return "ctypes"
    if module.startswith("scipy") and type(obj).__name__ == "LowLevelCallable":
        return "scipy"
    if module == "_cffi_backend":
        return "cffi"
    return None


def _ctypes_signature(f: Any) -> tuple[tuple[Any, ...] | None, Any]:
    return (tuple(f.argtypes) if f.argtypes is not None else None), f.restype


def _shown_ctypes(args: tuple[Any, ...] | None, restype: Any) -> str:
    names = "?" if args is None else ", ".join(getattr(a, "__name__", repr(a)) for a in args)
    return f"{getattr(restype, '__name__', 'void') if restype is not None else 'void'}({names})"


def _mismatch(role: str, found: str) -> InvalidArgumentError:
    expected = C_SIGNATURE if role == "fun" else JAC_SIGNATURE
    return InvalidArgumentError(
        f"{role}: the compiled function has the signature {found}, but rkarm calls {expected}; declare it so "
        f"({_NUMBA_HINT})"
    )


def _normalized(c_types: Sequence[str]) -> tuple[str, ...]:
    return tuple(t.replace("const", "").replace(" ", "") for t in c_types)


def address(obj: Any, role: str = "fun") -> int:
    """The address of the compiled function ``obj``, after checking its signature is rkarm's
    (:data:`C_SIGNATURE`); ``role`` ("fun" or "jac") names it in the errors."""
    kind = _kind(obj)
    if kind == "numba":
        args, restype = _ctypes_signature(obj.ctypes)
        if args != _CTYPES_ARGS or restype is not None:
            raise _mismatch(role, str(getattr(obj, "_sig", _shown_ctypes(args, restype))))
        return int(obj.address)
    if kind == "ctypes":
        args, restype = _ctypes_signature(obj)
        if args is None:
            raise InvalidArgumentError(
                f"{role}: a ctypes function without argtypes, whose signature rkarm cannot check; set "
                f"f.argtypes = (c_double, POINTER(c_double), POINTER(c_double), POINTER(c_double)) and "
                f"f.restype = None ({C_SIGNATURE})"
            )
        if args != _CTYPES_ARGS or restype is not None:
            raise _mismatch(role, _shown_ctypes(args, restype))
        return int(ctypes.cast(obj, ctypes.c_void_p).value or 0)
    if kind == "scipy":
        signature = str(obj.signature)
        ret, _, rest = signature.partition("(")
        found = (ret.strip(), *_normalized(rest.rstrip(") ").split(",")))
        if found != ("void", *_C_TYPES):
            raise _mismatch(role, signature)
        get_name = ctypes.pythonapi.PyCapsule_GetName
        get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
        get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
        get_pointer.restype, get_pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
        capsule = tuple.__getitem__(obj, 0)  # a LowLevelCallable is a tuple (capsule, function, user_data)
        return int(get_pointer(capsule, get_name(capsule)) or 0)
    if kind == "cffi":
        ffi = importlib.import_module("cffi").FFI()
        ctype = ffi.typeof(obj)
        if ctype.kind == "pointer":
            ctype = ctype.item
        if ctype.kind != "function":
            raise InvalidArgumentError(f"{role}: a cffi object of type {ctype.cname}, not a function")
        found = (ctype.result.cname, *_normalized([a.cname for a in ctype.args]))
        if found != ("void", *_C_TYPES):
            raise _mismatch(role, ctype.cname)
        return int(ffi.cast("uintptr_t", obj))
    raise InvalidArgumentError(
        f"{role}: expected a compiled function (a numba @cfunc, a scipy.LowLevelCallable, a ctypes or cffi "
        f"function pointer) of the C signature {C_SIGNATURE}, got {type(obj).__name__}; to compile a Python "
        f"function, use rkarm.compile_rhs(fun, n)"
    )


def as_parameters(params: ArrayLike | None) -> NDArray[np.float64]:
    try:
        p = np.asarray([] if params is None else params, dtype=np.float64).ravel()
    except (TypeError, ValueError) as e:
        raise InvalidArgumentError(f"params: must be an array of numbers ({e})") from None
    bad = np.flatnonzero(~np.isfinite(p))
    if bad.size:
        raise InvalidArgumentError(f"params: p[{bad[0]}] is {p[bad[0]]}; every parameter must be finite")
    return p


class CompiledSystem(BuiltinSystem):
    """y' = fun(t, y; p) through a compiled function of the C signature :data:`C_SIGNATURE`.

    Parameters
    ----------
    fun : numba CFunc, scipy.LowLevelCallable, ctypes or cffi function
        Writes the n derivatives into ``dydt``; it must read at most n values of ``y`` and ``len(params)``
        of ``p``, and be safe to call from several threads at once (batches do).
    n : int
        The dimension of the state.
    params : array_like, optional
        The parameters ``p`` handed to every call (default: none).
    jac : compiled function, optional
        The Jacobian (:data:`JAC_SIGNATURE`), for the limiting formulas' exact y'' = f_t + J f (f_t by a
        difference in t alone, exactly 0 for an autonomous f).

    A NaN that ``fun`` writes from a finite state stops the run with an error naming the component and t
    (the partial result is kept); the object keeps ``fun`` and ``jac`` alive as long as it lives.
    """

    def __init__(self, fun: Any, n: int, params: ArrayLike | None = None, *, jac: Any = None) -> None:
        self.n = checks.count("n", n, "4")
        self.params = as_parameters(params)
        self._fun, self._jac = fun, jac
        self._fun_address = address(fun, "fun")
        self._jac_address = None if jac is None else address(jac, "jac")
        #: The parameter count a function compiled by :func:`compile_rhs` reads (None: not known).
        self.n_params: int | None = None
        #: The Python function it was compiled from (for SciPy, and for a shape check at the first call).
        self.python_function: Callable[..., Any] | None = None
        self._source: tuple[Any, ...] | None = None
        self._core = _core.CoreSystem.compiled(self._fun_address, self.n, self.params.tolist(), self._jac_address)

    def with_params(self, params: ArrayLike) -> CompiledSystem:
        """The same compiled functions with the parameters ``params``."""
        p = as_parameters(params)
        if self.n_params is not None and p.size != self.n_params:
            raise ShapeError(f"params: this function was compiled for {self.n_params} parameters, got {p.size}")
        other = object.__new__(CompiledSystem)
        other.__dict__.update(self.__dict__)
        other.params = p
        other._core = self._core.with_params(p.tolist())
        return other

    def check_call(self, t0: float, y0: NDArray[np.float64]) -> None:
        """For a system compiled from Python: call that function once at (t0, y0) and check that it gives
        n finite numbers, so that a wrong shape is an error here rather than memory the compiled code
        reads or writes out of bounds."""
        if self.python_function is None or self._source is None:
            return
        if y0.shape != (self.n,):
            raise ShapeError(f"y0 has {y0.size} components but the compiled system has n = {self.n}")
        inplace = self._source[3]
        if inplace:
            out = np.full(self.n, np.nan)
            self.python_function(t0, y0.copy(), out, self.params.copy())
        else:
            out = np.asarray(self.python_function(t0, y0.copy(), self.params.copy()), dtype=np.float64)
        if out.shape != (self.n,):
            raise ShapeError(f"fun(t0, y0, p) returned shape {out.shape}; it must return ({self.n},)")

    def __reduce__(self) -> Any:
        # a worker process (Dask) compiles the function again: an address means nothing there
        if self._source is None:
            raise NotSupportedError(
                "a CompiledSystem made from a function pointer cannot be sent to another process (its address "
                "means nothing there); build it with rkarm.compile_rhs(fun, n), which compiles again on arrival"
            )
        fun, n, jac, inplace = self._source
        return (_recompiled, (fun, n, self.params, jac, inplace))

    def __repr__(self) -> str:
        jac = ", jac" if self._jac_address is not None else ""
        return f"CompiledSystem(n={self.n}, params={self.params.tolist()}{jac})"


def _recompiled(fun: Any, n: int, params: Any, jac: Any, inplace: bool) -> CompiledSystem:
    return compile_rhs(fun, n, params, jac=jac, inplace=inplace)


def _arity(fun: Callable[..., Any], role: str) -> int:
    try:
        return len(inspect.signature(fun).parameters)
    except (TypeError, ValueError):
        raise InvalidArgumentError(f"{role}: cannot read the parameters of {fun!r}") from None


def _numba() -> Any:
    try:
        import numba
    except ImportError:
        raise NotSupportedError(
            "rkarm.compile_rhs needs numba, an optional dependency: pip install 'rkarm[numba]'"
        ) from None
    return numba


def compile_rhs(
    fun: Callable[..., Any],
    n: int,
    params: ArrayLike | None = None,
    *,
    jac: Callable[..., Any] | None = None,
    inplace: bool | None = None,
) -> CompiledSystem:
    """Compile a numba-compatible Python function into a :class:`CompiledSystem`.

    Parameters
    ----------
    fun : callable
        ``fun(t, y, p) -> dydt`` (an array or sequence of n numbers: the function SciPy takes with
        ``args=(p,)``), or, with ``inplace=True`` (the default when fun takes four arguments),
        ``fun(t, y, dydt, p)`` writing into ``dydt`` (no allocation per call: the fastest form).
    n : int
        The dimension of the state.
    params : array_like, optional
        The parameters ``p``; :meth:`CompiledSystem.with_params` gives the same compiled code other
        values of the same length.
    jac : callable, optional
        ``jac(t, y, p) -> (n, n)`` or, in place, ``jac(t, y, J, p)`` (same form as ``fun``).

    Compiling takes about a second per function (numba's JIT); floating-point errors follow IEEE (a
    division by zero gives inf, as in C) rather than raising. Functions that ``fun`` calls must be
    compiled too (``numba.njit``). Needs numba (``pip install 'rkarm[numba]'``).

    Examples
    --------
    >>> import numpy as np, rkarm
    >>> def three_body(t, y, dydt, p):
    ...     mu = p[0]
    ...     r1 = ((y[0] + mu) ** 2 + y[1] ** 2) ** 1.5
    ...     r2 = ((y[0] - 1 + mu) ** 2 + y[1] ** 2) ** 1.5
    ...     dydt[0], dydt[1] = y[2], y[3]
    ...     dydt[2] = y[0] + 2 * y[3] - (1 - mu) * (y[0] + mu) / r1 - mu * (y[0] - 1 + mu) / r2
    ...     dydt[3] = y[1] - 2 * y[2] - (1 - mu) * y[1] / r1 - mu * y[1] / r2
    >>> rhs = rkarm.compile_rhs(three_body, n=4, params=[0.012277471])
    >>> y0 = rkarm.systems.ARENSTORF_Y0
    >>> res = rkarm.solve_ivp(rhs, (0, rkarm.systems.ARENSTORF_PERIOD), y0, method="DOP853", rtol=1e-10, atol=1e-10)
    >>> bool(np.abs(res.y[:, -1] - y0).max() < 1e-5)
    True
    """
    numba = _numba()
    n = checks.count("n", n, "4")
    p = as_parameters(params)
    if not callable(fun):
        raise InvalidArgumentError(f"fun: must be a Python function, got {type(fun).__name__}")
    inplace = _arity(fun, "fun") == 4 if inplace is None else checks.flag("inplace", inplace)
    c_fun = _cfunc(numba, fun, (1, n), p.size, inplace, "fun", (n,))
    c_jac = None if jac is None else _cfunc(numba, jac, (1, n), p.size, _arity(jac, "jac") == 4, "jac", (n, n))
    system = CompiledSystem(c_fun, n, p, jac=c_jac)
    system.n_params = p.size
    system.python_function = fun
    system._source = (fun, n, jac, inplace)
    return system


def load_function(spec: str) -> Callable[..., Any]:
    """The function a file names: ``"path/to/file.py:name"`` (a file, read once per modification) or
    ``"package.module:name"`` (imported). An InvalidArgumentError says what is missing."""
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name.isidentifier():
        raise InvalidArgumentError(
            f"{spec!r} is not 'file.py:function' or 'module:function' (a Python file or module, a colon, a name)"
        )
    if where.endswith(".py"):
        path = Path(where)
        try:
            stamp = path.stat().st_mtime_ns
        except OSError as e:
            raise InvalidArgumentError(f"{where}: cannot read the file ({e.strerror})") from None
        module = _module_from_file(str(path.resolve()), stamp)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as e:
            raise InvalidArgumentError(f"cannot import the module {where!r} ({e})") from None
    fun = getattr(module, name, None)
    if not callable(fun):
        raise InvalidArgumentError(f"{where} has no function {name!r}")
    return fun  # type: ignore[no-any-return]


@functools.cache
def _module_from_file(path: str, stamp: int) -> Any:
    """The module of a Python file, executed once per (path, modification time): the same function
    object each time, hence the same compiled code."""
    spec = importlib.util.spec_from_file_location(f"rkarm_user_{abs(hash((path, stamp)))}", path)
    if spec is None or spec.loader is None:
        raise InvalidArgumentError(f"{path}: not a Python file")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as e:  # the user's file: any error it raises is reported as the file's
        raise InvalidArgumentError(f"{path}: running the file failed ({type(e).__name__}: {e})") from None
    return module


#: The arguments of the Python functions compiled for the core, by the number of input vectors the C
#: function's input holds (a right-hand side's y; an external torque's; a law's), the output (if written in
#: place) going before p.
_ARGUMENTS = {1: "(t, y, p)", 2: "(t, theta, dtheta, p)", 6: "(t, theta, dtheta, theta_d, dtheta_d, ddtheta_d, x, p)"}


@functools.cache
def compiled_law(fun: Callable[..., Any], n: int, m: int) -> Any:
    """The numba cfunc of the control law ``fun`` (rkarm.control.CompiledLaw) for n joints and m
    parameters, compiled once per (fun, n, m) and kept for the process (the core calls it by address).
    Checked first by one call from Python, so that a wrong output shape is an error rather than memory
    written out of bounds."""
    return _compiled_torque(fun, n, m, 6, "the law")


@functools.cache
def compiled_external_torque(fun: Callable[..., Any], n: int, m: int) -> Any:
    """The numba cfunc of the external torque ``fun(t, theta, dtheta, p)`` (rkarm.control.ExternalTorque)
    for n joints and m parameters, checked and kept as :func:`compiled_law`'s."""
    return _compiled_torque(fun, n, m, 2, "the external torque")


def _compiled_torque(fun: Callable[..., Any], n: int, m: int, parts: int, what: str) -> Any:
    numba = _numba()
    inplace = _arity(fun, "fun") == parts + 3
    z, p = np.zeros(n), np.zeros(m)
    try:
        if inplace:
            out = np.full(n, np.nan)
            fun(0.0, *[z] * parts, out, p)
        else:
            out = np.asarray(fun(0.0, *[z] * parts, p), dtype=np.float64)
    except Exception as e:  # the user's function, called once from Python: any error is its own
        raise InvalidArgumentError(
            f"fun: calling {what} at rest (t = 0, every input 0, p = {m} zeros) failed ({type(e).__name__}: {e}); "
            f"it must take {_ARGUMENTS[parts]} and return {n} numbers"
        ) from None
    if out.shape != (n,):
        raise ShapeError(f"fun: {what} returned shape {out.shape} at rest; it must return ({n},), one per joint")
    return _cfunc(numba, fun, (parts, n), m, inplace, "fun", (n,))


def _cfunc(
    numba: Any,
    fun: Callable[..., Any],
    inputs: tuple[int, int],
    m: int,
    inplace: bool,
    role: str,
    shape: tuple[int, ...],
    rewrite: bool = True,
) -> Any:
    """``fun`` compiled by numba and wrapped in a cfunc of the C signature: its input array of
    ``inputs[0] * inputs[1]`` values is handed to fun as ``inputs[0]`` arrays (1 for a right-hand side's
    y, 2 for an external torque's theta, theta', 6 for a law's theta, theta', theta_d, theta_d', theta_d'', x),
    its output has ``shape``. A
    returned tuple of numbers is stored without an array made per call; anything else through numpy. A
    function returning ``np.array([e1, ..., en])`` is first tried as the same function returning the tuple
    (rkarm._tuple_return: the same numbers without an allocation per call), then as written."""
    if rewrite and not inplace and len(shape) == 1:
        fast = returning_tuple(fun, shape[0])
        if fast is not None:
            try:
                return _cfunc(numba, fast, inputs, m, inplace, role, shape, rewrite=False)
            except InvalidArgumentError:
                pass  # compiled as written below, with its own error if it has one
    for store in _stores(numba, shape):
        try:
            return numba.cfunc(_C_TYPE(numba), error_model="numpy")(
                _wrapper(numba, fun, inputs, m, inplace, shape, store)
            )
        except Exception as e:  # numba's typing and lowering errors have no common public base class
            error = e
    first = str(error).strip().splitlines()
    text = " ".join(line.strip() for line in first[:6])
    args = _ARGUMENTS[inputs[0]]
    raise InvalidArgumentError(
        f"{role}: numba could not compile {getattr(fun, '__name__', fun)!r} ({type(error).__name__}: {text}); "
        f"it must be a numba-compatible function {args} returning {shape} numbers (an array or a tuple), or "
        f"taking the output array before p and writing it"
    ) from None


def _C_TYPE(numba: Any) -> Any:
    t = numba.types
    return t.void(t.float64, t.CPointer(t.float64), t.CPointer(t.float64), t.CPointer(t.float64))


def _stores(numba: Any, shape: tuple[int, ...]) -> list[Any]:
    """Ways to copy a returned value into the output, tried in turn until one compiles: a tuple of
    numbers unrolled (no allocation), an array or a nested sequence by index, anything numpy.asarray
    takes."""
    size = int(np.prod(shape))
    cols = shape[-1]
    unroll = numba.literal_unroll

    def by_unrolling(value: Any, flat: Any) -> None:  # pragma: no cover (numba compiles it)
        k = 0
        for v in unroll(value):
            if k < size:
                flat[k] = v
            k += 1

    def by_index(value: Any, flat: Any) -> None:  # pragma: no cover (numba compiles it)
        for k in range(size):
            flat[k] = value[k] if len(shape) == 1 else value[k // cols][k % cols]

    def by_numpy(value: Any, flat: Any) -> None:  # pragma: no cover (numba compiles it)
        k = 0
        for v in np.asarray(value).ravel():
            if k < size:
                flat[k] = v
            k += 1

    ways = ([by_unrolling] if len(shape) == 1 else []) + [by_index, by_numpy]
    return [numba.njit(error_model="numpy")(f) for f in ways]


def _wrapper(
    numba: Any,
    fun: Callable[..., Any],
    inputs: tuple[int, int],
    m: int,
    inplace: bool,
    shape: tuple[int, ...],
    store: Any,
) -> Callable[..., None]:
    """The cfunc's body: split the inputs, call fun, store its output (numba compiles it, with fun)."""
    carray = numba.carray
    core = numba.njit(fun, error_model="numpy", cache=False)
    parts, k = inputs
    size = int(np.prod(shape))
    if parts == 1 and inplace:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            core(t, carray(y, (k,)), carray(out, shape), carray(p, (m,)))

    elif parts == 1:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            store(core(t, carray(y, (k,)), carray(p, (m,))), carray(out, (size,)))

    elif parts == 2 and inplace:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            a = carray(y, (2 * k,))
            core(t, a[:k], a[k:], carray(out, shape), carray(p, (m,)))

    elif parts == 2:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            a = carray(y, (2 * k,))
            store(core(t, a[:k], a[k:], carray(p, (m,))), carray(out, (size,)))

    elif inplace:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            a = carray(y, (6 * k,))
            core(
                t,
                a[:k],
                a[k : 2 * k],
                a[2 * k : 3 * k],
                a[3 * k : 4 * k],
                a[4 * k : 5 * k],
                a[5 * k :],
                carray(out, shape),
                carray(p, (m,)),
            )

    else:

        def body(t: float, y: Any, out: Any, p: Any) -> None:  # pragma: no cover (numba compiles it)
            a = carray(y, (6 * k,))
            value = core(
                t,
                a[:k],
                a[k : 2 * k],
                a[2 * k : 3 * k],
                a[3 * k : 4 * k],
                a[4 * k : 5 * k],
                a[5 * k :],
                carray(p, (m,)),
            )
            store(value, carray(out, (size,)))

    return body
