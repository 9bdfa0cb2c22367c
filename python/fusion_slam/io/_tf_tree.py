"""The laser's mounting pose from a bag's tf tree: transforms composed in 3-D, then projected.

A 2-D filter needs the laser's pose on the robot as (x m, y m, yaw rad) and the direction its
beams sweep. Both come from the full 3-D transform ``base → laser``: composing only the yaws
would lose a roll or pitch of π, which is how ROS describes a laser mounted upside down (its
beams then sweep clockwise in the robot's frame). A scan plane tilted further than
:data:`MAX_TILT_DEG` from the robot's is refused: its ranges are not distances in the plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fusion_slam.geometry import wrap_angle

__all__ = ["MAX_TILT_DEG", "PlanarMount", "Rigid3", "mount_in_base"]

MAX_TILT_DEG = 5.0
"""The largest angle (degrees) between the laser's scan plane and the robot's that is taken as
planar. At 5° a range of 10 m lies 4 cm longer than its projection on the plane."""


@dataclass(frozen=True)
class Rigid3:
    """A 3-D rigid transform: ``p_parent = rotation @ p_child + translation`` (metres)."""

    rotation: np.ndarray
    translation: np.ndarray

    @staticmethod
    def from_ros(translation: Any, rotation: Any) -> Rigid3:
        """From a ``geometry_msgs/Transform``'s translation and (x, y, z, w) quaternion."""
        q = np.array([rotation.x, rotation.y, rotation.z, rotation.w], dtype=np.float64)
        norm = float(np.linalg.norm(q))
        if not (np.isfinite(norm) and norm > 0.0):
            raise ValueError(f"a transform's rotation quaternion {tuple(q.tolist())} is not usable")
        x, y, z, w = q / norm
        r = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        t = np.array([translation.x, translation.y, translation.z], dtype=np.float64)
        if not np.isfinite(t).all():
            raise ValueError(f"a transform's translation {tuple(t.tolist())} is not finite")
        return Rigid3(r, t)

    @staticmethod
    def identity() -> Rigid3:
        return Rigid3(np.eye(3), np.zeros(3))

    def compose(self, other: Rigid3) -> Rigid3:
        """``self ∘ other``: ``other`` expressed in ``self``'s parent frame."""
        return Rigid3(
            self.rotation @ other.rotation, self.rotation @ other.translation + self.translation
        )

    def inverse(self) -> Rigid3:
        rt = self.rotation.T
        return Rigid3(rt, -(rt @ self.translation))


@dataclass(frozen=True)
class PlanarMount:
    """The laser on the robot's plane.

    Attributes:
        offset: (x m, y m, yaw rad) of the laser in the robot's frame; for an upside-down
            laser, the yaw of its x axis.
        upside_down: the laser's z axis points down, so a beam at angle φ in the laser's
            frame points at ``yaw − φ`` in the robot's.
        description: the tf chain it came from.
    """

    offset: tuple[float, float, float]
    upside_down: bool
    description: str


def _root_of(frame: str, parents: dict[str, tuple[str, Rigid3]]) -> tuple[str, Rigid3]:
    """The root of ``frame``'s tree and ``frame``'s pose in it."""
    pose = Rigid3.identity()
    current = frame
    seen = {frame}
    while current in parents:
        parent, transform = parents[current]
        if parent in seen:
            raise ValueError(f"the tf tree has a cycle through frame {parent!r}")
        seen.add(parent)
        pose = transform.compose(pose)
        current = parent
    return current, pose


def mount_in_base(
    frame: str, base: str, parents: dict[str, tuple[str, Rigid3]]
) -> PlanarMount | None:
    """The pose of ``frame`` (the laser's) in ``base`` (the robot's), projected on the plane.

    ``parents`` maps each child frame to its parent and the child's pose in it. Returns
    ``None`` when the two frames are not in one tree.

    Raises:
        ValueError: the scan plane is tilted more than :data:`MAX_TILT_DEG` from the robot's,
            or the tree has a cycle.
    """
    laser_root, root_laser = _root_of(frame, parents)
    base_root, root_base = _root_of(base, parents)
    if laser_root != base_root:
        return None
    t = root_base.inverse().compose(root_laser)
    r = t.rotation
    tilt = math.degrees(math.acos(min(1.0, abs(float(r[2, 2])))))
    if tilt > MAX_TILT_DEG:
        raise ValueError(
            f"the laser frame {frame!r} is tilted {tilt:.1f}° out of the plane of the robot "
            f"frame {base!r} (at most {MAX_TILT_DEG:g}° counts as planar; a roll or pitch of "
            "180° is an upside-down laser and is fine): a 2-D filter needs a level scan; pass "
            "laser_offset= (--laser-offset X,Y,YAW) to use it as if level"
        )
    yaw = float(wrap_angle(math.atan2(r[1, 0], r[0, 0])))
    upside_down = bool(r[2, 2] < 0.0)
    offset = (float(t.translation[0]), float(t.translation[1]), yaw)
    return PlanarMount(offset, upside_down, f"tf {base} -> {frame}")
