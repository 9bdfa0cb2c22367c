"""The ``fusion-slam`` command line: ``demo``, ``run``, ``compare``, ``sweep``, ``eval`` and
``localize``.

Results go to stdout, progress and notes to stderr. A user mistake (missing file, wrong format,
bad parameter, unknown world) prints one line ``fusion-slam: error: ...`` on stderr and exits
with a non-zero code (2 for bad command-line syntax, 1 otherwise), never a traceback.
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Sequence

from fusion_slam.cli.demo import DEMO_WORLD
from fusion_slam.cli.options import PROG, UsageError, attach_negative_values
from fusion_slam.cli.parser import build_parser
from fusion_slam.pipeline import InputError

__all__ = ["main", "build_parser", "DEMO_WORLD"]


def _one_line(message: object) -> str:
    text = " ".join(str(message).split())
    return text or "unknown error"


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``fusion-slam`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    argv = attach_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else 0

    def show_warning(message: Warning | str, category: type[Warning], *_: object) -> None:
        # Even with --quiet: a warning says that data was dropped or an option ignored.
        print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show_warning  # type: ignore[assignment]
        try:
            return int(args.handler(args))
        except InputError as exc:
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted", file=sys.stderr)
            return 130
        except BrokenPipeError:
            # The reader went away (e.g. `| head`): stop quietly, and keep Python's exit-time
            # flush of stdout from failing again. The commands write their files before they
            # print, so what is lost is only the rest of stdout (hence the exit code 1).
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 1
