"""Snapshot images: MuJoCo's own offscreen renderer on the scene's model, created once per
environment and used only for snapshots (rendering while acting would cost every step)."""

from __future__ import annotations

import io
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.scene import SNAPSHOT_CAMERA


def _load_triton_first() -> None:
    """Mesa's software renderer (llvmpipe) and triton (which torch's optimisers import) each
    bring their own LLVM; importing triton after Mesa is loaded crashes the process
    (segmentation fault), importing it before works. So it is loaded, if installed, before
    the first offscreen context."""
    import importlib.util

    if importlib.util.find_spec("triton") is not None:
        import triton  # noqa: F401


def robot_geoms(model: Any) -> NDArray[Any]:
    """Which geoms of a robosuite model are the arm's or the gripper's."""
    names = [model.geom_id2name(i) or "" for i in range(model.ngeom)]
    return np.array([n.startswith(("robot0_", "gripper0_")) for n in names])


def render_rgb(
    env: Any, size: int = 128, camera: str = SNAPSHOT_CAMERA, hide_robot: bool = True
) -> NDArray[Any]:
    """An RGB image of the scene (``env.mujoco()``: its model and data). ``hide_robot``
    leaves out ``env.hidden_geoms()`` (the arm: a snapshot shows the configuration of the
    objects, and where the arm stopped is not part of it)."""
    import atexit

    import mujoco

    model, data = env.mujoco()
    if env._renderer is None or env._renderer.height != size:
        _load_triton_first()
        if env._renderer is not None:
            env._renderer.close()
        env._renderer = mujoco.Renderer(model, height=size, width=size)
        # Closed before the interpreter tears EGL down (else a noisy error at exit).
        atexit.register(env.close_renderer)
    rgba = model.geom_rgba
    saved = rgba.copy()
    if hide_robot:
        rgba[env.hidden_geoms(), 3] = 0.0
    try:
        env._renderer.update_scene(data, camera=camera)
        return np.array(env._renderer.render())
    finally:
        rgba[:] = saved


def png_bytes(rgb: NDArray[Any]) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return buf.getvalue()


def render_png(env: Any, size: int = 128, camera: str = SNAPSHOT_CAMERA) -> bytes:
    """A PNG snapshot. The last one is kept with the scene it shows (the simulator state and
    the geoms' colours): asked again before anything moved, as an operator's end picture and
    the image matcher's look at the same scene are, it is not rendered twice."""
    model, _ = env.mujoco()
    key = (size, camera, np.asarray(env.state()).tobytes(), model.geom_rgba.tobytes())
    last = getattr(env, "_last_png", None)
    if last is not None and last[0] == key:
        return bytes(last[1])
    png = png_bytes(render_rgb(env, size, camera))
    env._last_png = (key, png)
    return png


def decode_png(data: bytes) -> NDArray[Any]:
    from PIL import Image

    return np.array(Image.open(io.BytesIO(data)).convert("RGB"))
