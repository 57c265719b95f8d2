"""Demonstration datasets in zarr, one group per demonstration (as Diffusion Policy keeps
its data, by observation key).

Layout of ``X.zarr``::

    zarr.json                  attrs: format "nsil-demos", version, env, env_config
    episodes/ep_000000/        attrs: label, entities, seed, noise, steps, phases,
                               start/end/expected configurations (evaluation only), success
        obs/<key>              (T + 1, width) float64: before each action and after the last
        actions                (T, 7) float32
        start_png, end_png     uint8: the snapshot PNG bytes
        start_state, end_state float64: the simulator state (to resume from a reached state)

Writes are atomic per episode: an episode is written under ``.partial/`` and renamed into
``episodes/`` when complete, so an interrupted run leaves every finished episode readable
and no half-written one (readers never look into ``.partial/``).
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from nsil.errors import NsilError

FORMAT = "nsil-demos"
VERSION = 1


class DatasetError(NsilError):
    """A dataset that cannot be read or appended to (wrong format, other environment)."""


def _config_json(config: Any) -> list[list[str]]:
    return [list(a) for a in config.sorted()]


class Dataset:
    """A demonstration dataset on disk. ``Dataset(path, env=..., mode="a")`` creates or
    appends; ``mode="r"`` only reads."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        env: str | None = None,
        env_config: dict[str, Any] | None = None,
        mode: str = "r",
    ) -> None:
        import zarr

        self.path = Path(path)
        if mode not in ("r", "a"):
            raise ValueError(f"mode must be 'r' or 'a', not {mode!r}")
        exists = (self.path / "zarr.json").exists()
        if mode == "r" and not exists:
            raise DatasetError(f"{self.path}: no dataset here")
        if exists:
            self.root = zarr.open_group(str(self.path), mode="r" if mode == "r" else "a")
            attrs = dict(self.root.attrs)
            if attrs.get("format") != FORMAT:
                raise DatasetError(f"{self.path}: not an nsil demonstration dataset")
            if attrs.get("version") != VERSION:
                raise DatasetError(
                    f"{self.path}: dataset version {attrs.get('version')}, this nsil reads "
                    f"{VERSION}"
                )
            if env is not None and attrs.get("env") != env:
                raise DatasetError(
                    f"{self.path} holds {attrs.get('env')!r} demonstrations, not {env!r}"
                )
        else:
            if env is None:
                raise ValueError("a new dataset needs the environment's name (env=...)")
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.root = zarr.open_group(str(self.path), mode="w")
            self.root.attrs.update(
                {"format": FORMAT, "version": VERSION, "env": env, "env_config": env_config or {}}
            )
            self.root.create_group("episodes")
        self.env = str(self.root.attrs["env"])
        config = self.root.attrs.get("env_config", {})
        self.env_config: dict[str, Any] = dict(config) if isinstance(config, dict) else {}

    # --- reading ------------------------------------------------------------------------
    def names(self) -> list[str]:
        d = self.path / "episodes"
        if not d.exists():
            return []
        return sorted(p.name for p in d.iterdir() if (p / "zarr.json").exists())

    def __len__(self) -> int:
        return len(self.names())

    def __iter__(self) -> Iterator[dict[str, Any]]:
        for name in self.names():
            yield self.episode(name)

    def episode(self, name: str | int) -> dict[str, Any]:
        """One episode as plain data: ``obs`` (key -> array), ``actions``, the attributes,
        and the snapshots as PNG bytes."""
        import zarr

        if isinstance(name, int):
            name = self.names()[name]
        g = zarr.open_group(str(self.path / "episodes" / name), mode="r")
        out: dict[str, Any] = dict(g.attrs)
        out["name"] = name
        obs = g["obs"]
        assert isinstance(obs, zarr.Group)
        out["obs"] = {k: np.asarray(a[:]) for k, a in obs.arrays()}
        for k in ("actions", "start_png", "end_png", "start_state", "end_state"):
            arr = g[k]
            assert isinstance(arr, zarr.Array)
            out[k] = np.asarray(arr[:])
        for k in ("start_png", "end_png"):
            out[k] = out[k].tobytes()
        return out

    # --- writing ------------------------------------------------------------------------
    def append(self, demo: Any) -> str:
        """Writes one :class:`~nsil.demos.Demo` atomically; returns its episode name."""
        import zarr

        if demo.env != self.env:
            raise DatasetError(f"a {demo.env!r} demonstration cannot go into {self.env!r} data")
        partial = self.path / ".partial" / uuid.uuid4().hex
        partial.parent.mkdir(exist_ok=True)
        try:
            g = zarr.open_group(str(partial), mode="w")
            g.attrs.update(
                {
                    "label": demo.skill.label,
                    "entities": list(demo.skill.entities),
                    "seed": int(demo.seed),
                    "noise": demo.noise.to_dict(),
                    "steps": int(demo.steps),
                    "phases": list(demo.phases),
                    "start": _config_json(demo.start),
                    "end": _config_json(demo.end),
                    "expected": _config_json(demo.expected),
                    "success": bool(demo.success),
                }
            )
            obs = g.create_group("obs")
            for k, v in demo.obs.items():
                obs.create_array(k, data=np.asarray(v, dtype=np.float64))
            g.create_array("actions", data=np.asarray(demo.actions, dtype=np.float32))
            for k in ("start_png", "end_png"):
                g.create_array(k, data=np.frombuffer(getattr(demo, k), dtype=np.uint8).copy())
            for k in ("start_state", "end_state"):
                g.create_array(k, data=np.asarray(getattr(demo, k), dtype=np.float64))
            names = self.names()
            index = int(names[-1].split("_")[1]) + 1 if names else 0
            while True:
                name = f"ep_{index:06d}"
                try:
                    os.rename(partial, self.path / "episodes" / name)
                    return name
                except OSError:
                    if not (self.path / "episodes" / name).exists():
                        raise
                    index += 1
        finally:
            if partial.exists():
                shutil.rmtree(partial, ignore_errors=True)

    def summary(self) -> dict[str, Any]:
        """Episodes and successes per label."""
        per: dict[str, dict[str, int]] = {}
        for name in self.names():
            attrs = json.loads((self.path / "episodes" / name / "zarr.json").read_text())
            a = attrs.get("attributes", {})
            s = per.setdefault(a.get("label", "?"), {"episodes": 0, "successes": 0})
            s["episodes"] += 1
            s["successes"] += int(bool(a.get("success")))
        return per
