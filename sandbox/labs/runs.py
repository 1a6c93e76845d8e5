"""Running a lab's courses with a student's code: open-loop drives with the student's odometry
riding along, three commands played back, closed-loop controllers and waypoint followers.

Every run is seeded, so the same lab, course and file give the same trajectory, bit for bit.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import contracts
from ..contracts import short_repr
from ..geometry import Pose
from ..grading.protocol import STOPPING_KINDS, created
from ..kinematics import pose_errors
from ..runner import LiveRun, RunResult, goal_reached
from ..sim import Simulation
from ..world import World, WorldError, load_world
from .maps import map_run
from .spec import Course, CourseSet, Lab, LabError, SpecError, fit_lab, fit_world, load_lab
from .student import (StudentController, call_failure, call_methods, check_pose, missing_message, robot_dict,
                      submission_for)

__all__ = ["PLAYBACK_HZ", "LabRun", "TickInfo", "course_for_world", "planned_waypoints", "run_course", "run_course_sets",
           "run_courses", "run_lab", "run_lab_course"]

PLAYBACK_HZ = 200  # [Hz] three-command playback rate (durations are rounded to 5 ms)
LOCKSTEP_KINDS = ("controller", "waypoints", "obstacles")  # course kinds whose runs step together


@dataclass(frozen=True)
class TickInfo:
    """What the step-through view shows after one control tick (angles [rad], speeds [rad/s])."""

    tick: int
    t: float  # [s] after the tick
    pose: Pose  # the true pose
    estimate: tuple[float, float, float] | None  # the student's estimate (lab 1), if any
    target: Pose | None  # the goal or the current waypoint
    rho: float
    alpha: float
    eta: float
    requested: tuple[float, float]
    applied: tuple[float, float]
    saturated: tuple[bool, bool]  # the request was beyond the wheel's limit
    bumped: bool
    waypoint: int | None = None  # index of the waypoint driven to (lab 4)
    waypoints: int = 0
    note: str = ""
    accel_limited: tuple[bool, bool] = (False, False)  # the acceleration limit kept the wheel from its request


@dataclass(frozen=True)
class LabRun:
    """One run of a course with a student's code: the result, and what the checks need besides.

    ``error`` is set when the student's code failed during the run (then ``result`` may be None).
    ``estimates`` (open-loop runs) maps each odometry function to its N×3 estimates, one row per
    trajectory row (NaN where it failed); ``function_errors`` says why one failed.
    """

    course: Course
    course_set: CourseSet
    result: RunResult | None
    error: str | None = None
    estimates: Mapping[str, np.ndarray] = field(default_factory=dict)
    function_errors: Mapping[str, str] = field(default_factory=dict)
    commands: tuple[tuple[float, float, float], ...] = ()  # three_commands: what the student returned
    plan: Any = None  # waypoints: the PlanResult
    waypoints: tuple[Pose, ...] = ()  # waypoints: as given to the student (θ NaN = None)
    gave_up_at: float | None = None  # obstacles: [s] when the student set gave_up (None: never)
    shortest: float = math.nan  # obstacles: [m] the shortest path for the footprint (inf: none)
    answers: Any = None  # map: the student's searches and smoothing (sandbox.labs.maps.MapAnswers)
    partial: RunResult | None = None  # with ``error``: the run as far as it got, for its pictures only

    @property
    def trajectory(self):
        return None if self.result is None else self.result.trajectory


def _tick_info(sim: Simulation, tick: int, command, target: Pose | None, bumped: bool, estimate=None,
               waypoint=None, waypoints: int = 0, note: str = "") -> TickInfo:
    pose = sim.true_pose
    if target is not None and math.isfinite(target.x):
        rho, alpha, eta = pose_errors(pose, target)
        if math.isnan(target.theta):
            eta = math.nan
    else:
        rho = alpha = eta = math.nan
    limit = sim.robot.max_wheel_speed
    left, right = float(command[0]), float(command[1])
    applied = tuple(float(v) for v in sim.physics.wheel_speed)
    held = tuple(abs(a - goal) > 1e-9 for a, goal in zip(applied, sim.physics.target_speed))  # as the record has it
    return TickInfo(tick, sim.time, pose, None if estimate is None else tuple(estimate), target, rho, alpha, eta,
                    (left, right), applied, (abs(left) > limit, abs(right) > limit), bool(bumped),
                    waypoint, waypoints, note, held)


def _simulation(course: Course, course_set: CourseSet, **kw) -> Simulation:
    return Simulation(course.world, encoder_noise=course_set.encoder_noise, give_pose=course_set.true_pose, **kw)


def _open_loop_run(lab: Lab, course: Course, course_set: CourseSet, submission, functions: Sequence[str], seed: int,
                   on_tick, strict: bool) -> LabRun:
    """Fixed wheel commands; each odometry function the student has rides along on the encoders."""
    robot = course.robot
    r, d, tpr = robot.wheel_radius, robot.axle_length, robot.encoder_ticks_per_rev
    sim = _simulation(course, course_set)
    obs = sim.reset(seed)
    schedule = [(left, right) for left, right, duration in course.commands for _ in range(round(duration * sim.control_hz))]
    phases = [f"command {i + 1}/{len(course.commands)}" for i, (_, _, duration) in enumerate(course.commands)
              for _ in range(round(duration * sim.control_hz))]
    limit = course_set.time_limit_for(course)
    schedule = schedule[: round(limit * sim.control_hz)]
    live = [f for f in functions if submission.has(f)]
    errors: dict[str, str] = {f: missing_message(submission, f) for f in functions if f not in live}
    if strict and functions and not live:  # `lab run` needs at least one odometry function to show
        raise LabError(next(iter(errors.values())))
    rows = {f: np.full((len(schedule) + 1, 3), np.nan) for f in functions}
    estimate = {f: list(course.start) for f in live}
    last_ticks = obs.encoders

    def update(k: int, obs) -> None:
        nonlocal last_ticks
        dl, dr = obs.encoders[0] - last_ticks[0], obs.encoders[1] - last_ticks[1]
        last_ticks = obs.encoders
        for f in list(estimate):
            if k > 0:
                if lab.odometry[f] == "encoder_ticks":
                    args = (estimate[f], dl, dr, tpr, r, d)
                else:  # "wheel_speeds": the wheel speeds the encoders measured over the tick
                    scale = 2.0 * math.pi / tpr / obs.dt
                    args = (estimate[f], dl * scale, dr * scale, obs.dt, r, d)
                result = submission.call(f, *args)
                try:
                    if not result.ok:
                        raise call_failure(submission, f, result)
                    estimate[f] = check_pose(result.value, f)
                except LabError as exc:
                    if strict:
                        raise
                    errors[f] = str(exc)
                    del estimate[f]
                    continue
            rows[f][k] = estimate[f]

    primary = next((f for f in lab.odometry if f in estimate), None)  # the first that works is shown
    update(0, obs)
    for k, command in enumerate(schedule):
        # row k of the record: the state at t_k, the estimate from the encoders at t_k, the command
        obs = sim.step(command, estimate=estimate.get(primary) if primary else None, phase=phases[k])
        update(k + 1, obs)
        if on_tick is not None:
            on_tick(_tick_info(sim, k + 1, command, None, obs.bumped, estimate.get(primary),
                               note=f"tick {k + 1}/{len(schedule)}"))
    trajectory = sim.trajectory({"controller": "open loop", "lab": lab.number, "course": course.label,
                                 "commands": [list(c) for c in course.commands]})
    if primary and primary in estimate:
        trajectory.estimate[-1] = estimate[primary]
    drift = ""
    if primary:
        diff = rows[primary][:, :2] - trajectory.pose[:, :2]
        final = float(np.hypot(*diff[-1])) if np.all(np.isfinite(diff[-1])) else math.nan
        drift = f"; odometry ({primary}) drift at the end {final * 1000:.1f} mm"
    message = (f"drove {len(course.commands)} open-loop commands for {sim.time:.2f} s{drift}; "
               f"{trajectory.collision_count} collision(s)")
    result = RunResult(trajectory, "stopped", False, sim.time, math.nan, math.nan, trajectory.collision_count, message)
    return LabRun(course, course_set, result, None, MappingProxyType(rows), MappingProxyType(errors))


def _validate_three(value: Any, name: str) -> tuple[tuple[float, float, float], ...]:
    expected = "expected [[phi_l, phi_r, duration], ×3]: three commands of two wheel speeds (rad/s) and a duration (s)"
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != 3:
        raise LabError(f"{name} returned {short_repr(value)}: {expected}")
    commands = []
    for i, item in enumerate(value):
        numbers = contracts.finite_numbers(item, 3)
        if numbers is None:
            raise LabError(f"{name} returned {short_repr(item)} as command {i + 1}: {expected}")
        if numbers[2] < 0:
            raise LabError(f"{name} returned a negative duration {numbers[2]:g} s in command {i + 1}: {expected}")
        commands.append(numbers)
    return tuple(commands)  # type: ignore[return-value]


def _three_command_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick,
                       strict: bool) -> LabRun:
    """The student's three commands, played back at 200 Hz from standstill, with a pause between."""
    name = course_set.entry
    if not submission.has(name):
        raise LabError(missing_message(submission, name))
    result = submission.call(name, list(course.start), list(course.goal), robot_dict(course.robot))
    if not result.ok:
        raise call_failure(submission, name, result)
    commands = _validate_three(result.value, name)
    sim = _simulation(course, course_set, control_hz=PLAYBACK_HZ, ir=False)
    sim.reset(seed)
    limit = course_set.time_limit_for(course)
    pause = round(course_set.stop_time * PLAYBACK_HZ)
    schedule: list[tuple[tuple[float, float], str]] = []
    for i, (left, right, duration) in enumerate(commands):
        schedule += [((left, right), f"command {i + 1}/3")] * round(duration * PLAYBACK_HZ)
        schedule += [((0.0, 0.0), f"pause after command {i + 1}")] * pause
    ticks = round(limit * PLAYBACK_HZ)
    outcome = "timeout" if len(schedule) > ticks else ""
    goal = course.goal
    for k, (command, note) in enumerate(schedule[:ticks]):
        obs = sim.step(command, target=goal, phase=note)
        if on_tick is not None:
            on_tick(_tick_info(sim, k + 1, command, goal, obs.bumped, note=note))
    trajectory = sim.trajectory({"controller": "three commands", "lab": lab.number, "course": course.label,
                                 "commands": [list(c) for c in commands], "goal": list(goal)})
    pos_tol, head_tol = course_set.tolerances_for(course)
    rho, _, eta = pose_errors(trajectory.final_pose, goal)
    reached = not outcome and goal_reached(trajectory.final_pose, goal, pos_tol, head_tol)
    outcome = outcome or ("reached" if reached else "stopped")
    trajectory.meta = replace(trajectory.meta, outcome=outcome)  # the figures and the viewer name it
    texts = {"reached": "ended within the goal tolerance", "stopped": "ended outside the goal tolerance",
             "timeout": f"the commands last longer than the {limit:g} s limit"}
    message = (f"{texts[outcome]} after {sim.time:.2f} s; final error ρ = {rho * 1000:.1f} mm, η = {eta:+.3f} rad, "
               f"{trajectory.collision_count} collision(s)")
    run = RunResult(trajectory, outcome, reached, sim.time, rho, eta, trajectory.collision_count, message)
    return LabRun(course, course_set, run, commands=commands)


