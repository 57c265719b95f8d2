"""Declared settings: an :class:`Option` says a setting's type, default, allowed values and
meaning, and checks a value against them with a one-line, typed error.

The environments declare their options with it (:mod:`nsil.envs.options`), the policy
and termination settings through :func:`settings`, and the CLI reads ``KEY=VALUE`` text by
an option's type (:func:`key_values`). It imports nothing heavy, so options
are checked before robosuite, MuJoCo or torch load.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import math
import numbers
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from nsil.errors import OptionError, OptionTypeError

__all__ = ["Option", "check_all", "json_text", "key_values", "settings", "unknown"]

T = TypeVar("T")
_KINDS = {int: "an integer", float: "a number", str: "a string", bool: "true or false"}


@dataclass(frozen=True)
class Option:
    """One setting: ``kind`` (int, float, str or bool), ``default`` and ``help``; numbers
    lie in ``[low, high]`` (and above ``above``, when set), strings among ``choices`` or
    matching ``pattern`` (``form`` then says what it accepts); ``nullable``: ``None``
    (JSON ``null``) is allowed."""

    name: str
    kind: type
    default: Any
    help: str
    low: float | None = None
    high: float | None = None
    above: float | None = None
    choices: tuple[str, ...] = ()
    pattern: str | None = None
    form: str | None = None
    nullable: bool = False

    def describe(self) -> str:
        """What a value must be, e.g. "an integer from 1 to 7"."""
        if self.form is not None:
            out = self.form
        elif self.choices:
            out = "one of " + ", ".join(self.choices)
        else:
            out = _KINDS[self.kind] + self._range()
        return out + (", or null" if self.nullable else "")

    def _range(self) -> str:
        def show(x: float) -> str:
            return str(int(x)) if float(x).is_integer() else str(x)

        low, high, above = self.low, self.high, self.above
        if low is not None and high is not None:
            return f" from {show(low)} to {show(high)}"
        if above is not None:
            return f" above {show(above)}" + (
                f" and at most {show(high)}" if high is not None else ""
            )
        if low is not None:
            return f" of at least {show(low)}"
        if high is not None:
            return f" of at most {show(high)}"
        return ""

    def check(self, value: Any, where: str) -> Any:
        """``value`` as this option's type (an integer for a float option becomes a float),
        or :class:`~nsil.errors.OptionTypeError` (wrong type) /
        :class:`~nsil.errors.OptionError` (out of range) saying what it must be; the
        message starts with ``where`` and the option's name ("hanoi option disks: ...")."""
        if value is None:
            if self.nullable:
                return None
            raise self._error(OptionTypeError, value, where)
        if self.kind is bool:
            if not isinstance(value, bool):
                raise self._error(OptionTypeError, value, where)
            return value
        if self.kind is str:
            if not isinstance(value, str):
                raise self._error(OptionTypeError, value, where)
            ok = (not self.choices or value in self.choices) and (
                self.pattern is None or re.fullmatch(self.pattern, value) is not None
            )
            if not ok:
                raise self._error(OptionError, value, where)
            return value
        number: float
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise self._error(OptionTypeError, value, where)
            number = int(value)
        else:
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise self._error(OptionTypeError, value, where)
            number = float(value)
        if not math.isfinite(number) or not self._within(number):
            raise self._error(OptionError, value, where)
        return number

    def _within(self, x: float) -> bool:
        return (
            (self.low is None or x >= self.low)
            and (self.high is None or x <= self.high)
            and (self.above is None or x > self.above)
        )

    def parse(self, text: str, where: str) -> Any:
        """A command-line value: JSON (``4``, ``0.05``, ``null``, ``true``), or for a string
        option the text itself; text that does not read as this option's type is an error,
        never kept as a string."""
        if self.kind is str and not (self.nullable and text == "null"):
            try:
                value = json.loads(text)
            except json.JSONDecodeError:
                value = text
            return self.check(value if isinstance(value, str) else text, where)
        try:
            value = json.loads(text)
        except (json.JSONDecodeError, RecursionError):
            raise self._error(OptionTypeError, text, where) from None
        return self.check(value, where)

    def _error(self, cls: type[OptionError], value: Any, where: str) -> OptionError:
        shown = repr(value) if isinstance(value, str) else json_text(value)
        return cls(f"{where} {self.name}: must be {self.describe()}, not {shown}")


