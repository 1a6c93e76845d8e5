"""The class report's figure: a histogram of the scores beside the pass rate of each test.

Reads only the class summary (:class:`sandbox.grading.class_report.ClassSummary`) and the
scores; drawn with ``Figure`` + ``FigureCanvasAgg`` (no pyplot).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from ._style import COLORS

__all__ = ["BINS", "save_class_figure"]

if TYPE_CHECKING:
    from ..grading.class_report import ClassSummary

BINS = 10  # histogram bars across 0 … the maximum score


def save_class_figure(summary: "ClassSummary", scores: Sequence[float], out_path: str | Path, dpi: int = 100) -> Path:
    """Draw the class figure to ``out_path`` (PNG) and return the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    rows = max(len(summary.tests), 1)
    fig = Figure(figsize=(11, max(3.6, 1.2 + 0.36 * rows)), dpi=dpi, facecolor=COLORS["figure"])
    FigureCanvasAgg(fig)
    scores_ax, tests_ax = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.2]})

    top = summary.max_score or 1.0
    scores_ax.hist(list(scores), bins=BINS, range=(0.0, top), color=COLORS["trail"], edgecolor=COLORS["figure"])
    for value, style in ((summary.median, "-"), (summary.q1, ":"), (summary.q3, ":")):
        scores_ax.axvline(value, color=COLORS["goal"], linestyle=style, linewidth=1.5)
    scores_ax.set_xlim(0.0, top)
    scores_ax.set_xlabel(f"score (of {top:g}); solid line: median, dotted: quartiles")  # no legend over the bars
    scores_ax.set_ylabel("submissions")
    scores_ax.yaxis.get_major_locator().set_params(integer=True)
    scores_ax.set_title(f"{summary.count} submissions: mean {summary.mean:g}, median {summary.median:g}")

    names = [t.name for t in summary.tests]
    rates = [100.0 * t.rate for t in summary.tests]
    positions = list(range(len(names)))[::-1]  # the lab's first test on top
    tests_ax.barh(positions, rates, color=COLORS["start"])
    for y, t in zip(positions, summary.tests):
        tests_ax.text(min(100.0 * t.rate + 1.5, 88.0), y, f"{t.passed}/{t.total}", va="center", fontsize=9,
                      color=COLORS["text"])
    tests_ax.set_yticks(positions, names)
    tests_ax.set_xlim(0.0, 100.0)
    tests_ax.set_xlabel("passed [%]")
    tests_ax.set_title("pass rate per test")
    for ax in (scores_ax, tests_ax):
        ax.set_facecolor(COLORS["panel"])
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    fig.tight_layout()
    fig.savefig(out_path, dpi=dpi, format="png")
    return out_path
