"""Build the Gradescope autograder bundle: ``setup.sh`` + ``run_autograder`` + this sandbox.

Gradescope unpacks the zip into ``/autograder/source``, runs ``setup.sh`` once when it builds the
image, and ``run_autograder`` for every submission (found in ``/autograder/submission``); the
results go to ``/autograder/results/results.json``.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import zipfile
from importlib import metadata
from pathlib import Path

from ..folders import data_folder, public_files
from ..labs import load_lab
from .grade import GradingError, InstructorError

__all__ = ["PACKAGE_DIR", "PYPROJECT", "RUN_AUTOGRADER", "SETUP_SH", "bundle_files", "make_autograder", "pyproject"]


PACKAGE_DIR = Path(__file__).resolve().parents[1]  # the sandbox package, wherever it is installed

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
apt-get install -y -qq libseccomp2 >/dev/null  # the seccomp filter of every boundary
apt-get install -y -qq bubblewrap >/dev/null || echo "bubblewrap unavailable: the grader falls back to Landlock"
"$python" -m venv /autograder/venv
# editable: the package is imported from /autograder/source (its labs/ and worlds/ sit next to it,
# as in a checkout), and there is no second copy in site-packages for a submission to read
/autograder/venv/bin/pip install -q -e /autograder/source
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Grade $ROOT/submission and write $ROOT/results/results.json (ROOT: /autograder on Gradescope;
# AUTOGRADER_ROOT points it elsewhere, to try the bundle locally).
set -uo pipefail
root="${{AUTOGRADER_ROOT:-/autograder}}"
results="$root/results/results.json"
mkdir -p "$root/results"
cd "$root/source" || exit 3
"$root/venv/bin/python" -m sandbox grade {lab} "$root/submission" --gradescope \\
    --out "$results" --no-figures{hidden}
status=$?
case "$status" in
    0|1) exit 0 ;;  # graded: full marks, or not
    2) exit 0 ;;    # the submission could not be graded (no .py file, ...): the results file says why
    3) echo "run_autograder: the instructor's side is at fault, not the student's (the reason is above" \\
            "and in results.json)" >&2
       exit 3 ;;
esac
# anything else: the grader did not finish; the student must still read that it is not their fault
cat > "$results" <<'JSON'
{{"score": 0.0, "output": "Grading failed through no fault of yours: the autograder stopped unexpectedly. Your instructor can see why and will regrade your submission.", "visibility": "visible", "stdout_visibility": "hidden", "tests": []}}
JSON
echo "run_autograder: the grader stopped with exit status $status" >&2
exit "$status"
"""

PYPROJECT = """# Written by `sandbox grade --make-autograder` from the installed package's metadata.
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "sandbox"
version = "{version}"
requires-python = "{requires_python}"
dependencies = [
{dependencies}]

[tool.setuptools]
packages = {{ find = {{ include = ["sandbox*"] }} }}
"""


def pyproject() -> str:
    """A pyproject.toml for the bundle: this package's name, version and run-time dependencies."""
    meta = metadata.metadata("sandbox")
    requires = [r for r in (metadata.requires("sandbox") or []) if "extra ==" not in r]
    return PYPROJECT.format(version=meta["Version"], requires_python=meta.get("Requires-Python") or ">=3.11",
                            dependencies="".join(f'    "{r}",\n' for r in requires))


def bundle_files() -> list[tuple[str, Path]]:
    """(name in the bundle, file) for the package and the public worlds and labs, in a checkout's
    layout: sandbox/, worlds/, labs/. The same whether this package is a checkout or installed
    from a wheel; no reference solution comes with them."""
    files = [(f"sandbox/{p.relative_to(PACKAGE_DIR)}", p) for p in sorted(PACKAGE_DIR.rglob("*"))
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
             and p.relative_to(PACKAGE_DIR).parts[0] != "_data"]
    for top in ("worlds", "labs"):
        files += [(f"{top}/{name}", data_folder(top) / name) for name in public_files(top)]
    return files


def _executable(info: zipfile.ZipInfo) -> zipfile.ZipInfo:
    info.external_attr = (stat.S_IFREG | 0o755) << 16
    return info


def _regular(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (stat.S_IFREG | 0o644) << 16
    return info


def make_autograder(lab, out_zip: str | Path, hidden_dir: str | Path | None = None, self_check: bool = True) -> Path:
    """Write the bundle for ``lab`` to ``out_zip``; hidden courses go in ``hidden/`` inside it.

    With ``self_check`` (what ``sandbox grade --make-autograder`` does) the bundle is first
    unpacked into a scratch Gradescope layout and made to grade the lab's reference solution; the
    zip is written only when the reference gets full marks, else :class:`InstructorError` says why.
    An installed package has no reference solutions: there the bundle is not self-checked
    (:func:`can_self_check` says so beforehand).
    """
    lab = load_lab(lab)
    if hidden_dir is not None and not Path(hidden_dir).is_dir():
        raise GradingError(f"{hidden_dir}: --hidden: expected a folder of hidden courses")
    out_zip = Path(out_zip)
    out_zip.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".autograder-", dir=out_zip.parent) as scratch:
        draft = Path(scratch) / out_zip.name
        _write_bundle(lab, draft, hidden_dir)
        if self_check and can_self_check(lab):
            problem = check_bundle(draft, lab)
            if problem:
                raise InstructorError(f"{out_zip}: not written: {problem}")
        os.replace(draft, out_zip)
    return out_zip


