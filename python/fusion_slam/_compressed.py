"""Open a text log that may be gzip- or bzip2-compressed, recognised by its magic bytes."""

from __future__ import annotations

import bz2
import gzip
import io
import os
import zlib
from collections.abc import Iterable, Iterator
from typing import IO, TextIO, cast

__all__ = ["DamagedFileError", "compression_of", "numbered_lines", "open_text"]

_GZIP_MAGIC = b"\x1f\x8b"
_BZIP2_MAGIC = b"BZh"


class DamagedFileError(ValueError):
    """A compressed file is damaged or cut short; the message names the last good line,
    ``lineno`` (0 when none was read)."""

    def __init__(self, message: str, lineno: int = 0) -> None:
        super().__init__(message)
        self.lineno = lineno


def numbered_lines(
    stream: Iterable[str], path: str | os.PathLike[str]
) -> Iterator[tuple[int, str]]:
    """``(line number, line)`` from 1; a damaged or truncated compressed stream ends them with
    :class:`DamagedFileError` instead of ``EOFError``, ``OSError`` or ``zlib.error``."""
    lineno = 0
    try:
        for lineno, line in enumerate(stream, start=1):
            yield lineno, line
    except (EOFError, OSError, zlib.error) as exc:
        where = f"after line {lineno}" if lineno else "before its first complete line"
        raise DamagedFileError(
            f"{path}: the file is damaged or cut short {where}: {exc}", lineno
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
    # One open, peeked: a pipe (`/dev/stdin`, `<(...)`) cannot be opened twice.
    raw = open(path, "rb")  # noqa: SIM115 (closed by the returned wrapper)
    try:
        magic = raw.peek(3)[:3]
        stream: IO[bytes]
        if magic.startswith(_GZIP_MAGIC):
            stream = cast(IO[bytes], gzip.GzipFile(fileobj=raw, mode="rb"))
        elif magic.startswith(_BZIP2_MAGIC):
            stream = cast(IO[bytes], bz2.BZ2File(raw, mode="rb"))
        else:
            stream = raw
        return _Text(stream, raw)
    except BaseException:
        raw.close()
        raise


class _Text(io.TextIOWrapper):
    """Text over a possibly decompressing stream; closing it also closes the file below
    (``GzipFile`` and ``BZ2File`` leave a file object they were given open)."""

    def __init__(self, stream: IO[bytes], raw: IO[bytes]) -> None:
        super().__init__(stream, encoding="utf-8", errors="replace", newline=None)  # type: ignore[arg-type]
        self._raw = raw

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._raw.close()
