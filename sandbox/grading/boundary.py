"""Which boundary confines a submission here: the strongest available, or a refusal.

Untrusted code runs only inside a kernel-enforced boundary: bubblewrap first, the Landlock
fallback where namespaces cannot be created, and with neither the grader refuses — unless the
instructor says the code is trusted (``trusted=True``, ``--trusted-code``), when the
``"rlimits"`` set-up (no kernel boundary on files) is used.
"""

from __future__ import annotations

import os
from typing import Any

from .bwrap import BubblewrapLauncher
from .fallback import FallbackLauncher
from .launcher import Launcher, LaunchError
from .limits import Limits
from .runtime import RuntimeError_, runtime

__all__ = ["SandboxError", "ISOLATIONS", "choose_launcher", "boundary_for"]

ISOLATIONS = ("auto", "bwrap", "landlock", "rlimits")


class SandboxError(RuntimeError):
    """The sandbox itself could not be set up (never caused by the submission)."""


def choose_launcher(isolation: str, rt: Any, limits: Limits, hidden: list[str], *, trusted: bool,
                    python: Any = None, uid: int | None = None, seccomp: bool = True,
                    after: str = "") -> Launcher:
    """The strongest boundary ``isolation`` allows here; SandboxError when none may be used."""
    reasons = [after] if after else []
    if isolation in ("auto", "bwrap") and not after:
        try:
            return BubblewrapLauncher(rt, limits, hidden, python, uid)
        except LaunchError as e:
            if isolation == "bwrap":
                raise SandboxError(f"isolation='bwrap' was asked for but {e}") from None
            reasons.append(str(e))
    if isolation in ("auto", "landlock"):
        try:
            return FallbackLauncher(rt, limits, hidden, landlock=True, uid=uid,
                                    seccomp=seccomp).because("; ".join(reasons))
        except LaunchError as e:
            if isolation == "landlock":
                raise SandboxError(f"isolation='landlock' was asked for but {e}") from None
            reasons.append(str(e))
    if not trusted:
        why = "; ".join(reasons) if reasons else "isolation='rlimits' has no kernel boundary"
        raise SandboxError(f"refusing to run untrusted code without a kernel boundary ({why}); "
                           "only for code you trust: --trusted-code")
    try:
        return FallbackLauncher(rt, limits, hidden, landlock=False, uid=uid, seccomp=seccomp).because(
            "; ".join(reasons) if reasons else "asked for")
    except LaunchError as e:
        raise SandboxError(str(e)) from None


def boundary_for(isolation: str = "auto", *, trusted: bool = False,
                 python: str | os.PathLike[str] | None = None) -> str:
    """The boundary a grading with these settings would use here (``"bwrap"``, ``"landlock"`` or
    ``"rlimits"``); SandboxError (one line) when there is none for untrusted code."""
    if isolation not in ISOLATIONS:
        raise SandboxError(f"expected one of {', '.join(ISOLATIONS)}, got {isolation!r}")
    try:
        rt = runtime(python)
    except RuntimeError_ as e:
        raise SandboxError(str(e)) from None
    return choose_launcher(isolation, rt, Limits(), [], trusted=trusted, python=python).name
