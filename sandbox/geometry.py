"""Poses, angle wrapping, the frame transforms T(θ) and T⁻¹(θ), and planar distance queries.

Conventions (those of the lecture): the world frame I has x right, y up and z out of the table;
θ is measured counter-clockwise from the world x axis; lengths are in metres, angles in radians.
Nothing here imports pymunk.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

__all__ = [
    "Pose", "angle_between", "TWO_PI", "circle_signed_distances", "is_convex", "polygon_area", "polygon_signed_distances",
    "robot_to_world", "rotation_T", "rotation_T_inv", "segment_distances", "wrap_angle", "wrap_angles",
]


TWO_PI = 2.0 * math.pi


class Pose(NamedTuple):
    """A planar pose: position x, y [m] and heading theta [rad], counter-clockwise from +x."""

    x: float
    y: float
    theta: float

    def __str__(self) -> str:
        return f"({self.x:.3f} m, {self.y:.3f} m, {math.degrees(self.theta):.1f}°)"


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] into (−π, π].

    >>> wrap_angle(3 * math.pi) == math.pi
    True
    >>> round(wrap_angle(-3 * math.pi / 2), 6)
    1.570796
    """
    wrapped = math.fmod(angle + math.pi, TWO_PI)
    if wrapped <= 0.0:
        wrapped += TWO_PI
    return wrapped - math.pi


def angle_between(a: float, b: float) -> float:
    """How far apart two headings are [rad], the short way round: in [0, π]."""
    return abs(math.remainder(a - b, TWO_PI))


def wrap_angles(angles: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_angle` over a numpy array [rad]."""
    wrapped = np.mod(np.asarray(angles, dtype=float) + math.pi, TWO_PI)
    wrapped = np.where(wrapped <= 0.0, wrapped + TWO_PI, wrapped)
    return wrapped - math.pi


def rotation_T(theta: float) -> np.ndarray:
    """T(θ): maps a velocity in the robot frame (ẋ_R, ẏ_R, θ̇) to the world frame (ẋ_I, ẏ_I, θ̇)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_T_inv(theta: float) -> np.ndarray:
    """T⁻¹(θ) = T(θ)ᵀ: maps a world-frame velocity into the robot frame."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def robot_to_world(pose: Pose, point: Sequence[float]) -> tuple[float, float]:
    """A point given in the robot frame [m] expressed in the world frame [m]."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    px, py = point
    return pose.x + c * px - s * py, pose.y + s * px + c * py


# --- distances from points to convex polygons and circles (vectorised) -------------------------


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from each of N points (N×2) to the segment a–b."""
    ab = b - a
    denom = float(ab @ ab)
    ap = points - a
    if denom == 0.0:
        return np.hypot(ap[:, 0], ap[:, 1])
    t = np.clip((ap @ ab) / denom, 0.0, 1.0)
    d = ap - t[:, None] * ab
    return np.hypot(d[:, 0], d[:, 1])


def polygon_signed_distances(points: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Signed distance [m] from N points (N×2) to a convex polygon (counter-clockwise vertices).

    Negative inside, positive outside; exact for convex polygons.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    n = len(vertices)
    dist = np.full(len(points), np.inf)
    inside = np.ones(len(points), dtype=bool)
    for i in range(n):
        a, b = vertices[i], vertices[(i + 1) % n]
        dist = np.minimum(dist, segment_distances(points, a, b))
        edge = b - a
        cross = edge[0] * (points[:, 1] - a[1]) - edge[1] * (points[:, 0] - a[0])
        inside &= cross >= 0.0
    return np.where(inside, -dist, dist)


def circle_signed_distances(points: np.ndarray, center: Sequence[float], radius: float) -> np.ndarray:
    """Signed distance [m] from N points (N×2) to a disc."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    return np.hypot(points[:, 0] - center[0], points[:, 1] - center[1]) - radius


def polygon_area(vertices: np.ndarray) -> float:
    """Signed area [m²] of a simple polygon (positive when counter-clockwise)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def is_convex(vertices: np.ndarray) -> bool:
    """True when a simple polygon's vertices form a convex polygon (either orientation)."""
    n = len(vertices)
    signs = set()
    for i in range(n):
        a, b, c = vertices[i], vertices[(i + 1) % n], vertices[(i + 2) % n]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if abs(cross) > 1e-12:
            signs.add(cross > 0)
    return len(signs) <= 1
