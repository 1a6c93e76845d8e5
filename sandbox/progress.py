"""The one progress bar: videos (frames) and batches (submissions) report through it."""

from __future__ import annotations

import sys
import time as _time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """A one-line progress bar on stderr: percentage, items done and their rate.

    On a terminal it redraws in place at most ten times a second; otherwise it prints a line
    at every quarter. Wall-clock time is only displayed, never written to any output file.
    """

    def __init__(self, total: int, label: str, enabled: bool = True, stream: TextIO | None = None,
                 unit: str = "frames", rate_unit: str = "fps"):
        self.total, self.label, self.enabled = max(1, total), label, enabled
        self.unit, self.rate_unit = unit, rate_unit
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = self.last = _time.monotonic()
        self.count = 0
        self.quarter = 0

    def update(self, count: int = 1) -> None:
        self.count += count
        if not self.enabled:
            return
        now = _time.monotonic()
        if self.tty and (now - self.last >= 0.1 or self.count >= self.total):
            self.last = now
            self.stream.write("\r" + self._line(now))
            self.stream.flush()
        elif not self.tty and self.count * 4 // self.total > self.quarter:
            self.quarter = self.count * 4 // self.total
            self.stream.write(self._line(now) + "\n")
            self.stream.flush()

    def _line(self, now: float) -> str:
        frac = min(1.0, self.count / self.total)
        bar = "█" * int(round(24 * frac)) + "·" * (24 - int(round(24 * frac)))
        rate = self.count / max(now - self.start, 1e-9)
        return f"{self.label} {100 * frac:3.0f}% |{bar}| {self.count}/{self.total} {self.unit}, {rate:.0f} {self.rate_unit}"

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\r" + self._line(_time.monotonic()) + "\n")
            self.stream.flush()
