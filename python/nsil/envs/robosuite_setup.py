"""Creating robosuite scenes headless: the rendering backend and logging set before the
first import of robosuite or mujoco, the arm's BASIC composite controller (OSC_POSE
delta actions)."""

from __future__ import annotations

import logging
import os
from typing import Any

from nsil.envs.arms import DEFAULT as DEFAULT_ARM


def _errors_only(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.ERROR


def choose_gl() -> None:
    """EGL (offscreen on the CPU through Mesa) unless the user chose a backend: it must be
    set before mujoco is imported."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def prepare() -> None:
    """EGL renders offscreen on the CPU through Mesa; it must be chosen before mujoco is
    imported. robosuite's import-time warnings (no private macros, optional robot models
    and controllers not installed) are not the user's concern: its logger keeps only
    errors. A filter, because robosuite sets the logger's level itself while it imports,
    just before it warns."""
    choose_gl()
    quiet = logging.getLogger("robosuite_logs")
    if _errors_only not in quiet.filters:
        quiet.addFilter(_errors_only)
    import robosuite  # noqa: F401

    for name in ("robosuite_logs", "robosuite"):
        logging.getLogger(name).setLevel(logging.ERROR)
        for h in logging.getLogger(name).handlers:
            h.setLevel(logging.ERROR)


def make_scene(spec: Any, control_freq: int = 20, robot: str = DEFAULT_ARM) -> Any:
    """A :class:`~nsil.envs.scene.BoxScene` of ``spec`` with arm ``robot`` (one of
    :data:`nsil.envs.arms.ARMS`) and that arm's gripper, under its BASIC controller
    (robosuite's configuration for that arm)."""
    prepare()
    from robosuite.controllers import load_composite_controller_config

    from nsil.envs.arms import ARMS
    from nsil.envs.scene import BoxScene

    return BoxScene(
        spec,
        robot=robot,
        gripper_types=ARMS[robot].gripper,
        controller_configs=load_composite_controller_config(controller="BASIC", robot=robot),
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        ignore_done=True,
        hard_reset=False,
        control_freq=control_freq,
        horizon=10**9,
    )
