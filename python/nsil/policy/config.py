"""A diffusion policy's settings, apart from its model and its training loop: sizes,
training schedule, seed and device, each declared and checked (:func:`nsil.options.settings`),
and the device check every command runs before any work."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from nsil.errors import OptionError
from nsil.options import Option, settings

if TYPE_CHECKING:
    import torch

__all__ = ["DEVICE", "RESUMABLE", "SEED_MAX", "PolicyConfig", "resolve_device"]

SEED_MAX = 2**63 - 1
"""The largest seed torch's generators take."""
DEVICE = dict(
    pattern=r"auto|cpu|cuda(:\d+)?|mps",
    form="auto, cpu, cuda, cuda:N or mps",
    help="where to train and act (auto: a GPU when one is present, else the CPU)",
)
"""How a device setting is declared (:func:`resolve_device` checks it is there)."""


@settings(
    "policy",
    horizon=dict(low=1, high=1024, help="actions predicted per window"),
    n_obs=dict(low=1, high=1024, help="observations the policy sees (the latest last)"),
    n_action=dict(low=1, help="actions executed per prediction (at most horizon)"),
    diffusion_steps=dict(low=2, high=10_000, help="noise levels in training"),
    sampling_steps=dict(low=1, high=10_000, help="DDIM steps when acting"),
    width=dict(low=2, high=4096, help="transformer width (even, a multiple of heads)"),
    layers=dict(low=1, high=64, help="transformer decoder layers"),
    heads=dict(low=1, high=64, help="attention heads"),
    dropout=dict(low=0.0, high=1.0, help="dropout while training"),
    lr=dict(above=0.0, help="peak learning rate"),
    weight_decay=dict(low=0.0, help="AdamW weight decay"),
    warmup=dict(low=0, help="iterations of linear learning-rate warm-up"),
    iterations=dict(low=1, help="training iterations"),
    batch=dict(low=1, help="windows per iteration"),
    ema_decay=dict(low=0.0, high=1.0, help="decay of the acting (EMA) weights"),
    obs_floor=dict(low=0.0, high=1.0, help="least span of an observation dimension"),
    obs_noise=dict(low=0.0, help="noise on normalised observations while training"),
    seed=dict(low=0, high=SEED_MAX, help="seed of the weights and batches"),
    checkpoint_every=dict(low=1, help="iterations between checkpoints"),
    device=DEVICE,
)
@dataclass
class PolicyConfig:
    """Sizes and training settings. The defaults are sized so that one policy trains in
    minutes on one CPU thread (timings: docs/experiment-notes.md). Each setting is declared
    in ``options`` and checked when a config is made (:func:`nsil.options.settings`)."""

    options: ClassVar[dict[str, Option]]

    horizon: int = 16
    n_obs: int = 4
    n_action: int = 4
    """Actions executed per prediction: 0.2 s open loop at 20 Hz. Short, because a longer
    chunk lets a descent travel far without feedback and pass the grasp height before its
    sideways gap is closed."""
    diffusion_steps: int = 100
    sampling_steps: int = 10
    width: int = 64
    layers: int = 2
    heads: int = 4
    dropout: float = 0.1
    lr: float = 3e-4
    weight_decay: float = 1e-3
    warmup: int = 200
    iterations: int = 5000
    batch: int = 64
    ema_decay: float = 0.995
    obs_floor: float = 0.1
    """Smallest span of an observation dimension in the normaliser, as a fraction of the
    widest one's (see :meth:`MinMax.fit`): a dimension that barely varies in five
    demonstrations is not blown up to the full range."""
    obs_noise: float = 0.05
    """Standard deviation of Gaussian noise added to the normalised observations while
    training: smooths the policy between the few demonstrated trajectories."""
    seed: int = 0
    checkpoint_every: int = 500
    device: str = "auto"
    """``auto``: a GPU when one is present, else the CPU."""

    def __post_init__(self) -> None:
        if self.n_action > self.horizon:
            raise OptionError(
                f"policy option n_action: must be at most horizon ({self.horizon}), "
                f"not {self.n_action}"
            )
        if self.width % 2 or self.width % self.heads:
            raise OptionError(
                f"policy option width: must be even and a multiple of heads ({self.heads}), "
                f"not {self.width}"
            )


RESUMABLE = {"iterations", "checkpoint_every", "device", "n_action"}
"""Settings a resumed training may change (it then runs to the new iteration count;
``n_action`` is only read when acting)."""


def resolve_device(name: str) -> torch.device:
    """The torch device for a device setting; one that is not here (``cuda`` without a
    GPU) is an :class:`~nsil.errors.OptionError` before any work, not torch's error in
    the middle of it."""
    import torch

    if re.fullmatch(str(DEVICE["pattern"]), name) is None:
        raise OptionError(f"device: must be {DEVICE['form']}, not {name!r}")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda"):
        if not torch.cuda.is_available():
            raise OptionError(
                f"device {name}: no CUDA GPU is available here (torch.cuda.is_available() "
                "is False); use cpu or auto"
            )
        index = int(name.partition(":")[2] or 0)
        if index >= torch.cuda.device_count():
            raise OptionError(
                f"device {name}: there are {torch.cuda.device_count()} CUDA GPUs (cuda:0 "
                f"to cuda:{torch.cuda.device_count() - 1})"
            )
    if name == "mps" and not torch.backends.mps.is_available():
        raise OptionError("device mps: Apple's MPS is not available here; use cpu or auto")
    return torch.device(name)
