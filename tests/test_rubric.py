"""The closed-loop rubric's curves (sandbox/grading/rubric.py), without any physics."""

import doctest
import math

import pytest

from sandbox.grading import rubric
from sandbox.grading.rubric import (NOTHING, UNSETTLED, ReachShares, error_credit, made_progress, reach_credit,
                                    time_credit)

TOL, HEAD, LIMIT = 0.01, 0.05, 60.0


def test_doctests():
    assert doctest.testmod(rubric).failed == 0


@pytest.mark.parametrize("error, credit", [(0.0, 1.0), (0.01, 1.0), (0.02, 0.75), (0.03, 0.5), (0.05, 0.0),
                                           (0.2, 0.0), (-0.03, 0.5), (math.nan, 0.0), (math.inf, 0.0)])
def test_error_credit_is_full_within_the_tolerance_and_linear_to_zero_at_five_times(error, credit):
    assert error_credit(error, TOL) == pytest.approx(credit)


def test_time_is_full_up_to_half_the_limit_then_linear_to_zero():
    assert [time_credit(t, LIMIT) for t in (5.0, 30.0, 40.0, 60.0, 80.0)] == pytest.approx([1, 1, 2 / 3, 0, 0])


def test_a_reached_run_earns_everything_but_late_time():
    on_time = reach_credit(True, 0.003, 0.01, 20.0, 1.0, TOL, HEAD, LIMIT)
    assert on_time.total == pytest.approx(1.0)
    late = reach_credit(True, 0.003, 0.01, 50.0, 1.0, TOL, HEAD, LIMIT)
    assert late.position == 0.6 and late.heading == 0.3 and late.time == pytest.approx(0.1 / 3)


def test_position_comes_first_then_the_heading():
    position_only = reach_credit(False, 0.004, 1.5, 20.0, 1.0, TOL, HEAD, LIMIT)
    assert position_only.position == pytest.approx(UNSETTLED * 0.6) and position_only.heading == 0.0
    # the right heading far from the goal is worth nothing: the heading counts where the robot got to
    far = reach_credit(False, 0.2, 0.0, 20.0, 1.0, TOL, HEAD, LIMIT)
    assert far.total == 0.0
    half_way = reach_credit(False, 0.03, 0.0, 20.0, 1.0, TOL, HEAD, LIMIT)
    assert half_way.position == pytest.approx(UNSETTLED * 0.6 * 0.5)
    assert half_way.heading == pytest.approx(UNSETTLED * 0.3 * 0.5)


def test_a_run_that_does_not_come_to_rest_earns_less_than_one_that_does():
    hovering = reach_credit(False, 0.002, 0.01, 20.0, 1.0, TOL, HEAD, LIMIT)
    settled = reach_credit(True, 0.002, 0.01, 20.0, 1.0, TOL, HEAD, LIMIT)
    assert hovering.total == pytest.approx(UNSETTLED * 0.9) and hovering.total < settled.total


def test_no_progress_no_credit():
    assert not made_progress(1.0, 0.6) and made_progress(1.0, 0.5) and made_progress(1.0, 2.0, reached=True)
    assert reach_credit(False, 0.6, 0.0, 3.0, 1.0, TOL, HEAD, LIMIT) == NOTHING
    # a goal within 5 tolerances of the start: staying put is still no progress
    assert reach_credit(False, 0.04, 0.0, 3.0, 0.04, TOL, HEAD, LIMIT) == NOTHING


def test_shares_are_the_spec_s():
    shares = ReachShares(position=0.5, heading=0.5, time=0.0)
    assert reach_credit(True, 0.0, 0.0, 59.0, 1.0, TOL, HEAD, LIMIT, shares).total == pytest.approx(1.0)
    no_heading = reach_credit(False, 0.005, 3.0, 20.0, 1.0, TOL, HEAD, LIMIT, has_heading=False)
    assert no_heading.heading == pytest.approx(UNSETTLED * 0.3)
