"""Tasks posed from scenes and solved with learned parts: ``nsil solve`` and :func:`solve`.

No explored graph of the task's instance is needed. The scene is set up with as many objects
as the environment is given (``disks=5, pegs=4``), the start and the goal are grounded from
scenes (:mod:`nsil.grounding`) or the goal given as learned atoms, and the
:class:`~nsil.execution.GroundedExecutor` plans over every object, acts the skills
and checks each operator's effects by grounding again. A domain, skills and grounding
learned on Hanoi 3x3 can so be tried zero-shot on Hanoi 5x4.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from nsil.errors import InputError

if TYPE_CHECKING:
    from nsil.asp.model import LearnedDomain
    from nsil.demos import Noise
    from nsil.envs.base import Config, Env
    from nsil.execution.operators import OperatorRun
    from nsil.execution.replanning import Episode, OnMiss
    from nsil.grounding import Grounding
    from nsil.skills.library import SkillLibrary

__all__ = ["KEYWORDS", "SolveResult", "Solved", "pictures_folder", "solve", "write_report"]

KEYWORDS = ("random", "initial")
"""A start or goal by these words, beside the configurations the environment names."""


@dataclass
class Solved:
    """One task: what it was posed as and how it went."""

    start: str
    goal: str
    episode: Episode

    def to_json(self) -> dict[str, Any]:
        ep = self.episode
        return {
            "start": self.start,
            "goal": self.goal,
            "success": ep.success,
            "plans": ep.plans,
            "lengths": ep.lengths,
            "searches": ep.searches,
            "operators": [
                {"label": o.label, "args": list(o.args), "success": o.success, "steps": o.steps,
                 "limited": o.limited, "expected": o.expected, "reached": o.reached}
                for o in ep.operators
            ],
            "misses": ep.misses,
            "failed": ep.failed_step,
            "reason": ep.reason,
            "seconds": round(ep.seconds, 3),
        }


@dataclass
class SolveResult:
    """Every task :func:`solve` ran, with the seeds and options it ran them under."""

    env: str
    options: dict[str, Any]
    seed: int
    tasks: list[Solved] = field(default_factory=list)
    experts: list[str] = field(default_factory=list)
    """The expert demonstrations recorded where an operator missed (dataset episodes)."""

    @property
    def successes(self) -> int:
        return sum(t.episode.success for t in self.tasks)

    @property
    def moves(self) -> tuple[int, int]:
        """Operators that reached their effects, and operators run."""
        ops = [o for t in self.tasks for o in t.episode.operators]
        return sum(o.success for o in ops), len(ops)

    def summary(self) -> str:
        ok, ran = self.moves
        n = len(self.tasks)
        return (
            f"solved {self.successes}/{n} task(s) ({100 * self.successes / max(1, n):.0f} %); "
            f"operators {ok}/{ran} reached their effects"
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "format": "nsil-solve",
            "version": 1,
            "env": self.env,
            "options": self.options,
            "seed": self.seed,
            "successes": self.successes,
            "tasks": [t.to_json() for t in self.tasks],
            "experts": self.experts,
        }


def pictures_folder(report: Path) -> Path:
    """Where the operators' pictures of a solve report go: ``<report>-pictures/`` beside it,
    new, empty or holding only such pictures (checked before anything is written)."""
    from nsil.execution.pictures import pattern
    from nsil.outputs import check_folder

    names = pattern("task")
    return check_folder(
        report.with_name(report.stem + "-pictures"),
        lambda p: all(names.fullmatch(f.name) for f in p.iterdir()),
        "folder of operator pictures (task001-op001-start.png, ...)",
    )


def write_report(result: SolveResult, report: Path, *, pictures: bool = False) -> None:
    """Writes ``result`` to ``report`` (JSON), with its operators' pictures in
    :func:`pictures_folder` and their paths (relative to the report) in each operator's
    ``pictures``: all of it or nothing, stale pictures of an earlier run removed."""
    from nsil.execution.pictures import pattern, picture_files
    from nsil.outputs import Outputs

    body = result.to_json()
    with Outputs() as out:
        target = out.file(report)
        if pictures:
            folder = pictures_folder(target)
            for t, (task, solved) in enumerate(zip(body["tasks"], result.tasks, strict=True)):
                for o, (entry, run) in enumerate(
                    zip(task["operators"], solved.episode.operators, strict=True)
                ):
                    if run.pictures is None:
                        continue
                    names = []
                    for name, png in picture_files("task", t, o, run.pictures):
                        out.put(folder / name, png)
                        names.append(os.path.relpath(folder / name, target.parent))
                    entry["pictures"] = names
            out.remove_stale(folder, pattern("task").pattern)
        out.put(target, json.dumps(body, indent=1) + "\n")
        out.commit()


def _check_where(what: str, where: Any, named: Mapping[str, Config], atoms_ok: bool) -> None:
    from nsil.envs.base import Config

    if isinstance(where, Config) or (atoms_ok and isinstance(where, frozenset)):
        return
    if isinstance(where, str) and (where in named or where in KEYWORDS):
        return
    if isinstance(where, str):
        names = ", ".join([*named, *KEYWORDS])
        raise InputError(f"the {what} {where!r} is not a configuration this scene names ({names})")
    kinds = "a name, a Config or learned atoms" if atoms_ok else "a name or a Config"
    raise InputError(f"the {what} must be {kinds}, not {type(where).__name__}")


def _config(env: Env, where: str | Config, named: Mapping[str, Config]) -> Config:
    if isinstance(where, str):
        if where == "random":
            return env.random_config()
        if where == "initial":
            return env.initial_config()
        return named[where]
    return where


def _grounded_goal(
    env: Env, runner: Any, goal: str | Config | frozenset[str], named: Mapping[str, Config]
) -> tuple[frozenset[str], str]:
    """The goal's atoms and how to show it; a configuration is set up and grounded."""
    if isinstance(goal, frozenset):
        return goal, " ".join(sorted(goal))
    config = _config(env, goal, named)
    env.reset(config)
    return runner.state(), goal if isinstance(goal, str) and goal != "random" else str(config)