def json_text(value: Any) -> str:
    """``value`` as the user wrote it (JSON), for messages."""
    try:
        return json.dumps(value, allow_nan=True)[:60]
    except (TypeError, ValueError):
        return repr(value)[:60]


def unknown(owner: str, name: str, known: Iterable[str]) -> OptionError:
    """The error for an option ``owner`` does not have: the known ones, and the closest."""
    names = list(known)
    close = difflib.get_close_matches(name, names, n=1)
    hint = f"; did you mean {close[0]}?" if close else ""
    return OptionError(f"{owner} has no option {name!r}{hint} (it has {', '.join(names)})")


def check_all(
    owner: str, options: Mapping[str, Option], values: Mapping[str, Any]
) -> dict[str, Any]:
    """``values`` checked against ``options`` (of ``owner``, named in the errors): the
    first unknown name, wrong type or out-of-range value raises."""
    out = {}
    for name, value in values.items():
        if name not in options:
            raise unknown(owner, name, options)
        out[name] = options[name].check(value, f"{owner} option")
    return out


def settings(owner: str, **limits: dict[str, Any]) -> Callable[[type[T]], type[T]]:
    """Declares a settings dataclass's fields as options (``cls.options``: type and default
    from each field, its help and range from ``limits[name]``) and checks them whenever one
    is made, before the dataclass's own ``__post_init__`` runs: an unknown keyword is an
    :class:`~nsil.errors.OptionError` naming the known ones, a value of the wrong type an
    :class:`~nsil.errors.OptionTypeError`, one out of range an ``OptionError``."""

    def declare(cls: type[T]) -> type[T]:
        table: dict[str, Option] = {}
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            if f.name not in limits or str(f.type) not in _FIELD_KINDS:
                raise TypeError(f"{cls.__name__}.{f.name}: no limits, or not int/float/str/bool")
            kind = _FIELD_KINDS[str(f.type)]
            table[f.name] = Option(f.name, kind, f.default, **limits.pop(f.name))
        if limits:
            raise TypeError(f"{cls.__name__} has no fields {', '.join(limits)}")
        order = list(table)
        init = cls.__init__

        @functools.wraps(init)
        def checked_init(self: Any, *args: Any, **kw: Any) -> None:
            if len(args) > len(order):
                raise OptionTypeError(f"{owner} settings take at most {len(order)} values")
            given = dict(zip(order, args, strict=False))
            for name, value in kw.items():
                if name not in table:
                    raise unknown(owner, name, order)
                if name in given:
                    raise OptionTypeError(f"{owner} option {name} is given twice")
                given[name] = value
            init(self, **check_all(owner, table, given))

        cls.__init__ = checked_init  # type: ignore[method-assign]
        cls.options = table  # type: ignore[attr-defined]
        return cls

    return declare


_FIELD_KINDS = {"int": int, "float": float, "str": str, "bool": bool}


def key_values(
    pairs: list[str] | None,
    flag: str = "--set",
    *,
    options: Mapping[str, Option] | None = None,
    owner: str | None = None,
    flags: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Repeated ``KEY=VALUE`` options (``--set disks=4``, ``--policy width=64``) ->
    keyword arguments. With ``options`` (those ``owner`` declares), each value is read as
    its option's type and checked, and an unknown key names the known ones; without, a
    value must be JSON. A value that does not parse is an error, never kept as a string
    (unless its option is a string). ``flags``: keys set by their own flag instead
    (``{"seed": "--seed"}``)."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, text = pair.partition("=")
        name = key.strip().replace("-", "_")
        if not sep or not name:
            raise OptionError(f"{flag} needs KEY=VALUE, not {pair!r}")
        if flags and name in flags:
            raise OptionError(f"{flag} {key}: set it with {flags[name]}, not {flag}")
        if options is not None:
            if name not in options:
                raise unknown(owner or flag, name, [n for n in options if n not in (flags or {})])
            out[name] = options[name].parse(text, flag)
            continue
        try:
            out[name] = json.loads(text)
        except (json.JSONDecodeError, RecursionError):
            raise OptionTypeError(
                f"{flag} {key}: {text!r} is not a JSON value (a string goes in quotes: "
                f"{key}='\"{text}\"')"
            ) from None
    return out
