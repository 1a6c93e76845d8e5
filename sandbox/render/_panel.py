"""The readout panel beside or below the arena: labels, legend and bar tracks drawn once into the
figure; the values that change (time, errors, wheel speeds, status) written per frame straight
into the pixels from a glyph atlas, so no ``Text`` is laid out per frame."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..geometry import Pose
from ..kinematics import pose_errors
from ._glyphs import GlyphAtlas
from ._layout import COLUMN_CHARS, Layout, figure_rect
from ._style import COLORS, MONO, PT, px_to_pt, ui_scale

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..trajectory import Trajectory

Rect = tuple[int, int, int, int]  # rows r0:r1, columns c0:c1 of the pixel array


@dataclass
class Field:
    """A value written from the glyph atlas."""

    key: str
    row: int  # top pixel row in the array (origin top-left)
    col: int  # left pixel column
    chars: int


@dataclass
class Bar:
    """A wheel-speed bar: the applied speed as a fill, the requested one as a tick."""

    key: str  # "L" or "R"
    row0: int  # fill rows row0:row1, columns col0:col1 (array coordinates)
    row1: int
    col0: int
    col1: int
    saved: np.ndarray | None = None  # the static pixels under the bar and its tick
    shown: tuple | None = None  # (fill start, fill end, tick column, saturated) as drawn now

    @property
    def rect(self) -> Rect:
        """Every pixel the bar and its tick may touch."""
        return (self.row0 - 2, self.row1 + 2, self.col0 - 1, self.col1 + 1)


def _fit(text: str, chars: int) -> str:
    """``text`` cut to ``chars`` characters, with an ellipsis when it was longer."""
    return text if len(text) <= chars else text[:chars - 1] + "…"


def legend_entries(*, slip: bool, path: bool, waypoints: bool, target: bool, contacts: bool,
                   estimate: bool) -> list[tuple[str, str, str]]:
    """The legend's (style, colour, text) entries for what a run shows."""
    legend = [("line", COLORS["trail"], "driven")]
    if slip:
        legend.append(("line", COLORS["slip"], "wheel slip"))
    if path:
        legend.append(("dash", COLORS["path"], "planned path"))
    if waypoints:
        legend.append(("ring", COLORS["waypoint"], "waypoint"))
        legend.append(("ring2", COLORS["current"], "current waypoint"))
    if target:
        legend.append(("plus", COLORS["target"], "controller target"))
    if contacts:
        legend.append(("x", COLORS["contact"], "contact"))
    if estimate:
        legend.append(("ghost", COLORS["estimate"], "pose estimate"))
    legend += [("ring", COLORS["start"], "start"), ("ring", COLORS["goal"], "goal")]
    return legend


