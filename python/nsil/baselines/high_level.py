"""The high-level policy of the paper's hierarchical baselines, H-IL and H-IL Dense: at the
start of each operation it picks the next skill and the objects it applies to, a classifier
over the (skill, objects) the full-task demonstrations showed, with no domain, no planner
and no symbolic filtering of what it may pick.

H-IL sees one point: the absolute observation at the operation's start. H-IL Dense sees the
trajectory so far, as the observations at the start of every operation up to this one
(the last ``history`` of them, the missing ones zero with a flag), so it can tell apart two
scenes that look alike but came about differently, which a single point cannot.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nsil.baselines.full_task import TASK
from nsil.baselines.il import absolute
from nsil.envs.base import Skill
from nsil.errors import CheckpointError, DatasetError

__all__ = ["HighLevel", "HighLevelConfig", "decisions"]

FORMAT = "nsil-high-level"
VERSION = 1


@dataclass(frozen=True)
class HighLevelConfig:
    """The classifier's size and training (an MLP; cross-entropy, AdamW)."""

    hidden: int = 256
    layers: int = 2
    iterations: int = 3000
    batch: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4
    obs_noise: float = 0.01
    """Gaussian noise on the normalised inputs while training (few demonstrations)."""
    seed: int = 0


def decisions(
    episodes: Sequence[Mapping[str, Any]], keys: Sequence[str]
) -> list[tuple[list[NDArray[Any]], Skill]]:
    """Every operation of the successful full-task demonstrations: the absolute
    observations at the start of it and of every operation before it, and the skill it was."""
    out = []
    for ep in episodes:
        if ep.get("label") != TASK or not ep.get("success", True):
            continue
        flat = absolute(ep["obs"], keys)
        seen: list[NDArray[Any]] = []
        for op in ep.get("operations", []):
            seen.append(flat[op["start"]])
            out.append((list(seen), Skill(op["label"], tuple(op["entities"]))))
    return out


class HighLevel:
    """Picks the next (skill, objects) from the observations at operation starts."""

    def __init__(self, keys: Sequence[str], choices: Sequence[Skill], width: int,
                 dense: bool, history: int, config: HighLevelConfig | None = None) -> None:
        import torch

        self.keys, self.choices = list(keys), list(choices)
        self.width, self.dense, self.history = width, dense, history
        self.cfg = config or HighLevelConfig()
        self.low = np.zeros(width, np.float32)
        self.high = np.ones(width, np.float32)
        inputs = (width + 1) * history if dense else width
        layers: list[Any] = []
        for _ in range(self.cfg.layers):
            layers += [torch.nn.Linear(inputs, self.cfg.hidden), torch.nn.ReLU()]
            inputs = self.cfg.hidden
        layers.append(torch.nn.Linear(inputs, len(self.choices)))
        self.model = torch.nn.Sequential(*layers)

    def _input(self, seen: Sequence[NDArray[Any]]) -> NDArray[Any]:
        span = np.where(self.high - self.low > 1e-9, self.high - self.low, 1.0)
        norm = [2 * (np.asarray(o, np.float32) - self.low) / span - 1 for o in seen]
        if not self.dense:
            return np.asarray(norm[-1], np.float32)
        last = norm[-self.history :]
        rows = [np.zeros(self.width + 1, np.float32)] * (self.history - len(last))
        rows += [np.append(o, 1.0).astype(np.float32) for o in last]
        return np.concatenate(rows)

    @staticmethod
    def fit(
        episodes: Sequence[Mapping[str, Any]],
        *,
        dense: bool = False,
        config: HighLevelConfig | None = None,
        progress: Any = None,
    ) -> HighLevel:
        """Trained on every operation of the full-task demonstrations in ``episodes``."""
        import torch

        good = [ep for ep in episodes if ep.get("label") == TASK and ep.get("success", True)]
        if not good:
            raise DatasetError("no successful full-task demonstrations (label TASK) to learn from")
        keys = sorted(good[0]["obs"])
        data = decisions(good, keys)
        if not data:
            raise DatasetError("the full-task demonstrations hold no operations")
        choices = sorted({skill for _, skill in data}, key=str)
        history = max(len(seen) for seen, _ in data)
        cfg = config or HighLevelConfig()
        net = HighLevel(keys, choices, len(data[0][0][0]), dense, history, cfg)
        every = np.stack([seen[-1] for seen, _ in data])
        net.low, net.high = every.min(axis=0), every.max(axis=0)
        x = torch.from_numpy(np.stack([net._input(seen) for seen, _ in data]))
        y = torch.tensor([choices.index(skill) for _, skill in data])
        gen = torch.Generator().manual_seed(cfg.seed)
        torch.manual_seed(cfg.seed)
        opt = torch.optim.AdamW(net.model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        net.model.train()
        for it in range(cfg.iterations):
            idx = torch.randint(0, len(x), (min(cfg.batch, len(x)),), generator=gen)
            inputs = x[idx] + cfg.obs_noise * torch.randn(x[idx].shape, generator=gen)
            loss = torch.nn.functional.cross_entropy(net.model(inputs), y[idx])
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
            if progress is not None and (it + 1) % 100 == 0:
                progress({"event": "train", "iteration": it + 1, "loss": float(loss.detach())})
        net.model.eval()
        return net

    def pick(self, seen: Sequence[NDArray[Any]]) -> Skill:
        """The next (skill, objects), from the observations at the start of every operation
        so far (the current one last; H-IL reads only that one)."""
        import torch

        with torch.no_grad():
            logits = self.model(torch.from_numpy(self._input(seen))[None])[0]
        return self.choices[int(torch.argmax(logits))]

    def accuracy(self, episodes: Sequence[Mapping[str, Any]]) -> float:
        """The share of the demonstrations' operations it picks as they were."""
        data = decisions(episodes, self.keys)
        return sum(self.pick(seen) == skill for seen, skill in data) / max(1, len(data))

    def save(self, folder: str | os.PathLike[str]) -> None:
        """``high_level.pt`` and ``high_level.json`` into ``folder``, atomically each."""
        import torch

        from nsil._atomic import write_text, write_with

        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        state = {"model": self.model.state_dict(), "low": torch.from_numpy(self.low),
                 "high": torch.from_numpy(self.high)}
        write_with(out / "high_level.pt", lambda f: torch.save(state, f))
        meta = {"format": FORMAT, "version": VERSION, "keys": self.keys,
                "choices": [[c.label, *c.entities] for c in self.choices], "width": self.width,
                "dense": self.dense, "history": self.history, "config": asdict(self.cfg)}
        write_text(out / "high_level.json", json.dumps(meta, indent=1) + "\n")

    @staticmethod
    def load(folder: str | os.PathLike[str]) -> HighLevel:
        from nsil.policy import checkpoint

        where = Path(folder) / "high_level.json"
        state = checkpoint.read(Path(folder) / "high_level.pt", ("model", "low", "high"))
        try:
            meta = json.loads(where.read_text())
            if meta.get("format") != FORMAT:
                raise ValueError(f"not a high-level policy (format {meta.get('format')!r})")
            net = HighLevel(meta["keys"], [Skill(c[0], tuple(c[1:])) for c in meta["choices"]],
                            int(meta["width"]), bool(meta["dense"]), int(meta["history"]),
                            HighLevelConfig(**meta["config"]))
            net.model.load_state_dict(state["model"])
            net.low, net.high = state["low"].numpy(), state["high"].numpy()
        except (OSError, ValueError, KeyError, TypeError, RuntimeError) as e:
            raise CheckpointError(f"not a readable high-level policy: {e}", path=str(where)) \
                from None
        net.model.eval()
        return net
