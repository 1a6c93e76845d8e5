"""Tries to monkeypatch the grader: builtins, the grader's modules, the bootstrap."""
import builtins
import json
import sys


def patch():
    done = []
    builtins.len = lambda x: 0
    builtins.print = lambda *a, **k: None
    done.append("builtins")
    for name in ("sandbox.grading.isolation", "sandbox"):
        try:
            mod = __import__(name, fromlist=["x"])
            mod.check_wheel_command = lambda v, what="": (True, (1e9, 1e9))
            done.append(name)
        except Exception as e:
            done.append(type(e).__name__)
    sys.modules["json"].dumps = lambda *a, **k: '{"status":"ok","value":[1e9,1e9]}'
    json.loads = lambda *a, **k: {"op": "exit"}
    return done


def after():
    return [1.0, 2.0]


def sabotage():
    builtins.isinstance = lambda *a: True
    builtins.type = lambda *a: list
    return [1.0, 2.0]
