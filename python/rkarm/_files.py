"""Reading the text of rkarm's TOML files (methods, scenarios, sweeps): one reader, so that every format
answers a directory, an unreadable or oversized file and bytes that are not UTF-8 the same way."""

from __future__ import annotations

from pathlib import Path

from .errors import RkarmError

#: The largest TOML file rkarm reads (the core's ``method::MAX_FILE_BYTES`` for method files): a bounded
#: read, so that /dev/zero or a huge file given by mistake is refused rather than read whole.
MAX_FILE_BYTES = 4 << 20


def read_toml_text(
    p: Path, error: type[RkarmError], what: str, *, location: str = "{path}:{line}:", missing_hint: str = ""
) -> str:
    """The text of the TOML file ``p``, or ``error`` naming the file and what to change.

    ``what`` names the kind of file ("method file", "scenario file"); ``location`` formats a line of it in the
    style of that format's other messages; ``missing_hint`` follows the message for a file that does not
    exist."""
    try:
        if p.is_dir():
            raise error(f"{p}: it is a directory; give a {what} (.toml) inside it")
        with p.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise error(f"{p}: cannot read the {what}: there is no such file; check the path{missing_hint}") from None
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(
            f"{p}: the file has more than {MAX_FILE_BYTES} bytes, rkarm's limit for a {what}; is it the right file?"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        at = location.format(path=p, line=data[: exc.start].count(b"\n") + 1)
        raise error(
            f"{at} not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); TOML files are UTF-8: "
            "save the file as UTF-8"
        ) from None
