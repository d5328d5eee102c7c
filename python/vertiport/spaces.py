"""Duck-typed spaces with Gymnasium's Box interface (shape, dtype, low, high, sample(),
contains(), seed()). Gymnasium is not a dependency; when it is installed, `to_gymnasium()`
converts."""

from __future__ import annotations

import numpy as np


class Box:
    """A box in R^shape: low <= x <= high elementwise (bounds may be infinite)."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.broadcast(np.asarray(low), np.asarray(high)).shape
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self.np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self.np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self, mask=None):
        """Uniform where both bounds are finite; normal / exponential on unbounded sides (as
        Gymnasium's Box does)."""
        lo, hi = self.low.astype(np.float64), self.high.astype(np.float64)
        out = np.empty(self.shape)
        both = np.isfinite(lo) & np.isfinite(hi)
        below = np.isfinite(lo) & ~np.isfinite(hi)
        above = ~np.isfinite(lo) & np.isfinite(hi)
        neither = ~np.isfinite(lo) & ~np.isfinite(hi)
        out[both] = self.np_random.uniform(lo[both], hi[both])
        out[below] = lo[below] + self.np_random.exponential(size=int(below.sum()))
        out[above] = hi[above] - self.np_random.exponential(size=int(above.sum()))
        out[neither] = self.np_random.normal(size=int(neither.sum()))
        return out.astype(self.dtype)

    def contains(self, x) -> bool:
        x = np.asarray(x)
        if x.shape != self.shape or not np.can_cast(x.dtype, self.dtype):
            return False
        return bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def to_gymnasium(self):
        import gymnasium  # optional

        return gymnasium.spaces.Box(self.low, self.high, self.shape, self.dtype)

    def __repr__(self):
        return f"Box(shape={self.shape}, dtype={self.dtype})"

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))