class ReadoutPanel:
    """The panel of ``layout`` in ``figure``: its static artists are added on construction (drawn
    with the figure); :meth:`capture` then keeps the pixels the bars overwrite, and :meth:`write`
    and :meth:`draw_bars` put each frame's values into the pixel buffer.

    ``atlas`` is reused if it matches the panel's cell, font and colours (it is the costly part).
    """

    def __init__(self, figure: "Figure", layout: Layout, title: str, max_wheel_speed: float,
                 legend: list[tuple[str, str, str]], atlas: GlyphAtlas | None = None):
        lay = self.layout = layout
        self.figure = figure
        self.ui = ui_scale(lay.width, lay.height)
        cw, ch = lay.cell
        pad = max(4, int(round(8 * self.ui)))
        self.baseline = baseline = int(round((ch - lay.font_px) / 2 + 0.26 * lay.font_px))
        spec = (tuple(lay.cell), lay.font_px, baseline,
                (COLORS["text"], COLORS["warn"], COLORS["muted"], COLORS["ok"]), COLORS["panel"], "normal")
        self.atlas = atlas if atlas is not None and atlas.spec == spec else GlyphAtlas(*spec)
        self.fields: list[Field] = []
        self.bars: list[Bar] = []
        self._written: dict[int, tuple[str, str]] = {}  # what each field shows now

        px0, py0, pw, ph = lay.panel_rect
        fig = figure
        if lay.panel == "side":
            fig.add_artist(figure_rect((px0, py0, 1, ph), "#d1d5db"))
        else:
            fig.add_artist(figure_rect((px0, py0 + ph - 1, pw, 1), "#d1d5db"))

        sections: list[list[list[tuple]]] = [[
            *[[(0, _fit(part, COLUMN_CHARS), "title" if i == 0 else "unit")]
              for i, part in enumerate(title.split(" · ")[:2])],
            [(0, "t", "label"), (3, ("t", 10), "field")],
            [(0, ("target", COLUMN_CHARS), "field")],
            [(0, "ρ", "label"), (3, ("rho", 9), "field"), (13, "m", "unit")],
            [(0, "α", "label"), (3, ("alpha", 9), "field"), (13, "rad", "unit")],
            [(0, "η", "label"), (3, ("eta", 9), "field"), (13, "rad", "unit")],
        ], [
            [(0, "wheels  rad/s", "label"), (15, f"±{max_wheel_speed:.2f}"[:8], "unit")],
            [(0, "L", "label"), (2, "req", "unit"), (6, ("reqL", 6), "field"), (13, "app", "unit"),
             (17, ("appL", 6), "field")],
            [(0, ("L", 0), "bar")],
            [(0, "R", "label"), (2, "req", "unit"), (6, ("reqR", 6), "field"), (13, "app", "unit"),
             (17, ("appR", 6), "field")],
            [(0, ("R", 0), "bar")],
            [(0, ("status", COLUMN_CHARS), "field")],
        ]]
        sections.append([[(0, item, "legend")] for item in legend])

        col_w = COLUMN_CHARS * cw
        top = py0 + ph - pad  # display y of the top of the first line
        placed: list[tuple[int, int, list]] = []
        if lay.panel == "side":
            y = top
            for si, sec in enumerate(sections):
                if si and y - (len(sec) + 1) * ch < py0 + pad:
                    break  # no room: leave the legend out
                if si:
                    y -= ch
                for line in sec:
                    placed.append((px0 + pad, y - ch, line))
                    y -= ch
        else:
            for ci, sec in enumerate(sections[:lay.columns]):
                x, y = px0 + pad + ci * (col_w + 2 * pad), top
                for line in sec:
                    if y - ch < py0 + pad // 2:
                        break
                    placed.append((x, y - ch, line))
                    y -= ch
        for x, ybot, line in placed:
            for offset, content, kind in line:
                xx = x + offset * cw
                if kind in ("label", "unit", "title"):
                    fig.text(xx, ybot + baseline, content, transform=None, fontfamily=MONO,
                             fontsize=lay.font_px * PT, ha="left", va="baseline",
                             color=COLORS["muted"] if kind == "unit" else COLORS["text"],
                             fontweight="bold" if kind == "title" else "normal")
                elif kind == "field":
                    key, chars = content
                    self.fields.append(Field(key, lay.height - (ybot + ch), xx, chars))
                elif kind == "bar":
                    bar_h = max(4, int(round(ch * 0.42)))
                    b0 = ybot + (ch - bar_h) // 2
                    x_start, x_end = xx + 2 * cw, x + col_w - cw
                    fig.add_artist(figure_rect((x_start, b0, x_end - x_start, bar_h), COLORS["track"]))
                    mid = (x_start + 1 + x_end - 1) // 2
                    fig.add_artist(figure_rect((mid, b0 - 2, 1, bar_h + 4), COLORS["muted"]))
                    self.bars.append(Bar(content[0], lay.height - (b0 + bar_h) + 1, lay.height - b0 - 1,
                                         x_start + 1, x_end - 1))
                elif kind == "legend":
                    self._legend_entry(xx, ybot, content)

    def _legend_entry(self, x: int, ybot: int, item: tuple) -> None:
        from matplotlib.lines import Line2D

        style, color, text = item
        lay = self.layout
        cw, ch = lay.cell

        def px(pixels: float) -> float:
            return px_to_pt(pixels, self.ui)

        yc = ybot + ch / 2
        xs = [x + 0.3 * cw, x + 2.7 * cw]
        if style == "line":
            art = Line2D(xs, [yc, yc], transform=None, color=color, linewidth=px(2.4), solid_capstyle="round")
        elif style == "dash":
            art = Line2D(xs, [yc, yc], transform=None, color=color, linewidth=px(1.6), linestyle=(0, (4, 2.5)))
        else:
            marker = {"ring": "o", "ring2": "o", "plus": "+", "x": "x", "ghost": "o"}[style]
            art = Line2D([sum(xs) / 2], [yc], transform=None, linestyle="none", marker=marker,
                         markersize=px(8.5 if style == "ring2" else 8), markerfacecolor="none", markeredgecolor=color,
                         markeredgewidth=px(2.2 if style in ("ring2", "x", "plus") else 1.3))
        self.figure.add_artist(art)
        self.figure.text(x + 4 * cw, ybot + self.baseline, text, transform=None, fontfamily=MONO,
                         fontsize=lay.font_px * PT, ha="left", va="baseline", color=COLORS["text"])

    # -- per frame

    def capture(self, buf: np.ndarray) -> None:
        """Keep the static pixels under the bars, from the freshly drawn figure ``buf`` (H×W×4)."""
        for bar in self.bars:
            bar.saved = buf[bar.row0 - 2:bar.row1 + 2, bar.col0 - 1:bar.col1 + 1].copy()
            bar.shown = None  # not drawn yet

    def write(self, buf: np.ndarray, values: dict[str, tuple[str, str]]) -> list[Rect]:
        """Write each field's (text, colour) into ``buf``; returns the rectangles that changed
        (the panel is not restored between frames, so an unchanged field is left alone, and of a
        changed one in the same colour only the span of characters that differ is written: each
        glyph tile fills its cell, so the pixels are those of writing the whole field)."""
        atlas = self.atlas
        changed = []
        for i, f in enumerate(self.fields):
            value, color = values[f.key]
            value = value[:f.chars].ljust(f.chars)
            old = self._written.get(i)
            if old == (value, color):
                continue
            a, b = 0, len(value)
            if old is not None and old[1] == color:
                differ = [k for k, (x, y) in enumerate(zip(value, old[0])) if x != y]
                a, b = differ[0], differ[-1] + 1
            atlas.put(buf, f.row, f.col + a * atlas.cell_w, value[a:b], color)
            self._written[i] = (value, color)
            changed.append((f.row, f.row + atlas.cell_h, f.col + a * atlas.cell_w, f.col + b * atlas.cell_w))
        return changed

    def draw_bars(self, buf: np.ndarray, requested: np.ndarray, applied: np.ndarray, saturated: np.ndarray,
                  limit: float, colors: dict[str, np.ndarray]) -> list[Rect]:
        """The wheel bars: applied speed as a fill, requested as a tick, both as a fraction of
        ``limit`` [rad/s]; ``colors`` maps palette names to RGBA. A bar that would look the same
        is left alone. Returns the rectangles touched."""
        touched = []
        for bar in self.bars:
            i = 0 if bar.key == "L" else 1
            mid = (bar.col0 + bar.col1) // 2
            half = (bar.col1 - bar.col0) // 2
            a = float(np.clip(applied[i] / limit, -1.0, 1.0)) if limit > 0 and math.isfinite(applied[i]) else 0.0
            end = mid + int(round(a * half))
            lo, hi = (end, mid) if end < mid else (mid + 1, end + 1)
            q = float(np.clip(requested[i] / limit, -1.0, 1.0)) if limit > 0 and math.isfinite(requested[i]) else 0.0
            tick = min(max(mid + int(round(q * half)), bar.col0), bar.col1 - 2)
            shown = (lo, hi, tick, bool(saturated[i]))
            if shown == bar.shown:
                continue
            buf[bar.row0 - 2:bar.row1 + 2, bar.col0 - 1:bar.col1 + 1] = bar.saved
            if hi > lo:
                buf[bar.row0:bar.row1, lo:hi] = colors["warn" if saturated[i] else "bar"]
            buf[bar.row0 - 2:bar.row1 + 2, tick:tick + 2] = colors["warn" if saturated[i] else "text"]
            bar.shown = shown
            touched.append(bar.rect)
        return touched


