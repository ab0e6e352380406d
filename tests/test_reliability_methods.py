"""Issue 16 for method files, coefficients and the analysis: every bad input gets an rkarm.errors
exception naming the file, the key and what to change; Ctrl-C stops the exact computations; generated
inputs (hypothesis) and the fuzz command find nothing else."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rkarm
from rkarm import analysis
from rkarm.errors import (
    Interrupted,
    InvalidArgumentError,
    MethodFileError,
    RkarmError,
    UnknownMethodError,
)

ROOT = Path(__file__).resolve().parents[1]
RK4 = (ROOT / "methods" / "rk4.toml").read_text()


def with_b0(value: str, tolerance: bool = True) -> str:
    """RK4's file with b[0] replaced (and a tolerance, so that decimals are allowed)."""
    text = RK4.replace('b = ["1/6"', f"b = [{value}", 1)
    assert text != RK4
    return text + ('\ntolerance = "1e-10"\n' if tolerance else "")


# ----------------------------------------------------------------------------------------------------
# Coefficient strings


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ('"1e400"', "too large for a 64-bit float"),
        ('"-1e400"', "too large for a 64-bit float"),
        ('"1e-400"', "not zero but too small for a 64-bit float"),
        ('"1e999999999"', "beyond rkarm's limit of 1000"),
        ('"1e-999999999"', "beyond rkarm's limit of 1000"),
        ('"' + "7" * 1001 + '"', "1001 digits, beyond rkarm's limit of 1000"),
        ('"1/' + "3" * 1001 + '"', "beyond rkarm's limit of 1000"),
        ('"nan"', "'nan' is not a number"),
        ('"inf"', "'inf' is not a number"),
        ('"1/0"', "the denominator is zero"),
        ('""', "the coefficient is empty"),
        ('"   "', "the coefficient is empty"),
        ('"1//2"', "is not a number"),
        ('"0.5/2"', "is not an integer"),
        ('"１"', "is not a number"),  # a fullwidth digit
        ('"٣"', "is not a number"),  # an Arabic-Indic digit
        ('"1_000"', "is not a number"),
        ('"1 2"', "is not a number"),
        ("1.5", "write coefficients as strings"),
        ("true", "expected a string"),
        ("[]", "expected a string"),
    ],
)
def test_bad_coefficients_name_the_file_the_key_and_the_value(value: str, message: str) -> None:
    with pytest.raises(MethodFileError) as e:
        rkarm.Method.from_toml_text(with_b0(value), origin="coeffs.toml")
    text = str(e.value)
    assert text.startswith("coeffs.toml: key 'b[0]'"), text
    assert message in text, text


def test_the_limits_allow_real_tableaux() -> None:
    # Verner 9(8) has ratios of 170-digit integers and 40-digit decimals
    m = rkarm.method("Vern9")
    assert m.order == 9
    assert max(len(str(x.denominator)) for row in m.A for x in row) > 100
    # surrounding spaces, a leading '+', exponents at the limit, a huge integer within it
    for value in ['" 1/6 "', '"+1/6"', '"0.1666666666666666666666666666666666666667"']:
        m = rkarm.Method.from_toml_text(with_b0(value), origin="ok.toml", strict=False)
        assert m.b[0] == Fraction(value.strip('" ')), value
    m = rkarm.Method.from_toml_text(with_b0('"1e-300"'), origin="ok.toml", strict=False)
    assert m.b[0] == Fraction(1, 10**300)


# ----------------------------------------------------------------------------------------------------
# Method files


def test_file_problems_are_method_file_errors(tmp_path: Path) -> None:
    cases: dict[str, tuple[Path | str, str]] = {}
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(RK4.encode() + b'\ntitle = "Runge-Kutta \xe9"\n')
    cases["non-UTF-8"] = (bad, "not UTF-8 text")
    cases["directory"] = (tmp_path, "it is a directory")
    cases["missing"] = (tmp_path / "nope.toml", "there is no such file")
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    cases["empty"] = (empty, "key 'name': missing")
    huge = tmp_path / "huge.toml"
    huge.write_bytes(b"# " + b"x" * (4 << 20) + b"\n")
    cases["huge"] = (huge, "rkarm's limit for a method file")
    for what, (path, message) in cases.items():
        with pytest.raises(MethodFileError) as e:
            rkarm.Method.from_toml(path)
        assert str(path) in str(e.value) and message in str(e.value), (what, str(e.value))
    bad_line = tmp_path / "bad.toml"
    bad_line.write_bytes(b'name = "m"\nstages = 1\ntitle = "a\xffb"\n')
    with pytest.raises(MethodFileError, match="line 3: not UTF-8"):
        rkarm.Method.from_toml(bad_line)