_plan_cache: dict[tuple, Any] = {}


def planned_waypoints(course: Course, course_set: CourseSet):
    """The OMPL plan for a course (seeded, so deterministic; cached per process)."""
    key = (course.world, course_set.planner, course_set.planner_seed)
    if key not in _plan_cache:
        from ..planning import plan

        result = plan(course.world, planner=course_set.planner, seed=course_set.planner_seed)
        if not result.solved:  # the course's fault, not the student's: grading stops (exit status 3)
            raise SpecError(f"course set {course_set.name!r}, run {course.label!r} ({course.world.source}): "
                            f"the planner found no path, so no student could drive it ({result.message})")
        _plan_cache[key] = result
    return _plan_cache[key]


@dataclass
class _ClosedLoop:
    """A closed-loop run under way: the student's controller, the run it drives, and what its
    LabRun needs at the end."""

    course: Course
    course_set: CourseSet
    controller: StudentController
    live: LiveRun
    plan: Any
    waypoints: tuple[Pose, ...]

    def finish(self) -> LabRun:
        course, course_set, controller = self.course, self.course_set, self.controller
        result = self.live.result()
        if course_set.kind != "obstacles":
            return LabRun(course, course_set, result, plan=self.plan, waypoints=self.waypoints)
        if controller.gave_up_at is not None:
            result = replace(result, message=f"gave up at {controller.gave_up_at:.2f} s; "
                                             + result.message.split("; ", 1)[-1])
        return LabRun(course, course_set, result, gave_up_at=controller.gave_up_at,
                      shortest=shortest_path_length(course))


