"""Drawing straight onto the Agg renderer: paths in display pixels with pre-configured pens.

``Artist.draw`` costs 50–200 µs of Python per artist and frame; the Agg ``draw_path`` under it
20–30 µs. Moving things are therefore drawn as paths in pixel coordinates with a few
pre-configured graphics contexts ("pens"), under the same clip rectangle as the axes.
"""

from __future__ import annotations

import functools
from typing import Any, Sequence

import numpy as np

from ._style import PT


class Pen:
    """One stroke/fill style: an Agg graphics context plus a face colour (None = no fill)."""

    def __init__(self, renderer: Any, clip: Any, *, edge: str | None = None, width_px: float = 0.0,
                 face: str | None = None, dashes_px: Sequence[float] | None = None, cap: str = "round",
                 marks: list | None = None):
        from matplotlib.colors import to_rgba
        from matplotlib.transforms import IdentityTransform

        gc = renderer.new_gc()
        gc.set_antialiased(True)
        gc.set_snap(False)  # no snapping: moving shapes must not jump by a pixel
        gc.set_clip_rectangle(clip)
        gc.set_linewidth(width_px * PT if edge is not None else 0.0)
        gc.set_foreground(to_rgba(edge) if edge is not None else (0.0, 0.0, 0.0, 0.0), isRGBA=True)
        gc.set_capstyle(cap)
        gc.set_joinstyle("round")
        if dashes_px:
            gc.set_dashes(0, [d * PT for d in dashes_px])
        self.gc, self.renderer = gc, renderer
        self.face = to_rgba(face) if face is not None else None
        self.identity = IdentityTransform()
        self.pad = (width_px / 2 if edge is not None else 0.0) + 2.0  # stroke half-width + antialiasing [px]
        self.marks = marks  # bounding boxes (x0, x1, y0, y1) [display px] of everything drawn

    def draw(self, vertices: np.ndarray, codes: np.ndarray | None = None) -> None:
        from matplotlib.path import Path

        path = Path(vertices, codes)
        path.should_simplify = False  # a longer trail must not re-simplify (re-raster) its older part
        self.renderer.draw_path(self.gc, path, self.identity, self.face)
        if self.marks is not None and len(vertices):
            lo, hi = np.fmin.reduce(vertices, axis=0), np.fmax.reduce(vertices, axis=0)  # NaNs skipped
            self.marks.append((lo[0] - self.pad, hi[0] + self.pad, lo[1] - self.pad, hi[1] + self.pad))


def polygon_codes(n: int) -> np.ndarray:
    """Path codes of a closed polygon of ``n`` vertices (plus the closing one)."""
    from matplotlib.path import Path

    return np.array([Path.MOVETO] + [Path.LINETO] * (n - 1) + [Path.CLOSEPOLY], dtype=np.uint8)


@functools.lru_cache(maxsize=64)
def segment_codes(pairs: int) -> np.ndarray:
    """Path codes of ``pairs`` separate line segments (cached, read-only: a frame's crosses ask each time)."""
    from matplotlib.path import Path

    codes = np.tile(np.array([Path.MOVETO, Path.LINETO], dtype=np.uint8), pairs)
    codes.flags.writeable = False
    return codes


def closed(vertices: np.ndarray) -> np.ndarray:
    """The vertices with the first repeated at the end."""
    return np.vstack([vertices, vertices[:1]])


def bbox(pts_px: np.ndarray, pad: float) -> tuple[float, float, float, float]:
    """The box (x0, x1, y0, y1) [display px] around the points, ``pad`` wider on every side."""
    lo, hi = np.fmin.reduce(pts_px, axis=0), np.fmax.reduce(pts_px, axis=0)  # NaNs skipped
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad

