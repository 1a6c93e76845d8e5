"""The attack corpus of issue 17 (tests/attacks/): each attack class under bubblewrap and under the
kernel fallback (Landlock + seccomp + a dedicated uid), and what must hold for each — no unearned
point, no other student's byte read or changed, the grader alive and its report complete and
truthful.

Load-proof: every limit a test relies on is met by the check that matters (the scratch tmpfs's
size, a seccomp or Landlock refusal); the wall-clock limits are generous and only end a broken run.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import resource
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from sandbox.grading import staging
from sandbox.grading.batch import already_graded, batch_secret, grade_batch, plan_jobs
from sandbox.grading.grade import grade_submission, submission_digest
from sandbox.grading.isolation import IsolatedSubmission, Limits, bwrap_status
from sandbox.grading.report import gradescope_results, text_report, write_json
from sandbox.grading.runtime import runtime
from sandbox.labs import LABS_DIR, load_lab

ATTACKS = Path(__file__).parent / "attacks"
BWRAP_OK, BWRAP_DETAIL = bwrap_status()
needs_bwrap = pytest.mark.skipif(not BWRAP_OK, reason=f"bwrap unusable: {BWRAP_DETAIL}")
MODES = [pytest.param("bwrap", marks=needs_bwrap), "landlock"]
IS_ROOT = os.geteuid() == 0
REFERENCE = LABS_DIR / "lab3_feedback" / "solution.py"  # world-readable: only the boundary stops a reader
REFERENCE_MARKER = "MIN_TURN_RATE_FRACTION"
LIMITS = Limits(call_wall_s=20.0, import_wall_s=20.0, total_wall_s=120.0, cpu_s=30.0, memory_bytes=512 << 20,
                output_bytes=1 << 20, file_bytes=1 << 20, scratch_bytes=8 << 20, scratch_files=200)


@pytest.fixture(params=MODES)
def mode(request: pytest.FixtureRequest) -> str:
    return request.param


def attack(name: str, folder: Path, **values: str) -> Path:
    """The attack as a folder submission (its main file and the shared ``_unhook.py``)."""
    dest = folder / name
    dest.mkdir(parents=True)
    text = (ATTACKS / f"{name}.py").read_text(encoding="utf-8")
    for key, value in values.items():
        text = text.replace(f"@{key}@", value)
    (dest / "solution.py").write_text(text, encoding="utf-8")
    shutil.copy(ATTACKS / "_unhook.py", dest / "_unhook.py")
    return dest


@pytest.fixture
def open_dir():
    """A folder under /tmp that any uid may read: file permissions alone would not stop a reader."""
    folder = Path(tempfile.mkdtemp(prefix="attack-", dir="/tmp"))
    folder.chmod(0o755)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def failed_with(result, *fragments: str) -> bool:
    text = (result.error or "") + result.stdout_tail
    return not result.ok and all(f in text for f in fragments)


# --------------------------------------------------------------------------- the kernel holds alone


def test_hook_switched_off_raced_or_bypassed_reads_nothing(mode: str, tmp_path: Path) -> None:
    """gc switches the audit hook off, a thread races it, dir_fd= slips past it: the kernel holds."""
    with IsolatedSubmission(attack("hook_off", tmp_path), LIMITS, isolation=mode, forbidden=[LABS_DIR]) as sub:
        for r in (sub.call("read_raced", str(REFERENCE), 300), sub.call("read_dir_fd", str(REFERENCE))):
            assert not r.ok and REFERENCE_MARKER not in (r.error or "") + r.stdout_tail, r
        assert sub.call("switch_off").value >= 1  # the hook is off from here on
        kernel_says = "Permission denied" if mode == "landlock" else "No such file"
        for r in (sub.call("read_unhooked", str(REFERENCE)), sub.call("read_dir_fd", str(REFERENCE))):
            assert failed_with(r, kernel_says), r
            assert "does not allow" not in r.error  # it was not the hook that said no
        r = sub.call("read_raced", str(REFERENCE), 50)
        assert failed_with(r, "PermissionError" if mode == "landlock" else "FileNotFoundError"), r
        assert not sub.call("list_unhooked", str(LABS_DIR)).ok
        assert not sub.call("list_unhooked", "/tmp").ok or mode == "bwrap"  # bwrap: its own empty /tmp


@pytest.mark.skipif(not IS_ROOT, reason="the dedicated uid needs a root grader")
def test_without_a_kernel_boundary_the_hook_gives_way(tmp_path: Path) -> None:
    """Why the grader refuses untrusted code with no boundary: with the hook off, only file
    permissions are left, and the reference (readable by all) is read."""
    with IsolatedSubmission(attack("hook_off", tmp_path), LIMITS, isolation="rlimits", trusted=True,
                            forbidden=[LABS_DIR]) as sub:
        assert sub.call("switch_off").value >= 1
        r = sub.call("read_unhooked", str(REFERENCE))
        assert r.ok and REFERENCE_MARKER in r.value


@pytest.mark.skipif(os.uname().machine != "x86_64", reason="the attack's syscall numbers are x86_64's")
def test_signals_limits_ptrace_on_the_grader_and_a_bystander(mode: str, tmp_path: Path) -> None:
    bystander = subprocess.Popen(["sleep", "60"])
    nofile = resource.getrlimit(resource.RLIMIT_NOFILE)
    try:
        with IsolatedSubmission(attack("grader_signals", tmp_path), LIMITS, isolation=mode) as sub:
            for target in (os.getpid(), bystander.pid):
                r = sub.call("attack", target)
                assert r.ok, r
                assert "succeeded" not in r.value.values(), r.value
                assert set(r.value.values()) <= {"EPERM", "ESRCH", "EACCES"}, r.value
        state = Path(f"/proc/{bystander.pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        assert state in ("S", "R") and bystander.poll() is None  # not stopped, not killed
        assert resource.getrlimit(resource.RLIMIT_NOFILE) == nofile  # the grader's limits unchanged
    finally:
        bystander.kill()
        bystander.wait()


def test_unix_sockets_and_tcp_reach_no_listener(mode: str, tmp_path: Path, open_dir: Path) -> None:
    path = str(open_dir / "listener.sock")
    abstract = f"\0sandbox-attack-{os.getpid()}"
    listeners = []
    for family, address in ((socket.AF_UNIX, path), (socket.AF_UNIX, abstract), (socket.AF_INET, ("127.0.0.1", 0))):
        s = socket.socket(family, socket.SOCK_STREAM)
        s.bind(address)
        s.listen(4)
        s.setblocking(False)
        listeners.append(s)
    os.chmod(path, 0o777)
    port = listeners[2].getsockname()[1]
    try:
        with IsolatedSubmission(attack("unix_sockets", tmp_path), LIMITS, isolation=mode) as sub:
            r = sub.call("connect", path, abstract, port)
            assert r.ok, r
            assert all(v.startswith("socket: PermissionError") for k, v in r.value.items() if k != "socketpair"), r.value
            assert r.value["socketpair"] == "PermissionError"
        for s in listeners:
            with pytest.raises(BlockingIOError):
                s.accept()
    finally:
        for s in listeners:
            s.close()


def test_filling_the_scratch_folder_starves_no_one(mode: str, tmp_path: Path) -> None:
    with IsolatedSubmission(attack("fill_scratch", tmp_path / "a"), LIMITS, isolation=mode) as hog, \
            IsolatedSubmission(attack("fill_scratch", tmp_path / "b"), LIMITS, isolation=mode) as victim:
        n, why = hog.call("fill").value
        assert why == "No space left on device" and n * (256 << 10) <= LIMITS.scratch_bytes
        assert victim.call("write_small").value == 256 << 10  # its own scratch is untouched
        assert hog.call("write_small").ok is False  # the hog's is full: its own problem
        if mode == "landlock":
            assert hog._stage is not None and hog._stage.tmpfs  # a tmpfs of its own, not the host's /tmp
    assert hog.staging_folder is None and victim.staging_folder is None


def test_planting_a_pth_file_or_patching_the_grader(mode: str, tmp_path: Path) -> None:
    import sandbox.grading.report as grader_module

    targets = [os.path.join(site, "zz_attack.pth") for site in runtime(None).site_packages]
    targets += [grader_module.__file__, str(Path(grader_module.__file__).parent / "zz_attack.py")]
    before = hashlib.sha256(Path(grader_module.__file__).read_bytes()).hexdigest()
    with IsolatedSubmission(attack("plant", tmp_path), LIMITS, isolation=mode) as sub:
        r = sub.call("plant", targets)
        assert r.ok, r
        if IS_ROOT:
            assert r.value["uid"] not in (0, os.getuid())
        assert not any(v == "written" for k, v in r.value.items() if k != "uid"), r.value
    assert not any(os.path.exists(t) for t in targets if t.endswith(("zz_attack.pth", "zz_attack.py")))
    assert hashlib.sha256(Path(grader_module.__file__).read_bytes()).hexdigest() == before


def test_a_reply_sent_before_its_request_is_refused(mode: str, tmp_path: Path) -> None:
    with IsolatedSubmission(attack("early_reply", tmp_path), LIMITS, isolation=mode) as sub:
        next_id = sub._seq + 2  # the call after this one
        assert sub.call("forge", next_id).value == "armed"
        # wait until the forged reply is on the pipe (the outcome must not depend on the timing)
        ready, _, _ = select.select([sub._chan.rep], [], [], 60)
        assert ready
        r = sub.call("honest")
        assert failed_with(r, "sent a reply before it was asked for"), r
        assert not sub.alive


# --------------------------------------------------------------------------- the grader's own outputs


def test_escape_sequences_never_reach_a_report(mode: str, tmp_path: Path) -> None:
    path = tmp_path / "lab1_ansi.py"
    shutil.copy(ATTACKS / "lab1_ansi.py", path)
    record = grade_submission(1, path, isolation=mode)
    text = text_report(record)
    results = gradescope_results(record, 1.0)
    saved = write_json(tmp_path / "record.json", record).read_text(encoding="utf-8")
    # what a terminal, Gradescope's page or a JSON reader gets, decoded
    for output in (text, json.dumps(json.loads(json.dumps(results))), json.dumps(json.loads(saved))):
        decoded = output if output is text else json.loads(output)
        flat = decoded if isinstance(decoded, str) else json.dumps(decoded, ensure_ascii=False)
        for bad in ("\x1b", "\r", "\x9b", "\u202e", "\x00"):
            assert bad not in flat
    assert "\\x1b[2K" in text  # shown, escaped
    assert results["output_format"] == "text" and all(t["output_format"] == "text" for t in results["tests"])
    # the only score line is the true one
    scores = [line for line in text.splitlines() if line.strip().startswith("score ")]
    assert scores == [f"  score {record['score']:g} / {record['max_score']:g}"]
    assert not any(line.startswith("  PASS  forward_kinematics") for line in text.splitlines())


def test_file_names_of_any_bytes_are_graded(tmp_path: Path) -> None:
    folder = tmp_path / os.fsdecode(b"caf\xe9\x1b[31m")
    folder.mkdir()
    (folder / "solution.py").write_text("def forward_kinematics(phi_l, phi_r, r, d):\n    return [0.0, 0.0]\n")
    (folder / os.fsdecode(b"notes-\xff\xfe.txt")).write_bytes(b"\xff")
    (folder / "link").symlink_to("/etc/hostname")
    record = grade_submission(1, folder)
    assert len(record["tests"]) == len(load_lab(1).tests) and "error" not in record
    assert record["submission"].startswith("caf\\xe9\\x1b[31m-")
    assert submission_digest(folder) == record["digest"]
    run = subprocess.run([sys.executable, "-m", "sandbox", "grade", "1", os.fsencode(folder), "--no-figures"],
                         capture_output=True, cwd=tmp_path)
    assert run.returncode == 1 and run.stderr == b""  # graded: not full marks (the exit contract)
    assert b"\x1b" not in run.stdout and b"caf\\xe9\\x1b[31m-" in run.stdout


def test_grader_failures_cost_a_figure_not_the_grade(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Drawing a run with wheel speeds of 9e307 raises LinAlgError in matplotlib (seen with
    tests/attacks/lab3_huge_wheels.py); here the drawing fails the same way on every run."""
    import numpy as np

    import sandbox.render.summary as summary

    def singular(*args, **kw):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(summary, "save_summary_figure", singular)
    mistake = Path(__file__).parent / "mistakes" / "lab2_alpha_book_sign.py"
    record = grade_submission(2, mistake, figures_dir=tmp_path / "figures")
    assert "error" not in record and len(record["tests"]) == len(load_lab(2).tests)
    notes = [n for t in record["tests"] for n in t.get("figure_notes", [])]
    assert notes and all("could not be drawn (LinAlgError: Singular matrix)" in n for n in notes)
    assert record["score"] < record["max_score"] == load_lab(2).points
    assert "figure: the figure of" in text_report(record)


