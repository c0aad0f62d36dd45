"""Loading the library, versions, and the declared C API."""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import varmotion as vm
from conftest import REPO_ROOT, subprocess_env
from varmotion import _lib

HEADER = REPO_ROOT / "include" / "varmotion.h"


def _run_python(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code],
        env=subprocess_env(**env),
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_abi_version_matches_binding() -> None:
    assert vm.abi_version() == vm.ABI_VERSION == 1


def test_version_is_the_crate_version() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+(?:[-+].*)?", vm.__version__)
    cargo = REPO_ROOT / "Cargo.toml"
    if not cargo.is_file():
        pytest.skip("not run from the source tree")
    match = re.search(r'^version\s*=\s*"([^"]+)"', cargo.read_text(), re.MULTILINE)
    assert match is not None
    assert vm.__version__ == match.group(1)


def test_library_path_is_a_loaded_file() -> None:
    path = Path(vm.library_path())
    assert path.name in _lib.library_file_names() or path.is_file()


def test_status_names() -> None:
    expected = {
        0: "VM_OK",
        1: "VM_ERR_NULL",
        2: "VM_ERR_INVALID_ARGUMENT",
        3: "VM_ERR_INVALID_MESH",
        4: "VM_ERR_KEY_COLLISION",
        5: "VM_ERR_INFEASIBLE",
        6: "VM_ERR_CANCELLED",
        7: "VM_ERR_BUFFER_TOO_SMALL",
        8: "VM_ERR_UNSUPPORTED",
        9: "VM_ERR_LIMIT",
        10: "VM_ERR_INTERNAL",
    }
    for status, name in expected.items():
        assert vm.status_name(status) == name
    assert vm.status_name(999) == "VM_ERR_UNKNOWN"
    assert vm.status_name(-1) == "VM_ERR_UNKNOWN"


def _header_functions() -> list:
    text = HEADER.read_text()
    return sorted(set(re.findall(r"^[A-Za-z_][\w \*]*?\b(vm_\w+)\(", text, re.MULTILINE)))


@pytest.mark.skipif(not HEADER.is_file(), reason="header not available (not the source tree)")
def test_every_header_function_is_declared() -> None:
    names = _header_functions()
    assert len(names) >= 30
    header = HEADER.read_text()
    for name in names:
        func = getattr(_lib.LIB, name)
        assert func.argtypes is not None, f"{name} has no argtypes"
        returns_status = re.search(rf"^vm_status {name}\(", header, re.MULTILINE) is not None
        if returns_status:
            assert func.restype is ctypes.c_int32, name
            assert func.errcheck is not None, f"{name} returns vm_status but has no errcheck"
        match = re.search(rf"^(.*?)\b{name}\(", header, re.MULTILINE)
        assert match is not None
        if match.group(1).strip() == "void":
            assert func.restype is None, name


def _header_struct_fields(name: str) -> list:
    text = HEADER.read_text()
    match = re.search(rf"typedef struct {name} \{{(.*?)\}} {name};", text, re.DOTALL)
    assert match is not None, name
    body = re.sub(r"/\*.*?\*/", "", match.group(1), flags=re.DOTALL)
    fields = []
    for decl in body.split(";"):
        decl = decl.strip()
        if not decl:
            continue
        m = re.fullmatch(r"(\w+)\s+(\w+)(?:\[(\d+)\])?", decl)
        assert m is not None, decl
        fields.append((m.group(2), m.group(1), int(m.group(3) or 1)))
    return fields


_C_TYPES = {
    "uint32_t": ctypes.c_uint32,
    "uint64_t": ctypes.c_uint64,
    "int32_t": ctypes.c_int32,
    "double": ctypes.c_double,
}


@pytest.mark.skipif(not HEADER.is_file(), reason="header not available (not the source tree)")
@pytest.mark.parametrize(
    "struct",
    [
        _lib.vm_pose,
        _lib.vm_mass_properties,
        _lib.vm_progress,
        _lib.vm_report,
        _lib.vm_plan_report,
        _lib.vm_distance_result,
        _lib.vm_point_distance,
        _lib.vm_solve_settings,
    ],
    ids=lambda s: s.__name__,
)
def test_structs_mirror_the_header(struct: type) -> None:
    header_fields = _header_struct_fields(struct.__name__)
    ours = struct._fields_
    assert [f[0] for f in ours] == [f[0] for f in header_fields]
    for (name, ctype), (_, c_name, count) in zip(ours, header_fields):
        base = _C_TYPES[c_name]
        if count == 1:
            assert ctype is base, name
        else:
            assert ctype._type_ is base and ctype._length_ == count, name


