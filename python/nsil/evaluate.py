"""The held-out evaluation of learned skills: tasks, layouts and sampling noise drawn from
an evaluation seed that no training used, success counted per task kind and per move with
95 % Wilson intervals, and failures counted by operator and action step.

One seed gives three independent streams (:class:`Seeds`, numpy ``SeedSequence``
spawning): the *layout* (what :meth:`nsil.envs.base.Env.reset` randomises: peg and cube
places), the *task* (start and goal states) and the policies' sampling *noise*. Each
episode gets its own layout and noise seed from its stream, so a run can be repeated with
one stream changed, and every seed used is in the result. Tasks are random pairs of explored
states (the goal reachable from the start) or, for Hanoi and Stack, the full tower
(Hanoi: every disk from the first peg to the last; Stack: every cube stacked).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from nsil.errors import InputError, InputTypeError

if TYPE_CHECKING:
    from nsil.asp.model import LearnedDomain
    from nsil.envs.base import Config
    from nsil.execution.replanning import Episode
    from nsil.explore.matchers import Matcher
    from nsil.graph import Graph
    from nsil.skills.library import SkillLibrary

__all__ = [
    "Cause",
    "Combined",
    "EpisodeResult",
    "Evaluation",
    "Seeds",
    "check_output",
    "combine",
    "evaluate",
    "evaluate_baseline",
    "recorded_seeds",
    "wilson",
]

FORMAT = "nsil-evaluation"
VERSION = 1
STREAMS = ("layout", "task", "noise")
"""The evaluation seed's streams, in spawning order."""
TASKS = {"random": ("random",), "tower": ("tower",), "both": ("tower", "random")}
"""``tasks=`` choices and the task kinds each runs (``both``: each kind ``episodes`` times)."""
OUTPUTS = ("results.json", "results.png")
JOURNAL = "partial.json"
"""The episodes finished so far, beside the outputs while an evaluation runs (the CLI's and
the bench's ``journal``): a run stopped midway continues from it."""
PICTURES = "pictures"
"""The folder (in the output folder) of the operators' pictures, with ``operator_pictures``."""

Progress = Callable[[dict[str, Any]], None]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (``z`` 1.96: 95 %): unlike
    the normal approximation it stays inside [0, 1] and is not empty at 0 or n successes."""
    for name, v in (("k", k), ("n", n)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise InputTypeError(f"wilson: {name} must be an integer, not {v!r}")
    if n < 1 or not 0 <= k <= n:
        raise InputError(f"wilson: needs 0 <= k <= n and n >= 1, not k={k}, n={n}")
    if not (isinstance(z, int | float) and math.isfinite(z) and z > 0):
        raise InputError(f"wilson: z must be a positive number, not {z!r}")
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z / d * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def _derive(entropy: int, *key: int) -> int:
    """A 32-bit seed derived from ``entropy`` along spawn key ``key``: the one derivation
    every seed of an evaluation comes from."""
    seq = np.random.SeedSequence(entropy, spawn_key=key)
    return int(seq.generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class Seeds:
    """The evaluation seed and its three streams' seeds (:data:`STREAMS`)."""

    evaluation: int
    layout: int
    task: int
    noise: int

    @staticmethod
    def derive(seed: int) -> Seeds:
        """The streams of ``seed``: its ``SeedSequence``'s first three spawned children."""
        return Seeds(seed, *(_derive(seed, k) for k in range(len(STREAMS))))

    def episode(self, stream: str, index: int) -> int:
        """Episode ``index``'s seed in ``stream`` (``layout`` or ``noise``)."""
        if stream not in STREAMS:
            raise InputError(f"no stream {stream!r}; the streams are {', '.join(STREAMS)}")
        return _derive(getattr(self, stream), index)


def recorded_seeds(library: SkillLibrary) -> dict[str, list[int]]:
    """The seeds the library's training is known to have used: what ``skills.json`` records
    (``training_seeds``) and, for older libraries, the seeds in the loaded checkpoints'
    settings (policy and termination)."""
    out: dict[str, set[int]] = {"policy": set(), "termination": set(), "demonstrations": set()}
    saved = library.training_seeds or {}
    for key in ("policy", "termination"):
        if isinstance(saved.get(key), int):
            out[key].add(saved[key])
    out["demonstrations"].update(saved.get("demonstrations") or [])
    for skill in library.skills.values():
        for st in skill.steps:
            if st.policy is not None:
                out["policy"].add(int(st.policy.cfg.seed))
            if getattr(st.stop, "cfg", None) is not None:
                out["termination"].add(int(st.stop.cfg.seed))
    return {k: sorted(v) for k, v in out.items()}


