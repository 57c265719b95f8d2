"""The operators' pictures kept beside a report (``nsil solve --pictures``, ``nsil evaluate
--pictures``): one naming for both, ``<kind>NNN-opMMM-start.png`` and ``...-end.png``
(``kind``: ``task`` for solve reports, ``episode`` for evaluations; both counted from 1)."""

from __future__ import annotations

import re

WHICH = ("start", "end")


def pattern(kind: str) -> re.Pattern[str]:
    """The names of ``kind``'s pictures (what a pictures folder may hold)."""
    return re.compile(rf"{kind}\d{{3,}}-op\d{{3,}}-(start|end)\.png")


def picture_files(
    kind: str, index: int, op: int, pictures: tuple[bytes, bytes]
) -> list[tuple[str, bytes]]:
    """The file names and contents of operator ``op`` (from 0) of ``kind`` ``index`` (from
    0): its picture before, then after."""
    return [(f"{kind}{index + 1:03d}-op{op + 1:03d}-{which}.png", png)
            for which, png in zip(WHICH, pictures, strict=True)]
