"""Summary statistics of a set of non-negative errors."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ErrorStats"]


@dataclass(frozen=True)
class ErrorStats:
    """Summary of ``count`` error values (in whatever unit the values have).

    Attributes:
        mean: arithmetic mean.
        std: sample standard deviation (divisor N−1); NaN when count < 2.
        min: smallest value.
        max: largest value.
        rmse: root of the mean of the squares.
        median: median.
        count: number of values (N).
    """

    mean: float
    std: float
    min: float
    max: float
    rmse: float
    median: float
    count: int

    @classmethod
    def from_values(cls, values: np.ndarray) -> ErrorStats:
        """Statistics of the 1-D array ``values``; raises ``ValueError`` if it is empty."""
        v = np.asarray(values, dtype=np.float64).ravel()
        if v.size == 0:
            raise ValueError("cannot summarise an empty set of errors")
        return cls(
            mean=float(v.mean()),
            std=float(v.std(ddof=1)) if v.size > 1 else math.nan,
            min=float(v.min()),
            max=float(v.max()),
            rmse=float(np.sqrt(np.mean(v * v))),
            median=float(np.median(v)),
            count=int(v.size),
        )

    def scaled(self, factor: float) -> ErrorStats:
        """The same statistics with every value multiplied by ``factor > 0`` (unit change)."""
        if not factor > 0:
            raise ValueError(f"scale factor must be positive, got {factor}")
        return ErrorStats(
            mean=self.mean * factor,
            std=self.std * factor,
            min=self.min * factor,
            max=self.max * factor,
            rmse=self.rmse * factor,
            median=self.median * factor,
            count=self.count,
        )
