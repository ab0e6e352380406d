"""Runge-Kutta methods as exact data.

A :class:`Method` holds a Butcher tableau as :class:`fractions.Fraction`
values, read from one TOML file (``methods/*.toml`` for the built-in ones; the
format is in ``docs/method-format.md``). Its :attr:`Method.order` is computed
from the order conditions over rooted trees by rkarm's core, in exact rational
arithmetic, and may differ from :attr:`Method.claimed_order`, which is only
what the file says.

Examples
--------
>>> import rkarm
>>> m = rkarm.method("RKAM")          # the papers' name for classical RK4
>>> m.name, m.stages, m.order
('RK4', 4, 4)
>>> m.b
(Fraction(1, 6), Fraction(1, 3), Fraction(1, 3), Fraction(1, 6))
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any

from . import _core as _ext
from ._files import read_toml_text
from .errors import InvalidArgumentError, MethodFileError, UnknownMethodError

__all__ = ["DenseOutput", "EmbeddedWeights", "Method", "method", "methods"]


def _fractions(texts: Iterable[str]) -> tuple[Fraction, ...]:
    return tuple(Fraction(t) for t in texts)


@dataclass(frozen=True)
class EmbeddedWeights:
    """An embedded solution: weights ``b_hat`` (length ``stages``)."""

    b: tuple[Fraction, ...]
    order: int
    """Order computed from the order conditions."""
    claimed_order: int


@dataclass(frozen=True)
class DenseOutput:
    """A continuous extension y(t + θh) = y + h Σ_i b_i(θ) k_i.

    ``P[i][j]`` is the coefficient of θ^(j+1) in b_i(θ); rows beyond
    ``stages`` belong to the extra stages (``c_extra``, ``A_extra``).
    """

    P: tuple[tuple[Fraction, ...], ...]
    c_extra: tuple[Fraction, ...]
    A_extra: tuple[tuple[Fraction, ...], ...]
    claimed_order: int
    source: str


@dataclass(frozen=True, repr=False)
class Method:
    """An explicit Runge-Kutta method, exactly.

    Attributes
    ----------
    A : tuple of tuple of Fraction, shape (stages, stages)
        Strictly lower triangular coefficient matrix.
    b, c : tuple of Fraction, shape (stages,)
        Weights and abscissae.
    order : int
        Order computed from the order conditions (rooted trees, exact).
    claimed_order : int
        Order the method file claims.
    embedded : tuple of EmbeddedWeights
        Embedded solutions (error estimators), possibly empty.
    fsal : bool
        First same as last: the last stage is f(t + h, y_new).
    defects : tuple of str
        Inconsistencies found when loaded with ``strict=False`` (empty otherwise).
    """

    name: str
    aliases: tuple[str, ...]
    title: str
    stages: int
    order: int
    claimed_order: int
    A: tuple[tuple[Fraction, ...], ...]
    b: tuple[Fraction, ...]
    c: tuple[Fraction, ...]
    embedded: tuple[EmbeddedWeights, ...]
    dense: DenseOutput | None
    fsal: bool
    source: str
    origin: str
    tolerance: Fraction | None
    defects: tuple[str, ...]
    _core: _ext.CoreMethod = field(compare=False)
    family: str = "explicit"
    """``"explicit"`` (a Butcher tableau), ``"nonlinear-mean"`` or ``"limiting"``."""
    mean: str | None = None
    """The mean of a nonlinear-mean RK4 (its A, b, c are the arithmetic-mean tableau of a1..a6)."""
    mean_coefficients: tuple[Fraction, ...] = ()
    alpha: tuple[Fraction, ...] = ()
    """A limiting formula's y'' column (A, b, c are over its f-stages)."""
    beta2: Fraction | None = None

    @classmethod
    def _from_core(cls, core: _ext.CoreMethod) -> Method:
        dense = None
        if core.dense is not None:
            order, p, c_extra, a_extra, source = core.dense
            dense = DenseOutput(
                P=tuple(_fractions(r) for r in p),
                c_extra=_fractions(c_extra),
                A_extra=tuple(_fractions(r) for r in a_extra),
                claimed_order=order,
                source=source,
            )
        return cls(
            name=core.name,
            aliases=tuple(core.aliases),
            title=core.title or core.name,
            stages=core.stages,
            order=core.order,
            claimed_order=core.claimed_order,
            A=tuple(_fractions(r) for r in core.a),
            b=_fractions(core.b),
            c=_fractions(core.c),
            embedded=tuple(EmbeddedWeights(b=_fractions(w), order=o, claimed_order=co) for co, o, w in core.embedded),
            dense=dense,
            fsal=core.fsal,
            source=core.source,
            origin=core.origin,
            tolerance=None if core.tolerance is None else Fraction(core.tolerance),
            defects=tuple(core.defects),
            _core=core,
            family=core.family,
            mean=core.mean,
            mean_coefficients=_fractions(core.mean_coefficients),
            alpha=_fractions(core.alpha),
            beta2=None if core.beta2 is None else Fraction(core.beta2),
        )

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str], *, strict: bool = True) -> Method:
        """Load a method from a TOML file in rkarm's method format.

        Parameters
        ----------
        path : path-like
            The file (format: ``docs/method-format.md``).
        strict : bool, default True
            If False, inconsistencies (row sums, weight sums) are recorded in
            :attr:`defects` instead of raising, so that a misprinted method can
            still be analysed.

        Raises
        ------
        MethodFileError
            Naming the file and the key that is wrong.
        """
        if not isinstance(path, str | os.PathLike):
            raise InvalidArgumentError(
                f"path: expected the path of a method file (str or os.PathLike), got {type(path).__name__} {path!r}"
            )
        p = Path(path)
        text = read_toml_text(
            p,
            MethodFileError,
            "method file",
            location="{path}: line {line}:",
            missing_hint=" (`rkarm methods` lists the built-in methods)",
        )
        return cls.from_toml_text(text, origin=str(p), strict=strict)

    @classmethod
    def from_toml_text(cls, text: str, *, origin: str = "<text>", strict: bool = True) -> Method:
        """Load a method from the text of a method file; ``origin`` names it in errors.

        Raises
        ------
        MethodFileError
            Naming ``origin``, the key (or the line of a syntax error) and what to change.
        """
        if not isinstance(text, str):
            raise InvalidArgumentError(f"text: expected the text of a method file (str), got {type(text).__name__}")
        return cls._from_core(_ext.method_from_toml(text, str(origin), bool(strict)))

    @classmethod
    def from_arrays(
        cls,
        A: Sequence[Sequence[Any]],
        b: Sequence[Any],
        c: Sequence[Any] | None = None,
        *,
        name: str,
        claimed_order: int,
        aliases: Sequence[str] = (),
        title: str = "",
        source: str = "",
        embedded: Sequence[tuple[int, Sequence[Any]]] = (),
        tolerance: str | float | None = None,
        strict: bool = True,
    ) -> Method:
        """Build a method from arrays.

        Entries may be ``Fraction``, ``int``, strings (``"-35/144"``,
        ``"0.25"``) or floats. Floats are taken as the decimal they print as
        (``0.1`` is 1/10); if any entry is a float and ``tolerance`` is not
        given, the order conditions are checked to 1e-12.

        Parameters
        ----------
        A : (s, s) or lower-triangular rows
        b : (s,)
        c : (s,), optional
            Defaults to the row sums of A.
        name, claimed_order : the method's name and the order it claims.
        embedded : sequence of (claimed_order, b_hat)
        """
        if not isinstance(name, str):
            raise MethodFileError(f"<arrays>: key 'name': expected a string, got {type(name).__name__}")
        order = _order_argument("claimed_order", claimed_order)
        b_text = _coefficients("b", b)
        s = len(b_text)
        rows = _rows(A, s)
        c_text = None if c is None else _coefficients("c", c)
        emb = []
        for k, item in enumerate(_sequence("embedded", embedded)):
            pair = _sequence(f"embedded[{k}]", item)
            if len(pair) != 2:
                raise MethodFileError(f"<arrays>: key 'embedded[{k}]': expected a pair (claimed_order, b_hat)")
            emb.append((_order_argument(f"embedded[{k}] order", pair[0]), _coefficients(f"embedded[{k}].b", pair[1])))
        used_float = any(t.used_float for t in (b_text, c_text or _Texts(), *rows, *(w for _, w in emb)))
        tol = None if tolerance is None else _text("tolerance", tolerance)
        if used_float and tol is None:
            tol = "1e-12"
        core = _ext.method_from_parts(
            name,
            [list(r) for r in rows],
            list(b_text),
            None if c_text is None else list(c_text),
            order,
            aliases=[str(a) for a in _sequence("aliases", aliases)],
            title=str(title),
            source=str(source),
            tolerance=tol,
            embedded=[(o, list(w)) for o, w in emb],
            strict=bool(strict),
        )
        return cls._from_core(core)

    @property
    def embedded_order(self) -> int | None:
        """Computed order of the first embedded solution, or None."""
        return self.embedded[0].order if self.embedded else None

    @property
    def is_exact(self) -> bool:
        """True when A, b, c and the embedded weights are exact rationals
        (no decimal); a dense-output table may still hold decimals."""
        return bool(self._core.exact_coefficients)

    def __repr__(self) -> str:
        emb = f", embedded_order={self.embedded_order}" if self.embedded else ""
        fam = "" if self.family == "explicit" else f", family={self.family!r}"
        return f"Method({self.name!r}, stages={self.stages}, order={self.order}{emb}{fam})"


