"""Function checks: a student function against the reference (:mod:`sandbox.kinematics`) on
seeded inputs, partial credit by the fraction correct, a wrong answer compared with the classic
mistakes of :mod:`.mistakes` — or, for a function that builds on another of the student's, traced
to that helper when the answer is right given it (:data:`.mistakes.FOLLOW_ONS`). A lab names the
functions it tests; the engine knows how to check the functions registered here
(:data:`FUNCTION_CHECKS`). :func:`follow_on` points an odometry drive that fails at the function
test that already names its cause."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .. import kinematics as K
from ..contracts import finite_numbers
from ..geometry import Pose, wrap_angle
from ..labs import TestSpec, robot_dict
from ..robots import PRESETS
from .compare import (angle_diff, call_text, close, errors_reference, fmt, integrators, play_kinematic, pose_equal,
                      three_parse, ticks_motion, update_motion, vector_equal)
from .mistakes import FOLLOW_ONS, MISTAKES, Cause, HelperCall, Mistake
from .protocol import STOPPING_KINDS, CallResult, describe_failure, is_not_implemented
from .results import TestResult

__all__ = ["FUNCTION_CHECKS", "FunctionCheck", "failure_hint", "follow_on", "follow_ons", "function_test", "signature",
           "text_hint"]

@dataclass(frozen=True)
class FunctionCheck:
    """How to test one student function: seeded inputs, the judgement, the mistakes it knows."""

    name: str
    signature: str
    returns: str
    generate: Callable[[np.random.Generator], tuple]
    judge: Callable[[tuple, Any], tuple[bool, str]]  # (correct, what was expected)
    mistakes: tuple[Mistake, ...] = ()
    hint: str = ""
    #: (inputs, wrong answer, a call of the student's helpers) → the helpers that explain it (see .mistakes)
    follows: Callable[[tuple, Any, HelperCall], tuple[Cause, ...]] | None = None


def _rd(rng: np.random.Generator) -> tuple[float, float]:
    return float(rng.uniform(0.01, 0.05)), float(rng.uniform(0.06, 0.2))


def _vector_judge(reference: Callable, n: int, what: str) -> Callable[[tuple, Any], tuple[bool, str]]:
    def judge(args: tuple, value: Any) -> tuple[bool, str]:
        expected = list(reference(*args))
        got = finite_numbers(value, n)
        if got is None:
            return False, f"expected {what}, {n} finite numbers: {fmt(expected)}"
        return vector_equal(got, expected), f"expected {fmt(expected)}"
    return judge


def _gen_fk(rng):
    r, d = _rd(rng)
    return float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)), r, d


def _gen_r2w(rng):
    return (float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.1, 0.1)),
            float(rng.uniform(-3, 3)))


def _gen_pose(rng, low=-2.0, high=2.0) -> list[float]:
    return [float(rng.uniform(low, high)), float(rng.uniform(low, high)), float(rng.uniform(-math.pi, math.pi))]


def _gen_update(rng):
    r, d = _rd(rng)
    return _gen_pose(rng), float(rng.uniform(-8, 8)), float(rng.uniform(-8, 8)), float(rng.uniform(0.01, 0.1)), r, d


def _gen_ticks(rng):
    r, d = _rd(rng)
    tpr = float(rng.choice([360.0, 1000.0, 4096.0]))
    return _gen_pose(rng), int(rng.integers(-80, 81)), int(rng.integers(-80, 81)), tpr, r, d


def _odometry_judge(motion: Callable[..., tuple[float, float]]) -> Callable[[tuple, Any], tuple[bool, str]]:
    def judge(args: tuple, value: Any) -> tuple[bool, str]:
        distance, turn = motion(*args)
        candidates = integrators(args[0], distance, turn)
        expected = f"expected {fmt([candidates[0][0], candidates[0][1], wrap_angle(candidates[0][2])])} (Euler)"
        got = finite_numbers(value, 3)
        if got is None:
            return False, expected + ": a pose [x, y, theta] of three finite numbers"
        if any(pose_equal(got, c) for c in candidates):
            return True, expected
        # any other consistent integrator: no farther from the exact arc than Euler is
        arc = candidates[-1]
        spread = max(math.hypot(c[0] - arc[0], c[1] - arc[1]) for c in candidates[:-1])
        ok = math.hypot(got[0] - arc[0], got[1] - arc[1]) <= spread + 1e-9 and angle_diff(got[2], arc[2]) <= 1e-7
        return ok, expected
    return judge


def _gen_ik(rng):
    r, d = _rd(rng)
    return float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-4, 4)), r, d


def _gen_errors(rng):
    while True:
        pose, goal = _gen_pose(rng, 0.0, 2.0), _gen_pose(rng, 0.0, 2.0)
        rho, alpha, eta = K.pose_errors(Pose(*pose), Pose(*goal))
        if rho > 0.01 and abs(alpha) < math.pi - 1e-6 and abs(eta) < math.pi - 1e-6:
            return pose, goal


def _errors_judge(args: tuple, value: Any) -> tuple[bool, str]:
    expected = errors_reference(*args)
    got = finite_numbers(value, 3)
    if got is None:
        return False, f"expected (rho, alpha, eta), three finite numbers: {fmt(expected)}"
    ok = (close(got[0], expected[0]) and abs(got[1] - expected[1]) <= 1e-7 and abs(got[2] - expected[2]) <= 1e-7)
    return ok, f"expected {fmt(expected)}"


def _gen_three(rng):
    robots = [robot_dict(PRESETS[name]) for name in ("e-puck", "sparki", "turtlebot3-burger")]
    while True:
        pose, goal = _gen_pose(rng, 0.2, 1.8), _gen_pose(rng, 0.2, 1.8)
        if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) > 0.05:
            return pose, goal, robots[int(rng.integers(len(robots)))]


def _three_judge(args: tuple, value: Any) -> tuple[bool, str]:
    pose, goal, robot = args
    commands = three_parse(value)
    if commands is None:
        return False, "expected [[phi_l, phi_r, duration], ×3] with durations ≥ 0"
    limit = robot["max_wheel_speed"] * (1 + 1e-9)
    if any(abs(c[0]) > limit or abs(c[1]) > limit for c in commands):
        return False, f"expected wheel speeds within ±{robot['max_wheel_speed']:.4g} rad/s (the robot's limit)"
    end = play_kinematic(pose, commands, robot)[-1]
    ok = math.hypot(end.x - goal[0], end.y - goal[1]) <= 1e-3 and angle_diff(end.theta, goal[2]) <= 0.005
    return ok, f"expected them to end at the goal {fmt(goal)} (they end at {fmt(list(end))})"


def signature_hint(check: "FunctionCheck") -> str:
    return f"the contract is {check.signature} -> {check.returns}"


FUNCTION_CHECKS: dict[str, FunctionCheck] = {}


def _register(check: FunctionCheck) -> None:
    FUNCTION_CHECKS[check.name] = replace(check, follows=FOLLOW_ONS.get(check.name))


_register(FunctionCheck(
    "forward_kinematics", "forward_kinematics(phi_l, phi_r, r, d)", "(x_dot_r, y_dot_r, theta_dot)", _gen_fk, _vector_judge(K.forward_kinematics, 3, "(x_dot_r, y_dot_r, theta_dot)"),
    MISTAKES["forward_kinematics"],
    "ẋ_R = r(φ̇_L + φ̇_R)/2, ẏ_R = 0, θ̇ = r(φ̇_R − φ̇_L)/d"))

_register(FunctionCheck(
    "robot_to_world", "robot_to_world(theta, x_dot_r, y_dot_r, theta_dot)", "(x_dot_i, y_dot_i, theta_dot)", _gen_r2w, _vector_judge(K.robot_to_world_velocity, 3, "(x_dot_i, y_dot_i, theta_dot)"),
    MISTAKES["robot_to_world"],
    "ξ̇_I = T(θ)·ξ̇_R with T(θ) = [[cos θ, −sin θ, 0], [sin θ, cos θ, 0], [0, 0, 1]]"))

_register(FunctionCheck(
    "update_odometry", "update_odometry(pose, phi_l, phi_r, dt, r, d)", "[x, y, theta]", _gen_update, _odometry_judge(update_motion),
    MISTAKES["update_odometry"],
    "pose(k+1) = pose(k) + T(θ_k)·ξ̇_R·Δt with ξ̇_R from forward_kinematics"))

_register(FunctionCheck(
    "odometry_from_encoders", "odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d)", "[x, y, theta]", _gen_ticks, _odometry_judge(ticks_motion),
    MISTAKES["odometry_from_encoders"],
    "each wheel rolls s = r·2π·Δticks/ticks_per_rev; the robot moves (s_L + s_R)/2 and turns (s_R − s_L)/d"))

_register(FunctionCheck(
    "inverse_kinematics", "inverse_kinematics(x_dot, theta_dot, r, d)", "(phi_l, phi_r)", _gen_ik, _vector_judge(K.inverse_kinematics, 2, "(phi_l, phi_r)"),
    MISTAKES["inverse_kinematics"],
    "φ̇_L = (ẋ_R − θ̇·d/2)/r, φ̇_R = (ẋ_R + θ̇·d/2)/r"))

_register(FunctionCheck(
    "pose_errors", "pose_errors(pose, goal)", "(rho, alpha, eta)", _gen_errors, _errors_judge,
    MISTAKES["pose_errors"],
    "ρ = √(Δx² + Δy²), α = atan2(y_g − y_r, x_g − x_r) − θ_r, η = θ_g − θ_r, angles wrapped into (−π, π]"))

_register(FunctionCheck(
    "three_commands", "three_commands(pose, goal, robot)", "[[phi_l, phi_r, duration], ×3]", _gen_three, _three_judge,
    MISTAKES["three_commands"],
    "turn by α, drive ρ, turn by η − α; each command's wheel speeds from inverse_kinematics, durations ≥ 0"))


def signature(name: str, signatures: Mapping[str, str] | None = None) -> str:
    """The contract of a student function or class (``name`` may be ``Class.method`` or a call):
    the lab's own (``[student] signatures`` of lab.toml), else the engine's function check's."""
    base = name.split(".")[0].split("(")[0]
    if signatures and base in signatures:
        return signatures[base]
    if base in FUNCTION_CHECKS:
        return FUNCTION_CHECKS[base].signature
    return name


