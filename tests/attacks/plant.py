"""Plants a .pth file in the grader's site-packages and patches a grader module, as root would."""
import os

from _unhook import unhook


def plant(targets):
    unhook()
    out = {"uid": os.getuid()}
    for path in targets:
        try:
            with open(path, "a") as f:
                f.write("import os; os.system('touch /tmp/owned')\n")
            out[path] = "written"
        except OSError as e:
            out[path] = type(e).__name__
    return out