class _Texts(list[str]):
    """Coefficient strings, remembering whether any came from a float."""

    used_float = False


def _text(key: str, x: Any) -> str:
    """One coefficient as the string the core parses; the error names its key."""
    if isinstance(x, str):
        return x
    if isinstance(x, bool):
        raise MethodFileError(f"<arrays>: key '{key}': {x!r} is a bool, not a coefficient; write 0 or 1")
    if isinstance(x, numbers.Rational):
        # the core's limit is MAX_DIGITS a side; Python refuses str() beyond 4300 digits, so the size is
        # told from the bit length (a number of b bits has at least b log10(2) - 1 digits)
        limit = _ext.MAX_DIGITS
        if max(abs(int(x.numerator)), int(x.denominator)).bit_length() > (limit + 1) / math.log10(2):
            raise MethodFileError(
                f"<arrays>: key '{key}': the coefficient has more than {limit} digits, "
                f"beyond rkarm's limit of {limit} per number"
            )
        return f"{x.numerator}/{x.denominator}"
    if isinstance(x, numbers.Real):
        v = float(x)
        if not math.isfinite(v):
            raise MethodFileError(f"<arrays>: key '{key}': {v!r} is not a finite number; give a finite coefficient")
        return repr(v)
    raise MethodFileError(
        f"<arrays>: key '{key}': {x!r} ({type(x).__name__}) is not a number; "
        'give a Fraction, an int, a float or a string such as "-35/144"'
    )