def _closed_loop_start(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick
                       ) -> _ClosedLoop:
    """The student's controller object (lab 3) or waypoint state machine (lab 4) made, and its
    run set up; LabError when the object cannot be made."""
    name = course_set.entry
    if not submission.has(name):
        raise LabError(missing_message(submission, name))
    robot = course.robot
    plan, waypoints = None, ()
    if course_set.kind == "waypoints":
        if course.world.waypoints:  # fixed in the world file
            waypoints = tuple(course.world.waypoints) + (course.goal,)
        else:
            plan = planned_waypoints(course, course_set)
            waypoints = tuple(Pose(w.x, w.y, math.nan) for w in plan.waypoints[:-1]) + (course.goal,)
        args = (robot_dict(robot), [[w.x, w.y, None if math.isnan(w.theta) else w.theta] for w in waypoints])
    else:
        args = (robot_dict(robot), list(course.goal))
    made = created(submission.create(name, *args))
    if not made.ok:
        raise call_failure(submission, f"{name}({'robot, waypoints' if waypoints else 'robot, goal'})", made)
    obstacles = course_set.kind == "obstacles"  # lab 5: its own sensors (lidar where there is no IR ring)
    sim = _simulation(course, course_set, lidar=obstacles and not robot.ir.angles)
    controller = StudentController(submission, made.value, name, course.goal,
                                   start=None if course_set.true_pose else course.start,
                                   waypoints=waypoints, true_pose=lambda: sim.true_pose, watch_gave_up=obstacles)
    tick = itertools.count(1)

    def tick_hook(obs, command, ctrl) -> None:
        on_tick(_tick_info(sim, next(tick), command, ctrl.target, obs.bumped,
                           waypoint=ctrl.waypoint if waypoints else None, waypoints=len(waypoints)))

    pos_tol, head_tol = course_set.tolerances_for(course)
    meta = {"lab": lab.number, "course": course.label, "true_pose": course_set.true_pose}
    if waypoints:
        meta["waypoints"] = [[w.x, w.y, w.theta] for w in waypoints]
        if plan is not None:
            meta["planned_length"] = plan.length
            meta["plan_path"] = plan.path.tolist()  # drawn by the renderer
    live = LiveRun(course.world, controller, seed=seed, time_limit=course_set.time_limit_for(course),
                   position_tolerance=pos_tol, heading_tolerance=head_tol, settle_time=course_set.settle_time,
                   sim=sim, progress_rule=not obstacles,  # lab 5: wandering off round a wall is the method
                   on_tick=tick_hook if on_tick is not None else None, meta=meta)
    return _ClosedLoop(course, course_set, controller, live, plan, waypoints)


