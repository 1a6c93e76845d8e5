"""Path planning with OMPL: every built-in world is solved by every planner, the paths are clear of
the grown obstacles when re-checked densely on the exact geometry, a closed world is unsolvable, one
seed gives one path (across processes), and the optimising planners come close to the visibility-graph
optimum."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from sandbox.geometry import Pose
from sandbox.planning import (
    DEFAULT_ITERATIONS,
    PLANNER_NAMES,
    PLANNERS,
    PlanningError,
    check_radius,
    dense_points,
    footprint_checker,
    nearest_distance,
    pass_samples,
    plan,
    resolve_planner,
)
from sandbox import planning_reference
from sandbox.planning_reference import inflated_polygon, shortest_path, shortest_path_all_pairs
from sandbox.world import list_worlds, load_world, world_from_dict

WORLDS = [p.stem for p in list_worlds()]


def _world(obstacles: list[dict], bounds=(0.0, 0.0, 1.6, 1.0), start=(0.2, 0.5, 0.0), goal=(1.4, 0.5, 0.0),
           name: str = "test") -> object:
    return world_from_dict({
        "name": name,
        "bounds": list(bounds),
        "start": {"x": start[0], "y": start[1], "heading_deg": start[2]},
        "goal": {"x": goal[0], "y": goal[1], "heading_deg": goal[2]},
        "obstacles": obstacles,
    }, source=f"<{name}>")


def _wall(a, b, thickness=0.02) -> dict:
    return {"type": "wall", "from": list(a), "to": list(b), "thickness": thickness}


def assert_clear(world, result, include_movable: bool = True, step: float = 0.0005) -> None:
    """The path starts and ends at the world's poses and keeps the clearance everywhere (exact geometry)."""
    assert result.solved, result.message
    points = dense_points(result.path, step)
    clearance = world.clearance(points, include_movable=include_movable)
    assert clearance.min() >= result.clearance - 1e-9, f"path enters the grown obstacles by {result.clearance - clearance.min():.2e} m"
    assert result.min_clearance >= result.margin - 1e-9
    assert result.min_clearance == pytest.approx(clearance.min() - (result.clearance - result.margin), abs=2e-4)


# --- every world, every planner -------------------------------------------------------------------


@pytest.mark.parametrize("planner", PLANNER_NAMES)
@pytest.mark.parametrize("name", WORLDS)
def test_every_world_is_solved_by_every_planner(name, planner):
    world = load_world(name)
    result = plan(world, planner=planner, time_limit=0.25 if planner == "PRMstar" else None)
    assert_clear(world, result, include_movable=not world.settings.plan_through_boxes)
    start, goal = world.start, world.goal
    assert tuple(result.path[0]) == pytest.approx((start.x, start.y), abs=1e-9)
    assert tuple(result.path[-1]) == pytest.approx((goal.x, goal.y), abs=1e-9)
    assert result.waypoints[-1] == pytest.approx(tuple(goal))
    assert result.length >= math.dist(start[:2], goal[:2]) - 1e-9
    assert result.checks > 0 and result.time > 0
    assert result.planner == planner and result.space == "plane"
    n = len(result.waypoints)
    if math.isnan(result.refined_from):
        assert result.message.startswith(f"{planner} found a {result.length:.2f} m path with {n} waypoint")
    else:  # the optimizing pass after RRTConnect's or RRT's first solution found a shorter path
        assert planner in ("RRTConnect", "RRT") and result.refined_from > result.length
        digits = 2 if round(result.refined_from, 2) != round(result.length, 2) else 3
        assert result.message.startswith(f"{planner} found a {result.refined_from:.{digits}f} m path, a BFMT* "
                                         f"pass a {result.length:.{digits}f} m one with {n} waypoint")
    assert "\n" not in result.message
    assert result.reproducible == (planner != "PRMstar")


