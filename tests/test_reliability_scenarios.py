"""Issue 16, scenarios, sweeps, batches, controllers and the command line: every bad input gets an
rkarm.errors exception (or, on the command line, one line and a non-zero exit) that names what is wrong
and what to change; the tables the command line prints fit 80 columns without cutting names.

docs/reliability.md, section "Scenarios, sweeps, batches and the command line", lists the classes."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rkarm
from rkarm import cli
from rkarm.control import PID, ComputedTorque, Quintic, SlidingMode
from rkarm.errors import InvalidArgumentError, RkarmError, ShapeError
from rkarm.scenarios import ReducedArmScenario, Scenario, ScenarioError
from rkarm.sweep import MAX_RUNS, Sweep, SweepError, load_sweep, sweep_from_dict

GOOD_TEXT = (rkarm.scenarios.HERE / "two-link-computed-torque.toml").read_text()
GOOD = tomllib.loads(GOOD_TEXT)
SWEEP_TEXT = (rkarm.sweep.HERE / "example-gains.toml").read_text()
SWEEP = tomllib.loads(SWEEP_TEXT)


def _write(tmp_path: Path, text: str, name: str = "bad.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


# --- 1. scenario files: found at load, the file, the key, its line ----------------------------------------


def _line(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.mark.parametrize(
    ("old", "new", "key", "says"),
    [
        ("kp = [100.0, 100.0]", 'kp = "high"', "controller.kp", "must be a number or a list"),
        ("kp = [100.0, 100.0]", "kp = [100.0]", "controller.kp", "has 1 entries; the arm has 2 links"),
        ("kp = [100.0, 100.0]", "kp = [nan, 100.0]", "controller.kp", "entries must be finite"),
        ("masses = [1.0, 1.0]", "masses = [0.0, 1.0]", "arm.masses", "finite and > 0"),
        ("masses = [1.0, 1.0]", "masses = [-1.0, 1.0]", "arm.masses", "finite and > 0"),
        ("masses = [1.0, 1.0]", "masses = [nan, 1.0]", "arm.masses", "finite and > 0"),
        ("lengths = [1.0, 1.0]", "lengths = [1.0, 0.0]", "arm.lengths", "finite and > 0"),
        ("gravity = 9.81", "gravity = inf", "arm.gravity", "finite number"),
        ("t_span = [0.0, 10.0]", "t_span = [0.0, inf]", "simulation.t_span", "finite, with t1 > t0"),
        ("t_span = [0.0, 10.0]", "t_span = [10.0, 0.0]", "simulation.t_span", "t1 > t0"),
        ("t_span = [0.0, 10.0]", "t_span = [nan, 10.0]", "simulation.t_span", "t1 > t0"),
        ("h = 0.001", "h = 0.0", "simulation.h", "> 0"),
        ("h = 0.001", "h = -0.1", "simulation.h", "> 0"),
        ("h = 0.001", "h = nan", "simulation.h", "> 0"),
        ("h = 0.001", 'h = "small"', "simulation.h", "must be a number"),
        ('method = "RK4"', 'method = "RK44"', "simulation.method", "unknown method 'RK44'"),
        ('law = "computed-torque"', 'law = "fuzzy"', "controller.law", "must be one of"),
        ("duration = 2.0", "duration = -2.0", "target.duration", "> 0"),
        ("dtheta = [0.0, 0.0]", "dtheta = [inf, 0.0]", "initial.dtheta", "entries must be finite"),
        ("theta = [0.7853981633974483", "theta = [nan", "target.theta", "entries must be finite"),
        ("h = 0.001", "h = 0.001\nhh = 2", "simulation.hh", "the keys of this table are: atol, h, method"),
        ("kd = [20.0, 20.0]", "kd = [20.0, 20.0]\ntorque_limit = 0.0", "controller.torque_limit", "> 0"),
        ("kd = [20.0, 20.0]", "kd = [20.0, 20.0]\nperiod = nan", "controller.period", "> 0"),
        ("h = 0.001", "output_step = 1e-300", "simulation.output_step", "give a larger output step"),
    ],
)
def test_a_bad_scenario_is_refused_at_load_with_file_key_and_line(tmp_path, old, new, key, says) -> None:
    assert old in GOOD_TEXT
    text = GOOD_TEXT.replace(old, new, 1)
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=re.escape(says)) as info:
        rkarm.load_scenario(p)
    message = str(info.value)
    assert f"'{key}'" in message
    line = _line(text, new.split("\n")[-1])
    assert message.startswith(f"{p}:{line}: "), message


def test_a_toml_syntax_error_names_its_line(tmp_path) -> None:
    text = GOOD_TEXT.replace("h = 0.001", "h = = 0.001")
    p = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=rf"^{re.escape(str(p))}:{_line(text, 'h = =')}: not valid TOML"):
        rkarm.load_scenario(p)


@pytest.mark.parametrize(
    ("content", "says"),
    [
        (b'name = "\xff\xfe"\n', r"bad\.toml:1: not UTF-8 .*save the file as UTF-8"),
        (b"x = 1\n" + b"a = " + b"[" * 100_000 + b"]" * 100_000 + b"\n", r"nested too deeply"),
        (b"", r"missing key 'name'"),
    ],
)
def test_unreadable_scenario_files_are_scenario_errors(tmp_path, content, says) -> None:
    p = tmp_path / "bad.toml"
    p.write_bytes(content)
    with pytest.raises(ScenarioError, match=says):
        rkarm.load_scenario(p)


def test_directories_missing_files_and_wrong_types(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="is a directory; give a scenario file"):
        rkarm.load_scenario(tmp_path)
    with pytest.raises(ScenarioError, match="no such file; check the path"):
        rkarm.load_scenario(tmp_path / "absent.toml")
    with pytest.raises(ScenarioError, match="the shipped ones are"):
        rkarm.load_scenario("absent")
    with pytest.raises(ScenarioError, match="expected a file path, a shipped scenario name or a dict"):
        rkarm.load_scenario(3)  # type: ignore[arg-type]


def test_a_dict_is_loaded_as_a_file_is_and_simulate_says_to_load_it() -> None:
    sc = rkarm.load_scenario(GOOD)
    assert isinstance(sc, Scenario) and sc.controller.law == "computed-torque"
    bad = {**GOOD, "arm": {**GOOD["arm"], "masses": [1.0, -1.0]}}
    with pytest.raises(ScenarioError, match=r"<scenario dict>: key 'arm\.masses': entry 1 is -1\.0"):
        rkarm.load_scenario(bad)
    with pytest.raises(InvalidArgumentError, match=r"rkarm\.load_scenario"):
        rkarm.simulate(GOOD)  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match=r"arm\.masses"):
        Scenario(bad)  # built by hand: validated too
    with pytest.raises(ScenarioError, match="kind"):
        ReducedArmScenario(GOOD)


def test_overrides_are_checked_like_files() -> None:
    sc = rkarm.load_scenario(GOOD)
    with pytest.raises(ScenarioError, match=r"arm\.lengths"):
        sc.with_overrides({"arm.lengths": [1.0, float("nan")]})
    with pytest.raises(ScenarioError, match="is a value, not a table"):
        sc.with_overrides({"simulation.h.x": 1.0})
    with pytest.raises(ScenarioError, match="dotted scenario key"):
        sc.with_overrides({"controller..kp": 1.0})
    with pytest.raises(ScenarioError, match="expected a dict"):
        sc.with_overrides([("controller.kp", 1.0)])  # type: ignore[arg-type]


def test_run_scenario_takes_only_scenarios(tmp_path) -> None:
    from rkarm.runner import run_scenario

    with pytest.raises(InvalidArgumentError, match="expected a scenario"):
        run_scenario(GOOD, tmp_path)  # type: ignore[arg-type]


def test_a_scenario_that_loads_builds_its_arm_and_controller() -> None:
    """What load accepts the core accepts: every shipped scenario builds its core loop."""
    for name in rkarm.scenarios.names():
        sc = rkarm.load_scenario(name)
        if isinstance(sc, Scenario):
            sc.controller._core_loop(sc.chain, sc.theta0)


# --- controllers built in Python ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "error", "says"),
    [
        (lambda: PID(target=(0, 0), kp="high", kd=1), InvalidArgumentError, "kp must be a number or a sequence"),
        (lambda: PID(target=(0, 0), kp=["1", 2], kd=1), InvalidArgumentError, "kp must be a number"),
        (lambda: PID(target=(0, 0), kp=(1, 2, 3), kd=1), ShapeError, "kp: expected 2 entries"),
        (lambda: PID(target=(0, 0), kp=[[1, 2]], kd=1), ShapeError, "shape (1, 2)"),
        (lambda: PID(target=(0, 0), kp=1, kd=float("nan")), InvalidArgumentError, "kd must be finite"),
        (lambda: PID(target="ab", kp=1, kd=1), InvalidArgumentError, "target must be"),
        (lambda: PID(target=(0, 0), kp=1, kd=1, period=0), InvalidArgumentError, "period"),
        (lambda: PID(target=(0, 0), kp=1, kd=1, torque_limit=-1), InvalidArgumentError, "torque_limit must be > 0"),
        (lambda: PID(target=(0, 0), kp=1, kd=1, path=2.0), InvalidArgumentError, "Quintic"),
        (lambda: PID(target=(0, 0), kp=1, kd=1, model="arm"), InvalidArgumentError, "PlanarChain"),
        (lambda: Quintic(duration=0.0), InvalidArgumentError, "duration must be a finite number > 0"),
        (lambda: Quintic(duration="2"), InvalidArgumentError, "duration"),
        (lambda: SlidingMode(target=(0, 0), phi=(-1, 0)), InvalidArgumentError, "phi must be >= 0"),
        (lambda: SlidingMode(target=(0, 0), lam="x"), InvalidArgumentError, "lam must be"),
        (lambda: ComputedTorque(target=(0, 0), kp=True, kd=1), InvalidArgumentError, "kp must be"),
    ],
)
def test_controllers_check_their_arguments_when_built(build, error, says) -> None:
    with pytest.raises(error, match=re.escape(says)):
        build()


def test_good_controllers_are_unchanged() -> None:
    pid = PID(target=(0.5, 0.0), kp=(30, 20), kd=np.array([5.0, 4.0]), torque_limit=float("inf"))
    assert pid.kp == (30, 20)
    SlidingMode(target=(0.0,), phi=0.0)


# --- 2. sweeps and batches ---------------------------------------------------------------------------------


def _sweep(**changes: Any) -> dict[str, Any]:
    data = json.loads(json.dumps(SWEEP))
    data.update(changes)
    return data


def test_a_sweep_value_nan_is_refused(tmp_path) -> None:
    data = _sweep(parameter=[{"key": "controller.kp", "values": [20.0, math.nan], "broadcast": True}])
    with pytest.raises(SweepError, match=r"the value nan is invalid: .*controller\.kp"):
        sweep_from_dict(data, where="s.toml")
    text = SWEEP_TEXT.replace("[record]", "[record]\nt_eval = [0.0, nan]")
    with pytest.raises(SweepError, match=r"record\.t_eval"):
        load_sweep(_write(tmp_path, text, "s.toml"))


def test_a_sweep_above_the_cap_is_refused_at_once_and_max_runs_overrides() -> None:
    huge = {"start": 1.0, "stop": 2.0, "num": 1_000_000}
    data = _sweep(parameter=[{"key": "controller.kp", "grid": huge, "broadcast": True},
                             {"key": "controller.kd", "grid": huge, "broadcast": True}])  # fmt: skip
    with pytest.raises(SweepError, match=r"1000000000000 runs \(1000000 x 1000000\), more than max_runs = 1000000"):
        sweep_from_dict(data, where="s.toml")
    assert MAX_RUNS == 1_000_000
    with pytest.raises(SweepError, match=r"has 25 runs \(5 x 5\), more than max_runs = 10.*max_runs = 25"):
        sweep_from_dict(_sweep(max_runs=10), where="s.toml")
    assert sweep_from_dict(_sweep(max_runs=25), where="s.toml").n_runs == 25
    with pytest.raises(SweepError, match="max_runs"):
        sweep_from_dict(_sweep(max_runs="many"), where="s.toml")
    one = _sweep(parameter=[{"key": "controller.kp", "grid": {**huge, "num": 10**12}, "broadcast": True}])
    with pytest.raises(SweepError, match="1000000000000"):
        sweep_from_dict(one, where="s.toml")


def test_unreadable_sweep_files(tmp_path) -> None:
    with pytest.raises(SweepError, match="is a directory"):
        load_sweep(tmp_path)
    with pytest.raises(SweepError, match="no such sweep file"):
        load_sweep(tmp_path / "absent.toml")
    (tmp_path / "b.toml").write_bytes(b"name = '\xff'\n")
    with pytest.raises(SweepError, match=r"b\.toml:1: not UTF-8"):
        load_sweep(tmp_path / "b.toml")
    with pytest.raises(SweepError, match=r"s\.toml:\d+: not valid TOML"):
        load_sweep(_write(tmp_path, SWEEP_TEXT.replace("top = 5", "top = = 5"), "s.toml"))
    with pytest.raises(SweepError, match=r"grid\.num' must be an integer"):
        load_sweep(_write(tmp_path, SWEEP_TEXT.replace("num = 5 }", 'num = "six" }', 1), "s.toml"))


SHORT = rkarm.load_scenario("two-link-computed-torque").with_overrides({"simulation.t_span": [0.0, 0.05]})


@pytest.mark.parametrize("threads", [-1, 0, "two", 1.5, True])
def test_batch_threads_must_be_a_positive_integer(threads) -> None:
    with pytest.raises(InvalidArgumentError, match="threads: expected an integer >= 1, or None"):
        rkarm.simulate_batch(SHORT, {"controller.kp": [10.0]}, threads=threads)


@pytest.mark.parametrize(
    ("overrides", "says"),
    [
        ({"controller.kp": 5.0}, r"overrides\['controller.kp'\]: expected a list of values"),
        ("controller.kp", "overrides: expected"),
        ([1, 2], r"overrides\[0\]: expected a dict"),
        ({"": [1.0]}, "not a dotted scenario key"),
        ([{"controller.kq": 1.0}], r"overrides of run 0 .*unknown key 'controller.kq'"),
        ([{"controller.kp": 1.0}, {"arm.masses": [1.0, -1.0]}], r"overrides of run 1 .*arm\.masses"),
        ({"controller.kp": ["x"]}, "must be a number or a list"),
    ],
)
def test_batch_overrides_are_checked_and_name_the_run(overrides, says) -> None:
    with pytest.raises(RkarmError, match=says):
        rkarm.simulate_batch(SHORT, overrides)


def test_batch_base_must_be_a_scenario() -> None:
    with pytest.raises(InvalidArgumentError, match="base: expected a Scenario"):
        rkarm.simulate_batch(GOOD, {"controller.kp": [1.0]})  # type: ignore[arg-type]


# --- 3. the command line: one line, an exit code, no traceback --------------------------------------------


def run_cli(*args: str, cwd: Path | None = None, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rkarm.cli", *args],
        capture_output=True, text=True, timeout=300, check=False, cwd=cwd,
        env={**os.environ, "COLUMNS": "80", **env},
    )  # fmt: skip


def _one_error_line(out: subprocess.CompletedProcess[str], code: int, *says: str) -> str:
    assert out.returncode == code, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stdout + out.stderr
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert len(lines) == 1, lines
    for s in says:
        assert s in lines[0], lines[0]
    return lines[0]


def test_cli_bad_files_are_one_line(tmp_path) -> None:
    (tmp_path / "nb.toml").write_bytes(b"name = '\xff'\n")
    (tmp_path / "deep.toml").write_text("a = " + "[" * 100_000 + "]" * 100_000)
    bad = _write(tmp_path, GOOD_TEXT.replace("h = 0.001", "h = nan"))
    for command in ("run", "sweep"):
        _one_error_line(run_cli(command, str(tmp_path / "nb.toml")), 2, "not UTF-8")
        _one_error_line(run_cli(command, str(tmp_path / "deep.toml")), 2, "nested too deeply")
        _one_error_line(run_cli(command, str(tmp_path)), 2, "is a directory")
        _one_error_line(run_cli(command, str(tmp_path / "absent.toml")), 2, "no such")
    _one_error_line(run_cli("run", str(bad)), 2, f"{bad}:{_line(GOOD_TEXT, 'h = 0.001')}:", "simulation.h")
    _one_error_line(run_cli("order", str(tmp_path / "absent.toml")), 2, "absent.toml")
    _one_error_line(run_cli("stability", "RK99"), 2, "unknown method 'RK99'")


def test_cli_out_and_plot_are_checked_before_the_work(tmp_path) -> None:
    occupied = tmp_path / "occupied"
    occupied.write_text("a file")
    _one_error_line(run_cli("run", "reduced-arm", "--out", str(occupied)), 2, "--out", "is a file")
    _one_error_line(run_cli("demo", "--out", str(occupied / "sub")), 2, "--out")
    if os.geteuid() != 0:  # root may write anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        _one_error_line(run_cli("run", "reduced-arm", "--out", str(locked / "o")), 2, "--out")
    out = run_cli("stability", "RK4", "--plot", str(tmp_path / "x.xyz"))
    _one_error_line(out, 2, "--plot", ".xyz is not a figure format", ".png")
    assert not (tmp_path / "x.xyz").exists()
    _one_error_line(run_cli("stability", "RK4", "--plot", str(tmp_path / "no" / "x.png")), 2, "does not exist")


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("order", "RK4", "--max-order", "-1"), "--max-order: expected an integer >= 1, got -1"),
        (("order", "RK4", "--max-order", "two"), "--max-order"),
        (("run", "reduced-arm", "--h", "nan"), "--h: expected a finite number > 0"),
        (("sweep", "example-gains", "--workers", "0"), "--workers"),
        (("frobnicate",), "invalid choice"),
    ],
)
def test_cli_bad_arguments_are_one_line(args, says) -> None:
    _one_error_line(run_cli(*args), 2, says, "--help")


def test_cli_internal_errors_are_one_line_with_the_traceback_on_request(monkeypatch, capsys) -> None:
    def broken(args: Any, console: Any) -> int:
        raise ZeroDivisionError("deliberate")

    monkeypatch.setattr(cli, "_cmd_scenarios", broken)
    monkeypatch.delenv("RKARM_DEBUG", raising=False)
    assert cli.main(["scenarios"]) == 4
    out, err = capsys.readouterr()
    assert out.count("\n") == 1 and "internal error" in out and "RKARM_DEBUG=1" in out and not err
    monkeypatch.setenv("RKARM_DEBUG", "1")
    assert cli.main(["scenarios"]) == 4
    out, err = capsys.readouterr()
    assert "Traceback" in err and "ZeroDivisionError: deliberate" in err and "internal error" in out


def test_cli_os_errors_are_one_line(monkeypatch, capsys) -> None:
    def full(args: Any, console: Any) -> int:
        raise OSError(28, "No space left on device", "/tmp/x.csv")

    monkeypatch.setattr(cli, "_cmd_scenarios", full)
    assert cli.main(["scenarios"]) == 3
    out, _ = capsys.readouterr()
    assert out.strip() == (
        "rkarm: error: /tmp/x.csv: No space left on device; check the path, the permissions and the free space"
    )


def test_exit_codes_are_in_the_help() -> None:
    out = run_cli("--help")
    assert out.returncode == 0
    for code in cli.EXIT_CODES:
        assert re.search(rf"^\s+{code}\s", out.stdout, re.M), code
    assert "RKARM_DEBUG=1" in out.stdout


# --- 4. tables at 80 columns and in a pipe -----------------------------------------------------------------


def _fits(out: subprocess.CompletedProcess[str], width: int = 80) -> list[str]:
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    # a file's path is printed whole on its own line (to be copied), however long
    long = [line for line in lines if len(line.rstrip()) > width and " " in line.strip()]
    assert not long, long
    assert "…" not in out.stdout
    return lines


def test_scenario_names_are_never_cut_at_80_columns() -> None:
    lines = _fits(run_cli("scenarios"))
    firsts = {line.split()[0] for line in lines if line.strip()}
    assert set(rkarm.scenarios.names()) <= firsts


@pytest.mark.parametrize("width", ["80", "60"])
def test_method_names_are_never_cut(width) -> None:
    out = run_cli("methods", COLUMNS=width)
    lines = _fits(out, int(width))
    firsts = {line.split()[0] for line in lines if line.strip()}
    assert set(rkarm.methods()) <= firsts
    assert "left out at" in out.stdout  # and the user is told which columns are missing


@pytest.mark.parametrize(
    "args",
    [("order", "RK4"), ("order", "RK6"), ("stability", "RK4", "RK6", "DOPRI5"), ("compare",), ("methods", "--sources")],
)
def test_tables_fit_80_columns(args) -> None:
    _fits(run_cli(*args))


def test_run_and_sweep_tables_fit_80_columns(tmp_path) -> None:
    scenario = _write(tmp_path, GOOD_TEXT.replace("t_span = [0.0, 10.0]", "t_span = [0.0, 3.0]"), "s.toml")
    lines = _fits(run_cli("run", str(scenario), "--no-figures", "--out", str(tmp_path / "o")))
    assert any(line.split()[:1] == ["joint"] for line in lines)  # the metrics, as a table, not as Markdown
    assert not any(line.startswith("|") for line in lines)
    sweep = run_cli("sweep", "example-gains", "--out", str(tmp_path / "sw"))
    lines = _fits(sweep)
    assert any(line.split()[:2] == ["rank", "run"] for line in lines)
    assert not any(line.startswith("|") for line in lines)
    assert "| rank | run | controller.kp |" in (tmp_path / "sw" / "summary.md").read_text()  # the file: Markdown


# --- 5. generated documents: a scenario or an rkarm error, nothing else ----------------------------------


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise AssertionError(type(v))


def to_toml(data: dict[str, Any]) -> str:
    """A TOML document: top-level values first, then one [table] per table (inline tables below that)."""
    lines = [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {_toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, 0.5]),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
)
leaves = st.one_of(numbers, st.booleans(), st.text(max_size=8), st.sampled_from(["RK4", "pid", "quintic", "csv"]))
values = st.recursive(
    leaves,
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=4), inner, max_size=3),
    max_leaves=8,
)


def _paths(data: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for k, v in data.items():
        out.append((*prefix, k))
        if isinstance(v, dict):
            out += _paths(v, (*prefix, k))
    return out


@st.composite
def mutated(draw: Any, base: dict[str, Any]) -> dict[str, Any]:
    """``base`` with a few keys replaced by strange values, deleted, or added."""
    data = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(1, 4))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        node = data
        for p in path[:-1]:
            node = node[p]
        action = draw(st.sampled_from(["replace", "replace", "vector", "delete", "add"]))
        if action == "replace":
            node[path[-1]] = draw(values)
        elif action == "vector":
            node[path[-1]] = draw(st.lists(numbers, max_size=4))
        elif action == "delete":
            del node[path[-1]]
        else:
            node[draw(st.text(min_size=1, max_size=6))] = draw(values)
    return data


def _load_or_rkarm_error(text: str | bytes, tmp: Path) -> Any:
    p = tmp / "generated.toml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    try:
        return rkarm.load_scenario(p)
    except ScenarioError as exc:
        assert str(exc).startswith(str(p))
        return exc


SCENARIO_BASES = [GOOD, tomllib.loads((rkarm.scenarios.HERE / "reduced-arm.toml").read_text())]
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=st.sampled_from(SCENARIO_BASES).flatmap(mutated))
def test_generated_scenarios_load_or_raise_an_rkarm_error(tmp_path, data) -> None:
    result = _load_or_rkarm_error(to_toml(data), tmp_path)
    if isinstance(result, Scenario):  # found at load: what loads builds in the core
        result.controller._core_loop(result.chain, result.theta0)
        assert np.isfinite(result.initial_state).all()
        t0, t1 = result.t_span
        assert math.isfinite(t0) and math.isfinite(t1) and t1 > t0
    elif isinstance(result, ReducedArmScenario):
        assert np.isfinite(result.arm.y0).all()
    else:
        assert isinstance(result, ScenarioError)


@FUZZ
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=200), st.lists(st.sampled_from(
    ["[", "]", "[[a]]", "=", "a", "1", '"', "nan", "\n", "{", "}", ",", "arm.masses", "[arm]", "."]), max_size=60
).map("".join)))  # fmt: skip
def test_garbage_scenario_files_raise_scenario_errors(tmp_path, text) -> None:
    result = _load_or_rkarm_error(text, tmp_path)
    assert isinstance(result, ScenarioError | Scenario | ReducedArmScenario)


@settings(max_examples=80, deadline=None)
@given(data=mutated(SWEEP))
def test_generated_sweeps_load_or_raise_a_sweep_error(data) -> None:
    try:
        sweep = sweep_from_dict(data, where="generated.toml", root=rkarm.sweep.HERE)
    except SweepError as exc:
        assert str(exc).startswith("generated.toml")
        return
    assert isinstance(sweep, Sweep) and 1 <= sweep.n_runs <= MAX_RUNS
    sweep.base.with_overrides(sweep.overrides(sweep.n_runs - 1))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.one_of(st.text(max_size=200), st.binary(max_size=120)))
def test_garbage_sweep_files_raise_sweep_errors(tmp_path, text) -> None:
    p = tmp_path / "generated.toml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(SweepError):
        load_sweep(p)
