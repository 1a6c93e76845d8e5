"""ROS map_server maps → worlds: cell classification, geometry (y flip), errors, physics and planning.

The demo map ``worlds/rosmap_demo.pgm`` is made by :func:`demo_image`; regenerate it with
``python tests/test_rosmap.py --write`` (a test checks the file matches).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("yaml")

from sandbox.rosmap import (  # noqa: E402
    FREE,
    OCCUPIED,
    UNKNOWN,
    is_ros_map,
    load_ros_map,
    merge_cells,
    read_ros_map,
    save_ros_map,
)
from sandbox.sim import Simulation  # noqa: E402
from sandbox.world import WORLDS_DIR, WorldError, list_worlds  # noqa: E402

DEMO = WORLDS_DIR / "rosmap_demo.yaml"
BLACK, WHITE, GREY = 0, 254, 205  # ROS map_saver's occupied, free and unknown


def demo_image() -> np.ndarray:
    """The demo map: 60 × 40 cells (2.5 cm) = 1.5 m × 1.0 m, row 0 at the top."""
    img = np.full((40, 60), WHITE, dtype=np.uint8)
    img[[0, -1], :] = BLACK  # border
    img[:, [0, -1]] = BLACK
    img[12:39, 19:21] = BLACK  # wall A, from the bottom; gap at the top
    img[1:28, 39:41] = BLACK  # wall B, from the top; gap at the bottom
    img[17:23, 28:32] = BLACK  # a block between the walls
    img[1:8, 49:59] = GREY  # an unmapped corner (top right)
    return img


def pgm_bytes(img: np.ndarray) -> bytes:
    return b"P5\n%d %d\n255\n" % (img.shape[1], img.shape[0]) + img.tobytes()


def small_map(tmp_path: Path, img: np.ndarray, name: str = "m", **kwargs) -> Path:
    sandbox = kwargs.pop("sandbox", {"start": {"x": 0.05, "y": 0.05, "heading_deg": 0}, "goal": {"x": 0.05, "y": 0.05, "heading_deg": 0}})
    path = tmp_path / f"{name}.yaml"
    save_ros_map(path, np.asarray(img, dtype=np.uint8), kwargs.pop("resolution", 0.1), sandbox=sandbox, **kwargs)
    return path


# --- the demo map ----------------------------------------------------------------------------------


def test_demo_map_file_matches_its_generator():
    assert (WORLDS_DIR / "rosmap_demo.pgm").read_bytes() == pgm_bytes(demo_image())
    assert all(p.suffix == ".toml" for p in list_worlds())  # the YAML stays out of the world list
    assert is_ros_map(DEMO) and is_ros_map("x/map.YML") and not is_ros_map(WORLDS_DIR / "maze.toml")


def test_occupied_cell_is_an_obstacle_at_its_world_coordinates():
    world = load_ros_map(DEMO)
    ros_map = read_ros_map(DEMO)
    assert world.bounds == (0.0, 0.0, 1.5, 1.0)
    assert ros_map.shape == (40, 60)
    # image row 20, column 19 is wall A: x = 19.5 · 2.5 cm, y = (40 − 20 − 0.5) · 2.5 cm
    assert ros_map.cells[20, 19] == OCCUPIED
    x, y = ros_map.cell_center(20, 19)
    assert (x, y) == pytest.approx((0.4875, 0.4875))
    assert ros_map.cell_at(x, y) == (20, 19)
    assert world.clearance([(x, y)])[0] < 0
    assert world.nearest_obstacle((x, y))[0].endswith("'map rows 12-38 cols 19-20'")
    # a free cell in the first room: clear, by the distance to wall A's face (x = 0.475)
    assert ros_map.cells[20, 10] == FREE
    fx, fy = ros_map.cell_center(20, 10)
    assert world.clearance([(fx, fy)])[0] == pytest.approx(0.475 - fx)
    # the grey corner is unknown: an obstacle by default, free on request
    assert ros_map.cells[3, 52] == UNKNOWN
    ux, uy = ros_map.cell_center(3, 52)
    assert world.clearance([(ux, uy)])[0] < 0
    optimistic = load_ros_map(DEMO, unknown_is_occupied=False)
    assert optimistic.clearance([(ux, uy)])[0] > 0
    # every cell centre agrees with the map: obstacle ⇔ not free
    rows, cols = np.mgrid[0:40, 0:60]
    centres = np.column_stack([(cols.ravel() + 0.5) * 0.025, (40 - rows.ravel() - 0.5) * 0.025])
    inside = world.clearance(centres) < 0
    np.testing.assert_array_equal(inside.reshape(40, 60), ros_map.cells != FREE)
    assert len(world.obstacles) <= 10  # 2400 cells merged into a few rectangles


def test_y_flip_and_origin(tmp_path):
    img = np.full((4, 6), WHITE, dtype=np.uint8)
    img[0, 0] = BLACK  # image row 0 = the top of the map
    sandbox = {"start": {"x": -0.5, "y": 2.05, "heading_deg": 0}, "goal": {"x": -0.5, "y": 2.05, "heading_deg": 0}}
    world = load_ros_map(small_map(tmp_path, img, resolution=0.5, origin=(-1.0, 2.0, 0.0), sandbox=sandbox), robot="e-puck")
    assert world.bounds == (-1.0, 2.0, 2.0, 4.0)
    top_left, bottom_left = (-0.75, 3.75), (-0.75, 2.25)
    assert world.clearance([top_left])[0] < 0 < world.clearance([bottom_left])[0]
    (only,) = world.obstacles
    assert only.extent() == pytest.approx((-1.0, 3.5, -0.5, 4.0))


def test_negate_and_thresholds(tmp_path):
    img = np.array([[0, 128, 254]], dtype=np.uint8)  # p = 1.0, 0.498, 0.004 (negate 0)
    cells = lambda **kw: read_ros_map(small_map(tmp_path, img, **kw)).cells[0].tolist()  # noqa: E731
    assert cells() == [OCCUPIED, UNKNOWN, FREE]
    assert cells(negate=1) == [FREE, UNKNOWN, OCCUPIED]  # p = v/255
    assert cells(occupied_thresh=0.4) == [OCCUPIED, OCCUPIED, FREE]
    assert cells(free_thresh=0.6, occupied_thresh=0.9) == [OCCUPIED, FREE, FREE]
    # ROS's grey 205 is unknown at the default thresholds (p = 0.19608 > 0.196)
    assert read_ros_map(small_map(tmp_path, np.array([[205]]))).cells[0, 0] == UNKNOWN
    # scale mode: still three classes for the sandbox; a transparent pixel is unknown
    assert cells(mode="scale") == [OCCUPIED, UNKNOWN, FREE]


def test_png_images_read_like_pgm(tmp_path):
    from PIL import Image

    pgm = read_ros_map(DEMO)
    rgb = np.repeat(demo_image()[:, :, None], 3, axis=2)
    Image.fromarray(rgb, "RGB").save(tmp_path / "demo.png")
    text = DEMO.read_text(encoding="utf-8").replace("rosmap_demo.pgm", "demo.png")
    (tmp_path / "demo.yaml").write_text(text, encoding="utf-8")
    png = read_ros_map(tmp_path / "demo.yaml")
    np.testing.assert_array_equal(png.cells, pgm.cells)
    rgba = np.dstack([rgb, np.full(rgb.shape[:2], 255, np.uint8)])
    rgba[20, 10, 3] = 0  # transparent: unknown in scale mode, as map_server does
    Image.fromarray(rgba, "RGBA").save(tmp_path / "demo.png")
    (tmp_path / "demo.yaml").write_text(text.replace("mode: trinary", "mode: scale"), encoding="utf-8")
    cells = read_ros_map(tmp_path / "demo.yaml").cells
    assert cells[20, 10] == UNKNOWN and cells[20, 11] == FREE


def test_merge_cells_covers_exactly():
    rng = np.random.default_rng(0)
    mask = rng.random((30, 40)) < 0.3
    mask[5:15, 10:20] = True
    rects = merge_cells(mask)
    cover = np.zeros_like(mask, dtype=int)
    for r0, c0, r1, c1 in rects:
        cover[r0:r1, c0:c1] += 1
    np.testing.assert_array_equal(cover, mask.astype(int))  # every cell once, no overlap
    assert len(rects) < mask.sum()
    assert merge_cells(np.zeros((3, 3), bool)) == []


# --- errors ------------------------------------------------------------------------------------------

GOOD = """image: m.pgm
resolution: 0.1
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
sandbox:
  start: {x: 0.05, y: 0.05, heading_deg: 0}
  goal: {x: 0.25, y: 0.05, heading_deg: 0}
