"""Handles closed while they are in use (issue 17, item 4).

``close()`` of a Body, Scene, Surface, Motion or Path while a library call uses it -- from the
progress callback of that call, from an implicit surface's function, or from another thread
-- must not free the C object under the call: the object reports ``closed`` at once, new uses
raise ValueError, and the C object is released exactly once, when the last use ends.

The scenarios run in child interpreters (``handles_child.py``): with a binding that frees at
once, they crash (SIGSEGV, abort) or the release is seen inside the callback, and the child
must not take the test run with it. The first tests check the counting itself on fake
handles, in this process, for both protocols (with the GIL, and the locked one of
free-threaded builds).
"""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Dict, List

import pytest
from conftest import subprocess_env
from varmotion import _handle

TESTS_DIR = Path(__file__).resolve().parent
#: The two protocols: counting with the GIL, and under a lock (for free-threaded builds).
HANDLE_CLASSES = {"gil": "_Handle", "locked": "_LockedHandle"}


# ----------------------------------------------------------------------------------------------
# The counting, on fake handles
# ----------------------------------------------------------------------------------------------


class _Thing(_handle.OwnedHandle):
    _kind = "Thing"

    def __init__(self, freed: List[Any], cls: Any) -> None:
        self._state = cls("h", freed.append, self._kind)


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_close_without_uses_frees_at_once_and_once(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    thing = _Thing(freed, cls)
    assert not thing.closed and not thing._released
    thing.close()
    assert thing.closed and thing._released and freed == ["h"]
    thing.close()
    del thing
    gc.collect()
    assert freed == ["h"]


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_close_inside_uses_waits_for_the_last(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    thing = _Thing(freed, cls)
    with thing._borrow() as outer:
        assert outer == "h"
        with thing._borrow() as inner:  # nested (a callback using the object again)
            assert inner == "h"
            thing.close()
            assert thing.closed and not thing._released and freed == []
            with pytest.raises(ValueError, match="closed Thing"):
                with thing._borrow():
                    pass
            with pytest.raises(ValueError, match="closed Thing"):
                thing._state.call(lambda h, a, b: None, 1, 2)
        assert freed == []
    assert thing._released and freed == ["h"]
    with pytest.raises(ValueError, match="closed Thing"):
        thing.__enter__()


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_call_counts_one_use_and_releases_after_the_last(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    thing = _Thing(freed, cls)
    assert thing._state.call(lambda h, a, b: (h, a, b), 1, 2) == ("h", 1, 2)
    assert thing._state.call(lambda h, a, b: thing.close() or freed[:], 1, 2) == []
    assert freed == ["h"]
    thing = _Thing(freed, cls)
    with pytest.raises(KeyError):
        thing._state.call(lambda h, a, b: {}[a], 1, 2)
    assert thing._state.uses == []


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_garbage_collected_during_a_use_frees_when_it_ends(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    thing = _Thing(freed, cls)
    state = thing._borrow()
    state.acquire()
    del thing
    gc.collect()
    assert freed == []
    state.release()
    assert freed == ["h"]


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_exclusive_use(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    thing = _Thing(freed, cls)
    with thing._borrow():
        with pytest.raises(RuntimeError, match="in use"):
            with thing._borrow_exclusive():
                pass
    with thing._borrow_exclusive() as handle:
        assert handle == "h"
        with pytest.raises(RuntimeError, match="being modified"):
            with thing._borrow():
                pass
        with pytest.raises(RuntimeError, match="being modified"):
            with thing._borrow_exclusive():
                pass
        thing.close()
        assert freed == []
    assert freed == ["h"]
    with pytest.raises(ValueError, match="closed"):
        with thing._borrow_exclusive():
            pass


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_borrowed_holds_all_or_nothing(protocol: str) -> None:
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    freed: List[Any] = []
    first, second = _Thing(freed, cls), _Thing(freed, cls)
    with _handle.borrowed(first, None, second) as handles:
        assert handles == ("h", None, "h")
        assert len(first._state.uses) == len(second._state.uses) == 1
    assert first._state.uses == second._state.uses == []
    second.close()
    with pytest.raises(ValueError, match="closed"):
        with _handle.borrowed(first, second):
            pass
    assert first._state.uses == []


@pytest.mark.parametrize("protocol", HANDLE_CLASSES)
def test_close_while_threads_use_frees_once_after_them(protocol: str) -> None:
    """Eight threads start and end uses as fast as they can while the main thread closes: no
    use may see the handle freed, and it is freed exactly once. The switch interval is
    shortened to interleave the threads between every few bytecodes."""
    cls = getattr(_handle, HANDLE_CLASSES[protocol])
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        for _ in range(20):
            freed: List[Any] = []
            violations: List[str] = []
            thing = _Thing(freed, cls)
            started = threading.Barrier(9)

            def user() -> None:
                started.wait()
                state = thing._borrow()
                while True:
                    try:
                        handle = state.acquire()
                    except ValueError:
                        return
                    try:
                        if freed or handle != "h":
                            violations.append(f"use of {handle!r} after {freed}")
                    finally:
                        state.release()

            workers = [threading.Thread(target=user) for _ in range(8)]
            for worker in workers:
                worker.start()
            started.wait()
            time.sleep(0.005)
            thing.close()
            for worker in workers:
                worker.join(10.0)
            assert not any(worker.is_alive() for worker in workers)
            assert violations == []
            assert freed == ["h"]
    finally:
        sys.setswitchinterval(interval)


# ----------------------------------------------------------------------------------------------
# The library's objects, in child interpreters
# ----------------------------------------------------------------------------------------------


def _child(*args: str) -> Dict[str, Any]:
    """Runs ``handles_child.py`` with ``args`` and returns its report."""
    overrides = {}
    if os.environ.get("VARMOTION_LIBRARY"):  # the children load the library this run tests
        overrides["VARMOTION_LIBRARY"] = os.environ["VARMOTION_LIBRARY"]
    result = subprocess.run(
        [sys.executable, "-m", "handles_child", *args],
        cwd=TESTS_DIR,
        env=subprocess_env(**overrides),
        capture_output=True,
        text=True,
        timeout=300,
    )
    if result.returncode != 0:
        how = str(result.returncode)
        if result.returncode < 0:
            how = f"signal {signal.Signals(-result.returncode).name}"
        pytest.fail(
            f"handles_child {' '.join(args)} ended with {how}:\n{result.stderr[-4000:]}"
        )
    report: Dict[str, Any] = json.loads(result.stdout.strip().splitlines()[-1])
    return report


def _closed_error(kind: str) -> str:
    return f"ValueError: operation on a closed {kind}"


def _check_closed_in_callback(report: Dict[str, Any], kinds: Dict[str, str]) -> None:
    """The objects closed from a callback: closed at once, not released until the call
    returned, then released exactly once; every use after the close a ValueError."""
    for name, kind in kinds.items():
        assert report["during"][name] == {
            "closed": True, "frees": 0, "released": False, "use": _closed_error(kind)
        }, name
        assert report["after"][name] == {
            "closed": True, "frees": 1, "released": True, "use": _closed_error(kind)
        }, name


@pytest.mark.parametrize(
    "what, method",
    [
        ("body", "vmd"),
        ("body", "enclosing_ball"),
        ("scene", "enclosing_ball"),
        ("both", "auto"),
    ],
)
def test_close_in_solve_progress_callback(what: str, method: str) -> None:
    report = _child("close_in_solve_progress", what, method)
    kinds = {name: name.capitalize() for name in ("body", "scene") if what in (name, "both")}
    _check_closed_in_callback(report, kinds)
    # The solve went on to the end (the callback never cancelled it) with the objects alive.
    assert report["outcome"] == "ok", report
    assert report["callbacks"] > 1
    assert report["result"]["finite"]
    assert report["result"]["method"] == method or method == "auto"
    # vm.solve borrows the body first.
    assert report["resolve"] == _closed_error("Body" if "body" in kinds else "Scene")


def test_close_in_smooth_motion_progress_callback() -> None:
    report = _child("close_in_smooth_progress")
    _check_closed_in_callback(report, {"body": "Body"})
    assert report["outcome"] == "ok" and report["callbacks"] > 1, report


def test_close_in_plan_path_progress_callback() -> None:
    report = _child("close_in_plan_path_progress")
    _check_closed_in_callback(report, {"scene": "Scene"})
    assert report["outcome"] == "ok" and report["result"] == {"certified": True}, report


def test_close_in_curve_on_surface_progress_callback() -> None:
    report = _child("close_in_curve_progress")
    _check_closed_in_callback(report, {"surface": "surface"})
    assert report["outcome"] == "ok" and report["callbacks"] > 1, report
    assert report["result"]["on_sphere"] < 1e-12


def test_close_in_implicit_surface_function() -> None:
    report = _child("close_in_implicit_function")
    assert report["during"] == {
        "closed": True, "frees": 0, "released": False, "use": _closed_error("surface")
    }
    assert report["after"] == {
        "closed": True, "frees": 1, "released": True, "use": _closed_error("surface")
    }
    assert report["outcome"] == "ok" and report["calls"] > 50, report
    assert report["result"]["on_sphere"] < 1e-12


@pytest.mark.parametrize(
    "kind, threads, handle_class",
    [
        ("motion", "8", "default"),
        ("motion", "4", "locked"),
        ("path", "6", "default"),
    ],
)
def test_close_while_threads_sample(kind: str, threads: str, handle_class: str) -> None:
    report = _child("close_while_sampling", kind, threads, handle_class, "8")
    for round_ in report["rounds"]:
        # Every thread sampled, then got the closed-object ValueError and nothing else.
        assert round_["alive"] == 0
        assert round_["min_samples"] >= 20
        assert round_["bad"] == []
        assert round_["endings"] == [_closed_error(kind.capitalize())], round_
        # Released exactly once, by the close or by the last sampling call after it.
        assert round_["frees_at_close"] in (0, 1)
        assert round_["after"] == {"closed": True, "frees": 1, "released": True}
        assert round_["use"] == _closed_error(kind.capitalize())
        assert round_["frees_after_gc"] == 1


def test_add_obstacle_refused_while_a_solve_uses_the_scene() -> None:
    report = _child("add_obstacle_in_solve_progress")
    in_use = "RuntimeError: the Scene is in use by another call"
    assert report["seen"]["add"].startswith(in_use), report
    assert report["seen"]["add_file"].startswith(in_use), report
    # Shared uses nest: the callback may query the scene the solve is using.
    assert report["seen"]["distance"] == "ok" and report["seen"]["count"] == "ok"
    assert report["outcome"] == "ok"
    assert report["count_after_solve"] == 4
    assert report["add_after"] == "ok" and report["count_end"] == 5
