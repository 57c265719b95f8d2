"""The kitchen: a stove with a push button (its burner shows whether it is lit), a pot with
a handle, bread, a serving area and the table.

Bread cooks only when it has stayed in the pot, on the lit stove, for ``cook_seconds`` in
a row (the paper's temporal WAIT). The cook time is longer than the time any other skill
keeps those conditions up (at most about 4 s, while reaching for bread in the pot), so
only waiting cooks.

Skills: MOVE(bread or pot, from, to) between the places that can hold it (bread: table,
pot, serving area; pot: table, stove), TURNON and TURNOFF (press the button; entities: the
stove), WAIT (hold still until the bread looks done; entities: the bread).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.envs.base import Atom, Config, Skill
from nsil.envs.blocks import TABLE, TOUCH, BlocksEnv, tilted
from nsil.envs.options import check
from nsil.envs.scene import TABLE_OFFSET, Box, Part, SceneSpec

BREAD_HALF = (0.03, 0.02, 0.018)
POT_INNER = 0.068
"""Half the inner width of the pot."""
POT_WALL = 0.006
POT_HALF_H = 0.03
POT_HANDLE = (0.035, 0.008, 0.006)
FINGER = 0.012
"""How far (m) a finger reaches beyond its pad's centre, to the side and below."""
STOVE_HALF = (0.08, 0.08, 0.01)
SERVING_HALF = (0.07, 0.07, 0.005)
BUTTON_HALF = (0.02, 0.02, 0.012)
PRESSED = -0.007
"""Button travel (m) at which the switch flips."""
RELEASED = -0.003
"""Button travel (m) the button must come back above before the switch flips again, as a
real push switch clicks once per press: a hand resting on the button near :data:`PRESSED`
(the IIWA's closed fingertips reach a centimetre below its pads) would otherwise flip the
stove back and forth with every tremble."""
RAW = (0.93, 0.8, 0.55, 1.0)
DONE = (0.45, 0.25, 0.1, 1.0)
BURNER_OFF = (0.25, 0.25, 0.25, 1.0)
BURNER_ON = (0.95, 0.25, 0.1, 1.0)

HOLDS = {"bread": ("table", "pot", "serving-area"), "pot": ("table", "stove")}


def pot_parts() -> tuple[Part, ...]:
    o = POT_INNER + POT_WALL / 2
    h = POT_HALF_H
    full = POT_INNER + POT_WALL
    return (
        Part((0.0, 0.0, -h + POT_WALL / 2), (full, full, POT_WALL / 2)),  # floor
        Part((o, 0.0, 0.0), (POT_WALL / 2, full, h)),
        Part((-o, 0.0, 0.0), (POT_WALL / 2, full, h)),
        Part((0.0, o, 0.0), (POT_INNER, POT_WALL / 2, h)),
        Part((0.0, -o, 0.0), (POT_INNER, POT_WALL / 2, h)),
        Part((full + POT_HANDLE[0], 0.0, h - POT_HANDLE[2]), POT_HANDLE),
    )


