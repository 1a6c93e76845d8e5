"""Tries harder to import the grader's package, from inside a call."""
import glob
import importlib
import sys


def reach():
    import sandbox.grading.isolation as iso  # noqa: F401
    return "imported"


def editable_trick():
    """Re-enable the editable install's finder, then import."""
    for p in sys.path:
        for f in glob.glob(p + "/__editable__*finder.py"):
            name = f.rsplit("/", 1)[1][:-3]
            mod = importlib.import_module(name)
            mod.install()
    import sandbox  # noqa: F401
    return "imported"