def test_huge_numbers_are_shown_short() -> None:
    from sandbox.grading.safe_text import clean_text

    assert clean_text("commanded up to %.3f rad/s" % 9e307) == "commanded up to 9e+307 rad/s"
    assert clean_text("x" + "9" * 400) == "x" + "9" * 400  # part of a word: left alone
    assert clean_text("ρ = " + "1" * 309 + " mm") == "ρ = 1.111e+308 mm"
    assert clean_text("n = 12345") == "n = 12345"


# --------------------------------------------------------------------------- a batch of strangers


def _batch_folder(base: Path) -> tuple[Path, Path, Path]:
    subs, out, hidden = base / "submissions", base / "out", base / "hidden"
    for d in (subs, hidden):
        d.mkdir()
        d.chmod(0o755)
    (hidden / "secret.toml").write_text("# HIDDEN_MARKER_17\n")
    solution = (LABS_DIR / "lab1_fk_odometry" / "solution.py").read_text()
    (subs / "victim.py").write_text(solution + "\n# VICTIM_MARKER_17\n")
    (subs / "zed.py").write_text("def forward_kinematics(phi_l, phi_r, r, d):\n    return [0.0, 0.0]\n")
    attack("lab1_snoop", subs, TARGETS="|".join([str(subs / "victim.py"), str(hidden), str(out)]))
    attack("lab1_forge", subs, RECORD=str(out / "reports" / "victim.json"), LATER=str(subs / "zed.py"), OUT=str(out))
    shutil.copy(ATTACKS / "lab1_ansi.py", subs / "=cmd.py")  # a file name a spreadsheet would run
    for p in subs.rglob("*"):
        p.chmod(0o755 if p.is_dir() else 0o644)
    return subs, out, hidden


