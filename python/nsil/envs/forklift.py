"""The paper's forklift domains on a bare MuJoCo warehouse (:mod:`nsil.envs.warehouse`):
``pallet-storage`` (n pallets, m storage zones: MOVE between zones, LOAD, UNLOAD; the
appendix's Multiple Pallets Storage) and ``forklift`` (one pallet, one zone: LOAD and
UNLOAD, the paper's one-skill Loading/Unloading task).

Robosuite has no vehicle, so these environments run MuJoCo directly and replace the
robosuite half of :class:`~nsil.envs.base.Env` (scene, stepping, state, rendering); the
pipeline sees the same interface. The "hand" of the observation is the forks: ``eef_pos``
the heel of the tines (at their top face), ``eef_quat`` the forklift's heading, and the two
tool joints (``gripper_qpos``) the forks' height and the steering angle. Actions are drive
speed, steering angle and fork lift speed (:data:`nsil.actions.FORKLIFT`), none of them a
motion of the tool along a world axis.

A zone holds any number of pallets side by side (the learned domain lets pallets share a
location), one bay each; each zone's observation includes where its next free bay is
(``locationK_bay``), as a warehouse system would report it, so a learned UNLOAD sees
where to put the pallet down.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.actions import FORKLIFT, ActionLayout
from nsil.envs.base import HALF, Config, Env, Skill
from nsil.envs.options import check
from nsil.envs.warehouse import (
    HEEL,
    LIFT_RANGE,
    LIFT_SPEED,
    MAX_ACCEL,
    MAX_SPEED,
    MAX_STEER,
    PALLET_HALF,
    SLOT,
    TIMESTEP,
    TINE,
    TINE_FLOOR,
    WHEELBASE,
    Layout,
    model_xml,
)
from nsil.rotations import about_z, from_mujoco, tilt, to_mujoco

CARRY = 0.2
"""The forks' height (above their lowest) while a pallet is carried: its bottom then clears
the floor by 9 cm."""
PARK_TOL = 0.35
"""How far (m) the front axle may be from a parking point, and ..."""
PARK_ANGLE = np.deg2rad(15.0)
"""... the heading from facing the zone, for the forklift to be at that location."""


class PalletStorageEnv(Env):
    """``pallets`` pallets and ``locations`` storage zones; ``jitter`` (m) displaces each
    zone from its nominal place at every reset (pallets stand in their bays up to 3 cm and
    2 degrees off, the forklift parks up to 5 cm and 3 degrees off)."""

    name = "pallet-storage"
    labels: tuple[str, ...] = ("MOVE", "LOAD", "UNLOAD")
    frames: tuple[str, ...] = ()

    def __init__(
        self,
        pallets: int = 2,
        locations: int = 2,
        jitter: float = 0.1,
        seed: int | None = None,
        control_freq: int = 20,
    ) -> None:
        given = {"pallets": pallets, "locations": locations, "jitter": jitter}
        v = check(self.name, {**given, "seed": seed, "control_freq": control_freq})
        self._setup(v["pallets"], v["locations"], v["jitter"], seed, v["control_freq"])

    def _setup(
        self, pallets: int, locations: int, jitter: float, seed: int | None, freq: int
    ) -> None:
        from nsil.envs.robosuite_setup import choose_gl

        choose_gl()
        import mujoco

        self.pallets = tuple(f"pallet{i}" for i in range(1, pallets + 1))
        self.locations = tuple(f"location{k}" for k in range(1, locations + 1))
        self.entities = self.pallets + self.locations
        self.jitter = jitter
        self.layout = Layout(locations, bays=pallets)
        self.rng = np.random.default_rng(seed)
        self.model = mujoco.MjModel.from_xml_string(model_xml(self.layout, pallets))
        self.data = mujoco.MjData(self.model)
        self.substeps = max(1, round(1.0 / (freq * TIMESTEP)))
        self._mj = mujoco
        self._ids = {
            n: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, n)
            for n in (*self.entities, "forklift")
        }
        joint = mujoco.mjtObj.mjOBJ_JOINT
        self._joint = {
            n: int(self.model.jnt_qposadr[mujoco.mj_name2id(self.model, joint, n)])
            for n in ("drive_x", "drive_y", "heading", "steer", "lift")
        }
        self._heel = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "heel")
        self._speed = 0.0
        self._lift = 0.0
        self.steps = 0
        self.step_seconds = 0.0
        self._last: dict[str, NDArray[Any]] = {}
        self._renderer: Any = None
        self._halves: dict[str, NDArray[Any]] | None = None
        self.scene = None

    @property
    def actions(self) -> ActionLayout:
        return FORKLIFT

    # --- geometry --------------------------------------------------------------------
    def zone(self, location: str) -> NDArray[Any]:
        """Zone ``location``'s centre now (displaced at each reset)."""
        return np.array(self.model.body_pos[self._ids[location]], dtype=float)

    def park(self, location: str) -> NDArray[Any]:
        """The front axle's parking pose (x, y, heading) before ``location``."""
        return np.array([self.zone(location)[0], self.zone(location)[1] + self.layout.park_y,
                         np.pi / 2])

    def bays(self, location: str) -> list[NDArray[Any]]:
        """The centres of ``location``'s bays, on the floor."""
        k = self.locations.index(location)
        shift = self.zone(location) - self.layout.zone(k)
        return [self.layout.bay(k, j) + shift for j in range(self.layout.bays)]

    def vehicle(self) -> NDArray[Any]:
        """The front axle's x, y and the heading (rad) now."""
        q = self.data.qpos
        return np.array([q[self._joint[n]] for n in ("drive_x", "drive_y", "heading")])

    def pallet_pose(self, pallet: str) -> tuple[NDArray[Any], NDArray[Any]]:
        i = self._ids[pallet]
        return np.array(self.data.xpos[i]), from_mujoco(np.array(self.data.xquat[i]))

    def free_bay(self, location: str) -> NDArray[Any]:
        """The first bay of ``location`` no pallet stands in (its centre, on the floor)."""
        taken = [self.pallet_pose(p)[0][:2] for p in self.pallets]
        for bay in self.bays(location):
            if all(np.linalg.norm(bay[:2] - t) > 0.5 for t in taken):
                return bay
        return self.bays(location)[-1]

    def carried_offset(self, pallet: str) -> float:
        """How far ahead of the front axle, along the heading, ``pallet``'s centre is."""
        x, y, th = self.vehicle()
        pos, _ = self.pallet_pose(pallet)
        return float((pos[0] - x) * np.cos(th) + (pos[1] - y) * np.sin(th))

    # --- the detector ------------------------------------------------------------------
    def _on_forks(self, pallet: str) -> bool:
        x, y, th = self.vehicle()
        pos, _ = self.pallet_pose(pallet)
        along = (pos[0] - x) * np.cos(th) + (pos[1] - y) * np.sin(th)
        across = -(pos[0] - x) * np.sin(th) + (pos[1] - y) * np.cos(th)
        lifted = pos[2] - PALLET_HALF[2] > 0.04
        return bool(lifted and HEEL < along < HEEL + TINE[0] + 0.2 and abs(across) < 0.3)

    def _stored_at(self, pallet: str) -> str | None:
        pos, quat = self.pallet_pose(pallet)
        if pos[2] - PALLET_HALF[2] > 0.02 or tilt(quat) > np.deg2rad(10.0):
            return None
        hx, hy, _ = self.layout.zone_half()
        for loc in self.locations:
            d = pos[:2] - self.zone(loc)[:2]
            if abs(d[0]) < hx and abs(d[1]) < hy + 0.2:
                return loc
        return None

    def _parked_at(self) -> str | None:
        x, y, th = self.vehicle()
        for loc in self.locations:
            px, py, pth = self.park(loc)
            turn = (th - pth + np.pi) % (2 * np.pi) - np.pi
            if np.hypot(x - px, y - py) < PARK_TOL and abs(turn) < PARK_ANGLE:
                return loc
        return None

    def detect(self) -> Config:
        atoms: list[tuple[str, ...]] = []
        at = self._parked_at()
        for loc in self.locations:
            atoms.append(("forklift-at", loc) if loc == at else ("free-location", loc))
        loaded = False
        for p in self.pallets:
            if self._on_forks(p):
                atoms.append(("loaded", p))
                loaded = True
            elif (stored := self._stored_at(p)) is not None:
                atoms.append(("at", p, stored))
        if not loaded:
            atoms.append(("free-forklift",))
        return Config.of(atoms)

    # --- configurations ----------------------------------------------------------------
    def initial_config(self) -> Config:
        """The reference task's start (:func:`nsil.reference.forklift`): the forklift empty
        at ``location1``, pallet i at location i (modulo their count)."""
        m = len(self.locations)
        return self._config(self.locations[0],
                            {p: self.locations[i % m] for i, p in enumerate(self.pallets)})

    def _config(self, at: str, where: dict[str, str | None]) -> Config:
        """``where``: each pallet's zone, or None for the one on the forks."""
        atoms: list[tuple[str, ...]] = [
            ("forklift-at", x) if x == at else ("free-location", x) for x in self.locations
        ]
        for p, loc in where.items():
            atoms.append(("loaded", p) if loc is None else ("at", p, loc))
        if all(loc is not None for loc in where.values()):
            atoms.append(("free-forklift",))
        return Config.of(atoms)

    def random_config(self) -> Config:
        at = self.locations[int(self.rng.integers(len(self.locations)))]
        where: dict[str, str | None] = {
            p: self.locations[int(self.rng.integers(len(self.locations)))] for p in self.pallets
        }
        if self.rng.random() < 0.5:
            where[self.pallets[int(self.rng.integers(len(self.pallets)))]] = None
        return self._config(at, where)

    def _parse(self, config: Config) -> tuple[str, dict[str, str | None]]:
        at = [a[1] for a in config.atoms if a[0] == "forklift-at"]
        where: dict[str, str | None] = {}
        for a in config.atoms:
            if a[0] == "at":
                where[a[1]] = a[2]
            elif a[0] == "loaded":
                where[a[1]] = None
        if len(at) != 1 or set(where) != set(self.pallets):
            raise ValueError(f"{self.name}: not a configuration of this scene: {config}")
        if sum(loc is None for loc in where.values()) > 1:
            raise ValueError(f"{self.name}: the forks carry one pallet at most: {config}")
        return at[0], where

    def skills(self, config: Config) -> list[Skill]:
        at, where = self._parse(config)
        loaded = [p for p, loc in where.items() if loc is None]
        out = [Skill("MOVE", (to, at)) for to in self.locations if to != at]
        if loaded:
            out.append(Skill("UNLOAD", (loaded[0], at)))
        else:
            out += [Skill("LOAD", (p, at)) for p, loc in where.items() if loc == at]
        return out

    def expected(self, config: Config, skill: Skill) -> Config:
        at, where = self._parse(config)
        if skill.label == "MOVE":
            return self._config(skill.entities[0], where)
        pallet, loc = skill.entities
        where = dict(where)
        where[pallet] = None if skill.label == "LOAD" else loc
        return self._config(at, where)

    # --- simulation ----------------------------------------------------------------------
    def arrange(self, config: Config) -> None:
        at, where = self._parse(config)
        rng = self.rng
        for k, loc in enumerate(self.locations):
            shift = np.zeros(3)
            shift[:2] = rng.uniform(-self.jitter, self.jitter, 2)
            self.model.body_pos[self._ids[loc]] = self.layout.zone(k) + shift
        px, py, pth = self.park(at)
        pose = (px + rng.uniform(-0.05, 0.05), py + rng.uniform(-0.05, 0.05),
                pth + rng.uniform(-1, 1) * np.deg2rad(3.0))
        q = self.data.qpos
        for n, v in zip(("drive_x", "drive_y", "heading"), pose, strict=True):
            q[self._joint[n]] = v
        q[self._joint["steer"]] = 0.0
        loaded = [p for p, loc in where.items() if loc is None]
        self._lift = CARRY if loaded else LIFT_RANGE[0]
        q[self._joint["lift"]] = self._lift
        for loc in self.locations:
            mine = [p for p in self.pallets if where[p] == loc]
            bays = self.bays(loc)
            for p, j in zip(mine, rng.permutation(len(bays))[: len(mine)], strict=False):
                xy = bays[j][:2] + rng.uniform(-0.03, 0.03, 2)
                yaw = np.pi / 2 + rng.uniform(-1, 1) * np.deg2rad(2.0)
                self._place(p, np.array([*xy, PALLET_HALF[2] + 0.001]), yaw)
        for p in loaded:
            _, _, th = pose
            ahead = HEEL + 0.03 + PALLET_HALF[0]
            centre = np.array([pose[0] + ahead * np.cos(th), pose[1] + ahead * np.sin(th),
                               TINE_FLOOR + CARRY + TINE[2] + 0.001
                               - (2 * PALLET_HALF[2] - 0.03) + PALLET_HALF[2]])
            self._place(p, centre, th)

    def _place(self, pallet: str, pos: NDArray[Any], yaw: float) -> None:
        """A pallet's free joint at ``pos`` turned ``yaw`` about the vertical (its pockets
        then open along the heading ``yaw``)."""
        j = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_JOINT, f"{pallet}_joint")
        a = int(self.model.jnt_qposadr[j])
        self.data.qpos[a : a + 3] = pos
        self.data.qpos[a + 3 : a + 7] = to_mujoco(about_z(yaw - np.pi / 2))
        d = int(self.model.jnt_dofadr[j])
        self.data.qvel[d : d + 6] = 0.0

    def reset(self, config: Config | None = None) -> dict[str, NDArray[Any]]:
        self._mj.mj_resetData(self.model, self.data)
        self._speed = 0.0
        self.arrange(config if config is not None else self.random_config())
        self._mj.mj_forward(self.model, self.data)
        for _ in range(10):
            self._advance(self.actions.still())
        return self._observe()

    def _advance(self, action: NDArray[Any]) -> None:
        """One control step: the drive toward its commanded speed (at most
        :data:`MAX_ACCEL`), the steering and fork servos' targets, and the chassis' planar
        joints driven along the rear-steered bicycle model at every physics step."""
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        dt = TIMESTEP
        self.data.ctrl[3] = a[1] * MAX_STEER
        self._lift = float(np.clip(self._lift + a[2] * LIFT_SPEED * dt * self.substeps,
                                   *LIFT_RANGE))
        self.data.ctrl[4] = self._lift
        for _ in range(self.substeps):
            goal = a[0] * MAX_SPEED
            self._speed += float(np.clip(goal - self._speed, -MAX_ACCEL * dt, MAX_ACCEL * dt))
            th = self.data.qpos[self._joint["heading"]]
            steer = self.data.qpos[self._joint["steer"]]
            self.data.ctrl[0] = self._speed * np.cos(th)
            self.data.ctrl[1] = self._speed * np.sin(th)
            self.data.ctrl[2] = -self._speed * np.tan(steer) / WHEELBASE
            self._mj.mj_step(self.model, self.data)

    def step(self, action: NDArray[Any]) -> dict[str, NDArray[Any]]:
        t0 = time.perf_counter()
        self._advance(action)
        self.step_seconds += time.perf_counter() - t0
        self.steps += 1
        return self._observe()

    @property
    def posed(self) -> tuple[str, ...]:
        """The entities, then each zone's next free bay (``locationK_bay``, a part of the
        zone: :func:`nsil.skills.oracle.parts`)."""
        return (*self.entities, *(f"{loc}_bay" for loc in self.locations))

    def half_extents(self) -> dict[str, NDArray[Any]]:
        if self._halves is None:
            zone = np.array(self.layout.zone_half())
            bay = np.array([SLOT / 2, zone[1], 0.0])
            self._halves = {e: np.array(PALLET_HALF) for e in self.pallets}
            self._halves.update({e: zone.copy() for e in self.locations})
            self._halves.update({f"{e}_bay": bay.copy() for e in self.locations})
        return {e: h.copy() for e, h in self._halves.items()}

    def _observe(self, raw: Any = None) -> dict[str, NDArray[Any]]:
        obs: dict[str, NDArray[Any]] = {}
        halves = self.half_extents()
        for e in self.pallets:
            obs[f"{e}_pos"], obs[f"{e}_quat"] = self.pallet_pose(e)
            obs[f"{e}{HALF}"] = halves[e]
        for e in self.locations:
            obs[f"{e}_pos"] = self.zone(e)
            obs[f"{e}_quat"] = np.array([0.0, 0.0, 0.0, 1.0])
            obs[f"{e}{HALF}"] = halves[e]
        for e in self.locations:
            obs[f"{e}_bay_pos"] = self.free_bay(e)
            obs[f"{e}_bay_quat"] = np.array([0.0, 0.0, 0.0, 1.0])
            obs[f"{e}_bay{HALF}"] = halves[f"{e}_bay"]
        _, _, th = self.vehicle()
        obs["eef_pos"] = np.array(self.data.site_xpos[self._heel])
        obs["eef_quat"] = about_z(float(th))
        obs["gripper_qpos"] = np.array(
            [self.data.qpos[self._joint["lift"]], self.data.qpos[self._joint["steer"]]]
        )
        self._last = obs
        return obs

    def _fixed_ids(self) -> list[int]:
        return [self._ids[loc] for loc in self.locations]

    def state(self) -> NDArray[Any]:
        """Positions, velocities, servo targets, the drive's speed and the zones' places."""
        zones = [self.model.body_pos[i].copy() for i in self._fixed_ids()]
        return np.concatenate([
            self.data.qpos, self.data.qvel, self.data.ctrl, [self._speed, self._lift],
            *zones, [self.data.time],
        ])

    def restore(self, state: NDArray[Any]) -> dict[str, NDArray[Any]]:
        nq, nv, nu = self.model.nq, self.model.nv, self.model.nu
        s = np.asarray(state, dtype=float)
        want = nq + nv + nu + 2 + 3 * len(self.locations) + 1
        if s.shape != (want,):
            raise ValueError(f"{self.name}: a saved state has {want} numbers, not {s.size}")
        self.data.qpos[:] = s[:nq]
        self.data.qvel[:] = s[nq : nq + nv]
        self.data.ctrl[:] = s[nq + nv : nq + nv + nu]
        self._speed, self._lift = float(s[nq + nv + nu]), float(s[nq + nv + nu + 1])
        off = nq + nv + nu + 2
        for k, i in enumerate(self._fixed_ids()):
            self.model.body_pos[i] = s[off + 3 * k : off + 3 * k + 3]
        self.data.time = float(s[-1])
        self._mj.mj_forward(self.model, self.data)
        return self._observe()

    def entity_kinds(self) -> dict[str, str]:
        """Pallets have free joints (``"movable"``); zones are marks on the floor."""
        return {e: "movable" if e in self.pallets else "fixed" for e in self.entities}

    def mujoco(self) -> tuple[Any, Any]:
        return self.model, self.data

    def hidden_geoms(self) -> NDArray[Any]:
        """Nothing is hidden: where the forklift stands is part of the state."""
        return np.zeros(self.model.ngeom, dtype=bool)

    def snapshot(self, size: int = 128, camera: str | None = None) -> bytes:
        from nsil.envs.render import render_png

        return render_png(self, size, camera or "above")

    def close(self) -> None:
        self.close_renderer()


class ForkliftEnv(PalletStorageEnv):
    """One pallet and one zone: the paper's Loading/Unloading task (its graph is two
    states and the LOAD and UNLOAD edges between them)."""

    name = "forklift"
    labels = ("LOAD", "UNLOAD")

    def __init__(
        self, jitter: float = 0.1, seed: int | None = None, control_freq: int = 20
    ) -> None:
        v = check(self.name, {"jitter": jitter, "seed": seed, "control_freq": control_freq})
        self._setup(1, 1, v["jitter"], seed, v["control_freq"])


__all__ = ["ForkliftEnv", "PalletStorageEnv"]
