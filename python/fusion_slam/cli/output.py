"""What the commands share in their output: notes on stderr and the output directory."""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TextIO

from fusion_slam.pipeline import InputError, PipelineResult


class Notes:
    """Notes on stderr, only next to a progress bar (so errors stay alone on stderr)."""

    def __init__(self, quiet: bool, stream: TextIO | None = None) -> None:
        self.quiet = quiet
        self.stream = stream

    def __call__(self, message: str) -> None:
        if not self.quiet:
            print(message, file=self.stream or sys.stderr, flush=True)


def check_out_dir(out: Path) -> None:
    """Refuses, before any long work, an output path that is a file or lies under one, and
    one whose nearest existing directory cannot be written to (nothing is created here)."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a directory (it is created if missing)")
    if out.is_symlink() and not out.exists():
        raise InputError(f"--out {out} is a symbolic link to nothing (or a loop)")
    existing = out.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"--out {out} lies under {existing}, which is a file")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: cannot write into {existing}")


def write(
    result: PipelineResult, out: Path, *, figure: bool, files: Sequence[str] | None = None
) -> dict[str, Path]:
    from fusion_slam.pipeline.outputs import write_outputs

    check_out_dir(out)
    try:
        return write_outputs(result, out, figure=figure, files=files)
    except OSError as exc:
        raise InputError(f"cannot write the outputs into {out}: {exc.strerror or exc}") from None


def write_before_printing(
    result: PipelineResult, out: Path, *, figure: bool, files: Sequence[str] | None = None
) -> tuple[dict[str, Path], InputError | None]:
    """:func:`write`, for a command that prints its results afterwards: the files come first,
    so that a reader that stops early (``| head -1``, a broken stdout) cannot stop them being
    written; a failed write is returned, to be raised once the results are printed, so that a
    full disk does not hide them either."""
    try:
        return write(result, out, figure=figure, files=files), None
    except InputError as exc:
        return {}, exc