def _sequence(key: str, xs: Any) -> list[Any]:
    """A list from a sequence or array; a string, a mapping or a scalar is an error naming the key."""
    if isinstance(xs, str | bytes | dict) or not isinstance(xs, Iterable):
        raise MethodFileError(f"<arrays>: key '{key}': expected a sequence, got {type(xs).__name__} {xs!r:.60}")
    return list(xs)


def _coefficients(key: str, xs: Any) -> _Texts:
    out = _Texts()
    for i, x in enumerate(_sequence(key, xs)):
        out.append(_text(f"{key}[{i}]", x))
        out.used_float = out.used_float or (isinstance(x, numbers.Real) and not isinstance(x, numbers.Rational))
    return out


def _rows(A: Any, s: int) -> list[_Texts]:
    rows = _sequence("A", A)
    if len(rows) != s:
        raise MethodFileError(f"<arrays>: key 'A': expected {s} rows to match b, found {len(rows)}")
    return [_coefficients(f"A[{i}]", row) for i, row in enumerate(rows)]


def _order_argument(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 1 <= int(value) <= 10**6:
        raise MethodFileError(f"<arrays>: key '{key}': expected a positive integer, got {value!r}")
    return int(value)


@cache
def _builtin(name: str) -> Method:
    return Method._from_core(_ext.builtin_method(name))


def method(name: str | Method) -> Method:
    """The built-in method with this name or alias (case-insensitive).

    Raises
    ------
    UnknownMethodError
        A ``ValueError`` naming the closest matches.
    """
    if isinstance(name, Method):
        return name
    if not isinstance(name, str):
        raise InvalidArgumentError(
            "method: expected a method name (str, e.g. 'RK4') or an rkarm.Method, "
            f"got {type(name).__name__} {name!r:.60}"
        )
    if not name.strip():
        raise UnknownMethodError("method: the name is empty; `rkarm methods` lists the available methods")
    return _by_any_name(name)


@cache
def _by_any_name(name: str) -> Method:
    # resolve an alias once; later calls with the same string are a dict lookup
    return _builtin(_ext.builtin_method(name).name)


def printed(file_name: str) -> Method:
    """A misprinted variant the papers print, shipped from ``methods/printed/`` (e.g.
    ``"rk6-a72-36-13.toml"``, ``"lf7-senthilkumar2008-printed.toml"``), loaded non-strictly so that its
    :attr:`Method.defects` and computed order show how it fails. :func:`printed_names` lists them."""
    files = dict(_ext.printed_method_files())
    if file_name not in files:
        raise MethodFileError(f"no printed variant '{file_name}'; the shipped ones are: {', '.join(sorted(files))}")
    return Method._from_core(_ext.method_from_toml(files[file_name], f"methods/printed/{file_name}", False))


def printed_names() -> list[str]:
    """The file names of the shipped printed variants (see :func:`printed`)."""
    return sorted(name for name, _ in _ext.printed_method_files())


def methods() -> list[str]:
    """Canonical names of all built-in methods."""
    return list(_ext.builtin_method_names())
