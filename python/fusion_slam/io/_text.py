"""Whitespace-separated number tables with ``#`` comments (relations files, TUM trajectories),
plain or gzip/bzip2-compressed."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator

from fusion_slam.io._compressed import open_text

__all__ = ["numeric_rows"]


def numeric_rows(
    path: str | os.PathLike[str], width: int, what: str
) -> Iterator[tuple[int, list[float]]]:
    """Yield ``(line number, values)`` for each non-blank line of ``path``.

    Text after ``#`` is ignored; commas count as spaces. Every row must hold exactly ``width``
    finite numbers, else ``ValueError`` naming the file, the line and ``what`` (e.g.
    ``"a relation (t1 t2 x y z roll pitch yaw)"``). A compressed file is read through
    (:func:`fusion_slam.io._compressed.open_text`); a damaged one is a ``ValueError`` too.
    """
    with open_text(path) as stream:
        try:
            yield from _rows(path, stream, width, what)
        except (EOFError, OSError) as exc:
            raise ValueError(f"{path}: the file is damaged or cut short: {exc}") from None


def _rows(
    path: str | os.PathLike[str], stream: Iterable[str], width: int, what: str
) -> Iterator[tuple[int, list[float]]]:
    for lineno, line in enumerate(stream, start=1):
        fields = line.split("#", 1)[0].replace(",", " ").split()
        if not fields:
            continue
        if len(fields) != width:
            raise ValueError(f"{path}:{lineno}: {what} needs {width} numbers, got {len(fields)}")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise ValueError(f"{path}:{lineno}: {what} contains a non-number") from None
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"{path}:{lineno}: {what} contains a non-finite number")
        yield lineno, values
