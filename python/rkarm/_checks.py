"""The checks of scalar arguments, shared by every public function (solve_ivp, simulate, the controllers, the
models, the plots): what counts as a real number, a positive one, a count, a flag, and the one-line errors
(:class:`~rkarm.errors.InvalidArgumentError`) that name the argument and what to give instead."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InvalidArgumentError

#: The scalar types taken as real numbers (booleans are refused although they are ints).
REAL_TYPES = (int, float, np.integer, np.floating)


def is_real(value: Any) -> bool:
    """A real scalar: a Python or numpy int or float, or a 0-d integer or float array; not a bool, not text."""
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, REAL_TYPES) and not isinstance(value, bool | np.bool_)


def as_float(name: str, value: Any, need: str) -> float:
    """``value`` (a real scalar, see :func:`is_real`) as a float; an integer beyond the floating-point range
    is an InvalidArgumentError saying it must be ``need``."""
    try:
        return float(value)
    except OverflowError:
        raise InvalidArgumentError(f"{name}: must be {need}, got an integer of {len(str(value))} digits") from None


def real(name: str, value: Any, example: str) -> float:
    """A real number argument as a float (finite or not: the caller checks the range)."""
    if type(value) is float:  # the common case, first
        return value
    if not is_real(value):
        raise InvalidArgumentError(
            f"{name}: must be a real number such as {example}, got {value!r} ({type(value).__name__})"
        )
    return as_float(name, value, f"a real number such as {example}")


def positive(name: str, value: Any, example: str, allow_inf: bool = False, noun: str = "") -> float:
    """A positive real number argument (finite unless ``allow_inf``); ``noun`` names what it is."""
    x = real(name, value, example)
    if not (x > 0 and (allow_inf or math.isfinite(x))):
        kind = "positive" if allow_inf else "positive and finite" if not noun else f"a positive finite {noun}"
        raise InvalidArgumentError(f"{name}: must be {kind}, got {x}; give a number such as {example}")
    return x


def count(name: str, value: Any, example: str) -> int:
    """A positive whole number (an integral float such as 1e6 is taken)."""
    if isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_):
        n = int(value)
    elif isinstance(value, float | np.floating) and math.isfinite(value) and float(value).is_integer():
        n = int(value)
    else:
        raise InvalidArgumentError(f"{name}: must be a positive whole number such as {example}, got {value!r}")
    if n < 1:
        raise InvalidArgumentError(f"{name}: must be at least 1, got {n}; give a number such as {example}")
    return n


def flag(name: str, value: Any) -> bool:
    """True or False (numpy's bools, 0 and 1 too; None is False)."""
    if value is None or isinstance(value, bool | np.bool_) or (isinstance(value, int) and value in (0, 1)):
        return bool(value)
    raise InvalidArgumentError(f"{name}: must be True or False, got {value!r}")


def shown(value: Any, width: int = 80) -> str:
    """``value`` as an error message shows it: its repr, cut to ``width`` characters (a list of 100 000
    entries is not printed whole)."""
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."
