"""Trained skills: for every operator label, its action steps, each with a diffusion policy
(over the step's free action dimensions) and a termination classifier.

:func:`train_skills` builds them from a demonstration dataset and the learned domain; a
:class:`SkillLibrary` is saved as one folder per label and step (``MOVE/step1/policy.pt``,
``termination.pt``) plus ``skills.json``, each file written atomically, and training
resumes from what an interrupted run already saved.
"""

from __future__ import annotations

import json
import os
import re
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nsil import _json_shape as shape
from nsil._atomic import write_text
from nsil._json_shape import Shape
from nsil.actions import PANDA, ActionLayout
from nsil.asp.model import LearnedDomain, Schema
from nsil.envs.arms import read_trained_on
from nsil.errors import CheckpointError, DatasetError, InputTypeError, OptionError
from nsil.skills.attitude import Attitude
from nsil.skills.oracle import AXES, View, scene_objects
from nsil.skills.steps import step_data

Progress = Callable[[dict[str, Any]], None]


def check_folder(folder: str | os.PathLike[str]) -> Path:
    """``folder`` as a place to train skills into: absent, empty, or a skills folder nsil
    wrote (``skills.json``, or the ``LABEL/stepN`` folders of an interrupted training, which
    then resumes). Raises :class:`nsil.errors.OutputError` otherwise, before training."""
    from nsil import outputs

    def owned(p: Path) -> bool:
        if (p / "skills.json").is_file():
            return True
        return all(
            d.is_dir() and all(re.fullmatch(r"step\d+", s.name) and s.is_dir() for s in d.iterdir())
            for d in p.iterdir()
        )

    return outputs.check_folder(folder, owned, "skills folder")


@dataclass
class TrainedStep:
    index: int
    free: list[int]
    held: dict[int, float]
    focus: list[int]
    """Positions in gamma's order of the objects this step observes."""
    policy: Any  # DiffusionPolicy, or None when the step holds every dimension
    stop: Any  # Termination
    seconds: float = 0.0
    anchor: int | None = None
    """Position in gamma's order of the object the step carries (offsets from it)."""
    turns: bool = True
    """Whether the step's view has the objects' orientations."""
    axes: tuple[int, ...] = AXES
    """The world axes of the offsets in the step's view."""
    attitude: Attitude | None = None
    """The hold of the hand's orientation (:mod:`nsil.skills.attitude`), or None."""
    faces: bool = False
    """Whether the step's view measures a carried box's heights between faces (see
    :attr:`nsil.skills.oracle.View.faces`); false in libraries saved before it existed."""
    sees_all: bool = False
    """Whether the step sees every object of the scene, not only gamma's (H-IL's low
    level: alpha without gamma); its ``focus`` then counts in that longer order."""
    local: bool = False
    """Whether the step's offsets are in the hand's frame (:attr:`View.local`)."""

    def view(self, schema: Schema, binding: Sequence[str], obs_keys: Any) -> View:
        """The step's own view of a grounded operator's objects."""
        return View.of(
            schema,
            binding,
            obs_keys,
            focus=self.focus,
            anchor=self.anchor,
            turns=self.turns,
            axes=self.axes,
            faces=self.faces,
            others=scene_objects(obs_keys) if self.sees_all else (),
            local=self.local,
        )


