"""Action noise for scripted demonstrations, as the paper's appendix describes it: Gaussian
noise on every action dimension not explicitly zero, its mean half the current command and
its standard deviation 30 % of it (diverse trajectories that still reach their goal); and,
optionally, a lining-up error: a move across before a descent ends over a random point up
to ``miss`` from where it should, and the descent after it corrects the rest (see
:class:`~nsil.demos.pick_place.PickPlace`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Noise:
    mean: float = 0.5
    """Mean of the noise as a fraction of the command."""
    std: float = 0.3
    """Standard deviation as a fraction of the command's magnitude."""
    miss: float = 0.0
    """Lining-up error of a move across before a descent (metres, at most)."""

    def __post_init__(self) -> None:
        if self.std < 0 or self.miss < 0:
            raise ValueError(
                f"noise needs std >= 0 and miss >= 0, not std={self.std}, miss={self.miss}"
            )

    def apply(self, command: NDArray[Any], rng: np.random.Generator) -> NDArray[Any]:
        command = np.asarray(command, dtype=float)
        noise = rng.normal(self.mean * command, self.std * np.abs(command))
        out = np.where(command == 0.0, 0.0, command + noise)
        return np.clip(out, -1.0, 1.0)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


NO_NOISE = Noise(0.0, 0.0)
