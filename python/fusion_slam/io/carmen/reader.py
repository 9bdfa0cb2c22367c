"""Reading CARMEN logs: the line parser, the scans with their odometry and ground truth
(the format and the reader's choices: :mod:`fusion_slam.io.carmen`)."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from fusion_slam import _core
from fusion_slam._compressed import DamagedFileError, numbered_lines, open_text
from fusion_slam.geometry import interpolate_poses, relative, wrap_angle
from fusion_slam.io.carmen.flaser import FLASER_RANGE_MAX, flaser_laser_spec
from fusion_slam.io.carmen.odometry import OdometryMode, OdometrySync, stamps_never_decrease
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec

__all__ = ["TRUEPOS_EXTRAPOLATION_S", "CarmenLog", "iter_carmen_scans", "read_carmen"]

TRUEPOS_EXTRAPOLATION_S = 0.1
"""Seconds a scan may lie before the first or after the last ``TRUEPOS`` line and still get a
true pose, extrapolated along the first or last TRUEPOS segment (see :func:`read_carmen`)."""

OnError = Literal["raise", "skip"]

SKIP_HINT = "on_error='skip', or --skip-bad-lines on the command line, skips such lines"
"""What a malformed line's message suggests."""
KEEP_HINT = "on_error='skip', or --skip-bad-lines on the command line, keeps the lines before it"
"""What a damaged compressed log's message suggests."""


@dataclass
class CarmenLog:
    """The contents of a CARMEN log.

    Attributes:
        path: the file read.
        scans: the laser scans (FLASER and ROBOTLASER1), in file order.
        odometry: ODOM lines, shape (n, 4): ipc stamp s, x m, y m, theta rad, in file order.
        truepos: TRUEPOS lines, shape (n, 4): ipc stamp s, true x m, y m, theta rad; ``None``
            when the log has none.
        params: every PARAM line, name → value text (the last one wins).
        skipped: lines not used, by message name (``"#"`` for comments, ``"malformed"``,
            ``"truncated"`` for a cut-short last line).
        interpolated_odometry: scans whose odometry was interpolated at their stamp between
            the ODOM readings around them (see the module docs); 0 with ``"as_logged"``.
    """

    path: Path
    scans: list[LaserScanRecord]
    odometry: np.ndarray
    truepos: np.ndarray | None
    params: dict[str, str]
    skipped: dict[str, int] = field(default_factory=dict)
    interpolated_odometry: int = 0

    def scan_stamps(self) -> np.ndarray:
        """The scans' ipc timestamps as written, seconds, shape (n,)."""
        return np.array([s.stamp for s in self.scans], dtype=np.float64)

    def scan_odometry(self) -> np.ndarray:
        """The scans' odometry poses, shape (n, 3): x m, y m, theta rad."""
        return np.array([s.odom for s in self.scans], dtype=np.float64).reshape(-1, 3)

    @property
    def out_of_order_scans(self) -> int:
        """How many scans have a stamp earlier than the scan before them in the file."""
        stamps = self.scan_stamps()
        return int(np.count_nonzero(np.diff(stamps) < 0))


class _MalformedLine(ValueError):
    pass


