"""Holding the hand's orientation in a step that does not turn it: the simple controller for
the held rotation dimensions, learned from the demonstrations.

A step whose policy leaves the rotation dimensions (3-5) out would send their constant
held values, and the OSC controller then keeps whatever orientation the hand has now: each
contact and each carried box tilts it a little and nothing brings it back, so over a long
task the tilt adds up until a wide box no longer fits between the tilted fingers. The
demonstrator corrected its orientation all along, in commands too small to count as
motion; :func:`fit` reads that correction back: the orientation the hand held
(the mean over the step's demonstrations) and the gain of the commands on the error from
it, a least-squares fit of ``command = gain * error`` (axis-angle, the OSC delta's own
parametrisation). At run time :meth:`Attitude.command` replaces the constants.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.rotations import average, rotation_to


@dataclass(frozen=True)
class Attitude:
    """Holds the hand at ``target`` (x, y, z, w) with commands ``gain * error``."""

    target: tuple[float, float, float, float]
    gain: float

    def command(self, quat: NDArray[Any]) -> NDArray[Any]:
        """The rotation command (3,) for the hand's orientation ``quat`` now."""
        e = rotation_to(np.asarray(self.target), np.asarray(quat, dtype=float))
        out: NDArray[Any] = np.clip(self.gain * e, -1.0, 1.0)
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"target": list(self.target), "gain": self.gain}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Attitude:
        t = [float(x) for x in d["target"]]
        return Attitude((t[0], t[1], t[2], t[3]), float(d["gain"]))


def fit(
    quats: Sequence[NDArray[Any]], commands: Sequence[NDArray[Any]], least: float = 0.1
) -> Attitude | None:
    """The orientation hold of a step from its demonstrations: ``quats`` the hand's
    orientation before each action (T_i, 4), ``commands`` the rotation commands sent (T_i,
    3). None when the commands do not follow the error (a fitted gain under ``least``, or
    no error to fit on): the constants are kept then."""
    if not quats or sum(len(q) for q in quats) == 0:
        return None
    q = np.concatenate([np.asarray(x, dtype=float).reshape(-1, 4) for x in quats])
    c = np.concatenate([np.asarray(x, dtype=float).reshape(-1, 3) for x in commands])
    target = average(q)
    e = rotation_to(target, q)
    energy = float((e * e).sum())
    if energy < 1e-12:
        return None
    gain = float((c * e).sum() / energy)
    if not np.isfinite(gain) or gain < least:
        return None
    t = [float(x) for x in target]
    return Attitude((t[0], t[1], t[2], t[3]), gain)