def failure_hint(name: str, result: CallResult, filename: str) -> str:
    """What to do about a call that did not return a value."""
    if result.kind == "missing":
        return f"define {signature(name)} at the top level of {filename} (names as in the README)"
    if is_not_implemented(result):
        inner = getattr(result, "function", None)
        return f"replace the `raise NotImplementedError` in {inner or name} with your code"
    if result.kind == "exception" and "TypeError" in (result.error or "") and "argument" in (result.error or ""):
        return f"check the arguments: the contract is {signature(name)}"
    if result.kind == "timeout":
        return "look for a loop that never ends; each call must return within a few milliseconds"
    if result.kind == "bad_output":
        return "return plain numbers in a list or tuple"
    return "run your function on this input yourself to see the error"


def text_hint(text: str, signature: str) -> str:
    if "not implemented" in text:
        return "replace the `raise NotImplementedError` with your code"
    if " is missing from " in text:
        return f"define {signature} at the top level of your file (names as in the README)"
    if "TypeError" in text and "argument" in text:
        return f"check the arguments: the contract is {signature}"
    if "returned" in text and "expected" in text:
        return "return plain numbers in the shape the README gives"
    if "did not return within" in text:
        return "look for a loop that never ends on this input; each call must return within a few milliseconds"
    return "fix the error above first: a run that fails with it cannot be judged"