@dataclass
class TrainedSkill:
    label: str
    steps: list[TrainedStep]
    demos: int = 0
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class SkillLibrary:
    skills: dict[str, TrainedSkill]
    actions: ActionLayout = PANDA
    """The action layout the skills act in (their environment's)."""
    training_seeds: dict[str, Any] | None = None
    """The seeds its training used (``policy``, ``termination``, and ``demonstrations``:
    the recorded demonstrations' seeds), so an evaluation can refuse to reuse them; None for
    a library saved before they were recorded."""
    trained_on: dict[str, Any] | None = None
    """Where its demonstrations were recorded (:func:`trained_on`): ``env`` and, for a
    scene with an arm, ``robots``; None for a library saved before it was recorded. An
    evaluation on another arm says so (a transfer)."""

    @property
    def action_dim(self) -> int:
        return self.actions.dim

    def save(self, folder: str | os.PathLike[str], *, for_acting: bool = False) -> Path:
        """Writes the library into ``folder`` (``for_acting``: the policies' acting weights
        only, for shipping; they cannot resume training)."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        meta: dict[str, Any] = {
            "action_dim": self.action_dim,
            "actions": self.actions.to_json(),
            "skills": {},
        }
        if self.training_seeds is not None:
            meta["training_seeds"] = self.training_seeds
        if self.trained_on is not None:
            meta["trained_on"] = self.trained_on
        for label, skill in self.skills.items():
            steps = []
            for st in skill.steps:
                d = out / label / f"step{st.index + 1}"
                if st.policy is not None:
                    st.policy.save(d, for_acting=for_acting)
                st.stop.save(d)
                steps.append(
                    {
                        "index": st.index,
                        "free": st.free,
                        "held": {str(k): v for k, v in st.held.items()},
                        "focus": st.focus,
                        "anchor": st.anchor,
                        "turns": st.turns,
                        "axes": list(st.axes),
                        "faces": st.faces,
                        "sees_all": st.sees_all,
                        "local": st.local,
                        "attitude": st.attitude.to_dict() if st.attitude else None,
                        "policy": st.policy is not None,
                        "seconds": st.seconds,
                    }
                )
            meta["skills"][label] = {"steps": steps, "demos": skill.demos, "info": skill.info}
        write_text(out / "skills.json", json.dumps(meta, indent=1))
        return out / "skills.json"

    @staticmethod
    def load(folder: str | os.PathLike[str], device: str = "auto") -> SkillLibrary:
        """The library saved in ``folder``; a missing, unreadable or inconsistent part
        raises :class:`~nsil.errors.CheckpointError` naming its file."""
        from nsil.policy import DiffusionPolicy, Termination
        from nsil.policy.config import resolve_device

        resolve_device(device)  # a device that is not here fails before anything loads
        root = Path(folder)
        index = root / "skills.json"
        if not index.is_file():
            raise CheckpointError("no skills.json here: not a skill library", path=str(root))
        meta = shape.load(index, CheckpointError)
        try:
            actions, saved = _read_index(meta)
            seeds = _read_seeds(meta)
            where = read_trained_on(meta.get("trained_on") if isinstance(meta, dict) else None)
        except shape.Shape as e:
            raise CheckpointError(str(e), path=str(index)) from None
        skills = {}
        for label, (steps, demos, info) in saved.items():
            for st, acts in steps:
                d = root / label / f"step{st.index + 1}"
                st.stop = Termination.load(d)
                if acts:
                    st.policy = DiffusionPolicy.load(d, device)
                    if st.policy.action_dim != len(st.free):
                        raise CheckpointError(
                            f"outputs {st.policy.action_dim} action dimensions, but skills.json "
                            f"says the step drives {len(st.free)} ({st.free})",
                            path=str(d / "policy.pt"),
                        )
                    if st.policy.obs_dim != st.stop.obs_dim:
                        raise CheckpointError(
                            f"observes {st.policy.obs_dim} numbers, its termination "
                            f"{st.stop.obs_dim}: the two are from different trainings",
                            path=str(d / "policy.pt"),
                        )
            skills[label] = TrainedSkill(label, [st for st, _ in steps], demos, info)
        return SkillLibrary(skills, actions, seeds, where)


_Saved = dict[str, tuple[list[tuple[TrainedStep, bool]], int, dict[str, Any]]]


def _read_actions(meta: Any) -> ActionLayout:
    """``skills.json``'s action layout; a file from before layouts were saved has only
    ``action_dim``, which must then be the Panda's (every library of that time was)."""
    meta = meta if isinstance(meta, dict) else {}
    action_dim = shape.integer(meta.get("action_dim", PANDA.dim), "action_dim", 1)
    if "actions" not in meta:
        if action_dim != PANDA.dim:
            raise Shape(f"action_dim is {action_dim} but the file names no action layout")
        return PANDA
    try:
        actions = ActionLayout.from_json(meta["actions"])
    except ValueError as e:
        raise Shape(f"actions: {e}") from None
    if actions.dim != action_dim:
        raise Shape(f"action_dim is {action_dim} but the action layout has {actions.dim}")
    return actions


