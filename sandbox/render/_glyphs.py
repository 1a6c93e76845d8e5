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

    The glyphs are drawn once, black on white; each colour's tiles are then blended from that
    coverage with the arithmetic of matplotlib's Agg blender (:func:`_blend`), which gives the
    bytes of drawing every colour's glyphs (tests/test_render.py checks it) at a quarter of the
    cost (text drawing is most of a renderer's set-up).
    """

    def __init__(self, cell: tuple[int, int], font_px: float, baseline: int, colors: Sequence[str],
                 background: str, weight: str = "normal"):
        self.spec = (tuple(cell), font_px, baseline, tuple(colors), background, weight)
        self.cell_w, self.cell_h = cell
        self.index = {c: i for i, c in enumerate(ATLAS_CHARS)}
        coverage = _coverage(rendered_tiles(cell, font_px, baseline, _INK, _PAPER, weight))
        self.tiles = np.stack([_blend(coverage, color, background) for color in colors])  # colours × chars × h × w × 4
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


_INK, _PAPER = "#000000", "#ffffff"


def rendered_tiles(cell: tuple[int, int], font_px: float, baseline: int, color: str, background: str,
                   weight: str = "normal") -> np.ndarray:
    """Every atlas character drawn by matplotlib in ``color`` on ``background``: chars × h × w × 4 uint8."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cell_w, cell_h = cell
    n = len(ATLAS_CHARS)
    w, h = n * cell_w, cell_h
    fig = Figure(figsize=((w + 1e-3) / DPI, (h + 1e-3) / DPI), dpi=DPI, facecolor=background)
    canvas = FigureCanvasAgg(fig)
    for i, ch in enumerate(ATLAS_CHARS):
        fig.text(i * cell_w, baseline, ch, transform=None, fontfamily=MONO, fontsize=font_px * PT,
                 color=color, ha="left", va="baseline", fontweight=weight)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:h, :w].copy()
    return img.reshape(h, n, cell_w, 4).transpose(1, 0, 2, 3).copy()


def _agg_blend(cover: np.ndarray, color: np.ndarray, background: np.ndarray) -> np.ndarray:
    """An opaque ``color`` (3 ints) drawn with ``cover`` (0–255) over an opaque ``background``
    (3 ints), as matplotlib's Agg blender does it (``fixed_blender_rgba_plain::blend_pix``:
    integer arithmetic, full cover copies the colour)."""
    cover = cover.astype(np.int64)[..., None]
    under = background * 255  # the background's channels times its alpha
    alpha = ((cover + 255) << 8) - cover * 255
    out = (((color << 8) - under) * cover + (under << 8)) // alpha
    return np.where(cover == 255, color, out)


def _coverage(black_on_white: np.ndarray) -> np.ndarray:
    """The glyph cover (0–255) of each pixel of black text drawn on white: the blend above is
    strictly decreasing in the cover there, so it inverts exactly."""
    cover = np.arange(256)
    shade = _agg_blend(cover, np.zeros(3, np.int64), np.full(3, 255, np.int64))[:, 0]
    inverse = np.zeros(256, dtype=np.int64)
    inverse[shade] = cover
    return inverse[black_on_white[..., 0]]


def _blend(coverage: np.ndarray, color: str, background: str) -> np.ndarray:
    """Tiles (…×4 uint8, opaque) of ``color`` on ``background`` with the glyphs' ``coverage``."""
    from matplotlib.colors import to_rgba

    def ints(c: str) -> np.ndarray:
        return np.array([round(v * 255) for v in to_rgba(c)[:3]], dtype=np.int64)

    rgb = _agg_blend(coverage, ints(color), ints(background))
    return np.concatenate([rgb, np.full(rgb.shape[:-1] + (1,), 255)], axis=-1).astype(np.uint8)
