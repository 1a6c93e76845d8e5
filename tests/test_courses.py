"""The courses show what they promise: the push course needs a push, the doorway a turn."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sandbox.cli import main
from sandbox.planning import plan
from sandbox.world import load_world


def test_the_push_course_needs_a_push_and_demo_pushes_the_box(capsys):
    world = load_world("push")
    assert not plan(world, include_movable=True).solved  # the box closes the only corridor
    through = plan(world)  # the world file says: plan through the movable boxes
    assert through.solved
    assert main(["demo", "--world", "push", "--no-render"]) == 0  # reached, no contact with a wall or block
    out = capsys.readouterr().out
    pushed = [line for line in out.splitlines() if "boxes pushed" in line]
    assert pushed and "middle box" in pushed[0] and "0 contact(s) with walls or fixed obstacles" in pushed[0]
    moved = int(pushed[0].split("middle box ")[1].split(" mm")[0])
    assert moved > 100  # [mm] out of the corridor
    assert "lower box" not in pushed[0] and "upper box" not in pushed[0]


def test_the_doorway_needs_a_turn_through_the_door():
    world = load_world("doorway")
    result = plan(world)
    assert result.solved and len(result.waypoints) > 1
    # the door is off the line from start to goal: the path leaves that line by far more than a footprint
    (sx, sy, _), (gx, gy, _) = world.start, world.goal
    off_line = [abs((gx - sx) * (y - sy) - (gy - sy) * (x - sx)) / math.dist((sx, sy), (gx, gy))
                for x, y in result.path]
    assert max(off_line) > 0.4
    # and it crosses the wall at x = 0.8 in the door
    crossing = np.interp(0.8, result.path[:, 0], result.path[:, 1])
    assert 0.84 < crossing < 0.96


def test_plan_through_boxes_is_a_boolean_setting():
    from sandbox.world import WorldError, parse_world

    text = 'bounds = [0, 0, 1, 1]\nstart = { x = 0.2, y = 0.2, heading_deg = 0 }\ngoal = { x = 0.8, y = 0.8, heading_deg = 0 }\n'
    assert parse_world(text + "[settings]\nplan_through_boxes = true\n").settings.plan_through_boxes
    assert not parse_world(text).settings.plan_through_boxes
    with pytest.raises(WorldError, match="settings.plan_through_boxes"):
        parse_world(text + '[settings]\nplan_through_boxes = "yes"\n')
