"""Orientations (nsil.rotations, one convention: x, y, z, w) and the orientation hold of
steps that do not turn the hand: the error it corrects, the gain read back from
demonstrations, and that it brings a tilted hand back."""

from __future__ import annotations

import numpy as np
import pytest

from nsil.rotations import (
    about_z,
    average,
    compose,
    frame_columns,
    from_matrix,
    from_mujoco,
    inverse,
    rotation_to,
    tilt,
    to_mujoco,
)
from nsil.skills.attitude import Attitude, fit

DOWN = np.array([1.0, 0.0, 0.0, 0.0])  # the hand pointing down (x, y, z, w)


def turned(q: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """``q`` turned by the world-frame rotation vector ``rotvec``."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return q
    axis = rotvec / angle
    r = np.array([*(np.sin(angle / 2) * axis), np.cos(angle / 2)])
    return compose(r, q)


def test_the_error_is_the_rotation_back_to_the_target() -> None:
    tilt = np.array([0.0, 0.2, 0.0])  # 11.5 degrees of pitch
    q = turned(DOWN, tilt)
    assert np.allclose(rotation_to(DOWN, q), -tilt, atol=1e-9)
    assert np.allclose(rotation_to(DOWN, -q), -tilt, atol=1e-9)  # a quaternion's sign is arbitrary
    assert np.allclose(rotation_to(DOWN, DOWN), 0.0)
    many = np.stack([turned(DOWN, tilt * k) for k in (0.5, 1.0)])
    assert rotation_to(DOWN, many).shape == (2, 3)
    assert np.allclose(average(np.stack([DOWN, -DOWN, DOWN])), DOWN)


def test_the_gain_is_read_back_and_the_hold_brings_a_tilted_hand_back() -> None:
    rng = np.random.default_rng(0)
    quats, commands = [], []
    for _ in range(5):  # a demonstrator correcting small tilts with gain 3, noisily
        q = np.stack([turned(DOWN, rng.normal(0, 0.05, 3)) for _ in range(40)])
        e = rotation_to(DOWN, q)
        quats.append(q)
        commands.append(3.0 * e + rng.normal(0, 0.01, e.shape))
    hold = fit(quats, commands)
    assert hold is not None and hold.gain == pytest.approx(3.0, rel=0.1)
    assert np.degrees(np.linalg.norm(rotation_to(DOWN, np.array(hold.target)))) < 1.0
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
    assert np.degrees(np.linalg.norm(rotation_to(np.array(hold.target), q))) < 0.5
    assert Attitude.from_dict(hold.to_dict()) == hold


def test_rotations_follow_one_convention_and_agree_with_the_formulas() -> None:
    """Against closed forms: a turn by t about z is (0, 0, sin t/2, cos t/2); MuJoCo's order
    puts w first; the frame columns are the matrix's first two; tilt is the angle from z."""
    t = 0.7
    q = about_z(t)
    assert np.allclose(q, [0.0, 0.0, np.sin(t / 2), np.cos(t / 2)])
    assert np.allclose(to_mujoco(q), [np.cos(t / 2), 0.0, 0.0, np.sin(t / 2)])
    assert np.allclose(from_mujoco(to_mujoco(q)), q)
    assert np.allclose(frame_columns(q), [np.cos(t), np.sin(t), 0, -np.sin(t), np.cos(t), 0])
    pitch = turned(np.array([0.0, 0.0, 0.0, 1.0]), np.array([0.3, 0.0, 0.0]))
    assert tilt(pitch) == pytest.approx(0.3) and tilt(q) == pytest.approx(0.0, abs=1e-9)
    # Products over leading axes, the inverse, and a matrix back to its quaternion.
    many = np.stack([about_z(0.1), about_z(0.2)])
    assert np.allclose(compose(many, about_z(0.3)), np.stack([about_z(0.4), about_z(0.5)]))
    assert np.allclose(compose(inverse(q), q), [0.0, 0.0, 0.0, 1.0])
    m = np.array([[np.cos(t), -np.sin(t), 0.0], [np.sin(t), np.cos(t), 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(from_matrix(m), q)
    # The short way round: three quarters of a turn is a quarter turn back.
    assert np.allclose(rotation_to(about_z(1.5 * np.pi), about_z(0.0)), [0, 0, -np.pi / 2])
