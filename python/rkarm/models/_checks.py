"""Argument checks shared by the arm models: what every model method does with its inputs before the core
sees them, and with the core's result before the user does.

The classes of bad input (docs/reliability.md, "Identification"): text, booleans or complex numbers where
numbers belong; NaN or infinite entries; results that overflow although the inputs are finite (huge
masses, lengths or rates); results too large to allocate (huge n with an (n, n) result). Each raises an
:mod:`rkarm.errors` exception naming the argument and what to change; shapes are checked by the core
(:class:`~rkarm.errors.ShapeError`, naming the argument and the expected shape).
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import as_float, is_real
from ..errors import InvalidArgumentError

#: The largest result (entries) a model method allocates: an (n, n) matrix per state beyond this is a
#: request for several gigabytes, refused with a message instead of an out-of-memory abort.
MAX_RESULT_ENTRIES = 100_000_000

_NUMERIC_KINDS = "fiuO"

R = TypeVar("R")


def floats(name: str, x: ArrayLike, *, finite: bool = True) -> NDArray[np.float64]:
    """``x`` as a float array; text, booleans and complex numbers are refused, and with ``finite`` NaN and
    infinite entries (the message names ``name`` and the first bad entry)."""
    if type(x) is np.ndarray and x.dtype == np.float64:  # already what the core reads
        v = x
    else:
        v = _converted(name, x)
    if finite and not _all_finite(v):
        bad = np.argwhere(~np.isfinite(v))[0]
        if v.ndim == 2:  # a batch of states, one per row
            where = f" (batch entry {int(bad[0])}, entry {int(bad[1])})"
        elif v.ndim:
            where = f" (entry {', '.join(str(int(i)) for i in bad)})"
        else:
            where = ""
        value = v[tuple(bad)] if v.ndim else v
        raise InvalidArgumentError(f"{name}: entries must be finite, found {value}{where}; replace NaN and inf")
    return v


def _converted(name: str, x: ArrayLike) -> NDArray[np.float64]:
    if x is None:
        raise InvalidArgumentError(f"{name}: missing (None); give an array of floats")
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError, OverflowError) as e:  # ragged nesting, objects numpy cannot hold
        raise InvalidArgumentError(f"{name}: cannot be read as an array of floats ({e})") from None
    if raw.dtype.kind not in _NUMERIC_KINDS:
        raise InvalidArgumentError(f"{name}: expected real numbers, got {_kind(raw.dtype)}; give floats")
    try:
        v = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise InvalidArgumentError(f"{name}: cannot be read as an array of floats ({e})") from None
    return v


def optional_floats(name: str, x: ArrayLike | None, *, finite: bool = True) -> NDArray[np.float64] | None:
    return None if x is None else floats(name, x, finite=finite)


def core_floats(name: str, x: ArrayLike) -> NDArray[np.float64]:
    """:func:`floats` for an array the core reads as states (shape (n,) or (B, n)): the core refuses
    NaN and inf itself, in the same words, at a fraction of the cost of a check here."""
    return floats(name, x, finite=False)


def number(name: str, x: Any, *, positive: bool = False) -> float:
    """A finite real number (``positive``: and > 0); text and booleans are refused."""
    need = "a finite number > 0" if positive else "a finite number"
    if not is_real(x):
        raise InvalidArgumentError(f"{name}: must be {need}, got {x!r}")
    v = as_float(name, x, need)
    if not math.isfinite(v) or (positive and v <= 0.0):
        raise InvalidArgumentError(f"{name}: must be {need}, got {v}")
    return v


def algorithm(x: Any, allowed: tuple[str, ...]) -> str:
    if not isinstance(x, str) or x not in allowed:
        raise InvalidArgumentError(f"algorithm: expected one of {allowed}, got {x!r}")
    return x


def result_size(what: str, states: NDArray[np.float64], per_state: int) -> None:
    """Refuse a result of more than :data:`MAX_RESULT_ENTRIES` entries before it is allocated."""
    count = (int(np.prod(states.shape[:-1])) if states.ndim > 1 else 1) * per_state
    if count > MAX_RESULT_ENTRIES:
        raise InvalidArgumentError(
            f"{what}: the result would have {count:.3g} entries ({8 * count / 2**30:.3g} GiB), more than "
            f"{MAX_RESULT_ENTRIES:.3g}; use fewer links or a smaller batch (forward_dynamics with "
            "algorithm='recursive' needs no (n, n) matrix)"
        )


def finite_result(what: str, inputs: str, r: R) -> R:
    """The core's result, or :class:`InvalidArgumentError` when finite inputs gave inf or NaN (overflow)."""
    if isinstance(r, float | np.ndarray) and not _all_finite(r):
        raise InvalidArgumentError(
            f"{what}: the result overflows (inf or NaN) for these finite inputs; reduce the magnitudes of "
            f"{inputs} or of the masses and lengths"
        )
    return r


def _all_finite(v: NDArray[np.float64] | float) -> bool:
    # a finite sum has finite terms (NaN and inf propagate); only a sum that is not decides entry by entry.
    # np.all's dispatch costs more than the check itself on a single state.
    if isinstance(v, np.ndarray):
        return math.isfinite(v.sum()) or bool(np.isfinite(v).all())
    return math.isfinite(v)


def _kind(dtype: np.dtype[Any]) -> str:
    return {"U": "text", "S": "bytes", "b": "booleans", "c": "complex numbers"}.get(dtype.kind, str(dtype))
