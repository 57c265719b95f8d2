"""Action steps found in real scripted demonstrations, and the oracle on a learned domain."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import nsil
from nsil import reference
from nsil.demos import demonstrate
from nsil.envs import make
from nsil.skills import SegmentationError, View, focus, gamma, segment
from nsil.skills.focus import carried


@pytest.fixture(scope="module")
def stack_demos():  # type: ignore[no-untyped-def]
    env = make("stack", seed=0)
    demos = []
    for i in range(4):
        env.reset(env.initial_config())
        skills = env.skills(env.detect())
        demos.append(demonstrate(env, skills[i % len(skills)], seed=10 + i, snapshots=False))
    env.close()
    assert all(d.success for d in demos)
    return demos


def test_moves_split_into_across_down_grasp_up_across_down_release(stack_demos) -> None:  # type: ignore[no-untyped-def]
    seg = segment([d.actions for d in stack_demos])
    assert seg.level_dims == [6]  # the gripper command sits at its extremes
    assert seg.motion_dims == [0, 1, 2]  # xyz; the orientation corrections are small
    assert seg.groups == [[0, 1], [2]]  # x and y move together, z on its own
    patterns = [(s.pattern.driving, s.pattern.levels) for s in seg.steps]
    xy, z, still, opened, closed = (0, 1), (2,), (), (-1,), (1,)
    # Across and down to the cube (open), grasp (still, closing), up, across and down to
    # the target (closed), release (still, opening), then the retreat up (open).
    assert patterns == [
        (xy, opened), (z, opened), (still, closed), (z, closed),
        (xy, closed), (z, closed), (still, opened), (z, opened),
    ]  # fmt: skip
    # Some have an extra short correction somewhere (aligned away: the boundaries below
    # still agree with the scripted phases); with these seeds two of the four.
    assert 0.5 <= seg.consistent < 1.0
    # Found boundaries agree with the scripted phases (never shown to the segmenter).
    for d, bounds in zip(stack_demos, seg.bounds, strict=True):
        assert abs(bounds[2][0] - d.phases.index("pick")) <= 3
        assert abs(bounds[6][0] - d.phases.index("drop")) <= 3
        assert bounds[-1][1] == len(d.actions)
    # The gripper is held in every step; a still step's policy outputs nothing moving; x
    # and y are free or held together.
    assert all(6 in s.held for s in seg.steps)
    assert seg.steps[0].held[6] == pytest.approx(-1.0)
    assert not set(seg.steps[2].free) & {0, 1, 2}
    assert all((0 in s.free) == (1 in s.free) for s in seg.steps)


def test_the_steps_read_the_action_layout_not_fixed_dimensions(stack_demos) -> None:  # type: ignore[no-untyped-def]
    from nsil.actions import PANDA, ActionLayout
    from nsil.skills.steps import step_data

    # The same demonstrations with their action numbers in reverse order, and a layout
    # that says so: every step must come out the same, its dimensions renumbered.
    flipped = ActionLayout(
        names=PANDA.names[::-1], translation=(6, 5, 4), rotation=(3, 2, 1), gripper=0
    )
    learned = nsil.learn_domain(reference.anonymous_graph(reference.stack(3)))
    move = learned.actions[0]
    keys = [(k, int(np.shape(v)[-1])) for k, v in stack_demos[0].obs.items()]
    runs = {}
    for layout, order in ((PANDA, slice(None)), (flipped, slice(None, None, -1))):
        episodes = [
            {"obs": d.obs, "actions": d.actions[:, order], "entities": d.skill.entities}
            for d in stack_demos
        ]
        runs[layout.names] = step_data(move, episodes, keys, layout=layout)[1]
    before, after = runs[PANDA.names], runs[flipped.names]
    assert len(before) == len(after) == 8
    for old, new in zip(before, after, strict=True):
        assert new.free == sorted(6 - d for d in old.free)
        assert new.held == pytest.approx({6 - d: v for d, v in old.held.items()})
        assert (new.focus, new.axes, new.turns, new.goal_groups) == (
            old.focus, old.axes, old.turns, old.goal_groups
        )
        assert (old.attitude is None) == (new.attitude is None)
        for (o1, a1), (o2, a2) in zip(old.episodes, new.episodes, strict=True):
            assert np.array_equal(o1, o2) and np.array_equal(a1, a2[:, ::-1])
    assert ActionLayout.from_json(flipped.to_json()) == flipped
    assert flipped.axis(5) == 1 and flipped.axis(0) is None
    assert list(flipped.still(grip=1.0)) == [1.0] + [0.0] * 6
    with pytest.raises(ValueError, match="each of its 3 dimensions once"):
        ActionLayout(names=("a", "b", "c"), translation=(0, 1), gripper=1)


def test_a_demonstration_may_skip_a_step() -> None:
    def run(*parts: tuple[tuple[float, float, float, float], int]) -> np.ndarray:
        return np.concatenate([np.tile([*a[:3], 0, 0, 0, a[3]], (n, 1)) for a, n in parts])

    across, down, grasp = (0.6, 0.6, 0.0, -1.0), (0.0, 0.0, -0.8, -1.0), (0.0, 0.0, 0.0, 1.0)
    full = [run((across, 8), (down, 10), (grasp, 6)) for _ in range(3)]
    # This one starts right above its cube: nothing to cross.
    seg = segment([*full, run((down, 12), (grasp, 6))])
    assert [s.pattern.driving for s in seg.steps] == [(0, 1), (2,), ()]
    assert seg.bounds[3] == [(0, 0), (0, 12), (12, 18)]
    assert seg.bounds[0] == [(0, 8), (8, 18), (18, 24)]


def test_a_step_few_demonstrations_show_is_dropped() -> None:
    def run(*parts: tuple[tuple[float, float, float, float], int]) -> np.ndarray:
        return np.concatenate([np.tile([*a[:3], 0, 0, 0, a[3]], (n, 1)) for a, n in parts])

    across, down, grasp = (0.6, 0.6, 0.0, -1.0), (0.0, 0.0, -0.8, -1.0), (0.0, 0.0, 0.0, 1.0)
    diagonal, lift = (0.6, 0.6, -0.8, -1.0), (0.0, 0.0, 0.8, 1.0)
    # Two share a diagonal flicker; the other three differ from each other, so the two's
    # sequence is the most common one, but most demonstrations show no diagonal step.
    shared = [run((across, 8), (diagonal, 6), (down, 10), (grasp, 6)) for _ in range(2)]
    others = [run((across, 8), (down, 10), (grasp, 6)), run((down, 12), (grasp, 6)),
              run((across, 8), (down, 10), (grasp, 6), (lift, 5))]
    seg = segment([*shared, *others])
    assert [s.pattern.driving for s in seg.steps] == [(0, 1), (2,), ()]
    assert seg.info["dropped"] == 1
    assert seg.bounds[2] == [(0, 8), (8, 18), (18, 24)]
    assert all(seg.bounds[i][-1][1] == len(d) for i, d in enumerate([*shared, *others]))
    # Shown by at least half, a step stays.
    seg = segment([*shared, shared[0], *others[:2]])
    assert [s.pattern.driving for s in seg.steps] == [(0, 1), (0, 1, 2), (2,), ()]
    assert seg.info["dropped"] == 0


def test_scenes_of_one_setting_may_differ_in_their_objects() -> None:
    """A showing recorded on a bigger scene (disk4) trains beside 3-disk demonstrations;
    another key or size is another setting."""
    from nsil.skills.library import _same_setting

    three = [("disk1_pos", (3,)), ("disk1_half", (3,)), ("eef_pos", (3,)), ("gripper_qpos", (2,))]
    four = [*three, ("disk4_pos", (3,)), ("disk4_half", (3,)), ("disk4_quat", (4,))]
    assert _same_setting(three, four) and _same_setting(four, three)
    assert not _same_setting(three, [*three[:3], ("gripper_qpos", (1,))])
    assert not _same_setting(three, three[:3])  # no gripper reading: not an object's key
    assert not _same_setting(three, [*three, ("disk4_half", (3,))])  # no disk4_pos


def test_a_step_attends_to_the_objects_it_brings_the_hand_to(stack_demos) -> None:  # type: ignore[no-untyped-def]
    from nsil.skills.steps import step_data

    learned = nsil.learn_domain(reference.anonymous_graph(reference.stack(3)))
    move = learned.actions[0]
    episodes = [
        {"obs": d.obs, "actions": d.actions, "entities": d.skill.entities} for d in stack_demos
    ]
    keys = [(k, int(np.shape(v)[-1])) for k, v in stack_demos[0].obs.items()]
    seg, steps = step_data(move, episodes, keys)
    moved = gamma(move, stack_demos[0].skill.entities).index(stack_demos[0].skill.entities[0])
    # The move across and the descent go to the cube they pick, and see nothing else; the
    # grasp goes nowhere and keeps every object gamma kept.
    assert steps[0].focus == steps[1].focus == [moved]
    assert steps[2].focus == [0, 1, 2]
    # No step turns the hand, so none sees orientations: offsets and the fingers only, and
    # the terminations' candidates index that layout. The move across only holds the
    # hand's height (every demonstration starts at home): it sees the offset along x and
    # y; the descent also closes the horizontal gap, so it sees all three; the grasp, still,
    # all three of every object.
    assert not any(sd.turns for sd in steps)
    assert [sd.axes for sd in steps[:3]] == [(0, 1), (0, 1, 2), (0, 1, 2)]
    assert steps[0].episodes[0][0].shape[1] == 2 + 2
    assert steps[2].episodes[0][0].shape[1] == 3 * 3 + 2
    assert steps[0].goal_groups == [[0, 1], [2], [3]]
    # the descent: its whole offset (it closes x and y on the way down), and the fingers
    assert steps[1].goal_groups == [[0, 1, 2], [3], [4]]
    assert steps[2].goal_groups == [[d] for d in range(11)]  # a still step: anything
    assert steps[7].axes == (2,)  # the retreat moves up only
    # A step acts along the axes it sees: the across holds its height, the lift and the
    # retreat their x and y (at the demonstrations' median command), the descents correct
    # all three.
    assert [sd.free for sd in steps] == [[0, 1], [0, 1, 2], [], [2], [0, 1], [0, 1, 2], [], [2]]
    assert 2 in steps[0].held and {0, 1} <= set(steps[7].held)
    assert all(sd.episodes[0][1].shape[1] == len(sd.free) for sd in steps)
    # Every step holds the hand's orientation the way the demonstrator did: its commands
    # follow the tilt with the scripted gain (2) times the noise's mean (1.5).
    gains = [sd.attitude.gain for sd in steps if sd.attitude is not None]
    assert len(gains) == 8 and all(2.5 < g < 3.5 for g in gains)
    # With an overlap, the descent's policy also learns from the last 6 steps of the move
    # across; its termination only from the descent itself. A step after a still one (the
    # grasp, then up) borrows nothing. Off by default.
    assert steps[1].leads == [0] * len(stack_demos)
    _, lead = step_data(move, episodes, keys, overlap=6)
    assert lead[1].leads == [6] * len(stack_demos)
    assert [len(o) for o in lead[1].stretches()] == [b[1][1] - b[1][0] for b in seg.bounds]
    assert lead[2].leads == lead[3].leads == [0] * len(stack_demos)
    # Fine-tuning reads demonstrations through the views the trained steps fixed, not
    # through views inferred again: here the move across is told to see all three cubes
    # and to drive z too, and its data follow; a kept list of another length is refused.
    wider = [dataclasses.replace(sd, focus=[0, 1, 2], free=[0, 1, 2]) for sd in steps]
    _, kept = step_data(move, episodes, keys, kept=wider)
    assert kept[0].focus == [0, 1, 2] and kept[0].free == [0, 1, 2]
    assert kept[0].episodes[0][0].shape[1] == 3 * 2 + 2
    assert kept[0].episodes[0][1].shape[1] == 3
    assert [sd.focus for sd in kept[1:]] == [sd.focus for sd in wider[1:]]
    with pytest.raises(ValueError, match="segment into 8 steps, the trained skill has 7"):
        step_data(move, episodes, keys, kept=wider[:7])
    # Synthetic: object 1 ends 5 cm apart across demonstrations, object 0 at one offset.
    runs = []
    for end in (0.0, 0.05, -0.05):
        run = np.zeros((10, 2 * 9 + 2))
        run[:, 0] = np.linspace(0.3, 0.0, 10)
        run[:, 9] = np.linspace(0.3, end, 10)
        runs.append(run)
    assert focus(runs, 2) == [0]
    # A move across ends over object 0 at heights 4 cm apart: it counts along x and y only.
    runs = []
    for height in (0.0, 0.04, 0.08):
        run = np.zeros((10, 2 * 9 + 2))
        run[:, 0] = np.linspace(0.3, 0.0, 10)
        run[:, 2] = height
        run[:, 9] = np.linspace(0.3, 0.3 - height, 10)
        runs.append(run)
    assert focus(runs, 2, axes=(0, 1)) == [0]
    assert focus(runs, 2) == [0, 1]  # along all three nothing ends in one place
    # A descent onto a disk (object 0) that sits on another (object 1): both end alike
    # within 2 cm, but the hand ends at the disk it grasps; the one under it is 4-5 cm
    # below by the two disks' sizes, which vary with the move.
    runs = []
    for under in (0.044, 0.05, 0.052):
        run = np.zeros((10, 2 * 9 + 2))
        run[:, 2] = np.linspace(0.2, 0.004, 10)
        run[:, 9 + 2] = run[:, 2] + under
        runs.append(run)
    assert focus(runs, 2) == [0]
    # The carry: the cube (object 0) stays in the hand while the target comes 30 cm closer.
    assert steps[4].anchor == moved and steps[3].anchor == moved
    assert steps[0].anchor is None and steps[7].anchor is None  # reach, retreat: nothing held
    runs = []
    for _ in range(3):
        run = np.zeros((10, 2 * 9 + 2))
        run[:, 0] = 0.01 + np.random.default_rng(1).normal(0, 1e-3, 10)
        run[:, 9] = np.linspace(0.3, 0.0, 10)
        runs.append(run)
    assert carried(runs, 2) == 0
    assert carried([r[:1].repeat(10, axis=0) for r in runs], 2) is None  # nothing moves
    assert focus([np.zeros((5, 20))] * 2, 2) == [0, 1]  # no travel: keep both
    # A lift to one height above the table (object 1, a workspace frame) from towers of
    # three heights: it ends 0-2 cm apart from the disk it lifted off (object 0; 8 mm
    # standard deviation, under the 2 cm spread), at one offset from the table: the table
    # is what it goes to. Where nothing is gone to, the frame is not kept.
    runs = []
    for tower in (0.0, 0.01, 0.02):
        run = np.zeros((10, 2 * 9 + 2))
        run[:, 2] = np.linspace(0.0, -0.3 + tower, 10)
        run[:, 9 + 2] = np.linspace(-0.1 - tower, -0.4, 10)
        runs.append(run)
    assert focus(runs, 2, axes=(2,), frames=1) == [1]
    assert focus([np.zeros((5, 20))] * 2, 2, frames=1) == [0]


def test_a_step_sees_the_offsets_it_drives_or_closes() -> None:
    from nsil.skills.steps import offset_axes

    rng = np.random.default_rng(0)
    runs = []
    for _ in range(5):
        # A move across (x and y) from a random start: the height offset stays where it
        # began, while x and y close on one point.
        run = np.zeros((10, 9 + 2))
        start = rng.uniform(-0.3, 0.3, 3)
        run[:, 0] = np.linspace(start[0], 0.0, 10)
        run[:, 1] = np.linspace(start[1], 0.0, 10)
        run[:, 2] = start[2] + rng.normal(0, 1e-3, 10)
        runs.append(run)
    # Driving x and y, free in all three: z is left out, its offset only says where it began.
    assert offset_axes(runs, [0], None, driving=(0, 1), free=(0, 1, 2)) == (0, 1)
    # A descent (z) that also closes the horizontal gap keeps x and y.
    assert offset_axes(runs, [0], None, driving=(2,), free=(0, 1, 2)) == (0, 1, 2)
    # Measured from a carried object (the anchor, object 1): object 0 relative to it.
    carry = [np.concatenate([r[:, :9], r[:, :9] * 0 + r[0, :9], r[:, 9:]], axis=1) for r in runs]
    assert offset_axes(carry, [0], 1, driving=(0, 1), free=(0, 1, 2)) == (0, 1)
    # A still step keeps every axis: it may end on any of them.
    assert offset_axes(runs, [0], None, driving=(), free=()) == (0, 1, 2)
    # The view then keeps those axes, in order, and rejects anything else.
    graph = reference.anonymous_graph(reference.hanoi(2, 3))
    move = nsil.learn_domain(graph, timeout=120).actions[0]
    keys = [(f"{o}_{k}", w) for o in ("disk1", "peg2") for k, w in (("pos", 3), ("quat", 4))]
    keys += [("eef_pos", 3), ("eef_quat", 4), ("gripper_qpos", 2)]
    obs = {k: np.zeros(w) for k, w in keys}
    obs["disk1_pos"], obs["eef_quat"] = np.array([0.1, 0.2, 0.8]), np.array([1.0, 0, 0, 0])
    view = View.of(move, ("disk1", "disk2", "peg2"), keys, focus=[0], turns=False, axes=(0, 1))
    assert view.pose == 2 and np.allclose(view(obs), [0.1, 0.2, 0.0, 0.0])
    with pytest.raises(ValueError, match="increasing"):
        View.of(move, ("disk1", "disk2", "peg2"), keys, axes=(1, 0))


def test_segmenting_nothing_is_an_error() -> None:
    with pytest.raises(SegmentationError):
        segment([])
    with pytest.raises(SegmentationError):
        segment([np.zeros((0, 7))])
    with pytest.raises(SegmentationError, match="decide must be from 1 to 1, not 2"):
        segment([np.zeros((5, 7))], decide=2)


def _phases(*lengths: int) -> np.ndarray:  # type: ignore[type-arg]
    """Actions in phases of the given lengths: along x, then z, then still, closing the
    gripper in the last phase."""
    parts = []
    for k, n in enumerate(lengths):
        a = np.zeros((n, 7))
        a[:, 6] = 1.0 if k == len(lengths) - 1 else -1.0
        if k < 2:
            a[:, k * 2] = 0.8
        parts.append(a)
    return np.concatenate(parts)


def test_the_demonstrations_that_decide_the_steps_keep_them() -> None:
    # Three demonstrations cross, descend and close; four new ones skip the crossing. All
    # seven together drop the crossing (fewer than half show it). With decide=3 the first
    # three alone decide the steps and their held values, exactly as they do alone, and
    # the new ones are cut at those steps, their crossing empty.
    old = [_phases(10, 8, 6), _phases(12, 9, 6), _phases(11, 7, 6)]
    new = [_phases(0, n, 6) for n in (8, 9, 7, 8)]
    alone = segment(old)
    assert len(alone.steps) == 3 and len(segment([*old, *new]).steps) == 2
    kept = segment([*old, *new], decide=3)
    assert [s.pattern for s in kept.steps] == [s.pattern for s in alone.steps]
    assert [s.held for s in kept.steps] == [s.held for s in alone.steps]
    assert kept.bounds[:3] == alone.bounds
    assert all(b[0][1] == b[0][0] for b in kept.bounds[3:])


def test_oracle_keeps_the_changed_objects_relative_to_the_hand() -> None:
    graph = reference.anonymous_graph(reference.hanoi(2, 3))
    learned = nsil.learn_domain(graph, timeout=120)
    move = learned.actions[0]
    binding = ("disk1", "disk2", "peg2")
    assert gamma(move, binding) == binding  # a move changes the disk, its old and new support
    keys = [
        (f"{o}_{k}", w)
        for o in ("disk1", "disk2", "peg1", "peg2", "peg3")
        for k, w in (("pos", 3), ("quat", 4))
    ] + [("eef_pos", 3), ("eef_quat", 4), ("gripper_qpos", 2)]
    view = View.of(move, binding, keys)
    down = np.array([1.0, 0.0, 0.0, 0.0])  # the hand pointing down: 180 degrees about x
    obs = {k: np.zeros(w) for k, w in keys}
    for o in ("disk1", "disk2", "peg2"):
        obs[f"{o}_quat"] = np.array([0.0, 0.0, 0.0, 1.0])
    obs["disk1_pos"] = np.array([0.1, 0.2, 0.8])
    obs["eef_pos"], obs["eef_quat"] = np.array([0.0, 0.0, 1.0]), down
    obs["gripper_qpos"] = np.array([0.04, -0.04])
    x = view(obs)
    assert x.shape == (view.width,) == (9 * 3 + 2,)
    # 10 cm along x, 20 cm along y and 20 cm below the hand, along the world's axes.
    assert np.allclose(x[:3], [0.1, 0.2, -0.2], atol=1e-6)
    # The disk sits upright, the hand points down: in the hand's frame the disk's x axis is
    # the hand's x axis, its y axis the hand's -y (no sign to flip, unlike a quaternion).
    assert np.allclose(x[3:9], [1, 0, 0, 0, -1, 0], atol=1e-6)
    # Carrying disk1, the offsets are from it: peg2 seen from the carried disk.
    obs["peg2_pos"] = np.array([0.3, 0.0, 0.8])
    carry = View.of(move, binding, keys, focus=[2], anchor=0)
    assert carry.objects == ("peg2",) and carry.anchor == "disk1"
    assert np.allclose(carry(obs)[:3], [0.2, -0.2, 0.0], atol=1e-6)
    # Between faces: peg2's top (2 cm above its centre) above disk1's bottom (3 cm below its
    # centre); the boxes' sizes are geometry, not inputs of their own.
    sized = keys + [(f"{o}_half", 3) for o in ("disk1", "disk2", "peg2")]
    obs |= {"disk1_half": np.array([0.03, 0.03, 0.03]), "peg2_half": np.array([0.1, 0.1, 0.02])}
    obs["disk2_half"] = np.array([0.04, 0.04, 0.04])
    faces = View.of(move, binding, sized, focus=[2], anchor=0, faces=True)
    assert faces.faces and faces.extras == () and faces.width == carry.width
    assert np.allclose(faces(obs)[:3], [0.2, -0.2, 0.05], atol=1e-6)
    assert np.allclose(faces(obs)[3:], carry(obs)[3:])
    # Faces need a carried box: the hand's offsets stay between centres.
    assert not View.of(move, binding, sized, faces=True).faces
    with pytest.raises(KeyError):
        faces({k: v for k, v in obs.items() if k != "peg2_half"})
    # Without orientations: the offsets and the fingers only.
    flat = View.of(move, binding, keys, turns=False)
    assert flat.pose == 3 and flat.width == 3 * 3 + 2
    full = view(obs)
    assert np.allclose(flat(obs), np.concatenate([full[0:3], full[9:12], full[18:21], full[27:]]))
    # The table frame, listed after gamma's objects when observed: a carried box's height
    # above it runs from the box's centre even between faces (the hand carries at one
    # height above the table whatever the box), while the peg's still runs between faces.
    framed = [*sized, ("table_pos", 3), ("table_quat", 4), ("table_half", 3)]
    obs |= {"table_pos": np.array([0.0, 0.0, 0.8]), "table_quat": np.array([0.0, 0, 0, 1])}
    obs["table_half"] = np.array([0.5, 0.5, 0.0])
    assert View.of(move, binding, framed).objects == (*binding, "table")
    lift = View.of(move, binding, framed, focus=[2, 3], anchor=0, faces=True)
    assert lift.objects == ("peg2", "table") and lift.frames == (False, True)
    assert np.allclose(lift(obs)[:3], faces(obs)[:3], atol=1e-6)
    assert np.allclose(lift(obs)[9:12], [-0.1, -0.2, 0.0], atol=1e-6)
    assert View.of(move, binding, sized).frames == ()  # none observed: none listed
    with pytest.raises(ValueError, match="takes 3 objects"):
        gamma(move, ("disk1",))


def test_turned_demonstrations_keep_their_geometry() -> None:
    from nsil.skills.augment import rotated

    rng = np.random.default_rng(0)
    obs = rng.normal(0, 0.1, (6, 9 + 2)).astype(np.float32)
    act = rng.uniform(-0.5, 0.5, (6, 3)).astype(np.float32)
    out = rotated([(obs, act)], objects=1, free=[0, 1, 2], copies=3)
    assert len(out) == 4 and out[0][0] is obs
    for o, a in out[1:]:
        # Horizontal offsets and actions turn together: lengths and the angle between
        # them stay, heights and orientations do not change.
        assert np.allclose(
            np.linalg.norm(o[:, :2], axis=1), np.linalg.norm(obs[:, :2], axis=1), atol=1e-5
        )
        assert np.allclose(
            np.linalg.norm(a[:, :2], axis=1), np.linalg.norm(act[:, :2], axis=1), atol=1e-5
        )
        dot = lambda u, v: np.sum(u[:, :2] * v[:, :2], axis=1)  # noqa: E731
        assert np.allclose(dot(o, a), dot(obs, act), atol=1e-5)
        assert np.allclose(o[:, 2:], obs[:, 2:]) and np.allclose(a[:, 2], act[:, 2])
        assert not np.allclose(o[:, :2], obs[:, :2])
    # Offsets only (3 numbers per object): the same turn, at that layout.
    two = rng.normal(0, 0.1, (6, 2 * 3 + 2)).astype(np.float32)
    (_, _), (o, _) = rotated([(two, act)], objects=2, free=[0, 1, 2], copies=1, pose=3)
    for j in (0, 3):
        assert np.allclose(
            np.linalg.norm(o[:, j : j + 2], axis=1),
            np.linalg.norm(two[:, j : j + 2], axis=1),
            atol=1e-5,
        )
    assert np.allclose(o[:, [2, 5, 6, 7]], two[:, [2, 5, 6, 7]])
    # A step that only moves up and down is not turned.
    assert len(rotated([(obs, act[:, 2:])], objects=1, free=[2], copies=3)) == 1
