"""The one base class of the errors a user can fix: a world file, a lab spec, a solution, an option.

Each subsystem raises its own subclass (:class:`~sandbox.world.WorldError`,
:class:`~sandbox.labs.LabError`, :class:`~sandbox.grading.grade.GradingError`,
:class:`~sandbox.planning.PlanningError`, …); ``sandbox`` on the command line catches
:class:`InputError` and prints its text, one line, with exit status 2.
"""

from __future__ import annotations

__all__ = ["FieldError", "InputError"]


class InputError(ValueError):
    """Something the user gave us cannot be used. ``str()`` is one line: where, the value, what was expected."""


class FieldError(InputError):
    """A field of a file that cannot be used: ``source: field: expected``."""

    def __init__(self, source: str, field_name: str, expected: str):
        self.source, self.field, self.expected = source, field_name, expected
        super().__init__(f"{source}: {field_name}: {expected}")