"""


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ("image: m.pgm\n", "", "image", "missing"),
        ("image: m.pgm", "image: nothere.pgm", "image", "not found"),
        ("image: m.pgm", "image: m.yaml", "image", "expected a PGM or PNG image"),
        ("resolution: 0.1", "resolution: -0.1", "resolution", "positive"),
        ("resolution: 0.1", "resolution: fine", "resolution", "expected a number"),
        ("origin: [0.0, 0.0, 0.0]", "origin: [0.0, 0.0]", "origin", "[x, y, yaw]"),
        ("origin: [0.0, 0.0, 0.0]", "origin: [0.0, 0.0, 0.5]", "origin[2]", "yaw 0"),
        ("negate: 0", "negate: 2", "negate", "0 or 1"),
        ("occupied_thresh: 0.65", "occupied_thresh: 1.5", "occupied_thresh", "from 0 to 1"),
        ("free_thresh: 0.196", "free_thresh: 0.7", "free_thresh", "less than occupied_thresh"),
        ("negate: 0", "negate: 0\nmode: raw", "mode", "raw maps are not supported"),
        ("negate: 0", "negate: 0\nocupied_thresh: 0.5", "ocupied_thresh", "unknown key"),
        ("negate: 0", "negate: [0", "YAML", "valid YAML"),
        ("{x: 0.05, y: 0.05, heading_deg: 0}", "{x: 0.15, y: 0.15, heading_deg: 0}", "sandbox.start", "clear of obstacles"),
        ("  start: {x: 0.05, y: 0.05, heading_deg: 0}\n", "", "sandbox.start", "missing"),
        ("sandbox:\n", "sandbox:\n  bounds: [0, 0, 1, 1]\n", "sandbox.bounds", "unknown key"),
        ("heading_deg: 0}\n", "heading: 0}\n", "sandbox.start.heading", "unknown key"),
    ],
)
def test_bad_fields_give_one_line_errors(tmp_path, old, new, field, words):
    img = np.full((3, 3), WHITE, np.uint8)
    img[1, 1] = BLACK  # centre (0.15, 0.15)
    (tmp_path / "m.pgm").write_bytes(pgm_bytes(img))
    assert old in GOOD
    path = tmp_path / "m.yaml"
    path.write_text(GOOD.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(WorldError) as info:
        load_ros_map(path)
    error = info.value
    assert "\n" not in str(error)
    assert error.source == str(path) and error.field == field, str(error)
    assert words in error.expected, str(error)


def test_missing_yaml_file_and_argument_poses(tmp_path):
    with pytest.raises(WorldError, match=r"nothere\.yaml: file: expected a readable file"):
        load_ros_map(tmp_path / "nothere.yaml")
    world = load_ros_map(DEMO, robot="e-puck", start=(0.2, 0.8, 0.0), goal=(1.3, 0.2, math.pi / 2))
    assert (world.start.x, world.start.y, world.goal.x) == (0.2, 0.8, 1.3)
    assert world.goal.theta == pytest.approx(math.pi / 2)
    with pytest.raises(WorldError) as info:
        load_ros_map(DEMO, start=(0.5, 0.5, 0.0))  # on wall A
    assert info.value.field == "start" and "overlaps obstacles" in info.value.expected


# --- the physics and the planner use the map's obstacles ------------------------------------------------


def test_physics_stops_at_a_map_wall():
    world = load_ros_map(DEMO, start=(0.3, 0.4, 0.0))
    sim = Simulation(world)
    sim.reset(0)
    limit = world.robot.max_wheel_speed
    for _ in range(60):  # 3 s at top speed: far enough to reach wall A at x = 0.475
        sim.step((limit, limit))
    trajectory = sim.trajectory()
    assert trajectory.bumped.any()
    assert sim.true_pose.x <= 0.475 - world.robot.radius + 0.002


def test_plan_on_the_map_avoids_the_obstacles():
    planning = pytest.importorskip("sandbox.planning")
    world = load_ros_map(DEMO)
    result = planning.plan(world, seed=0)
    assert result.solved, result.message
    path = np.asarray(result.path)
    assert np.allclose(path[0], (world.start.x, world.start.y)) and np.allclose(path[-1], (world.goal.x, world.goal.y))
    # densely, every 1 mm along the straight segments: the footprint stays clear
    dense = np.vstack([np.linspace(a, b, max(2, int(np.ceil(np.hypot(*(b - a)) / 0.001)) + 1))
                       for a, b in zip(path[:-1], path[1:])])
    assert world.clearance(dense).min() >= world.robot.radius
    # and no point of it lies on a cell the map does not call free
    ros_map = read_ros_map(DEMO)
    cells = np.array([ros_map.cell_at(x, y) for x, y in dense])
    assert (ros_map.cells[cells[:, 0], cells[:, 1]] == FREE).all()
    # the route must go through both gaps: above wall A (y > 0.7) and below wall B (y < 0.3)
    assert dense[np.abs(dense[:, 0] - 0.5) < 0.03][:, 1].min() > 0.7
    assert dense[np.abs(dense[:, 0] - 1.0) < 0.03][:, 1].max() < 0.3


if __name__ == "__main__":
    if "--write" in sys.argv:
        target = WORLDS_DIR / "rosmap_demo.pgm"
        target.write_bytes(pgm_bytes(demo_image()))
        print(f"wrote {target}")
    else:
        print("usage: python tests/test_rosmap.py --write   (regenerates worlds/rosmap_demo.pgm)")
