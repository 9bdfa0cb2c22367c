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

from fusion_slam.io.carmen.flaser import (
    CARMEN_PRINTED_ANGLE_TOL,
    FLASER_RANGE_MAX,
    flaser_laser_spec,
    is_flaser_fan,
)
from fusion_slam.io.carmen.odometry import ODOMETRY_MODES, monotone_stamps
from fusion_slam.io.carmen.reader import (
    TRUEPOS_EXTRAPOLATION_S,
    CarmenLog,
    iter_carmen_scans,
    read_carmen,
)
from fusion_slam.io.carmen.writer import write_carmen_corrected

__all__ = [
    "CARMEN_PRINTED_ANGLE_TOL",
    "FLASER_RANGE_MAX",
    "TRUEPOS_EXTRAPOLATION_S",
    "ODOMETRY_MODES",
    "CarmenLog",
    "read_carmen",
    "iter_carmen_scans",
    "flaser_laser_spec",
    "is_flaser_fan",
    "monotone_stamps",
    "write_carmen_corrected",
]