def _read_index(meta: Any) -> tuple[ActionLayout, _Saved]:
    """``skills.json``'s action layout and, per label, its steps (without their policy and
    termination yet, and whether each has a policy), demonstration count and info; raises
    :class:`~nsil._json_shape.Shape` where the file does not have that shape."""
    actions = _read_actions(meta)
    action_dim = actions.dim
    out: _Saved = {}
    for label, s in shape.obj(shape.field(meta, "skills", "the file"), "skills").items():
        if not label or label in (".", "..") or any(c in label for c in "/\\\0"):
            raise Shape(f"skill label {label!r} is not a folder name")
        where = f"skills[{label!r}]"
        steps: list[tuple[TrainedStep, bool]] = []
        for i, st in enumerate(shape.array(shape.field(s, "steps", where), f"{where}.steps")):
            steps.append(_read_step(st, f"{where}.steps[{i}]", action_dim))
        if len({st.index for st, _ in steps}) != len(steps):
            raise Shape(f"{where}.steps has two steps with one index")
        demos = shape.integer(s.get("demos", 0), f"{where}.demos", 0)
        info = shape.obj(s.get("info", {}), f"{where}.info")
        out[label] = (steps, demos, info)
    return actions, out


def _read_seeds(meta: Any) -> dict[str, Any] | None:
    """``skills.json``'s ``training_seeds`` (None where an older file has none)."""
    if not isinstance(meta, dict) or meta.get("training_seeds") is None:
        return None
    saved = shape.obj(meta["training_seeds"], "training_seeds")
    out: dict[str, Any] = {}
    for key in ("policy", "termination"):
        if key in saved:
            out[key] = shape.integer(saved[key], f"training_seeds.{key}", 0)
    if "demonstrations" in saved:
        out["demonstrations"] = shape.integers(
            saved["demonstrations"], "training_seeds.demonstrations"
        )
    return out


def trained_on(
    episodes: Sequence[dict[str, Any]], before: dict[str, Any] | None = None
) -> dict[str, Any] | None:
    """Where ``episodes`` (read from datasets: each names its ``env`` and ``env_config``)
    were recorded, joined with ``before`` (what a library already recorded): the
    environment and, for scenes with an arm, every arm among them. None where they name no
    environment."""
    from nsil.envs.options import robot_of

    envs = {ep["env"] for ep in episodes if isinstance(ep.get("env"), str)}
    if before is not None:
        envs.add(before["env"])
    if len(envs) != 1:  # none named, or several (actions_of refuses a mix)
        return None
    env = envs.pop()
    robots = {robot_of(env, ep.get("env_config") or {}) for ep in episodes if "env" in ep}
    robots |= set((before or {}).get("robots", []))
    out: dict[str, Any] = {"env": env}
    if robots - {None}:
        out["robots"] = sorted(r for r in robots if r is not None)
    return out


