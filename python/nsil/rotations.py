"""Orientations, in one convention: unit quaternions (x, y, z, w), scalar last, as robosuite's
observations and scipy give them. MuJoCo's (w, x, y, z) is converted only where the scene
reads or sets a pose (:func:`from_mujoco`, :func:`to_mujoco`). The arithmetic is
``scipy.spatial.transform.Rotation`` (installed with robosuite); leading axes are kept.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = [
    "about_z",
    "average",
    "compose",
    "frame_columns",
    "from_matrix",
    "from_mujoco",
    "inverse",
    "rotate",
    "rotation_to",
    "tilt",
    "to_mujoco",
    "upright",
]

UPRIGHT = np.array([0.0, 0.0, 0.0, 1.0])
"""No rotation."""


def _rot(q: NDArray[Any]) -> tuple[Rotation, tuple[int, ...]]:
    q = np.asarray(q, dtype=float)
    return Rotation.from_quat(q.reshape(-1, 4)), q.shape[:-1]


def from_mujoco(wxyz: NDArray[Any]) -> NDArray[Any]:
    """MuJoCo's (w, x, y, z) as (x, y, z, w)."""
    q = np.asarray(wxyz, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def to_mujoco(xyzw: NDArray[Any]) -> NDArray[Any]:
    """(x, y, z, w) as MuJoCo's (w, x, y, z)."""
    q = np.asarray(xyzw, dtype=float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def about_z(angle: float) -> NDArray[Any]:
    """The turn by ``angle`` (radians) about the world's vertical axis."""
    out: NDArray[Any] = Rotation.from_rotvec([0.0, 0.0, angle]).as_quat()
    return out


def from_matrix(m: NDArray[Any]) -> NDArray[Any]:
    """The orientation whose rotation matrix is ``m`` (3, 3)."""
    out: NDArray[Any] = Rotation.from_matrix(np.asarray(m, dtype=float)).as_quat()
    return out


def compose(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    """``a * b``: ``b`` first, then ``a`` (broadcast over leading axes)."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    ra, shape = _rot(a)
    out: NDArray[Any] = (ra * _rot(b)[0]).as_quat().reshape(*shape, 4)
    return out


def inverse(q: NDArray[Any]) -> NDArray[Any]:
    """The inverse rotation."""
    r, shape = _rot(q)
    out: NDArray[Any] = r.inv().as_quat().reshape(*shape, 4)
    return out


def rotation_to(target: NDArray[Any], q: NDArray[Any]) -> NDArray[Any]:
    """The rotation vectors (..., 3; axis times angle, the OSC delta's parametrisation) that
    take orientations ``q`` (..., 4) to ``target`` (4,), each the short way round (an angle
    of at most pi, whatever the quaternions' signs)."""
    r, shape = _rot(q)
    out: NDArray[Any] = (Rotation.from_quat(target) * r.inv()).as_rotvec().reshape(*shape, 3)
    return out


def rotate(q: NDArray[Any], v: NDArray[Any]) -> NDArray[Any]:
    """The vector ``v`` (3,) turned by ``q`` (4,)."""
    out: NDArray[Any] = Rotation.from_quat(np.asarray(q, dtype=float)).apply(v)
    return out


def frame_columns(q: NDArray[Any]) -> NDArray[Any]:
    """The first two columns of the rotation matrix of ``q`` (4,), as one (6,) vector: a
    continuous, unique encoding of an orientation (a quaternion's sign is arbitrary; the
    third column is the cross product of the two)."""
    m = Rotation.from_quat(np.asarray(q, dtype=float)).as_matrix()
    out: NDArray[Any] = np.concatenate([m[:, 0], m[:, 1]])
    return out


def upright(q: NDArray[Any]) -> NDArray[Any]:
    """How upright bodies stand (...,): the z component of each one's z axis (1 upright,
    0 on its side, -1 upside down)."""
    r, shape = _rot(q)
    out: NDArray[Any] = r.as_matrix()[:, 2, 2].reshape(shape)
    return out


def tilt(q: NDArray[Any]) -> float:
    """How far (radians) a body's z axis leans from the world's."""
    return float(np.arccos(np.clip(upright(q), -1.0, 1.0)))


def average(quats: NDArray[Any]) -> NDArray[Any]:
    """The average of nearby orientations (N, 4): signs aligned to the first, the mean
    normalised."""
    q = np.asarray(quats, dtype=float).reshape(-1, 4)
    q = np.where((q @ q[0])[:, None] < 0, -q, q)
    m = q.mean(axis=0)
    out: NDArray[Any] = m / np.linalg.norm(m)
    return out
