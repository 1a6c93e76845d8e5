"""Where the built-in worlds and labs are: the checkout's ``worlds/`` and ``labs/``, or their copy
inside an installed package.

The repository's top-level ``worlds/`` and ``labs/`` are the source: people read and edit them
there, and a checkout (an editable install, the Gradescope bundle, ``PYTHONPATH``) uses them as
they are. Building a wheel copies them into the package as ``sandbox/_data/worlds`` and
``sandbox/_data/labs`` (``[tool.setuptools.package-dir]`` in pyproject.toml), leaving out every
``solution.py``: an installed package finds them with :mod:`importlib.resources`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["LABS_DIR", "PUBLIC_FILES", "WORLDS_DIR", "data_folder", "installed", "public_files"]

#: What a wheel (and the Gradescope bundle) carries of each folder: glob patterns, the same as
#: ``[tool.setuptools.package-data]`` in pyproject.toml (tests/test_project.py checks). No solution.py.
PUBLIC_FILES = {
    "worlds": ("*.toml", "*.yaml", "*.pgm", "README.md"),
    "labs": ("README.md", "*/lab.toml", "*/README.md", "*/template.py", "*/notebook.ipynb", "*/courses/*.toml"),
}


def installed() -> bool:
    """True when this package carries its own copy of the worlds and labs (a wheel install)."""
    return (resources.files(__package__) / "_data").is_dir()


def data_folder(name: str) -> Path:
    """``worlds`` or ``labs``: the package's copy when it has one, else the checkout's folder."""
    if installed():
        return Path(str(resources.files(__package__) / "_data" / name))
    return Path(__file__).resolve().parent.parent / name


WORLDS_DIR = data_folder("worlds")
LABS_DIR = data_folder("labs")


def public_files(name: str) -> list[str]:
    """The files of ``worlds`` or ``labs`` an installed package carries (paths relative to the folder, sorted)."""
    folder = data_folder(name)
    found = {p.relative_to(folder).as_posix() for pattern in PUBLIC_FILES[name] for p in folder.glob(pattern)
             if p.is_file()}
    return sorted(found)
