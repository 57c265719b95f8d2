"""Recording a set of demonstrations of one skill: the loop ``nsil demos`` and the benches
share.

Each demonstration moves an object demonstrated least so far (:func:`nsil.demos.next_task`),
and a share ``prelude`` of them starts where another, unrecorded, scripted skill left the
arm. Mid-task, an operator starts wherever the previous one ended (the hand above the object
it put down), never at the arm's home pose; demonstrations that all start at home teach a
move across from home only.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nsil.demos import Demo, demonstrate, least_shown, next_task
from nsil.demos.noise import Noise
from nsil.envs.base import Config, Env, Skill

__all__ = ["PRELUDE", "Recorded", "record", "shown_in", "top_up"]

PRELUDE = 0.5
"""The share of demonstrations recorded after an unrecorded scripted skill. Half: the
held-out runs of issue 17 (``benches/evaluate_skills.py``) were measured with it; a
training then sees moves from home (a task's first operator) and from mid-task alike."""


@dataclass
class Recorded:
    """How a recording went: demonstrations kept and attempts that failed (not kept)."""

    kept: int = 0
    failed: int = 0


def shown_in(episodes: Iterable[dict[str, Any]], label: str) -> Counter[str]:
    """Successful demonstrations of ``label`` per manipulated object (its first entity)."""
    return Counter(ep["entities"][0] for ep in episodes if ep["label"] == label and ep["success"])


def _leaves_free(env: Env, config: Config, before: Skill, label: str, obj: str) -> bool:
    """Whether ``obj`` can still be moved by a ``label`` skill after ``before``."""
    after = env.skills(env.expected(config, before))
    return any(s.label == label and s.entities[0] == obj for s in after)


def _after_prelude(
    env: Env, config: Config, skill: Skill, shown: Counter[str], rng: np.random.Generator
) -> Skill | None:
    """Runs a scripted skill that moves another object and leaves ``skill``'s free (else the
    object demonstrated least would not be the one demonstrated), then the ``skill.label``
    skill to demonstrate from there: of that object, else not of the object just put down
    (the hand is still right above it, so there would be no move across to learn). None
    when the scene then offers no such skill."""
    label, obj = skill.label, skill.entities[0]
    first = [
        s
        for s in env.skills(config)
        if s.entities[0] != obj and _leaves_free(env, config, s, label, obj)
    ]
    moved = None
    if first:
        before = first[int(rng.integers(len(first)))]
        demonstrate(env, before, seed=int(rng.integers(2**31)), snapshots=False)
        moved = before.entities[0]
    options = [s for s in env.skills(env.detect()) if s.label == label]
    options = (
        [s for s in options if s.entities[0] == obj]
        or [s for s in options if s.entities[0] != moved]
        or options
    )
    return least_shown(options, shown, rng) if options else None


def record(
    env: Env,
    label: str,
    n: int,
    rng: np.random.Generator,
    keep: Callable[[Demo], None],
    *,
    shown: Counter[str] | None = None,
    noise: Noise | None = None,
    prelude: float = PRELUDE,
    max_attempts: int | None = None,
    on_kept: Callable[[Recorded], None] | None = None,
) -> Recorded:
    """Records ``n`` successful ``label`` demonstrations in ``env``, handing each to ``keep``
    (failed attempts are dropped). ``shown``: demonstrations per object already kept (e.g.
    :func:`shown_in` a dataset being added to), updated as demonstrations are kept.
    Stops after ``max_attempts`` attempts (default ``3 n + 10``) with fewer kept; the
    caller says whether that is an error. ``on_kept`` hears of each demonstration kept."""
    if not 0.0 <= prelude <= 1.0:
        raise ValueError(f"prelude must be a share between 0 and 1, not {prelude}")
    counts = shown if shown is not None else Counter()
    limit = 3 * n + 10 if max_attempts is None else max_attempts
    done = Recorded()
    attempts = 0
    while done.kept < n and attempts < limit:
        attempts += 1
        config, skill = next_task(env, label, counts, rng)
        env.reset(config)
        chosen: Skill | None = skill
        if prelude > 0 and rng.random() < prelude:
            chosen = _after_prelude(env, config, skill, counts, rng)
        if chosen is None:
            done.failed += 1
            continue
        demo = demonstrate(env, chosen, seed=int(rng.integers(2**31)), noise=noise)
        if not demo.success:
            done.failed += 1
            continue
        keep(demo)
        counts[chosen.entities[0]] += 1
        done.kept += 1
        if on_kept is not None:
            on_kept(done)
    return done


def top_up(
    env: Env,
    data: Any,
    demos: int,
    rng: np.random.Generator,
    *,
    noise: Noise | None = None,
    prelude: float = PRELUDE,
) -> None:
    """Tops the dataset ``data`` up to ``demos`` successful demonstrations of every label of
    ``env`` (:func:`record`, each of the least shown object); ``ValueError`` when a label's
    demonstrations keep failing (``20 n + 20`` attempts for ``n`` missing)."""
    for label in env.labels:
        shown = shown_in(data, label)
        missing = demos - sum(shown.values())
        if missing <= 0:
            continue
        done = record(env, label, missing, rng, data.append, shown=shown, noise=noise,
                      prelude=prelude, max_attempts=20 * missing + 20)
        if done.kept < missing:
            raise ValueError(f"{label}: only {done.kept} of {missing} demonstrations "
                             f"succeeded in {done.kept + done.failed} attempts")
