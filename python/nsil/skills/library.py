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
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from nsil._atomic import write_text
from nsil.asp.model import LearnedDomain, Schema
from nsil.errors import CheckpointError
from nsil.skills.attitude import Attitude
from nsil.skills.oracle import AXES, View
from nsil.skills.steps import step_data

Progress = Callable[[dict[str, Any]], None]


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
    action_dim: int = 7

    def save(self, folder: str | os.PathLike[str], *, for_acting: bool = False) -> Path:
        """Writes the library into ``folder`` (``for_acting``: the policies' acting weights
        only, for shipping; they cannot resume training)."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        meta: dict[str, Any] = {"action_dim": self.action_dim, "skills": {}}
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
        """The library saved in ``folder``; a missing or unreadable part raises
        :class:`~nsil.errors.CheckpointError` naming its file."""
        from nsil.policy import DiffusionPolicy, Termination

        root = Path(folder)
        index = root / "skills.json"
        if not index.is_file():
            raise CheckpointError("no skills.json here: not a skill library", path=str(root))
        try:
            meta = json.loads(index.read_text())
        except json.JSONDecodeError as e:
            raise CheckpointError(e.msg, path=str(index), line=e.lineno, column=e.colno) from e
        skills = {}
        for label, s in meta["skills"].items():
            steps = []
            for st in s["steps"]:
                d = root / label / f"step{st['index'] + 1}"
                policy = DiffusionPolicy.load(d, device) if st["policy"] else None
                steps.append(
                    TrainedStep(
                        st["index"],
                        list(st["free"]),
                        {int(k): float(v) for k, v in st["held"].items()},
                        list(st["focus"]),
                        policy,
                        Termination.load(d),
                        st.get("seconds", 0.0),
                        st.get("anchor"),
                        bool(st.get("turns", True)),
                        tuple(st.get("axes", AXES)),
                        Attitude.from_dict(st["attitude"]) if st.get("attitude") else None,
                    )
                )
            skills[label] = TrainedSkill(label, steps, s.get("demos", 0), s.get("info", {}))
        return SkillLibrary(skills, int(meta.get("action_dim", 7)))


def _relay(progress: Progress | None, label: str, index: int) -> Progress | None:
    """Training events of one step, tagged with the skill and step."""
    if progress is None:
        return None
    report = progress

    def relay(ev: dict[str, Any]) -> None:
        report({**ev, "event": "train", "label": label, "step": index + 1})

    return relay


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
) -> SkillLibrary:
    """Trains every action step of every label (default: all labels in ``episodes``) from
    successful dataset episodes. With ``folder``, each step is saved as soon as it is
    trained and steps already saved there are loaded instead of retrained. Each policy
    also learns from ``rotations`` turned copies of every demonstration of its step
    (:mod:`nsil.skills.augment`; 0: none)."""
    from nsil.policy import DiffusionPolicy, PolicyConfig, Termination, TerminationConfig
    from nsil.skills.augment import rotated

    pcfg = policy_config or PolicyConfig()
    tcfg = termination_config or TerminationConfig()
    good = [ep for ep in episodes if ep.get("success", True)]
    wanted = list(labels) if labels is not None else sorted({ep["label"] for ep in good})
    library = SkillLibrary({})
    for label in wanted:
        eps = [ep for ep in good if ep["label"] == label]
        if not eps:
            raise ValueError(f"no successful demonstrations of {label!r}")
        schema = schema_for(learned, label)
        keys = [(k, int(v.shape[-1])) for k, v in eps[0]["obs"].items()]
        seg, data = step_data(schema, eps, keys)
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
                    sd.episodes, len(sd.focus), sd.free, rotations, pcfg.seed, sd.pose
                )
                policy.fit(seen, folder=d, progress=_relay(progress, label, sd.index))
            if d is not None and (d / "termination.pt").exists():
                stop = Termination.load(d)
            else:
                stop = Termination(sd.episodes[0][0].shape[1], tcfg).fit(
                    sd.stretches(), sd.goal_candidates, still=not sd.free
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
                    time.monotonic() - t0,
                    sd.anchor,
                    sd.turns,
                    sd.axes,
                    sd.attitude,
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
