"""Jupyter helpers: a run that displays itself over the course it was driven on.

A :class:`~sandbox.trajectory.Trajectory` already shows itself as its run summary figure, but it
only knows its world file by name, so the figure has that file's own start and goal. A lab course
often moves them (lab 3 starts at (1.0, 0.5) in the empty world, whose file says (0.3, 0.3)).
:func:`show` draws the figure over the course's world instead, and puts the outcome above it::

    from sandbox.labs import load_lab, run_lab_course
    from sandbox.render.notebook import show
    run = run_lab_course(3)
    show(run)                                   # outcome and message, then the summary figure
    show(run).video(speedup=8, size=(320, 240))  # an inline HTML5 video
    show(run).frame(100)                        # a PIL image of control tick 100

Nothing here imports IPython: the objects only have ``_repr_*_`` methods, which Jupyter calls.
"""

from __future__ import annotations

import base64
import html
import io
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..labs import Lab
    from ..world import World
    from .video import Html5Video


__all__ = ["PngImage", "RunView", "course_world", "figure_png", "plan_image", "show"]


class PngImage:
    """PNG bytes that Jupyter shows inline (``_repr_png_``); ``save(path)`` writes them."""

    def __init__(self, data: bytes):
        self.data = bytes(data)

    def _repr_png_(self) -> bytes:
        return self.data

    def save(self, path) -> Any:
        from pathlib import Path

        path = Path(path)
        path.write_bytes(self.data)
        return path

    def __repr__(self) -> str:
        return f"<PngImage, {len(self.data)} bytes>"


def figure_png(fig: "Figure", dpi: float | None = None) -> bytes:
    """A matplotlib Figure (with any canvas, no pyplot needed) as PNG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi if dpi is not None else fig.dpi)
    return buf.getvalue()


def course_world(lab: "Lab | int | str", courses: str | None = None, index: int | None = None) -> "World":
    """The world of one course of a lab (default: the one ``run_lab(lab)`` drives), with the
    course's start, goal and robot applied."""
    from ..labs import load_lab

    lab = load_lab(lab)
    course_set = lab.course_set(courses or lab.run_courses)
    return course_set.runs[lab.run_index if index is None else index].world


def plan_image(world: "World", plan_result: Any, *, width: float = 6.0, dpi: int = 80) -> PngImage:
    """:func:`sandbox.render.plan.plan_figure` as an inline image."""
    from .plan import plan_figure

    return PngImage(figure_png(plan_figure(world, plan_result, width=width, dpi=dpi)))


class RunView:
    """A run for a notebook: a :class:`~sandbox.labs.LabRun`, a
    :class:`~sandbox.runner.RunResult` or a :class:`~sandbox.trajectory.Trajectory`, with the
    world it was driven in (a LabRun knows its course; otherwise pass ``world``, or the world
    file named in the trajectory's metadata is used).

    Displays as a one-line header (outcome and message) above the run summary figure.
    """

    def __init__(self, run: Any, world: "World | None" = None, *, dpi: int = 72):
        course = getattr(run, "course", None)
        result = getattr(run, "result", run) if course is not None else run
        if course is not None and result is None:
            raise ValueError(f"the run has no result: {getattr(run, 'error', None) or 'it failed'}")
        trajectory = getattr(result, "trajectory", result)
        if not hasattr(trajectory, "pose"):
            raise TypeError(f"expected a LabRun, RunResult or Trajectory, got {type(run).__name__}")
        if world is None and course is not None:
            world = course.world
        if world is None:
            from .summary import world_for

            world = world_for(trajectory)
        self.run, self.result, self.trajectory, self.world = run, result, trajectory, world
        self.label = getattr(course, "label", "") or (trajectory.meta or {}).get("course", "")
        self.dpi = dpi
        self._png: bytes | None = None

    # -- what the run says about itself

    @property
    def outcome(self) -> str:
        return getattr(self.result, "outcome", "") or str((self.trajectory.meta or {}).get("outcome", ""))

    @property
    def message(self) -> str:
        return getattr(self.result, "message", "")

    def header(self) -> str:
        meta = self.trajectory.meta or {}
        where = " · ".join(str(p) for p in (f"lab {meta['lab']}" if "lab" in meta else "", self.label,
                                             getattr(self.world, "name", "")) if p)
        text = ": ".join(p for p in (where, self.outcome) if p)
        return f"{text} — {self.message}" if self.message else text

    # -- pictures

    def summary_png(self) -> bytes:
        """The run summary figure over this world, as PNG bytes (cached)."""
        if self._png is None:
            from dataclasses import replace

            from .summary import summary_png_bytes

            trajectory, outcome = self.trajectory, getattr(self.result, "outcome", "")
            if outcome and not (trajectory.meta or {}).get("outcome"):  # e.g. lab 1 and 2 runs: the title says it
                trajectory = replace(trajectory, meta={**(trajectory.meta or {}), "outcome": outcome})
            self._png = summary_png_bytes(trajectory, self.world, dpi=self.dpi)
        return self._png

    def summary(self) -> PngImage:
        return PngImage(self.summary_png())

    def frame(self, at: int | float = -1, size: tuple[int, int] = (480, 360), **options: Any):
        """One frame as a PIL image: ``at`` an int is a trajectory row (negative from the end),
        a float a simulated time [s]."""
        from PIL import Image

        from .frame import FrameRenderer

        if isinstance(at, int) and at < 0:
            at = max(0, len(self.trajectory) + at)
        renderer = FrameRenderer(self._world(), self.trajectory, size, **options)
        try:
            return Image.fromarray(renderer.frame(at))
        finally:
            renderer.close()

    def video(self, fps: float = 15.0, speedup: float = 8.0, size: tuple[int, int] = (320, 240),
              **options: Any) -> "Html5Video":
        """The run as an inline HTML5 video (small and fast by default)."""
        from .video import render_html5_video

        return render_html5_video(self._world(), self.trajectory, fps=fps, speedup=speedup, size=size, **options)

    def _world(self) -> "World":
        if self.world is None:
            raise ValueError("this run does not name its world: pass world= to show()")
        return self.world

    # -- Jupyter

    def _repr_png_(self) -> bytes:
        return self.summary_png()

    def _repr_html_(self) -> str:
        data = base64.b64encode(self.summary_png()).decode("ascii")
        return (f'<div style="font-family: sans-serif; margin-bottom: 4px">{html.escape(self.header())}</div>'
                f'<img src="data:image/png;base64,{data}" alt="run summary">')

    def __repr__(self) -> str:
        return f"<RunView {self.header()}>"


def show(run: Any, world: "World | None" = None, **kw: Any) -> RunView:
    """A :class:`RunView` of ``run``: the last expression of a cell, it displays itself."""
    return RunView(run, world, **kw)
