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
