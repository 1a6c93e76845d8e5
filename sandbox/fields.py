"""Typed access to parsed TOML or YAML (lab specs, world files, ROS map YAML) that names the file
and the field in every error: ``labs/lab3/lab.toml: courses.poses.kind: expected one of …``."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

from .contracts import short_repr
from .errors import FieldError

__all__ = ["FieldReader"]


class FieldReader:
    """Reads the fields of one file; ``error(source, field, expected)`` builds what it raises."""

    def __init__(self, source: str, error: Callable[[str, str, str], Exception] = FieldError):
        self.source = source
        self.error = error

    def fail(self, where: str, expected: str) -> Exception:
        return self.error(self.source, where, expected)

    def table(self, value: Any, where: str, required: set[str], optional: set[str]) -> dict:
        """A table with exactly these keys (``where`` "" is the file's top level)."""
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a table, got {short_repr(value)}")
        for key in value:
            if key not in required | optional:
                raise self.fail(f"{where}.{key}" if where else str(key),
                                f"unknown key; expected one of {', '.join(sorted(required | optional))}")
        for key in sorted(required):
            if key not in value:
                raise self.fail(f"{where}.{key}" if where else key, "missing; this field is required")
        return value

    def string(self, value: Any, where: str, choices: Sequence[str] | None = None) -> str:
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string, got {short_repr(value)}")
        if choices is not None and value not in choices:
            raise self.fail(where, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def strings(self, value: Any, where: str) -> tuple[str, ...]:
        if not isinstance(value, list):
            raise self.fail(where, f"expected a list of names, got {short_repr(value)}")
        return tuple(self.string(v, f"{where}[{i}]") for i, v in enumerate(value))

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {short_repr(value)}")
        return value

    def number(self, value: Any, where: str, positive: bool = False, nonnegative: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, f"expected a number, got {short_repr(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(where, f"expected a finite number, got {value}")
        if positive and value <= 0:
            raise self.fail(where, f"expected a positive number, got {value:g}")
        if nonnegative and value < 0:
            raise self.fail(where, f"expected a number ≥ 0, got {value:g}")
        return value

    def integer(self, value: Any, where: str, minimum: int = 0) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"expected a whole number, got {short_repr(value)}")
        if value < minimum:
            floor = "a positive whole number" if minimum == 1 else f"a whole number ≥ {minimum}"
            raise self.fail(where, f"expected {floor}, got {value}")
        return value

    def point(self, value: Any, where: str) -> tuple[float, float]:
        """[x, y] in metres."""
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(where, f"expected [x, y] in metres, got {short_repr(value)}")
        return self.number(value[0], f"{where}[0]"), self.number(value[1], f"{where}[1]")

    def numbers(self, value: Any, where: str, count: int, shape: str) -> tuple[float, ...]:
        """A list of ``count`` finite numbers; ``shape`` says what they are, e.g. "[x, y, theta] (m, m, rad)"."""
        if not isinstance(value, list) or len(value) != count:
            raise self.fail(where, f"expected {shape}, got {short_repr(value)}")
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
            raise self.fail(where, f"expected {shape}, got {short_repr(value)}")
        return tuple(float(v) for v in value)