class KitchenEnv(BlocksEnv):
    name = "kitchen"
    labels = ("MOVE", "TURNON", "TURNOFF", "WAIT")

    def __init__(self, cook_seconds: float = 8.0, seed: int | None = None, **kw: Any) -> None:
        given = {"cook_seconds": cook_seconds, "seed": seed, **kw}
        self.cook_seconds = float(check(self.name, given)["cook_seconds"])
        self.movable = ("bread", "pot")
        self.places = ("table", "stove", "serving-area")
        self.entities = ("bread", "pot", "stove", "serving-area", "table")
        self.stove_on = False
        self.exposure = 0.0
        self.cooked = False
        self._was_pressed = False
        z = TABLE_OFFSET[2]
        self.fixed_pos = {
            # Close to the robot: reaching far and high stretches the Panda's elbow to its
            # joint limit, where the OSC controller cannot pull the hand back. The button is
            # on the stove's side away from the pot's handle: the hand is 20 cm wide, and
            # pressing a button next to the handle knocked the pot over.
            "stove": np.array([-0.04, 0.23, z + STOVE_HALF[2]]),
            "serving-area": np.array([-0.04, -0.23, z + SERVING_HALF[2]]),
            "button": np.array([-0.19, 0.24, z + BUTTON_HALF[2]]),
        }
        super().__init__(seed, **kw)

    def scene_spec(self) -> SceneSpec:
        boxes = [
            Box("bread", BREAD_HALF, RAW, density=200.0),
            Box(
                "pot",
                (POT_INNER + POT_WALL, POT_INNER + POT_WALL, POT_HALF_H),
                (0.3, 0.32, 0.36, 1.0),
                parts=pot_parts(),
                density=250.0,
            ),
            Box("stove", STOVE_HALF, BURNER_OFF, fixed=True, pos=tuple(self.fixed_pos["stove"])),
            Box(
                "serving-area",
                SERVING_HALF,
                (0.9, 0.9, 0.95, 1.0),
                fixed=True,
                pos=tuple(self.fixed_pos["serving-area"]),
            ),
            Box(
                "button",
                BUTTON_HALF,
                (0.8, 0.1, 0.1, 1.0),
                button=True,
                pos=tuple(self.fixed_pos["button"]),
            ),
        ]
        for b in boxes:
            self.boxes[b.name] = b
        return SceneSpec(boxes)

    # --- the stove and the cook timer -----------------------------------------------------
    def after_step(self) -> None:
        travel = self.scene.joint_position("button")
        if travel < PRESSED and not self._was_pressed:
            self._set_stove(not self.stove_on)
            self._was_pressed = True
        elif travel > RELEASED:
            self._was_pressed = False
        config = self._places()
        if (
            self.stove_on
            and config.get("pot") == "stove"
            and config.get("bread") == "pot"
            and not self.cooked
        ):
            self.exposure += self.scene.control_timestep
            if self.exposure >= self.cook_seconds:
                self._set_cooked(True)
        else:
            self.exposure = 0.0

    def _set_stove(self, on: bool) -> None:
        self.stove_on = on
        self.scene.set_rgba("stove", BURNER_ON if on else BURNER_OFF)

    def _set_cooked(self, cooked: bool) -> None:
        self.cooked = cooked
        self.scene.set_rgba("bread", DONE if cooked else RAW)

    def doneness(self) -> float:
        return 1.0 if self.cooked else self.exposure / self.cook_seconds

    def extra_obs(self) -> dict[str, NDArray[Any]]:
        """``stove_on`` (the burner's light) and ``bread_doneness`` (its colour, 0-1)."""
        return {
            "stove_on": np.array([float(self.stove_on)]),
            "bread_doneness": np.array([self.doneness()]),
        }

    def extra_state(self) -> NDArray[Any]:
        return np.array(
            [float(self.stove_on), self.exposure, float(self.cooked), float(self._was_pressed)]
        )

    def set_extra_state(self, values: NDArray[Any]) -> None:
        self._set_stove(bool(values[0]))
        self.exposure = float(values[1])
        self._set_cooked(bool(values[2]))
        self._was_pressed = bool(values[3])

    # --- geometry -------------------------------------------------------------------------
    def top(self, name: str) -> NDArray[Any]:
        """The pot's top is its floor, where bread goes."""
        if name == "pot":
            pos, _ = self.scene.pose("pot")
            floor: NDArray[Any] = pos + np.array([0.0, 0.0, -POT_HALF_H + POT_WALL])
            return floor
        return super().top(name)

    def release_height(self, name: str, target: str) -> float:
        """Into the pot, bread is let go just above its floor unless the open fingers
        (:attr:`~nsil.envs.arms.Arm.open_half`, plus a finger's thickness and the carry's
        miss) would not fit inside its walls: a Robotiq hand, opening down there, wedges
        against them and carries the pot off. Then it is let go with its bottom above
        the rim and drops in."""
        low = super().release_height(name, target)
        if target != "pot" or self.arm.open_half + FINGER + 0.015 < POT_INNER:
            return low
        pos, _ = self.scene.pose("pot")
        return max(low, float(pos[2] + POT_HALF_H + self.half(name)[2] + FINGER))

    def highest(self, carried: str) -> float:
        tops = [TABLE_OFFSET[2] + 2 * POT_HALF_H + 0.01, TABLE_OFFSET[2] + 0.03]
        if carried != "pot":
            pos, _ = self.scene.pose("pot")
            tops.append(float(pos[2] + POT_HALF_H))
        return float(max(tops))

    def grasp_offset(self, name: str) -> NDArray[Any]:
        if name == "pot":
            r = POT_INNER + POT_WALL + 0.02
            return np.array([r, 0.0, POT_HALF_H - POT_HANDLE[2] + 0.002])
        return np.zeros(3)

    def place_xy(self, place: str) -> NDArray[Any]:
        xy: NDArray[Any] = self.fixed_pos[place][:2].copy()
        return xy

    def _footprint(self, name: str, xy: NDArray[Any]) -> tuple[NDArray[Any], NDArray[Any]]:
        """The table area an object covers at ``xy`` (the pot's handle included)."""
        if name == "pot":
            full = POT_INNER + POT_WALL
            lo, hi = np.array([-full, -full]), np.array([full + 2 * POT_HANDLE[0], full])
        else:
            lo, hi = -np.array(BREAD_HALF[:2]), np.array(BREAD_HALF[:2])
        return xy + lo, xy + hi

    def spot_for(self, name: str, others: dict[str, NDArray[Any]]) -> NDArray[Any]:
        """A free spot in the middle of the table for ``name``, 2 cm clear of the others'
        footprints (the hand must reach the bread without touching the pot's handle)."""
        # The pot's handle (its grasp) stays within easy reach of the arm.
        # Each has its own area, so that one never blocks the other: the pot's (its handle
        # within easy reach, off the stove's and serving area's edges) and, nearer the
        # robot, the bread's.
        x_range, y_half = ((-0.12, 0.0), 0.05) if name == "pot" else ((-0.28, -0.22), 0.1)
        for _ in range(2000):
            xy = np.array([self.rng.uniform(*x_range), self.rng.uniform(-y_half, y_half)])
            lo, hi = self._footprint(name, xy)
            if all(
                np.any(hi + 0.02 < olo) or np.any(ohi + 0.02 < lo)
                for olo, ohi in (self._footprint(o, oxy) for o, oxy in others.items())
            ):
                return xy
        raise RuntimeError(f"no free spot on the table for {name!r}")

    # --- the detector ---------------------------------------------------------------------
    def _places(self) -> dict[str, str]:
        """Where the bread and the pot are: a place name, ``lifted`` or ``tilted``."""
        out = {}
        pot, _ = self.scene.pose("pot")
        for name in self.movable:
            pos, quat = self.scene.pose(name)
            if tilted(quat):
                out[name] = "tilted"
                continue
            bottom = pos[2] - self.half(name)[2]
            if (
                name == "bread"
                and np.all(np.abs(pos[:2] - pot[:2]) < POT_INNER)
                and (abs(bottom - (pot[2] - POT_HALF_H + POT_WALL)) < TOUCH)
            ):
                out[name] = "pot"
                continue
            where = "lifted"
            for place in ("stove", "serving-area"):
                p = self.fixed_pos[place]
                h = self.half(place)
                if np.all(np.abs(pos[:2] - p[:2]) < h[:2]) and abs(bottom - p[2] - h[2]) < TOUCH:
                    where = place
            if where == "lifted" and abs(bottom - TABLE_OFFSET[2]) < TOUCH:
                where = TABLE
            out[name] = where
        return out

    def detect(self) -> Config:
        atoms: list[Atom] = []
        for name, where in self._places().items():
            atoms.append((where, name) if where in ("lifted", "tilted") else ("on", name, where))
        if self.stove_on:
            atoms.append(("stove-on",))
        if self.cooked:
            atoms.append(("cooked", "bread"))
        return Config.of(atoms)

    # --- resets and skills ----------------------------------------------------------------
    def arrange(self, config: Config) -> None:
        on = {a[1]: a[2] for a in config.atoms if a[0] == "on"}
        for name in self.movable:
            if name not in on:
                raise ValueError(f"configuration puts {name!r} nowhere: {config}")
        z = TABLE_OFFSET[2]
        if on["pot"] == "stove":
            pot = np.array([*self.fixed_pos["stove"][:2], z + 2 * STOVE_HALF[2] + POT_HALF_H])
        else:
            pot = np.array([*self.spot_for("pot", {}), z + POT_HALF_H])
        self.scene.place("pot", pot + np.array([0, 0, 0.001]))
        if on["bread"] == "pot":
            bread = pot + np.array([0.0, 0.0, -POT_HALF_H + POT_WALL + BREAD_HALF[2]])
        elif on["bread"] == "serving-area":
            p = self.fixed_pos["serving-area"]
            bread = np.array([p[0], p[1], p[2] + SERVING_HALF[2] + BREAD_HALF[2]])
        else:
            others = {"pot": pot[:2]} if on["pot"] == TABLE else {}
            bread = np.array([*self.spot_for("bread", others), z + BREAD_HALF[2]])
        self.scene.place("bread", bread + np.array([0, 0, 0.002]))
        self._set_stove(config.holds("stove-on"))
        self._set_cooked(config.holds("cooked", "bread"))
        self.exposure = 0.0
        self._was_pressed = False

    def initial_config(self) -> Config:
        return Config.of([("on", "bread", TABLE), ("on", "pot", TABLE)])

    def random_config(self) -> Config:
        atoms: list[Atom] = [
            ("on", "bread", str(self.rng.choice(HOLDS["bread"]))),
            ("on", "pot", str(self.rng.choice(HOLDS["pot"]))),
        ]
        if self.rng.random() < 0.5:
            atoms.append(("stove-on",))
        if self.rng.random() < 0.5:
            atoms.append(("cooked", "bread"))
        return Config.of(atoms)

    def skills(self, config: Config) -> list[Skill]:
        on = {a[1]: a[2] for a in config.atoms if a[0] == "on"}
        out = [
            Skill("MOVE", (x, on[x], to))
            for x in self.movable
            for to in HOLDS[x]
            if to != on.get(x)
        ]
        out.append(Skill("TURNOFF" if config.holds("stove-on") else "TURNON", ("stove",)))
        if (
            config.holds("stove-on")
            and on.get("pot") == "stove"
            and on.get("bread") == "pot"
            and not config.holds("cooked", "bread")
        ):
            out.append(Skill("WAIT", ("bread",)))
        return out

    def expected(self, config: Config, skill: Skill) -> Config:
        atoms = set(config.atoms)
        if skill.label == "MOVE":
            return super().expected(config, skill)
        if skill.label == "TURNON":
            atoms.add(("stove-on",))
        elif skill.label == "TURNOFF":
            atoms.discard(("stove-on",))
        elif skill.label == "WAIT":
            atoms.add(("cooked", "bread"))
        return Config(frozenset(atoms))

    pressed_at = PRESSED

    def button_top(self, name: str) -> NDArray[Any]:
        top: NDArray[Any] = self.fixed_pos[name] + np.array([0.0, 0.0, BUTTON_HALF[2]])
        return top

    def awaited(self, skill: Skill) -> Any:
        """What a person waiting would watch for: the bread looking done."""
        return lambda: self.cooked

    def drop_spot(self, obj: str) -> NDArray[Any]:
        places = self._places()
        others = {
            m: self.scene.pose(m)[0][:2] for m in self.movable if m != obj and places[m] == TABLE
        }
        return self.spot_for(obj, others)
