"""The shapes of plain data, each checked in one place so every message of a kind reads the same.

Plain data is what crosses between a student's code and ours: numbers, strings, lists and dicts.
Here: N finite numbers, a wheel command, a pose, a 'left,right,seconds;…' command list, a value
turned into plain data, and the short texts (a value's short repr, one line) messages quote.
Standard library only, and numpy is never imported here, so it is cheap to import anywhere.
"""

from __future__ import annotations

import math
import sys
from typing import Any, Callable

from .errors import InputError

__all__ = [
    "ContractError", "NotPlain", "finite_numbers", "one_line", "pose", "short_repr", "to_plain", "wheel_command",
    "wheel_commands",
]

WHEEL_COMMAND = "expected [phi_l, phi_r], two finite wheel speeds in rad/s"
POSE = "expected [x, y, theta], three finite numbers (m, m, rad)"


class ContractError(InputError):
    """A value of the wrong shape; the text names who gave it, the value and what was expected."""


class NotPlain(ContractError):
    """A value that is not plain data; the text says what it is ("a set", "a value nested too deeply")."""


def short_repr(value: Any, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, for quoting a value in a message."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(text: object, limit: int = 240) -> str:
    """Collapse whitespace and shorten, so a message always fits one line."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def finite_numbers(value: Any, count: int) -> tuple[float, ...] | None:
    """``value`` as ``count`` finite floats, or None when it is anything else.

    A list, tuple or 1-D array of real numbers passes; strings, bools, dicts, NaN, infinities
    and integers too large for a float do not.
    """
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != count:
        return None
    numbers = []
    try:
        for v in value:
            if isinstance(v, (bool, str, bytes)):
                return None
            number = float(v)
            if not math.isfinite(number):
                return None
            numbers.append(number)
    except (TypeError, ValueError, OverflowError):
        return None
    return tuple(numbers) if len(numbers) == count else None


def wheel_command(value: Any, who: str, error: Callable[[str], Exception] = ContractError) -> tuple[float, float]:
    """A wheel command → (φ̇_L, φ̇_R) [rad/s]; ``error("<who> <value>: expected …")`` otherwise.

    ``who`` names the giver, e.g. ``"Controller.step returned"``.
    """
    numbers = finite_numbers(value, 2)
    if numbers is None:
        raise error(f"{who} {short_repr(value)}: {WHEEL_COMMAND}")
    return numbers  # type: ignore[return-value]


def pose(value: Any, who: str, error: Callable[[str], Exception] = ContractError) -> list[float]:
    """A pose → [x, y, θ] (m, m, rad; θ as given); ``error("<who> <value>: expected …")`` otherwise."""
    numbers = finite_numbers(value, 3)
    if numbers is None:
        raise error(f"{who} {short_repr(value)}: {POSE}")
    return list(numbers)


def wheel_commands(text: str) -> tuple[tuple[float, float, float], ...]:
    """'left,right,seconds;…' → ((φ̇_L [rad/s], φ̇_R [rad/s], duration [s]), …).

    Raises ContractError naming the entry: ``entry 2 '3,x,1': expected 'left,right,seconds' numbers``.
    """
    commands = []
    for i, part in enumerate(p for p in text.split(";") if p.strip()):
        try:
            left, right, duration = (float(f) for f in part.split(","))
        except ValueError:
            raise ContractError(f"entry {i + 1} {part.strip()!r}: expected 'left,right,seconds' numbers") from None
        if not all(math.isfinite(v) for v in (left, right, duration)) or duration <= 0:
            raise ContractError(f"entry {i + 1} {part.strip()!r}: expected finite speeds and a positive duration")
        commands.append((left, right, duration))
    if not commands:
        raise ContractError("expected at least one 'left,right,seconds' entry")
    return tuple(commands)


def to_plain(value: Any, depth: int = 0) -> Any:
    """What a JSON round trip would give: tuples → lists, numpy arrays → lists, numpy scalars →
    Python numbers. Raises :class:`NotPlain` for anything else (a set, an object, 33 levels deep)."""
    if depth > 32:
        raise NotPlain("a value nested too deeply")
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, (list, tuple)):
        return [to_plain(v, depth + 1) for v in value]
    if isinstance(value, dict):
        return {str(k): to_plain(v, depth + 1) for k, v in value.items()}
    numpy = sys.modules.get("numpy")  # a numpy value means numpy is loaded; never import it here
    if numpy is not None:
        if isinstance(value, numpy.ndarray):
            if value.dtype.kind in "biuf":
                return value.tolist()
            return [to_plain(v, depth + 1) for v in value.tolist()]
        if isinstance(value, numpy.generic):
            return value.item()
    kind = type(value).__name__
    raise NotPlain(f"{'an' if kind[:1].lower() in 'aeiou' else 'a'} {kind}")
