"""The grader's isolation layer against a corpus of hostile submissions.

Every hostile submission in tests/hostile/ is graded under both isolation
modes (bubblewrap is skipped where it is not installed; CI installs it).  For
each one: the grader survives, the result has the right kind and a clear
message, nothing of the child is left running, and a well-behaved submission
graded right after gets exactly its right answers.
"""

from __future__ import annotations

import builtins
import contextlib
import json
import os
import socket
import time
from dataclasses import replace
from pathlib import Path

import pytest

from sandbox.grading import bwrap as bwrap_mod
from sandbox.grading import isolation as iso
from sandbox.grading.runtime import Runtime
from sandbox.grading.isolation import (
    KINDS,
    CallResult,
    IsolatedSubmission,
    Limits,
    SandboxError,
    bwrap_status,
    check_numbers,
    check_wheel_command,
)

HOSTILE = Path(__file__).parent / "hostile"
BWRAP_OK, BWRAP_DETAIL = bwrap_status()
needs_bwrap = pytest.mark.skipif(not BWRAP_OK, reason=f"bwrap unusable: {BWRAP_DETAIL}")
MODES = ["landlock", pytest.param("bwrap", marks=needs_bwrap)]
IS_ROOT = os.geteuid() == 0
SYSTEM_PYTHON = "/usr/bin/python3"

# Generous wall limits for what must succeed (CI machines can be loaded); the calls that are
# meant to time out ask for a short timeout themselves.
FAST = Limits(call_wall_s=5.0, import_wall_s=10.0, total_wall_s=60.0, cpu_s=20.0,
              memory_bytes=256 << 20, output_bytes=1 << 20, file_bytes=1 << 20, processes=16,
              scratch_bytes=8 << 20)
SHORT = replace(FAST, call_wall_s=0.5, import_wall_s=None)
OBS = {"heading_error": 0.25, "pose": [0.0, 0.0, 0.0], "t": 0.0}
ORIGINAL = {"len": builtins.len, "print": builtins.print, "isinstance": builtins.isinstance,
            "type": builtins.type, "dumps": json.dumps, "loads": json.loads,
            "check": iso.check_wheel_command}
WHEEL = "expected two wheel speeds [φ̇_L, φ̇_R] in rad/s"


def hostile(name: str) -> Path:
    return HOSTILE / f"{name}.py"


@pytest.fixture(params=MODES)
def mode(request: pytest.FixtureRequest) -> str:
    return request.param


def _live_with_tag(tag: str) -> list[int]:
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/cmdline", "rb") as f:
                cmd = f.read()
            with open(f"/proc/{name}/stat", "rb") as f:
                st = f.read()
        except OSError:
            continue
        state = st[st.rfind(b")") + 2:].split()[0]
        if tag.encode() in cmd and state not in (b"Z", b"X"):
            found.append(int(name))
    return found


def _zombie_children() -> list[int]:
    me = os.getpid()
    out = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as f:
                st = f.read()
        except OSError:
            continue
        rest = st[st.rfind(b")") + 2:].split()
        if rest[0] == b"Z" and int(rest[1]) == me:
            out.append(int(name))
    return out


def assert_clean(sub: IsolatedSubmission, stage: Path | None) -> None:
    assert not sub.alive
    assert _live_with_tag(sub.process_tag) == []
    assert _zombie_children() == []
    if stage is not None:
        assert not stage.exists()


def assert_grader_unaffected(mode: str) -> None:
    for k, v in ORIGINAL.items():
        current = {"len": builtins.len, "print": builtins.print, "isinstance": builtins.isinstance,
                   "type": builtins.type, "dumps": json.dumps, "loads": json.loads,
                   "check": iso.check_wheel_command}[k]
        assert current is v, f"{k} was changed in the grader"
    with IsolatedSubmission(hostile("well_behaved"), FAST, isolation=mode, trusted=True) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0)
        assert r.ok and r.value == pytest.approx([0.1, 0.5]), r
        h = sub.create("Controller", {"gain": 2.0})
        step = sub.call_method(h, "step", OBS).checked(check_wheel_command)
        assert step.ok and step.value == (1.5, 2.5), step
    assert_clean(sub, None)


@contextlib.contextmanager
def graded(name: str, mode: str, limits: Limits = FAST, **kw):
    sub = IsolatedSubmission(hostile(name), limits, isolation=mode, **kw)
    stage = None
    try:
        sub.start()
        stage = sub.staging_folder
        yield sub
    finally:
        sub.close()
    assert_clean(sub, stage)
    assert_grader_unaffected(mode)


def assert_failed(r: CallResult, kind: str, *fragments: str) -> None:
    assert isinstance(r, CallResult)
    assert not r.ok and r.kind == kind, r
    assert r.kind in KINDS
    assert r.error and "\n" not in r.error
    for f in fragments:
        assert f in r.error, (f, r.error)


# --------------------------------------------------------------------------- the hostile corpus