def _check_seed(seed: int, seeds: dict[str, list[int]]) -> dict[str, list[int]]:
    """Refuses an evaluation seed the training used (``seeds``: what it recorded, by kind);
    returns ``seeds``."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, not {seed!r}")
    for what, used in seeds.items():
        if seed in used:
            name = "demonstration" if what == "demonstrations" else f"{what} training"
            raise InputError(
                f"evaluation seed {seed} is a {name} seed of these skills: evaluate on a "
                "seed no training used"
            )
    return seeds


@dataclass(frozen=True)
class Cause:
    """Why an episode failed: the first operator that missed its effect and its first action
    step (1-based) that ran to its step limit (None: each step's termination fired), or,
    with no missed operator, only ``reason``."""

    operator: str | None
    step: int | None
    reason: str

    @property
    def key(self) -> str:
        """The cause as failures are counted."""
        if self.operator is None:
            return self.reason
        if self.step is None:
            return f"{self.operator}, no step at its limit"
        return f"{self.operator} step {self.step}"


@dataclass
class EpisodeResult:
    """One evaluated task: what it was, the seeds of its layout and noise, where the
    entities stood after the reset, and how it went (``operators``: label, args, success,
    control steps and step-limit flags per action step, the detector after each step)."""

    kind: str
    start: str
    goal: str
    layout_seed: int
    noise_seed: int
    positions: dict[str, list[float]]
    success: bool
    plans: int
    reason: str
    operators: list[dict[str, Any]]
    cause: Cause | None
    seconds: float
    advancement: float | None = None
    """The paper's advancement: for N-S the share of its first plan's operators achieved
    before the first miss (:func:`advanced`), for a baseline the share of a shortest plan
    the scene came closer to the goal, at best (:mod:`nsil.baselines.il`); None in results
    saved before N-S reported it."""


def advanced(success: bool, first_plan: int, operators: Sequence[bool]) -> float:
    """The paper's advancement of a neuro-symbolic episode: 1 when solved, else the share
    of the first plan's ``first_plan`` operators that reached their effects before the
    first one that missed (0 without a plan). Replanning after a miss is not counted: the
    metric asks how far the agent got before anything went wrong."""
    if success:
        return 1.0
    if first_plan <= 0:
        return 0.0
    done = 0
    for ok in operators:
        if not ok:
            break
        done += 1
    return min(1.0, done / first_plan)


@dataclass
class Evaluation:
    """The result of :func:`evaluate`."""

    env: str
    env_options: dict[str, Any]
    seeds: Seeds
    training_seeds: dict[str, list[int]]
    episodes: list[EpisodeResult] = field(default_factory=list)
    trained_on: dict[str, Any] | None = None
    """Where the skills' demonstrations were recorded (:attr:`SkillLibrary.trained_on`):
    skills of another arm than ``env_options``' are a transfer, and the table says so."""

    def transfer(self) -> str:
        """:func:`nsil.envs.arms.transfer` of these skills to this scene's arm."""
        from nsil.envs.arms import transfer

        return transfer(self.trained_on, self.env_options.get("robot"))

    def kinds(self) -> list[str]:
        return sorted({e.kind for e in self.episodes}, key=["tower", "random"].index)

    def solved(self, kind: str | None = None) -> tuple[int, int]:
        """Tasks solved and run (of ``kind``, default all)."""
        eps = [e for e in self.episodes if kind is None or e.kind == kind]
        return sum(e.success for e in eps), len(eps)

    def moves(self) -> tuple[int, int]:
        """Operators that reached their expected state, and operators run."""
        ops = [op for e in self.episodes for op in e.operators]
        return sum(op["success"] for op in ops), len(ops)

    def causes(self) -> Counter[str]:
        """Failed episodes by cause (:attr:`Cause.key`)."""
        return Counter(e.cause.key for e in self.episodes if e.cause is not None)

    def rows(self, name: str = "") -> list[dict[str, Any]]:
        """One row per task kind, one for all tasks (``tasks``, with two kinds) and one for
        moves; ``name`` names the training."""
        counts = [(k, *self.solved(k)) for k in self.kinds()]
        if len(counts) > 1:
            counts.append(("tasks", *self.solved()))
        counts.append(("moves", *self.moves()))
        return [_row(name, what, k, n) for what, k, n in counts]

    def table(self) -> str:
        s = self.seeds
        head = (
            f"{self.env}: evaluation seed {s.evaluation} (layout {s.layout}, task {s.task}, "
            f"noise {s.noise})"
        )
        if note := self.transfer():
            head += f"; {note}"
        return "\n".join([head, _table(self.rows()), _causes_text(self.causes())])

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": VERSION,
            "env": self.env,
            "env_options": self.env_options,
            "seeds": asdict(self.seeds),
            "training_seeds": self.training_seeds,
            "trained_on": self.trained_on,
            "summary": self.rows(),
            "failure_causes": dict(self.causes().most_common()),
            "episodes": [asdict(e) for e in self.episodes],
        }

    def save(self, folder: str | os.PathLike[str]) -> list[Path]:
        """Writes ``results.json`` and ``results.png`` into ``folder`` (see
        :func:`check_output`), both or neither; then drops the folder's journal
        (:data:`JOURNAL`), whose episodes they now hold."""
        written = _save(folder, self.to_json(), self.rows(), self.causes(), self.env)
        (Path(folder) / JOURNAL).unlink(missing_ok=True)
        return written

    @staticmethod
    def load(folder: str | os.PathLike[str]) -> Evaluation:
        """Reads what :meth:`save` wrote (``results.json`` in ``folder``, or the file), to
        combine evaluations run in separate processes. A missing, damaged or foreign file
        raises :class:`~nsil.errors.InputError` naming it."""
        from nsil import _json_shape as shape

        given = Path(folder)
        path = given if given.is_file() else given / OUTPUTS[0]
        if not path.is_file():
            raise InputError("no results.json of `nsil evaluate` here", path=str(given))
        value = shape.load(path, InputError)
        try:
            return _evaluation(value)
        except (shape.Shape, TypeError) as e:
            raise InputError(str(e), path=str(path)) from None