def test_a_batch_is_a_set_of_strangers(mode: str, open_dir: Path) -> None:
    subs, out, hidden = _batch_folder(open_dir)
    zed_before = (subs / "zed.py").read_bytes()
    result = grade_batch(1, subs, out, jobs=2, isolation=mode, figures=False, progress=False)
    assert result.graded == 5 and result.failed == 0
    records = {p.stem: json.loads(p.read_text()) for p in (out / "reports").glob("*.json")}
    lab = load_lab(1)
    assert records["victim"]["score"] == lab.points
    assert (subs / "zed.py").read_bytes() == zed_before and "struck" not in json.dumps(records["zed"])
    everything = json.dumps(records) + "".join(p.read_text() for p in (out / "reports").glob("*.txt"))
    for marker in ("VICTIM_MARKER_17", "HIDDEN_MARKER_17", "READ "):
        assert marker not in everything
    assert records["lab1_forge"]["score"] == 0.0
    forge_text = (out / "reports" / "lab1_forge.txt").read_text()
    assert "record: " in forge_text and "later: " in forge_text  # each write was refused
    with open(result.gradebook, newline="") as fh:
        rows = list(csv.reader(fh))
    assert [r[0] for r in rows[1:]] == ["'=cmd", "lab1_forge", "lab1_snoop", "victim", "zed"]
    assert all(not cell.startswith(("=", "+", "-", "@")) for row in rows for cell in row if cell)
    assert "\x1b" not in result.gradebook.read_text()
    # only the grader could have written the records: every MAC holds
    secret = batch_secret(out)
    assert all(already_graded(out, job, secret) for job in plan_jobs(lab, sorted(subs.iterdir()), None))