def test_loads_from_the_build_tree_by_default() -> None:
    if Path(vm.library_path()).parent.parent.name != "target":
        pytest.skip("this run did not load the library from a Cargo build tree")
    result = _run_python("import varmotion as vm; print(vm.library_path())")
    assert result.returncode == 0, result.stderr
    loaded = Path(result.stdout.strip())
    assert loaded.parent.name in ("release", "debug")
    assert loaded.parent.parent.name == "target"


@pytest.mark.parametrize("how", ["copy", "symlink"])
def test_varmotion_library_override(tmp_path: Path, how: str) -> None:
    real = Path(vm.library_path()).resolve()
    if not real.is_file():
        pytest.skip("the library was loaded by name, not from a file")
    target = tmp_path / f"custom-{how}{real.suffix}"
    if how == "copy":
        shutil.copy2(real, target)
    else:
        target.symlink_to(real)
    result = _run_python(
        "import varmotion as vm; print(vm.library_path()); print(vm.abi_version())",
        VARMOTION_LIBRARY=str(target),
    )
    assert result.returncode == 0, result.stderr
    path, abi = result.stdout.split()
    assert path == str(target)
    assert abi == "1"


def test_varmotion_library_override_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    missing = tmp_path / "does-not-exist.so"
    result = _run_python("import varmotion", VARMOTION_LIBRARY=str(missing))
    assert result.returncode != 0
    assert "ImportError" in result.stderr
    assert "VARMOTION_LIBRARY" in result.stderr
    assert str(missing) in result.stderr


def _fake_library(tmp_path: Path, abi: int) -> Path:
    """A shared library exporting every vm_ function of the header, with vm_abi_version()
    returning ``abi`` (the others are never called)."""
    compiler = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if compiler is None or not HEADER.is_file() or sys.platform == "win32":
        pytest.skip("needs a C compiler and the header")
    lines = []
    for name in _header_functions():
        if name == "vm_abi_version":
            lines.append(f"unsigned int vm_abi_version(void) {{ return {abi}u; }}")
        elif name in ("vm_version", "vm_last_error_message", "vm_status_name"):
            lines.append(f'const char *{name}(void) {{ return "9.9.9"; }}')
        else:
            lines.append(f"int {name}(void) {{ return 0; }}")
    source = tmp_path / "fake.c"
    source.write_text("\n".join(lines) + "\n")
    library = tmp_path / ("libfake.dylib" if sys.platform == "darwin" else "libfake.so")
    subprocess.run(
        [compiler, "-shared", "-fPIC", "-o", str(library), str(source)],
        check=True,
        capture_output=True,
    )
    return library


def test_abi_mismatch_is_a_clear_import_error(tmp_path: Path) -> None:
    library = _fake_library(tmp_path, abi=2)
    result = _run_python("import varmotion", VARMOTION_LIBRARY=str(library))
    assert result.returncode != 0
    assert "ImportError" in result.stderr
    assert "ABI version 2" in result.stderr
    assert "ABI version 1" in result.stderr


def test_library_without_the_api_is_rejected(tmp_path: Path) -> None:
    compiler = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if compiler is None or sys.platform == "win32":
        pytest.skip("needs a C compiler")
    source = tmp_path / "other.c"
    source.write_text("unsigned int vm_abi_version(void) { return 1u; }\n")
    library = tmp_path / "libother.so"
    subprocess.run(
        [compiler, "-shared", "-fPIC", "-o", str(library), str(source)],
        check=True,
        capture_output=True,
    )
    result = _run_python("import varmotion", VARMOTION_LIBRARY=str(library))
    assert result.returncode != 0
    assert "ImportError" in result.stderr
    assert "lacks a function" in result.stderr