def _evaluation(value: Any) -> Evaluation:
    """An :class:`Evaluation` from its ``to_json`` form (raises ``Shape`` or, for fields
    the dataclasses do not know, ``TypeError``)."""
    from nsil import _json_shape as shape
    from nsil.envs.arms import read_trained_on

    doc = shape.obj(value, "the results")
    if doc.get("format") != FORMAT:
        raise shape.Shape(f"its format must be {FORMAT!r} (a file of `nsil evaluate`)")
    version = shape.integer(shape.field(doc, "version", "the results"), "version")
    if version != VERSION:
        raise shape.Shape(f"version {version}: this nsil reads version {VERSION}")
    seeds = shape.obj(shape.field(doc, "seeds", "the results"), "seeds")
    used = shape.obj(shape.field(doc, "training_seeds", "the results"), "training_seeds")
    result = Evaluation(
        shape.text(shape.field(doc, "env", "the results"), "env"),
        shape.obj(shape.field(doc, "env_options", "the results"), "env_options"),
        Seeds(
            **{
                f.name: shape.integer(shape.field(seeds, f.name, "seeds"), f.name)
                for f in fields(Seeds)
            }
        ),
        {k: shape.integers(v, f"training_seeds.{k}") for k, v in used.items()},
        trained_on=read_trained_on(doc.get("trained_on")),
    )
    for k, e in enumerate(shape.array(shape.field(doc, "episodes", "the results"), "episodes")):
        e = dict(shape.obj(e, f"episode {k}"))
        cause = e.get("cause")
        e["cause"] = Cause(**shape.obj(cause, f"episode {k}'s cause")) if cause else None
        result.episodes.append(EpisodeResult(**e))
    return result


def _row(name: str, what: str, k: int, n: int) -> dict[str, Any]:
    low, high = wilson(k, n) if n else (math.nan, math.nan)
    return {
        "training": name,
        "what": what,
        "solved": k,
        "of": n,
        "rate": k / n if n else None,
        "interval": [low, high] if n else None,
    }


