"""ROS ``map_server`` maps (a YAML file and its PGM/PNG image) → a :class:`~sandbox.world.World`.

A ROS map is an occupancy image plus a YAML file that places it in the world::

    image: rosmap_demo.pgm          # path relative to the YAML file (PGM, PNG, ...)
    mode: trinary                   # optional: trinary (default) or scale
    resolution: 0.025               # [m] per cell (pixel)
    origin: [0.0, 0.0, 0.0]         # [x, y, yaw]: the lower-left corner of the lower-left pixel
    negate: 0                       # optional: 1 swaps black and white
    occupied_thresh: 0.65           # optional: occupied if p > this
    free_thresh: 0.196              # optional: free if p < this

Cells are classified exactly as ``map_server`` does: the colour channels of a pixel are averaged
to ``v`` (0…255, alpha excluded), ``p = (255 − v)/255`` (``p = v/255`` with ``negate: 1``), and a
cell is **occupied** if ``p > occupied_thresh``, **free** if ``p < free_thresh``, and **unknown**
otherwise (ROS's grey 205 is unknown with the default thresholds). The sandbox needs solid
obstacles, so **unknown cells are treated as occupied** (the safe choice: nobody drives into
unmapped space); ``unknown_is_occupied=False`` makes them free. In ``scale`` mode the cells
between the thresholds carry a graded occupancy in ROS; here they count as unknown too, and a
pixel with alpha below 255 is unknown (as in ``map_server``).

Row 0 of the image is the *top* of the map (largest y): image row ``r``, column ``c`` covers
``x ∈ [x0 + c·res, x0 + (c+1)·res]``, ``y ∈ [y0 + (H−1−r)·res, y0 + (H−r)·res]``. A non-zero
yaw in ``origin`` is refused (most ROS tools ignore it too). The arena bounds are the map's
extent; occupied cells are merged into few axis-aligned ``rect`` obstacles (runs of cells along
each row, merged downwards while a run repeats exactly), and the world is built through
:func:`~sandbox.world.world_from_dict`, so the physics, the planner and the validation all see
the same obstacles as for a TOML world.

Start, goal and the rest of a world file that a ROS map lacks come from the arguments of
:func:`load_ros_map` or from an optional ``sandbox:`` mapping in the same YAML file, which ROS
tools ignore (keys: ``name``, ``description``, ``robot``, ``start``, ``goal``, ``waypoints``,
``settings``, with the same meaning and units as in a world file; headings in degrees)::

    sandbox:
      start: {x: 0.2, y: 0.2, heading_deg: 90}
      goal: {x: 1.3, y: 0.2, heading_deg: -90}
      settings: {time_limit: 90.0}

Every error is a one-line :class:`~sandbox.world.WorldError` naming the YAML file and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .contracts import short_repr
from .fields import FieldReader
from .geometry import Pose
from .worldmodel import World, WorldError, read_text, world_from_dict

__all__ = [
    "DEFAULT_FREE_THRESH", "DEFAULT_OCCUPIED_THRESH", "MODES", "ROS_MAP_SUFFIXES", "RosMap", "is_ros_map",
    "load_ros_map", "merge_cells", "read_ros_map", "save_ros_map", "world_from_ros_map",
]


ROS_MAP_SUFFIXES = (".yaml", ".yml")
MODES = ("trinary", "scale")
DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.196
FREE, OCCUPIED, UNKNOWN = 0, 100, -1  # the values of a ROS OccupancyGrid

_MAP_KEYS = ("image", "mode", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "sandbox")
_SANDBOX_KEYS = ("name", "description", "robot", "start", "goal", "waypoints", "settings")
_IMAGE_MODES = ("1", "L", "P", "LA", "PA", "RGB", "RGBA")


def is_ros_map(path: str | Path) -> bool:
    """True when ``path`` names a ROS map YAML file (``.yaml``/``.yml``; world files are TOML).

    Only the suffix is looked at; :func:`load_ros_map` reports a missing or unreadable file."""
    return Path(path).suffix.lower() in ROS_MAP_SUFFIXES


@dataclass(frozen=True)
class RosMap:
    """A map as ``map_server`` reads it. ``cells`` is H×W int8 in *image* orientation (row 0 =
    top): 100 occupied, 0 free, −1 unknown (the values of a ROS OccupancyGrid)."""

    source: str
    image: Path
    resolution: float  # [m] per cell
    origin: tuple[float, float, float]  # x [m], y [m], yaw [rad] of the lower-left corner
    cells: np.ndarray
    mode: str = "trinary"
    negate: bool = False
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH
    free_thresh: float = DEFAULT_FREE_THRESH
    sandbox: dict = field(default_factory=dict)  # the optional 'sandbox:' mapping

    @property
    def shape(self) -> tuple[int, int]:
        """(rows H, columns W) in cells."""
        return self.cells.shape  # type: ignore[return-value]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) [m] of the whole map."""
        h, w = self.shape
        x0, y0, _ = self.origin
        return x0, y0, x0 + w * self.resolution, y0 + h * self.resolution

    def obstacle_mask(self, unknown_is_occupied: bool = True) -> np.ndarray:
        """H×W bool (image orientation): the cells that become obstacles."""
        if unknown_is_occupied:
            return self.cells != FREE
        return self.cells == OCCUPIED

    def cell_center(self, row: int, col: int) -> tuple[float, float]:
        """World coordinates [m] of the centre of image cell (row, col); row 0 is the top."""
        h, _ = self.shape
        x0, y0, _ = self.origin
        return x0 + (col + 0.5) * self.resolution, y0 + (h - row - 0.5) * self.resolution

    def cell_at(self, x: float, y: float) -> tuple[int, int]:
        """The image cell (row, col) containing world point (x, y) [m]; may lie outside the map."""
        h, _ = self.shape
        x0, y0, _ = self.origin
        return h - 1 - math.floor((y - y0) / self.resolution), math.floor((x - x0) / self.resolution)


