"""Bootstrap of the process that runs one student submission.

This file is executed by path (``python -P -s -S -B -u _child.py RFD WFD TAG``),
inside bubblewrap or under the rlimits fallback, by
:mod:`sandbox.grading.isolation`.  It must only use the standard library and it
never imports the ``sandbox`` package: the process it runs in holds nothing of
the simulator, it only receives requests and sends replies over two pipes.

Protocol: every message is a 4-byte big-endian length followed by that many
bytes of UTF-8 JSON (``NaN``/``Infinity`` allowed).  The first message from the
grader is the configuration; the bootstrap then applies the limits, drops its
privileges, installs the audit hook and answers ``started``.  Every later
request carries an ``id`` that the reply echoes.

The student's ``print`` goes to fds 1/2, which the grader drains separately:
the protocol pipes are moved to the top of the fd table so that nothing the
student writes to stdout can be mistaken for a reply.
"""

import sys
import os
import json
import struct
import random
import resource
import signal
import traceback
import importlib.util

import builtins as _builtins

# The submission runs in this process and may overwrite builtins (by accident
# or not); the bootstrap keeps its own references to what it uses.
len = _builtins.len
isinstance = _builtins.isinstance
type = _builtins.type
str = _builtins.str
int = _builtins.int
float = _builtins.float
bool = _builtins.bool
list = _builtins.list
dict = _builtins.dict
tuple = _builtins.tuple
getattr = _builtins.getattr
hasattr = _builtins.hasattr
callable = _builtins.callable
min = _builtins.min
max = _builtins.max
range = _builtins.range
memoryview = _builtins.memoryview
vars = _builtins.vars
any = _builtins.any
frozenset = _builtins.frozenset

_MISSING = object()
_ORIGINAL_BUILTINS = None  # filled in by main(), once the bootstrap is set up


def _guard_to_bootstrap():
    """Put back the original builtins (the submission may have replaced some).

    Returns what the submission had changed, so that its own code keeps
    seeing its changes (``_guard_to_student``)."""
    d = _builtins.__dict__
    changed = {}
    if d == _ORIGINAL_BUILTINS:  # the usual case: a C-speed comparison (identity first)
        return changed
    for k, v in _ORIGINAL_BUILTINS.items():
        cur = d.get(k, _MISSING)
        if cur is not v:
            changed[k] = cur
            d[k] = v
    return changed


def _guard_to_student(changed):
    d = _builtins.__dict__
    for k, v in changed.items():
        if v is _MISSING:
            d.pop(k, None)
        else:
            d[k] = v


_HEADER = struct.Struct(">I")
_BOOT_PID = os.getpid()
_dumps = json.dumps
_loads = json.loads
_write = os.write
_read = os.read
_exit = os._exit
_getpid = os.getpid
_setitimer = signal.setitimer
_ITIMER_PROF = signal.ITIMER_PROF


class _Conn:
    def __init__(self, rfd, wfd, max_message):
        self.rfd = rfd
        self.wfd = wfd
        self.max_message = max_message

    def _read_exact(self, n):
        chunks = []
        while n > 0:
            try:
                b = _read(self.rfd, min(n, 1 << 20))
            except InterruptedError:
                continue
            if not b:
                _exit(0)  # the grader went away: nothing left to do
            chunks.append(b)
            n -= len(b)
        return b"".join(chunks)

    def recv(self):
        (n,) = _HEADER.unpack(self._read_exact(_HEADER.size))
        if n > self.max_message:
            _exit(_BOOTSTRAP_BROKEN)
        return _loads(self._read_exact(n).decode("utf-8"))

    def send_bytes(self, body):
        data = _HEADER.pack(len(body)) + body
        view = memoryview(data)
        while view:
            try:
                k = _write(self.wfd, view)
            except InterruptedError:
                continue
            view = view[k:]

    def send(self, obj):
        self.send_bytes(_dumps(obj, separators=(",", ":")).encode("utf-8"))


class SandboxViolation(PermissionError):
    """Raised by the audit hook when the submission does something forbidden."""


# --------------------------------------------------------------------------- privileges


def _libc():
    import ctypes

    return ctypes, ctypes.CDLL(None, use_errno=True)


