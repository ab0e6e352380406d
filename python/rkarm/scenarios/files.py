"""Reading TOML text with errors that name the file and the line of a key (shared with the sweep files)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from .._schema import dotted_key
from ..errors import RkarmError


def parse_toml(text: str, p: Path | str, error: type[RkarmError]) -> dict[str, Any]:
    """``tomllib.loads`` with its failures as ``error``: a syntax error with its line, and a document
    nested too deeply for the parser (tomllib recurses once per level)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        found = re.search(r"at line (\d+)", str(exc))
        at = f"{p}:{found.group(1)}" if found else f"{p}"
        raise error(f"{at}: not valid TOML: {exc}; fix the syntax there") from None
    except RecursionError:
        raise error(f"{p}: nested too deeply to read (arrays or tables inside each other); flatten it") from None


def key_line(text: str, dotted: str) -> int | None:
    """The line (1-based) where the dotted key is set (or its table begins), or None: enough for
    the keys of a scenario file (``key = ...`` under ``[table]``, or ``table.key = ...``)."""
    table, _, key = dotted.rpartition(".")
    current = ""
    header = None
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if line.startswith("["):
            current = line.strip("[]").split("]")[0].strip().replace(" ", "")
            if current == dotted:
                header = number
            continue
        name = line.split("=", 1)[0].strip().replace(" ", "").strip('"')
        if "=" in line and dotted_key(current, name) == dotted:
            return number
        if "=" in line and not table and current == "" and name == key:
            return number
    return header