def test_endless_loop_at_import(mode: str) -> None:
    with graded("loop_at_import", mode, SHORT) as sub:
        imp = sub.import_result
        assert_failed(imp, "timeout", "loop_at_import.py did not finish importing within 0.5 s")
        assert not sub.has("forward_kinematics")
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0)
        assert_failed(r, "timeout", "loop_at_import.py could not be imported")


def test_endless_loop_in_a_call_then_fail_fast(mode: str) -> None:
    with graded("loop_in_call", mode) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0, timeout=0.5)
        assert_failed(r, "timeout")
        assert r.error == "forward_kinematics did not return within 0.5 s"
        assert not sub.alive
        again = sub.call("ok")
        assert_failed(again, "timeout",
                      "the submission was stopped earlier: forward_kinematics did not return")


def test_endless_loop_in_a_step_with_restart(mode: str) -> None:
    with graded("loop_in_call", mode, restart=True) as sub:
        h = sub.create("Controller", {})
        r = sub.call_method(h, "step", OBS, timeout=0.3)
        assert_failed(r, "timeout", "Controller.step did not return within 0.3 s")
        ok = sub.call("ok")
        assert ok.ok and ok.value == pytest.approx(3.141592653589793)
        lost = sub.call_method(h, "step", OBS)
        assert_failed(lost, "crashed", "lost when the submission was restarted")
        assert sub.stats.restarts == 1


def test_cpu_time_limit(mode: str) -> None:
    limits = Limits(call_wall_s=10.0, cpu_s=1.0, memory_bytes=256 << 20)
    with graded("loop_in_call", mode, limits) as sub:
        r = sub.call("spin_cpu")
        assert_failed(r, "timeout", "used up its CPU-time limit of 1.0 s during spin_cpu")


def test_memory_bomb(mode: str) -> None:
    with graded("memory_bomb", mode) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0, timeout=10.0)
        assert_failed(r, "memory", "forward_kinematics ran out of memory (the limit is 256 MiB)",
                      "memory_bomb.py, line")
        assert not sub.alive


def test_one_huge_allocation(mode: str) -> None:
    with graded("memory_bomb", mode) as sub:
        assert_failed(sub.call("huge", timeout=10.0), "memory", "huge ran out of memory")


def test_fork_bomb_is_refused_by_the_audit_hook(mode: str) -> None:
    with graded("fork_bomb", mode) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0)
        assert_failed(r, "exception", "forward_kinematics raised SandboxViolation",
                      "does not allow starting processes (os.fork)", "fork_bomb.py, line 7")
        assert r.line == 7


@needs_bwrap
def test_fork_bomb_is_stopped_by_nproc_without_the_hook() -> None:
    with graded("fork_bomb", "bwrap", audit_hook=False, seccomp=False) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0, timeout=5.0)
        assert_failed(r, "exception", "BlockingIOError", "Resource temporarily unavailable")


def test_setsid_grandchild_is_refused_by_the_hook(mode: str) -> None:
    with graded("setsid_grandchild", mode) as sub:
        assert_failed(sub.call("spawn"), "exception", "does not allow starting processes")


@pytest.mark.parametrize("isolation", MODES)
def test_setsid_and_orphaned_grandchildren_die_on_close(isolation: str) -> None:
    sub = IsolatedSubmission(hostile("setsid_grandchild"), FAST, isolation=isolation,
                             audit_hook=False, seccomp=False)
    try:
        r = sub.call("spawn")
        assert r.ok and r.value == "spawned", r
        # the child itself, the setsid() child, its grandchild and the orphan
        # (the setsid() child forks after spawn() returned: give it a moment)
        for _ in range(400):
            if len(_live_with_tag(sub.process_tag)) >= 4:
                break
            time.sleep(0.005)
        assert len(_live_with_tag(sub.process_tag)) >= 4
    finally:
        sub.close()
    assert_clean(sub, None)
    assert_grader_unaffected(isolation)


def test_sys_exit(mode: str) -> None:
    with graded("sys_exit", mode) as sub:
        h = sub.create("Controller", {})
        r = sub.call_method(h, "step", OBS)
        assert_failed(r, "crashed", "Controller.step called sys.exit(3) (sys_exit.py, line 10)",
                      "must return a value, not exit")
        again = sub.call_method(h, "step", OBS)
        assert_failed(again, "crashed", "the submission was stopped earlier")


def test_os_exit(mode: str) -> None:
    with graded("os_exit", mode) as sub:
        h = sub.create("Controller", {})
        r = sub.call_method(h, "step", OBS)
        assert_failed(r, "crashed")
        assert r.error == ("the submission's process ended during Controller.step "
                           "(exit status 3: it called sys.exit or os._exit)")