# --- reading ------------------------------------------------------------------------------------


def _yaml_error(exc: Exception) -> str:
    """A one-line description of a PyYAML error."""
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    return f"{problem}{where}"


def read_ros_map(yaml_path: str | Path) -> RosMap:
    """Read and validate a map_server YAML file and its image; cells classified as map_server does."""
    import yaml  # PyYAML, only needed for ROS maps

    path = Path(yaml_path)
    source = str(path)
    text = read_text(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise WorldError(source, "YAML", f"expected valid YAML ({_yaml_error(exc)})") from None
    if not isinstance(data, dict):
        raise WorldError(source, "YAML", f"expected a mapping with image, resolution and origin, got {short_repr(data)}")
    read = FieldReader(source, WorldError)
    read.table(data, "", {"image", "resolution", "origin"}, set(_MAP_KEYS))
    resolution = read.number(data["resolution"], "resolution")
    if resolution <= 0:
        raise WorldError(source, "resolution", f"expected a positive cell size in metres, got {resolution:g}")

    origin_value = data["origin"]
    if not isinstance(origin_value, list) or len(origin_value) != 3:
        raise WorldError(source, "origin", f"expected [x, y, yaw] (metres, radians), got {short_repr(origin_value)}")
    origin = tuple(read.number(v, f"origin[{i}]") for i, v in enumerate(origin_value))
    if origin[2] != 0.0:
        raise WorldError(source, "origin[2]", f"expected yaw 0 (rotated maps are not supported), got {origin[2]:g}")

    mode = data.get("mode", "trinary")
    if mode not in MODES:
        raise WorldError(source, "mode", f"expected one of {', '.join(MODES)} (raw maps are not supported), got {short_repr(mode)}")

    negate_value = data.get("negate", 0)
    if negate_value not in (0, 1) or (isinstance(negate_value, float)):
        raise WorldError(source, "negate", f"expected 0 or 1, got {short_repr(negate_value)}")
    negate = bool(negate_value)

    occupied = read.number(data.get("occupied_thresh", DEFAULT_OCCUPIED_THRESH), "occupied_thresh")
    free = read.number(data.get("free_thresh", DEFAULT_FREE_THRESH), "free_thresh")
    for name, value in (("occupied_thresh", occupied), ("free_thresh", free)):
        if not 0.0 <= value <= 1.0:
            raise WorldError(source, name, f"expected a probability from 0 to 1, got {value:g}")
    if free >= occupied:
        raise WorldError(source, "free_thresh", f"expected less than occupied_thresh ({occupied:g}), got {free:g}")

    sandbox = data.get("sandbox", {})
    if sandbox is None:
        sandbox = {}
    if not isinstance(sandbox, dict):
        raise WorldError(source, "sandbox", f"expected a mapping of world-file keys, got {short_repr(sandbox)}")
    read.table(sandbox, "sandbox", set(), set(_SANDBOX_KEYS))

    image_value = data["image"]
    if not isinstance(image_value, str) or not image_value.strip():
        raise WorldError(source, "image", f"expected the image file name, got {short_repr(image_value)}")
    image_path = Path(image_value).expanduser()
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    value, opaque = _read_image(source, image_path)

    p = value / 255.0 if negate else (255.0 - value) / 255.0
    cells = np.full(value.shape, UNKNOWN, dtype=np.int8)
    cells[p < free] = FREE
    cells[p > occupied] = OCCUPIED
    if mode == "scale":
        cells[~opaque & (cells != OCCUPIED)] = UNKNOWN
    return RosMap(source, image_path, resolution, origin, cells, mode, negate, occupied, free, dict(sandbox))  # type: ignore[arg-type]


def _read_image(source: str, image_path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(H×W mean of the colour channels as float 0…255, H×W alpha == 255)."""
    from PIL import Image, UnidentifiedImageError

    if not image_path.is_file():
        raise WorldError(source, "image", f"expected an image file; {image_path} not found")
    try:
        with Image.open(image_path) as img:
            img.load()
            mode = img.mode
            if mode not in _IMAGE_MODES:
                raise WorldError(source, "image", f"expected an 8-bit grey or colour image, {image_path.name} has mode {mode}")
            if mode == "1":
                img = img.convert("L")
            elif mode in ("P", "PA"):
                img = img.convert("RGBA" if mode == "PA" or "transparency" in img.info else "RGB")
            pixels = np.asarray(img, dtype=np.float64)
            bands = img.getbands()
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise WorldError(source, "image", f"expected a PGM or PNG image ({image_path.name}: {reason})") from None
    if pixels.ndim == 2:
        pixels = pixels[:, :, None]
    has_alpha = bands[-1] == "A"
    colour = pixels[:, :, :-1] if has_alpha else pixels
    opaque = pixels[:, :, -1] >= 255.0 if has_alpha else np.ones(pixels.shape[:2], dtype=bool)
    if pixels.shape[0] == 0 or pixels.shape[1] == 0:
        raise WorldError(source, "image", f"expected a non-empty image, {image_path.name} has no pixels")
    return colour.mean(axis=2), opaque


# --- cells → rectangles → World --------------------------------------------------------------------


def merge_cells(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Cover the True cells of an H×W mask with axis-aligned rectangles (row0, col0, row1, col1),
    half-open, in image indices: runs along each row, merged downwards while a run repeats exactly.

    >>> merge_cells(np.array([[1, 1, 0], [1, 1, 0], [0, 1, 1]], dtype=bool))
    [(0, 0, 2, 2), (2, 1, 3, 3)]
    """
    mask = np.asarray(mask, dtype=bool)
    rects: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (col0, col1) -> first row
    for r, row in enumerate(mask):
        edges = np.flatnonzero(np.diff(np.concatenate([[False], row, [False]]).astype(np.int8)))
        runs = set(zip(edges[::2].tolist(), edges[1::2].tolist()))
        for run in sorted(open_runs):
            if run not in runs:
                rects.append((open_runs.pop(run), run[0], r, run[1]))
        for run in sorted(runs):
            open_runs.setdefault(run, r)
    for run in sorted(open_runs):
        rects.append((open_runs[run], run[0], mask.shape[0], run[1]))
    rects.sort()
    return rects


def _pose_table(value: Pose | Sequence[float], source: str, label: str) -> dict:
    """(x [m], y [m], θ [rad]) → a world-file pose table (heading in degrees)."""
    try:
        x, y, theta = (float(v) for v in value)
    except (TypeError, ValueError):
        raise WorldError(source, label, f"expected (x [m], y [m], θ [rad]), got {short_repr(value)}") from None
    return {"x": x, "y": y, "heading_deg": math.degrees(theta)}


def world_from_ros_map(
    ros_map: RosMap,
    robot: str | None = None,
    start: Pose | Sequence[float] | None = None,
    goal: Pose | Sequence[float] | None = None,
    unknown_is_occupied: bool = True,
) -> World:
    """The :class:`World` of a read map; arguments override the YAML's ``sandbox:`` mapping."""
    source = ros_map.source
    extra = dict(ros_map.sandbox)
    h, w = ros_map.shape
    res = ros_map.resolution
    xmin, ymin, xmax, ymax = ros_map.bounds
    obstacles = []
    for r0, c0, r1, c1 in merge_cells(ros_map.obstacle_mask(unknown_is_occupied)):
        x0, x1 = xmin + c0 * res, xmin + c1 * res
        y0, y1 = ymin + (h - r1) * res, ymin + (h - r0) * res
        obstacles.append({
            "type": "rect",
            "name": f"map rows {r0}-{r1 - 1} cols {c0}-{c1 - 1}",
            "center": [(x0 + x1) / 2, (y0 + y1) / 2],
            "size": [x1 - x0, y1 - y0],
        })
    overrides = {}
    if robot is not None:
        overrides["robot"] = robot
    if start is not None:
        overrides["start"] = _pose_table(start, source, "start")
    if goal is not None:
        overrides["goal"] = _pose_table(goal, source, "goal")
    for key in ("start", "goal"):
        if key not in overrides and key not in extra:
            raise WorldError(source, f"sandbox.{key}", f"missing; pass {key}= to load_ros_map or add "
                             f"'sandbox: {{{key}: {{x: ..., y: ..., heading_deg: ...}}}}' to the YAML")
    data: dict[str, Any] = {
        "name": Path(source).stem,
        "description": f"ROS map {ros_map.image.name}: {w}×{h} cells of {res:g} m",
        **extra,
        **overrides,
        "bounds": [xmin, ymin, xmax, ymax],
        "obstacles": obstacles,
    }
    try:
        return world_from_dict(data, source=source, default_name=Path(source).stem)
    except WorldError as exc:
        top = exc.field.split(".")[0].split("[")[0]
        if top in extra and top not in overrides:  # the value came from the YAML's sandbox: mapping
            raise WorldError(source, f"sandbox.{exc.field}", exc.expected) from None
        raise


def load_ros_map(
    yaml_path: str | Path,
    robot: str | None = None,
    start: Pose | Sequence[float] | None = None,
    goal: Pose | Sequence[float] | None = None,
    unknown_is_occupied: bool = True,
) -> World:
    """Read a ROS map_server map (YAML + PGM/PNG) into a validated :class:`World`.

    ``robot`` (default: the YAML's ``sandbox.robot``, else e-puck), ``start`` and ``goal``
    ((x [m], y [m], θ [rad]) or :class:`Pose`) override the optional ``sandbox:`` mapping of the
    YAML; a start and a goal must come from one or the other. Raises a one-line
    :class:`WorldError` naming the file and the field.
    """
    return world_from_ros_map(read_ros_map(yaml_path), robot, start, goal, unknown_is_occupied)


# --- writing --------------------------------------------------------------------------------------


def save_ros_map(
    yaml_path: str | Path,
    image: np.ndarray,
    resolution: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    *,
    negate: int = 0,
    occupied_thresh: float = DEFAULT_OCCUPIED_THRESH,
    free_thresh: float = DEFAULT_FREE_THRESH,
    mode: str = "trinary",
    sandbox: dict | None = None,
) -> Path:
    """Write an H×W uint8 image (row 0 = top; ROS values: 0 occupied, 254 free, 205 unknown) as
    a binary PGM next to a map_server YAML file. Returns the image path."""
    import yaml

    yaml_path = Path(yaml_path)
    image = np.asarray(image)
    if image.ndim != 2 or image.dtype != np.uint8:
        raise ValueError(f"expected an H×W uint8 image, got {image.shape} {image.dtype}")
    image_path = yaml_path.with_suffix(".pgm")
    h, w = image.shape
    image_path.write_bytes(b"P5\n%d %d\n255\n" % (w, h) + np.ascontiguousarray(image).tobytes())
    data: dict[str, Any] = {
        "image": image_path.name,
        "mode": mode,
        "resolution": float(resolution),
        "origin": [float(v) for v in origin],
        "negate": int(negate),
        "occupied_thresh": float(occupied_thresh),
        "free_thresh": float(free_thresh),
    }
    if sandbox:
        data["sandbox"] = sandbox
    yaml_path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return image_path