class _Parser:
    """Turns log lines into messages, keeping the PARAM state that later lines depend on."""

    def __init__(self, path: Path, flaser_range_max: float, on_error: OnError) -> None:
        if on_error not in ("raise", "skip"):
            raise ValueError(f"on_error must be 'raise' or 'skip', got {on_error!r}")
        if not (math.isfinite(flaser_range_max) and flaser_range_max > 0.0):
            raise ValueError(
                f"flaser_range_max must be a positive number of metres, got {flaser_range_max}"
            )
        self.path = path
        self.flaser_range_max = float(flaser_range_max)
        self.on_error = on_error
        self.params: dict[str, str] = {}
        self.skipped: dict[str, int] = {}
        self._flaser_offset = [0.0, 0.0, 0.0]
        self._flaser_specs: dict[int, LaserSpec] = {}
        self._robotlaser_spec: LaserSpec | None = None

    def messages(self) -> Iterator[tuple[str, object]]:
        """Yield ``(kind, value)``: ``("scan", LaserScanRecord)``, ``("odom", row)``,
        ``("truepos", row)``; PARAM lines only update state."""
        known = unknown = 0
        with open_text(self.path) as stream:
            for lineno, line in self._lines(stream):
                tokens = line.split()
                if not tokens:
                    continue
                name = tokens[0]
                if name.startswith("#"):
                    self._count("#")
                    continue
                handler = self._handlers.get(name)
                if handler is None:
                    self._count(name)
                    unknown += 1
                    continue
                known += 1
                try:
                    message = handler(self, tokens)
                except _MalformedLine as exc:
                    if not line.endswith("\n"):  # only the last line can lack one
                        self._count("truncated")
                        warnings.warn(
                            f"{self.path}:{lineno}: the last line, a malformed {name} line "
                            f"with no newline after it, was cut short (a logger stopped "
                            f"mid-write?) and is skipped: {exc}",
                            UserWarning,
                            stacklevel=3,
                        )
                        continue
                    if self.on_error == "raise":
                        raise ValueError(
                            f"{self.path}:{lineno}: malformed {name} line: {exc} ({SKIP_HINT})"
                        ) from None
                    self._count("malformed")
                    continue
                if message is not None:
                    yield message
        if unknown and not known:
            raise ValueError(
                f"{self.path}: not a CARMEN log this reader takes: none of its {unknown} "
                f"line(s) is a {', '.join(sorted(self._handlers))} or comment line; is it a "
                "binary file, or a log of another format?"
            )
        bad = self.skipped.get("malformed", 0)
        if bad:
            warnings.warn(
                f"{self.path}: skipped {bad} malformed line(s)", UserWarning, stacklevel=3
            )

    def _lines(self, stream: Iterable[str]) -> Iterator[tuple[int, str]]:
        """Numbered lines; a damaged or truncated compressed stream ends them with a
        ``ValueError`` naming the last good line, or, with ``on_error="skip"``, with a
        warning (the messages read before it are kept)."""
        try:
            yield from numbered_lines(stream, self.path)
        except DamagedFileError as exc:
            if self.on_error == "raise":
                if exc.lineno:  # there are lines to keep
                    raise DamagedFileError(f"{exc} ({KEEP_HINT})", exc.lineno) from None
                raise
            warnings.warn(f"{exc}; the lines before it were read", UserWarning, stacklevel=4)

    def _count(self, name: str) -> None:
        self.skipped[name] = self.skipped.get(name, 0) + 1

    # -- message handlers ------------------------------------------------------------------

    def _param(self, tokens: list[str]) -> None:
        if len(tokens) < 3:
            raise _MalformedLine("expected 'PARAM name value [hostname timestamp]'")
        name = tokens[1]
        value_tokens = tokens[2:-2] if len(tokens) >= 5 else tokens[2:]
        value = " ".join(value_tokens)
        self.params[name] = value
        slot = {
            "robot_frontlaser_offset": 0,
            "robot_frontlaser_side_offset": 1,
            "robot_frontlaser_angular_offset": 2,
        }.get(name)
        if slot is not None:
            number = _finite(value_tokens[0], f"{name} value")
            most = float(_core.LIMITS["laser_offset"]) if slot < 2 else math.tau
            if abs(number) > most:
                unit = "m" if slot < 2 else "rad"
                raise _MalformedLine(
                    f"{name} = {number:g} {unit} is beyond ±{most:g} {unit}: a laser mounted on "
                    "the robot sits within metres of it (is the value in metres and radians?)"
                )
            self._flaser_offset[slot] = number
            self._flaser_specs.clear()
        return None

    def _flaser(self, tokens: list[str]) -> tuple[str, object]:
        count = _count_field(tokens, 1, "beam count")
        if count == 0:
            raise _MalformedLine("a FLASER scan needs at least one beam")
        end = 2 + count
        if len(tokens) < end + 7:
            raise _MalformedLine(
                f"{count} beams need {end + 7} fields up to the ipc timestamp, got {len(tokens)}"
            )
        _check_tail(tokens, end + 7, f"{count} beams")
        ranges = _floats(tokens[2:end], "range")
        numbers = [_finite(t, "pose/timestamp") for t in tokens[end : end + 7]]
        spec = self._flaser_specs.get(count)
        if spec is None:
            fwd, side, yaw = self._flaser_offset
            try:
                spec = flaser_laser_spec(
                    count, range_max=self.flaser_range_max, offset=(fwd, side, yaw)
                )
            except (ValueError, TypeError) as exc:
                raise _MalformedLine(str(exc)) from None
            self._flaser_specs[count] = spec
        record = LaserScanRecord(
            stamp=numbers[6], ranges=ranges, odom=(numbers[3], numbers[4], numbers[5]), laser=spec
        )
        return ("scan", record)

    def _robotlaser1(self, tokens: list[str]) -> tuple[str, object]:
        if len(tokens) < 9:
            raise _MalformedLine("too few fields before the beam count")
        start_angle, fov, resolution, max_range = (
            _finite(t, "laser geometry") for t in tokens[2:6]
        )
        count = _count_field(tokens, 8, "beam count")
        end = 9 + count
        ranges = _floats(tokens[9:end], "range") if len(tokens) >= end else None
        if ranges is None or len(tokens) < end + 1:
            raise _MalformedLine(f"{count} beams announced, line too short")
        n_remissions = _count_field(tokens, end, "remission count")
        tail = end + 1 + n_remissions
        if len(tokens) < tail + 12:
            raise _MalformedLine(
                f"expected {tail + 12} fields up to the ipc timestamp, got {len(tokens)}"
            )
        _check_tail(tokens, tail + 12, f"{count} beams and {n_remissions} remissions")
        numbers = [_finite(t, "pose/timestamp") for t in tokens[tail : tail + 12]]
        laser_pose = np.array(numbers[0:3])
        robot_pose = np.array(numbers[3:6])
        stamp = numbers[11]
        if resolution == 0.0:
            if count < 2:
                raise _MalformedLine("angular_resolution is 0 and cannot be derived from the fov")
            resolution = fov / (count - 1)
        if max_range <= 0.0:
            raise _MalformedLine(f"max_range must be positive, got {max_range}")
        offset = relative(robot_pose, laser_pose)
        try:
            spec = self._same_laser(
                LaserSpec(
                    angle_min=_start_angle(start_angle, resolution),
                    angle_increment=resolution,
                    count=count,
                    range_min=0.0,
                    range_max=max_range,
                    offset=(float(offset[0]), float(offset[1]), float(offset[2])),
                )
            )
        except (ValueError, TypeError) as exc:
            raise _MalformedLine(str(exc)) from None
        record = LaserScanRecord(
            stamp=stamp, ranges=ranges, odom=tuple(robot_pose.tolist()), laser=spec
        )
        return ("scan", record)

    def _same_laser(self, spec: LaserSpec) -> LaserSpec:
        """The previous ROBOTLASER1 scan's spec when ``spec`` differs from it only by the
        rounding of the printed poses its mounting offset comes from (within 1e-4 m and
        rad), so that one laser gives one geometry; else ``spec``."""
        last = self._robotlaser_spec
        if (
            last is not None
            and (last.angle_min, last.angle_increment, last.count, last.range_max)
            == (spec.angle_min, spec.angle_increment, spec.count, spec.range_max)
            and abs(last.offset[0] - spec.offset[0]) <= 1e-4
            and abs(last.offset[1] - spec.offset[1]) <= 1e-4
            and abs(wrap_angle(last.offset[2] - spec.offset[2])) <= 1e-4
        ):
            return last
        self._robotlaser_spec = spec
        return spec

    def _pose_line(self, tokens: list[str]) -> tuple[str, object]:
        """ODOM and TRUEPOS: a pose (x, y, theta) first, the ipc timestamp 7th."""
        if len(tokens) < 8:
            raise _MalformedLine(
                f"expected at least 8 fields up to the ipc timestamp, got {len(tokens)}"
            )
        x, y, theta = (_finite(t, "pose") for t in tokens[1:4])
        stamp = _finite(tokens[7], "ipc timestamp")
        return ("odom" if tokens[0] == "ODOM" else "truepos", (stamp, x, y, theta))

    _handlers = {
        "PARAM": _param,
        "FLASER": _flaser,
        "ROBOTLASER1": _robotlaser1,
        "ODOM": _pose_line,
        "TRUEPOS": _pose_line,
    }