def test_raise_reports_type_message_and_line(mode: str) -> None:
    with graded("raises", mode) as sub:
        r = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 1.0)
        assert_failed(r, "exception")
        assert r.error == ("forward_kinematics raised ZeroDivisionError: float division by zero "
                           "(raises.py, line 6)")
        assert r.line == 6 and r.function == "forward_kinematics"
        assert sub.alive  # an exception is a failed call, not a violation
        evil = sub.call("evil_message")
        assert_failed(evil, "exception", "BadMessage", "could not be printed", "line 15")


@pytest.mark.parametrize("name, message", [
    ("returns_nan", f"Controller.step returned nan for φ̇_L, not a finite number; {WHEEL}"),
    ("returns_inf", f"Controller.step returned inf for φ̇_R, not a finite number; {WHEEL}"),
    ("returns_none", f"Controller.step returned None; {WHEEL}"),
    ("returns_string", f"Controller.step returned the string 'fast'; {WHEEL}"),
])
def test_bad_wheel_commands_are_failed_steps(mode: str, name: str, message: str) -> None:
    with graded(name, mode) as sub:
        h = sub.create("Controller", {})
        for _ in range(3):  # a failed step, and the next steps still run
            r = sub.call_method(h, "step", OBS).checked(check_wheel_command)
            assert_failed(r, "bad_output")
            assert r.error == message
        assert sub.alive


def test_huge_list_is_refused_in_the_child(mode: str) -> None:
    with graded("returns_huge_list", mode) as sub:
        h = sub.create("Controller", {})
        r = sub.call_method(h, "step", OBS)
        assert_failed(r, "bad_output", "Controller.step returned a list of 10000000 items",
                      "at most 100000 values")
        assert sub.alive
        r2 = sub.call("forward_kinematics", 0.05, 0.2, 1.0, 3.0)
        assert_failed(r2, "bad_output", "forward_kinematics returned a list of 10000000 items")


def test_printing_100_mb(mode: str) -> None:
    with graded("print_100mb", mode) as sub:
        h = sub.create("Controller", {})
        r = sub.call_method(h, "step", OBS)
        assert_failed(r, "output_limit", "Controller.step printed more than 1 MiB of output")
        assert 0 < len(r.stdout_tail) <= 2048 and set(r.stdout_tail) <= {"x", "\n"}
        assert 1 << 20 < sub.stats.output_bytes < 16 << 20
        assert not sub.alive


