"""Test setup: import the package from this source tree (bindings/python) and share fixtures.

The library itself is found by the package's own loader (VARMOTION_LIBRARY, then the Cargo
build tree above the package, then the system): build it first with
``cargo build --release`` at the repository root.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Dict, Iterator

import numpy as np
import pytest

PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # bindings/python
REPO_ROOT = PACKAGE_ROOT.parents[1]
# Test this source tree, even when another copy of the package is installed.
while str(PACKAGE_ROOT) in sys.path:
    sys.path.remove(str(PACKAGE_ROOT))
sys.path.insert(0, str(PACKAGE_ROOT))

import varmotion as vm  # noqa: E402
from helpers import big_rotation_keys, box_mesh, l_point_cloud, l_prism_mesh  # noqa: E402


def subprocess_env(**overrides: str) -> Dict[str, str]:
    """The environment for a child Python that imports the package from this source tree."""
    env = dict(os.environ)
    env.pop("VARMOTION_LIBRARY", None)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    env.update(overrides)
    return env


@pytest.fixture
def box_body() -> Iterator[vm.Body]:
    """A 2 x 4 x 6 box (half-extents 1, 2, 3) centred at the origin."""
    with vm.Body.from_mesh(*box_mesh(1.0, 2.0, 3.0)) as body:
        yield body


@pytest.fixture
def l_body() -> Iterator[vm.Body]:
    """The L-shaped prism mesh (barycenter away from the origin, three distinct moments)."""
    with vm.Body.from_mesh(*l_prism_mesh()) as body:
        yield body


@pytest.fixture
def l_cloud_body() -> Iterator[vm.Body]:
    """The L-shaped grid point cloud with unit weights."""
    with vm.Body.from_points(l_point_cloud()) as body:
        yield body


@pytest.fixture
def keys() -> tuple:
    """(quaternions (5, 4), translations (5, 3)): five key poses with big rotations."""
    return big_rotation_keys()


@pytest.fixture
def repo_root() -> Path:
    """The repository root (holding Cargo.toml, include/, examples/)."""
    return REPO_ROOT


def pytest_report_header(config: pytest.Config) -> str:
    return f"varmotion {vm.__version__} (ABI {vm.abi_version()}) from {vm.library_path()}"


np.set_printoptions(precision=12)
