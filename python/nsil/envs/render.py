"""Snapshot images: MuJoCo's own offscreen renderer on the scene's model, created once per
environment and used only for snapshots (rendering while acting would cost every step)."""

from __future__ import annotations

import io
from typing import Any

import numpy as np


def render_rgb(env: Any, size: int = 128, camera: str = "frontview") -> np.ndarray:
    import atexit

    import mujoco

    sim = env.scene.sim
    if env._renderer is None or env._renderer.height != size:
        if env._renderer is not None:
            env._renderer.close()
        env._renderer = mujoco.Renderer(sim.model._model, height=size, width=size)
        # Closed before the interpreter tears EGL down (else a noisy error at exit).
        atexit.register(env.close_renderer)
    env._renderer.update_scene(sim.data._data, camera=camera)
    return np.array(env._renderer.render())


def png_bytes(rgb: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return buf.getvalue()


def render_png(env: Any, size: int = 128, camera: str = "frontview") -> bytes:
    return png_bytes(render_rgb(env, size, camera))


def decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    return np.array(Image.open(io.BytesIO(data)).convert("RGB"))
