"""Reading saved policies and terminations: every failure is a
:class:`~nsil.errors.CheckpointError` naming the file, never a bare ``KeyError`` or
``TypeError`` from deep inside torch or a dataclass."""

from __future__ import annotations

import os
from dataclasses import fields
from pathlib import Path
from typing import Any, TypeVar

import torch

from nsil.errors import CheckpointError

T = TypeVar("T")


def read(path: str | os.PathLike[str], needs: tuple[str, ...]) -> dict[str, Any]:
    """The state saved in ``path`` (a ``torch.save`` dict holding at least ``needs``)."""
    where = str(path)
    if not Path(path).is_file():
        raise CheckpointError("no such checkpoint", path=where)
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # torch raises many kinds for a damaged or foreign file
        reason = f"not a readable checkpoint ({type(e).__name__}: {e})"
        raise CheckpointError(reason, path=where) from e
    if not isinstance(state, dict):
        raise CheckpointError(f"holds a {type(state).__name__}, not a checkpoint", path=where)
    missing = [k for k in needs if k not in state]
    if missing:
        raise CheckpointError(f"lacks {', '.join(missing)}", path=where)
    return state


def config(cls: type[T], saved: Any, path: str | os.PathLike[str], **override: Any) -> T:
    """``cls`` (a config dataclass) from a checkpoint's saved settings; a setting this
    version does not know (a checkpoint from a newer one) is refused by name."""
    if not isinstance(saved, dict):
        raise CheckpointError("its config is not a mapping", path=str(path))
    known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(saved) - known)
    if unknown:
        raise CheckpointError(
            f"settings {', '.join(unknown)} are unknown to this version of nsil's "
            f"{cls.__name__} (written by another version?)",
            path=str(path),
        )
    return cls(**{**saved, **override})
