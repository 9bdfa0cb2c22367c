"""Generates the designed worlds `office_loop`, `long_corridor`, `office_ring` and
`twin_rooms` and checks the exploration routes of all built-in worlds (clearance of every
route segment from every surface).

Run from the repository root: `python crates/sim2d/tools/make_worlds.py [--check-only]`.
Writes crates/sim2d/worlds/{office_loop,long_corridor,office_ring,twin_rooms}.json and
adds/updates the `route`
of the TurtleBot3 worlds (their other keys are left as copied from the shared files).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
WALL = 0.15  # wall thickness, metres
ROBOT_RADIUS = 0.105  # TurtleBot3 Burger footprint radius, metres
MIN_CLEARANCE = 0.25  # required distance from a route segment to any surface, metres


def box(name: str, x0: float, y0: float, x1: float, y1: float) -> dict:
    """An axis-aligned solid rectangle."""
    x0, x1 = sorted((x0, x1))
    y0, y1 = sorted((y0, y1))
    pts = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    return {"kind": "polygon", "name": name, "points": [[round(v, 4) for v in p] for p in pts]}


def wall(name: str, a: tuple[float, float], b: tuple[float, float], doors=()) -> list[dict]:
    """A straight axis-aligned wall of thickness WALL centred on a→b, with door gaps.

    `doors` are (centre offset from a along the wall, width) in metres.
    """
    (ax, ay), (bx, by) = a, b
    horizontal = ay == by
    length = abs(bx - ax) if horizontal else abs(by - ay)
    sign = 1.0 if (bx - ax if horizontal else by - ay) >= 0 else -1.0
    cuts = sorted((c - w / 2, c + w / 2) for c, w in doors)
    pieces, start = [], -WALL / 2
    for lo, hi in cuts:
        pieces.append((start, lo))
        start = hi
    pieces.append((start, length + WALL / 2))
    out = []
    h = WALL / 2
    for i, (s0, s1) in enumerate(pieces):
        if s1 - s0 < 1e-6:
            continue
        if horizontal:
            out.append(box(f"{name}_{i}", ax + sign * s0, ay - h, ax + sign * s1, ay + h))
        else:
            out.append(box(f"{name}_{i}", ax - h, ay + sign * s0, ax + h, ay + sign * s1))
    return out


def office_loop() -> dict:
    """36 m x 24 m office floor: a ring corridor (2 m wide) around two rows of offices, with
    offices along the outside too; about 88 m around the ring."""
    shapes: list[dict] = []
    W, H = 36.0, 24.0
    # Outer walls.
    shapes += wall("outer_s", (0, 0), (W, 0))
    shapes += wall("outer_n", (0, H), (W, H))
    shapes += wall("outer_w", (0, 0), (0, H))
    shapes += wall("outer_e", (W, 0), (W, H))
    # Ring corridor: outside walls at y=3, y=21, x=3, x=33; inside walls at y=5, y=19, x=5, x=31.
    # South strip offices (y 0..3), doors onto the south corridor.
    shapes += wall(
        "corr_s_out", (3, 3), (33, 3), doors=[(3.0, 0.9), (11.0, 0.9), (19.0, 0.9), (27.0, 0.9)]
    )
    shapes += wall("corr_n_out", (3, 21), (33, 21), doors=[(5.0, 0.9), (13.0, 0.9), (21.0, 0.9)])
    shapes += wall("corr_w_out", (3, 3), (3, 21), doors=[(9.0, 0.9)])
    shapes += wall("corr_e_out", (33, 3), (33, 21), doors=[(5.0, 0.9), (13.0, 0.9)])
    for i, x in enumerate([9.0, 15.0, 21.0, 27.0]):
        shapes += wall(f"s_office_{i}", (x, 0), (x, 3))
    for i, x in enumerate([11.0, 19.0, 27.0]):
        shapes += wall(f"n_office_{i}", (x, 21), (x, H))
    shapes += wall("w_office", (0, 12), (3, 12))
    shapes += wall("e_office", (33, 12), (W, 12))
    # Central block x 5..31, y 5..19: two rows of offices split at y = 12, doors onto the ring.
    shapes += wall(
        "core_s", (5, 5), (31, 5), doors=[(2.5, 0.9), (8.0, 0.9), (14.5, 0.9), (21.0, 0.9)]
    )
    shapes += wall(
        "core_n", (5, 19), (31, 19), doors=[(3.0, 0.9), (9.5, 0.9), (16.0, 0.9), (23.0, 0.9)]
    )
    shapes += wall("core_w", (5, 5), (5, 19), doors=[(10.5, 0.9)])
    shapes += wall("core_e", (31, 5), (31, 19), doors=[(3.5, 0.9)])
    shapes += wall("core_mid", (5, 12), (31, 12), doors=[(13.0, 1.2)])
    for i, x in enumerate([10.5, 16.5, 22.0, 27.0]):
        shapes += wall(f"core_s_div_{i}", (x, 5), (x, 12))
    for i, x in enumerate([11.0, 17.5, 24.5]):
        shapes += wall(f"core_n_div_{i}", (x, 12), (x, 19))
    # Furniture: desks (boxes) and a few pillars/bins (circles) in the rooms.
    desks = [
        (6.0, 0.6, 7.5, 1.4),
        (12.5, 1.6, 13.8, 2.4),
        (23.0, 0.6, 24.6, 1.3),
        (29.5, 1.5, 31.0, 2.5),
        (6.5, 22.4, 8.0, 23.4),
        (15.0, 22.6, 16.6, 23.4),
        (29.0, 22.3, 30.5, 23.3),
        (7.0, 6.0, 8.5, 7.0),
        (13.0, 9.5, 14.2, 11.2),
        (24.0, 6.2, 25.5, 7.0),
        (28.5, 9.8, 30.0, 11.0),
        (7.0, 16.5, 9.0, 17.5),
        (13.5, 13.2, 15.0, 14.0),
        (22.5, 16.8, 24.0, 18.0),
        (27.0, 13.0, 29.5, 14.2),
        (0.6, 5.0, 1.6, 6.5),
        (34.3, 17.0, 35.4, 18.8),
    ]
    for i, (x0, y0, x1, y1) in enumerate(desks):
        shapes.append(box(f"desk_{i}", x0, y0, x1, y1))
    for i, (cx, cy, r) in enumerate(
        [
            (18.0, 8.5, 0.25),
            (19.0, 15.5, 0.3),
            (34.5, 7.5, 0.2),
            (1.5, 19.0, 0.25),
            (25.0, 9.5, 0.2),
        ]
    ):
        shapes.append({"kind": "circle", "name": f"pillar_{i}", "center": [cx, cy], "radius": r})
    route = [
        # Along the south corridor, the long way round the ring (counter-clockwise).
        [22.0, 4.0],
        # Peek into a south office through its door at x = 22.
        [22.0, 1.8],
        [22.0, 4.0],
        [32.0, 4.0],
        [32.0, 12.0],
        [32.0, 20.0],
        [18.0, 20.0],
        [4.0, 20.0],
        [4.0, 12.0],
        # Loop closed at the start; continue to re-observe the first corridor stretch.
        [4.0, 4.0],
        [10.0, 4.0],
        # Through the door at x = 19.5 into a south core office, through the inner door at
        # x = 18 into the north one and out of its door at x = 21.
        [19.5, 4.0],
        [19.5, 10.5],
        [18.0, 11.0],
        [18.0, 13.0],
        [21.0, 13.5],
        [21.0, 20.0],
        [14.0, 20.0],
    ]
    return {
        "name": "office_loop",
        "source": "designed for fusion-slam (crates/sim2d/tools/make_worlds.py); public domain",
        "units": "metres; walls 0.15 m thick; doors 0.9 m wide",
        "spawn": [4.0, 4.0, 0.0],
        "shapes": shapes,
        "route": route,
    }


def long_corridor() -> dict:
    """A 40 m x 2 m corridor with plain walls between two furnished 6 m x 6 m rooms."""
    shapes: list[dict] = []
    # Room A: x -6..0, y -3..3; corridor x 0..40, y -1..1; room B: x 40..46, y -3..3.
    shapes += wall("a_w", (-6, -3), (-6, 3))
    shapes += wall("a_s", (-6, -3), (0, -3))
    shapes += wall("a_n", (-6, 3), (0, 3))
    shapes += wall("a_e_s", (0, -3), (0, -1))
    shapes += wall("a_e_n", (0, 1), (0, 3))
    shapes += wall("corr_s", (0, -1), (40, -1))
    shapes += wall("corr_n", (0, 1), (40, 1))
    shapes += wall("b_w_s", (40, -3), (40, -1))
    shapes += wall("b_w_n", (40, 1), (40, 3))
    shapes += wall("b_s", (40, -3), (46, -3))
    shapes += wall("b_n", (40, 3), (46, 3))
    shapes += wall("b_e", (46, -3), (46, 3))
    shapes.append(box("a_table", -4.5, 0.8, -3.0, 1.8))
    shapes.append(box("a_shelf", -5.8, -2.8, -5.2, -1.2))
    shapes.append({"kind": "circle", "name": "a_bin", "center": [-1.5, -2.0], "radius": 0.25})
    shapes.append(box("b_block", 42.0, -1.0, 44.0, 1.0))
    shapes.append({"kind": "circle", "name": "b_pillar", "center": [45.4, 2.5], "radius": 0.15})
    shapes.append(box("b_cabinet", 44.6, -2.8, 45.8, -2.2))
    route = [
        [-2.0, 0.0],
        [-2.0, -1.8],
        [-4.5, -1.5],
        [-4.5, -0.3],
        [-2.0, 0.0],
        [20.0, 0.0],
        [41.0, 0.0],
        # Loop around the block in room B.
        [41.0, -2.0],
        [45.0, -1.8],
        [45.0, 1.8],
        [41.0, 2.0],
        [41.0, 0.0],
        [20.0, 0.0],
        [-2.0, 0.0],
        [-2.0, 2.2],
        [-5.0, 2.2],
        [-5.0, 0.0],
        [-2.0, 0.0],
    ]
    return {
        "name": "long_corridor",
        "source": "designed for fusion-slam (crates/sim2d/tools/make_worlds.py); public domain",
        "units": "metres; walls 0.15 m thick; corridor 2 m wide, 40 m long",
        "spawn": [-2.0, 0.0, 0.0],
        "shapes": shapes,
        "route": route,
    }


def office_ring() -> dict:
    """50 m x 30 m office floor: a ring corridor (2.2 m wide, about 128 m round its centre line)
    between offices along the outer walls and a core of offices, doors at irregular places and
    a few cabinets and pillars in the corridor; the route drives the ring twice. Built to need
    loop closure: over a loop this long, odometry's heading drift bends the map."""
    shapes: list[dict] = []
    W, H = 50.0, 30.0
    a, b = 3.0, 5.2  # corridor outer and inner wall offsets from the building's outer walls
    shapes += wall("outer_s", (0, 0), (W, 0))
    shapes += wall("outer_n", (0, H), (W, H))
    shapes += wall("outer_w", (0, 0), (0, H))
    shapes += wall("outer_e", (W, 0), (W, H))
    # Corridor walls with doors (offset from the wall's start, width).
    shapes += wall(
        "ring_s_out",
        (a, a),
        (W - a, a),
        doors=[(4.0, 0.9), (11.5, 0.9), (17.0, 1.6), (29.0, 0.9), (37.5, 0.9)],
    )
    shapes += wall(
        "ring_n_out",
        (a, H - a),
        (W - a, H - a),
        doors=[(6.5, 0.9), (15.0, 0.9), (27.5, 1.6), (36.0, 0.9)],
    )
    shapes += wall("ring_w_out", (a, a), (a, H - a), doors=[(7.0, 0.9), (16.5, 0.9)])
    shapes += wall(
        "ring_e_out", (W - a, a), (W - a, H - a), doors=[(5.0, 0.9), (13.0, 1.6), (20.0, 0.9)]
    )
    shapes += wall(
        "ring_s_in", (b, b), (W - b, b), doors=[(6.0, 0.9), (14.0, 0.9), (25.5, 0.9), (33.0, 1.6)]
    )
    shapes += wall(
        "ring_n_in", (b, H - b), (W - b, H - b), doors=[(3.0, 0.9), (19.0, 0.9), (31.5, 0.9)]
    )
    shapes += wall("ring_w_in", (b, b), (b, H - b), doors=[(5.5, 0.9), (13.0, 0.9)])
    shapes += wall("ring_e_in", (W - b, b), (W - b, H - b), doors=[(9.5, 0.9), (16.0, 0.9)])
    # Office dividers outside the ring, uneven widths.
    for i, x in enumerate([7.0, 12.5, 21.0, 26.0, 34.5, 43.0]):
        shapes += wall(f"s_div_{i}", (x, 0), (x, a))
    for i, x in enumerate([9.0, 16.5, 24.0, 33.0, 39.5]):
        shapes += wall(f"n_div_{i}", (x, H - a), (x, H))
    for i, y in enumerate([9.0, 17.5, 23.0]):
        shapes += wall(f"w_div_{i}", (0, y), (a, y))
    for i, y in enumerate([7.5, 14.0, 21.5]):
        shapes += wall(f"e_div_{i}", (W - a, y), (W, y))
    # The core: a row of offices along each long side, split at y = 15.
    shapes += wall("core_mid", (b, 15.0), (W - b, 15.0), doors=[(12.0, 1.2), (30.0, 1.2)])
    for i, x in enumerate([11.0, 18.5, 24.0, 31.0, 38.0]):
        shapes += wall(f"core_s_div_{i}", (x, b), (x, 15.0))
    for i, x in enumerate([13.5, 20.0, 28.5, 36.5]):
        shapes += wall(f"core_n_div_{i}", (x, 15.0), (x, H - b))
    # In the corridor: cabinets against the walls and pillars, at irregular places.
    for i, (x0, y0, x1, y1) in enumerate(
        [
            (9.0, 3.1, 10.2, 3.55),
            (23.5, 4.7, 24.3, 5.1),
            (40.0, 3.1, 41.5, 3.5),
            (46.45, 11.0, 46.9, 12.4),
            (45.1, 19.0, 45.5, 20.0),
            (30.0, 26.45, 31.4, 26.9),
            (12.0, 24.9, 13.0, 25.3),
            (3.1, 20.0, 3.5, 21.5),
            (4.7, 9.0, 5.1, 9.8),
        ]
    ):
        shapes.append(box(f"cabinet_{i}", x0, y0, x1, y1))
    for i, (cx, cy, r) in enumerate([(17.5, 4.9, 0.15), (46.6, 25.0, 0.2), (21.0, 26.6, 0.15)]):
        shapes.append({"kind": "circle", "name": f"pillar_{i}", "center": [cx, cy], "radius": r})
    # Desks in the offices (seen through the doors).
    for i, (x0, y0, x1, y1) in enumerate(
        [
            (4.0, 0.6, 5.5, 1.6),
            (14.0, 1.0, 15.5, 2.0),
            (28.0, 0.6, 29.0, 2.2),
            (41.0, 1.2, 42.5, 2.0),
            (7.5, 27.2, 9.0, 28.2),
            (26.0, 28.0, 27.5, 29.0),
            (42.0, 27.0, 43.5, 28.5),
            (8.0, 6.5, 9.5, 7.5),
            (27.0, 10.0, 28.5, 11.5),
            (40.0, 20.0, 41.5, 21.5),
            (16.0, 20.5, 17.0, 22.0),
        ]
    ):
        shapes.append(box(f"desk_{i}", x0, y0, x1, y1))
    c0, c1 = (a + b) / 2, (W - (a + b) / 2, H - (a + b) / 2)
    lap = [[c1[0], c0], [c1[0], c1[1]], [c0, c1[1]], [c0, c0]]
    route = lap + lap + [[25.0, c0]]
    return {
        "name": "office_ring",
        "source": "designed for fusion-slam (crates/sim2d/tools/make_worlds.py); public domain",
        "units": "metres; walls 0.15 m thick; doors 0.9 m or 1.6 m wide; ring corridor 2.2 m wide",
        "spawn": [c0, c0, 0.0],
        "shapes": shapes,
        "route": route,
    }


