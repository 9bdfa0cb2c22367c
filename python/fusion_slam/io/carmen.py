"""CARMEN log files (``.clf``, plain, gzip or bzip2): read laser scans and odometry, write poses.

The CARMEN robot toolkit's text log format is one message per line, the message name first and
``ipc_timestamp ipc_hostname logger_timestamp`` last. The lines read here:

- ``FLASER n r_1 … r_n x y θ odom_x odom_y odom_θ ipc_timestamp hostname logger_timestamp``:
  the front laser. ``x y θ`` is the laser's pose, ``odom_*`` the robot's odometry pose; the
  record's ``odom`` is the latter.
- ``ROBOTLASER1 laser_type start_angle fov angular_resolution max_range accuracy
  remission_mode n r_1 … r_n n_rem rem_1 … rem_m laser_x laser_y laser_θ robot_x robot_y
  robot_θ tv rv forward_safety side_safety turn_axis ipc_timestamp hostname logger_timestamp``:
  a laser with its own geometry; the mounting offset is ``robot⁻¹ ⊕ laser``.
- ``ODOM x y θ tv rv accel ipc_timestamp …`` and ``TRUEPOS x y θ odom_x odom_y odom_θ
  ipc_timestamp …``.
- ``PARAM name value …``: all kept in :attr:`CarmenLog.params`; ``robot_frontlaser_offset``
  (forward, m), ``robot_frontlaser_side_offset`` (left, m) and
  ``robot_frontlaser_angular_offset`` (rad) set the FLASER mounting pose of the scans after it.

Every other message type (``RLASER``, ``RAWLASER*``, ``SYNC``, ``NMEA-*``, …) and ``#`` comments
are skipped; :attr:`CarmenLog.skipped` counts them by name.

Choices this reader makes (the format itself leaves them open):

**FLASER beam geometry.** FLASER carries no angles. ``n`` beams cover 180° starting at −90°:
an odd ``n`` (181, 361) includes both ends (increment ``π/(n−1)``, last beam at +90°); an even
``n`` (180, 360) is half-open (increment ``π/n``: 180 beams are −90°…+89° at 1°).

**No return.** FLASER carries no maximum range either. Its no-return codes are 81.83 and 81.91 m
(SICK error values) and, in the ACES log, exactly 50.0 m. The reader gives FLASER scans
``range_max = 50.0`` m (:data:`FLASER_RANGE_MAX`, overridable): since a return is a range
strictly below ``range_max``, all three codes become no-return while every genuine reading of
an indoor SICK LMS (below 50 m) stays a return. ``range_min`` is 0, so a zero reading is no
return too. ROBOTLASER1 uses its own ``max_range`` field as ``range_max``.

**Out-of-order timestamps.** In ``intel.clf`` 631 FLASER lines carry an ipc timestamp earlier
than the line before (by up to 0.9 s; the logger timestamps are the same jitter shifted by a
constant). The poses are smooth in *file* order (509 m of odometry) and zig-zag in timestamp
order (661 m): the lines are in the order they were measured and only the stamps are
jittered. So the reader keeps file order and keeps every stamp exactly as written (the
relations files refer to scans by these stamps, and corrected logs must echo them).
:attr:`CarmenLog.out_of_order_scans` counts them, and :func:`monotone_stamps` gives a
non-decreasing copy (running maximum) for consumers that need time to move forward.

**Odometry at the scan's time.** A FLASER line's ``odom_*`` triple is the last ODOM reading
the laser process had received, not the odometry at the scan's own stamp: in ``aces.clf`` it
is 0.05–0.18 s old (10th–90th percentile) with ODOM at ~5.5 Hz, several centimetres of travel.
With ``odometry="interpolate"`` the reader gives a scan the odometry interpolated at its stamp
between that ODOM reading and the next one in the file (x, y linearly, θ wrapped), when the
logged triple is that ODOM reading (within 1e-5) and the scan's stamp lies between the two
readings' stamps; otherwise (no ODOM lines, a robot pose the logger had already corrected) the
logged triple is kept. Interpolating by stamp needs clocks that can be trusted: in
``intel.clf``, whose scan and ODOM stamps both jump backwards, it makes the odometry worse
(the mean error of the raw odometry on the relations under 5 s grows from 0.0220 to 0.0238 m,
while on ``aces.clf`` it falls from 0.0373 to 0.0341 m and the median from 0.050 to 0.027 m).
So the default, ``odometry="auto"``, interpolates only a log whose scan and ODOM stamps never
decrease (:func:`iter_carmen_scans`, which cannot look ahead, stops interpolating at the first
decrease). :attr:`CarmenLog.interpolated_odometry` counts the scans changed;
``odometry="as_logged"`` keeps every triple as written.

**Malformed lines** (too few numbers, non-numbers, a non-finite pose or stamp) raise
:class:`ValueError` naming the file and line. With ``on_error="skip"`` they are skipped instead,
counted in ``skipped["malformed"]`` and reported with one :class:`UserWarning`. A malformed
*last* line with no newline after it is a log cut short mid-write (a logger killed): whatever
``on_error`` says, it is skipped with a :class:`UserWarning` and counted in
``skipped["truncated"]``, and the lines before it are kept, as for a cut-short compressed
stream.

The Intel Research Lab and ACES logs this was checked on come from the Freiburg SLAM evaluation
pages (originally the Radish repository), CC-BY 3.0.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from fusion_slam._compressed import DamagedFileError, numbered_lines, open_text
from fusion_slam.geometry import interpolate_poses, relative, wrap_angle
from fusion_slam.io.records import LaserScanRecord
from fusion_slam.laser import LaserSpec

__all__ = [
    "FLASER_RANGE_MAX",
    "TRUEPOS_EXTRAPOLATION_S",
    "ODOMETRY_MODES",
    "CarmenLog",
    "read_carmen",
    "iter_carmen_scans",
    "flaser_laser_spec",
    "monotone_stamps",
    "write_carmen_corrected",
]

FLASER_RANGE_MAX = 50.0
"""Default ``range_max`` (metres) of FLASER scans: readings at or above it are no-return."""

TRUEPOS_EXTRAPOLATION_S = 0.1
"""Seconds a scan may lie before the first or after the last ``TRUEPOS`` line and still get a
true pose, extrapolated along the first or last TRUEPOS segment (see :func:`read_carmen`)."""

OnError = Literal["raise", "skip"]
OdometryMode = Literal["auto", "interpolate", "as_logged"]
ODOMETRY_MODES: tuple[str, ...] = get_args(OdometryMode)
"""The values of ``odometry=`` in :func:`read_carmen` and :func:`iter_carmen_scans`."""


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


def flaser_laser_spec(
    count: int,
    *,
    range_max: float = FLASER_RANGE_MAX,
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> LaserSpec:
    """The beam geometry of a FLASER scan with ``count`` beams over 180° (see module docs).

    Odd ``count``: −90°…+90° inclusive; even ``count``: −90° up to one increment short of +90°.
    """
    if count < 1:
        raise ValueError(f"FLASER scan needs at least one beam, got {count}")
    if count == 1:
        increment = math.pi
    elif count % 2 == 1:
        increment = math.pi / (count - 1)
    else:
        increment = math.pi / count
    return LaserSpec(
        angle_min=-math.pi / 2.0,
        angle_increment=increment,
        count=count,
        range_min=0.0,
        range_max=range_max,
        offset=offset,
    )


def monotone_stamps(stamps: ArrayLike) -> np.ndarray:
    """A non-decreasing copy of ``stamps`` (seconds): each one raised to the running maximum.

    Causal (it can be applied while streaming) and the identity on an ordered log.
    """
    arr = np.asarray(stamps, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"stamps must be one-dimensional, got shape {arr.shape}")
    return np.maximum.accumulate(arr) if arr.size else arr.copy()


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
                    continue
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
                            f"{self.path}:{lineno}: malformed {name} line: {exc}"
                        ) from None
                    self._count("malformed")
                    continue
                if message is not None:
                    yield message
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
            spec = flaser_laser_spec(
                count, range_max=self.flaser_range_max, offset=(fwd, side, yaw)
            )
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
    sync = _OdometrySync(odometry)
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
    sync = _OdometrySync(odometry)
    messages: Iterator[tuple[str, object]] = parser.messages()
    if odometry == "auto":
        everything = list(messages)
        sync.mode = "interpolate" if _stamps_never_decrease(everything) else "as_logged"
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


class _OdometrySync:
    """Gives scans the odometry at their own stamp (module docs, "Odometry at the scan's time").

    Scans wait until the next ODOM line; a scan whose logged odometry is the last ODOM reading
    and whose stamp lies between it and the next one gets the interpolated pose.
    """

    def __init__(self, mode: OdometryMode) -> None:
        if mode not in ODOMETRY_MODES:
            raise ValueError(f"odometry must be one of {', '.join(ODOMETRY_MODES)}, got {mode!r}")
        self.mode = mode
        self.interpolated = 0

    def messages(self, messages: Iterator[tuple[str, object]]) -> Iterator[tuple[str, object]]:
        """The messages with scans' odometry resynchronised; "auto" here (streaming) stops
        interpolating at the first stamp that decreases."""
        if self.mode == "as_logged":
            yield from messages
            return
        last: tuple[float, float, float, float] | None = None
        waiting: list[LaserScanRecord] = []
        clocks = _MonotoneClocks()
        for kind, value in messages:
            if self.mode == "auto" and not clocks.still_monotone(kind, value):
                self.mode = "as_logged"
            if kind == "odom":
                row: tuple[float, float, float, float] = value  # type: ignore[assignment]
                for scan in waiting:
                    yield ("scan", self._at_stamp(scan, last, row))
                waiting.clear()
                last = row
                yield (kind, value)
            elif kind == "scan" and last is not None and self.mode != "as_logged":
                waiting.append(value)  # type: ignore[arg-type]
            else:
                yield (kind, value)
        for scan in waiting:
            yield ("scan", scan)

    def _at_stamp(
        self,
        scan: LaserScanRecord,
        before: tuple[float, float, float, float] | None,
        after: tuple[float, float, float, float],
    ) -> LaserScanRecord:
        if before is None or self.mode == "as_logged":
            return scan
        t0, t1, t = before[0], after[0], scan.stamp
        logged_is_before = all(
            abs(a - b) <= 1e-5 for a, b in zip(scan.odom, before[1:], strict=True)
        )
        if not (logged_is_before and t1 > t0 and t0 <= t <= t1):
            return scan
        f = (t - t0) / (t1 - t0)
        theta = wrap_angle(before[3] + f * wrap_angle(after[3] - before[3]))
        pose = (
            before[1] + f * (after[1] - before[1]),
            before[2] + f * (after[2] - before[2]),
            float(theta),
        )
        self.interpolated += 1
        return dataclasses.replace(scan, odom=pose)


class _MonotoneClocks:
    """Tracks whether the scan stamps and the ODOM stamps have each never decreased."""

    def __init__(self) -> None:
        self.last_scan = -math.inf
        self.last_odom = -math.inf
        self.monotone = True

    def still_monotone(self, kind: str, value: object) -> bool:
        if kind == "scan":
            stamp = value.stamp  # type: ignore[attr-defined]
            self.monotone &= stamp >= self.last_scan
            self.last_scan = stamp
        elif kind == "odom":
            stamp = value[0]  # type: ignore[index]
            self.monotone &= stamp >= self.last_odom
            self.last_odom = stamp
        return self.monotone


def _stamps_never_decrease(messages: list[tuple[str, object]]) -> bool:
    clocks = _MonotoneClocks()
    return all(clocks.still_monotone(kind, value) for kind, value in messages)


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


def write_carmen_corrected(
    path: str | os.PathLike[str],
    stamps: ArrayLike,
    poses: ArrayLike,
    scans: Sequence[LaserScanRecord] | Sequence[np.ndarray],
    *,
    hostname: str = "fusion_slam",
    laser_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> None:
    """Write a CARMEN log of corrected poses: one FLASER line per scan.

    Each line carries the scan's ranges, the estimated robot pose in *both* pose triples and
    the original ipc timestamp — what the Freiburg SLAM evaluation tools read. Non-finite
    ranges are written as 0.0 (a no-return for any CARMEN reader). A non-zero
    ``laser_offset`` (the laser's pose on the robot: forward m, left m, yaw rad) is written
    as the three ``PARAM robot_frontlaser_*`` lines first, so that reading the file back
    gives the scans their mounting again.

    Args:
        path: output file (plain text).
        stamps: ipc timestamps, seconds, shape (n,); written with microsecond precision.
        poses: estimated robot poses, shape (n, 3): x m, y m, theta rad (wrapped on output).
        scans: n scan records (their ``ranges`` are written) or n range arrays, metres.
        hostname: the hostname field.
        laser_offset: the laser's mounting pose on the robot.
    """
    stamps_arr = np.asarray(stamps, dtype=np.float64)
    poses_arr = np.asarray(poses, dtype=np.float64)
    if stamps_arr.ndim != 1:
        raise ValueError(f"stamps must have shape (n,), got {stamps_arr.shape}")
    n = stamps_arr.size
    if poses_arr.shape != (n, 3):
        raise ValueError(
            f"poses must have shape ({n}, 3) to match the stamps, got {poses_arr.shape}"
        )
    if len(scans) != n:
        raise ValueError(f"need one scan per stamp: {n} stamps, {len(scans)} scans")
    if not np.all(np.isfinite(poses_arr)) or not np.all(np.isfinite(stamps_arr)):
        raise ValueError("poses and stamps must be finite")
    if not hostname or any(c.isspace() for c in hostname):
        raise ValueError(f"hostname must be one non-empty word, got {hostname!r}")
    offset = tuple(float(v) for v in laser_offset)
    if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
        raise ValueError(f"laser_offset must be 3 finite numbers, got {laser_offset!r}")
    all_ranges = [
        np.asarray(scan.ranges if isinstance(scan, LaserScanRecord) else scan, dtype=np.float64)
        for scan in scans
    ]
    for i, ranges in enumerate(all_ranges):
        if ranges.ndim != 1 or ranges.size == 0:
            raise ValueError(f"scan {i}: ranges must be 1-D and non-empty, got {ranges.shape}")
        if ranges.size != all_ranges[0].size:
            raise ValueError(
                f"scan {i} has {ranges.size} ranges and scan 0 {all_ranges[0].size}: one laser "
                "gives one beam count"
            )
    start = stamps_arr[0] if n else 0.0
    with open(path, "w", encoding="utf-8") as out:
        out.write("# corrected poses written by fusion_slam\n")
        out.write(
            "# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta "
            "ipc_timestamp ipc_hostname logger_timestamp\n"
        )
        if any(offset):
            names = ("offset", "side_offset", "angular_offset")
            for name, value in zip(names, offset, strict=True):
                out.write(f"PARAM robot_frontlaser_{name} {value!r} {hostname} 0.0\n")
        for i in range(n):
            ranges = all_ranges[i]
            ranges = np.where(np.isfinite(ranges), ranges, 0.0)
            x, y = poses_arr[i, 0], poses_arr[i, 1]
            theta = float(wrap_angle(poses_arr[i, 2]))
            pose = f"{x:.6f} {y:.6f} {theta:.6f}"
            range_text = " ".join(f"{r:.3f}" for r in ranges.tolist())
            out.write(
                f"FLASER {ranges.size} {range_text} {pose} {pose} "
                f"{stamps_arr[i]:.6f} {hostname} {stamps_arr[i] - start:.6f}\n"
            )