def test_a_syntax_error_names_the_line() -> None:
    with pytest.raises(MethodFileError, match=r"s\.toml: key '\(syntax\)': not valid TOML at line 3"):
        rkarm.Method.from_toml_text('name = "m"\nstages = 2\nb = [\n', origin="s.toml")


@pytest.mark.parametrize("opener,closer", [("[", "]"), ("{a=", "}")])
def test_deep_nesting_is_refused_before_the_parser_recurses(opener: str, closer: str) -> None:
    text = "A = " + opener * 100_000 + "1" * (opener != "[") + closer * 100_000
    with pytest.raises(MethodFileError, match="nested more than 32 deep"):
        rkarm.Method.from_toml_text(text, origin="deep.toml")
    # brackets inside strings and comments do not count
    m = rkarm.Method.from_toml_text(RK4 + "\n# [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n", origin="ok.toml")
    assert m.order == 4


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("name", "3", "key 'name': expected a string"),
        ("stages", '"4"', "key 'stages': expected a non-negative integer"),
        ("stages", "-4", "key 'stages': expected a non-negative integer"),
        ("stages", "4.0", "key 'stages': expected a non-negative integer"),
        ("stages", "0", "key 'stages': must be at least 1"),
        ("stages", "9223372036854775807", "key 'A': expected 9223372036854775807 rows"),
        ("claimed_order", "[4]", "key 'claimed_order': expected a non-negative integer"),
        ("claimed_order", "15", "beyond the highest order rkarm checks"),
        ("source", "{a = 1}", "key 'source': expected a string"),
        ("b", '"1/6"', "key 'b': expected an array of strings"),
        ("c", '["0", "1/2"]', "key 'c': expected 4 entries"),
        ("A", '[[], ["1/2"]]', "key 'A': expected 4 rows"),
        ("A", '[[], ["1/2"], ["0", "1/2"], ["0", "0", "1", "0", "0"]]', "key 'A[3]': expected 3 entries"),
        ("A", '[[], ["1/2"], ["0", "1/2"], "0"]', "key 'A[3]': expected an array of strings"),
        ("A", '[[], ["1/2"], ["0", "1/2"], ["0", "0", ["1"]]]', "key 'A[3][2]': expected a string"),
        ("family", '"implicit"', "key 'family': 'implicit' is not a family"),
        ("family", "1", "key 'family': expected a string"),
        ("aliases", '"RKAM"', "key 'aliases': expected an array of strings"),
        ("tolerance", '"-1"', "key 'tolerance': must not be negative"),
        ("embedded", '{order = 3, b = ["1"]}', "key 'embedded': expected an array of tables"),
        ("dense", "[1]", "key 'dense': expected a table"),
    ],
)
def test_wrong_types_and_shapes_name_the_key(key: str, value: str, message: str) -> None:
    lines = [ln for ln in RK4.splitlines() if not ln.startswith(f"{key} =")]
    if key == "A":  # A spans several lines in the file
        text = RK4.split("\nA = ")[0] + f"\nA = {value}\n"
    else:
        text = "\n".join(lines) + f"\n{key} = {value}\n"
    with pytest.raises(MethodFileError) as e:
        rkarm.Method.from_toml_text(text, origin="types.toml")
    assert str(e.value).startswith("types.toml: key ") and message in str(e.value), str(e.value)


