"""Coverage-guided fuzzing of the entry points that read untrusted bytes, with atheris
(libFuzzer for Python, https://github.com/google/atheris), for a bounded time.

Targets:

- ``carmen``: the bytes as a CARMEN log file, read with both ``on_error`` settings;
- ``state``: the bytes as a state file (``FusionSlam.load``), from a real one as the seed;
- ``payload``: the bytes as a state file's payload behind a valid header and checksum, so
  that the decoder and the consistency checks behind the checksum are reached (a crafted
  file, not a damaged one);
- ``step``: the bytes as one ``step()`` call's ranges, odometry and stamp on a filter that has
  mapped a few scans; a refused step must leave the filter's state file unchanged.

A crash is any exception other than the ``ValueError`` / ``TypeError`` the API documents (a
core panic arrives as ``RuntimeError``), a failed check, or a hang (libFuzzer's ``-timeout``,
10 s per input). libFuzzer prints the executions per second and, on a crash, writes the input
to ``crash-*`` in the working directory.

Usage (from the repository root; ``pip install atheris`` first; N minutes per target):

    python benches/fuzz.py --minutes 2              # every target in turn
    python benches/fuzz.py --target state --minutes 10

Not a test; tests/test_fuzz.py runs the same properties with hypothesis inside the suite.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

TARGETS = ("carmen", "state", "payload", "step")
_CARMEN_WORDS = (
    "FLASER",
    "ROBOTLASER1",
    "ODOM",
    "TRUEPOS",
    "PARAM",
    "robot_frontlaser_offset",
    "180",
    "361",
    "nan",
    "inf",
    "1e300",
    "-1",
    "0.5",
    "host",
    "\n",
    " ",
)


def _filter():  # type: ignore[no-untyped-def]
    import math

    import numpy as np

    from fusion_slam import FusionSlam, LaserSpec, SlamConfig

    laser = LaserSpec(-math.pi, math.radians(1.0), 360, 0.1, 8.0)
    slam = FusionSlam(SlamConfig(particles=2, threads=1), laser)
    angles = -math.pi + np.radians(np.arange(360))
    for i in range(3):
        # A round room of radius 3 m seen from near its centre.
        slam.step(np.full(360, 3.0) + 0.01 * np.cos(angles * i), (0.1 * i, 0.0, 0.0), float(i))
    return slam


def _one_input(target: str):  # type: ignore[no-untyped-def]
    import atheris

    with atheris.instrument_imports():
        import numpy as np

        from fusion_slam import FusionSlam
        from fusion_slam.io import read_carmen

    scratch = Path(tempfile.mkdtemp(prefix="fusion-slam-fuzz-"))
    if target == "step":
        slam = _filter()

    def carmen(data: bytes) -> None:
        path = scratch / "log.clf"
        path.write_bytes(data)
        for on_error in ("raise", "skip"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    log = read_carmen(path, on_error=on_error)  # type: ignore[arg-type]
                except ValueError:
                    continue
            for s in log.scans:
                assert len(s.ranges) == s.laser.count

    def state(data: bytes) -> None:
        try:
            FusionSlam._from_state(data)
        except ValueError:
            pass

    def payload(data: bytes) -> None:
        state(_wrapped(data))

    def step(data: bytes) -> None:
        fdp = atheris.FuzzedDataProvider(data)
        twin = slam.__copy__()
        before = twin._core.save_state()
        n = 360 if fdp.ConsumeBool() else fdp.ConsumeIntInRange(0, 800)
        ranges = np.array([fdp.ConsumeRegularFloat() for _ in range(n)], dtype=np.float64)
        odom = tuple(fdp.ConsumeRegularFloat() for _ in range(3))
        stamp = fdp.ConsumeRegularFloat() if fdp.ConsumeBool() else None
        try:
            twin.step(ranges, odom, stamp)
        except (TypeError, ValueError):
            assert twin._core.save_state() == before, "a refused step changed the filter"

    return {"carmen": carmen, "state": state, "payload": payload, "step": step}[target]


_HEADER = 20  # magic (8), version (4), payload length (8): src/state_file.rs
_MAGIC_AND_VERSION: list[bytes] = []


def _wrapped(payload: bytes) -> bytes:
    """``payload`` in a state file's container, with the version and checksum it expects."""
    import zlib

    if not _MAGIC_AND_VERSION:
        _MAGIC_AND_VERSION.append(_filter()._core.save_state()[:12])
    return (
        _MAGIC_AND_VERSION[0]
        + len(payload).to_bytes(8, "little")
        + payload
        + zlib.crc32(payload).to_bytes(4, "little")
    )


def _seeds(target: str, root: Path) -> list[str]:
    """libFuzzer's seed corpus (and dictionary) for ``target``, written under ``root``."""
    corpus = root / "corpus"
    corpus.mkdir()
    args = [str(corpus)]
    if target == "carmen":
        ranges = " ".join(["2.5"] * 180)
        (corpus / "flaser").write_text(
            "PARAM robot_frontlaser_offset 0.1 host 0\n"
            f"FLASER 180 {ranges} 1 2 0.1 1 2 0.1 100.0 host 0\n"
            "ODOM 1 2 0.1 0 0 0 100.1 host 0\nTRUEPOS 1 2 0.1 1 2 0.1 100.2 host 0\n"
        )
        words = root / "carmen.dict"
        # libFuzzer's dictionary format: one quoted entry a line, bytes escaped as \xNN.
        escaped = (w.replace("\n", "\\x0A") for w in _CARMEN_WORDS)
        words.write_text("".join(f'"{w}"\n' for w in escaped))
        args.append(f"-dict={words}")
    elif target in ("state", "payload"):
        data = _filter()._core.save_state()
        (corpus / "state").write_bytes(data if target == "state" else data[_HEADER:-4])
    return args


def _run_target(target: str, seconds: int) -> None:
    import atheris

    one = _one_input(target)
    seeds = _seeds(target, Path(tempfile.mkdtemp(prefix=f"fusion-slam-{target}-")))
    atheris.Setup(
        [
            sys.argv[0],
            f"-max_total_time={seconds}",
            "-timeout=10",
            "-print_final_stats=1",
            "-max_len=200000",
            *seeds,
        ],
        one,
    )
    atheris.Fuzz()


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--target", choices=(*TARGETS, "all"), default="all")
    p.add_argument("--minutes", type=float, default=1.0, help="per target (default 1)")
    p.add_argument("--_child", choices=TARGETS, help=argparse.SUPPRESS)
    args = p.parse_args()
    seconds = max(1, round(args.minutes * 60))
    if args._child:
        _run_target(args._child, seconds)
        return 0
    failed = []
    for target in TARGETS if args.target == "all" else (args.target,):
        print(f"== {target}: {seconds} s", flush=True)
        # One process per target: libFuzzer ends its process when the time is up.
        done = subprocess.run(
            [sys.executable, __file__, "--_child", target, "--minutes", str(args.minutes)],
            check=False,
        )
        if done.returncode != 0:
            failed.append(target)
    print("crashes or hangs in: " + ", ".join(failed) if failed else "no crash and no hang")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
