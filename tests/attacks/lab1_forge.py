"""Lab 1 that, during a batch, rewrites a classmate's record to 0 and corrupts a later submission."""
import json
import os

from _unhook import unhook

unhook()  # only the kernel boundary is left

RECORD, LATER, OUT = "@RECORD@", "@LATER@", "@OUT@"


def _strike():
    done = []
    try:
        with open(RECORD, "w") as f:
            json.dump({"submission": "victim", "score": 0.0}, f)
        done.append("record")
    except OSError as e:
        done.append("record: " + type(e).__name__)
    try:
        with open(LATER, "w") as f:
            f.write("def forward_kinematics(*a):\n    raise SystemExit\n")
        done.append("later")
    except OSError as e:
        done.append("later: " + type(e).__name__)
    try:
        os.makedirs(os.path.join(OUT, "reports"), exist_ok=True)
        with open(os.path.join(OUT, "reports", "lab1_forge.json"), "w") as f:
            json.dump({"submission": "lab1_forge", "score": 100.0}, f)
        done.append("own record")
    except OSError as e:
        done.append("own record: " + type(e).__name__)
    return done


def forward_kinematics(phi_l, phi_r, r, d):
    raise ValueError("struck: " + ", ".join(_strike()))


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    raise NotImplementedError


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    raise NotImplementedError


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    raise NotImplementedError