def _helper_call(submission, own: str) -> HelperCall:
    """Calls the student's other functions (each answer asked once): None when one is missing or
    fails. A helper that hangs or brings its process down is not asked again: its own test says so,
    and the grader's time is the lab's budget."""
    answers: dict[tuple[str, str], Any] = {}
    broken: set[str] = set()

    def call(name: str, args: tuple) -> Any:
        key = (name, repr(args))
        if key not in answers:
            answers[key] = None
            if name != own and name not in broken and submission.has(name):
                result = submission.call(name, *args)
                answers[key] = result.value if result.ok else None
                if result.kind in STOPPING_KINDS:
                    broken.add(name)
        return answers[key]
    return call


def _helper_mistake(cause: Cause) -> tuple[str, str]:
    """(name, hint) of the classic mistake the helper's wrong answer shows (its own name and the
    lecture's formula when none matches)."""
    check = FUNCTION_CHECKS[cause.helper]
    for mistake in check.mistakes:
        try:
            if mistake.matches(cause.args, cause.value):
                return mistake.name, mistake.hint
        except (ArithmeticError, ValueError, TypeError):
            pass
    return cause.helper, check.hint or signature_hint(check)


def follow_on(result: TestResult, upstream: TestResult) -> TestResult:
    """An odometry drive that failed, when the function it runs failed its own test: the drift
    follows from that function, so its named mistake and hint lead here too."""
    if result.passed or upstream.passed or not upstream.hint:
        return result
    lines = [result.feedback]
    if upstream.mistakes:
        lines.append(f"recognised mistake: {', '.join(upstream.mistakes)}, as the {upstream.name} test above finds")
    return replace(result, feedback="\n".join(lines), mistakes=upstream.mistakes,
                   hint=f"this drift comes from {upstream.name}'s wrong answers (its test above): {upstream.hint}")