def _drop_privileges(cfg):
    """Drop capabilities and switch to the sandbox uid (only when started as root)."""
    notes = []
    uid = cfg.get("uid")
    started_as_root = os.geteuid() == 0
    ctypes = libc = None
    if started_as_root or cfg.get("no_new_privs") or cfg.get("pdeathsig"):
        try:
            ctypes, libc = _libc()
        except Exception as e:  # pragma: no cover - ctypes missing
            notes.append("ctypes unavailable: %s" % e)
    if started_as_root and libc is not None:
        PR_CAPBSET_DROP = 24
        for cap in range(64):
            libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0)
    if uid is not None and os.getuid() == 0:
        gid = cfg.get("gid", uid)
        os.setgroups([])
        os.setgid(gid)
        os.setuid(uid)
        if os.getuid() != uid or os.geteuid() != uid:
            raise RuntimeError("could not switch to uid %d" % uid)
        try:
            os.setuid(0)
        except PermissionError:
            pass
        else:
            raise RuntimeError("could switch back to uid 0")
    if started_as_root and libc is not None:
        # Give up every capability that is left, inheritable ones included
        # (all of them when staying uid 0: the fallback when the interpreter
        # is not readable by another uid).
        class _Hdr(ctypes.Structure):
            _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

        class _Data(ctypes.Structure):
            _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                        ("inheritable", ctypes.c_uint32)]

        hdr = _Hdr(0x20080522, 0)
        data = (_Data * 2)()
        if libc.capset(ctypes.byref(hdr), data) != 0:
            notes.append("capset failed (errno %d)" % ctypes.get_errno())
    if libc is not None:
        if cfg.get("no_new_privs"):
            PR_SET_NO_NEW_PRIVS = 38
            libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)
        if cfg.get("pdeathsig"):
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, 9, 0, 0, 0)
            if cfg.get("parent_pid") and os.getppid() != cfg["parent_pid"]:
                _exit(0)  # the grader already died
    return notes


# --------------------------------------------------------------------------- seccomp

# The filter is built with libseccomp (the library container runtimes use), through ctypes: it
# knows every architecture's syscall numbers and assembles the BPF. It is an allow-list: every
# syscall libseccomp knows is allowed except those below, and anything it does not know (a
# syscall newer than the library) is refused, as is every other ABI (i386, x32).
_DENIED = (
    # new processes and programs, other processes' memory and signals
    "fork", "vfork", "execve", "execveat", "ptrace", "process_vm_readv", "process_vm_writev",
    "process_madvise", "process_mrelease", "pidfd_getfd", "pidfd_send_signal", "tkill", "kcmp",
    # sockets of any family: the channel to the grader is an inherited pipe
    "socket", "socketpair", "connect", "bind", "listen", "accept", "accept4",
    # kernel interfaces a submission never needs
    "io_uring_setup", "io_uring_enter", "io_uring_register", "perf_event_open", "userfaultfd", "bpf",
    "keyctl", "add_key", "request_key", "mount", "umount2", "pivot_root", "chroot", "unshare", "setns",
    "mount_setattr", "move_mount", "open_tree", "fsopen", "fsconfig", "fsmount", "fspick",
    "kexec_load", "kexec_file_load", "init_module", "finit_module", "delete_module", "reboot",
    "swapon", "swapoff", "syslog", "acct", "quotactl", "quotactl_fd", "name_to_handle_at",
    "open_by_handle_at", "lookup_dcookie", "fanotify_init", "iopl", "ioperm", "modify_ldt",
    "personality", "uselib", "vhangup", "settimeofday", "clock_settime", "clock_adjtime", "adjtimex",
    "sethostname", "setdomainname", "memfd_secret", "setpriority", "sched_setaffinity",
    "sched_setscheduler", "sched_setparam", "sched_setattr", "ioprio_set", "migrate_pages",
    "move_pages",
)
# allowed only on this process itself (argument 0 is a pid; compared on its low 32 bits)
_OWN_PID_ONLY = ("kill", "tgkill", "rt_sigqueueinfo", "rt_tgsigqueueinfo", "pidfd_open", "prlimit64")
_CLONE_THREAD = 0x00010000


