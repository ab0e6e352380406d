"""Finding and loading scenarios: a shipped name, a file or a dict (:func:`load_scenario`, :func:`names`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._files import read_toml_text
from .arms import resolve_paths
from .files import key_line, parse_toml
from .scenario import ReducedArmScenario, Scenario, SystemScenario
from .schema import ScenarioError, resolve_names, validate

#: Where the shipped scenario files live.
HERE = Path(__file__).resolve().parent


def names() -> list[str]:
    """The names of the shipped scenarios."""
    return sorted(p.stem for p in HERE.glob("*.toml"))


def load_scenario(path_or_name: str | Path | dict[str, Any]) -> Any:
    """A scenario from a file path or a shipped name (see :func:`names`), or from a dict with the
    content of a scenario file: a :class:`Scenario`, a :class:`ReducedArmScenario` for
    ``kind = "reduced-arm"``, or a :class:`SystemScenario` for ``kind = "system"``. Everything is
    checked here (forms, lengths, values, the method and the law), so a scenario that loads can be
    run; errors are :class:`ScenarioError` naming the file, the key and its line."""
    if isinstance(path_or_name, dict):
        return _from_data(path_or_name, None, "<scenario dict>")
    if not isinstance(path_or_name, str | Path):
        raise ScenarioError(
            f"load_scenario: expected a file path, a shipped scenario name or a dict, got {type(path_or_name).__name__}"
        )
    p = _find(path_or_name)
    text = read_toml_text(p, ScenarioError, "scenario file")
    data = parse_toml(text, p, ScenarioError)
    try:
        return _from_data(data, p, str(p))
    except ScenarioError as exc:
        line = key_line(text, exc.key) if exc.key else None
        if line is None:
            raise
        raise ScenarioError(str(exc).replace(f"{p}: ", f"{p}:{line}: ", 1), exc.key) from None


def _find(path_or_name: str | Path) -> Path:
    p = Path(path_or_name)
    if p.exists():
        return p
    shipped = HERE / f"{path_or_name}.toml"
    if isinstance(path_or_name, str) and "/" not in path_or_name and shipped.exists():
        return shipped
    if p.suffix == ".toml" or p.parent != Path("."):
        raise ScenarioError(f"{p}: no such file; check the path (or give a shipped name: {', '.join(names())})")
    raise ScenarioError(f"no scenario named '{path_or_name}'; the shipped ones are: {', '.join(names())}")


def _from_data(data: Any, p: Path | None, where: str) -> Any:
    if isinstance(data, dict):
        resolve_paths(data, p.parent if p is not None else Path.cwd())
        resolve_names(where, data)
    validate(where, data)
    if data.get("kind") == "reduced-arm":
        return ReducedArmScenario(data, p, _checked=True)
    if data.get("kind") == "system":
        return SystemScenario(data, p, _checked=True)
    return Scenario(data, p, _checked=True)