def _closed_loop_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick,
                     strict: bool) -> LabRun:
    """One closed-loop run, its controller stepped tick by tick."""
    run = _closed_loop_start(lab, course, course_set, submission, seed, on_tick)
    live, controller = run.live, run.controller
    while not live.finished:
        live.advance(controller.step(live.observation))
    return run.finish()


def _lockstep(lab: Lab, course_sets: Sequence[CourseSet], submission, seed: int | None) -> list[list[LabRun]]:
    """Every closed-loop run of the course sets driven together: each control tick, one exchange
    with the submission steps every run still going. The runs are independent simulations, so
    each trajectory is what the run would give alone (the student's objects share only their
    module, as they do run after run).

    A step that stops the student's process (it hangs, crashes, exits) fails its own run; the
    process is started afresh once and the other runs still going are driven again from their
    start, so one course that hangs costs that run alone. A second stop ends them all."""
    done: dict[tuple[int, int], LabRun] = {}
    going: dict[tuple[int, int], _ClosedLoop] = {}
    runs = {(s, k): (course_set, course) for s, course_set in enumerate(course_sets)
            for k, course in enumerate(course_set.runs)}

    def start(key) -> None:
        course_set, course = runs[key]
        try:
            going[key] = _closed_loop_start(lab, course, course_set, submission,
                                            course_set.seed if seed is None else seed, None)
        except SpecError:
            raise  # the course's fault (no path to plan): never charged to the student as a failed run
        except LabError as exc:
            done[key] = LabRun(course, course_set, None, str(exc))
        else:
            if going[key].live.finished:
                done[key] = going.pop(key).finish()

    for key in runs:
        start(key)
    restarted = False
    while going:
        order = list(going)
        calls = [run.controller.calls(run.live.observation) for run in going.values()]
        results = call_methods(submission, [call for run_calls in calls for call in run_calls])
        stopped = getattr(submission, "alive", True) is False
        culprit = next((i for i, r in enumerate(results) if not r.ok and r.kind in STOPPING_KINDS), None) if stopped else None
        at = 0
        for key, run_calls in zip(order, calls):
            run, mine = going[key], results[at:at + len(run_calls)]
            first, at = at, at + len(run_calls)
            if stopped and not (culprit is not None and first <= culprit < at):
                continue  # its object died with the process: below
            try:
                run.live.advance(run.controller.accept(run.live.observation, mine))
            except LabError as exc:
                why = f"{exc} (at t = {run.live.sim.time:.2f} s)" if stopped else str(exc)
                done[key] = LabRun(run.course, run.course_set, None, why, partial=run.live.failed(why))
                del going[key]
                continue
            if run.live.finished:
                done[key] = going.pop(key).finish()
        if not stopped:
            continue
        cause = results[culprit].error if culprit is not None else "the student's process was stopped"
        relaunch = getattr(submission, "relaunch", None)
        again = not restarted and relaunch is not None and relaunch().ok
        restarted = True
        for key in list(going):
            run = going.pop(key)
            if again:
                start(key)  # from its start, in the fresh process
            else:
                done[key] = LabRun(run.course, run.course_set, None,
                                   f"not run to the end: the student's process was stopped ({cause})")
    return [[done[s, k] for k in range(len(course_set.runs))] for s, course_set in enumerate(course_sets)]