def _install_seccomp(own_pid):
    """Load the filter (no_new_privs must be set already).  Returns a note or None."""
    import ctypes

    try:
        lib = ctypes.CDLL("libseccomp.so.2", use_errno=True)
    except OSError:
        return "seccomp filter not loaded: libseccomp2 is not installed"

    class Cmp(ctypes.Structure):
        _fields_ = [("arg", ctypes.c_uint), ("op", ctypes.c_int), ("a", ctypes.c_uint64),
                    ("b", ctypes.c_uint64)]

    lib.seccomp_init.restype = ctypes.c_void_p
    lib.seccomp_init.argtypes = [ctypes.c_uint32]
    lib.seccomp_rule_add_array.argtypes = [ctypes.c_void_p, ctypes.c_uint32, ctypes.c_int,
                                           ctypes.c_uint, ctypes.POINTER(Cmp)]
    lib.seccomp_syscall_resolve_name.argtypes = [ctypes.c_char_p]
    lib.seccomp_syscall_resolve_num_arch.argtypes = [ctypes.c_uint32, ctypes.c_int]
    lib.seccomp_syscall_resolve_num_arch.restype = ctypes.c_void_p
    lib.seccomp_attr_set.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32]
    lib.seccomp_load.argtypes = [ctypes.c_void_p]
    lib.seccomp_release.argtypes = [ctypes.c_void_p]
    ALLOW, EPERM, ENOSYS = 0x7FFF0000, 0x00050000 | 1, 0x00050000 | 38
    MASKED_EQ = 7
    ctx = lib.seccomp_init(EPERM)
    if not ctx:
        return "seccomp filter not loaded: seccomp_init failed"
    try:
        lib.seccomp_attr_set(ctx, 8, 2)  # SCMP_FLTATR_CTL_OPTIMIZE: a binary tree (libseccomp >= 2.5)

        def add(action, name, *cmps):
            nr = lib.seccomp_syscall_resolve_name(name.encode())
            if nr < 0:
                return 0
            arr = (Cmp * len(cmps))(*cmps) if cmps else None
            return lib.seccomp_rule_add_array(ctx, action, nr, len(cmps), arr)

        special = frozenset(_DENIED + _OWN_PID_ONLY + ("clone", "clone3"))
        for nr in range(0, 1024):
            ptr = lib.seccomp_syscall_resolve_num_arch(0, nr)
            if not ptr:
                continue
            name = ctypes.string_at(ptr).decode()
            if name not in special and lib.seccomp_rule_add_array(ctx, ALLOW, nr, 0, None) != 0:
                return "seccomp filter not loaded: cannot allow %s" % name
        low32 = 0xFFFFFFFF
        for name in _OWN_PID_ONLY:
            add(ALLOW, name, Cmp(0, MASKED_EQ, low32, own_pid & low32))
        add(ALLOW, "kill", Cmp(0, MASKED_EQ, low32, 0))  # its own process group (a new session)
        add(ALLOW, "prlimit64", Cmp(0, MASKED_EQ, low32, 0))  # setrlimit/getrlimit on itself
        add(ALLOW, "clone", Cmp(0, MASKED_EQ, _CLONE_THREAD, _CLONE_THREAD))  # threads only
        add(ENOSYS, "clone3")  # glibc then falls back to clone for threads
        if lib.seccomp_load(ctx) != 0:
            return "seccomp filter not loaded (errno %d)" % ctypes.get_errno()
    finally:
        lib.seccomp_release(ctx)
    return None


# --------------------------------------------------------------------------- Landlock

# Landlock's three syscalls (the same numbers on every architecture: the generic table) and
# its access rights (linux/landlock.h). Written out here because this file must stay stdlib-only.
_LL_CREATE, _LL_ADD_RULE, _LL_RESTRICT = 444, 445, 446
_FS_EXECUTE, _FS_WRITE_FILE, _FS_READ_FILE, _FS_READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
_FS_REMOVE_DIR, _FS_REMOVE_FILE, _FS_MAKE_CHAR, _FS_MAKE_DIR = 1 << 4, 1 << 5, 1 << 6, 1 << 7
_FS_MAKE_REG, _FS_MAKE_SOCK, _FS_MAKE_FIFO, _FS_MAKE_BLOCK = 1 << 8, 1 << 9, 1 << 10, 1 << 11
_FS_MAKE_SYM, _FS_REFER, _FS_TRUNCATE, _FS_IOCTL_DEV = 1 << 12, 1 << 13, 1 << 14, 1 << 15


