"""World files → a validated :class:`World`: a built-in world by name, a TOML world file, or a
ROS ``map_server`` map (YAML + image, :mod:`sandbox.rosmap`).

The World itself and the TOML format are :mod:`sandbox.worldmodel`'s; this module finds and loads
a world, and is where the rest of the package (and you) import them from.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from .folders import WORLDS_DIR
from .rosmap import is_ros_map, load_ros_map
from .worldmodel import (OBSTACLE_KINDS, Obstacle, World, WorldError, WorldSettings, parse_world, read_text,
                         world_from_dict)

__all__ = ["DEFAULT_WORLD", "OBSTACLE_KINDS", "WORLDS_DIR", "Obstacle", "World", "WorldError", "WorldSettings",
           "builtin_world_names", "list_worlds", "load_world", "parse_world", "read_text", "resolve_world_path", "world_from_dict"]

DEFAULT_WORLD = "cluttered"


def list_worlds(directory: Path = WORLDS_DIR) -> list[Path]:
    """The built-in world files, sorted by name."""
    return sorted(directory.glob("*.toml"))


def builtin_world_names(directory: Path = WORLDS_DIR) -> list[str]:
    """The names of the built-in worlds: the world files and the ROS maps, sorted."""
    return sorted({p.stem for p in list_worlds(directory)} | {p.stem for p in directory.glob("*.yaml")})


def resolve_world_path(name_or_path: str | Path) -> Path:
    """A built-in world's name ('maze') or a path to a ``.toml`` world file or a ROS map ``.yaml``."""
    path = Path(name_or_path)
    if path.suffix in (".toml", ".yaml", ".yml") or path.exists():
        return path
    for suffix in (".toml", ".yaml"):
        candidate = WORLDS_DIR / f"{name_or_path}{suffix}"
        if candidate.exists():
            return candidate
    names = builtin_world_names()
    close = difflib.get_close_matches(str(name_or_path).lower(), names, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise WorldError(str(name_or_path), "world",
                     f"expected a built-in world ({', '.join(names)}), a .toml file or a ROS map .yaml{hint}")


def load_world(name_or_path: str | Path) -> World:
    """Read and validate a world file; raises :class:`WorldError` with a one-line message."""
    path = resolve_world_path(name_or_path)
    if is_ros_map(path):
        return load_ros_map(path)
    return parse_world(read_text(path), source=str(path), default_name=path.stem)
