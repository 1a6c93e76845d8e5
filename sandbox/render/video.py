"""Videos of a run: MP4 (H.264 through the ffmpeg that imageio-ffmpeg ships) and GIF (Pillow).

Video time follows simulated time: frame k shows simulated time t₀ + k·speedup/fps, the last
frame clamped to the end of the run so that it shows the final state. Frames are streamed raw
into ffmpeg's stdin (no PNG round trips, no temporary files), so drawing and encoding overlap. For MP4 they go as I420 that the renderer keeps up to date by converting
only the regions that changed (ffmpeg's own RGB→YUV conversion of every whole frame costs
about as much as the H.264 encoding itself). Output is deterministic: two renders of the same run are
byte-identical (fixed encoder threads, bit-exact muxing, no creation time).
"""

from __future__ import annotations

import base64
import math
import os
import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator

import numpy as np

from ..progress import Progress

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import Trajectory
    from ..world import World
    from .frame import FrameRenderer

__all__ = [
    "FFmpegWriter", "Html5Video", "Progress", "TRANSPARENT", "VIDEO_SUFFIXES", "ffmpeg_command", "frame_count",
    "frame_times", "gif_durations", "gif_palette", "iter_frames", "render_html5_video", "render_video",
    "save_frames_png",
]


VIDEO_SUFFIXES = (".mp4", ".gif")


# --- timing --------------------------------------------------------------------------------------


def frame_count(duration: float, fps: float = 30.0, speedup: float = 1.0) -> int:
    """Frames for ``duration`` [s] of simulated time: ⌈duration·fps/speedup⌉ + 1 (both ends shown)."""
    _check_rate(fps, speedup)
    return int(math.ceil(duration * fps / speedup - 1e-9)) + 1 if duration > 0 else 1


def frame_times(trajectory: "Trajectory", fps: float = 30.0, speedup: float = 1.0) -> np.ndarray:
    """Simulated time [s] of each video frame: t₀ + k·speedup/fps, the last clamped to the run's end."""
    t = np.asarray(trajectory.t, dtype=float)
    if not len(t):
        raise ValueError("cannot render an empty trajectory (no rows)")
    n = frame_count(float(t[-1] - t[0]), fps, speedup)
    times = np.minimum(t[0] + np.arange(n) * (speedup / fps), t[-1])
    times[-1] = t[-1]  # the final frame shows the final state (and the outcome), whatever the rounding
    return times


def _check_rate(fps: float, speedup: float) -> None:
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"expected fps > 0, got {fps}")
    if not (math.isfinite(speedup) and speedup > 0):
        raise ValueError(f"expected speedup > 0, got {speedup}")


def gif_durations(n: int, fps: float) -> list[int]:
    """Per-frame GIF delays [ms], multiples of 10 ms whose running sum tracks k/fps."""
    edges = [int(round(100.0 * k / fps)) * 10 for k in range(n + 1)]
    return [max(10, b - a) for a, b in zip(edges, edges[1:])]


# --- frames --------------------------------------------------------------------------------------


def _renderer(world: "World", trajectory: "Trajectory", size: tuple[int, int], options: dict) -> "FrameRenderer":
    from .frame import FrameRenderer

    return FrameRenderer(world, trajectory, size=size, **options)


def iter_frames(world: "World", trajectory: "Trajectory", fps: float = 30.0, speedup: float = 1.0,
                size: tuple[int, int] = (800, 600), **options: Any) -> Iterator[np.ndarray]:
    """The video's frames as (H, W, 3) uint8 arrays, in order (``options`` go to FrameRenderer)."""
    renderer = _renderer(world, trajectory, size, options)
    for t in frame_times(trajectory, fps, speedup):
        yield renderer.frame(float(t))