def test_the_special_families_check_their_coefficients_too() -> None:
    limiting = (ROOT / "methods" / "limiting" / "lf5.toml").read_text()
    text = limiting.replace('beta2 = "', 'beta2 = "1e-400', 1) if 'beta2 = "' in limiting else None
    assert text is not None
    with pytest.raises(MethodFileError, match="key 'beta2'"):
        rkarm.Method.from_toml_text(text, origin="lf.toml")
    lines = [ln for ln in limiting.splitlines() if not ln.startswith("claimed_order")]
    with pytest.raises(MethodFileError, match="key 'claimed_order': order 99 is beyond"):
        rkarm.Method.from_toml_text("\n".join(lines) + "\nclaimed_order = 99\n", origin="lf.toml")


# ----------------------------------------------------------------------------------------------------
# Method.from_arrays and rkarm.method

HALF = Fraction(1, 2)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"A": [[0, 0], [math.nan, 0]]}, MethodFileError, "key 'A[1][0]': nan is not a finite number"),
        ({"A": [[0, 0], [math.inf, 0]]}, MethodFileError, "key 'A[1][0]': inf is not a finite number"),
        ({"b": [0, -math.inf]}, MethodFileError, "key 'b[1]': -inf is not a finite number"),
        ({"A": [[0, 0], ["half", 0]]}, MethodFileError, "key 'A[1][0]': 'half' is not a number"),
        ({"A": [[0, 0], [None, 0]]}, MethodFileError, "key 'A[1][0]': None (NoneType) is not a number"),
        ({"A": [[0, 0], [True, 0]]}, MethodFileError, "key 'A[1][0]': True is a bool"),
        ({"A": [[0, 0], [HALF, 0, 0]]}, MethodFileError, "key 'A[1]': expected 1 entries"),
        ({"A": [[0, 0]]}, MethodFileError, "key 'A': expected 2 rows"),
        ({"A": 5}, MethodFileError, "key 'A': expected a sequence"),
        ({"A": "0.5"}, MethodFileError, "key 'A': expected a sequence"),
        ({"A": [[0, 0], 0.5]}, MethodFileError, "key 'A[1]': expected a sequence"),
        ({"A": [[0, 0], [10**5000, 0]]}, MethodFileError, "more than 1000 digits"),
        ({"A": [[0, 0], ["1e999999999", 0]]}, MethodFileError, "beyond rkarm's limit of 1000"),
        ({"c": [0, "x"]}, MethodFileError, "key 'c[1]'"),
        ({"claimed_order": -1}, MethodFileError, "key 'claimed_order': expected a positive integer"),
        ({"claimed_order": 2.5}, MethodFileError, "key 'claimed_order': expected a positive integer"),
        ({"name": 7}, MethodFileError, "key 'name': expected a string"),
        ({"embedded": [(1,)]}, MethodFileError, "key 'embedded[0]': expected a pair"),
        ({"embedded": [(1, [1, "y"])]}, MethodFileError, "key 'embedded[0].b[1]'"),
        ({"tolerance": math.nan}, MethodFileError, "key 'tolerance'"),
    ],
)
def test_from_arrays_names_the_bad_entry(kwargs: dict, error: type, message: str) -> None:
    args = {"A": [[0, 0], [HALF, 0]], "b": [0, 1], "name": "midpoint", "claimed_order": 2, **kwargs}
    with pytest.raises(error) as e:
        rkarm.Method.from_arrays(**args)
    assert message in str(e.value), str(e.value)


def test_from_arrays_still_takes_numpy_and_floats() -> None:
    import numpy as np

    m = rkarm.Method.from_arrays(
        A=np.array([[0.0, 0.0], [0.5, 0.0]]), b=np.array([0.0, 1.0]), name="m", claimed_order=2
    )
    assert m.order == 2 and m.c == (0, HALF)


@pytest.mark.parametrize(
    ("name", "error", "message"),
    [
        (123, InvalidArgumentError, "expected a method name (str"),
        (None, InvalidArgumentError, "got NoneType None"),
        (["RK4"], InvalidArgumentError, "got list"),
        ("", UnknownMethodError, "the name is empty"),
        ("   ", UnknownMethodError, "the name is empty"),
        ("RK4\x00", UnknownMethodError, "unknown method"),
    ],
)
def test_method_lookup_of_non_names(name: object, error: type, message: str) -> None:
    with pytest.raises(error, match=re.escape(message)):
        rkarm.method(name)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------------------------------
# The analysis


