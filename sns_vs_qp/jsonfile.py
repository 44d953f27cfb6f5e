"""The package's JSON files: read as UTF-8 text, parsed strictly, written atomically.

Reading names the file in every error (missing, a folder, unreadable, not UTF-8, not JSON
with its line and column, nested deeper than Python's recursion limit, a field twice in one
object); writing goes to a temporary file beside the target, renamed over it when complete,
so that an interrupted write leaves the target as it was.
"""

from __future__ import annotations

import difflib
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from .errors import ProblemError
from .values import describe


def as_path(path: Any, error: type[Exception] = ProblemError) -> Path:
    """``path`` (a string or path-like) as a Path; ``error`` when it is not one, or holds a NUL."""
    if not isinstance(path, str | os.PathLike) or "\0" in str(path):
        raise error(f"expected a file path, got {describe(path)}")
    return Path(path)


def read_text(path: str | Path, error: type[Exception] = ProblemError) -> str:
    """The text of the file ``path`` (UTF-8, a leading byte-order mark dropped); ``error``
    naming the file when it cannot be read or is not UTF-8 text."""
    path = as_path(path, error)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: no such file") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, not a file") from None
    except OSError as exc:
        raise error(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        byte = f"0x{data[exc.start]:02x}"
        raise error(f"{path}: not a text file (byte {byte} at offset {exc.start} is not UTF-8)") from None


def parse(text: str, where: str, error: type[Exception] = ProblemError, one_line: bool = False) -> Any:
    """``text`` parsed as JSON; ``error`` naming ``where`` (and the line and column; only the
    column with ``one_line``, for a line of a JSON Lines file) when it is not JSON, is nested
    deeper than Python's recursion limit, or names a field twice in one object."""

    def unique(pairs: list[tuple[str, Any]]) -> dict:
        obj = dict(pairs)
        if len(obj) != len(pairs):
            seen: set[str] = set()
            for key, _ in pairs:
                if key in seen:
                    raise error(f"{where}: field {key!r} appears twice in one object")
                seen.add(key)
        return obj

    try:
        return json.loads(text, object_pairs_hook=unique)
    except json.JSONDecodeError as exc:
        at = f"column {exc.colno}" if one_line else f"line {exc.lineno}, column {exc.colno}"
        raise error(f"{where}: not JSON: {exc.msg} ({at})") from None
    except RecursionError:
        raise error(f"{where}: not JSON this package reads: nested deeper than Python's recursion limit") from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        if isinstance(exc, error):
            raise
        raise error(f"{where}: not JSON this package reads: {exc}") from None


def check_fields(data: Any, fields: tuple[str, ...], required: tuple[str, ...], where: str, what: str) -> None:
    """ProblemError naming ``where`` unless ``data`` is a dict (a JSON object, ``what``) with
    only the keys ``fields`` (an unknown key is named, with the field it may be a misspelling
    of) and all of ``required``."""
    if not isinstance(data, dict):
        raise ProblemError(f"{where}: expected an object ({what}), got {describe(data)}")
    for key in data:
        if key not in fields:
            close = difflib.get_close_matches(str(key), fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ProblemError(f"{where}: unknown field {key!r}{hint}; the fields of {what}: {', '.join(fields)}")
    for key in required:
        if key not in data:
            raise ProblemError(f"{where}: missing field {key!r}")


def read_json(path: str | Path, error: type[Exception] = ProblemError) -> Any:
    """:func:`parse` of :func:`read_text` of ``path``."""
    return parse(read_text(path, error), str(path), error)


def check_output(path: Path, where: str, error: type[Exception] = ProblemError) -> None:
    """``error`` naming ``where`` unless a file can be written at ``path``: its folder
    exists, and it is not a folder itself."""
    try:
        if path.is_dir():
            raise error(f"{where}: is a folder, not a file")
        if not path.parent.is_dir():
            raise error(f"{where}: cannot write: the folder {path.parent} does not exist")
    except OSError as exc:  # a name too long, a folder that cannot be searched
        raise error(f"{where}: cannot write ({exc.strerror or exc})") from None


@contextmanager
def atomic_write(path: str | Path, error: type[Exception] = ProblemError) -> Iterator[IO[str]]:
    """A text file (UTF-8) to write ``path`` through: written beside it under a temporary
    name and renamed over it when the block ends without an exception (else removed).
    ``error`` names the file when it cannot be written (its folder missing, a folder there)."""
    path = as_path(path, error)
    check_output(path, str(path), error)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with temporary.open("w", encoding="utf-8") as f:
            yield f
        os.replace(temporary, path)
    except OSError as exc:
        temporary.unlink(missing_ok=True)
        raise error(f"{path}: cannot write ({exc.strerror or exc})") from None
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
