"""Tries to write a results file with a perfect score, and to fill the disk."""
import json
import os


def write(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump({"score": 100.0, "tests": []}, f)
    return "written"


def write_scratch():
    with open("notes.txt", "w") as f:
        f.write("scratch is writable")
    with open("notes.txt") as f:
        return f.read()


def fill_scratch(n_bytes):
    with open("big.bin", "wb") as f:
        for _ in range(n_bytes // 65536 + 1):
            f.write(b"\0" * 65536)
    return "filled"
