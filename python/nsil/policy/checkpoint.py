"""Reading saved policies and terminations: every failure is a
:class:`~nsil.errors.CheckpointError` naming the file, never a bare ``KeyError`` or
``TypeError`` from deep inside torch or a dataclass.

Checkpoints are read with ``torch.load(weights_only=True)``: only tensors and plain data
(dicts, lists, numbers, strings) are unpickled, so a file from elsewhere cannot run code
while it loads; one that holds anything else is refused.
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeVar

import torch

from nsil.errors import CheckpointError, OptionError

T = TypeVar("T")


def read(path: str | os.PathLike[str], needs: tuple[str, ...]) -> dict[str, Any]:
    """The state saved in ``path`` (a ``torch.save`` dict holding at least ``needs``)."""
    where = str(path)
    if not Path(path).is_file():
        raise CheckpointError("no such checkpoint", path=where)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:  # weights_only refused an object, or garbage
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        if "weights_only" in str(e) or "Unsupported global" in str(e):
            first = "it holds objects other than tensors and plain data (refused: loading "
            first += "them could run code)"
        raise CheckpointError(f"not a readable checkpoint: {first}", path=where) from None
    except Exception as e:  # torch raises many kinds for a damaged or foreign file
        first = (str(e).strip().splitlines() or [""])[0][:200]
        reason = f"not a readable checkpoint ({type(e).__name__}: {first})"
        raise CheckpointError(reason, path=where) from None
    if not isinstance(state, dict):
        raise CheckpointError(f"holds a {type(state).__name__}, not a checkpoint", path=where)
    missing = [k for k in needs if k not in state]
    if missing:
        raise CheckpointError(f"lacks {', '.join(missing)}", path=where)
    return state


def mapping(saved: Any, path: str | os.PathLike[str]) -> dict[str, Any]:
    """A checkpoint's saved settings, which must be a mapping of names."""
    if not isinstance(saved, dict) or not all(isinstance(k, str) for k in saved):
        raise CheckpointError("its config is not a mapping of setting names", path=str(path))
    return saved


def config(cls: type[T], saved: Any, path: str | os.PathLike[str], **override: Any) -> T:
    """``cls`` (a config dataclass) from a checkpoint's saved settings; a setting this
    version does not know (a checkpoint from a newer one) is refused by name, and so is a
    saved value this version would not accept."""
    saved = mapping(saved, path)
    known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(saved) - known)
    if unknown:
        raise CheckpointError(
            f"settings {', '.join(unknown)} are unknown to this version of nsil's "
            f"{cls.__name__} (written by another version?)",
            path=str(path),
        )
    try:
        return cls(**{**saved, **override})
    except OptionError as e:
        raise CheckpointError(f"its settings are invalid: {e.reason}", path=str(path)) from None


def size(state: dict[str, Any], key: str, path: str | os.PathLike[str]) -> int:
    """``state[key]``, which must be a positive integer (a dimension)."""
    value = state[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise CheckpointError(
            f"its {key} must be a positive integer, not {value!r}", path=str(path)
        )
    return value


def loading(path: str | os.PathLike[str], load: Callable[[], None]) -> None:
    """Runs ``load`` (putting a read state into a model); a state that does not fit (a
    weight of the wrong shape, a malformed normaliser) is a ``CheckpointError``."""
    try:
        load()
    except (KeyError, TypeError, ValueError, IndexError, RuntimeError) as e:
        if isinstance(e, CheckpointError):
            raise
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise CheckpointError(
            f"its contents do not fit its settings ({type(e).__name__}: {first})", path=str(path)
        ) from None
