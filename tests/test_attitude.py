"""The orientation hold of steps that do not turn the hand: the error it corrects, the gain
read back from demonstrations, and that it brings a tilted hand back."""

from __future__ import annotations

import numpy as np
import pytest

from nsil.skills.attitude import Attitude, error, fit, mean_orientation
from nsil.skills.quaternions import mul

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # the hand pointing down (x, y, z, w)


def turned(q: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """``q`` turned by the world-frame rotation vector ``rotvec``."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return q
    axis = rotvec / angle
    r = np.array([*(np.sin(angle / 2) * axis), np.cos(angle / 2)])
    return mul(r, q)


def test_the_error_is_the_rotation_back_to_the_target() -> None:
    tilt = np.array([0.0, 0.2, 0.0])  # 11.5 degrees of pitch
    q = turned(DOWN, tilt)
    assert np.allclose(error(DOWN, q), -tilt, atol=1e-9)
    assert np.allclose(error(DOWN, -q), -tilt, atol=1e-9)  # a quaternion's sign is arbitrary
    assert np.allclose(error(DOWN, DOWN), 0.0)
    many = np.stack([turned(DOWN, tilt * k) for k in (0.5, 1.0)])
    assert error(DOWN, many).shape == (2, 3)
    assert np.allclose(mean_orientation(np.stack([DOWN, -DOWN, DOWN])), DOWN)


def test_the_gain_is_read_back_and_the_hold_brings_a_tilted_hand_back() -> None:
    rng = np.random.default_rng(0)
    quats, commands = [], []
    for _ in range(5):  # a demonstrator correcting small tilts with gain 3, noisily
        q = np.stack([turned(DOWN, rng.normal(0, 0.05, 3)) for _ in range(40)])
        e = error(DOWN, q)
        quats.append(q)
        commands.append(3.0 * e + rng.normal(0, 0.01, e.shape))
    hold = fit(quats, commands)
    assert hold is not None and hold.gain == pytest.approx(3.0, rel=0.1)
    assert np.degrees(np.linalg.norm(error(DOWN, np.array(hold.target)))) < 1.0
    # Commands that do not follow the error: no hold (the constants stay).
    assert fit(quats, [rng.normal(0, 0.05, c.shape) for c in commands]) is None
    assert fit([DOWN[None]], [np.zeros((1, 3))]) is None  # nothing to fit on
    # Run as a controller on a hand tilted 16 degrees (each command turns it by 0.1 x
    # itself, as a slow arm would): it comes back upright, clipped commands included.
    q = turned(DOWN, np.array([0.0, np.radians(16), 0.0]))
    for _ in range(60):
        c = hold.command(q)
        assert np.all(np.abs(c) <= 1.0)
        q = turned(q, 0.1 * c)
    assert np.degrees(np.linalg.norm(error(np.array(hold.target), q))) < 0.5
    assert Attitude.from_dict(hold.to_dict()) == hold
