"""The filter's per-step diagnostics over a run, and their summary."""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

import numpy as np

from fusion_slam.slam import Diagnostics

__all__ = ["DiagnosticsLog"]

_FIELDS = tuple(f.name for f in fields(Diagnostics))


class DiagnosticsLog:
    """Collects :class:`~fusion_slam.Diagnostics` step by step.

    Example:
        >>> log = DiagnosticsLog()
        >>> log.append(slam.diagnostics())  # after every step
        >>> log.summary()["resamplings"]
    """

    def __init__(self) -> None:
        self._columns: dict[str, list[Any]] = {name: [] for name in _FIELDS}

    def append(self, diagnostics: Diagnostics) -> None:
        """Records the diagnostics of one step."""
        for name in _FIELDS:
            self._columns[name].append(getattr(diagnostics, name))

    def __len__(self) -> int:
        return len(self._columns[_FIELDS[0]])

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field as an array over the steps (bool, int or float64; see
        :class:`~fusion_slam.Diagnostics` for units)."""
        return {name: np.asarray(values) for name, values in self._columns.items()}

    def summary(self) -> dict[str, float | int | None]:
        """Totals and means over the processed steps (``None`` where no step was processed).

        Keys: ``steps``, ``processed``, ``resamplings``, ``failed_matches`` (summed over steps
        and particles), ``loop_closures`` and ``loop_rejections`` (accepted and rejected loop
        closures, summed over steps), ``mean_n_eff``, ``min_n_eff``, ``mean_sample_variance``
        (eq. 3, over processed steps), ``mean_match_score``, ``mean_matched_fraction``,
        ``mean_proposal_n_eff``, ``mean_position_spread_m`` and ``max_position_spread_m``
        (metres), ``mean_heading_spread_rad``, ``mean_step_ms`` and ``max_step_ms`` (compute time of
        processed steps, milliseconds).
        """
        a = self.arrays()
        processed = a["processed"].astype(bool) if len(self) else np.zeros(0, dtype=bool)

        def over_processed(name: str, reduce: Any, scale: float = 1.0) -> float | None:
            if not processed.any():
                return None
            value = float(reduce(np.asarray(a[name], dtype=np.float64)[processed])) * scale
            return value if math.isfinite(value) else None

        return {
            "steps": len(self),
            "processed": int(processed.sum()),
            "resamplings": int(np.count_nonzero(a["resampled"])) if len(self) else 0,
            "failed_matches": int(np.sum(a["failed_matches"])) if len(self) else 0,
            "loop_closures": int(np.sum(a["loop_closures"])) if len(self) else 0,
            "loop_rejections": int(np.sum(a["loop_rejections"])) if len(self) else 0,
            "mean_n_eff": over_processed("n_eff", np.mean),
            "min_n_eff": over_processed("n_eff", np.min),
            "mean_sample_variance": over_processed("sample_variance", np.mean),
            "mean_match_score": over_processed("match_score", np.mean),
            "mean_matched_fraction": over_processed("matched_fraction", np.mean),
            "mean_proposal_n_eff": over_processed("proposal_n_eff", np.mean),
            "mean_position_spread_m": over_processed("position_spread_m", np.mean),
            "max_position_spread_m": over_processed("position_spread_m", np.max),
            "mean_heading_spread_rad": over_processed("heading_spread_rad", np.mean),
            "mean_step_ms": over_processed("step_time_s", np.mean, 1e3),
            "max_step_ms": over_processed("step_time_s", np.max, 1e3),
        }
