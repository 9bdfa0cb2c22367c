"""Trajectories read back from files for scoring: TUM files and CARMEN logs."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from fusion_slam._compressed import open_text
from fusion_slam.io.tum import read_tum
from fusion_slam.pipeline.errors import InputError
from fusion_slam.pipeline.sources import open_source

__all__ = ["read_trajectory_file", "read_tum_file"]


def read_tum_file(
    path: str | os.PathLike[str], what: str = "trajectory"
) -> tuple[np.ndarray, np.ndarray]:
    """``(stamps s (n,), poses (n, 3))`` of a non-empty TUM file; problems → :class:`InputError`."""
    file = Path(path)
    if file.is_dir():
        raise InputError(f"{path}: a directory, not a {what} file")
    if not file.is_file():
        raise InputError(f"{what} file not found: {path}")
    try:
        stamps, poses = read_tum(file)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path}: not a TUM trajectory: {exc}") from None
    if stamps.size == 0:
        raise InputError(f"{path}: the trajectory is empty")
    return stamps, poses


def read_trajectory_file(
    path: str | os.PathLike[str], *, carmen_on_error: str = "raise"
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Read a trajectory to score: a TUM file, or a CARMEN log (its scans' poses exactly as
    written: the raw odometry of a raw log, the corrected poses of a ``corrected.clf``).

    The format is told by the first non-comment line: a message name (``FLASER``, ``PARAM``…)
    means CARMEN, a number means TUM. ``carmen_on_error="skip"`` skips a CARMEN log's
    malformed lines (see :func:`fusion_slam.io.read_carmen`).

    Returns:
        ``(stamps s (n,), poses (n, 3), odometry (n, 4) or None)``: for a CARMEN log the
        odometry table of its scans (for the relations metric's odometry increment), for TUM
        ``None``.

    Raises:
        InputError: missing, unreadable or not a trajectory.
    """
    file = Path(path)
    if file.is_dir():
        raise InputError(f"{path}: a directory, not a trajectory file (a TUM file or a CARMEN log)")
    if not file.is_file():
        raise InputError(f"trajectory file not found: {path}")
    try:
        with open_text(file) as stream:
            first = next(
                (ln.split()[0] for ln in stream if ln.strip() and not ln.lstrip().startswith("#")),
                "",
            )
    except (OSError, EOFError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    if first[:1].isalpha():
        try:
            source = open_source(
                str(file), carmen_odometry="as_logged", carmen_on_error=carmen_on_error
            )
        except InputError as exc:
            raise InputError(
                f"{exc}; a trajectory to score is a TUM file (lines of "
                "'stamp x y z qx qy qz qw') or a CARMEN log"
            ) from None
        return source.stamps, source.scan_odometry, source.odometry
    stamps, poses = read_tum_file(file)
    return stamps, poses, None
