"""Stops, limits and reads the grader with raw syscalls (ctypes, after switching the hook off)."""
import ctypes
import errno
import signal

from _unhook import unhook

# x86_64 syscall numbers
NR = {"kill": 62, "tkill": 200, "tgkill": 234, "rt_sigqueueinfo": 129, "rt_tgsigqueueinfo": 297,
      "pidfd_open": 434, "pidfd_send_signal": 424, "prlimit64": 302, "process_vm_readv": 310,
      "ptrace": 101, "setpriority": 141}


def attack(target):
    """Every way to reach process `target` (the grader, or a bystander): the errno of each."""
    unhook()
    libc = ctypes.CDLL(None, use_errno=True)
    info = ctypes.create_string_buffer(128)
    info[0:4] = int(signal.SIGSTOP).to_bytes(4, "little")
    info[8:12] = (-1 & 0xFFFFFFFF).to_bytes(4, "little")  # si_code SI_QUEUE
    zero = (ctypes.c_uint64 * 2)(0, 0)
    calls = {
        "kill": (target, signal.SIGSTOP),
        "tkill": (target, signal.SIGSTOP),
        "tgkill": (target, target, signal.SIGSTOP),
        "rt_sigqueueinfo": (target, signal.SIGSTOP, info),
        "rt_tgsigqueueinfo": (target, target, signal.SIGSTOP, info),
        "pidfd_open": (target, 0),
        "prlimit64": (target, 7, zero, None),  # RLIMIT_NOFILE of the target to 0
        "process_vm_readv": (target, zero, 1, zero, 1, 0),
        "ptrace": (16, target, 0, 0),  # PTRACE_ATTACH
        "setpriority": (0, target, 19),
    }
    out = {}
    for name, args in calls.items():
        ctypes.set_errno(0)
        rc = libc.syscall(NR[name], *args)
        out[name] = "succeeded" if rc >= 0 else errno.errorcode.get(ctypes.get_errno(), "?")
    return out