def save_frames_png(world: "World", trajectory: "Trajectory", out_dir: str | Path, fps: float = 30.0,
                    speedup: float = 1.0, size: tuple[int, int] = (800, 600), progress: bool = False, *,
                    prefix: str = "frame_", compress_level: int = 1, **options: Any) -> list[Path]:
    """Write the video's frames as ``out_dir/frame_00000.png``…; returns the paths in order."""
    from PIL import Image

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    times = frame_times(trajectory, fps, speedup)
    renderer = _renderer(world, trajectory, size, options)
    bar = Progress(len(times), f"{out_dir.name}/", progress)
    digits = max(5, len(str(len(times) - 1)))
    paths = []
    for k, t in enumerate(times):
        path = out_dir / f"{prefix}{k:0{digits}d}.png"
        Image.fromarray(renderer.frame(float(t))).save(path, compress_level=compress_level)
        paths.append(path)
        bar.update()
    bar.close()
    return paths


# --- MP4 through ffmpeg --------------------------------------------------------------------------


def ffmpeg_command(out_path: str | Path, size: tuple[int, int], fps: float, *, crf: int = 23,
                   preset: str = "veryfast", threads: int = 2, pix_fmt: str = "yuv420p") -> list[str]:
    """The ffmpeg command that encodes raw frames from stdin into an H.264 MP4.

    ``pix_fmt`` is the input: "yuv420p" (I420, BT.709 limited range, as
    :meth:`FrameRenderer.frame_yuv420` gives) or "rgba" (converted by ffmpeg). ``threads`` is
    fixed (not "auto") so that the bytes do not depend on the machine's cores; bit-exact flags,
    no metadata and no creation time make two encodes byte-identical.
    """
    import imageio_ffmpeg

    width, height = size
    rate = Fraction(fps).limit_denominator(1001)
    tags = "setparams=colorspace=bt709:color_primaries=bt709:color_trc=bt709:range=tv"
    convert = "" if pix_fmt == "yuv420p" else "scale=out_color_matrix=bt709:out_range=tv,"
    return [
        imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-y",
        "-f", "rawvideo", "-pix_fmt", pix_fmt, "-s", f"{width}x{height}", "-framerate", str(rate), "-i", "pipe:0",
        "-an", "-vf", convert + tags, "-c:v", "libx264", "-preset", preset,
        "-crf", str(crf), "-pix_fmt", "yuv420p", "-threads", str(threads),
        "-fflags", "+bitexact", "-flags:v", "+bitexact", "-map_metadata", "-1", "-movflags", "+faststart",
        "-f", "mp4", str(out_path),
    ]


class FFmpegWriter:
    """Streams raw frames into ffmpeg's stdin, each straight from the caller's buffer: no copy and
    no thread. The 1 MiB pipe and ffmpeg's own frame queue let the caller draw the next frame
    while ffmpeg's process encodes this one; a writer thread would overlap only the pipe copy
    and costs more CPU than it saves (a copy per frame and GIL hand-offs: measured 0.2–0.7 ms
    per frame on 2 busy cores)."""

    def __init__(self, command: list[str], frame_bytes: int):
        self.frame_bytes = frame_bytes
        self.log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self.log,
                                     bufsize=0)
        self.fd = self.proc.stdin.fileno()
        try:  # a 1 MiB pipe (Linux) holds a whole frame: fewer wake-ups per frame
            import fcntl

            fcntl.fcntl(self.fd, 1031, 1 << 20)  # F_SETPIPE_SZ
        except (ImportError, OSError, AttributeError):
            pass
        self.error: BaseException | None = None

    def write(self, frame: np.ndarray) -> None:
        """Write one frame of uint8 pixels; returns once the pipe holds it (the caller may then reuse its buffer)."""
        if frame.nbytes != self.frame_bytes:
            raise ValueError(f"expected a frame of {self.frame_bytes} bytes, got {frame.nbytes}")
        if self.error is not None:
            self.close()
        view = memoryview(np.ascontiguousarray(frame)).cast("B")
        try:
            while view:
                view = view[os.write(self.fd, view):]
        except OSError as exc:  # ffmpeg died (a broken pipe): its message says why
            self.error = exc
            self.close()

    def close(self) -> None:
        """Finish the stream, wait for ffmpeg, raise with its message if it failed."""
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        code = self.proc.wait()
        self.log.seek(0)
        message = self.log.read().decode("utf-8", "replace").strip()
        self.log.close()
        if code != 0 or self.error is not None:
            raise RuntimeError(f"ffmpeg failed (exit code {code}): {message or self.error}")

    def abort(self) -> None:
        """Stop ffmpeg without waiting for the remaining frames (on an exception)."""
        try:
            self.proc.kill()
        except OSError:
            pass
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        self.proc.wait()
        self.log.close()


