"""World files: every built-in course loads; every kind of bad input is refused in one line."""

import math
import subprocess
import sys

import pytest

from sandbox.world import WorldError, list_worlds, load_world, parse_world

GOOD = """
name = "test"
bounds = [0.0, 0.0, 1.0, 1.0]
start = { x = 0.2, y = 0.2, heading_deg = 0 }
goal = { x = 0.8, y = 0.8, heading_deg = 90 }

[[obstacles]]
type = "rect"
center = [0.5, 0.5]
size = [0.2, 0.1]
"""


def test_at_least_eight_builtin_worlds_load():
    names = {p.stem for p in list_worlds()}
    assert {"empty", "corridor", "slalom", "maze", "cluttered", "doorway", "push", "parking"} <= names
    for path in list_worlds():
        world = load_world(path)
        assert world.description
        assert world.robot_name == "e-puck"
        assert world.clearance([world.start[:2]])[0] >= world.robot.radius


def test_good_world_parses():
    world = parse_world(GOOD)
    assert world.start.theta == 0.0 and world.goal.theta == pytest.approx(math.pi / 2)
    assert world.obstacles[0].vertices[0] == pytest.approx((0.4, 0.45))
    assert world.clearance([[0.5, 0.5]])[0] == pytest.approx(-0.05)
    assert world.clearance([[0.5, 0.75]])[0] == pytest.approx(0.2)


BAD = [
    ("unknown key", GOOD + "colour = 'red'\n", "colour: unknown key"),
    ("unknown obstacle key", GOOD.replace('size = [0.2, 0.1]', 'size = [0.2, 0.1]\nheight = 3'), "obstacles[0].height: unknown key"),
    ("wrong type", GOOD.replace("bounds = [0.0, 0.0, 1.0, 1.0]", "bounds = 'big'"), "bounds: expected [xmin, ymin, xmax, ymax]"),
    ("wrong type in pose", GOOD.replace("x = 0.2,", "x = 'left',"), "start.x: expected a number"),
    ("missing field", GOOD.replace('goal = { x = 0.8, y = 0.8, heading_deg = 90 }', ''), "goal: missing"),
    ("missing obstacle field", GOOD.replace('size = [0.2, 0.1]', ''), "obstacles[0].size: missing"),
    ("non-finite", GOOD.replace("y = 0.8,", "y = nan,"), "goal.y: expected a finite number"),
    ("infinite", GOOD.replace("x = 0.8,", "x = inf,"), "goal.x: expected a finite number"),
    ("negative size", GOOD.replace('size = [0.2, 0.1]', 'size = [-0.2, 0.1]'), "obstacles[0].size: expected [width, height] > 0"),
    ("negative radius", GOOD + '[[obstacles]]\ntype = "circle"\ncenter = [0.8, 0.2]\nradius = -0.1\n', "obstacles[1].radius: expected a positive number"),
    ("outside bounds", GOOD + '[[obstacles]]\ntype = "circle"\ncenter = [0.95, 0.2]\nradius = 0.1\n', "obstacles[1]: expected inside the bounds"),
    ("start in obstacle", GOOD.replace("x = 0.2, y = 0.2", "x = 0.5, y = 0.5"), "start: expected the robot's footprint"),
    ("goal touching obstacle", GOOD.replace("x = 0.8, y = 0.8", "x = 0.5, y = 0.58"), "goal: expected the robot's footprint"),
    ("start outside bounds", GOOD.replace("x = 0.2, y = 0.2", "x = 1.5, y = 0.2"), "start: expected a position inside the bounds"),
    ("bad obstacle type", GOOD.replace('type = "rect"', 'type = "blob"'), "obstacles[0].type: expected one of"),
    ("concave polygon", GOOD + '[[obstacles]]\ntype = "polygon"\npoints = [[0.1,0.6],[0.3,0.6],[0.2,0.65],[0.3,0.7],[0.1,0.7]]\n', "obstacles[1].points: expected a convex polygon"),
    ("bad robot", 'robot = "roomba"\n' + GOOD, "robot: expected one of"),
    ("bad rate", GOOD + "[settings]\nphysics_hz = 200\ncontrol_hz = 30\n", "settings.control_hz: expected a divisor"),
    ("boolean for a number", GOOD.replace("heading_deg = 90", "heading_deg = true"), "goal.heading_deg: expected a number"),
    ("bad TOML", GOOD + "[[[\n", "TOML: expected valid TOML"),
    ("unknown setting", GOOD + "[settings]\nspeed = 3\n", "settings.speed: unknown key"),
]


@pytest.mark.parametrize("text, message", [(t, m) for _, t, m in BAD], ids=[b[0] for b in BAD])
def test_bad_world_is_refused_with_one_line(text, message):
    with pytest.raises(WorldError) as info:
        parse_world(text, source="bad.toml")
    line = str(info.value)
    assert "\n" not in line
    assert line.startswith("bad.toml: ")
    assert message in line


def test_bad_world_file_exits_2_without_traceback(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text(GOOD.replace('size = [0.2, 0.1]', 'size = [-0.2, 0.1]'))
    for command in (["show", str(bad)], ["drive", str(bad)]):
        result = subprocess.run([sys.executable, "-m", "sandbox", *command], capture_output=True, text=True)
        assert result.returncode == 2
        assert "Traceback" not in result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and "broken.toml: obstacles[0].size" in lines[0]
    missing = subprocess.run([sys.executable, "-m", "sandbox", "show", str(tmp_path / "nope.toml")], capture_output=True, text=True)
    assert missing.returncode == 2 and "nope.toml: file: expected a readable file" in missing.stderr
    unknown = subprocess.run([sys.executable, "-m", "sandbox", "show", "atlantis"], capture_output=True, text=True)
    assert unknown.returncode == 2 and "expected a built-in world" in unknown.stderr


def test_with_robot_revalidates_footprint():
    world = load_world("parking")
    with pytest.raises(WorldError, match="goal: expected the robot's footprint"):
        world.with_robot("turtlebot3-burger")
