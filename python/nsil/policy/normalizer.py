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
    def fit(data: NDArray[Any], floor: float = 0.0) -> MinMax:
        """``floor``: the smallest span a dimension gets, as a fraction of the widest
        dimension's span; a dimension that barely varies in the demonstrations (a hand's
        tilt of 0.5 degrees) is widened around its centre instead of being blown up to
        [-1, 1], where its run-time jitter would fall far outside the training range."""
        x = np.asarray(data, dtype=np.float64).reshape(-1, np.shape(data)[-1])
        if len(x) == 0:
            raise ValueError("cannot fit a normaliser to no data")
        low, high = x.min(axis=0), x.max(axis=0)
        if floor > 0:
            want = floor * float((high - low).max())
            mid, half = (low + high) / 2, np.maximum(high - low, want) / 2
            low, high = mid - half, mid + half
        return MinMax(low, high)

    def _span(self) -> NDArray[Any]:
        span = self.high - self.low
        return np.where(span > 1e-9, span, 1.0)

    def normalise(self, x: NDArray[Any], clip: bool = False) -> NDArray[Any]:
        """``clip``: values beyond the training range become its edge (see
        :meth:`nsil.policy.diffusion.DiffusionPolicy.predict`)."""
        out: NDArray[Any] = 2.0 * (np.asarray(x) - self.low) / self._span() - 1.0
        if clip:
            out = np.clip(out, -1.0, 1.0)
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
