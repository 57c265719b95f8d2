"""Deciding whether two snapshots show the same high-level state (the paper's matching).

A :class:`Snapshot` is what one end of a demonstration leaves: its image and, for
evaluation and the detector stand-in only, the simulator's configuration.

- :class:`DetectorMatcher` compares configurations: the stand-in for a person.
- :class:`ImageMatcher` compares the images: the share of pixels that differ clearly.
- :class:`InteractiveMatcher` asks a person at the terminal, the two pictures saved side by
  side.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil._atomic import write_with
from nsil.envs.base import Config
from nsil.errors import InputError


@dataclass
class Snapshot:
    png: bytes
    config: Config | None = None
    """The detector's reading (never shown to the learner)."""
    pixels: NDArray[Any] | None = field(default=None, repr=False, compare=False)
    """The decoded image (0-1), kept once an image matcher has looked at it."""

    def rgb(self) -> NDArray[Any]:
        from nsil.envs.render import decode_png

        return decode_png(self.png)


class Matcher:
    """Finds the known state a snapshot shows, if any."""

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        raise NotImplementedError

    def find(self, s: Snapshot, known: Sequence[Snapshot]) -> int | None:
        """The index of the first known snapshot showing the same state as ``s``."""
        for i, k in enumerate(known):
            if self.same(s, k):
                return i
        return None


class DetectorMatcher(Matcher):
    """Same state when the detector read the same configuration."""

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        if a.config is None or b.config is None:
            raise InputError("the detector matcher needs snapshots with configurations")
        return a.config == b.config


class ImageMatcher(Matcher):
    """Same state when at most ``max_changed`` of the pixels differ by more than
    ``threshold`` (0-1, the largest channel difference). Snapshots leave the arm out, so
    objects that did not move render alike; the default ``max_changed`` (0.25 % of the
    pixels) lies between how much pictures of one state and of different states differ
    (measurements: docs/experiment-notes.md)."""

    def __init__(self, threshold: float = 0.1, max_changed: float = 0.0025) -> None:
        self.threshold, self.max_changed = threshold, max_changed

    @staticmethod
    def _image(s: Snapshot) -> NDArray[Any]:
        if s.pixels is None:
            s.pixels = s.rgb().astype(np.float32) / 255.0
        return s.pixels

    def distance(self, a: Snapshot, b: Snapshot) -> float:
        """The share of clearly different pixels."""
        x, y = self._image(a), self._image(b)
        if x.shape != y.shape:
            raise InputError(f"snapshots of different sizes: {x.shape} and {y.shape}")
        return float(np.mean(np.max(np.abs(x - y), axis=2) > self.threshold))

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        return self.distance(a, b) <= self.max_changed

    @staticmethod
    def calibrated(
        pairs: Sequence[tuple[Snapshot, Snapshot, bool]], threshold: float = 0.1
    ) -> ImageMatcher:
        """A matcher whose ``max_changed`` fits labelled pairs (a person's first answers):
        the cut with the fewest errors, midway (geometrically) between the neighbouring
        distances. How much a state's pictures vary depends on the scene (a nut dropped over
        a peg turns; a cube on a platform does not), so one fixed cut does not fit all."""
        m = ImageMatcher(threshold)
        scored = sorted((m.distance(a, b), same) for a, b, same in pairs)
        if not scored:
            raise InputError("no labelled pairs to calibrate on")
        best, cut = len(scored) + 1, m.max_changed
        # Cut after position i: pairs 0..i are "same", the rest "different".
        errors = sum(1 for _, s in scored if s)  # cut before everything
        if errors < best:
            best, cut = errors, scored[0][0] / 2
        for i, (d, s) in enumerate(scored):
            errors += -1 if s else 1
            nxt = scored[i + 1][0] if i + 1 < len(scored) else d * 2 + 1e-6
            if errors < best:
                best, cut = errors, float(np.sqrt(max(d, 1e-9) * max(nxt, 1e-9)))
        m.max_changed = cut
        return m


class InteractiveMatcher(Matcher):
    """Asks a person: the two snapshots are written side by side to ``folder`` and the
    question goes to the terminal (``ask`` can replace ``input`` for other front ends)."""

    def __init__(
        self, folder: str | Path = "nsil-matching", ask: Callable[[str], str] = input
    ) -> None:
        from nsil.outputs import check_folder

        self.folder = check_folder(
            folder,
            lambda p: all(re.fullmatch(r"pair-\d+\.png", f.name) for f in p.iterdir()),
            "folder of matching pictures (pair-0001.png, ...)",
        )
        self.ask = ask
        self.asked = 0

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        from PIL import Image

        self.folder.mkdir(parents=True, exist_ok=True)
        self.asked += 1
        path = self.folder / f"pair-{self.asked:04d}.png"
        x, y = a.rgb(), b.rgb()
        gap = np.full((max(x.shape[0], y.shape[0]), 8, 3), 255, dtype=np.uint8)
        picture = Image.fromarray(np.concatenate([x, gap, y], axis=1))
        write_with(path, lambda f: picture.save(f, format="PNG"))
        while True:
            try:
                answer = self.ask(f"Same state? (left and right in {path}) [y/n] ")
            except EOFError:
                raise InputError(
                    "no answer: the input ended while a snapshot pair was asked about"
                ) from None
            answer = answer.strip().lower()
            if answer in ("y", "yes"):
                return True
            if answer in ("n", "no"):
                return False
            print("please answer y or n", file=sys.stderr)


def matcher(name: str, **kw: Any) -> Matcher:
    """``detector``, ``image`` or ``ask``."""
    if name == "detector":
        return DetectorMatcher()
    if name == "image":
        return ImageMatcher(**kw)
    if name == "ask":
        return InteractiveMatcher(**kw)
    raise InputError(f"unknown matcher {name!r}; choose detector, image or ask")
