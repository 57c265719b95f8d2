"""Demonstration datasets in zarr, one group per demonstration (as Diffusion Policy keeps
its data, by observation key).

Layout of ``X.zarr``::

    zarr.json                  attrs: format "nsil-demos", version, env, env_config
    episodes/ep_000000/        attrs: label, entities, seed, noise, steps, phases,
                               start/end/expected configurations (evaluation only), success,
                               operations (a full-task demonstration's: label, entities,
                               start and end action of each),
                               all_chunks (every chunk file written: a missing one is damage)
        obs/<key>              (T + 1, width) float64: before each action and after the last
        actions                (T, D) float32, D: the environment's action layout
        start_png, end_png     uint8: the snapshot PNG bytes
        start_state, end_state float64: the simulator state (to resume from a reached state)

Writes are atomic per episode: an episode is written under ``.partial/`` and renamed into
``episodes/`` when complete, so an interrupted run leaves every finished episode readable
and no half-written one (readers never look into ``.partial/``). A new dataset is made only
where nothing is, and is one when its ``zarr.json`` is written (see :class:`Dataset`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import uuid
from collections.abc import Iterator
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from nsil import _json_shape as shape
from nsil._atomic import write_bytes
from nsil.errors import DatasetError, OutputError
from nsil.outputs import check_parents

if TYPE_CHECKING:
    from zarr.core.array_spec import ArrayConfigParams

__all__ = ["FORMAT", "VERSION", "Dataset", "DatasetError"]

FORMAT = "nsil-demos"
VERSION = 1
EPISODE = re.compile(r"ep_\d{6,}")
"""An episode folder's name."""
COMPLETE = "all_chunks"
"""Episode attribute: every chunk of its arrays was written (also those of only zeros, which
zarr would otherwise skip), so a missing chunk file is damage, not zeros."""


def _config_json(config: Any) -> list[list[str]]:
    return [list(a) for a in config.sorted()]


