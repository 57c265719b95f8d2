"""Min-max normalisation to [-1, 1] per dimension (as Diffusion Policy's low-dim runs)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass
class MinMax:
    """Maps each dimension's [low, high] (from the training data) onto [-1, 1]. A dimension
    that never varies maps to 0 and back to its constant."""

    low: NDArray[Any]
    high: NDArray[Any]

    @staticmethod
    def fit(data: NDArray[Any]) -> MinMax:
        x = np.asarray(data, dtype=np.float64).reshape(-1, np.shape(data)[-1])
        if len(x) == 0:
            raise ValueError("cannot fit a normaliser to no data")
        return MinMax(x.min(axis=0), x.max(axis=0))

    def _span(self) -> NDArray[Any]:
        span = self.high - self.low
        return np.where(span > 1e-9, span, 1.0)

    def normalise(self, x: NDArray[Any]) -> NDArray[Any]:
        out: NDArray[Any] = 2.0 * (np.asarray(x) - self.low) / self._span() - 1.0
        flat = (self.high - self.low) <= 1e-9
        return np.where(flat, 0.0, out).astype(np.float32)

    def unnormalise(self, y: NDArray[Any]) -> NDArray[Any]:
        out: NDArray[Any] = (np.asarray(y) + 1.0) / 2.0 * self._span() + self.low
        flat = (self.high - self.low) <= 1e-9
        return np.where(flat, self.low, out)

    def to_dict(self) -> dict[str, list[float]]:
        return {"low": self.low.tolist(), "high": self.high.tolist()}

    @staticmethod
    def from_dict(d: dict[str, Any]) -> MinMax:
        return MinMax(
            np.asarray(d["low"], dtype=np.float64), np.asarray(d["high"], dtype=np.float64)
        )