def twin_rooms() -> dict:
    """Two identical 4.25 m x 4 m rooms side by side off one corridor, sharing a wall
    (perceptual aliasing: a scan in one fits the other 4.25 m away), then a third, different
    room at the corridor's end; the route visits the first twin, the second, the third and
    comes back to the first."""
    shapes: list[dict] = []
    side = 4.25
    h = WALL / 2

    def furniture(name: str, x0: float) -> list[dict]:
        return [
            box(f"{name}_table", x0 + 0.6, 3.6, x0 + 1.8, 4.4),
            box(f"{name}_shelf", x0 + 3.4, 2.0, x0 + 3.9, 3.4),
            {"kind": "circle", "name": f"{name}_bin", "center": [x0 + 2.7, 4.5], "radius": 0.25},
        ]

    # Side walls stand on the corridor wall's north face (y = 1.075), not through it.
    for i, x in enumerate([0.0, side, 2 * side]):
        shapes.append(box(f"twin_wall_{i}", x - h, 1.0 + h, x + h, 5.0 + h))
    shapes.append(box("twin_n", -h, 5.0 - h, 2 * side + h, 5.0 + h))
    shapes += furniture("twin_a", 0.0)
    shapes += furniture("twin_b", side)
    # The corridor (y -1..1) with the rooms' doors in its north wall, at the same place in
    # each room.
    shapes += wall("corr_n", (-1.0, 1.0), (20.0, 1.0), doors=[(4.0, 0.9), (4.0 + side, 0.9)])
    shapes += wall("corr_s", (-1.0, -1.0), (20.0, -1.0))
    shapes += wall("corr_w", (-1.0, -1.0), (-1.0, 1.0))
    # The far room: different.
    shapes += wall("far_w_s", (20.0, -1.0), (20.0, -3.0))
    shapes += wall("far_w_n", (20.0, 1.0), (20.0, 3.0))
    shapes += wall("far_s", (20.0, -3.0), (26.0, -3.0))
    shapes += wall("far_n", (20.0, 3.0), (26.0, 3.0))
    shapes += wall("far_e", (26.0, -3.0), (26.0, 3.0))
    shapes.append(box("far_block", 22.5, -0.8, 24.0, 0.8))
    shapes.append({"kind": "circle", "name": "far_pillar", "center": [25.3, 2.3], "radius": 0.2})
    shapes.append(box("corr_cabinet", 13.0, -0.95, 14.2, -0.55))

    def visit(x0: float) -> list[list[float]]:
        return [[x0 + 3.0, 2.5], [x0 + 1.2, 2.5], [x0 + 1.2, 1.6], [x0 + 3.0, 1.6], [x0 + 3.0, 0.0]]

    route = (
        visit(0.0)
        + [[side + 3.0, 0.0]]
        + visit(side)
        + [[21.5, 0.0], [21.5, -2.0], [25.0, -2.0], [25.0, 1.6], [21.5, 2.0], [21.5, 0.0]]
        + [[3.0, 0.0]]
        + visit(0.0)[:3]
    )
    return {
        "name": "twin_rooms",
        "source": "designed for fusion-slam (crates/sim2d/tools/make_worlds.py); public domain",
        "units": "metres; walls 0.15 m thick; doors 0.9 m wide",
        "spawn": [3.0, 0.0, 1.5708],
        "shapes": shapes,
        "route": route,
    }