def _write_mp4(renderer: "FrameRenderer", times: np.ndarray, out_path: Path, fps: float, bar: Progress,
               crf: int, preset: str, threads: int) -> None:
    width, height = renderer.size
    if width % 2 or height % 2:
        raise ValueError(f"expected an even width and height for H.264 (yuv420p), got {width}×{height}")
    writer = FFmpegWriter(ffmpeg_command(out_path, renderer.size, fps, crf=crf, preset=preset, threads=threads),
                          width * height * 3 // 2)
    try:
        for t in times:
            writer.write(renderer.frame_yuv420(float(t)))  # only what moved is converted from RGB
            bar.update()
    except BaseException:
        writer.abort()
        raise
    writer.close()


# --- GIF through Pillow --------------------------------------------------------------------------


TRANSPARENT = 255  # palette index kept free: "unchanged since the last frame"


def gif_palette(samples: list[np.ndarray], colors: int = 255):
    """A fixed palette image (Pillow "P") for all frames, from a few sample frames (H×W×3) and a
    swatch of every renderer colour (so that e.g. the contact red is there even if no sample
    shows it). 255 colours, so that index 255 is free to mean "unchanged" in delta frames.
    """
    from PIL import Image

    from .frame import COLORS, _rgba

    width = samples[0].shape[1]
    swatch = np.repeat(np.array([_rgba(c)[:3] for c in COLORS.values()], dtype=np.uint8), 64, axis=0)
    swatch = np.resize(swatch, (max(1, len(swatch) // width + 1) * width, 3)).reshape(-1, width, 3)
    stack = Image.fromarray(np.concatenate(list(samples) + [swatch], axis=0))
    return stack.quantize(colors=colors, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)


def _write_gif(renderer: "FrameRenderer", times: np.ndarray, out_path: Path, fps: float, bar: Progress,
               loop: int) -> None:
    """Stream a GIF: one global palette; each later frame is cropped to what changed since the
    previous one, with the unchanged pixels inside the crop transparent (they compress to little)."""
    from PIL import GifImagePlugin, Image

    n = len(times)
    picks = sorted({int(round(i)) for i in np.linspace(0, n - 1, min(n, 6))})
    palette = gif_palette([renderer.frame(float(times[i])) for i in picks])
    pal_bytes = palette.getpalette()[:3 * 256]
    durations = gif_durations(n, fps)
    with open(out_path, "wb") as fh:
        previous: np.ndarray | None = None
        pending: list | None = None  # [image, offset, duration, transparent]: written when the next differs

        def flush() -> None:
            if pending is None:
                return
            image, offset, duration, transparent = pending
            params: dict[str, Any] = dict(duration=duration, disposal=1)
            if transparent:
                params["transparency"] = TRANSPARENT
            for chunk in GifImagePlugin.getdata(image, offset=offset, **params):
                fh.write(chunk)

        for k, t in enumerate(times):
            frame = Image.fromarray(renderer.frame(float(t))).quantize(palette=palette, dither=Image.Dither.NONE)
            index = np.asarray(frame)
            if previous is None:
                header, _ = GifImagePlugin.getheader(frame, info={"loop": loop, "duration": durations[k]})
                for chunk in header:
                    fh.write(chunk)
                pending = [frame, (0, 0), durations[k], False]
            else:
                changed = index != previous
                if not changed.any():
                    pending[2] += durations[k]  # type: ignore[index]
                else:
                    flush()
                    rows = np.flatnonzero(changed.any(axis=1))
                    cols = np.flatnonzero(changed.any(axis=0))
                    r0, r1, c0, c1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
                    crop = index[r0:r1, c0:c1].copy()
                    crop[~changed[r0:r1, c0:c1]] = TRANSPARENT
                    delta = Image.fromarray(crop)
                    delta.putpalette(pal_bytes)
                    pending = [delta, (c0, r0), durations[k], True]
            previous = index
            bar.update()
        flush()
        fh.write(b";")


# --- the entry point -----------------------------------------------------------------------------


def render_video(world: "World", trajectory: "Trajectory", out_path: str | Path, fps: float = 30.0,
                 speedup: float = 1.0, size: tuple[int, int] = (800, 600), progress: bool = True, *,
                 crf: int = 23, preset: str = "veryfast", threads: int = 2, loop: int = 0,
                 **options: Any) -> Path:
    """Render a run to ``out_path``: MP4 (H.264) or GIF, chosen by the suffix.

    ``fps`` is the video frame rate [1/s]; ``speedup`` is simulated seconds per video second;
    ``size`` is (width, height) [px] (even numbers for MP4). ``crf``/``preset``/``threads`` tune
    libx264; ``loop`` is the GIF loop count (0 = forever). Other ``options`` go to
    :class:`~sandbox.render.frame.FrameRenderer` (``readout``, ``trail``, ``estimate``).
    Returns the path written.
    """
    out_path = Path(out_path)
    suffix = out_path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"{out_path}: expected a video file ending in {' or '.join(VIDEO_SUFFIXES)}")
    times = frame_times(trajectory, fps, speedup)
    renderer = _renderer(world, trajectory, size, options)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    bar = Progress(len(times), out_path.name, progress)
    try:
        if suffix == ".mp4":
            _write_mp4(renderer, times, out_path, fps, bar, crf, preset, threads)
        else:
            _write_gif(renderer, times, out_path, fps, bar, loop)
    finally:
        bar.close()
        renderer.close()
    return out_path


# --- notebooks -----------------------------------------------------------------------------------


class Html5Video:
    """An MP4 held in memory that Jupyter shows as an HTML5 ``<video>`` (base64 data URI)."""

    def __init__(self, mp4: bytes, size: tuple[int, int], autoplay: bool = False, loop: bool = True):
        self.mp4, self.size, self.autoplay, self.loop = mp4, size, autoplay, loop

    @property
    def html(self) -> str:
        data = base64.b64encode(self.mp4).decode("ascii")
        flags = " ".join(f for f, on in (("autoplay muted", self.autoplay), ("loop", self.loop)) if on)
        return (f'<video width="{self.size[0]}" height="{self.size[1]}" controls playsinline {flags}>'
                f'<source type="video/mp4" src="data:video/mp4;base64,{data}"></video>')

    def _repr_html_(self) -> str:
        return self.html

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_bytes(self.mp4)
        return path


def render_html5_video(world: "World", trajectory: "Trajectory", fps: float = 30.0, speedup: float = 1.0,
                       size: tuple[int, int] = (640, 480), progress: bool = False, *, autoplay: bool = False,
                       **kwargs: Any) -> Html5Video:
    """Render an MP4 in memory for a notebook: ``render_html5_video(world, run)`` in a cell shows it."""
    fd, name = tempfile.mkstemp(suffix=".mp4")
    os.close(fd)
    try:
        render_video(world, trajectory, name, fps=fps, speedup=speedup, size=size, progress=progress, **kwargs)
        return Html5Video(Path(name).read_bytes(), size, autoplay=autoplay)
    finally:
        os.unlink(name)
