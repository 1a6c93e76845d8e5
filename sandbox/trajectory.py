"""The record of a run: one row per control tick, saved to and loaded from ``.npz``.

Row k holds the state at time ``t[k]`` and the command issued then (applied during
[t[k], t[k+1])). Row 0 is the state after ``reset``; its command is zero.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .contracts import to_plain
from .geometry import Pose

__all__ = ["COLUMNS", "RunMeta", "Trajectory", "TrajectoryRecorder"]

PHASE_DTYPE = np.dtype("<U24")  # a phase name is cut to 24 characters

# name → (trailing shape, dtype); the row count comes first.
COLUMNS: dict[str, tuple[tuple[int, ...], Any]] = {
    "t": ((), np.float64),  # [s]
    "pose": ((3,), np.float64),  # true pose x [m], y [m], θ [rad]
    "requested": ((2,), np.float64),  # wheel speeds the controller asked for, left/right [rad/s]
    "applied": ((2,), np.float64),  # wheel speeds the motors reached by the end of the tick [rad/s]
    "saturated": ((2,), np.bool_),  # the request was beyond the motor's speed limit
    "encoders": ((2,), np.int64),  # encoder readings, left/right [ticks]
    "slip": ((2,), np.bool_),  # the wheel slid over the floor during the tick
    "bumped": ((), np.bool_),  # the chassis touched something during the tick
    "target": ((3,), np.float64),  # the pose the controller drove to (NaN when not known)
    "estimate": ((3,), np.float64),  # the controller's own pose estimate, e.g. odometry (NaN if none)
    "accel_limited": ((2,), np.bool_),  # the acceleration limit kept the wheel from its (saturated) request
    "phase": ((), PHASE_DTYPE),  # what the controller was doing, e.g. "turn", "drive", "command 2/3" ("" unknown)
}
# Columns added after the first files were written: a file without them loads with these defaults.
OPTIONAL_COLUMNS = ("accel_limited", "phase")


@dataclass(frozen=True, eq=False)
class RunMeta(Mapping):
    """What a trajectory file says about its run, besides the arrays. Every field may be unset (None).

    Read it as a dataclass (``meta.outcome``) or as a read-only mapping of the fields that are
    set (``meta["outcome"]``, ``meta.get("plan_path")``, ``dict(meta)``). Values are plain data
    (lists, not tuples), exactly as they come back from the file. Keys an older file has and
    this class does not declare are kept in ``extra``; ``plan_length`` is read as ``planned_length``.
    """

    # the course (written by the simulation)
    world: str | None = None  # its name
    world_source: str | None = None  # the file it was read from
    world_scale: float | None = None  # how much it was scaled from that file
    start: list[float] | None = None  # [x, y, θ] (m, m, rad)
    goal: list[float] | None = None  # [x, y, θ]; θ NaN = any heading
    robot: str | None = None  # the robot preset's name
    seed: int | None = None
    physics_hz: int | None = None
    control_hz: int | None = None
    encoder_noise: float | None = None  # [ticks per control period]
    # the controller and how the run ended (the runner, the labs, the environments)
    controller: str | None = None  # its class name, or "open loop", "three commands"
    outcome: str | None = None  # reached, timeout, stuck, stopped
    env: str | None = None  # the Gymnasium environment's class name
    lab: int | None = None
    course: str | None = None  # the lab course's label
    true_pose: bool | None = None  # whether the controller was given the true pose
    commands: list[list[float]] | None = None  # open loop: [φ̇_L, φ̇_R (rad/s), duration (s)] each
    # the plan (the pipeline, lab 4)
    waypoints: list[list[float]] | None = None  # [x, y, θ or NaN] each
    plan_path: list[list[float]] | None = None  # the planner's path, [x, y] each
    planner: str | None = None
    planned_length: float | None = None  # [m]
    extra: Mapping[str, Any] = field(default_factory=dict)  # undeclared keys of an older file

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None, strict: bool = True) -> "RunMeta":
        """From a mapping of field names; ``strict`` refuses a key that is not a field (ValueError)."""
        if isinstance(data, RunMeta):
            return data
        names = _META_FIELDS
        known: dict[str, Any] = {}
        extra: dict[str, Any] = {}
        for key, value in (data or {}).items():
            key = _META_ALIASES.get(key, key)
            if key in names:
                known[key] = to_plain(value)
            elif strict:
                raise ValueError(f"run metadata: unknown key {key!r}; expected one of {', '.join(sorted(names))}")
            else:
                extra[key] = value
        return cls(extra=extra, **known)

    def to_dict(self) -> dict[str, Any]:
        """The fields that are set, and the extra keys: what goes into the file."""
        return dict(self)

    def __getitem__(self, key: str) -> Any:
        if key in _META_FIELDS:
            value = getattr(self, key)
            if value is not None:
                return value
        elif key in self.extra:
            return self.extra[key]
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        yield from (name for name in _META_FIELDS if getattr(self, name) is not None)
        yield from self.extra

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return f"RunMeta({', '.join(f'{k}={v!r}' for k, v in self.items())})"


_META_FIELDS = tuple(f.name for f in fields(RunMeta) if f.name != "extra")
_META_ALIASES = {"plan_length": "planned_length"}  # the pipeline's name for it before RunMeta


@dataclass
class Trajectory:
    """Arrays of equal length, one row per control tick, plus contacts, boxes and :class:`RunMeta`.

    ``contacts`` is M×3: time [s], obstacle index (−1 = arena wall), impulse [N·s].
    ``boxes`` is N×B×3: the pose of each movable box per row.
    """

    t: np.ndarray
    pose: np.ndarray
    requested: np.ndarray
    applied: np.ndarray
    saturated: np.ndarray
    encoders: np.ndarray
    slip: np.ndarray
    bumped: np.ndarray
    target: np.ndarray
    estimate: np.ndarray
    contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    meta: RunMeta = field(default_factory=RunMeta)
    accel_limited: np.ndarray | None = None  # None → all False
    phase: np.ndarray | None = None  # None → all ""

    def __post_init__(self) -> None:
        if not isinstance(self.meta, RunMeta):
            self.meta = RunMeta.from_dict(self.meta)
        n = len(self.t)
        if self.accel_limited is None:
            self.accel_limited = np.zeros((n, 2), dtype=np.bool_)
        if self.phase is None:
            self.phase = np.full(n, "", dtype=PHASE_DTYPE)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """Simulated time covered [s]."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def final_pose(self) -> Pose:
        x, y, theta = self.pose[-1]
        return Pose(float(x), float(y), float(theta))

    @property
    def path_length(self) -> float:
        """Distance driven [m] (sum of the chassis displacements between rows)."""
        steps = np.diff(self.pose[:, :2], axis=0)
        return float(np.hypot(steps[:, 0], steps[:, 1]).sum())

    @property
    def collision_count(self) -> int:
        """Distinct contact episodes: rows where a bump starts."""
        b = self.bumped.astype(np.int8)
        return int(np.count_nonzero(np.diff(np.concatenate([[0], b])) == 1))

    def saturation_time(self) -> float:
        """Time [s] during which at least one wheel request was beyond its limit."""
        if len(self.t) < 2:
            return 0.0
        dt = np.diff(self.t, append=self.t[-1])
        return float(dt[self.saturated.any(axis=1)].sum())

    def equals(self, other: "Trajectory") -> bool:
        """Bit-for-bit equality of every array (metadata aside)."""
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name), equal_nan=_float(getattr(self, f.name)))
                   for f in fields(self) if f.name != "meta")

    def save(self, path: str | Path) -> Path:
        """Write a compressed ``.npz`` with the metadata as JSON."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "meta"}
        with open(path, "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(self.meta.to_dict())), **arrays)
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        with np.load(Path(path), allow_pickle=False) as data:
            kwargs = {f.name: data[f.name] for f in fields(cls)
                      if f.name != "meta" and (f.name in data.files or f.name not in OPTIONAL_COLUMNS)}
            meta = RunMeta.from_dict(json.loads(str(data["meta"])), strict=False)
        return cls(meta=meta, **kwargs)

    def _repr_png_(self) -> bytes | None:
        """Jupyter shows a trajectory as its run summary figure."""
        try:
            from .render.summary import summary_png_bytes
        except ImportError:
            return None
        return summary_png_bytes(self)


def _float(a: np.ndarray) -> bool:
    return np.issubdtype(a.dtype, np.floating)


class TrajectoryRecorder:
    """Collects rows cheaply (Python lists) and builds a :class:`Trajectory` at the end."""

    def __init__(self, box_count: int = 0):
        self.rows: dict[str, list] = {name: [] for name in COLUMNS}
        self.contacts: list[tuple[float, int, float]] = []
        self.boxes: list[list[tuple[float, float, float]]] = []
        self.box_count = box_count

    def build(self, meta: RunMeta | Mapping[str, Any] | None = None) -> Trajectory:
        arrays = {}
        for name, (shape, dtype) in COLUMNS.items():
            values = self.rows[name]
            arrays[name] = np.array(values, dtype=dtype).reshape((len(values),) + shape)
        contacts = np.array(self.contacts, dtype=float).reshape(-1, 3)
        boxes = np.array(self.boxes, dtype=float).reshape(len(self.boxes), self.box_count, 3)
        return Trajectory(contacts=contacts, boxes=boxes, meta=RunMeta.from_dict(meta), **arrays)
