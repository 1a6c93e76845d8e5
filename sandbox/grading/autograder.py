"""Build the Gradescope autograder bundle: ``setup.sh`` + ``run_autograder`` + this sandbox.

Gradescope unpacks the zip into ``/autograder/source``, runs ``setup.sh`` once when it builds the
image, and ``run_autograder`` for every submission (found in ``/autograder/submission``); the
results go to ``/autograder/results/results.json``.
"""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SETUP_SH = """#!/usr/bin/env bash
# Gradescope image set-up: Python ≥ 3.11, bubblewrap when the image allows it, and the sandbox.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
for v in 3.13 3.12 3.11; do  # older images: a newer Python from the distribution, if it has one
    command -v "python$v" >/dev/null && break
    apt-get install -y -qq "python$v" "python$v-venv" >/dev/null 2>&1 && break || true
done
python=""
for v in 3.13 3.12 3.11; do
    if command -v "python$v" >/dev/null; then python="python$v"; break; fi
done
if [ -z "$python" ]; then
    python=python3
    "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
        || { echo "the sandbox needs Python 3.11 or newer; choose a newer Gradescope base image" >&2; exit 1; }
fi
apt-get install -y -qq bubblewrap >/dev/null || echo "bubblewrap unavailable: the grader falls back to rlimits"
"$python" -m venv /autograder/venv
# editable: the package is imported from /autograder/source (its labs/ and worlds/ sit next to it),
# and there is no second copy in site-packages for a submission to read
/autograder/venv/bin/pip install -q -e /autograder/source
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Grade $ROOT/submission and write $ROOT/results/results.json (ROOT: /autograder on Gradescope;
# AUTOGRADER_ROOT points it elsewhere, to try the bundle locally).
set -uo pipefail
root="${{AUTOGRADER_ROOT:-/autograder}}"
mkdir -p "$root/results"
cd "$root/source" || exit 1
"$root/venv/bin/python" -m sandbox grade {lab} "$root/submission" --gradescope \\
    --out "$root/results/results.json" --no-figures{hidden}
status=$?
# exit 2 means the submission (not the grader) was at fault: the results file says why
[ "$status" -le 2 ] || exit "$status"
"""

_INCLUDE = ("pyproject.toml", "README.md", "sandbox", "worlds", "labs")


def _executable(info: zipfile.ZipInfo) -> zipfile.ZipInfo:
    info.external_attr = (stat.S_IFREG | 0o755) << 16
    return info


def _regular(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (stat.S_IFREG | 0o644) << 16
    return info


def make_autograder(lab, out_zip: str | Path, hidden_dir: str | Path | None = None) -> Path:
    """Write the bundle for ``lab`` to ``out_zip``; hidden courses go in ``hidden/`` inside it."""
    from ..labs import load_lab

    lab = load_lab(lab)
    if hidden_dir is not None and not Path(hidden_dir).is_dir():
        from .grade import GradingError

        raise GradingError(f"{hidden_dir}: --hidden: expected a folder of hidden courses")
    out_zip = Path(out_zip)
    out_zip.parent.mkdir(parents=True, exist_ok=True)
    hidden_arg = ' --hidden "$root/source/hidden"' if hidden_dir else ""
    with zipfile.ZipFile(out_zip, "w", zipfile.ZIP_DEFLATED) as bundle:
        # fixed timestamps: the same sources give the same bundle
        def add_text(name: str, text: str, executable: bool = False) -> None:
            info = _regular(name)
            bundle.writestr(_executable(info) if executable else info, text)

        add_text("setup.sh", SETUP_SH, executable=True)
        add_text("run_autograder", RUN_AUTOGRADER.format(lab=lab.number, hidden=hidden_arg), executable=True)
        for top in _INCLUDE:
            base = ROOT / top
            files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())
            for f in files:
                if "__pycache__" in f.parts or f.suffix == ".pyc":
                    continue
                bundle.writestr(_regular(str(f.relative_to(ROOT))), f.read_bytes())
        if hidden_dir:
            hidden = Path(hidden_dir)
            for f in sorted(p for p in hidden.rglob("*") if p.is_file()):
                bundle.writestr(_regular(f"hidden/{f.relative_to(hidden)}"), f.read_bytes())
    return out_zip
