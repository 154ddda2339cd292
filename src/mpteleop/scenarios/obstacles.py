"""Worlds with obstacles: a forest and a warehouse, each with a tight variant.

The ground truth of each world is a :class:`~mpteleop.world.ShapeWorld` (discs, boxes);
the assistance sees only its occupancy grid (``Scenario.map``, 0.025 m cells). The task
path (progress and completion) runs from the start to the goal and is **not** given to the
assistance. The simulated operator follows its own plan, made from the true shapes by a
method of its own, never from the grid or from anything the assistance computes: a
cheapest path on a 0.1 m lattice whose cost grows near obstacles (:func:`operator_route`;
it prefers ``prefer`` m of clearance and never comes within 0.25 m of a shape at a lattice
node), smoothed over 0.5 m.

* **forest**: discs (trees) of radius 0.15–0.30 m, placed by seeded rejection sampling
  with a smallest gap between trunks, inside a walled 30 m × 8 m strip.
* **warehouse**: a serpentine of three 16 m aisles between 1 m shelves, each aisle crossed
  by a wall with an off-centre doorway.

================ ============================================ ==================
name             obstacles                                    operator's plan
================ ============================================ ==================
forest           0.12 trees/m² asked, gaps ≥ 1.6 m            prefers 0.6 m
forest-tight     0.20 trees/m² asked, gaps ≥ 1.0 m            prefers 0.3 m
warehouse        aisles 2.0 m, doorways 1.4 m                 prefers 0.6 m
warehouse-tight  aisles 1.6 m, doorways 1.0 m                 prefers 0.3 m
================ ============================================ ==================

In the tight variants the operator is in a hurry: its plan passes obstacles closely, so
its own steering errors (delay, lookahead, noise) bring the footprint into contact.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from mpteleop.scenarios.path import Path
from mpteleop.world.shapes import Box, Disc, ShapeWorld

__all__ = ["forest_world", "operator_route", "warehouse_world"]

#: Height at which the obstacle tracks are flown, m (ground robots ignore it).
HEIGHT = 1.0
WALL = 0.3


def _walls(x0: float, y0: float, x1: float, y1: float) -> list[Box]:
    """Four walls of thickness WALL just inside the rectangle."""
    return [
        Box(x0, y0, x1, y0 + WALL),
        Box(x0, y1 - WALL, x1, y1),
        Box(x0, y0, x0 + WALL, y1),
        Box(x1 - WALL, y0, x1, y1),
    ]


def forest_world(
    density: float, gap: float, seed: int = 0, length: float = 30.0, width: float = 8.0
) -> tuple[ShapeWorld, np.ndarray, np.ndarray]:
    """A walled strip with random trees; returns (world, start (2,), goal (2,)).

    ``density`` trees per m² of the strip, at least ``gap`` m between trunk surfaces (and
    between a trunk and a wall), none within 1.5 m of the start or the goal.
    """
    rng = np.random.default_rng(seed)
    start = np.array([1.0, 0.0])
    goal = np.array([length - 1.0, 0.0])
    y0, y1 = -width / 2, width / 2
    target = int(round(density * length * width))
    trees: list[Disc] = []
    for _ in range(200 * max(target, 1)):
        if len(trees) >= target:
            break
        r = float(rng.uniform(0.15, 0.30))
        x = float(rng.uniform(2.5, length - 2.5))
        y = float(rng.uniform(y0 + WALL + gap + r, y1 - WALL - gap - r))
        p = np.array([x, y])
        if min(np.hypot(*(p - start)), np.hypot(*(p - goal))) < 1.5 + r:
            continue
        if any(math.hypot(x - t.x, y - t.y) < r + t.radius + gap for t in trees):
            continue
        trees.append(Disc(x, y, r))
    world = ShapeWorld(tuple(trees) + tuple(_walls(0.0, y0, length, y1)), (0.0, y0, length, y1))
    return world, start, goal


def warehouse_world(
    aisle: float,
    door: float,
    doors_x: tuple[float, float, float] = (6.0, 9.0, 7.0),
    offset: float = 0.25,
) -> tuple[ShapeWorld, np.ndarray]:
    """A three-aisle serpentine; returns (world, the operator's waypoints (P, 2)).

    Aisles ``aisle`` m wide between 1 m shelves, 16 m long; one wall across each aisle at
    ``doors_x`` m with a doorway ``door`` m wide, its centre ``offset × (aisle − door)``
    alternately above and below the aisle's centre line.
    """
    length, shelf = 16.0, 1.0
    y_lo = [WALL + k * (aisle + shelf) for k in range(3)]  # lower edge of each aisle
    height = y_lo[2] + aisle + WALL
    shapes: list[Box] = _walls(0.0, 0.0, length, height)
    turn = aisle  # the passage at the end of a shelf
    shapes.append(Box(0.0, y_lo[0] + aisle, length - WALL - turn, y_lo[1]))
    shapes.append(Box(WALL + turn, y_lo[1] + aisle, length, y_lo[2]))
    waypoints: list[tuple[float, float]] = []
    for k, (lo, dx) in enumerate(zip(y_lo, doors_x, strict=True)):
        centre = lo + aisle / 2
        shift = (offset if k % 2 == 0 else -offset) * (aisle - door)
        d0, d1 = centre + shift - door / 2, centre + shift + door / 2
        shapes.append(Box(dx - 0.1, lo, dx + 0.1, d0))
        shapes.append(Box(dx - 0.1, d1, dx + 0.1, lo + aisle))
        going_right = k % 2 == 0
        x_in = WALL + turn / 2 if k else 1.0
        x_out = length - WALL - turn / 2 if k < 2 else length - 1.0
        ends = (x_in, x_out) if going_right else (x_out, x_in)
        waypoints += [(ends[0], centre), (dx, centre + shift), (ends[1], centre)]
    world = ShapeWorld(tuple(shapes), (0.0, 0.0, length, height))
    return world, np.array(waypoints)


def operator_route(
    world: ShapeWorld,
    start: np.ndarray,
    goal: np.ndarray,
    prefer: float = 0.6,
    spacing: float = 0.1,
    smooth: float = 0.5,
) -> Path:
    """A simulated operator's own plan: a cheapest lattice path from start to goal.

    Nodes every ``spacing`` m over the world's bounds, 8-connected; nodes within 0.25 m of
    a shape are impassable; an edge costs its length × (1 + 4·max(0, 1 − d/prefer)²),
    with ``d`` the true distance to the nearest shape. The node path is smoothed by a
    moving average over ``smooth`` m.
    """
    x0, y0, x1, y1 = world.bounds
    xs = np.arange(x0 + spacing / 2, x1, spacing)
    ys = np.arange(y0 + spacing / 2, y1, spacing)
    gx, gy = np.meshgrid(xs, ys)
    d = world.distance(np.stack((gx, gy), -1))
    h, w = d.shape
    ok = d > 0.25
    penalty = 1.0 + 4.0 * np.maximum(0.0, 1.0 - d / prefer) ** 2
    node = np.arange(h * w).reshape(h, w)
    rows, cols, cost = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), w - max(0, dc)
        a = node[r0:r1, c0:c1]
        b = node[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        both = ok[r0:r1, c0:c1] & ok[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        pen = 0.5 * (penalty[r0:r1, c0:c1] + penalty[r0 + dr : r1 + dr, c0 + dc : c1 + dc])
        step = spacing * math.hypot(dr, dc)
        rows.append(a[both])
        cols.append(b[both])
        cost.append((step * pen)[both])
    graph = coo_matrix(
        (np.concatenate(cost), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w,) * 2
    ).tocsr()

    def nearest(p: np.ndarray) -> int:
        return int(np.argmin(np.where(ok, np.hypot(gx - p[0], gy - p[1]), np.inf)))

    s, g = nearest(start), nearest(goal)
    _, pred = dijkstra(graph, directed=False, indices=s, return_predecessors=True)
    if pred[g] < 0:
        raise ValueError("the operator finds no way from the start to the goal")
    chain = [g]
    while chain[-1] != s:
        chain.append(int(pred[chain[-1]]))
    idx = np.array(chain[::-1])
    pts = np.column_stack((gx.ravel()[idx], gy.ravel()[idx]))
    pts = np.vstack((start, pts, goal))
    k = max(int(round(smooth / spacing)), 1)
    if len(pts) > 2 * k:
        kernel = np.ones(2 * k + 1) / (2 * k + 1)
        padded = np.vstack((np.repeat(pts[:1], k, 0), pts, np.repeat(pts[-1:], k, 0)))
        pts = np.column_stack([np.convolve(padded[:, j], kernel, "valid") for j in (0, 1)])
        pts[0], pts[-1] = start, goal  # the plan starts and ends where the task does
    return Path(np.column_stack((pts, np.full(len(pts), HEIGHT))))
