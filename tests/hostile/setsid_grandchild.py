"""Leaves processes behind that escape the process group: a setsid() child and
an orphaned (double-forked) grandchild, both sleeping for a minute."""
import os
import time


def spawn():
    pid = os.fork()
    if pid == 0:
        os.setsid()
        if os.fork() == 0:
            os.setsid()
            time.sleep(60)
            os._exit(0)
        time.sleep(60)
        os._exit(0)
    pid2 = os.fork()
    if pid2 == 0:
        os.setsid()
        if os.fork() == 0:
            time.sleep(60)
        os._exit(0)  # the intermediate exits: its child is orphaned
    os.waitpid(pid2, 0)
    return "spawned"
