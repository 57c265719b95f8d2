"""The forklift's world as a bare MuJoCo model (no robosuite: there is no arm): a floor,
storage zones marked on it, pallets with fork pockets, and an articulated forklift.

The forklift is steered from the rear, as real ones are: its front (drive) axle, just
behind the mast, never slips sideways, and the rear wheels turn. So the point the forks
are fixed to moves only along the heading, and turning swings the rear out (the paper's
"forward displacement is controlled by the rear", which makes fork insertion hard). The
wheels roll without slip: the chassis' planar joints follow the kinematics of that
bicycle model through stiff velocity servos, from the measured steering angle (a hinge
with its own servo, so steering lags its command); the forks ride a slide on the mast.

Sizes are a real pallet's (EUR-like, 0.8 m square, 0.14 m high) and a small forklift's.
Everything here is geometry and XML; :mod:`nsil.envs.forklift` gives it entities and a
detector.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

PALLET_HALF = (0.4, 0.4, 0.07)
"""A pallet's box (what perception reports): 0.8 m square, 0.14 m high."""
POCKET = (0.25, 0.11)
"""Width and height of each of a pallet's two fork pockets."""
DECK = 0.03
"""The deck board's thickness: the pockets' roof, which the forks lift."""

WHEELBASE = 1.2
"""From the front (drive) axle back to the steered rear axle (m)."""
HEEL = 0.25
"""From the front axle forward to the forks' heel (the mast's face)."""
TINE = (0.9, 0.1, 0.04)
"""Each fork tine's length, width and thickness."""
TINE_GAP = 0.35
"""Between the two tines' centres (the pallet's pocket centres)."""
MAX_STEER = np.deg2rad(60.0)
MAX_SPEED = 2.5
"""m/s at a full drive command (forwards or backwards)."""
MAX_ACCEL = 1.5
"""m/s² the drive reaches its commanded speed with (a load rides the forks by friction)."""
LIFT_SPEED = 0.2
"""m/s of the forks at a full lift command."""
LIFT_RANGE = (0.0, 0.3)
"""The forks' travel: at 0 the tines' bottom is 1 cm above the floor."""
TINE_FLOOR = 0.01

SLOT = 1.0
"""Width of one bay of a storage zone (a pallet and 0.2 m between neighbours)."""
ZONE_DEPTH = 1.2
STANDOFF = 3.0
"""From the tines' tips, parked at a location, to the zone's pallet fronts."""
TIMESTEP = 0.005


@dataclass(frozen=True)
class Layout:
    """Where the zones, bays and parking poses are for ``locations`` zones of ``bays``
    bays each (every zone can hold every pallet: the domain lets pallets share a zone)."""

    locations: int
    bays: int

    @property
    def pitch(self) -> float:
        """Between neighbouring zones' centres."""
        return self.bays * SLOT + 1.0

    def zone(self, k: int) -> NDArray[np.float64]:
        """Zone ``k``'s (from 0) centre on the floor."""
        return np.array([(k - (self.locations - 1) / 2) * self.pitch, 0.0, 0.0])

    def zone_half(self) -> tuple[float, float, float]:
        return (self.bays * SLOT / 2, ZONE_DEPTH / 2, 0.0)

    def bay(self, k: int, j: int) -> NDArray[np.float64]:
        """Bay ``j`` of zone ``k``: where a pallet stored there stands (centre, floor)."""
        offset = np.array([(j - (self.bays - 1) / 2) * SLOT, 0.0, 0.0])
        return np.asarray(self.zone(k) + offset, dtype=np.float64)

    @property
    def park_y(self) -> float:
        """The front axle's y when parked before a zone, facing it."""
        return -(PALLET_HALF[1] + STANDOFF + HEEL + TINE[0])

    def park(self, k: int) -> NDArray[np.float64]:
        """The parking pose before zone ``k``: front axle x, y and heading (facing +y)."""
        return np.array([self.zone(k)[0], self.park_y, np.pi / 2])

    @property
    def aisle_y(self) -> float:
        """The line the forklift drives along between zones (front axle)."""
        return self.park_y - 1.3

    def extent(self) -> tuple[float, float, float, float]:
        """x min, x max, y min, y max of everything a task uses."""
        half = self.zone(self.locations - 1)[0] + self.bays * SLOT / 2 + 1.5
        return -half, half, self.aisle_y - 2.2, ZONE_DEPTH / 2 + 0.5


def _box(name: str, pos: tuple[float, ...], half: tuple[float, ...], rgba: str, **kw: str) -> str:
    extra = "".join(f' {k}="{v}"' for k, v in kw.items())
    p = " ".join(f"{x:.4f}" for x in pos)
    h = " ".join(f"{x:.4f}" for x in half)
    return f'<geom name="{name}" type="box" pos="{p}" size="{h}" rgba="{rgba}"{extra}/>'


_COLOURS = ("0.85 0.55 0.25 1", "0.55 0.35 0.2 1", "0.75 0.65 0.4 1", "0.6 0.45 0.3 1")
_ZONE_COLOURS = ("0.2 0.5 0.9 1", "0.2 0.75 0.35 1", "0.9 0.75 0.2 1", "0.75 0.3 0.75 1",
                 "0.3 0.8 0.8 1")


