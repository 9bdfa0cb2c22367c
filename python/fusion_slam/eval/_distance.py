"""Exact Euclidean distance transform of a boolean grid, in numpy only."""

from __future__ import annotations

import numpy as np

__all__ = ["distance_transform"]


def distance_transform(features: np.ndarray) -> np.ndarray:
    """Distance, in cells, from every cell's centre to the centre of the nearest ``True`` cell.

    Exact, separable (Felzenszwalb & Huttenlocher's lower envelope of parabolas): a column pass
    gives the squared vertical distance ``g²`` to the nearest feature in each column; a row pass
    then computes ``min over x' of g²[y, x'] + (x − x')²`` for all rows at once, the per-row
    envelopes advanced together with numpy. All ``inf`` if there is no feature.

    Args:
        features: boolean array (height, width).

    Returns:
        float64 array (height, width) of distances in cells.
    """
    mask = np.asarray(features, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f"features must be a 2-D array, got shape {mask.shape}")
    if not mask.any():
        return np.full(mask.shape, np.inf)
    column = np.where(mask, 0.0, np.inf)
    height, width = mask.shape
    for y in range(1, height):
        np.minimum(column[y], column[y - 1] + 1.0, out=column[y])
    for y in range(height - 2, -1, -1):
        np.minimum(column[y], column[y + 1] + 1.0, out=column[y])
    return np.sqrt(_row_envelope(column * column))


def _row_envelope(f: np.ndarray) -> np.ndarray:
    """``out[y, x] = min over x' of f[y, x'] + (x − x')²`` for every row (``inf`` = no site)."""
    height, width = f.shape
    rows = np.arange(height)
    sites = np.zeros((height, width), dtype=np.int64)  # parabola apexes on each row's envelope
    bounds = np.full((height, width + 1), np.inf)  # where each envelope parabola starts
    top = np.full(height, -1, dtype=np.int64)  # index of the last parabola, -1 = none yet
    for q in range(width):
        fq = f[:, q]
        finite = np.isfinite(fq)
        first = finite & (top < 0)
        r = rows[first]
        top[r] = 0
        sites[r, 0] = q
        bounds[r, 0] = -np.inf
        bounds[r, 1] = np.inf
        active = rows[finite & ~first]
        if active.size == 0:
            continue
        crossing = np.empty(active.size)
        pending = np.arange(active.size)
        while pending.size:
            r = active[pending]
            v = sites[r, top[r]]
            s = ((fq[r] + q * q) - (f[r, v] + v * v)) / (2.0 * (q - v))
            hidden = s <= bounds[r, top[r]]
            crossing[pending] = s
            top[r[hidden]] -= 1
            pending = pending[hidden]
        top[active] += 1
        sites[active, top[active]] = q
        bounds[active, top[active]] = crossing
        bounds[active, top[active] + 1] = np.inf
    out = np.empty_like(f)
    k = np.zeros(height, dtype=np.int64)
    for q in range(width):
        while True:
            advance = bounds[rows, k + 1] < q
            if not advance.any():
                break
            k[advance] += 1
        v = sites[rows, k]
        out[:, q] = (q - v) ** 2 + f[rows, v]
    return out
