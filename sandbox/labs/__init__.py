"""The labs: their specs (``labs/<lab>/lab.toml``), loading a student's file, and running it.

A lab folder holds ``README.md`` (the challenge), ``template.py`` (what students fill in),
``solution.py`` (the reference, plain Python; in the repository only) and ``lab.toml`` (the
grading spec). :mod:`.spec` reads the spec into frozen dataclasses, :mod:`.student` imports a
solution file with messages a student can act on and wraps a student's controller object
(dict in, list out) into the runner's protocol, and :mod:`.runs` runs a lab's courses. The
checks themselves live in :mod:`sandbox.grading.checks`; ``check_lab`` is theirs, re-exported
here (lazily) for notebooks.

From Python (a notebook)::

    from sandbox import labs
    lab = labs.load_lab(3)
    result = labs.run_lab(lab, "my_solution.py")        # a RunResult
    result.trajectory                                     # poses, wheel speeds, …
    report = labs.check_lab(lab, "my_solution.py")      # a LabReport
    print(report.summary())

The student contract (plain data both ways; student code never imports ``sandbox``):

* robot: ``{"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
  "encoder_ticks_per_rev", "radius"}`` in m, rad/s, rad/s², ticks per revolution;
* a pose or goal: ``[x, y, theta]`` (m, m, rad); a waypoint: ``[x, y, theta or None]``;
* an observation: the dict of :meth:`sandbox.sim.Observation.as_dict` (``pose`` is None when
  the course withholds it, except at the first tick, when it is the start pose);
* a controller's ``step(obs)`` returns ``[phi_l, phi_r]`` in rad/s.
"""

from __future__ import annotations

from typing import Any

from .runs import (PLAYBACK_HZ, LabRun, TickInfo, course_for_world, planned_waypoints, run_course, run_course_sets,
                   run_courses, run_lab,
                   run_lab_course)
from .hidden import with_hidden
from .spec import (CHECK_KINDS, CLOSED_LOOP_KINDS, COURSE_KINDS, LABS_DIR, ODOMETRY_INPUTS, Course, CourseSet, Lab,
                   LabError, SpecError, TestSpec, fit_lab, fit_world, lab_directory, lab_folders, list_labs, load_lab,
                   parse_lab)
from .student import (InProcessSubmission, StudentController, check_command, check_pose, load_solution,
                      reference_solution, robot_dict, submission_for)

__all__ = [
    "CHECK_KINDS", "CLOSED_LOOP_KINDS", "COURSE_KINDS", "LABS_DIR", "ODOMETRY_INPUTS", "PLAYBACK_HZ", "Course",
    "CourseSet", "InProcessSubmission", "Lab", "LabError", "LabRun", "SpecError", "fit_lab", "fit_world", "StudentController", "TestSpec", "TickInfo", "check_command",
    "check_lab", "check_pose", "course_for_world", "lab_directory", "lab_folders", "list_labs", "load_lab", "load_solution",
    "parse_lab", "planned_waypoints", "reference_solution", "robot_dict", "run_course", "run_course_sets", "run_courses", "run_lab", "run_lab_course",
    "submission_for", "with_hidden",
]


def __getattr__(name: str) -> Any:
    if name == "check_lab":  # the checks are grading's, a layer above the labs (PEP 562: imported when used)
        from ..grading.checks import check_lab

        return check_lab
    raise AttributeError(f"module 'sandbox.labs' has no attribute {name!r}")
