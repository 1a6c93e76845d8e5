"""Checks of what a submission returned: N finite numbers, a wheel command."""

from __future__ import annotations

import math
from typing import Any, Sequence

__all__ = ["check_numbers", "check_wheel_command", "short_repr"]

_WHEEL_EXPECTED = "expected two wheel speeds [φ̇_L, φ̇_R] in rad/s"


def short_repr(v: Any, limit: int = 40) -> str:
    try:
        r = repr(v)
    except Exception:
        r = f"<{type(v).__name__}>"
    return r if len(r) <= limit else r[: limit - 1] + "…"


def _type_phrase(v: Any) -> str:
    name = type(v).__name__
    return ("an " if name[:1].lower() in "aeiou" else "a ") + name


def _is_real_number(x: Any) -> bool:
    if isinstance(x, bool):
        return False
    if isinstance(x, (int, float)):
        return True
    t = type(x)
    if getattr(t, "__module__", "") == "numpy" and hasattr(x, "dtype") and getattr(x, "ndim", 1) == 0:
        return getattr(x.dtype, "kind", "") in "iuf"
    return False


def check_numbers(
    value: Any,
    length: int,
    what: str,
    expected: str,
    names: Sequence[str] | None = None,
) -> tuple[bool, tuple[float, ...] | str]:
    """Check that ``value`` is a sequence of ``length`` finite real numbers.

    Returns ``(True, tuple_of_floats)`` or ``(False, message)`` where the
    message reads e.g. ``"controller.step returned None; expected ..."``.
    Lists, tuples and 1-D numpy arrays are accepted; bools, strings, None,
    NaN, infinities and numbers too large for a float are refused.
    """
    if value is None:
        return False, f"{what} returned None; {expected}"
    if isinstance(value, (str, bytes)):
        return False, f"{what} returned the string {short_repr(value)}; {expected}"
    if isinstance(value, bool) or _is_real_number(value):
        return False, f"{what} returned a single number ({short_repr(value)}); {expected}"
    if isinstance(value, dict):
        return False, f"{what} returned a dict; {expected}"
    if getattr(type(value), "__module__", "") == "numpy" and hasattr(value, "tolist"):
        if getattr(value, "ndim", 1) != 1:
            return False, f"{what} returned a numpy array of shape {getattr(value, 'shape', '?')}; {expected}"
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        return False, f"{what} returned {_type_phrase(value)}; {expected}"
    n = len(value)
    if n != length:
        kind = type(value).__name__
        return False, f"{what} returned a {kind} of {n} value{'s' if n != 1 else ''}; {expected}"
    out = []
    for i, x in enumerate(value):
        where = names[i] if names and i < len(names) else f"position {i}"
        if not _is_real_number(x):
            return False, f"{what} returned {short_repr(x)} ({_type_phrase(x)}) for {where}; {expected}"
        try:
            f = float(x)
        except (OverflowError, ValueError):
            return False, f"{what} returned a number too large for {where}; {expected}"
        if not math.isfinite(f):
            return False, f"{what} returned {f!r} for {where}, not a finite number; {expected}"
        out.append(f)
    return True, tuple(out)


def check_wheel_command(value: Any, what: str = "controller.step") -> tuple[bool, tuple[float, float] | str]:
    """Check a controller's wheel command: two finite wheel speeds [φ̇_L, φ̇_R] in rad/s.

    ``(True, (phi_dot_l, phi_dot_r))`` or ``(False, message)``, e.g.
    ``"controller.step returned None; expected two wheel speeds [φ̇_L, φ̇_R] in rad/s"``.
    """
    return check_numbers(value, 2, what, _WHEEL_EXPECTED, names=("φ̇_L", "φ̇_R"))  # type: ignore[return-value]