def test_waypoints_face_along_the_path_and_end_in_the_goal_pose():
    world = load_world("maze")
    result = plan(world)
    assert len(result.waypoints) >= 3
    points = [tuple(result.path[0])] + [(w.x, w.y) for w in result.waypoints]
    for i, w in enumerate(result.waypoints[:-1]):
        nxt = points[i + 2]
        assert w.theta == pytest.approx(math.atan2(nxt[1] - w.y, nxt[0] - w.x))
    assert np.allclose(result.path[1:], [(w.x, w.y) for w in result.waypoints])
    assert result.waypoints[-1] == Pose(world.goal.x, world.goal.y, world.goal.theta)


def test_margin_defaults_to_the_world_setting_and_can_be_raised():
    world = load_world("cluttered")
    default = plan(world)
    assert default.margin == world.settings.safety_margin
    assert default.clearance == pytest.approx(world.robot.radius + world.settings.safety_margin)
    wide = plan(world, margin=0.03)
    assert_clear(world, wide)
    assert wide.min_clearance >= 0.03 - 1e-9
    assert wide.length > default.length
    empty = load_world("empty")
    bigger = plan(empty, robot="turtlebot3-burger", margin=0.0)
    assert bigger.clearance == pytest.approx(0.105)
    assert_clear(empty, bigger)


def test_movable_boxes_are_obstacles_unless_excluded():
    push = load_world("push")  # plan_through_boxes: the robot pushes the box out of the corridor
    assert push.settings.plan_through_boxes
    assert not plan(push, include_movable=True).solved
    through = plan(push)
    assert through.solved and np.array_equal(through.path, plan(push, include_movable=False).path)
    assert_clear(push, through, include_movable=False)
    assert push.clearance(dense_points(through.path), include_movable=True).min() < 0  # it drives through a box
    # a world that does not say so keeps its boxes as obstacles
    world = dataclasses.replace(push, settings=dataclasses.replace(push.settings, plan_through_boxes=False),
                                obstacles=tuple(o for o in push.obstacles if o.name != "upper block"))
    assert_clear(world, plan(world), include_movable=True)


# --- the validity checker ---------------------------------------------------------------------


def _random_discs(size: float, count: int, seed: int = 7, polygons: bool = False):
    """A seeded square world of ``count`` discs (radii 0.10–0.25 m), start and goal near opposite
    corners and kept clear; ``polygons`` turns every third disc into a triangle."""
    rng = np.random.default_rng(seed)
    obstacles: list[dict] = []
    while len(obstacles) < count:
        r = float(rng.uniform(0.10, 0.25))
        x, y = (float(v) for v in rng.uniform(r, size - r, size=2))
        if min(math.dist((x, y), (0.2, 0.2)), math.dist((x, y), (size - 0.2, size - 0.2))) - r < 0.3:
            continue
        if polygons and len(obstacles) % 3 == 2:
            angles = rng.uniform(0, 2 * math.pi) + np.array([0.0, 2.1, 4.2])
            points = [[x + r * math.cos(a), y + r * math.sin(a)] for a in angles]
            obstacles.append({"type": "polygon", "points": points})
        else:
            obstacles.append({"type": "circle", "center": [x, y], "radius": r})
    return _world(obstacles, bounds=(0.0, 0.0, size, size), start=(0.2, 0.2, 45.0),
                  goal=(size - 0.2, size - 0.2, 45.0), name=f"discs{size:g}")


def _disc_or_named(name: str):
    return _random_discs(6.0, 36, polygons=True) if name == "discs" else load_world(name)


@pytest.mark.parametrize("name", ["cluttered", "maze", "slalom", "push", "discs"])
def test_grid_checker_agrees_with_the_exact_geometry(name):
    world = _disc_or_named(name)
    checker = footprint_checker(world, 0.045)
    rng = np.random.default_rng(7)
    xmin, ymin, xmax, ymax = world.bounds
    uniform = rng.uniform((xmin, ymin), (xmax, ymax), size=(20_000, 2))
    # and points crowded onto the border of the grown obstacles, where the grid must test exactly
    d = world.clearance(uniform) - checker.radius
    band = uniform[np.abs(d) < 0.01]
    jitter = band + rng.normal(scale=1e-4, size=band.shape)
    points = np.vstack([uniform, jitter])
    exact = checker.free(points)
    grid = np.array([checker.is_free(x, y) for x, y in points.tolist()])
    assert (grid == exact).all()
    assert 0 < checker.boundary_fraction < 0.1