def _read_step(st: Any, where: str, action_dim: int) -> tuple[TrainedStep, bool]:
    index = shape.integer(shape.field(st, "index", where), f"{where}.index", 0)
    free = shape.integers(shape.field(st, "free", where), f"{where}.free", 0)
    held_saved = shape.obj(shape.field(st, "held", where), f"{where}.held")
    held = {}
    for k, v in held_saved.items():
        if not k.isdigit():
            raise Shape(f"{where}.held has the key {k!r}, not an action dimension")
        held[int(k)] = shape.number(v, f"{where}.held[{k!r}]")
    if any(d >= action_dim for d in [*free, *held]):
        raise Shape(f"{where} names an action dimension beyond the {action_dim} there are")
    focus = shape.integers(shape.field(st, "focus", where), f"{where}.focus", 0)
    acts = shape.flag(shape.field(st, "policy", where), f"{where}.policy")
    if acts != bool(free):
        raise Shape(f"{where}: a step has a policy exactly when it drives dimensions (free)")
    anchor = st.get("anchor")
    if anchor is not None:
        anchor = shape.integer(anchor, f"{where}.anchor", 0)
    axes = tuple(shape.integers(st.get("axes", list(AXES)), f"{where}.axes", 0))
    if not axes or list(axes) != sorted(set(axes)) or not set(axes) <= set(AXES):
        raise Shape(f"{where}.axes must be increasing world axes from 0-2, not {list(axes)}")
    attitude = None
    if st.get("attitude") is not None:
        a = shape.obj(st["attitude"], f"{where}.attitude")
        target = [
            shape.number(x, f"{where}.attitude.target")
            for x in shape.array(shape.field(a, "target", f"{where}.attitude"), "target")
        ]
        if len(target) != 4:
            raise Shape(f"{where}.attitude.target must be a quaternion (4 numbers)")
        gain = shape.number(shape.field(a, "gain", f"{where}.attitude"), f"{where}.attitude.gain")
        attitude = Attitude((target[0], target[1], target[2], target[3]), gain)
    step = TrainedStep(
        index,
        free,
        held,
        focus,
        None,
        None,
        shape.number(st.get("seconds", 0.0), f"{where}.seconds"),
        anchor,
        shape.flag(st.get("turns", True), f"{where}.turns"),
        axes,
        attitude,
        shape.flag(st.get("faces", False), f"{where}.faces"),
        shape.flag(st.get("sees_all", False), f"{where}.sees_all"),
        shape.flag(st.get("local", False), f"{where}.local"),
    )
    if step.faces and anchor is None:
        raise Shape(f"{where}.faces needs an anchor (a carried box to measure from)")
    return step, acts


def step_progress(progress: Progress | None, label: str, index: int) -> Progress | None:
    """Training events of one step, tagged with the skill and step."""
    if progress is None:
        return None
    report = progress

    def relay(ev: dict[str, Any]) -> None:
        report({**ev, "event": "train", "label": label, "step": index + 1})

    return relay


def actions_of(
    episodes: Sequence[Any],
    given: ActionLayout | None = None,
    source: str | os.PathLike[str] | None = None,
) -> ActionLayout:
    """The action layout ``episodes`` follow: ``given``, else that of the environment they
    name (``env``: :meth:`nsil.datasets.Dataset.episode` says whose they are), else, for
    episodes that name none, the Panda's. Episodes of several environments, or of one nsil
    has no layout for (pass ``given``), are a :class:`~nsil.errors.DatasetError`."""
    from nsil.envs import ENVIRONMENTS, action_layout

    if given is not None:
        return given
    named = {ep["env"] for ep in episodes if isinstance(ep, dict) and "env" in ep}
    where = str(source) if source is not None else None
    if len(named) > 1:
        raise DatasetError(f"demonstrations of one environment only, not of {sorted(named)}",
                           path=where)
    if not named:
        return PANDA
    env = named.pop()
    if env not in ENVIRONMENTS:
        raise DatasetError(
            f"the demonstrations' environment {env!r} has no action layout nsil knows; "
            "give the layout (actions=)",
            path=where,
        )
    return action_layout(env)


