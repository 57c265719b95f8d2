"""One learned predicate's classifier: does it hold of this tuple in this scene?

Each member's pairs with every other object pass through a small network and are pooled by
maximum, which is what lets one classifier read scenes with more objects than it was trained
on ("is anything on it" does not depend on how many things there are). The pooled context,
the members' own features and the pairs among the members feed a second network that gives
the logit. Inputs are standardised by the training data's statistics, kept with the weights.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

from nsil.grounding.features import CONTEXT_WIDTH, PAIR_WIDTH, TupleFeatures


@dataclass(frozen=True)
class ClassifierConfig:
    """Network and training settings."""

    hidden: int = 64
    iterations: int = 1500
    lr: float = 3e-3
    weight_decay: float = 1e-4
    batch: int = 512


def _mlp(width_in: int, hidden: int, width_out: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(width_in, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
        nn.Linear(hidden, width_out),
    )


class PredicateNet(nn.Module):
    """The network of one predicate of arity ``k`` over objects of width ``obj_width``."""

    def __init__(self, k: int, obj_width: int, hidden: int, context: bool = True) -> None:
        super().__init__()
        self.k, self.uses_context = k, context
        self.context = _mlp(2 * CONTEXT_WIDTH, hidden, hidden)
        width = k * (obj_width + (hidden if context else 0)) + k * max(k - 1, 0) * (PAIR_WIDTH + 1)
        width += obj_width if k == 0 else 0
        self.head = _mlp(width, hidden, 1)

    def forward(
        self,
        members: torch.Tensor,
        inner: torch.Tensor,
        context: torch.Tensor,
        mask: torch.Tensor,
        scene: torch.Tensor,
    ) -> torch.Tensor:
        t = members.shape[0]
        parts = [members.reshape(t, -1), inner.reshape(t, -1)]
        if self.k and self.uses_context:
            c = self.context(context)  # (t, k, n, hidden)
            c = c.masked_fill(~mask[..., None], float("-inf")).amax(dim=2)
            c = torch.nan_to_num(c, neginf=0.0)  # a scene of one object: nothing to pool
            parts.append(c.reshape(t, -1))
        elif not self.k:
            parts.append(scene)
        out: torch.Tensor = self.head(torch.cat(parts, dim=1)).squeeze(1)
        return out


FIELDS = ("members", "inner", "context", "scene")


class Classifier:
    """A trained :class:`PredicateNet` with its input statistics."""

    def __init__(self, net: PredicateNet, stats: dict[str, tuple[NDArray[Any], NDArray[Any]]]):
        self.net, self.stats = net, stats

    def _tensors(self, x: TupleFeatures) -> list[torch.Tensor]:
        out = []
        for f in FIELDS:
            mean, std = self.stats[f]
            out.append(torch.as_tensor((getattr(x, f) - mean) / std, dtype=torch.float32))
        return [*out[:3], torch.as_tensor(x.mask), out[3]]

    def logits(self, x: TupleFeatures) -> NDArray[Any]:
        self.net.eval()
        with torch.no_grad():
            m, i, c, mask, s = self._tensors(x)
            out: NDArray[Any] = self.net(m, i, c, mask, s).numpy()
        return out

    @staticmethod
    def fit(
        x: TupleFeatures,
        y: NDArray[Any],
        k: int,
        cfg: ClassifierConfig,
        seed: int,
        context: bool = True,
    ) -> Classifier:
        """Trains on features ``x`` and labels ``y`` (0/1) with a balanced loss; without
        ``context`` the network sees only the tuple's members and their pairs."""
        torch.manual_seed(seed)
        stats = {}
        for f in FIELDS:
            v = getattr(x, f)
            flat = v.reshape(-1, v.shape[-1])
            mean = flat.mean(axis=0) if len(flat) else np.zeros(v.shape[-1])
            std = flat.std(axis=0) if len(flat) else np.ones(v.shape[-1])
            stats[f] = (mean, np.where(std > 1e-6, std, 1.0))
        net = PredicateNet(
            k, x.members.shape[-1] if k else x.scene.shape[-1], cfg.hidden, context
        )
        model = Classifier(net, stats)
        m, i, c, mask, s = model._tensors(x)
        target = torch.as_tensor(y, dtype=torch.float32)
        positives = float(target.sum())
        weight = (len(target) - positives) / max(positives, 1.0)
        loss_fn = nn.BCEWithLogitsLoss(pos_weight=torch.tensor(max(weight, 1e-3)))
        opt = torch.optim.AdamW(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        gen = torch.Generator().manual_seed(seed)
        net.train()
        for _ in range(cfg.iterations):
            idx = torch.randint(0, len(target), (min(cfg.batch, len(target)),), generator=gen)
            loss = loss_fn(net(m[idx], i[idx], c[idx], mask[idx], s[idx]), target[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
        return model

    def state(self) -> dict[str, Any]:
        return {
            "k": self.net.k,
            "context": self.net.uses_context,
            "weights": self.net.state_dict(),
            "stats": {f: [torch.as_tensor(a) for a in self.stats[f]] for f in FIELDS},
        }

    @staticmethod
    def from_state(state: dict[str, Any], hidden: int) -> Classifier:
        stats = {f: tuple(t.numpy() for t in state["stats"][f]) for f in FIELDS}
        obj_width = len(stats["members"][0]) if state["k"] else len(stats["scene"][0])
        net = PredicateNet(int(state["k"]), obj_width, hidden, bool(state["context"]))
        net.load_state_dict(state["weights"])
        return Classifier(net, stats)