def _table(rows: Sequence[dict[str, Any]]) -> str:
    named = any(r["training"] for r in rows)
    wide = max([len("training"), *(len(r["training"]) for r in rows)]) + 2
    lines = [(f"{'training':<{wide}}" if named else "") + "what     solved    rate   95 % interval"]
    for r in rows:
        cell = f"{r['solved']}/{r['of']}"
        if r["of"]:
            low, high = r["interval"]
            stat = f"{100 * r['rate']:5.1f} %  [{100 * low:.1f} %, {100 * high:.1f} %]"
        else:
            stat = "    -"
        if "mean" in r:
            stat += f"  (mean of trainings {100 * r['mean']:.1f} %)"
        lead = f"{r['training']:<{wide}}" if named else ""
        lines.append(f"{lead}{r['what']:<8} {cell:>8}  {stat}")
    return "\n".join(lines)


def _causes_text(causes: Counter[str]) -> str:
    if not causes:
        return "failure causes: none"
    return "failure causes: " + "; ".join(f"{k}: {n}" for k, n in causes.most_common())


def check_output(folder: str | os.PathLike[str]) -> Path:
    """``folder`` as an evaluation's output: absent, empty, or holding only what an earlier
    evaluation wrote (:data:`OUTPUTS`). Raises :class:`~nsil.errors.OutputError` otherwise."""
    from nsil import outputs
    from nsil.execution.pictures import pattern

    def owned(p: Path) -> bool:
        names = {f.name for f in p.iterdir()}
        pictures, kept = p / PICTURES, pattern("episode")
        if PICTURES in names and not (
            pictures.is_dir() and not pictures.is_symlink()
            and all(kept.fullmatch(f.name) for f in pictures.iterdir())
        ):
            return False
        return bool(names & {OUTPUTS[0], JOURNAL}) and names <= {*OUTPUTS, JOURNAL, PICTURES}

    return outputs.check_folder(
        folder,
        owned,
        f"results folder of `nsil evaluate` ({', '.join(OUTPUTS)}, {JOURNAL})",
    )


def _save(
    folder: str | os.PathLike[str],
    doc: dict[str, Any],
    rows: Sequence[dict[str, Any]],
    causes: Counter[str],
    title: str,
) -> list[Path]:
    from nsil.execution.pictures import pattern
    from nsil.outputs import Outputs

    out_dir = check_output(folder)
    with Outputs() as out:
        report = out.file(out_dir / OUTPUTS[0])
        picture = out.file(out_dir / OUTPUTS[1])
        out.put(report, json.dumps(doc, indent=1, allow_nan=False) + "\n")
        out.put(picture, _plot(rows, causes, title))
        # Pictures no saved episode names (an earlier, longer run's, or one with
        # --pictures when this one had none) go with this commit.
        named = {out_dir / n for ep in doc.get("episodes", []) for op in ep.get("operators", [])
                 for n in op.get("pictures", [])}
        kept, ours = out_dir / PICTURES, pattern("episode")
        if kept.is_dir() and "episodes" in doc:
            for f in kept.iterdir():
                if f not in named and ours.fullmatch(f.name):
                    out.remove(f)
        return out.commit()


def _plot(rows: Sequence[dict[str, Any]], causes: Counter[str], title: str) -> bytes:
    """Two panels as PNG: success with its 95 % interval per row (task kind and training),
    and the failure causes as bars."""
    from nsil.plots import png, pyplot

    shown = [r for r in rows if r["of"]]

    def draw(axes: Any) -> None:
        left, right = axes
        names = [f"{r['training']} {r['what']}".strip() for r in shown]
        rates = [100 * r["rate"] for r in shown]
        below = [max(0.0, 100 * (r["rate"] - r["interval"][0])) for r in shown]
        above = [max(0.0, 100 * (r["interval"][1] - r["rate"])) for r in shown]
        colours = ["#8172b2" if r["what"] == "moves" else "#55a868" for r in shown]
        left.bar(names, rates, yerr=[below, above], capsize=4, color=colours)
        left.set_ylim(0, 105)
        left.set_ylabel("success (%), 95 % Wilson interval")
        left.set_title(title)
        left.tick_params(axis="x", labelrotation=30, labelsize=7)
        pyplot().setp(left.get_xticklabels(), ha="right", rotation_mode="anchor")
        if causes:
            labels, counts = zip(*causes.most_common(), strict=True)
            right.barh(list(labels)[::-1], list(counts)[::-1], color="#c44e52")
            right.tick_params(axis="y", labelsize=7)
        else:
            right.text(0.5, 0.5, "no failures", ha="center", va="center")
        right.set_xlabel("failed tasks")
        right.set_title("failure causes (operator, action step)")

    return png(draw, 1, 2, figsize=(11, 3.8))


