"""Where things go in a frame: the arena and the readout panel, in display pixels."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ._style import MONO_ADVANCE, ui_scale

if TYPE_CHECKING:  # pragma: no cover
    from ..world import World


@dataclass(frozen=True)
class Layout:
    """Pixel geometry of a frame (display pixels, origin bottom-left, as matplotlib's)."""

    width: int
    height: int
    world_rect: tuple[int, int, int, int]  # x0, y0, w, h
    panel: str  # "side", "bottom" or "none"
    panel_rect: tuple[int, int, int, int]
    scale: float  # px per metre
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    cell: tuple[int, int]  # glyph cell w, h [px]
    font_px: float
    columns: int  # readout columns of the panel
    column_chars: int


COLUMN_CHARS = 23


def compute_layout(world: "World", size: tuple[int, int], readout: bool | None) -> Layout:
    """Fit the arena and (if wanted) a readout panel, at the side or below, whichever leaves the
    arena larger. ``readout=None`` shows it from 320×200 up."""
    width, height = int(size[0]), int(size[1])
    if width < 16 or height < 16:
        raise ValueError(f"expected a frame size of at least 16×16 pixels, got {width}×{height}")
    ui = ui_scale(width, height)
    if readout is None:
        readout = width >= 320 and height >= 200
    adv = max(5, int(round(8 * ui)))
    font_px = adv / MONO_ADVANCE
    cell = (adv, int(round(font_px * 1.42)))
    pad = max(4, int(round(8 * ui)))
    col_w = COLUMN_CHARS * adv + 2 * pad
    ww, wh = world.size
    margin = max(3, int(round(6 * ui)))

    def fit(area_w: int, area_h: int) -> float:
        return min((area_w - 2 * margin) / ww, (area_h - 2 * margin) / wh)

    options = [("none", fit(width, height), (0, 0, 0, 0), 1)]
    if readout:
        options = []
        if width - col_w >= 64:
            options.append(("side", fit(width - col_w, height), (width - col_w, 0, col_w, height), 1))
        ncols = max(1, min(3, width // col_w))
        panel_h = 10 * cell[1] + 2 * pad  # the longest column: the legend, up to ten entries
        if height - panel_h >= 64:
            options.append(("bottom", fit(width, height - panel_h), (0, 0, width, panel_h), ncols))
        if not options:
            options = [("none", fit(width, height), (0, 0, 0, 0), 1)]
    panel, scale, panel_rect, columns = max(options, key=lambda o: o[1])
    if panel == "side":
        area = (0, 0, width - panel_rect[2], height)
    elif panel == "bottom":
        area = (0, panel_rect[3], width, height - panel_rect[3])
    else:
        area = (0, 0, width, height)
    xmin, ymin, xmax, ymax = world.bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    half_w, half_h = area[2] / scale / 2, area[3] / scale / 2
    return Layout(width, height, area, panel, panel_rect, scale, (cx - half_w, cx + half_w),
                  (cy - half_h, cy + half_h), cell, font_px, columns, COLUMN_CHARS)



def figure_rect(rect: tuple[int, int, int, int], color: str, zorder: float = 1.0):
    """A filled matplotlib rectangle in display pixels (x0, y0, w, h), origin bottom-left."""
    from matplotlib.patches import Rectangle

    return Rectangle(rect[:2], rect[2], rect[3], transform=None, facecolor=color, edgecolor="none",
                     linewidth=0, antialiased=False, zorder=zorder)
