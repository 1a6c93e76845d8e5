"""A run sampled at any simulated time: poses interpolated between rows, commands held."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import Trajectory
    from ..world import World


class RunSamples:
    """A trajectory sampled at any time: poses interpolated between rows, commands held.

    Row k's command applies during [t_k, t_{k+1}); before t_0 the first row holds, after the
    last row the last one does.
    """

    def __init__(self, world: "World", trajectory: "Trajectory"):
        if len(trajectory) == 0:
            raise ValueError("cannot render an empty trajectory (no rows)")
        self.t = np.asarray(trajectory.t, dtype=float)
        self.pose = np.asarray(trajectory.pose, dtype=float)
        self.estimate = np.asarray(trajectory.estimate, dtype=float).reshape(-1, 3)
        n_movable = sum(o.movable for o in world.obstacles)
        boxes = np.asarray(trajectory.boxes, dtype=float)
        self.has_boxes = n_movable > 0 and boxes.shape == (len(self.t), n_movable, 3)
        self.boxes = boxes if self.has_boxes else None
        self.box_sizes = [o.size for o in world.obstacles if o.movable]
        self.initial_boxes = np.array([(o.center[0], o.center[1], o.angle) for o in world.obstacles if o.movable],
                                      dtype=float).reshape(-1, 3)

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def row_at(self, time: float) -> int:
        """The row whose command is in force at ``time`` [s]."""
        k = int(np.searchsorted(self.t, time, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)

    def _lerp(self, values: np.ndarray, time: float) -> np.ndarray:
        k = self.row_at(time)
        if k + 1 >= len(self.t) or time <= self.t[k]:
            return values[k].copy()
        f = (time - self.t[k]) / (self.t[k + 1] - self.t[k])
        a, b = values[k], values[k + 1]
        out = a + f * (b - a)
        turn = np.mod(b[..., 2] - a[..., 2] + math.pi, 2 * math.pi) - math.pi  # shortest way round
        out[..., 2] = a[..., 2] + f * turn
        return out

    def pose_at(self, time: float) -> np.ndarray:
        """(x [m], y [m], θ [rad]) at ``time`` [s], interpolated along the shortest turn."""
        return self._lerp(self.pose, time)

    def estimate_at(self, time: float) -> np.ndarray:
        return self._lerp(self.estimate, time)

    def boxes_at(self, time: float) -> np.ndarray:
        """B×3 box poses at ``time`` [s] (their world-file poses if the run did not record boxes)."""
        if self.boxes is None:
            return self.initial_boxes
        return self._lerp(self.boxes, time)