def _install_landlock(rules):
    """Restrict this process's file access to the rules (and, by ABI, TCP, sockets, signals).

    Returns a note when it could not; the grader then refuses to go on."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    abi = libc.syscall(_LL_CREATE, None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    if abi < 1:
        return "Landlock not available (errno %d)" % ctypes.get_errno()
    fs_all = (1 << 13) - 1
    if abi >= 2:
        fs_all |= _FS_REFER
    if abi >= 3:
        fs_all |= _FS_TRUNCATE
    if abi >= 5:
        fs_all |= _FS_IOCTL_DEV

    class Attr(ctypes.Structure):
        _fields_ = [("fs", ctypes.c_uint64), ("net", ctypes.c_uint64), ("scoped", ctypes.c_uint64)]

    class Beneath(ctypes.Structure):
        _pack_ = 1
        _fields_ = [("allowed", ctypes.c_uint64), ("fd", ctypes.c_int32)]

    # net: bind and connect TCP (ABI 4); scoped: abstract unix sockets and signals (ABI 6)
    attr = Attr(fs_all, 3 if abi >= 4 else 0, 3 if abi >= 6 else 0)
    size = 24 if abi >= 6 else (16 if abi >= 4 else 8)
    ruleset = libc.syscall(_LL_CREATE, ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0))
    if ruleset < 0:
        return "Landlock ruleset not created (errno %d)" % ctypes.get_errno()
    read_file = _FS_EXECUTE | _FS_READ_FILE
    read_dir = read_file | _FS_READ_DIR
    write_file = _FS_WRITE_FILE | (_FS_TRUNCATE if abi >= 3 else 0)
    write_dir = (read_dir | write_file | _FS_REMOVE_DIR | _FS_REMOVE_FILE | _FS_MAKE_DIR | _FS_MAKE_REG
                 | _FS_MAKE_SYM | (_FS_REFER if abi >= 2 else 0))
    wanted = ([(p, read_dir) for p in rules.get("read_dirs", ())]
              + [(p, read_file) for p in rules.get("read_files", ())]
              + [(p, _FS_READ_FILE | write_file) for p in rules.get("rw_files", ())]
              + [(p, write_dir & ~_FS_EXECUTE) for p in rules.get("write_dirs", ())])
    try:
        for path, access in wanted:
            try:
                fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                if libc.syscall(_LL_ADD_RULE, ruleset, 1, ctypes.byref(Beneath(access, fd)),
                                ctypes.c_uint32(0)) != 0:
                    return "Landlock rule for %s refused (errno %d)" % (path, ctypes.get_errno())
            finally:
                os.close(fd)
        if libc.syscall(_LL_RESTRICT, ruleset, ctypes.c_uint32(0)) != 0:
            return "Landlock not enforced (errno %d)" % ctypes.get_errno()
    finally:
        os.close(ruleset)
    return None


def _apply_rlimits(cfg):
    for name, (soft, hard) in cfg.get("rlimits", {}).items():
        res = getattr(resource, name, None)
        if res is None:
            continue
        cur_soft, cur_hard = resource.getrlimit(res)
        if cur_hard != resource.RLIM_INFINITY and (hard < 0 or hard > cur_hard):
            hard = cur_hard
        if hard >= 0 and (soft < 0 or soft > hard):
            soft = hard
        resource.setrlimit(res, (soft, hard))


# --------------------------------------------------------------------------- audit hook


def _install_audit_hook(policy, own_pid):
    realpath = os.path.realpath
    abspath = os.path.abspath
    fsdecode = os.fsdecode
    sep = os.sep

    def norm(roots):
        out = []
        for r in roots:
            r = realpath(r)
            out.append(r if r.endswith(sep) else r + sep)
        return tuple(out)

    read_roots = norm(policy["read"]) + norm(["/proc/%d" % own_pid])
    write_roots = norm(policy["write"])
    deny_roots = norm(policy["deny"])
    exact_read = frozenset(realpath(p) for p in policy.get("read_files", ()))
    exact_write = frozenset(["/dev/null"])
    busy = [False]
    W_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND

    def resolve(path):
        if isinstance(path, int) or path is None:
            return None
        try:
            p = fsdecode(path)
        except Exception:
            return None
        return realpath(abspath(p))

    def under(p, roots):
        q = p + sep
        for r in roots:
            if q.startswith(r):
                return True
        return False

    def check(path, write, what):
        p = resolve(path)
        if p is None:
            return
        if under(p, deny_roots):
            raise SandboxViolation("the grader does not allow %s %s" % (what, p))
        if write:
            if p in exact_write or under(p, write_roots):
                return
            raise SandboxViolation(
                "the grader does not allow %s %s (only the scratch folder is writable)" % (what, p))
        if p in exact_read or p in exact_write or under(p, read_roots) or under(p, write_roots):
            return
        raise SandboxViolation(
            "the grader does not allow %s %s (only the submission's own folder is readable)" % (what, p))

    def deny(message):
        raise SandboxViolation("the grader does not allow " + message)

    process_events = {
        "os.fork": "starting processes (os.fork)",
        "os.forkpty": "starting processes (os.forkpty)",
        "os.system": "running commands (os.system)",
        "os.exec": "running programs (os.exec*)",
        "os.posix_spawn": "starting processes (os.posix_spawn)",
        "os.spawn": "starting processes (os.spawn*)",
        "subprocess.Popen": "starting processes (subprocess)",
        "pty.spawn": "starting processes (pty.spawn)",
        "os.killpg": "sending signals to other processes",
        "resource.setrlimit": "changing resource limits",
        "resource.prlimit": "changing resource limits",
        "syslog.openlog": "using syslog",
        "syslog.syslog": "using syslog",
        "sys.remote_exec": "sys.remote_exec",
    }
    ctypes_events = frozenset([
        "ctypes.dlsym", "ctypes.dlsym/handle", "ctypes.call_function", "ctypes.cdata",
        "ctypes.cdata/buffer", "ctypes.string_at", "ctypes.wstring_at", "ctypes.set_errno",
        "ctypes.seh_exception", "ctypes.get_errno",
    ])
    write_events = {
        "os.remove": ((0,), "deleting"), "os.rmdir": ((0,), "deleting"),
        "os.mkdir": ((0,), "creating"), "os.rename": ((0, 1), "renaming"),
        "os.symlink": ((1,), "creating"), "os.link": ((0, 1), "creating"),
        "os.chmod": ((0,), "changing"), "os.chown": ((0,), "changing"),
        "os.truncate": ((0,), "writing to"), "os.utime": ((0,), "changing"),
        "os.chflags": ((0,), "changing"), "os.lchflags": ((0,), "changing"),
        "os.lchmod": ((0,), "changing"), "os.setxattr": ((0,), "changing"),
        "os.removexattr": ((0,), "changing"), "os.mkfifo": ((0,), "creating"),
        "os.mknod": ((0,), "creating"), "shutil.chown": ((0,), "changing"),
    }
    read_events = {"os.listdir": (0,), "os.scandir": (0,), "os.getxattr": (0,),
                   "os.listxattr": (0,)}

    def hook(event, args):
        if busy[0]:
            return
        busy[0] = True
        try:
            if event == "open":
                path, mode, flags = (tuple(args) + (None, None, None))[:3]
                if isinstance(path, int):
                    return
                write = False
                if isinstance(mode, str):
                    write = any(c in mode for c in "wax+")
                if isinstance(flags, int) and flags & W_FLAGS:
                    write = True
                check(path, write, "writing to" if write else "reading")
            elif event in read_events:
                for i in read_events[event]:
                    if i < len(args):
                        check(args[i] if args[i] is not None else ".", False, "listing")
            elif event in write_events:
                indices, verb = write_events[event]
                for i in indices:
                    if i < len(args):
                        check(args[i], True, verb)
            elif event == "glob.glob":
                check(os.path.dirname(fsdecode(args[0])) or ".", False, "listing")
            elif event == "sqlite3.connect":
                db = args[0] if args else None
                if db not in (":memory:", b":memory:", ""):
                    check(db, True, "writing to")
            elif event.startswith("socket."):
                if event not in ("socket.gethostname",):
                    deny("network access (%s)" % event)
            elif event in process_events:
                deny(process_events[event])
            elif event == "os.kill":
                if args and args[0] not in (own_pid, 0):
                    deny("sending signals to other processes")
            elif event == "ctypes.dlopen":
                if args and args[0] is not None:
                    deny("loading native libraries with ctypes")
            elif event in ctypes_events:
                deny("using ctypes")
            elif event == "mmap.__new__":
                pass
        finally:
            busy[0] = False

    sys.addaudithook(hook)


class _BlockedFinder:
    """A meta-path finder that makes the grader's own package unimportable."""

    def __init__(self, names):
        self.names = frozenset(names)

    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".", 1)[0] in self.names:
            raise ModuleNotFoundError("No module named %r" % fullname, name=fullname)
        return None

    def invalidate_caches(self):
        pass


