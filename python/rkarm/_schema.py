"""The one schema mechanism of rkarm's TOML files (scenarios, sweeps): each file's tables declared
as data (a :data:`Schema`: table -> key -> (form, required)), checked by :func:`check_table`.

A file's module declares its schema and then checks the values' rules (ranges, cross-table
consistency) itself; what every table shares, unknown keys, missing keys and values of the wrong
form, is checked here, with one wording: the file, the dotted key, the expected form.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

from ._checks import shown

#: The forms a key's value may take.
Form = Literal["str", "table", "tables", "vector", "gains", "number", "integer", "bool", "list", "any"]

#: A key's declaration: (form, required), or (form, required, what the messages call the value
#: when the form's own wording says too little).
KeySpec = tuple[Form, bool] | tuple[Form, bool, str]

#: table (dotted; "" for the top level) -> key -> its declaration.
Schema = dict[str, dict[str, KeySpec]]

#: Each form as the messages say it.
FORMS: dict[Form, str] = {
    "str": "a string",
    "table": "a table ([section])",
    "tables": "one or more tables ([[section]])",
    "vector": "a list of numbers",
    "gains": "a number or a list of numbers (one per joint)",
    "number": "a number",
    "integer": "an integer",
    "bool": "true or false",
    "list": "a non-empty list",
    "any": "a value (its rules say which)",
}

#: Makes the error of a file for a message and the dotted key at fault (None: the file as a whole).
ErrorFactory = Callable[[str, "str | None"], Exception]


def is_number(v: Any) -> bool:
    """An int or a float (TOML's numbers), not a bool."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def is_integer(v: Any) -> bool:
    """An int, not a bool."""
    return isinstance(v, int) and not isinstance(v, bool)


def fits(form: Form, v: Any) -> bool:
    """Whether ``v`` has the form ``form``."""
    if form == "str":
        return isinstance(v, str)
    if form == "table":
        return isinstance(v, dict)
    if form == "tables":
        return isinstance(v, list) and bool(v) and all(isinstance(e, dict) for e in v)
    if form == "bool":
        return isinstance(v, bool)
    if form == "number":
        return is_number(v)
    if form == "integer":
        return is_integer(v)
    if form == "vector":
        return isinstance(v, list) and all(is_number(x) for x in v)
    if form == "gains":
        return is_number(v) or (isinstance(v, list) and all(is_number(x) for x in v))
    if form == "list":
        return isinstance(v, list) and bool(v)
    if form == "any":
        return True
    raise AssertionError(form)


def dotted_key(table: str, key: str) -> str:
    """``table.key``, or ``key`` at the top level."""
    return f"{table}.{key}" if table else key


def check_table(
    where: str,
    table: str,
    data: dict[str, Any],
    keys: dict[str, KeySpec],
    error: ErrorFactory,
    what: str = "this table",
) -> None:
    """Raise ``error(message, key)`` at the first key of ``data`` (the table ``table`` of the file
    ``where``) that ``keys`` does not declare, the first required key it lacks, or the first value
    not of its declared form. ``what`` names the table in the list of known keys."""
    for key in data:
        if key not in keys:
            full = dotted_key(table, key)
            raise error(f"{where}: unknown key '{full}'; the keys of {what} are: {', '.join(sorted(keys))}", full)
    for key, spec in keys.items():
        form, required, what_value = spec[0], spec[1], (spec[2] if len(spec) == 3 else FORMS[spec[0]])
        full = dotted_key(table, key)
        if key not in data:
            if required:
                raise error(f"{where}: missing key '{full}' ({what_value})", table or None)
            continue
        if not fits(form, data[key]):
            raise error(f"{where}: key '{full}' must be {what_value}, got {shown(data[key])}", full)
