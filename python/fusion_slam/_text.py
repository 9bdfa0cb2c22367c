"""Whitespace-separated number tables with ``#`` comments (relations files, TUM trajectories),
plain or gzip/bzip2-compressed; read by both :mod:`fusion_slam.io` and :mod:`fusion_slam.eval`,
so it lies below both."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator

from fusion_slam._compressed import numbered_lines, open_text

__all__ = ["numeric_rows"]


def numeric_rows(
    path: str | os.PathLike[str], width: int, what: str
) -> Iterator[tuple[int, list[float]]]:
    """Yield ``(line number, values)`` for each non-blank line of ``path``.

    Text after ``#`` is ignored; commas count as spaces. Every row must hold exactly ``width``
    finite numbers, else ``ValueError`` naming the file, the line and ``what`` (e.g.
    ``"a relation (t1 t2 x y z roll pitch yaw)"``). A compressed file is read through
    (:func:`fusion_slam._compressed.open_text`); a damaged one is a ``ValueError`` too.
    """
    with open_text(path) as stream:
        for lineno, line in numbered_lines(stream, path):
            fields = line.split("#", 1)[0].replace(",", " ").split()
            if not fields:
                continue
            if len(fields) != width:
                raise ValueError(
                    f"{path}:{lineno}: {what} needs {width} numbers, got {len(fields)}"
                )
            try:
                values = [float(f) for f in fields]
            except ValueError:
                raise ValueError(f"{path}:{lineno}: {what} contains a non-number") from None
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"{path}:{lineno}: {what} contains a non-finite number")
            yield lineno, values