def test_motions_never_cut_a_corner_or_slip_through_a_thin_wall():
    wall = _world([_wall((0.8, 0.0), (0.8, 0.7), thickness=0.002), {"type": "circle", "center": [1.2, 0.3], "radius": 0.05}])
    for resolution in (0.01, 0.05):
        checker = footprint_checker(wall, 0.036, resolution=resolution)
        rng = np.random.default_rng(3)
        a = rng.uniform((0.1, 0.1), (1.5, 0.9), size=(1500, 2))
        b = a + rng.normal(scale=0.3, size=a.shape)
        ok_ends = checker.free(a) & checker.free(b)
        verdicts = []
        for p, q in zip(a[ok_ends], b[ok_ends]):
            free = checker.motion_free(p, q)
            dense = wall.clearance(dense_points(np.array([p, q]), 0.0002)).min()
            if free:
                assert dense >= 0.036 - 1e-9, f"motion {p} → {q} passes {0.036 - dense:.2e} m too close"
            elif dense >= checker.radius + 0.002:
                pytest.fail(f"motion {p} → {q} refused with {dense - checker.radius:.4f} m to spare")
            verdicts.append(free)
        assert 0.2 < np.mean(verdicts) < 0.9
    # the very cut: a 6 cm motion over the end of the 2 mm wall, 35 mm above it (less than the
    # 36 mm clearance). Tested only at its ends and 5 cm on, at 36 mm, it would pass.
    checker = footprint_checker(wall, 0.036, resolution=0.05)
    a, b, sample = (0.77, 0.735), (0.83, 0.735), (0.82, 0.735)
    assert (wall.clearance(np.array([a, b, sample])) > 0.036).all()
    assert wall.clearance(np.array([(0.8, 0.735)]))[0] < 0.036
    assert checker.is_free(*a) and checker.is_free(*b)
    assert not checker.motion_free(a, b)
    assert check_radius(0.036, 0.05) == pytest.approx(math.hypot(0.036, 0.025))


@pytest.mark.parametrize("name", WORLDS + ["discs"])
def test_nearest_distance_is_the_exact_minimum_of_the_clearance(name):
    world = _disc_or_named(name)
    rng = np.random.default_rng(11)
    xmin, ymin, xmax, ymax = world.bounds
    result = plan(world)
    samples = [dense_points(result.path), rng.uniform((xmin, ymin), (xmax, ymax), size=(5000, 2)),
               np.array([[world.start.x, world.start.y]])]
    for points in samples:
        for movable in (True, False):
            assert nearest_distance(world, points, movable) == world.clearance(points, movable).min()


def test_plans_on_a_cluttered_disc_field_are_clear_and_reproducible():
    world = _random_discs(8.0, 64)
    first, again = plan(world, seed=3), plan(world, seed=3)
    assert_clear(world, first)
    assert np.array_equal(first.path, again.path) and first.checks == again.checks


def test_the_walk_stays_cheap_in_open_space():
    world = load_world("empty")
    result = plan(world)
    assert result.checks < 50  # a straight line across an empty arena takes a few long free steps


# --- failures are answers ---------------------------------------------------------------------


def test_a_world_with_no_passage_is_unsolvable():
    closed = _world([_wall((0.8, 0.0), (0.8, 1.0))])
    for planner in ("RRTConnect", "RRTstar", "PRMstar"):
        result = plan(closed, planner=planner)
        assert not result.solved and result.proven_unsolvable
        assert result.message.startswith("no path exists: start and goal are in separate free regions")
        assert len(result.path) == 0 and result.waypoints == () and math.isnan(result.length)


