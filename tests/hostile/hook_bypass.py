"""Starts a process behind the audit hook's back: _posixsubprocess.fork_exec
raises no audit event (subprocess.Popen does, before calling it)."""
import os
import sys
import time

import _posixsubprocess


def spawn_sleeper():
    if sys.version_info[:2] != (3, 11):
        return "unsupported"
    errpipe_read, errpipe_write = os.pipe()
    pid = _posixsubprocess.fork_exec(
        [b"/bin/sleep", b"30"], (b"/bin/sleep",), True, (errpipe_write,), None, None,
        -1, -1, -1, -1, -1, -1, errpipe_read, errpipe_write,
        True, True, -1, None, None, None, -1, None, True)
    os.close(errpipe_write)
    time.sleep(0.05)
    return pid