@dataclass
class Combined:
    """Several evaluations (one per training) as one table: rows per training and over all
    of them (the overall interval over all episodes, with the mean of the trainings' rates)."""

    names: list[str]
    evaluations: list[Evaluation]
    info: dict[str, Any] = field(default_factory=dict)
    """What else the results file should say (settings, timings); JSON data."""

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for name, ev in zip(self.names, self.evaluations, strict=True):
            out += ev.rows(name)
        per: dict[str, list[dict[str, Any]]] = {}
        for r in out:
            per.setdefault(r["what"], []).append(r)
        for what, rs in per.items():
            row = _row("all", what, sum(r["solved"] for r in rs), sum(r["of"] for r in rs))
            rates = [r["rate"] for r in rs if r["rate"] is not None]
            row["mean"] = float(np.mean(rates)) if rates else None
            out.append(row)
        return out

    def causes(self) -> Counter[str]:
        total: Counter[str] = Counter()
        for ev in self.evaluations:
            total += ev.causes()
        return total

    def table(self) -> str:
        return "\n".join([_table(self.rows()), _causes_text(self.causes())])

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT + "-table",
            "version": VERSION,
            "summary": self.rows(),
            "failure_causes": dict(self.causes().most_common()),
            "info": self.info,
            "trainings": {
                n: ev.to_json() for n, ev in zip(self.names, self.evaluations, strict=True)
            },
        }

    def save(self, folder: str | os.PathLike[str]) -> list[Path]:
        env = self.evaluations[0].env if self.evaluations else ""
        title = f"{env}: {len(self.evaluations)} trainings"
        return _save(folder, self.to_json(), self.rows(), self.causes(), title)


def combine(
    evaluations: Sequence[Evaluation],
    names: Sequence[str] | None = None,
    info: Mapping[str, Any] | None = None,
) -> Combined:
    """The evaluations of several trainings (named ``names``, default ``training-1``, ...)
    as one :class:`Combined` table; ``info`` goes into its results file as it is."""
    evs = list(evaluations)
    if not evs or not all(isinstance(e, Evaluation) for e in evs):
        raise InputTypeError("combine needs one or more Evaluation objects")
    given = list(names) if names is not None else [f"training-{i + 1}" for i in range(len(evs))]
    if len(given) != len(evs) or len(set(given)) != len(given) or "all" in given:
        raise InputError("combine: one distinct name per evaluation (and none named 'all')")
    return Combined(given, evs, dict(info or {}))


def detected_states(graph: Graph) -> dict[str, Config]:
    """Each node's detected configuration (what a reset arranges); InputError for a node
    without one."""
    from nsil.envs.base import Config

    out = {}
    for n in graph.nodes:
        detected = graph.node_attrs(n).get("detected")
        if not isinstance(detected, list) or not all(
            isinstance(a, list) and all(isinstance(x, str) for x in a) for a in detected
        ):
            raise InputError(
                f"node {n} has no 'detected' configuration (a list of atoms) to reset the "
                "scene into; evaluate on a graph from `nsil explore`"
            )
        out[n] = Config.of(detected)
    return out


def _reachable(graph: Graph) -> dict[str, list[str]]:
    """Per node, the other nodes its edges lead to, in the graph's node order."""
    succ: dict[str, set[str]] = {n: set() for n in graph.nodes}
    for e in graph.edges:
        succ[e.source].add(e.target)
    order = {n: i for i, n in enumerate(graph.nodes)}
    out = {}
    for n in graph.nodes:
        seen, todo = {n}, [n]
        while todo:
            for m in succ[todo.pop()]:
                if m not in seen:
                    seen.add(m)
                    todo.append(m)
        out[n] = sorted(seen - {n}, key=order.__getitem__)
    return out