def training_sets(
    episodes: Sequence[dict[str, Any]],
    learned: LearnedDomain,
    labels: Sequence[str] | None = None,
    source: str | os.PathLike[str] | None = None,
    actions: ActionLayout = PANDA,
) -> dict[str, list[dict[str, Any]]]:
    """The successful episodes of each label to train (``labels``, default: every label
    with a successful episode), checked as :func:`train_skills` says (``actions``: the
    layout their actions must have)."""
    where = str(source) if source is not None else None

    def fail(reason: str) -> DatasetError:
        return DatasetError(reason, path=where)

    if isinstance(labels, str):
        raise InputTypeError(f"labels must be a list of skill labels, not the string {labels!r}")
    eps = list(episodes)
    if not eps:
        raise fail("holds no demonstrations" if where else "no demonstrations to train from")
    for i, ep in enumerate(eps):
        _check_episode(ep, i, fail, actions.dim)
    shown = Counter(str(ep["label"]) for ep in eps)
    good = [ep for ep in eps if ep.get("success", True)]
    if not good:
        raise fail(f"none of its {len(eps)} demonstrations succeeded: nothing to learn from")
    wanted = list(labels) if labels is not None else sorted({ep["label"] for ep in good})
    if not wanted:
        raise fail("labels= names no skill to train")
    ops = {a.label: a for a in learned.actions}
    have = ", ".join(f"{k}: {n}" for k, n in sorted(shown.items()))
    out: dict[str, list[dict[str, Any]]] = {}
    for label in wanted:
        if label not in ops:
            raise fail(
                f"the learned domain has no operator for the skill {label!r} (it has "
                f"{', '.join(sorted(ops)) or 'none'}); learn the domain from graphs with "
                f"this skill, or leave it out (--labels)"
            )
        mine = [ep for ep in good if ep["label"] == label]
        if not mine:
            if shown[label]:
                raise fail(f"none of its {shown[label]} demonstrations of {label!r} succeeded")
            raise fail(f"holds no demonstrations of {label!r} (it has {have})")
        arity = ops[label].arity
        layout = _layout(mine[0])
        for ep in mine:
            if len(ep["entities"]) != arity:
                raise fail(
                    f"episode {ep.get('name', '?')}: {label} takes {arity} objects in the "
                    f"learned domain, the demonstration names {len(ep['entities'])}"
                )
            if not _same_setting(_layout(ep), layout):
                raise fail(
                    f"episode {ep.get('name', '?')} observes other keys or sizes than "
                    f"episode {mine[0].get('name', '?')}: demonstrations of one environment "
                    "setting only (scenes may differ only in how many objects they hold)"
                )
        out[label] = mine
    return out


def _layout(ep: dict[str, Any]) -> list[tuple[str, tuple[int, ...]]]:
    return sorted((k, tuple(np.shape(v)[1:])) for k, v in ep["obs"].items())


def _same_setting(
    a: list[tuple[str, tuple[int, ...]]], b: list[tuple[str, tuple[int, ...]]]
) -> bool:
    """Observations of one environment setting, the scene perhaps holding more or fewer
    objects (a showing recorded on Hanoi 7x5 beside demonstrations of 3x3): the keys both
    have agree in size, and every key only one has is an object's (``NAME_...`` beside that
    one's own ``NAME_pos``). A step's view reads only its binding's objects, which each
    demonstration's own scene has."""
    mine, theirs = dict(a), dict(b)
    if any(mine[k] != theirs[k] for k in mine.keys() & theirs.keys()):
        return False
    only = mine.keys() ^ theirs.keys()
    return all(f"{k.rsplit('_', 1)[0]}_pos" in only for k in only)


