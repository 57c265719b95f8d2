"""The scripted TURNON / TURNOFF: press a push button with the closed hand."""

from __future__ import annotations

from typing import Any

import numpy as np

from nsil.demos.pick_place import CLOSE, Steps, hold, over, reach


class PressButton:
    def __init__(self, env: Any, button: str, travel: float = 0.02) -> None:
        self.env, self.button, self.travel = env, button, travel

    def run(self, obs: dict[str, Any]) -> Steps:
        env = self.env
        top = env.button_top(self.button)
        safe = max(float(obs["eef_pos"][2]), env.highest("") + 0.06)
        yield from over(env, lambda: top, safe, CLOSE, 0.008, "reach-press", limit=90)
        yield from reach(
            env, lambda: top + np.array([0.0, 0.0, 0.01]), CLOSE, 0.006, 60, "reach-press"
        )
        down = top - np.array([0.0, 0.0, self.travel])
        for _ in range(40):
            if env.scene.joint_position(self.button) < env.pressed_at - 0.002:
                break
            yield from hold(env, lambda: down, CLOSE, 1, "press")
        yield from hold(env, lambda: down, CLOSE, 3, "press")
        up = top + np.array([0.0, 0.0, 0.08])
        yield from reach(env, lambda: up, CLOSE, 0.015, 30, "release")