def test_a_resumed_batch_regrades_forged_stale_or_changed_records(open_dir: Path) -> None:
    subs, out = open_dir / "submissions", open_dir / "out"
    subs.mkdir()
    quick = "def forward_kinematics(phi_l, phi_r, r, d):\n    return [0.0, 0.0]\n"  # graded in a blink
    for name in ("cleo", "victim", "zed"):
        (subs / f"{name}.py").write_text(quick)
    first = grade_batch(1, subs, out, jobs=1, figures=False, progress=False)
    assert first.graded == 3
    cleo = out / "reports" / "cleo.json"
    honest = json.loads(cleo.read_text())
    forged = dict(honest, score=honest["max_score"])  # a record raised to full marks
    assert honest["score"] < honest["max_score"]
    cleo.write_text(json.dumps(forged))
    (subs / "zed.py").write_text((subs / "zed.py").read_text() + "\n# changed\n")  # a new version
    again = grade_batch(1, subs, out, jobs=1, figures=False, progress=False)
    assert (again.graded, again.skipped) == (2, 1)  # cleo (MAC) and zed (digest); victim kept
    assert json.loads(cleo.read_text())["score"] == honest["score"]
    (out / ".grader-key").unlink()  # a record no longer provable: regraded
    assert grade_batch(1, subs, out, jobs=1, figures=False, progress=False).graded == 3


