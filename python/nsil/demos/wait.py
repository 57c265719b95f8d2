"""The scripted WAIT: hold still, watching, until the environment shows the awaited change
(the bread looks done), then a few steps more."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from nsil.demos.pick_place import OPEN, Steps, hold


class Wait:
    def __init__(self, env: Any, done: Callable[[], bool], after: int = 5) -> None:
        self.env, self.done, self.after = env, done, after

    def run(self, obs: dict[str, Any]) -> Steps:
        here = obs["eef_pos"].copy()
        while not self.done():
            yield from hold(self.env, lambda: here, OPEN, 1, "wait")
        yield from hold(self.env, lambda: here, OPEN, self.after, "wait")