def _check_tail(tokens: list[str], after_stamp: int, announced: str) -> None:
    """After the ipc timestamp a line has nothing or ``hostname logger_timestamp``. Anything
    else means the announced counts do not match the fields (a value too many or too few
    would shift the poses and the stamp silently)."""
    tail = tokens[after_stamp:]
    if not tail or (len(tail) == 2 and _is_float(tail[1])):
        return
    raise _MalformedLine(
        f"{announced} announced, but {len(tail)} field(s) follow the ipc timestamp where "
        "'hostname logger_timestamp' (or nothing) should: the counts do not match the values"
    )


def _finite(token: str, what: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise _MalformedLine(f"{what} {token!r} is not a number") from None
    if not math.isfinite(value):
        raise _MalformedLine(f"{what} {token!r} is not finite")
    return value


def _floats(tokens: list[str], what: str) -> np.ndarray:
    try:
        return np.array([float(t) for t in tokens], dtype=np.float32)
    except ValueError:
        bad = next(t for t in tokens if not _is_float(t))
        raise _MalformedLine(f"{what} {bad!r} is not a number") from None


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _count_field(tokens: list[str], index: int, what: str) -> int:
    if len(tokens) <= index:
        raise _MalformedLine(f"missing {what}")
    try:
        count = int(tokens[index])
    except ValueError:
        raise _MalformedLine(f"{what} {tokens[index]!r} is not an integer") from None
    if count < 0:
        raise _MalformedLine(f"{what} {count} is negative")
    return count


def iter_carmen_scans(
    path: str | os.PathLike[str],
    *,
    flaser_range_max: float = FLASER_RANGE_MAX,
    on_error: OnError = "raise",
    odometry: OdometryMode = "auto",
) -> Iterator[LaserScanRecord]:
    """Stream the laser scans of a CARMEN log in file order, without holding the file in memory.

    Same parsing as :func:`read_carmen`, but ``truth`` is always ``None`` (attaching TRUEPOS
    needs the lines after a scan too). A scan is yielded once the ODOM line after it is read.
    """
    parser = _Parser(Path(path), flaser_range_max, on_error)
    sync = OdometrySync(odometry)
    for kind, value in sync.messages(parser.messages()):
        if kind == "scan":
            assert isinstance(value, LaserScanRecord)
            yield value


def read_carmen(
    path: str | os.PathLike[str],
    *,
    flaser_range_max: float = FLASER_RANGE_MAX,
    on_error: OnError = "raise",
    odometry: OdometryMode = "auto",
) -> CarmenLog:
    """Read a CARMEN log (plain, gzip or bzip2; detected from the file's first bytes).

    Args:
        path: the log file.
        flaser_range_max: ``range_max`` (metres) given to FLASER scans; readings at or above it
            are no-return. The default, 50 m, turns the codes 81.83/81.91/50.0 into no-return.
        on_error: ``"raise"`` (default) raises :class:`ValueError` naming file and line on the
            first malformed line; ``"skip"`` skips such lines, counts them in
            ``skipped["malformed"]`` and warns once. Either way a malformed last line with no
            newline after it (a log cut short) is skipped with a warning and counted in
            ``skipped["truncated"]``.
        odometry: ``"interpolate"`` gives each scan the odometry at its own stamp, interpolated
            between the ODOM readings around it, where the log allows; ``"as_logged"`` keeps
            the scan line's odometry triple as written; ``"auto"`` (default) interpolates when
            the log's scan and ODOM stamps never decrease (see the module docs).

    Returns:
        The scans in file order with stamps as written (see the module docs about intel's
        out-of-order stamps). When the log has TRUEPOS lines, each scan's ``truth`` is the
        TRUEPOS pose interpolated at its stamp; a scan at most :data:`TRUEPOS_EXTRAPOLATION_S`
        (0.1 s) before the first or after the last TRUEPOS line gets the pose extrapolated
        along the first or last two (a logger stopped between a scan and the next TRUEPOS
        line leaves one such scan; 0.1 s is the bag reader's allowance for odometry too, and
        in 0.1 s a robot accelerating at 1 m/s² strays 5 mm from the extrapolated line); a
        scan further out gets ``None``.
        Of TRUEPOS lines with the same stamp the last in the file is used (a warning says
        how many disagreed with it); :attr:`CarmenLog.truepos` keeps every line.
    """
    parser = _Parser(Path(path), flaser_range_max, on_error)
    sync = OdometrySync(odometry)
    messages: Iterator[tuple[str, object]] = parser.messages()
    if odometry == "auto":
        everything = list(messages)
        sync.mode = "interpolate" if stamps_never_decrease(everything) else "as_logged"
        messages = iter(everything)
    scans: list[LaserScanRecord] = []
    odom_rows: list[tuple[float, float, float, float]] = []
    truepos: list[tuple[float, float, float, float]] = []
    for kind, value in sync.messages(messages):
        if kind == "scan":
            assert isinstance(value, LaserScanRecord)
            scans.append(value)
        elif kind == "odom":
            odom_rows.append(value)  # type: ignore[arg-type]
        else:
            truepos.append(value)  # type: ignore[arg-type]
    truth_array = np.array(truepos, dtype=np.float64).reshape(-1, 4) if truepos else None
    if truth_array is not None and scans:
        scans = _attach_truth(scans, truth_array)
    return CarmenLog(
        path=Path(path),
        scans=scans,
        odometry=np.array(odom_rows, dtype=np.float64).reshape(-1, 4),
        truepos=truth_array,
        params=parser.params,
        skipped=parser.skipped,
        interpolated_odometry=sync.interpolated,
    )


def _attach_truth(scans: list[LaserScanRecord], truepos: np.ndarray) -> list[LaserScanRecord]:
    stamps, poses = _truth_by_stamp(truepos)
    scan_stamps = np.array([s.stamp for s in scans])
    at_scans = interpolate_poses(stamps, poses, scan_stamps)
    if stamps.size >= 2:
        # Near an end, along the end segment: the end pose held (interpolate_poses) would be
        # off by the robot's speed times the gap.
        for end, (a, b) in (
            (scan_stamps < stamps[0], (0, 1)),
            (scan_stamps > stamps[-1], (-2, -1)),
        ):
            f = (scan_stamps[end] - stamps[a]) / (stamps[b] - stamps[a])
            step = poses[b] - poses[a]
            step[2] = wrap_angle(step[2])
            at_scans[end] = poses[a] + f[:, None] * step
            at_scans[end, 2] = wrap_angle(at_scans[end, 2])
    margin = TRUEPOS_EXTRAPOLATION_S if stamps.size >= 2 else 0.0  # one line: no direction
    inside = (scan_stamps >= stamps[0] - margin) & (scan_stamps <= stamps[-1] + margin)
    return [
        LaserScanRecord(
            stamp=s.stamp,
            ranges=s.ranges,
            odom=s.odom,
            laser=s.laser,
            truth=tuple(at_scans[i].tolist()) if inside[i] else None,
        )
        for i, s in enumerate(scans)
    ]


def _start_angle(start: float, increment: float) -> float:
    """A laser's first beam angle, wrapped so that the beams sweep from it into the circle:
    into ``[-pi, pi)`` when the angles grow (a start of -pi stays -pi), into ``(-pi, pi]``
    when they shrink (an upside-down laser starting at +pi stays at +pi)."""
    return float(wrap_angle(start)) if increment < 0 else -float(wrap_angle(-start))


def _truth_by_stamp(truepos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """TRUEPOS rows sorted by stamp, one per stamp: of lines with the same stamp the last in
    the file wins, with one warning when they disagree, since the true pose at that instant
    is then ambiguous."""
    order = np.argsort(truepos[:, 0], kind="stable")
    rows = truepos[order]
    last_of_stamp = np.append(rows[1:, 0] != rows[:-1, 0], True)
    kept = rows[last_of_stamp]
    # each dropped row against the kept row of its stamp
    group = np.cumsum(last_of_stamp[::-1])[::-1]
    kept_of_row = kept[kept.shape[0] - group]
    delta = rows[:, 1:4] - kept_of_row[:, 1:4]
    delta[:, 2] = wrap_angle(delta[:, 2])
    conflicting = int(np.count_nonzero(np.any(np.abs(delta) > 1e-9, axis=1)))
    if conflicting:
        warnings.warn(
            f"{conflicting} TRUEPOS line(s) share their stamp with a later TRUEPOS line that "
            "gives another pose; the last line in the file with each stamp is used as the "
            "ground truth",
            UserWarning,
            stacklevel=4,
        )
    return kept[:, 0], kept[:, 1:4]