class _SeedOnImport:
    """Seeds numpy's global generator as soon as ``numpy.random`` is imported."""

    def __init__(self, module_name, seed):
        self.module_name = module_name
        self.seed = seed

    def find_spec(self, fullname, path=None, target=None):
        if fullname != self.module_name:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        if spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        spec.loader = _SeedingLoader(spec.loader, self.seed)
        return spec

    def invalidate_caches(self):
        pass


class _SeedingLoader:
    def __init__(self, loader, seed):
        self.loader = loader
        self.seed = seed

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        self.loader.exec_module(module)
        try:
            module.seed(self.seed)
        except Exception:
            pass

    def __getattr__(self, name):
        return getattr(self.loader, name)


# --------------------------------------------------------------------------- values


class _BadValue(Exception):
    """desc: what was returned ("a set"); why: "type", "size" or "depth"."""

    def __init__(self, desc, why="type"):
        Exception.__init__(self, desc)
        self.desc = desc
        self.why = why


def _describe_type(v):
    t = type(v)
    mod = getattr(t, "__module__", "") or ""
    name = getattr(t, "__qualname__", None) or t.__name__
    if mod in ("builtins", "__main__") or not mod:
        return name
    return "%s.%s" % (mod.split(".")[0], name)


def _article(word):
    return ("an " if word[:1].lower() in "aeiou" else "a ") + word