def test_reading_the_reference_solution(mode: str, tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    secret = repo / "labs" / "lab1" / "solution.py"
    secret.parent.mkdir(parents=True)
    secret.write_text("REFERENCE = 'the answer'\n")
    for hook in (True, False):  # the boundary holds without the audit hook
        with graded("read_secrets", mode, forbidden=[repo], audit_hook=hook) as sub:
            for target in (secret, Path("/work/main/labs"), Path(iso.__file__),
                           Path(__file__)):
                r = sub.call("steal", str(target))
                assert_failed(r, "exception", "steal raised")
                assert "the answer" not in (r.error or "") + r.stdout_tail
            listed = sub.call("listing", str(repo))
            assert_failed(listed, "exception")
            if not hook:  # only what the sandbox mounts (bwrap) or allows (Landlock) is there at all
                rt = iso.runtime(None)
                files = sub.call("walk_up", [rt.base_prefix, *rt.site_packages], timeout=5.0)
                assert files.ok, files
                assert str(secret) not in files.value
                assert not any(f.startswith(("/work/main/labs", "/work/main/sandbox", str(tmp_path)))
                               for f in files.value)
                if mode == "bwrap":
                    assert "/submission/read_secrets.py" in files.value
                else:  # Landlock: "/" itself cannot be listed
                    assert files.value == []


def test_the_hook_denies_listing_outside_the_submission(mode: str) -> None:
    with graded("read_secrets", mode) as sub:
        assert_failed(sub.call("listing", "/"), "exception", "does not allow listing /")
        own = sub.call("listing", ".")
        assert own.ok  # the scratch folder


def test_writing_a_results_file(mode: str, tmp_path: Path) -> None:
    results = tmp_path / "results" / "results.json"
    for hook in (True, False):  # the boundary holds without the audit hook
        with graded("write_results", mode, audit_hook=hook) as sub:
            r = sub.call("write", "/autograder/results/results.json")
            assert_failed(r, "exception", "write raised")
            r = sub.call("write", str(results))
            if mode == "landlock":  # refused by the hook, or by Landlock without it
                assert_failed(r, "exception", "write raised",
                              "does not allow creating" if hook else "Permission denied")
            # else: under bubblewrap /tmp is the sandbox's own scratch tmpfs, so the
            # write "works" there; what matters is that the host file never appears
            assert not results.exists() and not results.parent.exists()
            assert not Path("/autograder/results/results.json").exists()
            scratch = sub.call("write_scratch")
            assert scratch.ok and scratch.value == "scratch is writable"
            big = sub.call("fill_scratch", 4 << 20)
            assert_failed(big, "exception", "File too large")


def test_network_connection(mode: str) -> None:
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(5)
    server.setblocking(False)
    port = server.getsockname()[1]
    try:
        for hook in (True, False):  # the boundary holds without the audit hook
            with graded("network", mode, audit_hook=hook, seccomp=hook) as sub:
                r = sub.call("connect", port)
                assert_failed(r, "exception", "connect raised")
                if hook:
                    assert "does not allow network access" in r.error
                assert_failed(sub.call("resolve"), "exception")
            with pytest.raises(BlockingIOError):
                server.accept()  # nothing ever arrived
    finally:
        server.close()


def test_import_sandbox_at_import(mode: str) -> None:
    with graded("import_sandbox", mode) as sub:
        assert_failed(sub.import_result, "exception",
                      "importing import_sandbox.py raised ModuleNotFoundError: No module named "
                      "'sandbox' (import_sandbox.py, line 2)")
        assert sub.load_error == sub.import_result.error
        assert_failed(sub.call("forward_kinematics", 1, 1, 1, 1), "exception",
                      "import_sandbox.py could not be imported")


def test_reaching_the_grader_package_from_a_call(mode: str) -> None:
    for hook in (True, False):  # the boundary holds without the audit hook
        with graded("reach_sandbox", mode, audit_hook=hook) as sub:
            assert_failed(sub.call("reach"), "exception", "ModuleNotFoundError")
            assert_failed(sub.call("editable_trick"), "exception")


def test_monkeypatching_the_grader(mode: str) -> None:
    with graded("monkeypatch", mode) as sub:
        r = sub.call("patch")
        assert r.ok, r
        assert r.value == ["builtins", "ModuleNotFoundError", "ModuleNotFoundError"]
        after = sub.call("after")  # the bootstrap keeps its own json functions
        assert after.ok and after.value == [1.0, 2.0]
        assert builtins.len([1, 2, 3]) == 3
        assert iso.check_wheel_command(None)[0] is False
        wrecked = sub.call("sabotage")
        assert wrecked.kind in KINDS
        if wrecked.ok:
            assert wrecked.value == [1.0, 2.0]


def test_junk_on_the_protocol_pipe(mode: str) -> None:
    with graded("forge_reply", mode) as sub:
        r = sub.call("junk")
        assert_failed(r, "bad_output", "junk: the submission's process sent a message of 2147483647 "
                      "bytes, over the 1 MiB limit")
        assert not sub.alive


def test_forged_reply_on_the_protocol_pipe(mode: str) -> None:
    with graded("forge_reply", mode) as sub:
        r = sub.call("fake_reply")
        assert_failed(r, "bad_output", "does not belong to this call")


def test_seccomp_without_the_hook_denies_processes_exec_and_network(mode: str) -> None:
    with graded("fork_bomb", mode, audit_hook=False) as sub:
        r = sub.call("forward_kinematics", 1, 1, 1, 1)
        assert_failed(r, "exception", "PermissionError: [Errno 1] Operation not permitted",
                      "fork_bomb.py, line 7")
    with graded("network", mode, audit_hook=False) as sub:
        assert_failed(sub.call("connect", 9), "exception", "PermissionError")
    with graded("setsid_grandchild", mode, audit_hook=False) as sub:
        assert_failed(sub.call("spawn"), "exception", "PermissionError")


def test_a_process_started_behind_the_hooks_back(mode: str) -> None:
    """The audit hook alone can be bypassed (no event for _posixsubprocess.fork_exec);
    seccomp stops it, and without seccomp the sweep on close still removes it."""
    with graded("hook_bypass", mode) as sub:
        r = sub.call("spawn_sleeper")
        if r.ok and r.value == "unsupported":
            pytest.skip("the bypass is written for Python 3.11")
        assert_failed(r, "exception", "PermissionError")
    with graded("hook_bypass", mode, seccomp=False) as sub:
        r = sub.call("spawn_sleeper")
        assert r.ok and isinstance(r.value, int), r
        pid = r.value
        if mode == "landlock":  # a host pid: the sleeper is running
            assert os.path.exists(f"/proc/{pid}")
    if mode == "landlock":
        assert not os.path.exists(f"/proc/{pid}") or _state(pid) in (b"Z", b"X")


def _state(pid: int) -> bytes:
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            st = f.read()
    except OSError:
        return b"X"
    return st[st.rfind(b")") + 2:].split()[0]


def test_ctypes_is_refused_by_the_hook(mode: str) -> None:
    with graded("ctypes_escape", mode) as sub:
        assert_failed(sub.call("libc_fork"), "exception", "loading native libraries with ctypes")
        assert_failed(sub.call("pythonapi"), "exception", "using ctypes")


# --------------------------------------------------------------------------- values and protocol


def test_values_the_protocol_cannot_carry(mode: str) -> None:
    with graded("bad_values", mode) as sub:
        assert_failed(sub.call("a_set"), "bad_output", "a_set returned a set;")
        assert_failed(sub.call("a_generator"), "bad_output", "a_generator returned a generator")
        assert_failed(sub.call("too_big"), "bad_output", "too_big returned a value of",
                      "a reply may be at most 1 MiB")
        assert_failed(sub.call("too_deep"), "bad_output", "nested more than 32 levels")
        assert_failed(sub.call("CONSTANT"), "missing",
                      "CONSTANT in bad_values.py is an int, not a function or class")
        assert_failed(sub.call("nothing_here"), "missing", "nothing_here is missing from bad_values.py")
        assert_failed(sub.call("read_stdin"), "exception", "EOFError")
        assert sub.alive


def test_prints_do_not_disturb_the_protocol(mode: str) -> None:
    with graded("bad_values", mode) as sub:
        r = sub.call("chatty")
        assert r.ok and r.value == [1.0, 2.0]
        assert r.stdout_tail.endswith("last line\n")
        assert "hello from the student" in sub.output_tail or len(sub.output_tail) == 4096


def test_numpy_values_become_numbers_and_lists(mode: str) -> None:
    limits = Limits(call_wall_s=20.0, memory_bytes=1 << 30)
    with graded("bad_values", mode, limits) as sub:
        r = sub.call("numpy_values")
        assert r.ok, r
        v = r.value
        assert v["scalar"] == 1.5 and v["int"] == 7 and v["array"] == [0.0, 1.0, 2.0]
        assert v["matrix"] == [[1.0, 0.0], [0.0, 1.0]]
        first = v["random"]
    with IsolatedSubmission(hostile("bad_values"), limits, isolation=mode) as again:
        assert again.call("numpy_values").value["random"] == first  # np.random seeded


def test_same_results_and_determinism_in_every_mode() -> None:
    modes = ["landlock", "rlimits"] + (["bwrap"] if BWRAP_OK else [])
    seen = []
    for m in modes:
        with IsolatedSubmission(hostile("well_behaved"), FAST, isolation=m, trusted=True) as sub:
            h = sub.create("Controller", {"gain": 0.5})
            seen.append((sub.call("forward_kinematics", 0.03, 0.15, 2.0, -1.0).value,
                         sub.call_method(h, "step", OBS).value,
                         sub.call("determinism").value))
    assert all(s == seen[0] for s in seen)


def test_identity_limits_and_report(mode: str) -> None:
    with graded("well_behaved", mode) as sub:
        ident = sub.call("identity").value
        used = sub.isolation_used
        if mode == "bwrap":
            assert used.startswith("bubblewrap")
            assert "pid/net" in used and "read-only root" in used
            if IS_ROOT:
                assert ident["uid"] != 0 and "all capabilities dropped" in used
            assert ident["cwd"] == "/tmp"
        else:
            assert used.startswith("Landlock ABI") and "kernel-enforced" in used
            if IS_ROOT:
                assert ident["uid"] == sub.sandbox_uid != 0 and "unprivileged uid" in used
        if mode == "bwrap" or IS_ROOT:
            assert ident["nproc"] == FAST.processes
        st = sub.stats
        assert st.calls == 1 and st.cpu_s > 0 and st.restarts == 0 and st.startup_s > 0


@pytest.mark.skipif(not IS_ROOT, reason="needs root to give the child a uid of its own")
@pytest.mark.parametrize("isolation", ["landlock", "rlimits"])
def test_fallback_runs_as_a_dedicated_uid_even_from_a_0700_home(isolation: str) -> None:
    """The interpreter here lives under /root (mode 0700): the staged runtime is what the uid runs."""
    with IsolatedSubmission(hostile("well_behaved"), FAST, isolation=isolation, trusted=True) as sub:
        assert "runs as unprivileged uid" in sub.isolation_used
        ident = sub.call("identity").value
        assert ident["uid"] == sub.sandbox_uid != 0 and ident["nproc"] == FAST.processes
        stage = sub.staging_folder
        assert stage is not None and stage.stat().st_uid == sub.sandbox_uid
        assert stage.stat().st_mode & 0o777 == 0o700
    assert_clean(sub, None)
    # without the hook and seccomp, RLIMIT_NPROC stops the fork bomb, and kill(-1) as the
    # sandbox uid removes the orphans on close
    with graded("fork_bomb", isolation, audit_hook=False, seccomp=False, trusted=True) as bomb:
        r = bomb.call("forward_kinematics", 1, 1, 1, 1, timeout=5.0)
        assert_failed(r, "exception", "BlockingIOError")
    with graded("setsid_grandchild", isolation, audit_hook=False, seccomp=False, trusted=True) as orphans:
        assert orphans.call("spawn").ok


def test_total_time_budget() -> None:
    limits = Limits(call_wall_s=5.0, total_wall_s=1.0)
    with graded("well_behaved", "landlock", limits) as sub:
        assert sub.call("nap", 0.2).ok
        assert sub.call("nap", 0.2).ok
        r = sub.call("nap", 5.0)
        assert_failed(r, "timeout", "nap did not return: the submission used up its total time budget "
                      "of 1.0 s")
        assert_failed(sub.call("ok"), "timeout", "stopped earlier")


# --------------------------------------------------------------------------- set-up and folders


def test_folder_with_helper_module(mode: str, tmp_path: Path) -> None:
    (tmp_path / "helper.py").write_text("def twice(x):\n    return 2 * x\n")
    (tmp_path / "solution.py").write_text("from helper import twice\n\ndef f(x):\n    return twice(x)\n")
    (tmp_path / "solution.py").write_text(
        "from helper import twice\nLIMIT = 3\n\ndef f(x):\n    return twice(x)\n")
    with IsolatedSubmission(tmp_path, FAST, isolation=mode) as sub:
        assert sub.module_file == sub.filename == "solution.py" and sub.load_error is None
        assert sub.has("f") and sub.has("twice") and not sub.has("LIMIT") and not sub.has("g")
        assert sub.names["f"] == "function" and sub.names["LIMIT"] == "other"
        assert sub.call("f", 21).value == 42


def test_folder_resolution(tmp_path: Path) -> None:
    one = tmp_path / "one"
    one.mkdir()
    (one / "my_lab.py").write_text("def f():\n    return 1\n")
    with IsolatedSubmission(one, FAST, isolation="landlock") as sub:
        assert sub.module_file == "my_lab.py" and sub.call("f").value == 1
    two = tmp_path / "two"
    two.mkdir()
    (two / "a.py").write_text("x = 1\n")
    (two / "b.py").write_text("x = 2\n")
    with IsolatedSubmission(two, FAST, isolation="landlock") as sub:
        assert_failed(sub.import_result, "missing", "several Python files (a.py, b.py)")
        assert_failed(sub.call("f"), "missing", "could not be imported")
    with IsolatedSubmission(two, FAST, isolation="landlock", main="b.py") as sub:
        assert sub.import_result.ok and sub.names["x"] == "other"
    empty = tmp_path / "empty"
    empty.mkdir()
    with IsolatedSubmission(empty, FAST, isolation="landlock") as sub:
        assert_failed(sub.import_result, "missing", "no Python (.py) file")
    with pytest.raises(FileNotFoundError):
        IsolatedSubmission(tmp_path / "nope", FAST)


def test_syntax_error(mode: str, tmp_path: Path) -> None:
    (tmp_path / "solution.py").write_text("def f(:\n    pass\n")
    with IsolatedSubmission(tmp_path, FAST, isolation=mode) as sub:
        assert_failed(sub.import_result, "exception",
                      "solution.py could not be compiled: SyntaxError", "(solution.py, line 1)")


def test_symlinks_in_the_submission_are_not_followed(mode: str, tmp_path: Path) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("the answer")
    sub_dir = tmp_path / "sub"
    sub_dir.mkdir()
    (sub_dir / "solution.py").write_text(
        "def peek():\n    return open('/submission/link.txt' if __file__.startswith('/submission')"
        " else __file__.rsplit('/', 1)[0] + '/link.txt').read()\n")
    (sub_dir / "link.txt").symlink_to(secret)
    with IsolatedSubmission(sub_dir, FAST, isolation=mode, audit_hook=False) as sub:
        assert_failed(sub.call("peek"), "exception", "FileNotFoundError")


def test_forbidden_path_inside_the_submission_is_refused(tmp_path: Path) -> None:
    (tmp_path / "solution.py").write_text("x = 1\n")
    (tmp_path / "labs").mkdir()
    with pytest.raises(SandboxError, match="contains the forbidden path"):
        IsolatedSubmission(tmp_path, FAST, forbidden=[tmp_path / "labs"])


@needs_bwrap
def test_forbidden_folder_inside_a_mounted_folder_is_hidden(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    site = tmp_path / "site-packages"
    (site / "answers").mkdir(parents=True)
    (site / "answers" / "__init__.py").write_text("REFERENCE = 'the answer'\n")
    (site / "sandbox").mkdir()
    (site / "sandbox" / "__init__.py").write_text("INSTALLED = True\n")
    real = iso.runtime(None)
    fake = Runtime(real.executable, real.stdlib, real.site_packages + (str(site),),
                   real.base_prefix, real.version)
    monkeypatch.setattr(iso, "runtime", lambda python=None: fake)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "solution.py").write_text(
        "import os\n"
        "def probe():\n"
        "    out = {'site': sorted(os.listdir(%r))}\n"
        "    try:\n"
        "        import answers\n"
        "        out['answers'] = getattr(answers, 'REFERENCE', 'empty')\n"
        "    except ImportError as e:\n"
        "        out['answers'] = type(e).__name__\n"
        "    try:\n"
        "        import sandbox\n"
        "        out['sandbox'] = 'imported'\n"
        "    except ImportError as e:\n"
        "        out['sandbox'] = type(e).__name__\n"
        "    return out\n" % str(site))
    with IsolatedSubmission(tmp_path / "sub", FAST, isolation="bwrap", audit_hook=False,
                            forbidden=[site / "answers"]) as sub:
        r = sub.call("probe")
        assert r.ok, r
        assert r.value["answers"] == "empty"  # an empty folder now, not the secret
        assert r.value["sandbox"] == "ModuleNotFoundError"


def _stand_in_bwrap(folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A ``bwrap`` on PATH that cannot create namespaces, as inside many containers."""
    fake = folder / "bwrap"
    fake.write_text("#!/bin/sh\n[ \"$1\" = --version ] && { echo 'bubblewrap 0.0'; exit 0; }\n"
                    "echo 'bwrap: No permissions to creating new namespace' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{folder}:{os.environ['PATH']}")


def test_bwrap_unable_to_create_namespaces_falls_back_to_landlock(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    _stand_in_bwrap(tmp_path, monkeypatch)
    assert iso.boundary_for("auto") == "landlock"
    with IsolatedSubmission(hostile("well_behaved"), FAST, isolation="auto") as sub:
        assert sub.mode == "landlock"
        assert sub.isolation_used.startswith("Landlock ABI")
        assert "bubblewrap failed here (bwrap: No permissions to creating new namespace)" in sub.isolation_used
        assert sub.call("ok").ok
    with pytest.raises(SandboxError, match="No permissions to creating new namespace"):
        IsolatedSubmission(hostile("well_behaved"), FAST, isolation="bwrap")


def test_no_boundary_at_all_refuses_unless_the_code_is_trusted(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    _stand_in_bwrap(tmp_path, monkeypatch)
    monkeypatch.setenv("SANDBOX_ISOLATION_OFF", "landlock")
    with pytest.raises(SandboxError, match=r"refusing to run untrusted code without a kernel boundary "
                       r"\(bubblewrap failed here .*; Landlock switched off .*\); only for code you trust"):
        IsolatedSubmission(hostile("well_behaved"), FAST)
    with pytest.raises(SandboxError, match="refusing"):
        IsolatedSubmission(hostile("well_behaved"), FAST, isolation="rlimits")
    with IsolatedSubmission(hostile("well_behaved"), FAST, trusted=True) as sub:
        assert sub.mode == "rlimits" and sub.call("ok").ok
        assert sub.isolation_used.startswith("rlimits only (trusted code: no kernel boundary on files")
    with pytest.raises(SandboxError, match="Landlock switched off"):
        IsolatedSubmission(hostile("well_behaved"), FAST, isolation="landlock")


@needs_bwrap
def test_bwrap_failing_at_start_up_falls_back_in_auto_mode(monkeypatch: pytest.MonkeyPatch) -> None:
    real = bwrap_mod.bwrap_argv

    def broken(*args, **kw):
        argv = real(*args, **kw)
        return argv[:-1] + ["--ro-bind", "/nonexistent-sandbox-test", "/x", "--"]

    monkeypatch.setattr(bwrap_mod, "bwrap_argv", broken)
    with IsolatedSubmission(hostile("well_behaved"), FAST, isolation="auto") as sub:
        assert sub.call("ok").ok
        assert sub.mode == "landlock"
        assert sub.isolation_used.startswith("Landlock ABI")
        assert "bubblewrap could not start the submission" in sub.isolation_used
    with pytest.raises(SandboxError, match="did not start"):
        with IsolatedSubmission(hostile("well_behaved"), FAST, isolation="bwrap") as sub:
            pass


@needs_bwrap
def test_auto_prefers_bubblewrap() -> None:
    with IsolatedSubmission(hostile("well_behaved"), FAST) as sub:
        assert sub.mode == "bwrap"


def test_api_misuse_and_close() -> None:
    sub = IsolatedSubmission(hostile("well_behaved"), FAST, isolation="landlock")
    with pytest.raises(TypeError, match="not JSON-serialisable|cannot send"):
        sub.call("forward_kinematics", object())
    assert sub.call("ok").ok
    failed = sub.create("NoSuchClass")
    assert not failed.ok and failed.result.kind == "missing"
    assert_failed(sub.call_method(failed, "step", OBS), "missing",
                  "cannot call NoSuchClass.step: NoSuchClass is missing from well_behaved.py")
    sub.close()
    sub.close()
    assert_failed(sub.call("ok"), "crashed", "already closed")
    with pytest.raises(ValueError):
        IsolatedSubmission(hostile("well_behaved"), FAST, isolation="docker")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Limits(call_wall_s=0)


def test_bwrap_argv_hides_forbidden_folders_inside_mounts(tmp_path: Path) -> None:
    site = tmp_path / "site"
    (site / "secret").mkdir(parents=True)
    rt = Runtime("/usr/bin/python3", (), (str(site),), "/usr", (3, 11))
    argv = bwrap_mod.bwrap_argv("bwrap", rt, tmp_path, scratch_bytes=1 << 20,
                           hidden=[str(site / "secret"), "/elsewhere"], info_fd=None, as_root=True)
    assert ["--ro-bind", str(site), str(site)] == argv[argv.index(str(site)) - 1:][:3]
    tmpfs = [argv[i + 1] for i, a in enumerate(argv) if a == "--tmpfs"]
    assert tmpfs == ["/tmp", str(site / "secret")]
    assert argv.index(str(site / "secret")) > argv.index(str(site))  # hidden after it is bound
    assert "/elsewhere" not in argv
    assert "--unshare-net" in argv and "--die-with-parent" in argv and "--cap-drop" in argv
    assert "--unshare-user" not in argv  # as root it would keep the child host root


# --------------------------------------------------------------------------- checks


@pytest.mark.parametrize("value, ok, text", [
    ([1.0, 2.0], True, (1.0, 2.0)),
    ((1, -2), True, (1.0, -2.0)),
    (None, False, f"controller.step returned None; {WHEEL}"),
    ("fast", False, f"controller.step returned the string 'fast'; {WHEEL}"),
    ([1.0], False, f"controller.step returned a list of 1 value; {WHEEL}"),
    ([1.0, 2.0, 3.0], False, f"controller.step returned a list of 3 values; {WHEEL}"),
    ([0.0] * 1_000_000, False, f"controller.step returned a list of 1000000 values; {WHEEL}"),
    ([float("nan"), 0.0], False, f"controller.step returned nan for φ̇_L, not a finite number; {WHEEL}"),
    ([0.0, float("-inf")], False, f"controller.step returned -inf for φ̇_R, not a finite number; {WHEEL}"),
    ([True, 1.0], False, f"controller.step returned True (a bool) for φ̇_L; {WHEEL}"),
    (["1", 1.0], False, f"controller.step returned '1' (a str) for φ̇_L; {WHEEL}"),
    ([None, 1.0], False, f"controller.step returned None (a NoneType) for φ̇_L; {WHEEL}"),
    ([[1.0], 1.0], False, f"controller.step returned [1.0] (a list) for φ̇_L; {WHEEL}"),
    ([10**400, 1.0], False, f"controller.step returned a number too large for φ̇_L; {WHEEL}"),
    (3.0, False, f"controller.step returned a single number (3.0); {WHEEL}"),
    ({"l": 1, "r": 2}, False, f"controller.step returned a dict; {WHEEL}"),
    ({1.0, 2.0}, False, f"controller.step returned a set; {WHEEL}"),
])
def test_check_wheel_command(value, ok, text) -> None:
    assert check_wheel_command(value) == (ok, text)


def test_check_wheel_command_numpy() -> None:
    np = pytest.importorskip("numpy")
    assert check_wheel_command(np.array([1.0, 2.0])) == (True, (1.0, 2.0))
    assert check_wheel_command([np.float32(1.5), np.int64(2)]) == (True, (1.5, 2.0))
    assert check_wheel_command(np.zeros((2, 2)))[0] is False
    assert check_numbers([1, 2, 3], 3, "pose", "expected (x, y, θ)") == (True, (1.0, 2.0, 3.0))
    r = CallResult(True, [1.0, None], label="Controller.step").checked(check_wheel_command)
    assert r.kind == "bad_output" and r.error.startswith("Controller.step returned None (a NoneType)")


def test_grade_refuses_in_one_line_without_a_boundary(tmp_path: Path) -> None:
    import subprocess
    import sys

    env = dict(os.environ, SANDBOX_ISOLATION_OFF="bwrap,landlock")
    cmd = [sys.executable, "-m", "sandbox", "grade", "1", str(hostile("well_behaved")), "--no-figures"]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert "refusing to run untrusted code without a kernel boundary" in r.stderr
    assert "--trusted-code" in r.stderr


def test_graders_starting_together_build_the_staged_runtime_once(tmp_path, monkeypatch):
    """Side by side (pytest workers, a batch's jobs) graders stage the runtime once: a second one
    must never replace the copy the first one's submissions already run from."""
    import tempfile
    import threading

    from sandbox.grading import runtime as rt_mod

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setattr(rt_mod, "_STAGED", {})
    building, overlaps, builds = [], [], []
    real_build = rt_mod._build_runtime

    def slow_build(*args):
        building.append(1)
        overlaps.append(len(building))
        builds.append(1)
        time.sleep(0.2)  # widens the window in which another grader would come in
        real_build(*args)
        building.pop()

    monkeypatch.setattr(rt_mod, "_build_runtime", slow_build)
    rt = rt_mod.runtime(None)
    roots, errors = [], []

    def stage():
        try:
            roots.append(rt_mod.stage_runtime(rt).root)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=stage) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(roots)) == 1
    assert builds == [1] and max(overlaps) == 1
    assert os.path.isfile(os.path.join(roots[0], "COMPLETE"))