def run_courses(lab: Lab | int | str, course_set: CourseSet, submission, seed: int | None = None) -> list[LabRun]:
    """Every run of a course set with a submission, as :func:`run_course` with ``strict=False``
    gives them one by one; closed-loop runs are driven in lockstep (:func:`_lockstep`)."""
    return run_course_sets(lab, [course_set], submission, seed)[0]


def run_course_sets(lab: Lab | int | str, course_sets: Sequence[CourseSet], submission,
                    seed: int | None = None) -> list[list[LabRun]]:
    """:func:`run_courses` for several course sets: the closed-loop runs of all of them in one
    lockstep, the others one by one (each set's own seed unless ``seed`` is given)."""
    lab = load_lab(lab)
    together = [cs for cs in course_sets if cs.kind in LOCKSTEP_KINDS]
    stepped = iter(_lockstep(lab, together, submission_for(lab, submission, capture_output=False, strict=True),
                             seed) if together else [])
    return [next(stepped) if cs.kind in LOCKSTEP_KINDS else
            [run_course(lab, cs, course, submission, seed, strict=False) for course in cs.runs] for cs in course_sets]


_shortest_cache: dict[World, float] = {}


def shortest_path_length(course: Course) -> float:
    """[m] The shortest collision-free path for the robot's footprint on a course (visibility
    graph, exact; inf when none exists), cached per process."""
    if course.world not in _shortest_cache:
        from ..planning_reference import shortest_path

        world = course.world
        _shortest_cache[world] = shortest_path(world, course.robot.radius,
                                               include_movable=not world.settings.plan_through_boxes).length
    return _shortest_cache[course.world]