TB3_ROUTES = {
    "turtlebot3_world": [
        [-2.0, -0.5],
        [-1.6, -1.6],
        [-0.55, -2.0],
        [0.55, -2.0],
        [1.6, -1.6],
        [2.0, -0.55],
        [2.0, 0.55],
        [1.6, 1.6],
        [0.55, 2.0],
        [-0.55, 2.0],
        [-1.6, 1.6],
        [-2.0, 0.55],
        [-2.0, -0.5],
        [-0.55, -0.55],
        [0.55, -0.55],
        [0.55, 0.55],
        [-0.55, 0.55],
        [-0.55, -0.55],
        [-2.0, -0.5],
    ],
    "turtlebot3_house": [
        # Outside, round the mailbox and in through the front door (x 0.66..1.56).
        [1.25, -1.2],
        [1.25, 0.375],
        [-0.6, 0.375],
        [-1.0, 1.2],
        [-1.0, 4.6],
        [-4.0, 3.9],
        # West wing: through the opening at x = -5.15, down through the door at x = -6.31.
        [-4.6, 3.3],
        [-6.3, 3.3],
        [-6.3, 2.0],
        [-6.3, -0.5],
        [-6.8, -1.0],
        [-6.8, -3.3],
        [-5.8, -3.3],
        [-6.3, -0.5],
        [-6.3, 2.0],
        [-6.3, 3.3],
        [-4.6, 3.3],
        [-4.0, 1.0],
        # East: along the hall into the big room, round the marble table, the middle room.
        [-0.6, 0.375],
        [2.8, 0.375],
        [4.0, 1.0],
        [6.8, 1.2],
        [6.9, 4.3],
        [3.2, 4.4],
        [2.8, 4.63],
        [1.2, 4.63],
        [1.2, 1.6],
        [0.6, 3.0],
        [1.2, 4.63],
        [2.8, 4.63],
        [3.2, 1.2],
        # South-east wing through its door (x 5.77..6.67), round the cafe tables.
        [6.22, 0.6],
        [6.22, -0.6],
        [5.7, -1.5],
        [5.7, -4.7],
        [6.9, -4.7],
        [6.9, -1.5],
        [6.22, -0.6],
        [6.22, 0.6],
        [2.8, 0.375],
        [1.25, 0.375],
        [1.25, -1.2],
        [-2.0, -0.5],
    ],
}


