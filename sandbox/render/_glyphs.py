"""The glyph atlas: monospace characters rendered once, pasted into frames as pixel tiles."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ._style import DPI, MONO, PT

ATLAS_CHARS = "".join(chr(c) for c in range(32, 127)) + "ραηθω→—°·±≤×●"


class GlyphAtlas:
    """Monospace glyphs pre-rendered once per colour on an opaque background, pasted as tiles.

    Writing a string is one fancy-index and one reshape: about 20 µs, against 1–2 ms for a
    matplotlib ``Text`` per frame. ``spec`` holds the arguments, so that an atlas can be reused
    by whatever needs one of the same cell, font and colours.
    """

    def __init__(self, cell: tuple[int, int], font_px: float, baseline: int, colors: Sequence[str],
                 background: str, weight: str = "normal"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.spec = (tuple(cell), font_px, baseline, tuple(colors), background, weight)
        self.cell_w, self.cell_h = cell
        self.index = {c: i for i, c in enumerate(ATLAS_CHARS)}
        n = len(ATLAS_CHARS)
        w, h = n * self.cell_w, self.cell_h
        tiles = []
        for color in colors:
            fig = Figure(figsize=((w + 1e-3) / DPI, (h + 1e-3) / DPI), dpi=DPI, facecolor=background)
            canvas = FigureCanvasAgg(fig)
            for i, ch in enumerate(ATLAS_CHARS):
                fig.text(i * self.cell_w, baseline, ch, transform=None, fontfamily=MONO, fontsize=font_px * PT,
                         color=color, ha="left", va="baseline", fontweight=weight)
            canvas.draw()
            img = np.asarray(canvas.buffer_rgba())[:h, :w].copy()
            tiles.append(img.reshape(h, n, self.cell_w, 4).transpose(1, 0, 2, 3).copy())
        self.tiles = np.stack(tiles)  # colours × chars × h × w × 4
        self.tiles.flags.writeable = False  # shared by whoever reuses the atlas
        self.colors = {c: i for i, c in enumerate(colors)}

    def put(self, buf: np.ndarray, row: int, col: int, text: str, color: str) -> None:
        """Paste ``text`` into ``buf`` (H×W×4) with its top-left cell at pixel (row, col)."""
        if not text:
            return
        idx = [self.index.get(c, self.index["?"]) for c in text]
        tiles = self.tiles[self.colors[color], idx]  # n × h × w × 4
        n = len(idx)
        block = tiles.transpose(1, 0, 2, 3).reshape(self.cell_h, n * self.cell_w, 4)
        h = min(self.cell_h, buf.shape[0] - row)
        w = min(block.shape[1], buf.shape[1] - col)
        if h > 0 and w > 0:
            buf[row:row + h, col:col + w] = block[:h, :w]
