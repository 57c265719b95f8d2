"""Quaternion arithmetic in robosuite's (x, y, z, w) order, over leading axes: the one
source for the oracle's relative orientations and the orientation hold."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def mul(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    """The Hamilton product ``a * b`` (``(..., 4)`` each)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def conj(q: NDArray[Any]) -> NDArray[Any]:
    """The conjugate (the inverse of a unit quaternion)."""
    out: NDArray[Any] = np.asarray(q, dtype=float) * np.array([-1.0, -1.0, -1.0, 1.0])
    return out