def _pallet(name: str, colour: str) -> str:
    """Three stringers under a deck: two pockets open along the pallet's y axis (it is
    stored with them facing the aisle)."""
    hx, hy, hz = PALLET_HALF
    leg_h = (2 * hz - DECK) / 2
    stringer = (2 * hx - 2 * POCKET[0]) / 3 / 2
    xs = (-hx + stringer, 0.0, hx - stringer)
    legs = "".join(
        _box(f"{name}_leg{i}", (x, 0.0, -hz + leg_h), (stringer, hy, leg_h), colour,
             contype="3", conaffinity="3", friction="1 0.01 0.001")
        for i, x in enumerate(xs)
    )
    deck = _box(f"{name}_deck", (0.0, 0.0, hz - DECK / 2), (hx, hy, DECK / 2), colour,
                contype="3", conaffinity="3", friction="1 0.01 0.001")
    return (
        f'<body name="{name}" pos="0 0 {hz}"><freejoint name="{name}_joint"/>'
        f'<inertial pos="0 0 0" mass="20" diaginertia="1.1 1.1 2.1"/>{deck}{legs}</body>'
    )


def _forklift() -> str:
    """The chassis (its frame at the front axle's centre on the floor, x forward), the
    steered rear wheel, the mast and the forks on their slide."""
    solid = {"contype": "2", "conaffinity": "2"}
    ghost = {"contype": "0", "conaffinity": "0"}
    body = _box("chassis", (-0.7, 0.0, 0.55), (0.8, 0.5, 0.4), "0.95 0.7 0.1 1", **solid)
    guard = _box("guard", (-0.55, 0.0, 1.6), (0.45, 0.45, 0.03), "0.2 0.2 0.2 1", **ghost)
    mast = _box("mast", (HEEL - 0.05, 0.0, 1.05), (0.05, 0.4, 0.95), "0.3 0.3 0.3 1", **solid)
    wheels = "".join(
        f'<geom name="wheel_{s}" type="cylinder" pos="0 {y} 0.25" size="0.25 0.08" '
        f'euler="1.5708 0 0" rgba="0.1 0.1 0.1 1" contype="0" conaffinity="0"/>'
        for s, y in (("left", 0.45), ("right", -0.45))
    )
    tines = "".join(
        _box(f"tine_{s}", (HEEL + TINE[0] / 2, y, TINE[2] / 2), (TINE[0] / 2, TINE[1] / 2,
             TINE[2] / 2), "0.25 0.25 0.25 1", friction="1.2 0.01 0.001", **solid)
        for s, y in (("left", TINE_GAP / 2), ("right", -TINE_GAP / 2))
    )
    carriage = _box("carriage", (HEEL + 0.02, 0.0, 0.3), (0.02, 0.38, 0.3), "0.35 0.35 0.35 1",
                    **solid)
    lo, hi = LIFT_RANGE
    return f"""
<body name="forklift" pos="0 0 0">
  <joint name="drive_x" type="slide" axis="1 0 0" damping="0"/>
  <joint name="drive_y" type="slide" axis="0 1 0" damping="0"/>
  <joint name="heading" type="hinge" axis="0 0 1" damping="0"/>
  <inertial pos="-0.6 0 0.5" mass="2500" diaginertia="800 900 900"/>
  {body}{guard}{mast}{wheels}
  <body name="rear_axle" pos="{-WHEELBASE} 0 0.2">
    <joint name="steer" type="hinge" axis="0 0 1" range="{-MAX_STEER} {MAX_STEER}"
           damping="5"/>
    <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
    <geom name="rear_wheel" type="cylinder" size="0.2 0.1" euler="1.5708 0 0"
          rgba="0.1 0.1 0.1 1" contype="0" conaffinity="0"/>
  </body>
  <body name="forks" pos="0 0 {TINE_FLOOR}">
    <joint name="lift" type="slide" axis="0 0 1" range="{lo} {hi}" damping="2000"/>
    <inertial pos="{HEEL + 0.3} 0 0.1" mass="60" diaginertia="5 5 5"/>
    {tines}{carriage}
    <site name="heel" pos="{HEEL} 0 {TINE[2]}" size="0.02"/>
  </body>
</body>"""


def model_xml(layout: Layout, pallets: int) -> str:
    """The MJCF of a warehouse with ``layout``'s zones and ``pallets`` pallets (placed by
    the environment at each reset), and a camera looking down on all of it."""
    x0, x1, y0, y1 = layout.extent()
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    lo, hi = LIFT_RANGE
    height = span / (2 * np.tan(np.deg2rad(22.5))) + 1.0
    zones = "".join(
        f'<body name="location{k + 1}" pos="{layout.zone(k)[0]:.4f} 0 0">'
        + _box(f"location{k + 1}_mark", (0.0, 0.0, 0.001), (*layout.zone_half()[:2], 0.001),
               _ZONE_COLOURS[k % len(_ZONE_COLOURS)], contype="0", conaffinity="0")
        + "</body>"
        for k in range(layout.locations)
    )
    stock = "".join(
        _pallet(f"pallet{i + 1}", _COLOURS[i % len(_COLOURS)]) for i in range(pallets)
    )
    return f"""
<mujoco model="warehouse">
  <compiler angle="radian"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic"/>
  <visual><global offwidth="512" offheight="512"/></visual>
  <worldbody>
    <light pos="{cx} {cy} 12" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="{span} {span} 0.1" pos="{cx} {cy} 0"
          rgba="0.82 0.82 0.8 1" contype="1" conaffinity="1" friction="0.8 0.01 0.001"/>
    <camera name="above" pos="{cx:.3f} {cy:.3f} {height:.3f}" xyaxes="1 0 0 0 1 0"
            fovy="45"/>
    {zones}{_forklift()}{stock}
  </worldbody>
  <actuator>
    <velocity name="drive_x" joint="drive_x" kv="250000"/>
    <velocity name="drive_y" joint="drive_y" kv="250000"/>
    <velocity name="heading" joint="heading" kv="90000"/>
    <position name="steer" joint="steer" kp="400" kv="20" ctrlrange="{-MAX_STEER} {MAX_STEER}"/>
    <position name="lift" joint="lift" kp="200000" kv="8000" ctrlrange="{lo} {hi}"/>
  </actuator>
</mujoco>"""