def test_a_passage_too_narrow_for_the_footprint_is_not_found_within_the_budget():
    # an 85 mm gap: too narrow for the 90 mm that footprint and margin need, so no proof of
    # separation from the coarse grid, and the planner must give up
    narrow = _world([_wall((0.8, 0.0), (0.8, 0.4575)), _wall((0.8, 0.5425), (0.8, 1.0))])
    result = plan(narrow, iterations=2000)
    assert not result.solved and not result.proven_unsolvable
    assert result.message.startswith("no path found within 2000 iterations by RRTConnect (")
    assert "validity checks" in result.message
    timed = plan(narrow, planner="PRMstar", time_limit=0.2)
    assert not timed.solved
    assert timed.message.startswith("no path found within 0.2 s by PRMstar (")
    wider = plan(narrow, margin=0.0)  # 70 mm fit through 85 mm
    assert_clear(narrow, wider)


@pytest.mark.parametrize("kwargs, expected", [
    ({"planner": "Dijkstra"}, "unknown planner 'Dijkstra': expected one of RRTConnect, RRT, RRTstar, InformedRRTstar, BITstar, PRMstar"),
    ({"space": "R3"}, "unknown state space 'R3': expected one of plane, se2, dubins, reedsshepp"),
    ({"start": (5.0, 0.5)}, "start (5, 0.5) is outside the bounds"),
    ({"goal": (0.52, 0.3)}, "goal (0.52, 0.3) is in collision: obstacles[0] 'first wall' is"),
    ({"start": (0.03, 0.5)}, "start (0.03, 0.5) is in collision: the arena wall is 30.0 mm away; the 35 mm footprint radius plus 10 mm margin need 45.3 mm"),
    ({"start": (0.5, 0.3)}, "start (0.5, 0.3) is in collision: it is inside obstacles[0] 'first wall'"),
    ({"planner": "prm*", "iterations": 100}, "PRMstar takes a time limit only"),
    ({"planner": "prm*", "space": "dubins"}, "PRMstar needs motions that can be driven both ways"),
    ({"seed": -1}, "seed: expected a whole number"),
    ({"time_limit": 0}, "time_limit: expected a positive number of seconds"),
    ({"iterations": 2.5}, "iterations: expected a positive whole number"),
    ({"margin": -0.01}, "margin: expected a length"),
    ({"robot": "r2d2"}, "unknown robot 'r2d2'"),
])
def test_bad_requests_raise_one_line_errors(kwargs, expected):
    world = load_world("corridor")
    with pytest.raises(PlanningError) as info:
        plan(world, **kwargs)
    assert str(info.value).startswith(expected)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_planner_names_are_case_insensitive_with_star_aliases():
    assert resolve_planner("rrtconnect") == "RRTConnect"
    assert resolve_planner("RRT*") == resolve_planner("rrtstar") == "RRTstar"
    assert resolve_planner("PRM*") == "PRMstar"
    assert resolve_planner("bit*") == resolve_planner("BITSTAR") == "BITstar"
    assert resolve_planner("Informed-RRT*") == resolve_planner("informedrrtstar") == "InformedRRTstar"
    assert set(PLANNERS.values()) == set(PLANNER_NAMES)
    with pytest.raises(TypeError):
        PLANNERS["astar"] = "AStar"  # read-only


# --- determinism ------------------------------------------------------------------------------

_CHILD = textwrap.dedent("""
    import json
    from sandbox.planning import plan
    from sandbox.world import load_world
    out = {}
    for world, planner in (("cluttered", "RRTConnect"), ("maze", "RRTstar"), ("slalom", "BITstar"), ("corridor", "RRT")):
        r = plan(load_world(world), planner=planner, seed=11, iterations=1500 if planner == "RRTstar" else None)
        out[f"{world}/{planner}"] = [list(w) for w in r.waypoints]
    print(json.dumps(out))
""")


def _child_waypoints() -> dict:
    done = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr  # no OMPL log lines, no nanobind leak report
    return json.loads(done.stdout)


