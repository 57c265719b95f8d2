"""Checking the shape of JSON that nsil reads back from its own files (dataset attributes,
``learned.json``, ``skills.json``): a file from elsewhere, or damaged, must fail with one
line naming the field and what it must be, not with a ``KeyError`` or ``TypeError`` deep
inside the code that uses it.

Each helper returns the value with its Python type or raises :class:`Shape`; the reader of
the file turns that into its own error class, with the file's path.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from nsil.errors import InputError

__all__ = [
    "Shape",
    "array",
    "field",
    "flag",
    "integer",
    "integers",
    "load",
    "number",
    "obj",
    "text",
    "texts",
]


class Shape(Exception):
    """A JSON value of the wrong shape; the message says which one and what it must be."""


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return f"the number {value}"
    if isinstance(value, str):
        return f"the string {value[:40]!r}"
    if isinstance(value, list):
        return "a list"
    return "an object"


def load(path: Path, error: type[InputError]) -> Any:
    """The JSON value in ``path``; raises ``error`` (a file's own error class) naming the
    file, and the line and column where known, when it cannot be read as JSON."""
    reason, line, column = None, None, None
    try:
        data = path.read_bytes()
    except OSError as e:
        reason = f"cannot be read ({e.strerror or e})"
    else:
        try:
            return json.loads(data.decode("utf-8"))
        except UnicodeDecodeError as e:
            reason = f"is not UTF-8 text (byte {data[e.start]:#04x} at offset {e.start})"
        except json.JSONDecodeError as e:
            reason, line, column = f"is not valid JSON: {e.msg}", e.lineno, e.colno
        except RecursionError:
            reason = "is not valid JSON: nested too deeply"
    raise error(reason, path=str(path), line=line, column=column)


def obj(value: Any, what: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise Shape(f"{what} must be a JSON object, not {_kind(value)}")
    return value


def field(value: Any, key: str, what: str) -> Any:
    """``value[key]`` of the object ``value`` (called ``what``)."""
    if key not in obj(value, what):
        raise Shape(f"{what} lacks {key!r}")
    return value[key]


def array(value: Any, what: str) -> list[Any]:
    if not isinstance(value, list):
        raise Shape(f"{what} must be a list, not {_kind(value)}")
    return value


def text(value: Any, what: str, *, empty: bool = True) -> str:
    if not isinstance(value, str) or (not empty and not value):
        need = "a string" if empty else "a non-empty string"
        raise Shape(f"{what} must be {need}, not {_kind(value)}")
    return value


def texts(value: Any, what: str) -> list[str]:
    return [text(x, f"{what}[{i}]") for i, x in enumerate(array(value, what))]


def integer(value: Any, what: str, low: int | None = None, high: int | None = None) -> int:
    bad = isinstance(value, bool) or not isinstance(value, int)
    if bad or (low is not None and value < low) or (high is not None and value > high):
        if low is not None and high is not None:
            need = f"an integer from {low} to {high}"
        elif low is not None:
            need = f"an integer of at least {low}"
        else:
            need = "an integer"
        raise Shape(f"{what} must be {need}, not {_kind(value)}")
    return int(value)


def integers(value: Any, what: str, low: int | None = None) -> list[int]:
    return [integer(x, f"{what}[{i}]", low) for i, x in enumerate(array(value, what))]


def number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise Shape(f"{what} must be a finite number, not {_kind(value)}")
    return float(value)


def flag(value: Any, what: str) -> bool:
    if not isinstance(value, bool):
        raise Shape(f"{what} must be true or false, not {_kind(value)}")
    return value
