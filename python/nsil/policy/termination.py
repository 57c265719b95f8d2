"""The learned termination condition of an action step: a small classifier on the same
filtered observation the step's policy sees, trained from the step boundaries in the
demonstrations (the last ``tail`` observations of each step are "done"). At run time a step
ends when the classifier says done ``patience`` times in a row, or at ``limit`` steps (the
longest demonstrated step times ``slack``), whichever comes first."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from nsil._atomic import write_with
from nsil.policy.normalizer import MinMax


@dataclass
class TerminationConfig:
    tail: int = 3
    hidden: int = 64
    iterations: int = 1500
    batch: int = 128
    lr: float = 1e-3
    patience: int = 2
    slack: float = 1.5
    seed: int = 0


class Termination:
    def __init__(self, obs_dim: int, config: TerminationConfig | None = None) -> None:
        self.cfg = config or TerminationConfig()
        self.obs_dim = obs_dim
        torch.manual_seed(self.cfg.seed)
        h = self.cfg.hidden
        self.net = torch.nn.Sequential(
            torch.nn.Linear(obs_dim, h),
            torch.nn.Mish(),
            torch.nn.Linear(h, h),
            torch.nn.Mish(),
            torch.nn.Linear(h, 1),
        )
        self.norm: MinMax | None = None
        self.limit = 0
        self.accuracy = 0.0

    def fit(self, steps: Sequence[NDArray[Any]]) -> Termination:
        """``steps``: the observations ``(T_i, Do)`` of each demonstrated execution of this
        action step, from its first observation to its last."""
        c = self.cfg
        if not steps or any(len(s) == 0 for s in steps):
            raise ValueError("termination needs at least one non-empty demonstrated step")
        x = np.concatenate([np.asarray(s, dtype=np.float32) for s in steps])
        y = np.concatenate(
            [(np.arange(len(s)) >= len(s) - c.tail).astype(np.float32) for s in steps]
        )
        self.limit = int(np.ceil(max(len(s) for s in steps) * c.slack))
        self.norm = MinMax.fit(x)
        xt = torch.from_numpy(self.norm.normalise(x))
        yt = torch.from_numpy(y)
        weight = torch.tensor((len(y) - y.sum()) / max(1.0, y.sum()))  # balance the classes
        opt = torch.optim.Adam(self.net.parameters(), lr=c.lr)
        gen = torch.Generator().manual_seed(c.seed)
        for _ in range(c.iterations):
            idx = torch.randint(0, len(xt), (min(c.batch, len(xt)),), generator=gen)
            logits = self.net(xt[idx])[:, 0]
            loss = torch.nn.functional.binary_cross_entropy_with_logits(
                logits, yt[idx], pos_weight=weight
            )
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            opt.step()
        with torch.no_grad():
            self.accuracy = float(((self.net(xt)[:, 0] > 0).float() == yt).float().mean())
        return self

    @torch.no_grad()
    def done_probability(self, obs: NDArray[Any]) -> float:
        if self.norm is None:
            raise RuntimeError("the termination classifier has not been trained or loaded")
        x = torch.from_numpy(self.norm.normalise(np.asarray(obs, dtype=np.float32)[None]))
        return float(torch.sigmoid(self.net(x))[0, 0])

    def save(self, folder: str | os.PathLike[str]) -> Path:
        assert self.norm is not None
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        path = out / "termination.pt"
        state = {
            "config": asdict(self.cfg),
            "obs_dim": self.obs_dim,
            "net": self.net.state_dict(),
            "norm": self.norm.to_dict(),
            "limit": self.limit,
            "accuracy": self.accuracy,
        }
        write_with(path, lambda f: torch.save(state, f))
        return path

    @staticmethod
    def load(folder: str | os.PathLike[str]) -> Termination:
        state = torch.load(Path(folder) / "termination.pt", map_location="cpu", weights_only=False)
        t = Termination(state["obs_dim"], TerminationConfig(**state["config"]))
        t.net.load_state_dict(state["net"])
        t.norm = MinMax.from_dict(state["norm"])
        t.limit, t.accuracy = int(state["limit"]), float(state["accuracy"])
        return t


class Stopper:
    """Run-time use: feed each observation; ``True`` when the step should end."""

    def __init__(self, term: Termination) -> None:
        self.term, self.count, self.steps = term, 0, 0

    def __call__(self, obs: NDArray[Any]) -> bool:
        self.steps += 1
        self.count = self.count + 1 if self.term.done_probability(obs) > 0.5 else 0
        return self.count >= self.term.cfg.patience or self.steps >= self.term.limit
