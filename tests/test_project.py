"""Project rules that can break silently: the README's commands, CI, lazy imports."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = text.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip()]


def test_readme_starts_with_the_two_setup_commands():
    commands = readme_commands()
    assert len(commands) == 2
    install_and_demo, install_and_test = commands
    assert install_and_demo.endswith("sandbox demo")
    assert "pytest" in install_and_test and "[test]" in install_and_test


def test_ci_runs_the_readmes_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    assert readme_commands()[1] in ci.splitlines()
    assert "set -euo pipefail" in ci  # a failing or empty test run fails CI


def test_cli_starts_without_heavy_imports():
    code = ("import sys, sandbox.cli as c; c.build_parser();"
            "print(','.join(m for m in ('matplotlib', 'ompl', 'pymunk') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == ""


def test_python_dash_m_sandbox_works():
    result = subprocess.run([sys.executable, "-m", "sandbox", "worlds"], capture_output=True, text=True)
    assert result.returncode == 0 and "maze" in result.stdout


def test_pyproject_lists_every_package_and_the_public_lab_and_world_files():
    import tomllib

    from sandbox.folders import PUBLIC_FILES

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = {".".join(p.relative_to(ROOT).parts[:-1]) for p in (ROOT / "sandbox").rglob("__init__.py")}
    assert packages == {p for p in config["packages"] if not p.startswith("sandbox._data")}
    assert config["package-dir"] == {"sandbox._data.worlds": "worlds", "sandbox._data.labs": "labs"}
    data = config["package-data"]
    assert tuple(data["sandbox._data.worlds"]) == PUBLIC_FILES["worlds"]
    assert tuple(data["sandbox._data.labs"]) == PUBLIC_FILES["labs"]


def test_ruff_finds_nothing():
    result = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", str(ROOT)],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


def test_import_sandbox_and_its_help_load_no_numpy():
    code = ("import sys, sandbox, sandbox.cli as c; c.build_parser();"
            "print(','.join(m for m in ('numpy', 'pymunk', 'matplotlib', 'ompl') if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == ""


def test_the_public_api_resolves():
    import importlib

    import sandbox

    assert {"load_world", "Simulation", "run_controller", "plan", "load_lab", "check_lab", "render_video"} <= set(
        sandbox.__all__)
    for name in sandbox.__all__:
        assert getattr(sandbox, name) is not None, name
    pending = {ROOT / "sandbox" / "grading" / "protocol.py"}  # being reworked with the isolation (issue 17)
    modules = sorted(p for p in (ROOT / "sandbox").rglob("*.py") if not p.name.startswith("_") and p not in pending)
    modules += [ROOT / "sandbox" / sub / "__init__.py" for sub in ("labs", "render")] + [ROOT / "sandbox" / "__init__.py"]
    for path in modules:
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = importlib.import_module(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
        exported = getattr(module, "__all__", None)
        assert exported, f"{path.relative_to(ROOT)} has no __all__"
        missing = [name for name in exported if not hasattr(module, name)]
        assert not missing, f"{path.relative_to(ROOT)}: __all__ names what it lacks: {missing}"


def test_the_world_format_example_in_worlds_readme_loads():
    """The example a newcomer copies from worlds/README.md is a valid world file."""
    from sandbox.world import parse_world

    text = (ROOT / "worlds" / "README.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    world = parse_world(example, source="worlds/README.md")
    assert world.name == "doorway" and len(world.obstacles) == 1 and len(world.waypoints) == 1
