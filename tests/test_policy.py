"""The diffusion policy on tiny data: it trains, acts, checkpoints atomically and resumes
exactly. Sizes are small so this runs in seconds on a CPU."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import TINY_POLICY
from nsil.policy import DiffusionPolicy, MinMax, PolicyConfig, Schedule, windows

TINY = dict(
    **TINY_POLICY,
    batch=32,
    iterations=300,
    warmup=20,
    checkpoint_every=100,
    dropout=0.0,
    sampling_steps=8,
)


@pytest.fixture(autouse=True)
def one_thread() -> None:
    torch.set_num_threads(1)


def _episodes(n: int = 6) -> list[tuple[np.ndarray, np.ndarray]]:
    # A reaching task: the action is the clipped step toward a goal given in the observation.
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        goal, pos = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        obs, act = [], []
        for _ in range(20):
            a = np.clip(goal - pos, -0.2, 0.2)
            obs.append(np.concatenate([pos, goal]))
            act.append(a)
            pos = pos + a
        out.append((np.array(obs), np.array(act)))
    return out


def test_schedule_and_normaliser() -> None:
    s = Schedule(100)
    assert s.betas.shape == (100,) and np.all(np.diff(s.alphas_cumprod) < 0)
    assert s.alphas_cumprod[-1] < 1e-3 < s.alphas_cumprod[0]
    assert s.sampling_steps(10)[0] == 99 and s.sampling_steps(10)[-1] == 0
    x = np.array([[0.0, 5.0, 1.0], [2.0, 5.0, 3.0]])
    n = MinMax.fit(x)
    assert np.allclose(n.normalise(x), [[-1, 0, -1], [1, 0, 1]])
    assert np.allclose(n.unnormalise(n.normalise(x)), x)
    assert np.allclose(n.normalise(np.array([[5.0, 9.0, -1.0]]), clip=True), [[1, 0, -1]])


def test_windows_pad_at_the_edges() -> None:
    obs = np.arange(5)[:, None].astype(float)
    act = np.arange(5)[:, None].astype(float) * 10
    o, a = windows([(obs, act)], n_obs=3, horizon=4)
    assert o.shape == (5, 3, 1) and a.shape == (5, 4, 1)
    assert o[0, :, 0].tolist() == [0, 0, 0] and a[-1, :, 0].tolist() == [40, 40, 40, 40]


def test_policy_learns_a_reaching_skill_and_resumes_exactly(tmp_path: Path) -> None:
    eps = _episodes()
    cfg = PolicyConfig(**TINY)  # type: ignore[arg-type]
    policy = DiffusionPolicy(4, 2, cfg).fit(eps, folder=tmp_path / "a")
    assert np.mean(policy.losses[-50:]) < 0.5 * np.mean(policy.losses[:50])
    obs = eps[0][0]
    chunk = policy.act(obs[:2])
    assert chunk.shape == (4, 2)
    # It points the right way (the training data's next action) from the start of every
    # training episode: within 60 degrees each time (noise would be, for all six, 1 in 700).
    for o, a in eps:
        first = policy.act(o[:2])[0]
        assert float(np.dot(first, a[1])) > 0.5 * np.linalg.norm(first) * np.linalg.norm(a[1])
    again = DiffusionPolicy.load(tmp_path / "a")
    assert np.allclose(again.act(obs[:2]), chunk, atol=1e-5)
    # Past the demonstrated range an observation reads as the range's edge (a descent
    # from higher than any demonstrated goes down as from the highest one).
    assert policy.obs_norm is not None
    far = obs[:2] + 10.0 * (policy.obs_norm.high - policy.obs_norm.low)
    edge = np.broadcast_to(policy.obs_norm.high, far.shape)
    assert np.allclose(policy.act(far, seed=3), policy.act(edge, seed=3), atol=1e-5)

    # Interrupted after its checkpoint at step 200 and resumed, training ends with the same
    # weights as without the interruption.
    def stop(event: dict[str, float]) -> None:
        if event["iteration"] == 250:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        DiffusionPolicy(4, 2, cfg).fit(eps, folder=tmp_path / "b", progress=stop)
    first = DiffusionPolicy.load(tmp_path / "b")
    assert first.step == 200 and first.seconds > 0
    resumed = DiffusionPolicy(4, 2, cfg).fit(eps, folder=tmp_path / "b")
    assert resumed.step == 300
    # Its training time goes on from the stopped run's, not from zero.
    assert resumed.seconds > first.seconds
    for p, q in zip(resumed.ema.parameters(), policy.ema.parameters(), strict=True):
        assert torch.allclose(p, q, atol=1e-5)
    assert not list((tmp_path / "b").glob("*.tmp"))
    # How many actions it executes per prediction is read only when acting: a finished
    # training resumed with another n_action trains no further and acts with the new one.
    fewer = DiffusionPolicy(4, 2, replace(cfg, n_action=2)).fit(eps, folder=tmp_path / "b")
    assert fewer.step == 300 and fewer.act(obs[:2]).shape == (2, 2)
    assert fewer.seconds == pytest.approx(resumed.seconds)  # saved, not the time to load

    # Saved for acting only: a smaller file that acts the same and refuses to resume.
    policy.save(tmp_path / "ship", for_acting=True)
    full = (tmp_path / "a" / "policy.pt").stat().st_size
    assert (tmp_path / "ship" / "policy.pt").stat().st_size < 0.6 * full
    shipped = DiffusionPolicy.load(tmp_path / "ship")
    assert np.allclose(shipped.act(obs[:2]), chunk, atol=1e-5)
    assert shipped.losses == [] and len(policy.losses) == 300  # no loss history shipped
    with pytest.raises(ValueError, match="acting weights only"):
        DiffusionPolicy(4, 2, cfg).fit(eps, folder=tmp_path / "ship")


def test_unreadable_checkpoints_are_clear_errors(tmp_path: Path) -> None:
    import json

    from nsil.errors import CheckpointError
    from nsil.policy import Termination
    from nsil.skills.library import SkillLibrary

    cfg = PolicyConfig(**{**TINY, "iterations": 5, "warmup": 1})  # type: ignore[arg-type]
    DiffusionPolicy(4, 2, cfg).fit(_episodes(2), folder=tmp_path / "p")
    with pytest.raises(CheckpointError, match="no such checkpoint") as e:
        DiffusionPolicy.load(tmp_path / "nowhere")
    assert e.value.path == str(tmp_path / "nowhere" / "policy.pt")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "policy.pt").write_bytes(b"not a checkpoint")
    (tmp_path / "bad" / "termination.pt").write_bytes(b"")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        DiffusionPolicy.load(tmp_path / "bad")
    with pytest.raises(CheckpointError, match=r"termination\.pt: not a readable"):
        Termination.load(tmp_path / "bad")
    # A setting this version does not know (a newer version's checkpoint) is named.
    state = torch.load(tmp_path / "p" / "policy.pt", weights_only=False)
    state["config"]["future_knob"] = 3
    torch.save(state, tmp_path / "p" / "policy.pt")
    with pytest.raises(CheckpointError, match="future_knob are unknown"):
        DiffusionPolicy.load(tmp_path / "p")
    del state["ema"]
    torch.save(state, tmp_path / "p" / "policy.pt")
    with pytest.raises(CheckpointError, match="lacks ema"):
        DiffusionPolicy.load(tmp_path / "p")
    with pytest.raises(CheckpointError, match="not a skill library"):
        SkillLibrary.load(tmp_path / "bad")
    (tmp_path / "bad" / "skills.json").write_text('{"skills": \n oops}')
    with pytest.raises(CheckpointError, match=r"skills\.json:2:"):
        SkillLibrary.load(tmp_path / "bad")
    assert json.loads((tmp_path / "p" / "config.json").read_text())["iterations"] == 5


def test_termination_fires_at_the_demonstrated_end_only(tmp_path: Path) -> None:
    from nsil.policy import Stopper, Termination, TerminationConfig
    from nsil.policy.termination import goal_dims
    from nsil.skills.steps import goal_groups

    # A move across (x, y) toward an offset of zero, 20-30 cm long, as a P-controller
    # closes it; the height (z) and a tilt stay put but end alike in every demonstration.
    rng = np.random.default_rng(0)
    runs = []
    for _ in range(5):
        start = rng.uniform(0.2, 0.3) * np.array([np.cos(a := rng.uniform(0, 6.3)), np.sin(a)])
        xy = [start * 0.8**t for t in range(20)]
        run = np.zeros((20, 9 + 2))
        run[:, :2] = xy
        run[:, 2] = -0.1
        run[:, 5] = np.linspace(0.05, 0.0, 20) + rng.normal(0, 1e-3, 20)  # the tilt
        runs.append(run)
    assert 5 in goal_dims(runs)  # the tilt too ends at one value ...
    # ... but a move across goes somewhere along the axes it sees only, its offset one group
    groups = goal_groups((0, 1), objects=1, width=11, pose=9, axes=(0, 1, 2))
    assert groups == [[0, 1, 2], [9], [10]]
    assert goal_groups((0, 1, 3), objects=1, width=11) == [[0, 1, 2], list(range(3, 9)), [9], [10]]
    assert goal_groups((0, 1), objects=2, width=8, pose=3) == [[0, 1, 2], [3, 4, 5], [6], [7]]
    # Offsets along z only (a lift's view): the one number per object is its height.
    assert goal_groups((2,), objects=2, width=4, pose=1, axes=(2,)) == [[0], [1], [2], [3]]
    assert goal_groups((0, 1), objects=1, width=4, pose=2, axes=(0, 1)) == [[0, 1], [2], [3]]
    assert goal_groups((), objects=1, width=3) == [[0], [1], [2]]  # a still step: anything
    term = Termination(11, TerminationConfig(iterations=600)).fit(runs, groups)
    assert term.dims == [0, 1, 2]  # z ends alike and is part of the offset
    assert term.scale[0] == term.scale[1] == term.scale[2]
    assert term.done_probability(runs[0][-1]) > 0.5
    for away in (0.03, 0.1):  # 3 and 10 cm short of the end: not done
        probe = runs[0][-1].copy()
        probe[0] += away
        assert term.done_probability(probe) < 0.5
    # The step limit is a safeguard: 1.5 x the longest demonstration.
    stop = Stopper(term)
    far = runs[0][0]
    assert not any(stop(far) for _ in range(term.limit - 1)) and stop(far)
    again = Termination.load(term.save(tmp_path).parent)
    assert again.dims == term.dims
    assert again.done_probability(runs[0][-1]) == pytest.approx(term.done_probability(runs[0][-1]))
    assert term.duration is None  # a moving step is never timed


def _moves_across(
    rng: np.random.Generator, steps: int, far: float, miss: float, rate: float
) -> list[np.ndarray]:
    """Five demonstrated moves across as a P-controller closes them: observations of the
    x, y offset to the disk (starting 15 cm to ``far`` along y, ending within ``miss`` of
    it) and two open fingers."""
    runs = []
    for _ in range(5):
        start = np.array([rng.uniform(-0.05, 0.05), rng.uniform(0.15, far)])
        end = rng.uniform(-miss, miss, 2)
        run = np.zeros((steps, 4))
        run[:, :2] = end + (start - end) * rate ** np.arange(steps)[:, None]
        run[:, 2:] = 0.04
        runs.append(run)
    return runs


def test_the_done_region_is_round_in_metres_whichever_way_the_demonstrations_went() -> None:
    """Issue 17's cause, on small data: Hanoi's five moves across ran 15-21 cm along y and a
    few cm along x, ending within 1.5 cm of the disk (the demonstrator's lining-up error).
    Scaled axis by axis, "done" reached 6 cm along y and the learned across stopped there;
    the descent after it, judged on its height alone, fired with the disk still 2 cm to the
    side."""
    from nsil.policy import Termination, TerminationConfig
    from nsil.skills.steps import goal_groups

    rng = np.random.default_rng(3)
    runs = _moves_across(rng, 20, far=0.21, miss=0.015, rate=0.8)
    cfg = TerminationConfig(iterations=1500)
    term = Termination(4, cfg).fit(runs, goal_groups((0, 1), 1, 4, pose=2, axes=(0, 1)))
    assert term.dims == [0, 1]
    ends = np.stack([r[-1] for r in runs])
    for axis in (0, 1):  # 5 cm short along either axis: not done
        probe = ends.mean(axis=0).copy()
        probe[axis] += 0.05
        assert term.done_probability(probe) < 0.5, axis
    assert all(term.done_probability(r[-1]) > 0.5 for r in runs)
    # A descent drives z and closes the sideways gap: its offset is watched whole.
    down = []
    for _ in range(5):
        run = np.zeros((15, 5))
        gap = rng.uniform(-0.015, 0.015, 2)
        closing = 0.75 ** np.arange(15)[:, None]  # a closed-loop descent slows at the end
        run[:, :2] = gap[None] * closing
        run[:, 2:3] = 0.01 + 0.14 * closing
        run[:, 3:] = 0.04
        down.append(run)
    term = Termination(5, cfg).fit(down, goal_groups((2,), 1, 5, pose=3, axes=(0, 1, 2)))
    assert term.dims == [0, 1, 2]
    at_height = down[0][-1].copy()
    at_height[1] += 0.02  # at the grasp height, 2 cm to the side
    assert term.done_probability(at_height) < 0.5
    assert term.done_probability(down[0][-1]) > 0.5


def test_a_moving_step_ends_in_its_ball_once_it_stops_closing_in(tmp_path: Path) -> None:
    """Issue 17's held-out cause, on small data: Hanoi's demonstrated moves across end
    anywhere within 3 cm of the disk, still moving (the demonstrator lines up roughly and
    the descent corrects the rest), so a classifier's "done" region reached 3-5 cm out and
    a learned across that was still heading for the disk at 0.5-0.8 of full speed ended
    there; the descent could not close the gap. A moving step ends inside the ball of its
    demonstrated ends only when it no longer gets closer to their mean."""
    from nsil.policy import Stopper, Termination, TerminationConfig
    from nsil.skills.steps import goal_groups

    runs = _moves_across(np.random.default_rng(5), 25, far=0.25, miss=0.02, rate=0.85)
    cfg = TerminationConfig()
    term = Termination(4, cfg).fit(runs, goal_groups((0, 1), 1, 4, pose=2, axes=(0, 1)))
    assert term.dims == [0, 1] and term.ball is not None
    ends = np.stack([r[-1][:2] for r in runs])
    assert term.ball == pytest.approx(np.linalg.norm(ends - ends.mean(0), axis=1).max())

    def run_to(path: list[float]) -> int | None:
        """Feeds a straight approach along y at these distances; when it ends."""
        stop = Stopper(term)
        for t, y in enumerate(path):
            obs = np.zeros(4)
            obs[:2] = term.center + np.array([0.0, y])
            obs[2:] = 0.04
            if stop(obs):
                return None if stop.limited else t
        return None

    inside = 0.8 * term.ball
    # Closing in at 1 cm per step: no end inside the ball until it passes the mean end ...
    passing = [0.2 - 0.01 * t for t in range(30)]
    ended = run_to(passing)
    assert ended is not None and passing[ended - 1] < 0.0
    # ... or stops there: it ends after ``patience`` observations that come no closer.
    settles = [max(inside, 0.2 - 0.01 * t) for t in range(40)]
    ended = run_to(settles)
    arrived = settles.index(inside)
    assert ended is not None and arrived <= ended <= arrived + cfg.patience
    # Stopped outside the ball: not done (the step limit ends it).
    assert run_to([max(1.5 * term.ball, 0.2 - 0.01 * t) for t in range(200)]) is None
    assert term.done_probability(np.r_[term.center, 0.04, 0.04]) == 1.0
    again = Termination.load(term.save(tmp_path).parent)
    assert again.ball == term.ball and again.dims == term.dims
    np.testing.assert_allclose(again.center, term.center)


def test_a_still_step_of_even_length_is_a_timed_hold(tmp_path: Path) -> None:
    from nsil.policy import Stopper, Termination, TerminationConfig

    # Grasps of disks of three widths: 12 control steps each, the fingers closing to a
    # different width, so no observation marks the end.
    runs = []
    for width, n in ((0.016, 12), (0.022, 11), (0.028, 13), (0.016, 12)):
        run = np.zeros((n, 5))
        run[:, 3:] = np.maximum(0.04 - 0.004 * np.arange(n), width)[:, None]
        runs.append(run)
    cfg = TerminationConfig(iterations=50)
    term = Termination(5, cfg).fit(runs, still=True)
    assert term.duration == 12 and term.limit == 20
    stop = Stopper(term)
    ended = [stop(runs[0][min(t, 11)]) for t in range(14)]
    # The first call sees the step's start; it ends after 12 control steps, not at its limit.
    assert ended.index(True) == 12 and not stop.limited
    assert Termination.load(term.save(tmp_path).parent).duration == 12
    # Lengths that vary (a wait on a cook timer) keep the classifier; so does a moving step.
    uneven = [np.zeros((n, 5)) for n in (5, 12, 30)]
    assert Termination(5, cfg).fit(uneven, still=True).duration is None
    assert Termination(5, cfg).fit(runs).duration is None