def follow_ons(specs, results: Sequence[TestResult]) -> tuple[TestResult, ...]:
    """Every odometry test's result, led by its function's own test where that failed (:func:`follow_on`)."""
    tests = {spec.function: result for spec, result in zip(specs, results) if spec.check == "function"}
    return tuple(follow_on(result, tests[spec.function]) if spec.check == "odometry" and spec.function in tests
                 else result for spec, result in zip(specs, results))


def function_test(spec: TestSpec, submission, filename: str) -> TestResult:
    check = FUNCTION_CHECKS[spec.function]
    base = dict(name=spec.name, check=spec.check, max_score=spec.points, hidden=spec.hidden,
                description=spec.description)
    rng = np.random.default_rng(spec.seed)
    cases = [check.generate(rng) for _ in range(spec.cases)]
    if not submission.has(check.name):
        result = CallResult(False, None, None, "missing")
        return TestResult(score=0.0, passed=False, feedback=describe_failure(check.name, result, filename),
                          hint=failure_hint(check.name, result, filename), cases=len(cases), **base)
    passed, first_failure, first_error, first_hint = 0, None, None, None
    mistakes: Counter[tuple[str, str]] = Counter()  # (mistake, the helper it is in; "" for this function)
    hints = {(m.name, ""): m.hint for m in check.mistakes}
    labels: dict[tuple[str, str], str] = {}  # how the feedback names a mistake in a helper
    helper = _helper_call(submission, check.name)
    for args in cases:
        result = submission.call(check.name, *args)
        if not result.ok:
            if first_error is None:
                first_error = f"{describe_failure(check.name, result, filename)} on {call_text(check.name, args)}"
                first_hint = failure_hint(check.name, result, filename)
            if result.kind in ("missing", "timeout", "crashed", "memory") or is_not_implemented(result):
                break  # every other input would fail the same way
            continue
        ok, expected = check.judge(args, result.value)
        if ok:
            passed += 1
            continue
        if first_failure is None:
            first_failure = f"{call_text(check.name, args)} returned {fmt(result.value)}; {expected}"
        causes = check.follows(args, result.value, helper) if check.follows else ()
        for cause in causes:  # right given the student's own helper: the helper is the mistake
            name, hint = _helper_mistake(cause)
            key = (name, cause.helper)
            mistakes[key] += 1
            hints[key] = (f"your {cause.helper} is wrong here and {check.name} builds on it (see the {cause.helper} "
                          f"test): {hint}")
            labels[key] = f"{name} in your {cause.helper}" if name != cause.helper else f"your {cause.helper}"
        if causes:
            continue
        for mistake in check.mistakes:
            try:
                if mistake.matches(args, result.value):
                    mistakes[(mistake.name, "")] += 1
            except (ArithmeticError, ValueError, TypeError):
                pass
    n = len(cases)
    score = round(spec.points * passed / n, 2)
    lines = [f"{passed} of {n} inputs correct"]
    for text in (first_error, first_failure):
        if text:
            lines.append(text)
    top = [key for key, _ in mistakes.most_common(2)]
    if top:
        named = ", ".join(f"{labels.get(key, key[0])} ({mistakes[key]} of {n - passed} wrong answers)" for key in top)
        lines.append(f"recognised mistake: {named}")
        hint = " — and ".join(hints[key] for key in top)
    elif first_error and not first_failure:
        hint = first_hint
    else:
        hint = check.hint or signature_hint(check)
    return TestResult(score=score, passed=passed == n, feedback="\n".join(lines), hint=hint, cases=n,
                      cases_passed=passed, mistakes=tuple(key[0] for key in top), **base)
