"""The existence certificates of docs/limiting-formulas.md (issue 20): docs/scripts/limiting_existence.py
generates the order conditions of the class (4.1) on its own (rooted trees and elementary weights in SymPy, no
rkarm) and decides them with Singular's slimgb over Q.

Checked here: the generator against rkarm's own order conditions on the shipped formulas (two independent
implementations must agree on which conditions hold, condition by condition count); Singular's verdict on cases
whose answer is known (formulas that exist: a basis other than {1}); and the certificate itself: no formula
with 5 evaluations of f and one y'' has order 6. Singular comes from Debian (installed by the fixture where
missing, as the HTML tests install Chromium).
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from types import ModuleType

import pytest

import rkarm
from conftest import REPO, debian_tool
from rkarm.analysis import order_conditions

SCRIPT = REPO / "docs" / "scripts" / "limiting_existence.py"


def _script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("limiting_existence", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["limiting_existence"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def singular() -> str:
    return debian_tool("singular", lambda: shutil.which("Singular"), "the existence certificates")


def _run(*args: str) -> str:
    proc = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.parametrize(("file", "m", "p"), [("lf5", 4, 5), ("lf6-7", 6, 6), ("lf7", 7, 7)])
def test_generator_agrees_with_rkarms_order_conditions(file: str, m: int, p: int) -> None:
    """The script's conditions hold exactly at each shipped formula's coefficients through its order, and at
    the next order they fail for as many trees as rkarm's order conditions (rkarm.analysis) say."""
    L = _script()
    path = REPO / "methods" / "limiting" / f"{file}.toml"
    assert L.check(path, m, p) == 0
    method = rkarm.Method.from_toml(path)
    rkarm_failing = sum(not c.satisfied for c in order_conditions(method, p + 1))
    assert rkarm_failing > 0
    assert L.check(path, m, p + 1) == rkarm_failing
    assert len(L.conditions(m, p)[0]) == (17, 37, 85)[(5, 6, 7).index(p)]


@pytest.mark.parametrize(("m", "p", "dim"), [(2, 3, 1), (3, 4, 2)])
def test_singular_finds_the_formulas_that_exist(singular: str, m: int, p: int, dim: int) -> None:
    """Controls: 2 f + y'' of order 3 (Goeken and Johnson's method is one) and 3 f + y'' of order 4 exist; the
    verdict is a basis other than {1}, with solution sets of dimension 1 and 2."""
    out = _run(str(m), str(p))
    assert re.search(rf"slimgb over Q \(\S+ s\): NOT_UNIT: a basis of \d+ polynomials, dimension {dim}$", out, re.M), (
        out
    )


def test_no_five_evaluation_formula_of_order_six(singular: str) -> None:
    """The certificate: the 37 conditions of 5 f + y'' through order 6 generate the unit ideal over Q."""
    out = _run("5", "6")
    assert "37 conditions in 20 unknowns" in out
    assert re.search(r"slimgb over Q \(\S+ s\): UNIT$", out, re.M) and "no such formula exists" in out, out