def surfaces(world: dict) -> tuple[np.ndarray, np.ndarray]:
    segs, circles = [], []
    for s in world["shapes"]:
        if s["kind"] == "circle":
            circles.append([*s["center"], s["radius"]])
        else:
            pts = s["points"]
            n = len(pts) if s["kind"] == "polygon" else len(pts) - 1
            for i in range(n):
                segs.append([*pts[i], *pts[(i + 1) % len(pts)]])
    return np.array(segs, float).reshape(-1, 4), np.array(circles, float).reshape(-1, 3)


def distance(points: np.ndarray, segs: np.ndarray, circles: np.ndarray) -> np.ndarray:
    a, b = segs[None, :, :2], segs[None, :, 2:]
    p = points[:, None, :]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12), 0, 1)
    d = np.linalg.norm(p - (a + t[..., None] * ab), axis=-1).min(1)
    if len(circles):
        dc = np.abs(np.linalg.norm(p - circles[None, :, :2], axis=-1) - circles[None, :, 2]).min(1)
        d = np.minimum(d, dc)
    return d


def check_route(world: dict) -> bool:
    segs, circles = surfaces(world)
    route = [world["spawn"][:2]] + world["route"]
    ok = True
    length = 0.0
    for i in range(len(route) - 1):
        p, q = np.array(route[i], float), np.array(route[i + 1], float)
        n = max(2, int(np.linalg.norm(q - p) / 0.02))
        length += float(np.linalg.norm(q - p))
        pts = p + np.linspace(0, 1, n)[:, None] * (q - p)
        d = distance(pts, segs, circles).min()
        if d < MIN_CLEARANCE:
            print(f"  {world['name']}: leg {i} {route[i]} -> {route[i + 1]} clearance {d:.3f} m")
            ok = False
    print(
        f"{world['name']}: route {len(route) - 1} legs, {length:.1f} m, {'ok' if ok else 'BLOCKED'}"
    )
    return ok


def main() -> None:
    check_only = "--check-only" in sys.argv
    worlds = {}
    for name in TB3_ROUTES:
        path = WORLDS / f"{name}.json"
        world = json.loads(path.read_text())
        world["route"] = TB3_ROUTES[name]
        worlds[name] = world
    worlds["office_loop"] = office_loop()
    worlds["long_corridor"] = long_corridor()
    worlds["office_ring"] = office_ring()
    worlds["twin_rooms"] = twin_rooms()
    ok = all([check_route(w) for w in worlds.values()])
    if not check_only:
        for name, world in worlds.items():
            (WORLDS / f"{name}.json").write_text(json.dumps(world, indent=1) + "\n")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