def solve(
    env_name: str,
    learned: LearnedDomain,
    library: SkillLibrary,
    grounding: Grounding,
    *,
    goal: str | Config | frozenset[str],
    start: str | Config = "initial",
    episodes: int = 1,
    seed: int = 0,
    first: int = 0,
    env_options: Mapping[str, Any] | None = None,
    max_plans: int = 4,
    optimal_seconds: float = 5.0,
    on_operator: Callable[[int, OperatorRun], None] | None = None,
    on_task: Callable[[int, Solved], None] | None = None,
    experts: str | os.PathLike[str] | None = None,
    max_experts: int = 5,
    expert_noise: Noise | None = None,
    pictures: bool = False,
) -> SolveResult:
    """Poses ``episodes`` tasks from ``start`` to ``goal`` in a fresh ``env_name`` scene with
    ``env_options`` (any number of objects it offers) and solves each with the learned
    domain, skills and grounding. A start or goal is a configuration the environment names
    (:func:`nsil.envs.goals.named_configs`, e.g. ``"tower:peg3"``), ``"random"`` (a random
    legal configuration; a random start differs from the goal), ``"initial"`` (where
    exploration starts) or a :class:`~nsil.envs.base.Config` to set up; the goal may also
    be learned atoms (``frozenset({"(p1 disk1 disk2)", ...})``), taken as they are.
    Episode ``i`` draws its layout (and random configurations) and the policies' sampling
    noise from ``seed`` and ``i``. Episodes before ``first`` are not run: a stopped run goes
    on where it ended, each later episode the one an uninterrupted run would have had.

    Checked before the scene loads (:class:`~nsil.errors.InputError`): names the scene has
    no configuration for, a grounding trained for another domain, skills missing an
    operator. ``on_operator(i, run)`` hears of every operator as it ends and
    ``on_task(i, solved)`` of every task.

    With ``experts`` (a dataset path: made on the first showing kept, else appended to if
    it is one of this scene), the first
    ``max_experts`` operators that miss are shown again by the scripted demonstrator (the
    expert) from the state before them, and each successful showing is kept there; the
    task ends at that miss (the expert's help is not the skills' success). These are the
    few-shot demonstrations ``nsil finetune`` trains the skills further on.

    ``pictures``: every operator's run keeps a snapshot of the scene before and after it
    (:attr:`~nsil.execution.operators.OperatorRun.pictures`)."""
    from nsil.envs import make
    from nsil.envs.goals import named_configs
    from nsil.envs.options import scene_options, with_defaults
    from nsil.execution.grounded_executor import GroundedExecutor
    from nsil.execution.replanning import check_skills

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InputError(f"episodes must be an integer of at least 1, not {episodes!r}")
    if isinstance(first, bool) or not isinstance(first, int) or not 0 <= first <= episodes:
        raise InputError(f"first must be an integer from 0 to episodes ({episodes}), not {first!r}")
    if first and experts is not None:
        raise InputError(
            "first and experts do not go together: a run that goes on would not know how many "
            "showings the stopped one kept"
        )
    if isinstance(max_experts, bool) or not isinstance(max_experts, int) or max_experts < 0:
        raise InputError(f"max_experts must be an integer of 0 or more, not {max_experts!r}")
    options = scene_options(env_name, env_options, "seed argument")
    full = with_defaults(env_name, options)
    named = named_configs(env_name, full)
    _check_where("start", start, named, atoms_ok=False)
    _check_where("goal", goal, named, atoms_ok=True)
    grounding.check(learned)
    check_skills(learned, library)
    if experts is not None:
        from nsil.datasets import Dataset

        Dataset.check(experts, env_name, full)
    result = SolveResult(env_name, full, seed)
    children = np.random.SeedSequence(seed).spawn(episodes)
    env = make(env_name, seed=seed, **options)
    try:
        runner = GroundedExecutor(
            env,
            learned,
            library,
            grounding,
            max_plans=max_plans,
            optimal_seconds=optimal_seconds,
        )
        runner.pictures = pictures
        for i, child in enumerate(children):
            if i < first:
                continue
            layout, noise = child.spawn(2)
            env.rng = np.random.default_rng(layout)
            runner.seed = int(noise.generate_state(1)[0])
            goal_atoms, shown_goal = _grounded_goal(env, runner, goal, named)
            start_config = _config(env, start, named)
            for _ in range(100):  # a random start other than the goal
                env.reset(start_config)
                if start != "random" or runner.fluent(runner.state()) != runner.fluent(goal_atoms):
                    break
                start_config = env.random_config()
            shown_start = (
                start if isinstance(start, str) and start != "random" else str(start_config)
            )
            report = None if on_operator is None else (lambda op, i=i: on_operator(i, op))
            shown = None
            if experts is not None and len(result.experts) < max_experts:
                shown = _expert(env, experts, full, result, expert_noise, runner.seed, max_experts)
            episode = runner.solve(goal_atoms, on_operator=report, on_miss=shown)
            solved = Solved(shown_start, shown_goal, episode)
            result.tasks.append(solved)
            if on_task is not None:
                on_task(i, solved)
    finally:
        env.close()
    return result