def _check_episode(ep: Any, i: int, fail: Callable[[str], DatasetError], width: int) -> None:
    """What training reads of an episode: a label, entities, observations, actions."""
    name = ep.get("name", i) if isinstance(ep, dict) else i
    if not isinstance(ep, dict):
        raise fail(f"episode {name} is not a mapping")
    missing = [k for k in ("label", "entities", "obs", "actions") if k not in ep]
    if missing:
        raise fail(f"episode {name} lacks {', '.join(missing)}")
    if not isinstance(ep["label"], str) or not isinstance(ep["obs"], dict) or not ep["obs"]:
        raise fail(f"episode {name}: needs a label (a string) and observations (a mapping)")
    if isinstance(ep["entities"], str) or not all(isinstance(e, str) for e in ep["entities"]):
        raise fail(f"episode {name}: entities must be a list of names")
    actions = np.shape(ep["actions"])
    steps = {np.shape(v)[0] if np.ndim(v) == 2 else -1 for v in ep["obs"].values()}
    if len(actions) != 2 or actions[1] != width or steps != {actions[0] + 1}:
        raise fail(
            f"episode {name}: needs actions of shape (T, {width}) and observations of "
            f"T + 1 rows, not actions {actions} and observations of {sorted(steps)} rows"
        )


def shown_seeds(chosen: dict[str, list[dict[str, Any]]]) -> list[int]:
    """The recorded seeds of the demonstrations ``chosen`` (per label) holds, so that an
    evaluation can refuse to draw its tasks from them."""
    return sorted(
        {
            ep["seed"]
            for eps in chosen.values()
            for ep in eps
            if isinstance(ep.get("seed"), int) and not isinstance(ep["seed"], bool)
        }
    )


def _kept_skills(
    folder: str | os.PathLike[str] | None,
    chosen: dict[str, list[dict[str, Any]]],
    layout: ActionLayout,
) -> SkillLibrary | None:
    """The skills of labels not trained now that ``folder``'s library already has (a
    training of some labels into a folder that holds others must not drop them from its
    ``skills.json``), or None. A library of another action layout is refused."""
    if folder is None or not (Path(folder) / "skills.json").is_file():
        return None
    from nsil.errors import OutputError

    old = SkillLibrary.load(folder, device="cpu")
    if old.actions != layout:
        raise OutputError(f"{folder}: its skills act in another action layout "
                          f"({', '.join(old.actions.names)}); train into another folder")
    others = {k: v for k, v in old.skills.items() if k not in chosen}
    return SkillLibrary(others, old.actions, training_seeds=old.training_seeds,
                        trained_on=old.trained_on)


def schema_for(learned: LearnedDomain, label: str) -> Schema:
    for a in learned.actions:
        if a.label == label:
            return a
    raise KeyError(f"the learned domain has no operator for {label!r}")