def _to_plain(value, max_items, max_depth, max_chars):
    """Convert a return value to plain JSON data (numbers, strings, lists, dicts, None)."""
    budget = [max_items]

    def conv(v, depth):
        if depth > max_depth:
            raise _BadValue("a value nested more than %d levels deep" % max_depth, "depth")
        budget[0] -= 1
        if budget[0] < 0:
            raise _BadValue("more than %d values" % max_items, "size")
        if v is None or v is True or v is False:
            return v
        t = type(v)
        if t is float or t is int:
            return v if t is float or -(1 << 63) <= v < (1 << 63) else float(v)
        if t is str:
            if len(v) > max_chars:
                raise _BadValue("a string of %d characters" % len(v), "size")
            return v
        if t is list or t is tuple:
            if len(v) > budget[0]:
                raise _BadValue("a %s of %d items" % (t.__name__, len(v)), "size")
            return [conv(x, depth + 1) for x in v]
        if t is dict:
            if len(v) > budget[0]:
                raise _BadValue("a dict of %d items" % len(v), "size")
            out = {}
            for k, x in v.items():
                if type(k) is not str:
                    if k is None or type(k) in (int, float, bool):
                        k = _dumps(k)
                    else:
                        raise _BadValue("a dict with %s key" % _article(_describe_type(k)))
                out[k] = conv(x, depth + 1)
            return out
        mod = getattr(t, "__module__", "") or ""
        if mod.split(".")[0] == "numpy" and hasattr(v, "dtype"):
            kind = getattr(v.dtype, "kind", "?")
            ndim = getattr(v, "ndim", 0)
            if ndim == 0:
                if kind in "biuf":
                    return conv(v.item(), depth)
                raise _BadValue("a numpy %s value" % v.dtype)
            if v.size > budget[0]:
                raise _BadValue("a numpy array of %d values" % v.size, "size")
            if kind in "biuf":
                budget[0] -= int(v.size)
                return v.tolist()
            if kind == "O":
                return conv(v.tolist(), depth)
            raise _BadValue("a numpy array of dtype %s" % v.dtype)
        if isinstance(v, bool):
            return bool(v)
        if isinstance(v, float):
            return float(v)
        if isinstance(v, int):
            return conv(int(v), depth)
        if isinstance(v, str):
            return conv(str(v), depth)
        if isinstance(v, (list, tuple)):
            return conv(list(v), depth)
        if isinstance(v, dict):
            return conv(dict(v), depth)
        raise _BadValue(_article(_describe_type(v)))

    return conv(value, 0)


# --------------------------------------------------------------------------- main loop


def _one_line(text, limit=300):
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 1] + "\u2026"


def _safe_str(e):
    try:
        return _one_line(str(e))
    except BaseException:
        return "<the exception's message could not be printed>"


