"""Start-up cost of the command line: ``sandbox --help`` against a bare ``python -c pass``.

Both are run interleaved in the same session (so both see the same machine load); prints the
medians, their ratio (the goal: at most 3×) and which heavy modules parsing the arguments pulled
in (none should be: numpy, matplotlib, pymunk and OMPL load only when a command needs them).

    .venv/bin/python bench/bench_startup.py [--repeat 21]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HEAVY = ("numpy", "matplotlib", "pymunk", "ompl", "PIL", "yaml", "gymnasium", "imageio_ffmpeg")
PROBE = ("import sys; from sandbox.cli import build_parser; build_parser(); "
         f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")


def sandbox_command() -> list[str]:
    """The installed ``sandbox`` script beside this interpreter, else ``python -m sandbox``."""
    script = Path(sys.executable).with_name("sandbox")
    if script.exists():
        return [str(script)]
    found = shutil.which("sandbox")
    return [found] if found else [sys.executable, "-m", "sandbox"]


def wall(command: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=21, help="runs of each (default 21)")
    parser.add_argument("--quick", action="store_true", help="3 runs of each: does the benchmark still work?")
    args = parser.parse_args()
    repeat = 3 if args.quick else max(1, args.repeat)
    help_cmd = sandbox_command() + ["--help"]
    bare_cmd = [sys.executable, "-c", "pass"]
    wall(help_cmd), wall(bare_cmd)  # warm the file cache
    helps, bares = [], []
    for _ in range(repeat):
        helps.append(wall(help_cmd))
        bares.append(wall(bare_cmd))
    h, b = statistics.median(helps), statistics.median(bares)
    heavy = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True).stdout.split()
    print(f"start-up, median of {repeat} interleaved runs each")
    print(f"  python -c pass        {b * 1000:7.1f} ms (min {min(bares) * 1000:.1f})")
    label = " ".join([Path(help_cmd[0]).name] + help_cmd[1:])
    print(f"  {label:<21} {h * 1000:7.1f} ms "
          f"(min {min(helps) * 1000:.1f})  →  {h / b:.1f}× the bare interpreter (goal ≤ 3×)")
    print(f"  heavy modules imported to parse the arguments: {', '.join(heavy) if heavy else 'none'}")


if __name__ == "__main__":
    main()