def _tasks(
    kinds: Sequence[str],
    episodes: int,
    graph: Graph,
    states: Mapping[str, Config],
    tower: tuple[Config, Config] | None,
    rng: np.random.Generator,
) -> list[tuple[str, str, str]]:
    """(kind, start, goal) per episode, the kinds interleaved; random pairs from ``rng``."""
    fixed = None
    if tower is not None:
        node = {c: n for n, c in states.items()}
        ends = [node.get(c) for c in tower]
        for what, config, end in zip(("start", "goal"), tower, ends, strict=True):
            if end is None:
                raise InputError(f"the graph has no node for the tower task's {what} {config}")
        fixed = (str(ends[0]), str(ends[1]))
    reach = _reachable(graph)
    starts = [n for n in graph.nodes if reach[n]]
    if "random" in kinds and not starts:
        raise InputError("the graph has no two states one leads to the other: no random tasks")
    out = []
    for _ in range(episodes):
        for kind in kinds:
            if kind == "tower":
                assert fixed is not None
                out.append((kind, *fixed))
            else:
                start = starts[int(rng.integers(len(starts)))]
                out.append((kind, start, reach[start][int(rng.integers(len(reach[start])))]))
    return out


def _resumed(
    journal: Path, result: Evaluation, plan: Sequence[tuple[str, str, str]]
) -> list[EpisodeResult]:
    """The episodes ``journal`` holds, checked to be the first ones of the evaluation
    ``result`` begins (same scene, seeds and skills) with the tasks of ``plan``; none when
    there is no journal yet."""
    if not journal.exists():
        return []
    done = Evaluation.load(journal)

    def plain(x: Any) -> Any:
        return json.loads(json.dumps(x))

    where = str(journal)
    for what, theirs, ours in (
        ("environment", done.env, result.env),
        ("environment options", plain(done.env_options), plain(result.env_options)),
        ("evaluation seeds", done.seeds, result.seeds),
        ("skills (their training seeds)", plain(done.training_seeds), plain(result.training_seeds)),
    ):
        if theirs != ours:
            raise InputError(
                f"holds the episodes of another evaluation (its {what} differ from this "
                "run's): finish that one, or move the file away to start afresh",
                path=where,
            )
    if len(done.episodes) > len(plan):
        raise InputError(
            f"holds {len(done.episodes)} episodes, more than this run's {len(plan)}", path=where
        )
    s = result.seeds
    for i, (e, (kind, start, goal)) in enumerate(zip(done.episodes, plan, strict=False)):
        if (e.kind, e.start, e.goal, e.layout_seed, e.noise_seed) != (
            kind, start, goal, s.episode("layout", i), s.episode("noise", i)
        ):
            raise InputError(
                f"episode {i + 1} is not this run's episode {i + 1} ({kind} {start} -> {goal}): "
                "the journal belongs to another evaluation",
                path=where,
            )
    return done.episodes


def _operator(op: Any) -> dict[str, Any]:
    """One operator's run as JSON; its pictures, if kept, as bytes under ``png`` (written
    to files and replaced by their names as the episode is journalled)."""
    out = {
        "label": op.label,
        "args": list(op.args),
        "success": op.success,
        "steps": list(op.steps),
        "limited": list(op.limited),
        "expected": op.expected,
        "reached": op.reached,
        "detected": [str(p) for p in op.probes],
    }
    if op.pictures is not None:
        out["png"] = op.pictures
    return out


def _keep_pictures(ops: list[dict[str, Any]], episode: int, folder: Path) -> None:
    """Writes the operators' pictures of episode ``episode`` (from 0) into ``folder``
    (atomically, each) and names them, relative to the output folder, in ``pictures``."""
    from nsil._atomic import write_bytes
    from nsil.execution.pictures import picture_files

    for j, op in enumerate(ops):
        pngs = op.pop("png", None)
        if pngs is None:
            continue
        folder.mkdir(parents=True, exist_ok=True)
        names = []
        for name, png in picture_files("episode", episode, j, pngs):
            write_bytes(folder / name, png)
            names.append(f"{folder.name}/{name}")
        op["pictures"] = names


def _cause(ep: Episode) -> Cause | None:
    if ep.success:
        return None
    missed = next((op for op in ep.operators if not op.success), None)
    if missed is None:
        return Cause(None, None, ep.reason or "failed")
    step = next((k + 1 for k, lim in enumerate(missed.limited) if lim), None)
    return Cause(missed.label, step, ep.failed_step or ep.reason)


