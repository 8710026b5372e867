"""Frames of a robot following its reference, drawn with numpy alone (no matplotlib): the
Gymnasium environment's ``render`` and ``nhtrack.animate`` use them."""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

__all__ = ["draw_frame"]


def _fill_polygon(img: np.ndarray, world_xy: np.ndarray, to_px: Any, color: tuple[int, int, int]) -> None:
    """Fill a convex polygon given in world coordinates."""
    px = to_px(world_xy)
    h, w, _ = img.shape
    x0, y0 = np.floor(px.min(axis=0)).astype(int)
    x1, y1 = np.ceil(px.max(axis=0)).astype(int)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w - 1), min(y1, h - 1)
    if x1 < x0 or y1 < y0:
        return
    ys, xs = np.mgrid[y0 : y1 + 1, x0 : x1 + 1]
    inside = np.ones(xs.shape, dtype=bool)
    n = len(px)
    area = sum(px[i, 0] * px[(i + 1) % n, 1] - px[(i + 1) % n, 0] * px[i, 1] for i in range(n))
    sign = 1.0 if area > 0 else -1.0
    for i in range(n):
        (ax, ay), (bx, by) = px[i], px[(i + 1) % n]
        inside &= sign * ((bx - ax) * (ys - ay) - (by - ay) * (xs - ax)) >= 0
    img[ys[inside], xs[inside]] = color


def draw_frame(
    path: np.ndarray, q: np.ndarray, q_ref: np.ndarray, *, half_axle: float = 1.0,
    wheel_radius: float = 0.1, size: int = 400, wheelbase: Optional[float] = None,
) -> np.ndarray:
    """An RGB frame (size x size x 3, uint8): the reference path (grey), the reference's
    current pose (red square), the robot's chassis (blue), wheels (black) and heading (orange).
    With ``wheelbase`` (the car, q = [x, y, theta, phi]) the chassis runs from the rear axle
    to the front one, whose wheels are turned by phi."""
    img = np.full((size, size, 3), 255, dtype=np.uint8)
    pts = np.vstack([path[:, :2], q[None, :2]])
    lo, hi = pts.min(axis=0) - 1.5 * half_axle, pts.max(axis=0) + 1.5 * half_axle
    span = float(max(hi - lo))
    centre = (lo + hi) / 2
    scale = (size - 1) / span

    def to_px(xy: np.ndarray) -> np.ndarray:
        xy = np.atleast_2d(xy)
        return np.column_stack([(xy[:, 0] - centre[0]) * scale + size / 2,
                                size / 2 - (xy[:, 1] - centre[1]) * scale])

    # the path: short dark segments as dots, dense enough to read as a line
    dense = np.linspace(0, len(path) - 1, 4 * len(path))
    line = np.column_stack([np.interp(dense, np.arange(len(path)), path[:, i]) for i in (0, 1)])
    p = np.round(to_px(line)).astype(int)
    ok = (p[:, 0] >= 0) & (p[:, 0] < size) & (p[:, 1] >= 0) & (p[:, 1] < size)
    img[p[ok, 1], p[ok, 0]] = (150, 150, 150)
    # the reference's current pose, under the robot
    d = 0.1 * half_axle
    qr = np.asarray(q_ref)
    square = [[qr[0] - d, qr[1] - d], [qr[0] + d, qr[1] - d], [qr[0] + d, qr[1] + d],
              [qr[0] - d, qr[1] + d]]
    _fill_polygon(img, np.array(square), to_px, (220, 40, 40))
    # the robot: a chassis across the axle, two wheels at +-L, a heading bar
    x, y, th = float(q[0]), float(q[1]), float(q[2])
    c, s = math.cos(th), math.sin(th)

    def body(points: list[tuple[float, float]]) -> np.ndarray:
        b = np.array(points)
        return np.column_stack([x + c * b[:, 0] - s * b[:, 1], y + s * b[:, 0] + c * b[:, 1]])

    wl, ww = max(2 * wheel_radius, 0.15 * half_axle), 0.12 * half_axle

    def wheel(cx: float, cy: float, turn: float) -> list[tuple[float, float]]:
        ct, st = math.cos(turn), math.sin(turn)
        return [(cx + ct * a - st * b, cy + st * a + ct * b)
                for a, b in ((-wl / 2, -ww), (wl / 2, -ww), (wl / 2, ww), (-wl / 2, ww))]

    if wheelbase is None:
        length = 0.6 * half_axle
        rear, front = -length / 2, length / 2
        axles = [(0.0, 0.0)]
    else:
        rear, front = 0.0, float(wheelbase)
        axles = [(0.0, 0.0), (float(wheelbase), float(q[3]))]
    _fill_polygon(img, body([(rear, -half_axle), (front, -half_axle), (front, half_axle), (rear, half_axle)]), to_px, (70, 110, 200))
    for ax, turn in axles:
        for side in (-1.0, 1.0):
            _fill_polygon(img, body(wheel(ax, side * half_axle, turn)), to_px, (20, 20, 20))
    tip = front + 0.3 * half_axle
    _fill_polygon(img, body([(0.0, -0.06 * half_axle), (tip, -0.06 * half_axle), (tip, 0.06 * half_axle), (0.0, 0.06 * half_axle)]), to_px, (240, 150, 20))
    return img
