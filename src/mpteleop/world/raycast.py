"""A simulated 2-D range sensor: rays cast against the discs and boxes of a :class:`ShapeWorld`.

Each ray starts at the sensor and runs along its angle (rad, counter-clockwise from the
sensor's x axis); its range is the distance to the first shape it meets, m. A ray that
meets nothing within ``range_max`` reads +inf, as ``sensor_msgs/LaserScan`` reports "no
return" (REP 117); a sensor inside a shape reads 0 on every ray. The shapes are the
ground truth, so the ranges are exact (no noise, no beam width).
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.validators import real_array, real_scalar
from mpteleop.world.shapes import Box, Disc, ShapeWorld

__all__ = ["cast_rays", "scan_angles"]

#: Ray–shape pairs handled at once (bounds the memory of a scan of a large world).
PAIR_BATCH = 1 << 20


def scan_angles(n_rays: int, angle_min: float = -math.pi, angle_max: float | None = None):
    """``n_rays`` angles from ``angle_min`` (rad), evenly spaced up to ``angle_max``.

    ``angle_max`` None: a full turn, ``angle_min + 2π·(n−1)/n`` (the last ray short of the
    first). Returns ``(angles (n,), angle_increment)``.
    """
    if isinstance(n_rays, bool) or not isinstance(n_rays, int) or n_rays < 2:
        raise ValueError(f"n_rays must be an integer >= 2, got {n_rays!r}")
    a0 = real_scalar("angle_min", angle_min)
    if angle_max is None:
        inc = 2.0 * math.pi / n_rays
    else:
        inc = (real_scalar("angle_max", angle_max) - a0) / (n_rays - 1)
        if not inc > 0:
            raise ValueError(f"angle_max must exceed angle_min, got {angle_max!r} <= {a0!r}")
    return a0 + inc * np.arange(n_rays), inc


def cast_rays(
    world: ShapeWorld, pose: tuple[float, float, float], angles, range_max: float
) -> np.ndarray:
    """Ranges (N,) m along ``angles`` (N,) rad from a sensor at ``pose`` (x, y, yaw).

    ``angles`` are in the sensor frame; +inf where no shape lies within ``range_max``.
    """
    x, y, yaw = (real_scalar("pose", v) for v in pose)
    a = real_array("angles", angles)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError(f"angles must be a 1-D array of finite numbers, got shape {a.shape}")
    hi = real_scalar("range_max", range_max)
    if not hi > 0:
        raise ValueError(f"range_max must be > 0 m, got {range_max!r}")
    direction = np.stack((np.cos(a + yaw), np.sin(a + yaw)), axis=-1)
    discs = np.array([[s.x, s.y, s.radius] for s in world.shapes if isinstance(s, Disc)])
    boxes = np.array([[s.x0, s.y0, s.x1, s.y1] for s in world.shapes if isinstance(s, Box)])
    hit = np.full(a.size, np.inf)
    origin = np.array([x, y])
    for shapes, first in ((discs, _disc_hits), (boxes, _box_hits)):
        step = max(1, PAIR_BATCH // max(1, a.size))
        for k in range(0, len(shapes), step):
            hit = np.minimum(hit, first(origin, direction, shapes[k : k + step]))
    return np.where(hit <= hi, hit, np.inf)


def _disc_hits(origin: np.ndarray, d: np.ndarray, discs: np.ndarray) -> np.ndarray:
    """Distance (N,) along unit rays ``d`` (N, 2) to the first of ``discs`` (D, 3) met."""
    f = origin - discs[:, :2]  # (D, 2): from each centre to the sensor
    b = d @ f.T  # (N, D): f·d
    c = np.sum(f * f, axis=1) - discs[:, 2] ** 2  # (D,): |f|² − r², < 0 inside
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    t = np.where((disc >= 0) & (t >= 0), t, np.inf)
    t = np.where(c <= 0, 0.0, t)  # the sensor inside (or on) a disc
    return t.min(axis=1)


def _box_hits(origin: np.ndarray, d: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance (N,) along unit rays ``d`` (N, 2) to the first of ``boxes`` (B, 4) met (slabs)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d  # ±inf along an axis-parallel ray
        tx0 = (boxes[None, :, 0] - origin[0]) * inv[:, :1]
        tx1 = (boxes[None, :, 2] - origin[0]) * inv[:, :1]
        ty0 = (boxes[None, :, 1] - origin[1]) * inv[:, 1:]
        ty1 = (boxes[None, :, 3] - origin[1]) * inv[:, 1:]
    # an axis-parallel ray: ±inf bounds (the slab spans every t, or none); a sensor on a
    # slab's edge gives 0·inf = NaN, which fmin/fmax skip (a grazing ray misses)
    t_enter_x, t_exit_x = np.fmin(tx0, tx1), np.fmax(tx0, tx1)
    t_enter_y, t_exit_y = np.fmin(ty0, ty1), np.fmax(ty0, ty1)
    enter = np.maximum(t_enter_x, t_enter_y)
    leave = np.minimum(t_exit_x, t_exit_y)
    meets = (enter <= leave) & (leave >= 0)
    t = np.where(meets, np.maximum(enter, 0.0), np.inf)
    return t.min(axis=1)