def evaluate(
    env_name: str,
    learned: LearnedDomain,
    library: SkillLibrary,
    graph: Graph,
    *,
    episodes: int,
    seed: int,
    tasks: str = "random",
    env_options: Mapping[str, Any] | None = None,
    matcher: Matcher | None = None,
    pictures: str | os.PathLike[str] | None = None,
    max_plans: int = 4,
    progress: Progress | None = None,
    journal: str | os.PathLike[str] | None = None,
    operator_pictures: str | os.PathLike[str] | None = None,
) -> Evaluation:
    """Runs ``episodes`` tasks of each kind ``tasks`` names (:data:`TASKS`) with the
    executor in a fresh ``env_name`` scene (``env_options``: its options; for the full
    layout range give e.g. ``{"peg_jitter": 0.1}``) and counts how they went.

    Everything is checked before the scene loads: a ``seed`` the skills' training used
    (:func:`recorded_seeds`), parts that do not belong together, a graph without detected
    configurations, tasks the graph has no states for raise :class:`~nsil.errors.InputError`.
    ``progress`` hears ``{"event": "start", "of"}`` once the checks have passed, then
    ``{"event": "episode", "done", "of", "successes", "seconds", "episode"}`` after each
    episode (``seconds`` since this call's first episode).

    ``journal``: a file the finished episodes are written to (atomically) after each one. If
    it is there when the call starts, it must hold the first episodes of this same
    evaluation (environment, options, seeds, the skills' training seeds and tasks), else
    :class:`~nsil.errors.InputError`; they are kept and the run goes on after them. Each
    episode's layout and noise come from its index alone, so the resumed run's episodes are
    the ones an uninterrupted run would have had. The "start" event then carries
    ``resumed``: how many were kept.

    ``operator_pictures``: a folder (the output folder's :data:`PICTURES`) where a snapshot
    before and after every operator is written as its episode ends, each operator's
    ``pictures`` naming them (what ``nsil serve`` shows)."""
    from nsil.execution.graph_executor import Executor, check_parts

    _check_request(tasks, episodes)
    check_parts(learned, library, graph, 0, max_plans)
    used = _check_seed(seed, recorded_seeds(library))

    def acting(env: Any, states: Mapping[str, Config]) -> Act:
        runner = Executor(
            env,
            learned,
            library,
            graph,
            matcher=matcher,
            pictures=Path(pictures) if pictures is not None else None,
            max_plans=max_plans,
            probe=env.detect,
        )
        runner.pictures = operator_pictures is not None

        def act(start: str, goal: str, noise: int) -> tuple[Any, ...]:
            runner.seed = noise
            ep = runner.solve(goal, start=start)
            ops = [_operator(op) for op in ep.operators]
            first = ep.lengths[0] if ep.lengths else 0
            done = advanced(ep.success, first, [op.success for op in ep.operators])
            return ep.success, ep.plans, ep.reason, ops, _cause(ep), ep.seconds, done

        return act

    return _evaluate(env_name, graph, acting, used, episodes=episodes, seed=seed, tasks=tasks,
                     env_options=env_options, progress=progress, journal=journal,
                     operator_pictures=operator_pictures, trained_on=library.trained_on)


def _check_request(tasks: str, episodes: int) -> None:
    if tasks not in TASKS:
        raise InputError(f"tasks must be one of {', '.join(TASKS)}, not {tasks!r}")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InputError(f"episodes must be an integer of at least 1, not {episodes!r}")


Act = Callable[[str, str, int], tuple[Any, ...]]
"""One episode acted from the scene as its reset left it: (start node, goal node, noise
seed) to (success, plans, reason, operators, cause, seconds, advancement)."""