def _expert(
    env: Env,
    path: str | os.PathLike[str],
    options: dict[str, Any],
    result: SolveResult,
    noise: Noise | None,
    seed: int,
    most: int,
) -> OnMiss:
    """The ``on_miss`` that has the scripted demonstrator show a missed operator again
    from the state before it, keeping the showing in the dataset at ``path`` (its episode
    name in ``result.experts``) when it reaches its configuration, up to ``most`` in all.
    The task ends at the miss either way, and its reason says whether the expert showed
    the operator, could not (the learned binding names no legal move of the scene there, or
    the showing missed its configuration) or had no showings left."""
    from nsil.datasets import Dataset
    from nsil.demos import demonstrate
    from nsil.envs.base import Skill

    def show(label: str, args: tuple[str, ...], before: Any) -> str:
        missed = f"{label}({', '.join(args)})"
        if len(result.experts) >= most:
            return f"ended where {missed} missed (no expert showing left of {most})"
        env.restore(before)
        skill = Skill(label, args)
        if skill not in env.skills(env.detect()):
            return (
                f"ended where {missed} missed; the expert could not show it: it is no legal "
                "move of the scene there"
            )
        demo = demonstrate(env, skill, seed=seed + len(result.experts), noise=noise, state=before)
        if not demo.success:
            return f"ended where {missed} missed; the expert's showing missed its configuration"
        data = Dataset(path, env=env.name, env_config=options, mode="a")
        result.experts.append(data.append(demo))
        return f"ended where {missed} missed (an expert showed it)"

    return show
