"""The command line, the docstring examples, and the panic guard."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rkarm
from rkarm import _core
from rkarm.errors import InternalError


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rkarm.cli", *args], capture_output=True, text=True, timeout=120, check=False
    )


def test_help_lists_the_commands() -> None:
    out = run("--help")
    assert out.returncode == 0
    for command in ("methods", "demo"):
        assert command in out.stdout


def test_methods_json_reports_computed_orders() -> None:
    out = run("methods", "--json")
    assert out.returncode == 0, out.stderr
    rows = {r["name"]: r for r in json.loads(out.stdout)}
    assert set(rows) == set(rkarm.methods())
    assert rows["RK6"]["order"] == 6 and rows["DOP853"]["embedded_order"] == 5
    assert all(r["order"] == r["claimed_order"] for r in rows.values() if r["family"] == "explicit")
    assert rows["RKCeM"]["family"] == "nonlinear-mean" and rows["RKCeM"]["order"] == 2


def test_methods_table_and_compare_run() -> None:
    out = run("methods")
    assert out.returncode == 0 and "RK-Butcher" in out.stdout
    compare = run("compare")
    assert compare.returncode == 0, compare.stderr
    assert "RK6" in compare.stdout and "observed order" in compare.stdout


def test_demo_writes_everything_and_says_where(tmp_path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "rkarm.cli", "demo", "--out", str(tmp_path / "d")],
        capture_output=True, text=True, timeout=300, check=False, cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    files = {p.name for p in (tmp_path / "d").iterdir()}
    assert {"trajectory.csv", "metrics.md", "summary.txt", "joints.png", "poses.png", "motion.gif"} <= files
    assert {f"joint_{i}.png" for i in range(1, 7)} <= files
    assert str(tmp_path / "d") in out.stdout.replace("\n", "")
    assert "2.365e-06" in out.stdout  # max |e(30)|, also found by tests/reference/paper_pid.py (2.4e-6)


def test_run_a_scenario_file_with_overrides_and_errors(tmp_path) -> None:
    import rkarm

    src = (rkarm.scenarios.HERE / "baccouch2024-6.1.toml").read_text().replace("[0.0, 30.0]", "[0.0, 2.0]")
    (tmp_path / "s.toml").write_text(src)
    out = run("run", str(tmp_path / "s.toml"), "--h", "0.005", "--out", str(tmp_path / "o"), "--no-figures")
    assert out.returncode == 0, out.stderr
    data = np.genfromtxt(tmp_path / "o" / "trajectory.csv", delimiter=",", names=True)
    assert data["t"][-1] == 2.0 and data.size == 401
    bad = tmp_path / "bad.toml"
    bad.write_text(src.replace("[controller]", "[controller]\nkq = 1"))
    out = run("run", str(bad), "--out", str(tmp_path / "b"))
    said = out.stdout.replace("\n", "")
    assert out.returncode == 2 and "unknown key 'controller.kq'" in said and str(bad) in said
    red = run("run", "reduced-arm", "--out", str(tmp_path / "r"))
    assert red.returncode == 0, red.stderr
    data = np.genfromtxt(tmp_path / "r" / "trajectory.csv", delimiter=",", names=True)
    assert np.max(np.abs(data["error1"])) < 1e-8  # RK4 at h = 0.01 against the closed form


def test_demo_orders_are_those_of_the_methods() -> None:
    from rkarm.demo import run as demo_run

    orders = {r["method"]: r["observed_order"] for r in demo_run()}
    assert abs(orders["RKAM"] - 4) < 0.3
    # RK-Butcher and RK6 reach round-off at the finest step; still clearly above 4.5
    assert orders["RK-Butcher"] > 4.5 and orders["RK6"] > 5.5
    assert 1.6 < orders["RKCeM"] < 2.4  # second order on a system (docs/nonlinear-means.md)


@pytest.mark.parametrize(
    "name",
    [
        "rkarm.methods",
        "rkarm.ivp",
        "rkarm.solver",
        "rkarm.systems",
        "rkarm.events",
        "rkarm.identify",
        "rkarm.batch",
        "rkarm.compiled",
        "rkarm.ensemble",
        "rkarm.scenarios",
        "rkarm.control",
        "rkarm.models.tree",
    ],
)
def test_docstring_examples_run(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0 and result.attempted > 0


def test_a_rust_panic_arrives_as_an_internal_error() -> None:
    with pytest.raises(InternalError, match="deliberate panic"):
        _core.panic_for_testing()


def test_readme_examples_run(repo, tmp_path, monkeypatch) -> None:
    import re

    monkeypatch.chdir(tmp_path)  # the examples may write files
    blocks = re.findall(r"```python\n(.*?)```", (repo / "README.md").read_text(), re.S)
    assert len(blocks) >= 2
    for i, block in enumerate(blocks):
        exec(compile(block, f"README.md block {i}", "exec"), {})


DOC_FILES = sorted((Path(__file__).resolve().parents[1] / "docs").glob("*.md"))


@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: p.stem)
def test_python_examples_in_the_docs_run(path, tmp_path, monkeypatch) -> None:
    """Every ```python block of the docs runs as written, each in a fresh namespace (files it writes go
    to a temporary directory)."""
    import re

    monkeypatch.chdir(tmp_path)
    for i, block in enumerate(re.findall(r"```python\n(.*?)```", path.read_text(), re.S)):
        exec(compile(block, f"{path.name} block {i}", "exec"), {})


def test_control_docs_tables_are_what_their_script_prints(repo, capsys) -> None:  # type: ignore[no-untyped-def]
    """docs/control.md's sliding-mode table and sampled-and-held gaps, recomputed by the script that the
    page names (simulations of this build, not stored numbers)."""
    spec = importlib.util.spec_from_file_location("control_tables", repo / "docs" / "scripts" / "control_tables.py")
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    module.main()
    printed = capsys.readouterr().out.splitlines()
    doc = (repo / "docs" / "control.md").read_text()
    rows = [line for line in printed if line.startswith("| ") and "---" not in line]
    assert len(rows) == 4 and all(row in doc for row in rows), rows
    gaps = printed[-1].split(": ", 1)[1]
    assert f"is {gaps} for periods" in doc, gaps