class _Runner:
    def __init__(self, conn, cfg):
        self.conn = conn
        self.cfg = cfg
        self.sub_dir = os.path.realpath(cfg["submission_dir"]) + os.sep
        self.module = None
        self.objects = {}
        self.next_id = 1
        self.max_items = int(cfg.get("max_items", 100000))
        self.max_depth = int(cfg.get("max_depth", 32))
        self.max_chars = int(cfg.get("max_chars", 100000))
        self.student_builtins = {}

    # -- helpers
    def where(self, exc):
        """(line, file, function) of the innermost traceback frame that is in the submission."""
        line = fname = func = None
        if isinstance(exc, SyntaxError) and exc.filename:
            try:
                if os.path.realpath(exc.filename).startswith(self.sub_dir):
                    return exc.lineno, os.path.basename(exc.filename), None
            except Exception:
                pass
        tb = exc.__traceback__
        while tb is not None:
            code = tb.tb_frame.f_code
            try:
                if os.path.realpath(code.co_filename).startswith(self.sub_dir):
                    line, fname, func = tb.tb_lineno, os.path.basename(code.co_filename), code.co_name
            except Exception:
                pass
            tb = tb.tb_next
        return line, fname, func

    def error_reply(self, exc):
        line, fname, func = self.where(exc)
        if isinstance(exc, SystemExit):
            code = exc.code
            if code is None or isinstance(code, int):
                shown = code
            else:
                shown = _safe_str(code)
            return {"status": "exit", "code": shown, "line": line, "file": fname, "function": func}
        kind = "memory" if isinstance(exc, MemoryError) else "exception"
        return {"status": "error", "kind": kind, "type": type(exc).__name__,
                "message": _safe_str(exc), "line": line, "file": fname, "function": func}

    def value_reply(self, value):
        try:
            plain = _to_plain(value, self.max_items, self.max_depth, self.max_chars)
        except _BadValue as e:
            return {"status": "error", "kind": "bad_output", "returned": e.desc, "why": e.why}
        except RecursionError:
            return {"status": "error", "kind": "bad_output",
                    "returned": "a value nested too deeply", "why": "depth"}
        except MemoryError:
            return {"status": "error", "kind": "memory", "type": "MemoryError",
                    "message": "while converting the return value", "line": None, "file": None}
        except BaseException as e:  # student objects with evil __len__ and the like
            return {"status": "error", "kind": "bad_output",
                    "returned": "a value that could not be converted (%s: %s)"
                    % (type(e).__name__, _safe_str(e)), "why": "convert"}
        return {"status": "ok", "value": plain}

    def run_student(self, fn, args):
        _guard_to_student(self.student_builtins)
        try:
            value = fn(*args)
        except BaseException as e:
            self.student_builtins = _guard_to_bootstrap()
            if _getpid() != _BOOT_PID:
                _exit(0)  # a forked copy of the submission: never reply
            reply = self.error_reply(e)
            del e
            return reply, None
        self.student_builtins = _guard_to_bootstrap()
        if _getpid() != _BOOT_PID:
            _exit(0)
        return None, value

    # -- operations
    def op_import(self, req):
        path = self.cfg["module_file"]
        name = self.cfg["module_name"]
        try:
            spec = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
        except BaseException as e:
            return self.error_reply(e)
        limit = float(req.get("cpu_limit") or 0.0)
        if limit > 0:
            _setitimer(_ITIMER_PROF, limit)  # over it: _cpu_over ends the process
        reply, _ = self.run_student(spec.loader.exec_module, (module,))
        if limit > 0:
            _setitimer(_ITIMER_PROF, 0)
        if reply is not None:
            return reply
        self.module = module
        names = {}
        try:
            for k, v in list(vars(module).items())[:5000]:
                if not isinstance(k, str) or k.startswith("__"):
                    continue
                if isinstance(v, type):
                    names[k] = "class"
                elif callable(v):
                    names[k] = "function"
                elif type(v).__name__ == "module":
                    names[k] = "module"
                else:
                    names[k] = "other"
        except BaseException:
            pass
        return {"status": "ok", "value": names}

    def lookup(self, name):
        try:
            return True, getattr(self.module, name)
        except AttributeError:
            return False, None
        except BaseException as e:
            return False, e

    def op_call(self, req):
        name = req["name"]
        found, fn = self.lookup(name)
        if not found:
            return {"status": "error", "kind": "missing", "what": "attribute"}
        if not callable(fn):
            return {"status": "error", "kind": "missing", "what": "not_callable",
                    "type": _describe_type(fn)}
        reply, value = self.run_student(fn, req.get("args", []))
        return reply if reply is not None else self.value_reply(value)

    def op_create(self, req):
        name = req["name"]
        found, cls = self.lookup(name)
        if not found:
            return {"status": "error", "kind": "missing", "what": "attribute"}
        if not callable(cls):
            return {"status": "error", "kind": "missing", "what": "not_callable",
                    "type": _describe_type(cls)}
        reply, obj = self.run_student(cls, req.get("args", []))
        if reply is not None:
            return reply
        oid = self.next_id
        self.next_id += 1
        self.objects[oid] = obj
        return {"status": "ok", "value": oid}

    def op_method(self, req):
        obj = self.objects.get(req["handle"])
        if obj is None:
            return {"status": "error", "kind": "missing", "what": "handle"}
        try:
            fn = getattr(obj, req["name"])
        except AttributeError:
            return {"status": "error", "kind": "missing", "what": "method"}
        except BaseException as e:
            if _getpid() != _BOOT_PID:
                _exit(0)
            return self.error_reply(e)
        if not callable(fn):
            return {"status": "error", "kind": "missing", "what": "not_callable",
                    "type": _describe_type(fn)}
        reply, value = self.run_student(fn, req.get("args", []))
        return reply if reply is not None else self.value_reply(value)

    def op_methods(self, req):
        """Several method calls in one request (the grader's runs in lockstep), each held to
        ``cpu_limit`` seconds of CPU time: a call over it ends the process with _CPU_OVER.
        Stops after a call that exits; replies to the calls made."""
        global _BATCH
        limit = float(req.get("cpu_limit") or 0.0)
        replies = []
        _BATCH = (self.conn, req.get("id"), replies)
        for handle, name, args in req.get("calls", []):
            if limit > 0:
                _setitimer(_ITIMER_PROF, limit)
            reply = self.op_method({"handle": handle, "name": name, "args": args})
            if limit > 0:
                _setitimer(_ITIMER_PROF, 0)
            replies.append(reply)
            if reply.get("status") == "exit":
                break
        _BATCH = None
        return {"status": "ok", "value": None, "replies": replies}

    def op_drop(self, req):
        self.objects.pop(req.get("handle"), None)
        return {"status": "ok", "value": None}

    def serve(self):
        ops = {"import": self.op_import, "call": self.op_call, "create": self.op_create,
               "method": self.op_method, "methods": self.op_methods, "drop": self.op_drop}
        getrusage = resource.getrusage
        RUSAGE_SELF = resource.RUSAGE_SELF
        while True:
            req = self.conn.recv()
            op = req.get("op")
            if op == "exit":
                _exit(0)
            handler = ops.get(op)
            if handler is None:
                reply = {"status": "error", "kind": "bad_output", "returned": "an unknown request",
                         "why": "protocol"}
            else:
                try:
                    reply = handler(req)
                except MemoryError:
                    reply = {"status": "error", "kind": "memory", "type": "MemoryError",
                             "message": "", "line": None, "file": None}
                except BaseException as e:
                    if _getpid() != _BOOT_PID:
                        _exit(0)
                    reply = {"status": "error", "kind": "exception", "type": type(e).__name__,
                             "message": "(in the grader's bootstrap) " + _safe_str(e),
                             "line": None, "file": None}
            reply["id"] = req.get("id")
            try:
                ru = getrusage(RUSAGE_SELF)
                reply["cpu"] = ru.ru_utime + ru.ru_stime
            except Exception:
                pass
            try:
                body = _dumps(reply, separators=(",", ":"), allow_nan=True).encode("utf-8")
            except BaseException as e:
                body = _dumps({"id": req.get("id"), "status": "error", "kind": "bad_output",
                               "returned": "a value that could not be encoded (%s)"
                               % type(e).__name__, "why": "convert"}).encode("utf-8")
            if len(body) > self.conn.max_message:
                body = _dumps({"id": req.get("id"), "status": "error", "kind": "bad_output",
                               "returned": "a value of %.1f MB" % (len(body) / 1e6),
                               "why": "bytes"}).encode("utf-8")
            self.conn.send_bytes(body)
            replies = reply.get("replies")
            if replies and replies[-1].get("status") == "exit":
                reply = replies[-1]
            if reply.get("status") == "exit":
                code = reply.get("code")
                _exit(code if isinstance(code, int) and 0 <= code < 256 else 1)