def command_row(trajectory: "Trajectory", row: int) -> int:
    """The row whose request is shown at ``row``: the last row of a record is the state reached, with
    no command of its own yet, so it shows the command that brought the robot there."""
    return row - 1 if row == len(trajectory) - 1 and row > 0 else row


def readout_values(trajectory: "Trajectory", row: int, time: float, pose: np.ndarray, goal: Pose,
                   waypoints: np.ndarray, current: int, end: float,
                   position_tolerance: float = 0.0) -> dict[str, tuple[str, str]]:
    """Each field's (text, colour) at ``time`` [s] (row ``row``, ``pose`` there): ``current`` is
    the index of the waypoint being driven to, ``end`` the time of the run's last row [s]. The
    bearing α is left out (—) within ``position_tolerance`` [m] of the reference: it means nothing there."""
    tr = trajectory
    text, warn, muted, ok = COLORS["text"], COLORS["warn"], COLORS["muted"], COLORS["ok"]
    target = tr.target[row]
    known = bool(np.isfinite(target[:2]).all())
    ref = Pose(*target) if known else goal
    rho, alpha, eta = pose_errors(Pose(*pose), ref)
    if not math.isfinite(ref.theta):
        eta = math.nan
    if rho <= position_tolerance:
        alpha = math.nan
    k = len(waypoints)
    wp = current
    if known and k and wp < k and math.hypot(waypoints[wp, 0] - target[0],
                                             waypoints[wp, 1] - target[1]) < 1e-3:
        what = f"→ waypoint {wp + 1}/{k}"
    elif known and math.hypot(target[0] - goal.x, target[1] - goal.y) >= 1e-3:
        what = f"→ target ({target[0]:.2f}, {target[1]:.2f})"
    else:
        what = "→ goal"
    c = command_row(tr, row)
    req, app, sat = tr.requested[c], tr.applied[row], tr.saturated[c]
    status, status_color = "", text
    outcome = (tr.meta or {}).get("outcome")
    if row == len(tr) - 1 and time >= end and isinstance(outcome, str) and outcome:
        status = outcome
        good = outcome.lower().startswith(("reach", "success", "goal", "ok", "pass", "done"))
        status_color = ok if good else warn
    elif tr.bumped[row]:
        status, status_color = "● contact", warn
    elif tr.slip[row].any():
        status, status_color = "wheel slip " + "".join("LR"[i] for i in range(2) if tr.slip[row, i]), warn
    elif sat.any():
        status, status_color = "saturated " + "".join("LR"[i] for i in range(2) if sat[i]), warn

    def num(v: float, fmt: str, width: int) -> str:
        return (format(v, fmt) if math.isfinite(v) else "—").rjust(width)[:width]

    return {
        "t": (num(time, ".2f", 8) + " s", text),
        "target": (what, muted),
        "rho": (num(rho, ".3f", 9), text),
        "alpha": (num(alpha, "+.3f", 9), text),
        "eta": (num(eta, "+.3f", 9), text),
        "reqL": (num(req[0], "+.2f", 6), warn if sat[0] else text),
        "reqR": (num(req[1], "+.2f", 6), warn if sat[1] else text),
        "appL": (num(app[0], "+.2f", 6), text),
        "appR": (num(app[1], "+.2f", 6), text),
        "status": (status, status_color),
    }
