"""Few-shot repair of trained skills: go on training only the step policies that failed.

The paper's "5 + experts": where the learned skills failed on a bigger task, a few expert
demonstrations are recorded there, and the affected action steps are trained further on the
old demonstrations and the new ones together (so they do not forget the old layouts). Every
other step is kept as it was, and so is each fine-tuned step's termination and view.
"""

from __future__ import annotations

import copy
import os
import time
from collections.abc import Mapping, Sequence
from typing import Any

from nsil.asp.model import LearnedDomain
from nsil.errors import DatasetError, InputError
from nsil.skills.library import (
    Progress,
    SkillLibrary,
    TrainedSkill,
    schema_for,
    shown_seeds,
    step_progress,
    trained_on,
    training_sets,
)
from nsil.skills.steps import step_data

__all__ = ["finetune_skills"]


def finetune_skills(
    library: SkillLibrary,
    episodes: Sequence[dict[str, Any]],
    learned: LearnedDomain,
    steps: Mapping[str, Sequence[int]],
    *,
    iterations: int = 1000,
    lr_scale: float = 0.3,
    rotations: int = 16,
    seed: int = 0,
    progress: Progress | None = None,
    source: str | os.PathLike[str] | None = None,
) -> SkillLibrary:
    """A copy of ``library`` whose steps ``steps`` (per label, 1-based) were trained
    ``iterations`` more steps on ``episodes`` (the demonstrations the library was trained
    on and the new ones). Those it was trained on (found by the seeds it recorded) decide
    the steps, as they did in training, and every episode is read through the trained
    steps' views; without recorded seeds all of them decide, and they must then segment
    into the library's steps. Otherwise, or for a step that has no policy (it holds every
    dimension), a :class:`~nsil.errors.DatasetError` or :class:`~nsil.errors.InputError`
    says which."""
    from nsil.skills.augment import rotated

    where = str(source) if source is not None else None
    if isinstance(iterations, bool) or not isinstance(iterations, int) or iterations < 1:
        raise InputError(f"iterations must be an integer of at least 1, not {iterations!r}")
    for label, wanted in steps.items():
        if label not in library.skills:
            raise InputError(f"the skills have no {label!r} ({', '.join(library.skills)})")
        have = library.skills[label].steps
        for k in wanted:
            if not 1 <= k <= len(have):
                raise InputError(f"{label} has steps 1-{len(have)}, not {k}")
            if have[k - 1].policy is None:
                raise InputError(f"{label} step {k} holds every dimension: it has no policy")
    chosen = training_sets(episodes, learned, list(steps), source, library.actions)
    recorded = set((library.training_seeds or {}).get("demonstrations") or [])
    # The new demonstrations' seeds join the recorded ones: no evaluation may draw from them.
    seeds = dict(library.training_seeds or {})
    seeds["demonstrations"] = sorted(recorded | set(shown_seeds(chosen)))
    shown = [ep for eps in chosen.values() for ep in eps]
    recorded_on = trained_on(shown, library.trained_on)
    out = SkillLibrary(dict(library.skills), library.actions, seeds, recorded_on)
    for label, wanted in steps.items():
        old = library.skills[label]
        # The demonstrations the skill was trained on (by their recorded seeds) decide its
        # steps again, exactly as in training; the new ones are cut at those steps.
        before = [ep for ep in chosen[label] if ep.get("seed") in recorded]
        eps = before + [ep for ep in chosen[label] if ep.get("seed") not in recorded]
        keys = [(k, int(v.shape[-1])) for k, v in eps[0]["obs"].items()]
        try:
            _, data = step_data(schema_for(learned, label), eps, keys, layout=library.actions,
                                see_all=any(st.sees_all for st in old.steps), kept=old.steps,
                                decide=len(before) or None)
        except ValueError as e:
            raise DatasetError(f"{e}: they are not demonstrations of the same skill",
                               path=where) from None
        new_steps = list(old.steps)
        for k in sorted(set(wanted)):
            st, sd = old.steps[k - 1], data[k - 1]
            if sd.faces != st.faces:
                raise DatasetError(
                    f"{label} step {k} was trained on demonstrations "
                    f"{'with' if st.faces else 'without'} the boxes' sizes; these are "
                    f"{'with' if sd.faces else 'without'} them (record them again, or "
                    "fine-tune on the demonstrations the skills were trained on)",
                    path=where,
                )
            if progress:
                progress({"event": "step", "label": label, "step": k, "of": len(old.steps),
                          "free": st.free})
            t0 = time.monotonic()
            policy = copy.deepcopy(st.policy)
            seen = rotated(
                sd.episodes, len(sd.focus), sd.free, rotations, seed, sd.pose, library.actions
            )
            policy.finetune(seen, iterations, lr_scale=lr_scale, seed=seed,
                            progress=step_progress(progress, label, k - 1))
            new_steps[k - 1] = copy.copy(st)
            new_steps[k - 1].policy = policy
            new_steps[k - 1].seconds = time.monotonic() - t0
        info = dict(old.info) | {"finetuned": {"steps": sorted(set(wanted)),
                                               "iterations": iterations, "demos": len(eps)}}
        out.skills[label] = TrainedSkill(label, new_steps, len(eps), info)
    return out
