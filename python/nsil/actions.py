"""The action layout: what each number of an action does. The Panda's BASIC controller takes
seven per control step: OSC_POSE deltas of the hand's position (x, y, z) and orientation
(axis-angle), then the gripper (-1 opens it, 1 closes it). Segmentation, the views, the
policies, the executor and the demonstrators read the dimensions from here."""

from __future__ import annotations

__all__ = ["ACTION_DIM", "GRIPPER", "ROTATION", "TRANSLATION"]

TRANSLATION = (0, 1, 2)
"""The hand's position deltas, along the world's x, y and z axes."""
ROTATION = (3, 4, 5)
"""The hand's orientation delta (axis-angle)."""
GRIPPER = 6
"""The gripper command."""
ACTION_DIM = 7
"""Numbers per action."""
