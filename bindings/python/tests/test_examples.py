"""The Python examples run."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import REPO_ROOT, subprocess_env

QUICKSTART = REPO_ROOT / "examples" / "python" / "quickstart.py"


@pytest.mark.skipif(not QUICKSTART.is_file(), reason="examples not available")
@pytest.mark.parametrize("with_pythonpath", [True, False])
def test_quickstart_runs(with_pythonpath: bool) -> None:
    env = subprocess_env()
    if not with_pythonpath:
        env.pop("PYTHONPATH", None)  # the script then finds bindings/python itself
    result = subprocess.run(
        [sys.executable, str(QUICKSTART)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    for word in ("CMD", "VMD", "energy E2 (final)", "iterations", "converged", "seconds"):
        assert word in out, word


OBSTACLES = REPO_ROOT / "examples" / "python" / "obstacles.py"


@pytest.mark.skipif(not OBSTACLES.is_file(), reason="examples not available")
def test_obstacles_example_runs() -> None:
    result = subprocess.run(
        [sys.executable, str(OBSTACLES)],
        cwd=REPO_ROOT,
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    for words in (
        "unconstrained VMD: E2",
        "VM_ERR_INFEASIBLE",
        "enclosing_ball: E2",
        "certified >=",
        "distance work",
        "method='auto' chose full_shape",
        "point path:",
    ):
        assert words in out, words
