"""The robot arms a robosuite scene can have (``robot=``), and what their observations
share.

Every arm runs robosuite's BASIC composite controller, so an action keeps its meaning on
each: OSC_POSE deltas of the hand (6) and the gripper (1, closing when positive). What
differs is the gripper: the Panda's has two slide joints, the Robotiq 85 mm grippers of the
UR5e, Kinova3 and IIWA six hinge joints. The observation's ``gripper_qpos`` is
therefore not the raw joints but two numbers that open the way the Panda's two finger
joints do: plus and minus half the distance between the finger pads' centres, measured in
the simulation. The Panda keeps its raw joints (within 4 mm of that measure), so that what
was recorded and trained on it reads as before.

The hand's position is the point midway between the finger pads: robosuite's grip site
lies 1 cm above it on the Robotiq 85, where the Panda's is within 4 mm, and the
demonstrators and the learned steps aim the hand at what it grasps. The hand's quaternion
is put on one side too (:func:`home_hemisphere`): robosuite reports the UR5e's and the
Kinova3's home orientation with the opposite sign of the Panda's. The Panda's hand reads
as recorded, for the same reason as its fingers.

Nothing here imports robosuite: the option is checked before a scene loads.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from nsil.options import Option

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "ARMS", "DEFAULT", "ROBOT", "Arm", "hand", "home_hemisphere", "read_trained_on", "transfer",
]


@dataclass(frozen=True)
class Arm:
    """One arm: robosuite's robot name and the gripper nsil fits it with."""

    robot: str
    gripper: str
    """robosuite's gripper name (its ``gripper_types``)."""
    open_half: float
    """Half the distance (m) between the finger pads' centres with the hand open (measured
    at the home pose): what a scene must leave free beside a thing the hand lets go of."""
    release_gap: float = 0.0
    """How far (m) above its support a carried box is let go. The Panda's is 4 mm; a
    Robotiq hand opening over a gap pushed the box off its support now and then (on
    development seeds, UR5e stack moves 9 of 12 at 4 mm, 12 of 12 at none), so the other
    arms put the box down first."""
    as_recorded: bool = False
    """Whether the hand's observation is robosuite's own (the Panda: its datasets and skills
    predate the other arms)."""


ARMS: dict[str, Arm] = {
    "Panda": Arm("Panda", "PandaGripper", 0.043, release_gap=0.004, as_recorded=True),
    "UR5e": Arm("UR5e", "Robotiq85Gripper", 0.055),
    "Kinova3": Arm("Kinova3", "Robotiq85Gripper", 0.055),
    "IIWA": Arm("IIWA", "Robotiq85Gripper", 0.055),
}
"""The arms nsil's robosuite scenes take, by the name ``robot=`` gives, each with
robosuite's default gripper but the IIWA: its default, the 140 mm Robotiq, has fingers so
long that aimed at Hanoi's top disk they closed on the tower below it too (the Panda's
Hanoi skills carried whole towers with it), and its scripted Hanoi 3x3 MOVE succeeded 5 of
10 times on development seed 7 (11 of 20 on seed 24), 10 of 10 with the 85. Jaco is left out:
its three-fingered hand's pads do not close to a gap that a two-finger grasp reads. So is
the Sawyer for now: its Rethink gripper, commanded open, stayed at 1.1 cm from its pads'
centres to each side in these scenes, and the scripted demonstrator moved no cube with it
(0 of 4 stack moves)."""

DEFAULT = "Panda"

ROBOT = Option(
    "robot",
    str,
    DEFAULT,
    "the robot arm at the table (robosuite's name; each with its own default gripper)",
    choices=tuple(ARMS),
)
"""The ``robot`` option of every robosuite environment."""


def read_trained_on(value: Any) -> dict[str, Any] | None:
    """A saved ``trained_on`` record (a skill library's or an evaluation's: ``env`` and, for
    a scene with an arm, ``robots``) checked; None for none (files from before it was
    recorded). A bad one raises :class:`nsil._json_shape.Shape`."""
    from nsil import _json_shape as shape

    if value is None:
        return None
    saved = shape.obj(value, "trained_on")
    out: dict[str, Any] = {
        "env": shape.text(shape.field(saved, "env", "trained_on"), "trained_on.env")
    }
    robots = shape.array(saved.get("robots", []), "trained_on.robots")
    if robots:
        out["robots"] = [shape.text(r, f"trained_on.robots[{i}]") for i, r in enumerate(robots)]
    return out


def transfer(trained_on: dict[str, Any] | None, acting: str | None) -> str:
    """"skills trained on A, acting on B" where skills whose demonstrations were recorded
    on arms A (a library's ``trained_on``) act on another arm B; "" where they act on their
    own arm or either is not known."""
    robots = list((trained_on or {}).get("robots") or [])
    if not robots or acting is None or robots == [acting]:
        return ""
    return f"skills trained on {', '.join(robots)}, acting on {acting}"


def hand(
    arm: Arm,
    pos: NDArray[Any],
    quat: NDArray[Any],
    joints: NDArray[Any],
    pads: tuple[NDArray[Any], NDArray[Any]] | None,
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any]]:
    """``eef_pos``, ``eef_quat`` and ``gripper_qpos`` of ``arm`` from robosuite's hand
    position ``pos``, quaternion ``quat`` (x, y, z, w) and gripper joints ``joints``, and
    the world positions of the two finger pads' centres ``pads``: the Panda's as robosuite
    gives them; another arm's position midway between its pads, its quaternion on the home
    side, its fingers plus and minus half the pads' distance."""
    import numpy as np

    if arm.as_recorded or pads is None:
        return (
            np.asarray(pos, dtype=float),
            np.asarray(quat, dtype=float),
            np.asarray(joints, dtype=float),
        )
    left, right = (np.asarray(p, dtype=float) for p in pads)
    half = float(np.linalg.norm(left - right)) / 2
    return (left + right) / 2, home_hemisphere(quat), np.array([half, -half])


def home_hemisphere(quat: NDArray[Any]) -> NDArray[Any]:
    """A hand quaternion (x, y, z, w) on the side of the Panda's home orientation (x >= 0,
    the hand pointing down): ``q`` and ``-q`` are one orientation, and an arm whose model
    reports the other sign would otherwise look turned in every number."""
    import numpy as np

    q = np.asarray(quat, dtype=float)
    return -q if q[0] < 0 else q
