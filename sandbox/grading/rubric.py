"""The closed-loop rubric: credit for how far the robot got, in parts a TA would sign.

A ``reach`` test pays each run in three parts (shares of the test's points, set per test in
lab.toml; the defaults below):

* **position** (0.6) — full when the final distance ρ is within the position tolerance, falling
  linearly to zero at ``zero_at`` (5) times it;
* **heading** (0.3) — the same curve on |η| against the heading tolerance, times the position
  credit: a heading counts only where the robot got to;
* **time** (0.1) — only for a run that reached the goal (came to rest in it): full up to
  ``par_time`` (half) of the time limit, linear to zero at the limit.

A run that did not come to rest in the goal is judged by where it ended, with at most
``UNSETTLED`` of the position and heading parts: driving through the goal, or hovering in it, is
not reaching. A run where the student's code failed, or where the robot made no real progress
(it did not end at least half-way closer to the goal than it started), earns nothing — and pays
nothing on the behaviour tests (wheel limit, collisions, path length) either: a robot that never
moves scores 0 on every closed-loop test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["NOTHING", "PROGRESS_FRACTION", "UNSETTLED", "ReachShares", "RunCredit", "error_credit", "made_progress",
           "reach_credit", "time_credit"]

#: The most a run that did not come to rest in the goal earns of the position and heading parts.
UNSETTLED = 0.8
#: A run made real progress when it ended at most this fraction of its start distance from the goal.
PROGRESS_FRACTION = 0.5


@dataclass(frozen=True)
class ReachShares:
    """How a reach test's points split over one run (the shares sum to 1)."""

    position: float = 0.6
    heading: float = 0.3
    time: float = 0.1
    zero_at: float = 5.0  # × the tolerance: no credit for an error this large
    par_time: float = 0.5  # × the time limit: full time credit up to here


@dataclass(frozen=True)
class RunCredit:
    """One run's credit in [0, 1], and its parts (each already weighted by its share)."""

    position: float
    heading: float
    time: float

    @property
    def total(self) -> float:
        return self.position + self.heading + self.time

    def describe(self) -> str:
        return f"position {self.position:.2f} + heading {self.heading:.2f} + time {self.time:.2f}"


NOTHING = RunCredit(0.0, 0.0, 0.0)


def error_credit(error: float, tolerance: float, zero_at: float = 5.0) -> float:
    """1 within ``tolerance``, linear to 0 at ``zero_at``·tolerance (NaN: 0).

    >>> error_credit(0.005, 0.01), round(error_credit(0.03, 0.01), 9), error_credit(0.06, 0.01)
    (1.0, 0.5, 0.0)
    """
    error = abs(error)
    if not math.isfinite(error):
        return 0.0
    if error <= tolerance:
        return 1.0
    return max(0.0, (zero_at * tolerance - error) / ((zero_at - 1.0) * tolerance))


def time_credit(time: float, time_limit: float, par_time: float = 0.5) -> float:
    """1 up to ``par_time``·limit, linear to 0 at the limit.

    >>> time_credit(20.0, 60.0), time_credit(45.0, 60.0), time_credit(60.0, 60.0)
    (1.0, 0.5, 0.0)
    """
    par = par_time * time_limit
    if time <= par:
        return 1.0
    return max(0.0, (time_limit - time) / (time_limit - par)) if time_limit > par else 0.0


def made_progress(start_distance: float, final_distance: float, reached: bool = False) -> bool:
    """Real progress: reached, or ended at least half-way closer to the goal than it started."""
    return reached or final_distance <= PROGRESS_FRACTION * start_distance


def reach_credit(reached: bool, final_rho: float, final_eta: float, time: float, start_distance: float,
                 position_tolerance: float, heading_tolerance: float, time_limit: float,
                 shares: ReachShares = ReachShares(), has_heading: bool = True) -> RunCredit:
    """A run's reach credit (see the module text). ``has_heading`` False: the goal has no heading
    (any will do), so the heading part follows the position part."""
    if reached:
        return RunCredit(shares.position, shares.heading,
                         shares.time * time_credit(time, time_limit, shares.par_time))
    if not made_progress(start_distance, final_rho):
        return NOTHING
    position = error_credit(final_rho, position_tolerance, shares.zero_at)
    heading = error_credit(final_eta, heading_tolerance, shares.zero_at) if has_heading else 1.0
    return RunCredit(UNSETTLED * shares.position * position, UNSETTLED * shares.heading * heading * position, 0.0)
