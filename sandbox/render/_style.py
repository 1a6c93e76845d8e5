"""How frames look: the colour palette, the font and the pixel ↔ point conversion (no matplotlib import)."""

from __future__ import annotations

import numpy as np

DPI = 100
PT = 72.0 / DPI  # points per pixel at DPI
MONO = "DejaVu Sans Mono"  # ships with matplotlib; advance 1233/2048 em
MONO_ADVANCE = 1233 / 2048

# Colours chosen to stay apart for common colour-vision deficiencies and to survive
# yuv420p chroma subsampling and GIF palettes.
COLORS: dict[str, str] = {
    "figure": "#ffffff",
    "panel": "#f3f4f6",
    "floor": "#fbfaf6",
    "grid": "#ebe9e2",
    "wall": "#2b2f33",
    "obstacle": "#5f6b75",
    "obstacle_edge": "#3a424a",
    "box": "#d9a441",
    "box_edge": "#7d5a12",
    "start": "#2a9d5c",
    "goal": "#c2185b",
    "path": "#7b61ff",
    "waypoint": "#7b61ff",
    "current": "#00a6a6",
    "target": "#00a6a6",
    "trail": "#1f6fb4",
    "slip": "#ff9e1b",
    "robot": "#e8590c",
    "robot_edge": "#1d1d1d",
    "wheel": "#1d1d1d",
    "heading": "#ffffff",
    "bump": "#d00000",
    "contact": "#d00000",
    "estimate": "#555555",
    "text": "#1d1d1d",
    "muted": "#6b7280",
    "warn": "#c62828",
    "ok": "#2a9d5c",
    "track": "#dcdfe4",
    "bar": "#1f6fb4",
}


def rgba(color: str) -> np.ndarray:
    """A matplotlib colour → RGBA uint8 (4,)."""
    from matplotlib.colors import to_rgba

    return np.round(np.array(to_rgba(color)) * 255).astype(np.uint8)


def ui_scale(width: int, height: int) -> float:
    """The frame's size relative to 800×600 (the smaller of the two ratios)."""
    return min(width / 800.0, height / 600.0)


def px_to_pt(pixels: float, ui: float) -> float:
    """A size given in pixels at 800×600, as points at a frame of scale ``ui`` (never below 55 %)."""
    return pixels * PT * max(ui, 0.55)