def _map_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick, strict: bool
             ) -> LabRun:
    """Lab 6: the student's searches on the course's grid, the smoothed path driven (sandbox.labs.maps)."""
    tick = itertools.count(1)

    def tick_hook(sim, obs, command, follower, count) -> None:
        on_tick(_tick_info(sim, next(tick), command, follower.target, obs.bumped, waypoint=follower.index,
                           waypoints=count))

    outcome = map_run(lab, course, course_set, submission, seed, tick_hook if on_tick is not None else None, strict)
    return LabRun(course, course_set, outcome.result, outcome.error, waypoints=outcome.waypoints,
                  answers=outcome.answers)


def run_course(lab: Lab | int | str, courses: str | CourseSet | None = None, index: int | Course = 0,
               submission=None, seed: int | None = None, on_tick: Callable[[TickInfo], None] | None = None,
               strict: bool = True, functions: Sequence[str] | None = None) -> LabRun:
    """Run one course of a course set with a submission (default: the lab's reference solution).

    ``strict`` True raises LabError when the student's code fails; False records it in
    :attr:`LabRun.error` (what the checks do). ``on_tick`` receives a :class:`TickInfo` per tick.
    """
    lab = load_lab(lab)
    course_set = courses if isinstance(courses, CourseSet) else lab.course_set(courses or lab.run_courses)
    course = index if isinstance(index, Course) else course_set.runs[index]
    submission = submission_for(lab, submission, capture_output=False, strict=True)
    seed = course_set.seed if seed is None else seed
    try:
        if course_set.kind == "open_loop":
            odometry = tuple(lab.odometry) if functions is None else functions
            return _open_loop_run(lab, course, course_set, submission, odometry, seed, on_tick, strict)
        if course_set.kind == "three_commands":
            return _three_command_run(lab, course, course_set, submission, seed, on_tick, strict)
        if course_set.kind == "map":
            return _map_run(lab, course, course_set, submission, seed, on_tick, strict)
        return _closed_loop_run(lab, course, course_set, submission, seed, on_tick, strict)
    except SpecError:
        raise  # the course's fault: never charged to the student as a failed run
    except LabError as exc:
        if strict:
            raise
        return LabRun(course, course_set, None, str(exc))


def course_for_world(lab: Lab, world: str | Path | World, courses: str | None = None,
                     robot: str | None = None) -> tuple[CourseSet, Course]:
    """The lab's run settings on another world (its own start and goal; the lab's first
    open-loop commands for lab 1), fitted to ``robot`` — by default the lab's robot for that
    course, or the world's own when the world file names another."""
    course_set = lab.course_set(courses or lab.run_courses)
    if not isinstance(world, World):
        try:
            world = load_world(world)
        except WorldError as exc:
            raise LabError(str(exc)) from None
    template = course_set.runs[lab.run_index]
    if robot is None:
        robot = template.robot.name if world.robot_name == template.world.robot_name else world.robot_name
    try:
        fitted = fit_world(world, robot)
    except WorldError as exc:
        raise LabError(str(exc)) from None
    return course_set, Course(fitted.name, fitted, template.commands,
                              fitted.settings.time_limit / world.settings.time_limit)


def run_lab(lab: Lab | int | str, solution=None, world: str | Path | World | None = None, seed: int = 0,
            on_tick: Callable[[TickInfo], None] | None = None, robot: str | None = None) -> RunResult:
    """Run a solution (default: the lab's reference ``solution.py``) on the lab's default course,
    or on ``world`` from its start to its goal, and return the :class:`~sandbox.runner.RunResult`
    (``.trajectory`` holds every tick). Raises LabError when the solution cannot run. ``robot``:
    the course fitted to another robot (:func:`~.spec.fit_lab`)."""
    return run_lab_course(lab, solution, world, seed, on_tick, robot).result


def run_lab_course(lab: Lab | int | str, solution=None, world: str | Path | World | None = None, seed: int = 0,
                   on_tick: Callable[[TickInfo], None] | None = None, robot: str | None = None) -> LabRun:
    """:func:`run_lab`, returning the :class:`LabRun` (with the plan, waypoints and estimates)."""
    lab = fit_lab(load_lab(lab), robot)
    if world is None:
        course_set = lab.course_set(lab.run_courses)
        course = course_set.runs[lab.run_index]
    else:
        course_set, course = course_for_world(lab, world, robot=robot)
    return run_course(lab, course_set, course, solution, seed=seed, on_tick=on_tick, strict=True)