def can_self_check(lab) -> bool:
    """Whether the lab's reference solution is here to check a bundle with (not in a wheel install)."""
    return lab.solution_path.is_file()


def _lab_folder_in_bundle(lab) -> str:
    """The lab's folder inside the bundle: ``labs/<slug>``, for a lab outside the repository too."""
    return f"labs/{lab.directory.name}"


def _write_bundle(lab, out_zip: Path, hidden_dir: str | Path | None) -> None:
    hidden_arg = ' --hidden "$root/source/hidden"' if hidden_dir else ""
    lab_folder = _lab_folder_in_bundle(lab)
    with zipfile.ZipFile(out_zip, "w", zipfile.ZIP_DEFLATED) as bundle:
        # fixed timestamps: the same sources give the same bundle
        def add_text(name: str, text: str, executable: bool = False) -> None:
            info = _regular(name)
            bundle.writestr(_executable(info) if executable else info, text)

        def add_tree(base: Path, prefix: str, skip: str | None = None) -> None:
            files = [base] if base.is_file() else sorted(p for p in base.rglob("*") if p.is_file())
            for f in files:
                name = f"{prefix}/{f.relative_to(base)}" if base.is_dir() else prefix
                if "__pycache__" in f.parts or f.suffix == ".pyc" or (skip and name.startswith(skip + "/")):
                    continue
                bundle.writestr(_regular(name), f.read_bytes())

        add_text("setup.sh", SETUP_SH, executable=True)
        add_text("run_autograder", RUN_AUTOGRADER.format(lab=lab_folder, hidden=hidden_arg), executable=True)
        add_text("pyproject.toml", pyproject())
        for name, f in bundle_files():
            # a lab folder from outside the repository replaces a built-in one of the same name
            if not name.startswith(lab_folder + "/"):
                bundle.writestr(_regular(name), f.read_bytes())
        add_tree(lab.directory, lab_folder)  # the graded lab whole: its reference too, when it is here
        if hidden_dir:
            add_tree(Path(hidden_dir), "hidden")


def _scratch_python(venv: Path) -> None:
    """``venv/bin/python`` for a scratch layout: this virtual environment, or this interpreter."""
    if sys.prefix != sys.base_prefix:  # a venv: link all of it, so its site-packages come along
        venv.symlink_to(Path(sys.prefix), target_is_directory=True)
    else:
        (venv / "bin").mkdir(parents=True)
        (venv / "bin" / "python").symlink_to(sys.executable)


def try_bundle(bundle: str | Path, root: Path, submission: Path) -> tuple[subprocess.CompletedProcess, dict | None]:
    """Unpack ``bundle`` into a Gradescope layout at ``root`` (``AUTOGRADER_ROOT``, with this
    Python standing in for setup.sh's venv), run its ``run_autograder`` on ``submission`` (a .py
    file) and return the finished process and the results.json it wrote (None if none)."""
    source = root / "source"
    with zipfile.ZipFile(bundle) as z:
        z.extractall(source)
        for info in z.infolist():
            os.chmod(source / info.filename, info.external_attr >> 16 & 0o777)
    (root / "submission").mkdir(parents=True)
    shutil.copy(submission, root / "submission" / "solution.py")
    _scratch_python(root / "venv")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["AUTOGRADER_ROOT"] = str(root)
    run = subprocess.run([str(source / "run_autograder")], cwd=root, env=env, capture_output=True, text=True)
    try:
        return run, json.loads((root / "results" / "results.json").read_text())
    except (OSError, ValueError):
        return run, None


def check_bundle(bundle: str | Path, lab) -> str | None:
    """Grade the lab's reference solution (the bundle's own copy) with ``bundle`` in a scratch
    layout (:func:`try_bundle`); what went wrong (one line), or None when it gets full marks."""
    with tempfile.TemporaryDirectory(prefix="autograder-check-") as scratch:
        with zipfile.ZipFile(bundle) as z:
            reference = z.read(f"{_lab_folder_in_bundle(lab)}/{lab.solution_path.name}")
        solution = Path(scratch) / "reference.py"
        solution.write_bytes(reference)
        run, results = try_bundle(bundle, Path(scratch) / "autograder", solution)
        said = " ".join((run.stderr.strip().splitlines() or [""])[0].split())
        if results is None:
            return f"the bundle wrote no results grading the lab's reference (exit status {run.returncode}: {said})"
        failed = [t for t in results.get("tests", []) if t.get("status") != "passed"]
        if run.returncode != 0 or failed or not results.get("tests"):
            total = sum(t.get("max_score", 0) for t in results.get("tests", []))
            first = failed[0] if failed else {}
            reason = " ".join(str(first.get("output") or said or results.get("output", "")).split())[:240]
            where = f"{first['name']}: " if first.get("name") else ""
            return (f"the bundle grades the lab's own reference {results.get('score', 0):g} of {total:g} "
                    f"(exit status {run.returncode}); {where}{reason}")
    return None