def evaluate_baseline(
    env_name: str,
    agent: Any,
    graph: Graph,
    *,
    episodes: int,
    seed: int,
    tasks: str = "random",
    env_options: Mapping[str, Any] | None = None,
    progress: Progress | None = None,
    journal: str | os.PathLike[str] | None = None,
) -> Evaluation:
    """:func:`evaluate` for one of the paper's baselines (``agent``: a trained
    :class:`~nsil.baselines.il.ILPolicy` or :class:`~nsil.baselines.hil.HIL`): the same
    tasks, layouts and noise seeds as N-S gets from ``seed`` and ``graph`` (whose states
    pose them), acted by the baseline, with its advancement per episode."""
    from nsil.baselines.hil import HIL, run_hil
    from nsil.baselines.il import ILPolicy, run_task

    if not isinstance(agent, (ILPolicy, HIL)):
        raise InputTypeError(f"agent must be an ILPolicy or a HIL, not {type(agent).__name__}")
    _check_request(tasks, episodes)
    used = _check_seed(seed, agent.training_seeds)

    def acting(env: Any, states: Mapping[str, Config]) -> Act:
        def act(start: str, goal: str, noise: int) -> tuple[Any, ...]:
            if isinstance(agent, ILPolicy):
                run = run_task(env, agent, states[start], states[goal], seed=noise, reset=False)
            else:
                run = run_hil(env, agent, states[start], states[goal], seed=noise, reset=False)
            cause = None if run.success else Cause(None, None, "goal not reached")
            return run.success, 0, "" if run.success else "goal not reached", [], cause, \
                run.seconds, run.advancement

        return act

    return _evaluate(env_name, graph, acting, used, episodes=episodes, seed=seed, tasks=tasks,
                     env_options=env_options, progress=progress, journal=journal)


def _evaluate(
    env_name: str,
    graph: Graph,
    acting: Callable[[Any, Mapping[str, Config]], Act],
    used: dict[str, list[int]],
    *,
    episodes: int,
    seed: int,
    tasks: str,
    env_options: Mapping[str, Any] | None,
    progress: Progress | None,
    journal: str | os.PathLike[str] | None,
    operator_pictures: str | os.PathLike[str] | None = None,
    trained_on: dict[str, Any] | None = None,
) -> Evaluation:
    """The episodes of :func:`evaluate`, each acted by what ``acting(env, states)`` makes
    (the callers have checked ``tasks`` and ``episodes``)."""
    from nsil._atomic import write_text
    from nsil.envs import make
    from nsil.envs.goals import tower_task
    from nsil.envs.options import scene_options, with_defaults

    options = scene_options(env_name, env_options, "evaluation seed")
    full = with_defaults(env_name, options)
    seeds = Seeds.derive(seed)
    states = detected_states(graph)
    kinds = TASKS[tasks]
    tower = tower_task(env_name, full) if "tower" in kinds else None
    plan = _tasks(kinds, episodes, graph, states, tower, np.random.default_rng(seeds.task))
    result = Evaluation(env_name, full, seeds, used, trained_on=trained_on)
    log = Path(journal) if journal is not None else None
    if log is not None:
        result.episodes = _resumed(log, result, plan)
    kept = len(result.episodes)
    if progress is not None:
        progress({"event": "start", "of": len(plan), "resumed": kept})
    env = make(env_name, seed=seeds.layout, **options)
    try:
        act = acting(env, states)
        t0 = time.monotonic()
        for i, (kind, start, goal) in enumerate(plan):
            if i < kept:
                continue
            layout, noise = seeds.episode("layout", i), seeds.episode("noise", i)
            env.rng = np.random.default_rng(layout)
            try:
                env.reset(states[start])
            except ValueError as e:  # arrange() cannot build this configuration
                raise InputError(
                    f"node {start}'s configuration cannot be set up in this scene ({e}); do "
                    "the environment's options match the graph's?"
                ) from None
            seen = env.observation()
            positions = {
                e: [round(float(x), 5) for x in seen[f"{e}_pos"]] for e in env.entities
            }
            success, plans, reason, ops, cause, seconds, advancement = act(start, goal, noise)
            if operator_pictures is not None:
                _keep_pictures(ops, i, Path(operator_pictures))
            result.episodes.append(
                EpisodeResult(kind, start, goal, layout, noise, positions, success, plans,
                              reason, ops, cause, seconds, advancement)
            )
            if log is not None:
                log.parent.mkdir(parents=True, exist_ok=True)
                write_text(log, json.dumps(result.to_json(), indent=1, allow_nan=False) + "\n")
            if progress is not None:
                progress(
                    {
                        "event": "episode",
                        "done": i + 1,
                        "of": len(plan),
                        "successes": result.solved()[0],
                        "seconds": time.monotonic() - t0,
                        "resumed": kept,
                        "episode": result.episodes[-1],
                    }
                )
    finally:
        env.close()
    return result
