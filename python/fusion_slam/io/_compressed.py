"""Open a text log that may be gzip- or bzip2-compressed, recognised by its magic bytes."""

from __future__ import annotations

import bz2
import gzip
import io
import os
from collections.abc import Iterable, Iterator
from typing import IO, TextIO, cast

__all__ = ["DamagedFileError", "compression_of", "numbered_lines", "open_text"]

_GZIP_MAGIC = b"\x1f\x8b"
_BZIP2_MAGIC = b"BZh"


class DamagedFileError(ValueError):
    """A compressed file is damaged or cut short; the message names the last good line."""


def numbered_lines(
    stream: Iterable[str], path: str | os.PathLike[str]
) -> Iterator[tuple[int, str]]:
    """``(line number, line)`` from 1; a damaged or truncated compressed stream ends them with
    :class:`DamagedFileError` instead of ``EOFError``/``OSError``."""
    lineno = 0
    try:
        for lineno, line in enumerate(stream, start=1):
            yield lineno, line
    except (EOFError, OSError) as exc:
        raise DamagedFileError(
            f"{path}: the file is damaged or cut short after line {lineno}: {exc}"
        ) from None


def compression_of(path: str | os.PathLike[str]) -> str | None:
    """``"gzip"``, ``"bzip2"`` or ``None`` (plain), from the file's first bytes."""
    with open(path, "rb") as raw:
        magic = raw.read(3)
    if magic.startswith(_GZIP_MAGIC):
        return "gzip"
    if magic.startswith(_BZIP2_MAGIC):
        return "bzip2"
    return None


def open_text(path: str | os.PathLike[str]) -> TextIO:
    """Open ``path`` for reading text, decompressing gzip or bzip2 transparently.

    The format is decided by the first bytes of the file, not by its name, so a ``.clf`` that
    is really bzip2 (or a ``.gz`` that is plain text) opens correctly. Undecodable bytes are
    replaced rather than raising, so a stray byte in a comment cannot abort a long read.

    Raises:
        FileNotFoundError: ``path`` does not exist.
    """
    compression = compression_of(path)
    if compression == "gzip":
        stream = cast(IO[bytes], gzip.open(path, "rb"))
    elif compression == "bzip2":
        stream = cast(IO[bytes], bz2.open(path, "rb"))
    else:
        stream = open(path, "rb")  # closed with the TextIOWrapper
    return io.TextIOWrapper(stream, encoding="utf-8", errors="replace", newline=None)
