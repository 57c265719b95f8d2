"""H-IL and H-IL Dense, the paper's hierarchical baselines: a high-level policy
(:mod:`nsil.baselines.high_level`) picks the next skill and its objects at the start of each
operation, and a low-level policy per skill acts it. The low level is N-S's action-step
machinery (segmentation, diffusion policies, terminations) on hand-relative observations,
the oracle's alpha, but without gamma: each step sees every object of the scene, the chosen
ones first, and none is filtered out or focused on. There is no domain, no planner, no
effect check and no replanning: the high level picks again after every skill until the
scene is in the goal or the operation budget is spent.

Both levels learn from the same full-task demonstrations (:mod:`nsil.baselines.full_task`),
the low level from their operations cut out as skill demonstrations.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nsil.asp.model import LearnedDomain, LearnStats, Schema
from nsil.baselines.full_task import TASK
from nsil.baselines.high_level import HighLevel, HighLevelConfig
from nsil.baselines.il import Advancement, TaskRun, absolute
from nsil.envs.base import Config, Env
from nsil.errors import CheckpointError, DatasetError

__all__ = ["HIL", "operation_episodes", "run_hil", "skill_domain", "train_hil"]

FORMAT = "nsil-hil"
VERSION = 1


def operation_episodes(episodes: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The operations of the successful full-task demonstrations, each cut out as a skill
    demonstration (its label, objects, observations and actions)."""
    out = []
    for ep in episodes:
        if ep.get("label") != TASK or not ep.get("success", True):
            continue
        for k, op in enumerate(ep.get("operations", [])):
            a, b = op["start"], op["end"]
            if b <= a:
                continue
            out.append({
                "label": op["label"], "entities": list(op["entities"]), "success": True,
                "obs": {key: np.asarray(v)[a : b + 1] for key, v in ep["obs"].items()},
                "actions": np.asarray(ep["actions"])[a:b],
                "seed": ep.get("seed"), "env": ep.get("env"),
                "name": f"{ep.get('name', '?')}:{k}",
            })
    return out


def skill_domain(episodes: Sequence[Mapping[str, Any]]) -> LearnedDomain:
    """What H-IL knows of its skills: each label and how many objects it takes, nothing of
    what it needs or does (every object counts as changed, so gamma keeps them all)."""
    arity: dict[str, int] = {}
    for ep in episodes:
        if arity.setdefault(ep["label"], len(ep["entities"])) != len(ep["entities"]):
            raise DatasetError(f"{ep['label']} is shown with different numbers of objects")
    return _domain(arity)


def _domain(arity: Mapping[str, int]) -> LearnedDomain:
    actions = [
        Schema(label, label.lower(), n, (), (), (("moved", tuple(range(1, n + 1))),), (), ())
        for label, n in sorted(arity.items())
    ]
    return LearnedDomain("h-il", [], actions, [], LearnStats())


@dataclass
class HIL:
    """A trained H-IL (or, with a dense high level, H-IL Dense)."""

    high: HighLevel
    skills: Any  # SkillLibrary
    domain: LearnedDomain

    @property
    def method(self) -> str:
        return "hil-dense" if self.high.dense else "hil"

    @property
    def training_seeds(self) -> dict[str, list[int]]:
        """What no evaluation may draw from (:func:`nsil.evaluate.evaluate_baseline`)."""
        from nsil.evaluate import recorded_seeds

        seeds = recorded_seeds(self.skills)
        seeds["policy"] = sorted({*seeds["policy"], self.high.cfg.seed})
        return seeds

    def save(self, folder: str | os.PathLike[str]) -> None:
        from nsil._atomic import write_text

        out = Path(folder)
        self.high.save(out / "high")
        self.skills.save(out / "skills")
        meta = {"format": FORMAT, "version": VERSION, "method": self.method,
                "arity": {a.label: a.arity for a in self.domain.actions}}
        write_text(out / "hil.json", json.dumps(meta, indent=1) + "\n")

    @staticmethod
    def load(folder: str | os.PathLike[str], device: str = "auto") -> HIL:
        from nsil.skills.library import SkillLibrary

        where = Path(folder) / "hil.json"
        try:
            meta = json.loads(where.read_text())
            if meta.get("format") != FORMAT:
                raise ValueError(f"not an H-IL folder (format {meta.get('format')!r})")
            arity = {str(k): int(v) for k, v in meta["arity"].items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            raise CheckpointError(f"not a readable H-IL: {e}", path=str(where)) from None
        return HIL(HighLevel.load(Path(folder) / "high"),
                   SkillLibrary.load(Path(folder) / "skills", device=device), _domain(arity))


def train_hil(
    episodes: Sequence[Mapping[str, Any]],
    *,
    dense: bool = False,
    policy_config: Any = None,
    termination_config: Any = None,
    high_config: HighLevelConfig | None = None,
    rotations: int = 16,
    folder: str | os.PathLike[str] | None = None,
    progress: Any = None,
) -> HIL:
    """Both levels from the full-task demonstrations in ``episodes``; with ``folder`` the
    skills train into ``folder``/skills (resumed there) and the whole is saved there."""
    from nsil.skills.library import train_skills

    ops = operation_episodes(episodes)
    if not ops:
        raise DatasetError("no operations in successful full-task demonstrations to learn from")
    domain = skill_domain(ops)
    high = HighLevel.fit(episodes, dense=dense, config=high_config, progress=progress)
    skills = train_skills(ops, domain, policy_config=policy_config,
                          termination_config=termination_config, rotations=rotations,
                          folder=Path(folder) / "skills" if folder is not None else None,
                          progress=progress, see_all=True)
    out = HIL(high, skills, domain)
    if folder is not None:
        out.save(folder)
    return out


def run_hil(
    env: Env,
    hil: HIL,
    start: Config,
    goal: Config,
    *,
    max_operations: int | None = None,
    seed: int = 0,
    reset: bool = True,
) -> TaskRun:
    """Resets ``env`` into ``start`` (unless ``reset`` is false: the caller did); the high
    level picks a skill, the low level acts it,
    until the scene is in ``goal`` or ``max_operations`` (default: twice a shortest plan's
    operations, at least 2) have run. A pick whose skill H-IL has no low level for, or
    whose objects do not fit it, ends the task."""
    from nsil.execution.operators import run_operator

    t0 = time.monotonic()
    advance = Advancement(env, start, goal)
    plan = advance.plan
    budget = max_operations if max_operations is not None else max(2, 2 * plan)
    schemas = {a.label: a for a in hil.domain.actions}
    obs = env.reset(start) if reset else env.observation()
    seen = [absolute(obs, hil.high.keys)]
    config, steps = env.detect(), 0
    for k in range(budget):
        if config == goal:
            break
        pick = hil.high.pick(seen)
        schema = schemas.get(pick.label)
        if schema is None or schema.arity != len(pick.entities) or not all(
            e in env.entities for e in pick.entities
        ):
            break
        run = run_operator(env, hil.skills, schema, pick.entities, seed=seed + 1000 * k)
        steps += sum(run.steps)
        config = env.detect()
        seen.append(absolute(env.observation(), hil.high.keys))
        advance.see(config)
    solved = config == goal
    return TaskRun(str(start), str(goal), solved, plan, advance.share(solved), steps,
                   time.monotonic() - t0)