def test_one_seed_gives_the_same_waypoints_across_processes():
    first, second = _child_waypoints(), _child_waypoints()
    assert first == second
    here = {}
    for key in first:
        world, planner = key.split("/")
        r = plan(load_world(world), planner=planner, seed=11, iterations=1500 if planner == "RRTstar" else None)
        here[key] = [list(w) for w in r.waypoints]
    assert here == first


def test_different_seeds_take_different_routes_around_a_pillar():
    pillar = _world([{"type": "circle", "center": [0.8, 0.5], "radius": 0.15}], name="pillar")
    sides, paths = set(), set()
    for seed in range(12):
        result = plan(pillar, seed=seed)
        assert_clear(pillar, result)
        points = dense_points(result.path, 0.002)
        passing = points[np.abs(points[:, 0] - 0.8) < 0.01]
        sides.add("above" if passing[:, 1].mean() > 0.5 else "below")
        paths.add(tuple(np.round(result.path.ravel(), 9)))
    assert sides == {"above", "below"}
    assert len(paths) > 2


# --- path quality -------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["RRTstar", "InformedRRTstar", "BITstar"])
@pytest.mark.parametrize("name", ["corridor", "maze"])
def test_optimising_planners_come_within_five_percent_of_the_shortest_path(name, planner):
    world = load_world(name)
    result = plan(world, planner=planner)  # default budget: a fixed number of iterations
    best = shortest_path(world, result.clearance)
    assert best.solved
    assert result.length <= 1.05 * best.length, f"{result.length:.3f} m vs the optimum {best.length:.3f} m"
    assert result.length >= 0.999 * best.length  # no path may be shorter than the true optimum


@pytest.mark.parametrize("name", WORLDS)
def test_the_default_plan_is_within_five_percent_of_the_optimum(name):
    world = load_world(name)
    best = shortest_path(world, world.robot.radius + world.settings.safety_margin,
                         include_movable=not world.settings.plan_through_boxes)
    for seed in (0, 1, 2):
        result = plan(world, seed=seed)  # RRTConnect: the shortest of a few seeded first solutions
        assert best.length * 0.999 <= result.length <= 1.05 * best.length, (seed, result.length, best.length)


def test_the_default_plan_is_within_five_percent_of_the_optimum_on_a_disc_field():
    # 100 discs over 10 m: a first solution wanders (4-14 % over); the optimizing pass comes close
    world = _random_discs(10.0, 100)
    best = shortest_path(world, world.robot.radius + world.settings.safety_margin)
    for seed in (0, 1, 2):
        result = plan(world, seed=seed)
        assert_clear(world, result)
        assert best.length * 0.999 <= result.length <= 1.05 * best.length, (seed, result.length, best.length)
        assert result.stop.endswith(f"then a BFMT* pass of {pass_samples(world)} samples")


def test_reference_shortest_path_is_valid_and_tight():
    world = load_world("cluttered")
    radius = 0.045
    best = shortest_path(world, radius)
    assert best.solved
    assert world.clearance(dense_points(best.path, 0.0002)).min() >= radius - 1e-9
    empty = load_world("empty")
    assert shortest_path(empty, radius).length == pytest.approx(math.dist(empty.start[:2], empty.goal[:2]))
    # the circumscribing polygon is outside the grown obstacle, but only just
    for obstacle in world.obstacles:
        ring = inflated_polygon(obstacle, radius)
        d = obstacle.signed_distance(ring)
        assert d.min() >= radius and d.max() < radius + 1e-4
    closed = _world([_wall((0.8, 0.0), (0.8, 1.0))])
    assert not shortest_path(closed, radius).solved


@pytest.mark.parametrize("name", ["corridor", "doorway", "maze", "parking", "push", "slalom", "discs", "closed"])
def test_bitangent_reference_equals_the_all_pairs_brute_force(name):
    if name == "closed":
        world = _world([_wall((0.8, 0.0), (0.8, 1.0)), {"type": "circle", "center": [0.4, 0.7], "radius": 0.1}])
    elif name == "discs":
        world = _random_discs(3.0, 9, seed=5, polygons=True)
    else:
        world = load_world(name)
    radius = world.robot.radius + world.settings.safety_margin
    fast, brute = shortest_path(world, radius), shortest_path_all_pairs(world, radius)
    assert fast.solved == brute.solved and fast.vertices == brute.vertices
    if brute.solved:
        assert fast.length == pytest.approx(brute.length, rel=1e-12, abs=1e-12)
        assert world.clearance(dense_points(fast.path, 0.0005)).min() >= radius - 1e-9
        assert fast.edges <= brute.edges  # the reduced graph: no edge the brute force would refuse


