"""Cost of running a submission isolated: child start-up and one call round trip.

For each isolation mode available here (bubblewrap, the Landlock fallback) prints:
  * start-up: constructing an IsolatedSubmission until the submission is imported
    (interpreter + bootstrap + import of a tiny module, and of a module importing numpy);
  * round trip of ``call("forward_kinematics", 4 floats)`` and of a controller tick
    ``call_method(ctl, "step", observation)`` with a 10-field observation dict, in µs
    (median of several batches).

    .venv/bin/python bench/bench_isolation.py [--calls 5000] [--starts 10]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from sandbox.grading.isolation import IsolatedSubmission, Limits, bwrap_status
from sandbox.grading.launcher import landlock_abi

SOLUTION = '''
def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    return [r * (phi_dot_l + phi_dot_r) / 2.0, r * (phi_dot_r - phi_dot_l) / L]


class Controller:
    def __init__(self, params):
        self.k = params["k"]

    def step(self, obs):
        e = obs["heading_error"]
        return [self.k * (1.0 - e), self.k * (1.0 + e)]
'''

OBS = {"t": 1.25, "pose": [0.1, 0.2, 0.3], "heading_error": 0.1, "distance": 1.5,
       "ir": [0.1] * 8, "bumped": False, "wheel_speeds": [1.0, 1.1], "goal": [2.0, 1.0],
       "tick": 25, "dt": 0.05}


def bench_mode(mode: str, folder: Path, np_folder: Path, calls: int, starts: int) -> None:
    limits = Limits(call_wall_s=10.0, total_wall_s=600.0)
    for label, where in (("tiny module", folder), ("module importing numpy", np_folder)):
        times = []
        for _ in range(starts):
            t0 = time.perf_counter()
            sub = IsolatedSubmission(where, limits, isolation=mode)
            sub.start()
            times.append(time.perf_counter() - t0)
            sub.close()
        print(f"  start-up ({label}): median {statistics.median(times) * 1e3:.1f} ms, "
              f"min {min(times) * 1e3:.1f} ms over {starts}")
    with IsolatedSubmission(folder, limits, isolation=mode) as sub:
        ctl = sub.create("Controller", {"k": 2.0})
        for name, fn in (
            ("call(forward_kinematics, 4 floats)", lambda: sub.call("forward_kinematics", 0.05, 0.2, 1.0, 2.0)),
            ("call_method(step, 10-field obs)", lambda: sub.call_method(ctl, "step", OBS)),
        ):
            for _ in range(min(200, calls)):
                fn()
            batches = []
            per = max(1, calls // 5)
            for _ in range(5):
                t0 = time.perf_counter()
                for _ in range(per):
                    fn()
                batches.append((time.perf_counter() - t0) / per)
            print(f"  round trip {name}: median {statistics.median(batches) * 1e6:.1f} µs "
                  f"(min {min(batches) * 1e6:.1f} µs)")
        print(f"  stats: {sub.stats}")
        print(f"  isolation: {sub.isolation_used}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000)
    ap.add_argument("--starts", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="one start and 50 calls: does the benchmark still work?")
    args = ap.parse_args()
    if args.quick:
        args.calls, args.starts = 50, 1
    usable, detail = bwrap_status()
    modes = (["bwrap"] if usable else []) + (["landlock"] if landlock_abi() else [])
    if not usable:
        print(f"bubblewrap skipped: {detail}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "tiny"
        folder.mkdir()
        (folder / "solution.py").write_text(SOLUTION)
        np_folder = Path(tmp) / "np"
        np_folder.mkdir()
        (np_folder / "solution.py").write_text("import numpy as np\n" + SOLUTION)
        for mode in modes:
            print(f"{mode}:")
            bench_mode(mode, folder, np_folder, args.calls, args.starts)


if __name__ == "__main__":
    main()