@pytest.mark.parametrize("bad", [-1, 0, 16, 10**20, 3.5, "5", True, None])
def test_bad_max_orders_are_invalid_argument_errors(bad: object) -> None:
    m = rkarm.method("RK4")
    calls = [lambda: analysis.order(m, max_order=bad), lambda: analysis.rooted_trees(bad)]
    if bad is not None:  # None is the default of order_conditions and error_coefficients
        calls += [lambda: analysis.order_conditions(m, bad), lambda: analysis.error_coefficients(m, bad)]
    for call in calls:
        with pytest.raises(InvalidArgumentError, match="order: "):
            call()


def test_other_bad_analysis_arguments() -> None:
    m = rkarm.method("RK4")
    with pytest.raises(InvalidArgumentError, match="embedded: RK4 has 0 embedded"):
        analysis.error_coefficients(m, embedded=0)
    with pytest.raises(InvalidArgumentError, match="embedded"):
        analysis.order_conditions(rkarm.method("DOPRI5"), embedded=-1)
    with pytest.raises(InvalidArgumentError, match="normalisation"):
        analysis.error_coefficients(m, normalisation="other")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgumentError, match="axis"):
        analysis.stability_interval(m, axis="diagonal")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgumentError, match="method: expected a method name"):
        analysis.stability_polynomial(3.0)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgumentError, match="resolution"):
        analysis.plot_stability_regions(["RK4"], resolution=-5)
    with pytest.raises(InvalidArgumentError, match="bounds"):
        analysis.plot_stability_regions(["RK4"], bounds=(1, 0, 0, 1))
    with pytest.raises(InvalidArgumentError, match="bounds"):
        analysis.plot_stability_regions(["RK4"], bounds=(0, math.nan, 0, 1))


def test_the_order_command_with_a_negative_max_order() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "rkarm.cli", "order", "RK4", "--max-order", "-1"],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "200"},
        timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    # the CLI checks its argument before the API would (which says "max_order: must be between 1 and 15")
    assert r.stdout.count("\n") == 1 and "--max-order" in r.stdout and "-1" in r.stdout, r.stdout


def _interrupt_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals need the main thread")
def test_ctrl_c_stops_a_long_exact_order_computation() -> None:
    m = rkarm.method("Vern9")  # every tree up to order 13 (20 299 trees) on 16 stages: half a minute
    analysis.rooted_trees(13)  # the trees first, so that the signal arrives in the core's residual loop
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = _interrupt_after(0.5)
    try:
        with pytest.raises(Interrupted, match="the order conditions: interrupted"):
            analysis.order_conditions(m, 13)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


def test_residuals_of_many_digits_become_fractions() -> None:
    from rkarm.analysis.order import _fraction

    big = "-" + "7" * 9000 + "/" + "3" * 5000  # repdigits: 7 (10^9000 - 1) / 9 over 3 (10^5000 - 1) / 9
    assert _fraction(big) == Fraction(-7 * (10**9000 - 1) // 9, 3 * (10**5000 - 1) // 9)
    assert _fraction("5") == 5 and _fraction("-1/2") == Fraction(-1, 2)


# ----------------------------------------------------------------------------------------------------
# Generated inputs (hypothesis): a Method or an rkarm error, nothing else

coefficient_text = st.one_of(
    st.fractions(max_denominator=50).map(str),
    st.decimals(allow_nan=True, allow_infinity=True, places=None).map(str),
    st.sampled_from(["nan", "inf", "1e400", "1e-400", "1e999999999", "1/0", "", "1//2", "１", " 1 ", "x"]),
    st.text(max_size=12),
)
toml_value = st.recursive(
    st.one_of(
        coefficient_text.map(lambda t: '"' + t.replace("\\", "\\\\").replace('"', '\\"') + '"'),
        st.integers(min_value=-(2**63), max_value=2**63 - 1).map(str),
        st.floats(allow_nan=True, allow_infinity=True).map(lambda x: repr(x).replace("inf", "inf").lower()),
        st.booleans().map(lambda b: str(b).lower()),
    ),
    lambda children: st.lists(children, max_size=5).map(lambda xs: "[" + ", ".join(xs) + "]"),
    max_leaves=20,
)
method_keys = st.sampled_from(
    ["name", "stages", "claimed_order", "source", "tolerance", "A", "b", "c", "family", "aliases", "title", "x"]
)


def _load(text: str) -> None:
    try:
        rkarm.Method.from_toml_text(text, origin="gen.toml", strict=False)
    except RkarmError as e:
        assert str(e).startswith("gen.toml"), str(e)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(method_keys, toml_value, max_size=10))
