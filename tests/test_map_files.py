"""Map save -> reload round trip, read back with the test's own PGM/YAML parsing."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from _room import LASER, room_segments, scan
from fusion_slam import FusionSlam, OccupancyGrid, SlamConfig


def _read_pgm(path):
    raw = path.read_bytes()
    # header: magic, optional comments, width height, maxval, one whitespace, pixels
    lines = []
    pos = 0
    while len(lines) < 3:
        end = raw.index(b"\n", pos)
        line = raw[pos:end]
        pos = end + 1
        if not line.startswith(b"#"):
            lines.append(line)
    assert lines[0] == b"P5"
    w, h = (int(v) for v in lines[1].split())
    assert int(lines[2]) == 255
    return np.frombuffer(raw[pos:], dtype=np.uint8).reshape(h, w)


@pytest.fixture(scope="module")
def slam():
    segs = room_segments()
    s = FusionSlam(SlamConfig(particles=3, linear_update=0.2), LASER)
    for i, x in enumerate(np.linspace(1.0, 3.0, 12)):
        pose = (float(x), 0.8, 0.0)
        s.step(scan(segs, pose), pose, stamp=float(i))
    return s


def test_save_writes_map_server_files(slam, tmp_path):
    grid = slam.map()
    pgm, yml = grid.save(tmp_path / "out" / "map")
    assert pgm.name == "map.pgm" and yml.name == "map.yaml"
    meta = yaml.safe_load(yml.read_text())
    assert meta["image"] == "map.pgm"
    assert meta["resolution"] == pytest.approx(0.05)
    assert meta["origin"] == pytest.approx(list(grid.origin))
    assert meta["negate"] == 0
    assert 0 < meta["free_thresh"] < meta["occupied_thresh"] < 1
    img = _read_pgm(pgm)
    assert img.shape == grid.data.shape
    # Image row 0 is the top of the map (highest y): flip back and compare cell by cell.
    cells = img[::-1]
    np.testing.assert_array_equal(cells == 0, grid.data == 100)
    np.testing.assert_array_equal(cells == 254, grid.data == 0)
    np.testing.assert_array_equal(cells == 205, grid.data == -1)
    # map_server's trinary rule on these pixels gives back the same cells.
    p = (255.0 - img) / 255.0
    assert np.all((p > meta["occupied_thresh"]) == (img == 0))
    assert np.all((p < meta["free_thresh"]) == (img == 254))


def test_load_round_trip(slam, tmp_path):
    grid = slam.map()
    _, yml = grid.save(tmp_path / "m.pgm")
    back = OccupancyGrid.load(yml)
    np.testing.assert_array_equal(back.data, grid.data)
    assert back.resolution == grid.resolution
    assert back.origin == pytest.approx(grid.origin)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("image: m.pgm\nresolution: 0.05\nresolution: 0.1\norigin: [0, 0, 0]\n", "duplicate key"),
        ("image: [m.pgm\n", "not valid YAML"),
        ("- image\n- resolution\n", "must be a mapping"),
        ("image: null\nresolution: 0.05\norigin: [0, 0, 0]\n", "'image' must name"),
        ("image: .\nresolution: 0.05\norigin: [0, 0, 0]\n", "cannot read the map image"),
        ("image: m.pgm\nresolution: 0.05\norigin: 5\n", "'origin' must be"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: abc\n", "'negate' must"),
        ("image: m.pgm\nresolution: 1e400\norigin: [0, 0, 0]\n", "'resolution' must be finite"),
        ("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: [1]\n", "number"),
    ],
)
def test_load_refuses_a_bad_map_yaml(slam, tmp_path, text, message):
    slam.map().save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(text)
    with pytest.raises(ValueError, match=message):
        OccupancyGrid.load(tmp_path / "m.yaml")


def test_map_geometry_matches_the_room(slam):
    grid = slam.map()
    # The wall at y = 0.02 lies in the row whose centre is nearest; cells below it unknown.
    col, row = grid.world_to_cell(2.0, 0.02)
    assert grid.data[row, col] == 100
    col, row = grid.world_to_cell(2.0, 0.5)
    assert grid.data[row, col] == 0
    p = grid.probabilities()
    assert np.isnan(p[grid.data == -1]).all()
    assert (p[grid.data == 100] > slam.config.occ_threshold).all()


def test_empty_map_before_first_scan():
    s = FusionSlam(SlamConfig(particles=2), LASER)
    g = s.map()
    assert g.data.shape == (0, 0)
    with pytest.raises(ValueError, match="the map is empty"):
        g.save("unused")


def test_numpy_number_types_are_accepted():
    g = OccupancyGrid(np.zeros((2, 2), np.int8), np.float32(0.05), (np.float64(1.0), 0, 0))
    assert g.resolution == pytest.approx(0.05) and isinstance(g.resolution, float)
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid(np.zeros((2, 2), np.int8), True)


@pytest.mark.parametrize(
    ("pgm", "message"),
    [
        (b"", "truncated PGM header"),
        (b"P5\n10 10", "truncated PGM header"),
        (b"P5\n-2 -3 255\n", "width, height >= 1"),
        (b"P5\n2 2 0\n\x00\x00\x00\x00", "maxval in 1..255"),
        (b"P5\n2 x 255\n\x00\x00\x00\x00", "must be integers"),
        (b"P5\n2 2 255\n\x00", "truncated PGM"),
    ],
)
def test_load_refuses_a_bad_pgm(tmp_path, pgm, message):
    # An empty or cut header used to loop forever.
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    (tmp_path / "m.pgm").write_bytes(pgm)
    with pytest.raises(ValueError, match=message):
        OccupancyGrid.load(tmp_path / "m.yaml")
