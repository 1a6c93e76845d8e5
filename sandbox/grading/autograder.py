"""Build the Gradescope autograder bundle: ``setup.sh`` + ``run_autograder`` + this sandbox.

Gradescope unpacks the zip into ``/autograder/source``, runs ``setup.sh`` once when it builds the
image, and ``run_autograder`` for every submission (found in ``/autograder/submission``); the
results go to ``/autograder/results/results.json``.
"""

from __future__ import annotations

import shlex
import stat
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SETUP_SH = """#!/usr/bin/env bash
# Gradescope image set-up: Python, bubblewrap when the image allows it, and the sandbox.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
apt-get install -y -qq bubblewrap >/dev/null || echo "bubblewrap unavailable: the grader falls back to rlimits"
python3 -m venv /autograder/venv
/autograder/venv/bin/pip install -q /autograder/source
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Grade /autograder/submission and write /autograder/results/results.json.
set -uo pipefail
mkdir -p /autograder/results
/autograder/venv/bin/sandbox grade {lab} /autograder/submission --gradescope \\
    --out /autograder/results/results.json {hidden}
status=$?
# exit 2 means the submission (not the grader) was at fault: the results file says why
[ "$status" -le 2 ] || exit "$status"
"""

_INCLUDE = ("pyproject.toml", "README.md", "sandbox", "worlds", "labs")


def _executable(info: zipfile.ZipInfo) -> zipfile.ZipInfo:
    info.external_attr = (stat.S_IFREG | 0o755) << 16
    return info


def make_autograder(lab, out_zip: str | Path, hidden_dir: str | Path | None = None) -> Path:
    """Write the bundle for ``lab`` to ``out_zip``; hidden courses go in ``hidden/`` inside it."""
    from ..labs import load_lab

    lab = load_lab(lab)
    out_zip = Path(out_zip)
    out_zip.parent.mkdir(parents=True, exist_ok=True)
    hidden_arg = "--hidden /autograder/source/hidden" if hidden_dir else ""
    with zipfile.ZipFile(out_zip, "w", zipfile.ZIP_DEFLATED) as bundle:
        # fixed timestamps: the same sources give the same bundle
        def add_text(name: str, text: str, executable: bool = False) -> None:
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            bundle.writestr(_executable(info) if executable else info, text)

        add_text("setup.sh", SETUP_SH, executable=True)
        add_text("run_autograder", RUN_AUTOGRADER.format(lab=shlex.quote(lab.name), hidden=hidden_arg), executable=True)
        for top in _INCLUDE:
            base = ROOT / top
            files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())
            for f in files:
                if "__pycache__" in f.parts or f.suffix == ".pyc":
                    continue
                info = zipfile.ZipInfo(str(f.relative_to(ROOT)), date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                bundle.writestr(info, f.read_bytes())
        if hidden_dir:
            hidden = Path(hidden_dir)
            for f in sorted(p for p in hidden.rglob("*") if p.is_file()):
                info = zipfile.ZipInfo(f"hidden/{f.relative_to(hidden)}", date_time=(2020, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                bundle.writestr(info, f.read_bytes())
    return out_zip
