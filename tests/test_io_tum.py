"""TUM trajectory files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fusion_slam.io.tum import read_tum, write_tum


def test_round_trip(tmp_path: Path) -> None:
    stamps = 976052857.337284 + np.arange(5) * 0.1
    poses = np.array(
        [[0, 0, 0], [1.5, -2, math.pi / 2], [3, 1, -3.0], [-1, 0.25, 3.1], [2, 2, -math.pi / 4]]
    )
    path = tmp_path / "traj.tum"
    write_tum(path, stamps, poses)
    read_stamps, read_poses = read_tum(path)
    np.testing.assert_allclose(read_stamps, stamps, rtol=0, atol=1e-6)
    np.testing.assert_allclose(read_poses, poses, atol=1e-8)
    first = path.read_text().splitlines()[1].split()
    assert len(first) == 8 and float(first[3]) == 0.0


def test_quaternion_convention(tmp_path: Path) -> None:
    path = tmp_path / "q.tum"
    write_tum(path, [1.0], [[0.0, 0.0, math.pi / 2]])
    _, _, _, _, qx, qy, qz, qw = map(float, path.read_text().splitlines()[1].split())
    assert (qx, qy) == (0.0, 0.0)
    assert qz == pytest.approx(math.sqrt(0.5)) and qw == pytest.approx(math.sqrt(0.5))


def test_reads_evo_style_3d_and_rejects_tilt_when_asked(tmp_path: Path) -> None:
    path = tmp_path / "tilted.tum"
    half = 0.3 / 2  # 0.3 rad yaw, unnormalised quaternion scaled by 2
    path.write_text(f"# evo\n0.5 1 2 0.0 0 0 {2 * math.sin(half)} {2 * math.cos(half)}\n")
    stamps, poses = read_tum(path)
    assert stamps.tolist() == [0.5]
    assert poses.tolist()[0] == pytest.approx([1, 2, 0.3])
    tilt = tmp_path / "tilt.tum"
    tilt.write_text(f"0 0 0 0 {math.sin(0.1)} 0 0 {math.cos(0.1)}\n")
    with pytest.raises(ValueError, match="not planar"):
        read_tum(tilt, max_out_of_plane=0.01)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1 2 3\n", "needs 8 numbers"),
        ("1 2 3 4 a 0 0 1\n", "non-number"),
        ("1 0 0 0 0 0 0 0\n", "zero norm"),
    ],
)
def test_bad_lines(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.tum"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_tum(path)


def test_write_checks_shapes(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="poses must have shape"):
        write_tum(tmp_path / "x.tum", [1.0, 2.0], np.zeros((3, 3)))


def test_huge_quaternion_components_do_not_overflow(tmp_path: Path) -> None:
    # qz = qw (a quarter turn) written with 1e300-sized components: the norm must not
    # overflow to inf and the yaw to 0.
    path = tmp_path / "big.tum"
    path.write_text("0 0 0 0 0 0 1e300 1e300\n1 0 0 0 0 0 -3e307 -3e307\n")
    with np.errstate(all="raise"):
        _, poses = read_tum(path)
    np.testing.assert_allclose(poses[:, 2], [math.pi / 2, math.pi / 2], atol=1e-12)
