"""``kind = "system"``: a bare ODE y' = f(t, y), one of rkarm's built-in systems or a function of the user's own
compiled by numba, from an initial state over a time span (:class:`SystemScenario`). ``rkarm run`` integrates
it; a sweep varies its parameters and its initial state (``docs/scenarios.md``, ``docs/sweeps.md``)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._schema import ErrorFactory, Schema, check_table, is_number
from ..compiled import CompiledSystem, compile_rhs, is_compiled_function, load_function
from ..errors import InvalidArgumentError
from ..systems import BuiltinSystem, Kepler, LinearSystem, ThreeBody

#: The built-in systems a scenario may name, each with the keys of ``[system]`` it takes and the state
#: dimension it needs (None: any).
BUILTINS: dict[str, tuple[tuple[str, ...], int | None]] = {
    "three-body": (("mu",), 4),
    "kepler": ((), 4),
    "linear": (("A", "b"), None),
}

#: Makes the error for one key: ``fail(where, key, text)``.
Fail = Callable[[str, str, str], Exception]

#: The keys of ``[system]`` for a function of the user's own.
FUNCTION_KEYS = ("function", "jac", "params")

#: The tables of ``kind = "system"`` of its own (the others every kind shares: scenarios/schema.py).
SYSTEM_TABLES: Schema = {
    "system": {
        "builtin": ("str", False, f"the name of a built-in system ({', '.join(BUILTINS)})"),
        "mu": ("number", False),
        "A": ("list", False, "a square matrix (a list of rows of numbers)"),
        "b": ("vector", False),
        "function": ("str", False, '"file.py:name" (relative to this file) or "module:name"'),
        "jac": ("str", False, '"file.py:name" (relative to this file) or "module:name"'),
        "params": ("vector", False),
    },
    "initial": {"y": ("vector", True)},
}


def validate_system(where: str, data: dict[str, Any], fail: Fail, error: ErrorFactory, schemas: Schema) -> None:
    """Raise ``fail(where, key, text)`` (or ``error(message, key)`` for a table's keys) unless ``data`` is a
    valid ``kind = "system"`` scenario, whose ``schemas`` are :data:`SYSTEM_TABLES` and the tables every kind
    shares; the values' rules of ``[simulation]`` and ``[outputs]`` are the caller's."""
    for table in ("", "system", "initial", "simulation", "outputs"):
        if table == "" or table in data:
            check_table(where, table, data if table == "" else data[table], schemas[table], error)
    y = data["initial"]["y"]
    if not y:
        raise fail(where, "initial.y", "must have at least one entry (the initial state)")
    bad = [i for i, v in enumerate(y) if not np.isfinite(v)]
    if bad:
        raise fail(where, "initial.y", f"entry {bad[0]} is {y[bad[0]]}; entries must be finite")
    _check_system(where, data["system"], len(y), fail)


def _check_system(where: str, s: dict[str, Any], n: int, fail: Fail) -> None:
    given = [k for k in ("builtin", "function") if k in s]
    if len(given) != 1:
        raise fail(
            where, "system", f"needs exactly one of 'builtin' ({', '.join(BUILTINS)}) or 'function' (a function of "
            f"your own, compiled by numba), got {given or 'neither'}",
        )  # fmt: skip
    if "builtin" in s:
        name = s["builtin"]
        if name not in BUILTINS:
            raise fail(where, "system.builtin", f"must be one of {', '.join(BUILTINS)}, got {name!r}")
        keys, dim = BUILTINS[name]
        for k in s:
            if k != "builtin" and k not in keys:
                takes = f"its keys are {', '.join(keys)}" if keys else "it takes no other key"
                raise fail(where, f"system.{k}", f"does not belong to the built-in system {name!r}; {takes}")
        if dim is not None and n != dim:
            raise fail(where, "initial.y", f"has {n} entries; the built-in system {name!r} has a state of {dim}")
        if name == "three-body" and "mu" in s and not 0.0 < s["mu"] < 1.0:
            raise fail(where, "system.mu", f"must lie in (0, 1) (the smaller mass's share), got {s['mu']!r}")
        if name == "linear":
            _check_linear(where, s, n, fail)
        return
    for k in s:
        if k not in FUNCTION_KEYS:
            takes = ", ".join(FUNCTION_KEYS)
            raise fail(where, f"system.{k}", f"belongs to a built-in system; a function takes {takes}")
    bad = [i for i, v in enumerate(s.get("params", ())) if not np.isfinite(v)]
    if bad:
        raise fail(where, "system.params", f"entry {bad[0]} is {s['params'][bad[0]]}; entries must be finite")
    for k in ("function", "jac"):
        if k in s:
            try:
                load_function(s[k])
            except InvalidArgumentError as exc:
                raise fail(where, f"system.{k}", f"{exc}") from None


def _check_linear(where: str, s: dict[str, Any], n: int, fail: Fail) -> None:
    if "A" not in s:
        raise fail(where, "system", "needs 'A' (an n x n matrix, a list of rows) for the built-in system 'linear'")
    a = s["A"]
    if len(a) != n or not all(isinstance(r, list) and len(r) == n and all(is_number(x) for x in r) for r in a):
        raise fail(where, "system.A", f"must be a {n} x {n} matrix of numbers (initial.y has {n} entries)")
    if not np.all(np.isfinite(np.asarray(a, dtype=np.float64))):
        raise fail(where, "system.A", "entries must be finite")
    b = s.get("b")
    if b is not None and (len(b) != n or not np.all(np.isfinite(b))):
        raise fail(where, "system.b", f"must be {n} finite numbers (initial.y has {n} entries)")


def build_system(s: dict[str, Any], n: int) -> BuiltinSystem:
    """The system a validated ``[system]`` table describes, for a state of ``n`` components."""
    name = s.get("builtin")
    if name == "three-body":
        return ThreeBody(float(s["mu"])) if "mu" in s else ThreeBody()
    if name == "kepler":
        return Kepler()
    if name == "linear":
        return LinearSystem(s["A"], s.get("b"))
    params = s.get("params", [])
    stamps = tuple(_stamp(s[k]) for k in ("function", "jac") if k in s)
    return _compiled(s["function"], s.get("jac"), n, len(params), stamps).with_params(params)


def _stamp(spec: str) -> int:
    """A file's modification time (0 for a module): an edited file is compiled again."""
    where = spec.rpartition(":")[0]
    try:
        return Path(where).stat().st_mtime_ns if where.endswith(".py") else 0
    except OSError:
        return 0  # load_function reports it


@functools.cache
def _compiled(function: str, jac: str | None, n: int, n_params: int, stamps: tuple[int, ...]) -> CompiledSystem:
    """A file's function as a compiled system (once per process: numba takes about a second; every run of
    a sweep then only changes the parameters). A numba ``@cfunc`` of rkarm's C signature is used as it is;
    a Python function is compiled by :func:`rkarm.compile_rhs`."""
    fun = load_function(function)
    jac_fun = None if jac is None else load_function(jac)
    if is_compiled_function(fun):
        if jac_fun is not None and not is_compiled_function(jac_fun):
            raise InvalidArgumentError(
                f"system.jac: {jac} is a Python function but system.function is compiled; give both as Python "
                "functions (rkarm compiles them) or both compiled"
            )
        return CompiledSystem(fun, n, np.zeros(n_params), jac=jac_fun)
    if jac_fun is not None and is_compiled_function(jac_fun):
        raise InvalidArgumentError(
            f"system.jac: {jac} is compiled but system.function is a Python function; give both as Python "
            "functions (rkarm compiles them) or both compiled"
        )
    return compile_rhs(fun, n, np.zeros(n_params), jac=jac_fun)


@dataclass(frozen=True)
class SystemRun:
    """A run of a system scenario: ``t`` (m,), ``y`` (m, n), as its :class:`~rkarm.OdeResult` gave them."""

    name: str
    method: str
    h: float | None
    t: NDArray[np.float64]
    y: NDArray[np.float64]
    status: int
    message: str
    nfev: int
    nsteps: int

    def to_csv(self, path: str | Path) -> Path:
        """Write ``t, y1, ..., yn`` (a row per record)."""
        p = Path(path)
        cols = ["t"] + [f"y{i}" for i in range(1, self.y.shape[1] + 1)]
        np.savetxt(p, np.column_stack([self.t, self.y]), delimiter=",", header=",".join(cols), comments="",
                   fmt="%.17g")  # fmt: skip
        return p