def train_skills(
    episodes: Sequence[dict[str, Any]],
    learned: LearnedDomain,
    *,
    labels: Sequence[str] | None = None,
    policy_config: Any = None,
    termination_config: Any = None,
    folder: str | os.PathLike[str] | None = None,
    progress: Progress | None = None,
    rotations: int = 16,
    source: str | os.PathLike[str] | None = None,
    actions: ActionLayout | None = None,
    see_all: bool = False,
) -> SkillLibrary:
    """Trains every action step of every label (default: all labels with successful
    episodes) from successful dataset episodes. With ``folder``, each step is saved as soon
    as it is trained and steps already saved there are loaded instead of retrained. Each
    policy also learns from ``rotations`` turned copies of every demonstration of its step
    (:mod:`nsil.skills.augment`; 0: none).

    Everything is checked before any training (``source``, the dataset's path, is named in
    the errors): no episodes, none of a wanted label, a label the learned domain has no
    operator for, only failed demonstrations, episodes whose entities or observations do
    not fit are a :class:`~nsil.errors.DatasetError`; a device that is not here an
    :class:`~nsil.errors.OptionError`. ``actions``: the layout of the episodes' actions
    (default: :func:`actions_of` the episodes). ``see_all``: every step sees every object
    of the scene, not gamma's alone (H-IL's low level, :mod:`nsil.baselines.hil`)."""
    from nsil.policy import DiffusionPolicy, PolicyConfig, Termination, TerminationConfig
    from nsil.policy.config import resolve_device
    from nsil.skills.augment import rotated

    pcfg = policy_config if policy_config is not None else PolicyConfig()
    tcfg = termination_config if termination_config is not None else TerminationConfig()
    if not isinstance(pcfg, PolicyConfig) or not isinstance(tcfg, TerminationConfig):
        raise InputTypeError("policy_config and termination_config must be PolicyConfig and "
                             "TerminationConfig (or None)")
    if isinstance(rotations, bool) or not isinstance(rotations, int) or rotations < 0:
        raise OptionError(f"rotations: must be an integer of at least 0, not {rotations!r}")
    resolve_device(pcfg.device)
    layout = actions_of(list(episodes), actions, source)
    chosen = training_sets(episodes, learned, labels, source, layout)
    seeds = {"policy": pcfg.seed, "termination": tcfg.seed, "demonstrations": shown_seeds(chosen)}
    library = SkillLibrary({}, layout, training_seeds=seeds)
    kept = _kept_skills(folder, chosen, layout)
    library.trained_on = trained_on([ep for eps in chosen.values() for ep in eps],
                                    kept.trained_on if kept is not None else None)
    if kept is not None:  # skills of other labels already in the folder stay in it
        library.skills.update(kept.skills)
        old = list((kept.training_seeds or {}).get("demonstrations", []))
        seeds["demonstrations"] = sorted({*shown_seeds(chosen), *old})
    for label, eps in chosen.items():
        schema = schema_for(learned, label)
        # What every episode observed: recordings from before the workspace frames were
        # observed lack them (nsil.envs.base.FRAMES), and a fine-tuning set mixes both.
        keys = [
            (k, int(v.shape[-1]))
            for k, v in eps[0]["obs"].items()
            if all(k in ep["obs"] for ep in eps[1:])
        ]
        seg, data = step_data(schema, eps, keys, layout=layout, see_all=see_all)
        steps = []
        for sd in data:
            d = Path(folder) / label / f"step{sd.index + 1}" if folder is not None else None
            t0 = time.monotonic()
            if progress:
                progress(
                    {
                        "event": "step",
                        "label": label,
                        "step": sd.index + 1,
                        "of": len(data),
                        "free": sd.free,
                    }
                )
            policy = None
            if sd.free:
                obs_dim = sd.episodes[0][0].shape[1]
                policy = DiffusionPolicy(obs_dim, len(sd.free), pcfg)
                seen = rotated(
                    sd.episodes, len(sd.focus), sd.free, rotations, pcfg.seed, sd.pose, layout
                )
                policy.fit(seen, folder=d, progress=step_progress(progress, label, sd.index))
            fitted = time.monotonic()
            if d is not None and (d / "termination.pt").exists():
                stop = Termination.load(d)
            else:
                stop = Termination(sd.episodes[0][0].shape[1], tcfg).fit(
                    sd.stretches(), sd.goal_groups, still=not sd.free
                )
                if d is not None:
                    stop.save(d)
            steps.append(
                TrainedStep(
                    sd.index,
                    sd.free,
                    sd.held,
                    sd.focus,
                    policy,
                    stop,
                    # Training time, summed over the runs of a resumed training (not the
                    # time to load what an earlier run finished).
                    (policy.seconds if policy is not None else fitted - t0)
                    + time.monotonic() - fitted,
                    sd.anchor,
                    sd.turns,
                    sd.axes,
                    sd.attitude,
                    sd.faces,
                    see_all,
                    sd.local,
                )
            )
        library.skills[label] = TrainedSkill(
            label,
            steps,
            len(eps),
            {
                "consistent": seg.consistent,
                "patterns": [asdict(s.pattern) for s in seg.steps],
                "rotations": rotations,
            },
        )
        if folder is not None:
            library.save(folder)
    return library