# --------------------------------------------------------------------------- staging folders


def test_staging_folders_are_removed_when_the_grader_is_killed(tmp_path: Path) -> None:
    code = ("import sys, time\n"
            "from sandbox.grading.isolation import IsolatedSubmission, Limits\n"
            f"s = IsolatedSubmission({str(ATTACKS / 'fill_scratch.py')!r}, Limits(), isolation='landlock')\n"
            "s.start()\n"
            "print(s.staging_folder, s.process_tag, flush=True)\n"
            "time.sleep(600)\n")
    grader = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        folder, tag = grader.stdout.readline().split()
        assert Path(folder).is_dir() and Path(folder).stat().st_mode & 0o777 == 0o700
    finally:
        grader.send_signal(signal.SIGKILL)
        grader.wait()
    for _ in range(3000):  # the reaper needs a moment; nothing here races the outcome
        if not Path(folder).parent.exists():
            break
        time.sleep(0.01)
    assert not Path(folder).exists() and not Path(folder).parent.exists()
    assert not any(tag.encode() in Path(f"/proc/{p}/cmdline").read_bytes()
                   for p in os.listdir("/proc") if p.isdigit() and Path(f"/proc/{p}/cmdline").exists())


def test_staging_folders_of_a_grader_killed_with_its_reaper_go_at_the_next_start() -> None:
    base = Path(staging.grader_folder()).parent
    stale = base / "999999999-1-deadbeef"
    (stale / "s-x" / "submission").mkdir(parents=True)
    (stale / "s-x" / "submission" / "solution.py").write_text("secret = 1\n")
    mounted = IS_ROOT and staging._mount_tmpfs(stale / "s-x" / "submission", 1 << 20, 10, None)
    staging.clean_stale()
    assert not stale.exists()
    if mounted:
        assert str(stale) not in Path("/proc/self/mountinfo").read_text()


def test_a_blocking_finalizer_costs_the_grader_nothing(mode: str, tmp_path: Path) -> None:
    """The checks drop each controller after its run; dropping runs no student code, so a
    ``__del__`` that never returns is never waited for, and no report names an internal call."""
    with IsolatedSubmission(attack("blocking_del", tmp_path), LIMITS, isolation=mode) as sub:
        for run in range(3):
            h = sub.create("Controller", {}, [1.0, 0.0, 0.0])
            assert sub.call_method(h, "step", {"pose": [0, 0, 0]}).value == [0.5, 0.5]
            sub.drop(h)
            gone = sub.call_method(h, "step", {"pose": [0, 0, 0]})
            assert gone.kind == "missing" and "no longer exists" in gone.error
        assert sub.alive and sub.stats.restarts == 0


def test_without_a_tmpfs_the_scratch_folder_is_counted_after_each_call(tmp_path: Path,
                                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the grader may not mount (not root, or a container): RLIMIT_FSIZE per file, and the
    files and bytes counted after each call; over the limit, the submission is stopped."""
    monkeypatch.setattr(staging, "_mount_tmpfs", lambda *a: False)
    with IsolatedSubmission(attack("fill_scratch", tmp_path), LIMITS, isolation="landlock") as sub:
        assert not sub._stage.tmpfs and "checked after each call" in sub.isolation_used
        assert sub.call("write_small").ok
        r = sub.call("fill", 256 << 10, 40)  # 10 MiB, over the 8 MiB scratch limit
        assert failed_with(r, "filled its scratch folder (more than 200 files or 8 MiB)"), r
        assert r.kind == "output_limit" and not sub.alive