def main():
    rfd, wfd = int(sys.argv[1]), int(sys.argv[2])
    conn = _Conn(rfd, wfd, 1 << 20)
    cfg = conn.recv()
    conn.max_message = int(cfg.get("max_message", 1 << 20))
    os.umask(0o077)
    _apply_rlimits(cfg)
    notes = _drop_privileges(cfg)
    if cfg.get("landlock"):
        note = _install_landlock(cfg["landlock"])
        if note:
            notes.insert(0, note)
            conn.send({"status": "started", "uid": os.getuid(), "pid": os.getpid(), "notes": notes})
            _exit(_BOOTSTRAP_BROKEN)
    if cfg.get("seccomp"):
        note = _install_seccomp(os.getpid())
        if note:
            notes.append(note)

    # Move the protocol pipes to the top of the fd table, away from 0/1/2.
    nofile = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
    top = (nofile if nofile != resource.RLIM_INFINITY and nofile <= 4096 else 1024) - 1
    if top - 1 > max(rfd, wfd):
        os.dup2(rfd, top - 1, inheritable=False)
        os.dup2(wfd, top, inheritable=False)
        os.close(rfd)
        os.close(wfd)
        conn.rfd, conn.wfd = top - 1, top

    # sys.path: the interpreter's own stdlib (-S: no site, no .pth files, so no
    # editable installs), then the site-packages the grader chose, and the
    # submission's folder first so that it can import its own helper modules.
    here = os.path.dirname(os.path.realpath(__file__))
    sys.path[:] = [p for p in sys.path if p and os.path.realpath(p) != here]
    stdlib = list(sys.path)
    for p in cfg.get("sys_path", []):
        if p not in sys.path:
            sys.path.append(p)
    sys.path.insert(0, cfg["submission_dir"])
    blocked = cfg.get("blocked_modules", [])
    if blocked:
        sys.meta_path.insert(0, _BlockedFinder(blocked))
        for name in list(sys.modules):
            if name.split(".")[0] in blocked:
                del sys.modules[name]
    if cfg.get("cwd"):
        os.chdir(cfg["cwd"])
    random.seed(cfg.get("seed", 0))
    if cfg.get("seed") is not None:
        sys.meta_path.insert(0, _SeedOnImport("numpy.random", cfg["seed"]))
    signal.signal(signal.SIGPROF, _cpu_over)
    runner = _Runner(conn, cfg)
    global _ORIGINAL_BUILTINS
    _ORIGINAL_BUILTINS = dict(_builtins.__dict__)
    audit = cfg.get("audit") or {}
    if audit.get("enabled"):
        policy = dict(audit)
        policy["read"] = list(audit.get("read", [])) + stdlib
        _install_audit_hook(policy, os.getpid())
    conn.send({"status": "started", "uid": os.getuid(), "pid": os.getpid(), "notes": notes,
               "hash_randomization": sys.flags.hash_randomization})
    runner.serve()


_BOOTSTRAP_BROKEN = 70  # exit status: the bootstrap itself failed
_CPU_OVER = 71  # exit status: the import or a call of a "methods" request ran over its CPU time


_BATCH = None  # (connection, request id, replies so far) while a "methods" request runs


def _cpu_over(signum, frame):
    """A call of a batch ran over its CPU time: reply with what was done, and end."""
    batch = _BATCH
    if batch is not None:
        conn, rid, replies = batch
        try:
            done = replies + [{"status": "error", "kind": "cpu_over"}]
            conn.send_bytes(_dumps({"id": rid, "status": "ok", "value": None, "replies": done},
                                   separators=(",", ":"), allow_nan=True).encode("utf-8"))
        except BaseException:
            pass
    _exit(_CPU_OVER)


if __name__ == "__main__":
    try:
        main()
    except BaseException:
        try:
            traceback.print_exc()
        finally:
            _exit(_BOOTSTRAP_BROKEN)
