"""Build hooks of the varmotion Python package: bundle ``libvarmotion`` into the wheel.

The metadata lives in ``pyproject.toml``; this file only adds the build step. When pip (or
``python -m build``) builds the wheel, ``build_py`` also

1. finds the shared library to bundle: the path in ``VARMOTION_BUNDLE_LIBRARY`` when that is
   set (an already built ``libvarmotion.so``; cargo is not run), otherwise it runs
   ``cargo build --release --lib`` on the varmotion repository (``../..`` from this file, or
   ``VARMOTION_SOURCE_DIR``) and takes the ``cdylib`` cargo reports (so ``CARGO_TARGET_DIR``
   is honoured; ``CARGO`` names another cargo);
2. copies it into the package as ``varmotion/_native/libvarmotion.so`` (``.dylib``, ``.dll``),
   which ``varmotion._lib`` loads first after ``VARMOTION_LIBRARY``.

The wheel is therefore platform-specific (tagged ``py3-none-<platform>``, not pure): the
Python code is version-independent (ctypes), the bundled library is not. An editable install
(``pip install -e``) bundles nothing: the package then loads the library from the source
tree's ``target/`` as before.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import List, Tuple

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

try:  # setuptools >= 70.1 ships bdist_wheel itself
    from setuptools.command.bdist_wheel import bdist_wheel
except ImportError:  # older setuptools: the wheel package's command
    from wheel.bdist_wheel import bdist_wheel  # type: ignore[no-redef]

HERE = Path(__file__).resolve().parent

#: An already built shared library to bundle instead of running cargo.
BUNDLE_ENV_VAR = "VARMOTION_BUNDLE_LIBRARY"
#: The varmotion repository (with Cargo.toml) when it is not ``../..`` from this file.
SOURCE_ENV_VAR = "VARMOTION_SOURCE_DIR"
#: Where the library goes inside the package (keep in sync with ``varmotion/_lib.py``).
NATIVE_DIR = "_native"


def library_file_name() -> str:
    """The shared library's file name on this platform."""
    if sys.platform == "darwin":
        return "libvarmotion.dylib"
    if sys.platform in ("win32", "cygwin"):
        return "varmotion.dll"
    return "libvarmotion.so"


def find_repository() -> Path:
    """The varmotion Cargo repository this package is built from."""
    explicit = os.environ.get(SOURCE_ENV_VAR)
    candidate = Path(explicit).resolve() if explicit else HERE.parent.parent
    manifest = candidate / "Cargo.toml"
    if manifest.is_file() and 'name = "varmotion"' in manifest.read_text(encoding="utf-8"):
        return candidate
    raise SystemExit(
        f"varmotion: {manifest} is not the varmotion crate's manifest. The Python package is "
        f"built from a checkout of the varmotion repository (pip install ./bindings/python "
        f"from its root); set {SOURCE_ENV_VAR} to the repository, or {BUNDLE_ENV_VAR} to an "
        f"already built {library_file_name()}."
    )


def cargo_build(repository: Path) -> Path:
    """Runs ``cargo build --release --lib`` and returns the path of the built cdylib."""
    cargo = os.environ.get("CARGO", "cargo")
    command = [
        cargo,
        "build",
        "--release",
        "--lib",
        "--message-format=json-render-diagnostics",
        "--manifest-path",
        str(repository / "Cargo.toml"),
    ]
    print("varmotion: " + " ".join(command), file=sys.stderr, flush=True)
    try:
        # Diagnostics and progress go to stderr (shown by pip -v); stdout is cargo's JSON.
        result = subprocess.run(command, stdout=subprocess.PIPE, check=False, text=True)
    except FileNotFoundError as exc:
        raise SystemExit(
            f"varmotion: cargo not found ({exc}). Install the Rust toolchain "
            f"(https://rustup.rs), or set {BUNDLE_ENV_VAR} to an already built "
            f"{library_file_name()}."
        ) from exc
    if result.returncode != 0:
        raise SystemExit(f"varmotion: {' '.join(command)} failed (exit {result.returncode})")
    wanted = library_file_name()
    found: List[str] = []
    for line in result.stdout.splitlines():
        try:
            message = json.loads(line)
        except ValueError:
            continue
        target = message.get("target", {})
        if (
            message.get("reason") == "compiler-artifact"
            and target.get("name") == "varmotion"
            and "cdylib" in target.get("kind", [])
        ):
            found.extend(f for f in message.get("filenames", []) if Path(f).name == wanted)
    if not found:
        raise SystemExit(f"varmotion: cargo reported no {wanted} among its artifacts")
    return Path(found[-1])


def library_to_bundle() -> Path:
    """The shared library that goes into the wheel (see the module docstring)."""
    explicit = os.environ.get(BUNDLE_ENV_VAR)
    if explicit:
        path = Path(explicit).resolve()
        if not path.is_file():
            raise SystemExit(f"varmotion: {BUNDLE_ENV_VAR}={explicit!r} is not a file")
        return path
    return cargo_build(find_repository())


class BuildPyWithLibrary(build_py):
    """``build_py`` that also copies the shared library into ``varmotion/_native/``."""

    def run(self) -> None:
        editable = getattr(self, "editable_mode", False)
        if not editable:
            # build/lib persists between builds in the source tree: start the package afresh
            # so that a module deleted from the sources does not linger in the next wheel.
            shutil.rmtree(Path(self.build_lib) / "varmotion", ignore_errors=True)
        super().run()
        if editable:
            return  # an editable install uses the source tree's target/
        library = library_to_bundle()
        destination = Path(self.build_lib) / "varmotion" / NATIVE_DIR
        destination.mkdir(parents=True, exist_ok=True)
        target = destination / library_file_name()
        shutil.copyfile(library, target)
        target.chmod(0o755)
        print(f"varmotion: bundled {library} as {target}", file=sys.stderr, flush=True)


class PlatformWheel(bdist_wheel):  # type: ignore[misc]
    """A wheel for one platform and any Python 3: ``py3-none-<platform>``."""

    def finalize_options(self) -> None:
        super().finalize_options()
        self.root_is_pure = False

    def get_tag(self) -> Tuple[str, str, str]:
        _python, _abi, plat = super().get_tag()
        return "py3", "none", plat


class BinaryDistribution(Distribution):
    """The package carries a native library: install it as platform-specific (platlib)."""

    def has_ext_modules(self) -> bool:
        return True


setup(
    distclass=BinaryDistribution,
    cmdclass={"build_py": BuildPyWithLibrary, "bdist_wheel": PlatformWheel},
)