def same_setup(env: str, a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two option sets of ``env`` build the same scene: equal once the declared
    defaults fill what either leaves out (the seed aside: it varies per run)."""
    from nsil.envs.options import with_defaults

    return with_defaults(env, a) == with_defaults(env, b)


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0][:200]}" if text else type(e).__name__


def _group_attrs(folder: Path, what: str) -> dict[str, Any]:
    """The attributes in a zarr group's ``zarr.json``, which must be there and say it is a
    group."""
    meta = folder / "zarr.json"
    if not meta.is_file():
        raise DatasetError(f"{what} has no zarr.json", path=str(folder))
    value = shape.load(meta, DatasetError)
    try:
        kind = shape.field(value, "node_type", "zarr.json")
        if kind != "group":
            raise shape.Shape(f"{what} must be a zarr group, not node_type {kind!r}")
        return shape.obj(value.get("attributes", {}), "its attributes")
    except shape.Shape as e:
        raise DatasetError(str(e), path=str(meta)) from None


def _root_attrs(path: Path) -> dict[str, Any]:
    """A dataset's own attributes, checked: its format, version and environment."""
    attrs = _group_attrs(path, "the dataset")
    where = str(path / "zarr.json")
    if attrs.get("format") != FORMAT:
        raise DatasetError(
            f"not an nsil demonstration dataset (format {attrs.get('format')!r})", path=str(path)
        )
    if attrs.get("version") != VERSION:
        raise DatasetError(
            f"dataset version {attrs.get('version')!r}; this nsil reads {VERSION}", path=where
        )
    try:
        env = shape.text(shape.field(attrs, "env", "the attributes"), "env", empty=False)
        config = shape.obj(attrs.get("env_config", {}), "env_config")
    except shape.Shape as e:
        raise DatasetError(str(e), path=where) from None
    return {**attrs, "env": env, "env_config": config}


def _episode_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    """An episode's attributes, checked for what the readers use (label, entities, success,
    steps, start/end/expected configurations, phases, seed, noise)."""

    def config(key: str) -> list[list[str]]:
        atoms = shape.array(shape.field(attrs, key, "the attributes"), key)
        return [shape.texts(a, f"{key}[{i}]") for i, a in enumerate(atoms)]

    out = dict(attrs)
    out["label"] = shape.text(shape.field(attrs, "label", "the attributes"), "label", empty=False)
    out["entities"] = shape.texts(shape.field(attrs, "entities", "the attributes"), "entities")
    out["success"] = shape.flag(shape.field(attrs, "success", "the attributes"), "success")
    out["steps"] = shape.integer(shape.field(attrs, "steps", "the attributes"), "steps", 0)
    for key in ("start", "end", "expected"):
        out[key] = config(key)
    if "phases" in attrs:
        out["phases"] = shape.texts(attrs["phases"], "phases")
    if "seed" in attrs:
        out["seed"] = shape.integer(attrs["seed"], "seed")
    if "noise" in attrs:
        out["noise"] = shape.obj(attrs["noise"], "noise")
    if "operations" in attrs:
        ops: list[dict[str, Any]] = []
        for i, op in enumerate(shape.array(attrs["operations"], "operations")):
            where = f"operations[{i}]"
            ops.append({
                "label": shape.text(shape.field(op, "label", where), f"{where}.label",
                                    empty=False),
                "entities": shape.texts(shape.field(op, "entities", where), f"{where}.entities"),
                "start": shape.integer(shape.field(op, "start", where), f"{where}.start", 0),
                "end": shape.integer(shape.field(op, "end", where), f"{where}.end", 0),
            })
        if any(a["end"] != b["start"] for a, b in pairwise(ops)) or any(
            op["end"] < op["start"] for op in ops
        ) or (ops and ops[-1]["end"] > out["steps"]):
            raise shape.Shape("operations must follow each other within the episode's steps")
        out["operations"] = ops
    return out


def _read_array(folder: Path, what: str, complete: bool) -> Any:
    """The data of the zarr array in ``folder`` (``what`` names it); a missing, unreadable
    or (for a ``complete`` episode) chunk-less array is a :class:`DatasetError`."""
    import zarr

    if not (folder / "zarr.json").is_file():
        raise DatasetError(f"has no {what} array", path=str(folder.parent))
    try:
        a = zarr.open_array(str(folder), mode="r")
        if complete and a.nchunks_initialized < a.nchunks:
            lost = a.nchunks - a.nchunks_initialized
            raise DatasetError(
                f"array {what} lacks {lost} of its {a.nchunks} chunk files (deleted?)",
                path=str(folder),
            )
        return np.asarray(a[...])
    except DatasetError:
        raise
    except Exception as e:  # zarr and its codecs raise many kinds for a damaged file
        raise DatasetError(
            f"array {what} cannot be read ({_first_line(e)})", path=str(folder)
        ) from None


class Dataset:
    """A demonstration dataset on disk. ``Dataset(path, env=..., mode="a")`` appends to the
    dataset at ``path`` or creates one there; ``mode="r"`` only reads.

    A dataset is created only where nothing is: an absent path or an empty folder (its
    ``zarr.json`` is written atomically, so a failure leaves nothing half-made). Any other
    path (a folder holding other files, a file, a symbolic link, a dataset of another
    environment) is refused with a :class:`DatasetError` before anything is written.
    Reading checks what the users of an episode need, so a damaged or incomplete dataset
    is a ``DatasetError`` naming the file and why."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        env: str | None = None,
        env_config: dict[str, Any] | None = None,
        mode: str = "r",
    ) -> None:
        self.path = Path(path)
        if mode not in ("r", "a"):
            raise DatasetError(f"mode must be 'r' or 'a', not {mode!r}", path=str(self.path))
        if mode == "r":
            if not self.path.exists():
                raise DatasetError("no dataset here", path=str(self.path))
            if not self.path.is_dir() or not (self.path / "zarr.json").exists():
                raise DatasetError("not an nsil dataset (no zarr.json)", path=str(self.path))
            attrs = _root_attrs(self.path)
        else:
            attrs = self._open_for_append(env, env_config)
        self.env: str = attrs["env"]
        self.env_config: dict[str, Any] = dict(attrs["env_config"])

    @staticmethod
    def check(
        path: str | os.PathLike[str], env: str, env_config: dict[str, Any] | None = None
    ) -> None:
        """Raises the :class:`DatasetError` that ``Dataset(path, env=env, mode="a")`` would,
        without creating anything: how a command checks its dataset before the work and
        makes it only when the first demonstration is there to keep."""
        Dataset._existing(Path(path), env, env_config)

    @staticmethod
    def _existing(
        p: Path, env: str | None, env_config: dict[str, Any] | None
    ) -> dict[str, Any] | None:
        """The attributes of the dataset at ``p`` to append to, or None where a new one may
        be made; a :class:`DatasetError` for any other path."""
        if p.is_symlink():
            raise DatasetError(
                "refusing to write through a symbolic link; give the dataset folder itself",
                path=str(p),
            )
        if p.exists():
            if not p.is_dir():
                raise DatasetError("it is a file, not a dataset folder", path=str(p))
            if (p / "zarr.json").exists():
                attrs = _root_attrs(p)
                if env is not None and attrs["env"] != env:
                    raise DatasetError(
                        f"holds {attrs['env']!r} demonstrations, not {env!r}", path=str(p)
                    )
                if env_config is not None and not same_setup(
                    attrs["env"], attrs["env_config"], env_config
                ):
                    raise DatasetError(
                        f"holds demonstrations of {attrs['env']} with options "
                        f"{json.dumps(attrs['env_config'], sort_keys=True)}, not "
                        f"{json.dumps(env_config, sort_keys=True)}: one dataset, one setup",
                        path=str(p),
                    )
                episodes = p / "episodes"
                if episodes.exists() and (episodes.is_symlink() or not episodes.is_dir()):
                    raise DatasetError("its episodes/ is not a folder", path=str(p))
                if not os.access(p, os.W_OK | os.X_OK):
                    raise DatasetError("the dataset folder is not writable", path=str(p))
                return attrs
            if any(p.iterdir()):
                raise DatasetError(
                    "the folder holds files and is not an nsil dataset (no zarr.json); a new "
                    "dataset goes into a new or empty folder",
                    path=str(p),
                )
            if not os.access(p, os.W_OK | os.X_OK):
                raise DatasetError("the folder is not writable", path=str(p))
        else:
            try:
                check_parents(p)
            except OutputError as e:
                raise DatasetError(f"cannot be made: {e.reason}", path=str(p)) from None
        return None

    def _open_for_append(self, env: str | None, env_config: dict[str, Any] | None) -> Any:
        p = self.path
        existing = self._existing(p, env, env_config)
        if existing is not None:
            return existing
        if not isinstance(env, str) or not env:
            raise DatasetError("a new dataset needs the environment's name (env=...)", path=str(p))
        attrs = {"format": FORMAT, "version": VERSION, "env": env, "env_config": env_config or {}}
        try:
            json.dumps(attrs, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise DatasetError(f"env_config must be plain JSON data ({e})", path=str(p)) from None
        self._create(attrs)
        return attrs

    def _create(self, attrs: dict[str, Any]) -> None:
        """Makes :attr:`path` a dataset: the folder (when absent), then its ``zarr.json``,
        written atomically, which is what makes it one. Until then it is an empty folder,
        which a later run may still use; a failure removes the folders this call made."""
        import zarr

        made = [p for p in (self.path, *self.path.parents) if not p.exists()]
        self.path.mkdir(parents=True, exist_ok=True)
        try:
            with tempfile.TemporaryDirectory() as scratch:
                zarr.open_group(scratch, mode="w").attrs.update(attrs)
                meta = (Path(scratch) / "zarr.json").read_bytes()
            write_bytes(self.path / "zarr.json", meta)
        except BaseException:
            for folder in made:  # deepest first; only while empty, so nothing of anyone else's
                try:
                    folder.rmdir()
                except OSError:
                    break
            raise
        (self.path / "episodes").mkdir(exist_ok=True)

    # --- reading ------------------------------------------------------------------------
    def names(self) -> list[str]:
        """The episodes' names (``ep_000000``, ...), in order."""
        d = self.path / "episodes"
        if not d.is_dir():
            return []
        return sorted(p.name for p in d.iterdir() if EPISODE.fullmatch(p.name) and p.is_dir())

    def __len__(self) -> int:
        return len(self.names())

    def __iter__(self) -> Iterator[dict[str, Any]]:
        for name in self.names():
            yield self.episode(name)

    def successes(self) -> int:
        """How many episodes succeeded, from their attributes alone (no arrays read)."""
        n = 0
        for name in self.names():
            folder = self.path / "episodes" / name
            try:
                n += _episode_attrs(_group_attrs(folder, f"episode {name}"))["success"] is True
            except shape.Shape as e:
                raise DatasetError(str(e), path=str(folder / "zarr.json")) from None
        return n

    def episode(self, name: str | int) -> dict[str, Any]:
        """One episode as plain data: ``obs`` (key -> array), ``actions``, the attributes, its
        ``name``, the dataset's ``env`` and ``env_config``,
        and the snapshots as PNG bytes."""
        if isinstance(name, int):
            names = self.names()
            if not -len(names) <= name < len(names):
                raise IndexError(f"{self.path} has {len(names)} episodes, not episode {name}")
            name = names[name]
        if not isinstance(name, str) or not EPISODE.fullmatch(name):
            raise DatasetError(f"{name!r} is not an episode name (ep_NNNNNN)", path=str(self.path))
        folder = self.path / "episodes" / name
        if not folder.is_dir():
            raise DatasetError(f"no episode {name}", path=str(self.path))
        attrs = _group_attrs(folder, f"episode {name}")
        try:
            out = _episode_attrs(attrs)
        except shape.Shape as e:
            raise DatasetError(str(e), path=str(folder / "zarr.json")) from None
        out["name"] = name
        out["env"] = self.env  # whose action layout the actions follow
        out["env_config"] = dict(self.env_config)  # the scene it was recorded in (its arm)
        complete = out.pop(COMPLETE, None) is True
        out["obs"] = self._observations(folder, complete)
        for k in ("actions", "start_png", "end_png", "start_state", "end_state"):
            out[k] = _read_array(folder / k, k, complete)
        self._check_sizes(folder, out, self.env)
        for k in ("start_png", "end_png"):
            out[k] = out[k].tobytes()
        return out

    def _observations(self, folder: Path, complete: bool) -> dict[str, Any]:
        obs = folder / "obs"
        if not obs.is_dir():
            raise DatasetError("the episode has no observations (obs/)", path=str(folder))
        _group_attrs(obs, "obs")
        out = {}
        for p in obs.iterdir():
            if p.is_dir() and not p.name.startswith("."):
                if not (p / "zarr.json").is_file():
                    raise DatasetError(f"array obs/{p.name} has no zarr.json", path=str(p))
                out[p.name] = _read_array(p, f"obs/{p.name}", complete)
        if not out:
            raise DatasetError("the episode's obs/ holds no observations", path=str(obs))
        return out

    @staticmethod
    def _check_sizes(folder: Path, ep: dict[str, Any], env: str) -> None:
        """Observations ``(T + 1, width)`` (floats), actions ``(T, D)`` with the
        environment's ``D`` (:func:`nsil.envs.action_layout`; any for one nsil does not
        know), ``steps`` T, snapshots as bytes, simulator states as vectors."""
        from nsil.envs import ENVIRONMENTS, action_layout

        def fail(reason: str) -> DatasetError:
            return DatasetError(reason, path=str(folder))

        actions = ep["actions"]
        width = action_layout(env).dim if env in ENVIRONMENTS else None
        if (
            actions.ndim != 2
            or actions.dtype.kind != "f"
            or (width is not None and actions.shape[1] != width)
        ):
            raise fail(
                f"actions must be (T, {width or 'D'}) numbers, not {actions.dtype} "
                f"{actions.shape}"
            )
        if ep["steps"] != len(actions):
            raise fail(f"steps says {ep['steps']}, but there are {len(actions)} actions")
        for key, v in ep["obs"].items():
            if v.ndim != 2 or v.dtype.kind != "f" or len(v) != len(actions) + 1:
                raise fail(
                    f"observation {key} must be ({len(actions) + 1}, width) numbers (one more "
                    f"row than actions), not {v.dtype} {v.shape}"
                )
        for key in ("start_png", "end_png"):
            if ep[key].ndim != 1 or ep[key].dtype != np.uint8:
                raise fail(f"{key} must be bytes, not {ep[key].dtype} {ep[key].shape}")
        for key in ("start_state", "end_state"):
            if ep[key].ndim != 1 or ep[key].dtype.kind != "f":
                raise fail(
                    f"{key} must be a vector of numbers, not {ep[key].dtype} {ep[key].shape}"
                )

    # --- writing ------------------------------------------------------------------------
    def append(self, demo: Any) -> str:
        """Writes one :class:`~nsil.demos.Demo` atomically; returns its episode name."""
        import zarr

        if demo.env != self.env:
            raise DatasetError(
                f"a {demo.env!r} demonstration cannot go into {self.env!r} data",
                path=str(self.path),
            )
        partial = self.path / ".partial" / uuid.uuid4().hex
        partial.parent.mkdir(exist_ok=True)
        every: ArrayConfigParams = {"write_empty_chunks": True}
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
                    COMPLETE: True,
                }
            )
            if getattr(demo, "operations", None):
                g.attrs["operations"] = [
                    {"label": sk.label, "entities": list(sk.entities), "start": a, "end": b}
                    for sk, a, b in demo.operations
                ]
            obs = g.create_group("obs")
            for k, v in demo.obs.items():
                obs.create_array(k, data=np.asarray(v, dtype=np.float64), config=every)
            g.create_array("actions", data=np.asarray(demo.actions, dtype=np.float32), config=every)
            for k in ("start_png", "end_png"):
                data = np.frombuffer(getattr(demo, k), dtype=np.uint8).copy()
                g.create_array(k, data=data, config=every)
            for k in ("start_state", "end_state"):
                data = np.asarray(getattr(demo, k), dtype=np.float64)
                g.create_array(k, data=data, config=every)
            (self.path / "episodes").mkdir(exist_ok=True)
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
            folder = self.path / "episodes" / name
            a = _group_attrs(folder, f"episode {name}")
            try:
                label = shape.text(shape.field(a, "label", "the attributes"), "label")
                success = shape.flag(shape.field(a, "success", "the attributes"), "success")
            except shape.Shape as e:
                raise DatasetError(str(e), path=str(folder / "zarr.json")) from None
            s = per.setdefault(label, {"episodes": 0, "successes": 0})
            s["episodes"] += 1
            s["successes"] += int(success)
        return per