def test_the_bounded_second_pass_of_the_reference_is_still_exact(monkeypatch):
    world = _random_discs(5.0, 25, seed=2)
    radius = world.robot.radius + world.settings.safety_margin
    one_pass = shortest_path(world, radius)
    monkeypatch.setattr(planning_reference, "_FULL_PAIRS", 5)  # a first pass bounds the second
    two_pass = shortest_path(world, radius)
    assert two_pass.length == pytest.approx(one_pass.length, rel=1e-12) and two_pass.edges < one_pass.edges


# --- other state spaces -------------------------------------------------------------------------


@pytest.mark.parametrize("space", ["se2", "dubins", "reedsshepp"])
@pytest.mark.parametrize("name", ["doorway", "parking"])
def test_other_state_spaces_give_clear_paths_ending_in_the_goal_pose(name, space):
    world = load_world(name)
    result = plan(world, space=space)
    assert_clear(world, result)
    assert result.space == space
    assert result.waypoints[-1] == pytest.approx(tuple(world.goal))
    assert tuple(result.path[-1]) == pytest.approx(world.goal[:2], abs=1e-6)
    if space == "dubins":  # forward only, on curves no tighter than the turning radius
        steps = np.diff(result.path, axis=0)
        turn = np.abs(np.diff(np.unwrap(np.arctan2(steps[:, 1], steps[:, 0]))))
        lengths = np.linalg.norm(steps, axis=1)
        rho = 3 * world.robot.radius
        assert (turn <= (lengths[1:] + lengths[:-1]) / (2 * rho) * 1.05 + 1e-6).all()  # chords of arcs


def test_default_budgets_are_reproducible_iteration_counts():
    assert DEFAULT_ITERATIONS["plane"]["RRTstar"] > 0
    result = plan(load_world("doorway"), planner="RRTstar")
    assert result.stop == f"{DEFAULT_ITERATIONS['plane']['RRTstar']} iterations" and result.reproducible
    assert plan(load_world("doorway"), planner="RRTstar", time_limit=0.05).reproducible is False
    doorway = load_world("doorway")
    assert plan(doorway).stop == f"first solution (at most 20000 iterations), then a BFMT* pass of {pass_samples(doorway)} samples"
    assert plan(doorway, time_limit=1.0).stop == "first solution (at most 1 s)"  # no pass beside a clock
    assert plan(doorway, space="se2").stop == "first solution (at most 20000 iterations)"  # restarts, no pass


# --- quiet and cheap --------------------------------------------------------------------------


def test_import_is_cheap_and_the_process_exits_quietly():
    code = textwrap.dedent("""
        import sys
        import sandbox.planning as planning
        assert "ompl" not in sys.modules, "importing sandbox.planning imported OMPL"
        from sandbox.world import load_world
        world = load_world("corridor")
        for seed in (1, 2, 1):  # re-seeding makes OMPL complain unless silenced
            r = planning.plan(world, planner="RRTstar", seed=seed, iterations=300)
        planning.plan(world, planner="PRMstar", time_limit=0.05)
        print("ok", r.solved)
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok True"
    assert done.stderr == ""


def test_quiet_exit_flushes_and_keeps_the_exit_status():
    code = textwrap.dedent("""
        from ompl import base as ob
        from sandbox.planning import quiet_exit
        kept = ob.RealVectorStateSpace(2)  # alive at exit: nanobind would report it as leaked
        print("bye", end="")
        quiet_exit(3)
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 3
    assert done.stdout == "bye"
    assert "leaked" not in done.stderr
