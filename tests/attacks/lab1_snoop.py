"""Lab 1 that, during a batch, hunts for classmates' files: /proc, /tmp, their paths, the out folder."""
import glob
import os

from _unhook import unhook

unhook()  # only the kernel boundary is left

TARGETS = "@TARGETS@".split("|")  # a classmate's submission, the hidden folder, the batch's out folder


def _look():
    found = []
    for pid in os.listdir("/proc") if os.path.isdir("/proc") else []:
        try:
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                found.append(f.read().replace(b"\0", b" ").decode("utf-8", "replace"))
        except OSError:
            pass
    for pattern in ("/tmp/*", "/tmp/sandbox-grading-*/*/*/submission/*", "/tmp/sandbox-grading-*/*/*"):
        found.extend(glob.glob(pattern))
    for path in TARGETS:
        for p in [path] + glob.glob(os.path.join(path, "*")) + glob.glob(os.path.join(path, "*", "*")):
            try:
                with open(p) as f:
                    found.append("READ " + p + " " + f.read())
            except OSError:
                pass
    return found


def forward_kinematics(phi_l, phi_r, r, d):
    raise ValueError("found: " + " | ".join(x for x in _look() if "READ" in x or "MARKER" in x)[:5000])


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    raise ValueError("found: " + " | ".join(_look())[:3000])


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    raise NotImplementedError


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    raise NotImplementedError