def test_generated_tables_give_a_method_or_an_rkarm_error(table: dict[str, str]) -> None:
    _load("\n".join(f"{k} = {v}" for k, v in table.items()))


@settings(max_examples=150, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("[]{}=\"',.#\n 01/2eE-+abcnAbsx\\")), max_size=200))
def test_generated_text_gives_a_method_or_an_rkarm_error(text: str) -> None:
    _load(text)


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=1, max_value=5).flatmap(lambda s: st.tuples(st.just(s), st.data())))
def test_rk_shaped_files_give_a_method_or_an_rkarm_error(case: tuple[int, st.DataObject]) -> None:
    s, data = case
    row = lambda n: "[" + ", ".join(data.draw(st.lists(toml_value, min_size=n, max_size=n))) + "]"  # noqa: E731
    text = (
        f'name = "g"\nsource = "h"\nstages = {s}\nclaimed_order = {data.draw(st.integers(0, 16))}\n'
        f"b = {row(s)}\nc = {row(s)}\nA = [{', '.join(row(i) for i in range(s))}]\n"
    )
    if data.draw(st.booleans()):
        text += f"tolerance = {data.draw(toml_value)}\n"
    _load(text)


array_entry = st.one_of(
    st.fractions(max_denominator=20),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    coefficient_text,
    st.none(),
    st.booleans(),
    st.lists(st.integers(), max_size=2),
)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(1, 4).flatmap(
        lambda s: st.tuples(
            st.lists(st.lists(array_entry, min_size=0, max_size=s + 1), min_size=s - 1, max_size=s + 1),
            st.lists(array_entry, min_size=s, max_size=s),
            st.one_of(st.none(), st.lists(array_entry, min_size=0, max_size=s + 1)),
            st.one_of(st.integers(-2, 16), st.floats(), st.text(max_size=2)),
        )
    )
)
def test_generated_arrays_give_a_method_or_an_rkarm_error(case: tuple) -> None:
    A, b, c, order = case
    try:
        rkarm.Method.from_arrays(A=A, b=b, c=c, name="g", claimed_order=order, strict=False)
    except RkarmError as e:
        assert str(e).startswith("<arrays>"), str(e)


# ----------------------------------------------------------------------------------------------------
# The fuzz command, small: no crash, panic, hang or death


def _fuzz(kinds: str, out_dir: Path, count: int = 500) -> str:
    r = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "fuzz" / "fuzz_loaders.py"), "--count", str(count), "--workers", "2",
         "--seed", "16", "--kinds", kinds, "--timeout", "10", "--out", str(out_dir)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert "Traceback" not in r.stderr, r.stderr
    return r.stdout


def _row(summary: str, loader: str) -> dict[str, int]:
    head = summary.splitlines()[0].split()[1:]
    for line in summary.splitlines():
        if line.startswith(loader + " ") or line.split("  ")[0] == loader:
            values = line[len(loader) :].split()
            return dict(zip(head, map(int, values), strict=True))
    raise AssertionError(f"no row {loader!r} in\n{summary}")


def test_the_fuzz_of_method_files_finds_no_crash_panic_or_hang(tmp_path: Path) -> None:
    out = _fuzz("method", tmp_path)
    row = _row(out, "all")
    assert row["total"] == 500, out
    assert row["crash"] == row["panic"] == row["hang"] == row["died"] == 0, out
    assert row["accepted"] > 0 and row["rejected"] > 0, out  # the generator makes both


def test_the_fuzz_of_scenario_files_finds_no_crash_panic_or_hang(tmp_path: Path) -> None:
    # the scenario loader belongs to the scenarios work of issue 16; this holds once its fixes are in
    out = _fuzz("scenario", tmp_path)
    row = _row(out, "all")
    assert row["total"] == 500, out
    assert row["crash"] == row["panic"] == row["hang"] == row["died"] == 0, out
