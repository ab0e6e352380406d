"""Refactors keep the numbers (issue 17): the public API's results on a fixed set of problems, recomputed
and compared with tests/data/fingerprint.json (what is in it: tests/fingerprint/record.py).

Floats agree to 1e-12 relative: |new - old| <= 1e-12 max(|new|, |old|, scale, 1e-300), where scale is
given for the few keys that are differences of nearly equal numbers (the data file's "scale" section) and
1e-300 is the floor that lets a recorded 0.0 stay 0.0 up to denormals; adaptive runs agree to 1e-8 and
the limiting formulas with a difference quotient for y'' to 1e-9 (LOOSER: why). NaN must stay NaN,
infinities stay. Integers (evaluations, steps, accepted and rejected steps, statuses, event counts, orders) and
exact strings (stability polynomials, exception classes) agree exactly.

A deliberate change of the numbers (a new method, a scenario, a corrected formula) is re-recorded with
``python tests/fingerprint/record.py --write``, in a commit of its own that says why.

``RKARM_FINGERPRINT_FULL=1`` also recomputes the slow keys (the stability intervals of DOP853 and Vern9,
Vern9's error constant: tens of seconds more).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
from pathlib import Path
from typing import Any

import pytest

import rkarm

RECORD = Path(__file__).resolve().parent / "fingerprint" / "record.py"
RTOL = 1e-12
ADAPTIVE_RTOL = 1e-8
QUOTIENT_RTOL = 1e-9
FLOOR = 1e-300
#: Looser tolerances, by key prefix, where round-off is amplified by the computation itself (measured:
#: relative perturbations of 3e-16 .. 1e-14 of the initial state move these keys by up to the figure
#: given, and every other float by less than 1e-12): an adaptive run's step sizes follow its error
#: estimates, which are partly round-off; a difference quotient for y'' divides round-off by d ~ 1e-8.
LOOSER = {"adaptive": ADAPTIVE_RTOL, "fixed-quotient/": QUOTIENT_RTOL}
REWRITE = (
    "run `python tests/fingerprint/record.py --write` and commit tests/data/fingerprint.json in a separate "
    "commit whose message gives the reason"
)


def _load_record() -> Any:
    spec = importlib.util.spec_from_file_location("fingerprint_record", RECORD)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


record = _load_record()


@pytest.fixture(scope="module")
def recorded() -> dict[str, Any]:
    if not record.DATA.exists():
        pytest.fail(f"{record.DATA} is missing: {REWRITE}")
    data: dict[str, Any] = json.loads(record.DATA.read_text())
    assert data["format"] == record.FORMAT, f"the data file has format {data['format']}: {REWRITE}"
    return data


@pytest.fixture(scope="module")
def current() -> dict[str, Any]:
    fp: dict[str, Any] = record.fingerprint(full=os.environ.get("RKARM_FINGERPRINT_FULL") == "1")
    return fp


def _leaves(key: str, value: Any) -> dict[str, Any]:
    """A nested list as key[i][j] -> leaf; a scalar as key -> value."""
    if isinstance(value, list):
        out: dict[str, Any] = {f"{key}[len]": len(value)}
        for i, v in enumerate(value):
            out.update(_leaves(f"{key}[{i}]", v))
        return out
    return {key: value}


def _rtol(key: str) -> float:
    return next((rtol for prefix, rtol in LOOSER.items() if key.startswith(prefix)), RTOL)


def _float_moved(old: str, new: str, scale: float, rtol: float) -> str | None:
    a, b = float(old), float(new)
    if math.isnan(a) or math.isnan(b):
        return None if math.isnan(a) and math.isnan(b) else f"{old} -> {new}"
    if math.isinf(a) or math.isinf(b):
        return None if a == b else f"{old} -> {new}"
    size = max(abs(a), abs(b), scale, FLOOR)
    if abs(a - b) <= rtol * size:
        return None
    return f"{old} -> {new} (relative change {abs(a - b) / size:.2e})"


def differences(recorded: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """Every key that moved, was added or disappeared, one line each."""
    skipped = set(recorded["slow"]) - {k for s in ("float", "int", "exact") for k in current[s]}
    lines = []
    for section in ("float", "int", "exact"):
        old, new = recorded[section], current[section]
        for key in sorted(set(old) | set(new)):
            if key not in new:
                if key.removesuffix("/raises") not in skipped:
                    lines.append(f"{section} {key}: recorded but not computed any more")
                continue
            if key not in old:
                lines.append(f"{section} {key}: computed but not recorded")
                continue
            scale = float(recorded["scale"].get(key, 0.0))
            lo, ln = _leaves(key, old[key]), _leaves(key, new[key])
            for leaf in sorted(set(lo) | set(ln)):
                if leaf not in lo or leaf not in ln:
                    lines.append(f"{section} {leaf}: shape changed")
                elif section == "float" and not leaf.endswith("[len]"):
                    moved = _float_moved(lo[leaf], ln[leaf], scale, _rtol(key))
                    if moved:
                        lines.append(f"float {leaf}: {moved}")
                elif lo[leaf] != ln[leaf]:
                    lines.append(f"{section} {leaf}: {lo[leaf]!r} -> {ln[leaf]!r}")
    return lines


def _covered(data: dict[str, Any], prefix: str) -> set[str]:
    keys = {k for s in ("float", "int", "exact") for k in data[s]}
    return {k[len(prefix) :].split("/")[0] for k in keys if k.startswith(prefix)}


def test_data_file_covers_every_method_and_scenario(recorded: dict[str, Any]) -> None:
    names = rkarm.methods()
    limiting = [m for m in names if rkarm.method(m).family == "limiting"]
    expected = {
        "fixed/kepler/": [m for m in names if m not in limiting],
        "fixed-quotient/kepler-central/": limiting,
        "fixed-quotient/kepler-forward/": limiting,
        "fixed/riccati/": names,
        "fixed/chain2/": names,
        "adaptive/kepler/": names,
        "adaptive/riccati/": names,
        "analysis/": names,
        "scenario/": rkarm.scenarios.names(),
    }
    missing = [f"{prefix}{x}" for prefix, xs in expected.items() for x in xs if x not in _covered(recorded, prefix)]
    assert not missing, f"no fingerprint for {', '.join(missing)}: {REWRITE}"


def test_fingerprint_is_unchanged(recorded: dict[str, Any], current: dict[str, Any]) -> None:
    lines = differences(recorded, current)
    if lines:
        shown = "\n".join(lines[:300]) + (f"\n... and {len(lines) - 300} more" if len(lines) > 300 else "")
        pytest.fail(f"{len(lines)} fingerprint values moved:\n{shown}\nIf the change is intended, {REWRITE}.")


def test_comparison_reports_every_moved_key(recorded: dict[str, Any]) -> None:
    """The comparison itself: a float beyond 1e-12, a count, an exact string and a missing key are all
    reported; a float within 1e-12 and a value within its scale are not."""
    changed = json.loads(json.dumps(recorded))
    y = changed["float"]["fixed/kepler/RK4/y_final"]
    y[0] = repr(float(y[0]) * (1 + 1e-10))
    y[1] = repr(float(y[1]) * (1 + 1e-13))
    changed["int"]["adaptive/kepler/DOPRI5/nfev"] += 1
    changed["exact"]["analysis/RK4/stability_polynomial"][4] = "1/25"
    del changed["float"]["models/chain2/bias"]
    sse = "scenario/baccouch2024-6.1/metrics/steady_state_error"
    changed["float"][sse][0] = repr(float(changed["float"][sse][0]) + 1e-14)  # within 1e-12 rad
    lines = differences(recorded, changed)
    assert len(lines) == 4, lines
    assert lines[0].startswith("float fixed/kepler/RK4/y_final[0]: ")
    assert 1e-11 < float(lines[0].split("relative change ")[1].rstrip(")")) < 1e-10  # on the state's scale
    assert lines[1] == "float models/chain2/bias: recorded but not computed any more"
    assert lines[2].startswith("int adaptive/kepler/DOPRI5/nfev: ")
    assert lines[3] == "exact analysis/RK4/stability_polynomial[4]: '1/24' -> '1/25'"
