"""The diffusion noise schedule: DDPM training with the squared-cosine schedule (Nichol &
Dhariwal 2021) and deterministic DDIM sampling with few steps at run time.

Pure numpy for the tables; the training loop and the sampler apply them to torch tensors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


def squared_cosine_betas(steps: int, max_beta: float = 0.999) -> NDArray[Any]:
    """beta_t such that alpha_bar(t) follows cos^2 of the diffusion time (offset s = 0.008)."""

    def alpha_bar(t: float) -> float:
        return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

    return np.array(
        [min(1 - alpha_bar((i + 1) / steps) / alpha_bar(i / steps), max_beta) for i in range(steps)]
    )


@dataclass
class Schedule:
    steps: int = 100

    def __post_init__(self) -> None:
        if self.steps < 2:
            raise ValueError(f"a diffusion schedule needs at least 2 steps, not {self.steps}")
        self.betas = squared_cosine_betas(self.steps)
        self.alphas_cumprod = np.cumprod(1.0 - self.betas)

    def sampling_steps(self, n: int) -> list[int]:
        """``n`` training timesteps, evenly spaced, from the noisiest down to 0."""
        n = max(1, min(n, self.steps))
        return sorted({round(float(x)) for x in np.linspace(0, self.steps - 1, n)}, reverse=True)

    def ddim_coefficients(self, t: int, t_prev: int) -> tuple[float, float, float, float]:
        """sqrt(abar_t), sqrt(1 - abar_t), sqrt(abar_prev), sqrt(1 - abar_prev) for a
        deterministic (eta = 0) DDIM step from ``t`` to ``t_prev`` (-1: the clean sample)."""
        a_t = float(self.alphas_cumprod[t])
        a_p = float(self.alphas_cumprod[t_prev]) if t_prev >= 0 else 1.0
        return math.sqrt(a_t), math.sqrt(1 - a_t), math.sqrt(a_p), math.sqrt(1 - a_p)
