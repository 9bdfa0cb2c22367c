"""Occupancy grids: ROS occupancy values, probabilities, and ROS map_server files."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["OccupancyGrid"]

# map_saver's pixel values: occupied black, free white, unknown grey.
_PGM_OCCUPIED = 0
_PGM_FREE = 254
_PGM_UNKNOWN = 205


class OccupancyGrid:
    """A 2D occupancy grid in ROS conventions.

    Attributes:
        data: int8 array of shape (height, width), row 0 at the lowest y; -1 unknown,
            0 free … 100 occupied (the filter's maps use 0 and 100 only, like slam_gmapping).
        resolution: cell size, metres.
        origin: (x metres, y metres, yaw radians) of the corner of cell (0, 0), as in ROS.
    """

    def __init__(
        self,
        data: np.ndarray,
        resolution: float,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
        probabilities: np.ndarray | None = None,
    ) -> None:
        arr = np.asarray(data)
        if arr.ndim != 2:
            raise ValueError(
                f"OccupancyGrid data must be 2-D (height, width), got shape {arr.shape}"
            )
        if arr.dtype.kind not in "iu":
            raise TypeError(f"OccupancyGrid data must be integers (ROS values), got {arr.dtype}")
        if arr.size and (arr.min() < -1 or arr.max() > 100):
            raise ValueError("OccupancyGrid data must hold -1 (unknown) or 0..100")
        if not (
            isinstance(resolution, (int, float, np.integer, np.floating))
            and not isinstance(resolution, bool)
            and math.isfinite(resolution)
            and resolution > 0
        ):
            raise ValueError(f"OccupancyGrid resolution must be > 0 metres, got {resolution!r}")
        if len(origin) != 3 or not all(math.isfinite(float(v)) for v in origin):
            raise ValueError(f"OccupancyGrid origin must be finite (x, y, yaw), got {origin!r}")
        self.data: np.ndarray = arr.astype(np.int8, copy=False)
        self.resolution: float = float(resolution)
        self.origin: tuple[float, float, float] = tuple(float(v) for v in origin)  # type: ignore[assignment]
        if probabilities is not None:
            probabilities = np.asarray(probabilities, dtype=np.float32)
            if probabilities.shape != self.data.shape:
                raise ValueError("probabilities must have the shape of data")
        self._probabilities = probabilities

    @property
    def width(self) -> int:
        """Cells along x."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Cells along y."""
        return int(self.data.shape[0])

    def probabilities(self) -> np.ndarray:
        """Occupancy probability per cell, float32 (height, width), NaN where unknown.

        For a filter's map this is hits/visits of each cell; for a grid read from a file it is
        data / 100.
        """
        if self._probabilities is not None:
            return self._probabilities.copy()
        p = self.data.astype(np.float32) / 100.0
        p[self.data < 0] = np.nan
        return p

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """World x and y (metres) of the cell centres, each of shape (height, width)."""
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        i = (np.arange(self.width) + 0.5) * self.resolution
        j = (np.arange(self.height) + 0.5) * self.resolution
        u, v = np.meshgrid(i, j)
        return ox + c * u - s * v, oy + s * u + c * v

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """(column, row) of the cell holding a world point (metres); may be out of bounds."""
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = x - ox, y - oy
        u, v = c * dx + s * dy, -s * dx + c * dy
        return int(math.floor(u / self.resolution)), int(math.floor(v / self.resolution))

    def pixels(self) -> np.ndarray:
        """The map as map_saver draws it: uint8, (height, width), row 0 at the lowest y;
        occupied (≥ 65) black, free (≤ 19) near-white 254, the rest grey 205."""
        img = np.full(self.data.shape, _PGM_UNKNOWN, dtype=np.uint8)
        img[(self.data >= 0) & (self.data <= 19)] = _PGM_FREE
        img[self.data >= 65] = _PGM_OCCUPIED
        return img

    def save(self, path: str | os.PathLike[str]) -> tuple[Path, Path]:
        """Writes ROS map_server files ``path.pgm`` and ``path.yaml`` (a ``.pgm``/``.yaml``
        suffix on ``path`` is dropped). Pixels: occupied 0, free 254, unknown 205, top row = the
        highest y, as map_saver writes them. Returns the two paths. Raises ``ValueError`` for
        an empty map."""
        if self.data.size == 0:
            raise ValueError(
                "the map is empty (no scan had a return): map_server cannot load a 0 x 0 image"
            )
        base = Path(path)
        if base.suffix in (".pgm", ".yaml", ".yml"):
            base = base.with_suffix("")
        base.parent.mkdir(parents=True, exist_ok=True)
        pgm = base.with_name(base.name + ".pgm")
        yaml_path = base.with_name(base.name + ".yaml")
        img = self.pixels()[::-1]  # image rows go from the top (highest y) down
        with open(pgm, "wb") as f:
            f.write(
                f"P5\n# fusion-slam map, {self.resolution} m/cell\n"
                f"{self.width} {self.height}\n255\n".encode()
            )
            f.write(np.ascontiguousarray(img).tobytes())
        ox, oy, yaw = self.origin
        yaml_path.write_text(
            f"image: {pgm.name}\n"
            f"resolution: {self.resolution!r}\n"
            f"origin: [{ox!r}, {oy!r}, {yaw!r}]\n"
            "negate: 0\n"
            "occupied_thresh: 0.65\n"
            "free_thresh: 0.196\n"
        )
        return pgm, yaml_path

    @classmethod
    def load(cls, yaml_path: str | os.PathLike[str]) -> OccupancyGrid:
        """Reads a ROS map_server YAML + PGM pair (trinary interpretation, as map_server's
        default mode): occupied 100, free 0, unknown -1."""
        import yaml

        from fusion_slam.yaml_numbers import load_yaml

        yaml_path = Path(yaml_path)
        try:
            meta = load_yaml(yaml_path.read_text())
        except UnicodeDecodeError:
            raise ValueError(
                f"{yaml_path}: not a map_server YAML (binary content); give the map's .yaml, "
                "which names its .pgm image"
            ) from None
        except yaml.YAMLError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "syntax error"
            raise ValueError(f"{yaml_path}: not valid YAML ({first})") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{yaml_path}: a map YAML must be a mapping (image, resolution, …)")
        for key in ("image", "resolution", "origin"):
            if key not in meta:
                raise ValueError(f"{yaml_path}: map YAML lacks {key!r}")
        if not isinstance(meta["image"], str) or not meta["image"]:
            raise ValueError(f"{yaml_path}: 'image' must name the PGM file, got {meta['image']!r}")

        def number(key: str, default: float | None = None) -> float:
            value = meta.get(key, default)
            try:
                out = float(value)  # type: ignore[arg-type]
            except (TypeError, ValueError, OverflowError):
                raise ValueError(f"{yaml_path}: {key!r} must be a number, got {value!r}") from None
            if not math.isfinite(out):
                raise ValueError(f"{yaml_path}: {key!r} must be finite, got {value!r}")
            return out

        origin_value = meta["origin"]
        if not isinstance(origin_value, list) or len(origin_value) != 3:
            raise ValueError(
                f"{yaml_path}: 'origin' must be [x m, y m, yaw rad], got {origin_value!r}"
            )
        meta["origin_x"], meta["origin_y"], meta["origin_yaw"] = origin_value
        origin = (number("origin_x"), number("origin_y"), number("origin_yaw"))
        resolution = number("resolution")
        negate = number("negate", 0)
        occ_t = number("occupied_thresh", 0.65)
        free_t = number("free_thresh", 0.196)
        img = _read_pgm(yaml_path.parent / meta["image"])
        p = img.astype(np.float64) / 255.0 if negate else (255.0 - img) / 255.0
        data = np.full(img.shape, -1, dtype=np.int8)
        data[p > occ_t] = 100
        data[p < free_t] = 0
        return cls(data[::-1].copy(), resolution, origin)

    def __repr__(self) -> str:
        return (
            f"OccupancyGrid({self.width}x{self.height} cells, {self.resolution} m, "
            f"origin={self.origin})"
        )


def _read_pgm(path: Path) -> np.ndarray:
    try:
        raw = path.read_bytes()
    except (IsADirectoryError, PermissionError) as exc:
        raise ValueError(f"cannot read the map image {path}: {exc.strerror or exc}") from None
    tokens: list[bytes] = []
    i = 0
    while len(tokens) < 4:
        while raw[i : i + 1].isspace():
            i += 1
        if i >= len(raw):
            raise ValueError(f"{path}: truncated PGM header ({len(raw)} bytes)")
        if raw[i : i + 1] == b"#":
            while raw[i : i + 1] not in (b"\n", b""):
                i += 1
            continue
        j = i
        while j < len(raw) and not raw[j : j + 1].isspace():
            j += 1
        tokens.append(raw[i:j])
        i = j
    if tokens[0] != b"P5":
        raise ValueError(f"{path}: not a binary PGM (P5)")
    try:
        w, h, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise ValueError(
            f"{path}: the PGM header's width, height and maxval must be integers"
        ) from None
    if w < 1 or h < 1 or not 1 <= maxval <= 255:
        raise ValueError(
            f"{path}: need width, height >= 1 and an 8-bit maxval in 1..255, got {w} x {h}, "
            f"maxval {maxval}"
        )
    pixels = np.frombuffer(raw[i + 1 : i + 1 + w * h], dtype=np.uint8)
    if pixels.size != w * h:
        raise ValueError(f"{path}: truncated PGM")
    return pixels.reshape(h, w)
