"""The scenarios of ``test_handles.py``, each run in a child interpreter so that a
use-after-free crashes the child, not the test run.

``python -m handles_child NAME [ARG ...]`` (from this directory, with the package on
``PYTHONPATH``) runs one scenario and prints one JSON object: what it observed. The parent
asserts on it. Nothing here asserts: a scenario reports, so that an unexpected outcome shows
up in the parent's failure message.
"""

from __future__ import annotations

import gc
import json
import sys
import threading
import time
from typing import Any, Callable, Dict, List, Optional

import numpy as np
import varmotion as vm
from helpers import axis_angle, big_rotation_keys, box_mesh
from varmotion import _handle


class FreeSpy:
    """Counts the releases of one object's C handle (wraps its free function)."""

    def __init__(self, obj: Any) -> None:
        self.calls = 0
        self.real = obj._free
        obj._free = self

    def __call__(self, handle: Any) -> None:
        self.calls += 1
        self.real(handle)


#: The pillars of test_obstacles.py: (center, half-extents) of four boxes in a row along x.
PILLARS = [((-1.5 + k, 0.1 * (k % 2), 0.0), (0.2, 0.2, 1.5)) for k in range(4)]
PATH_KEYS = np.array([[-3.0, -0.1, 0.0], [0.0, 0.0, 0.2], [3.0, 0.1, 0.0]])


def pillar_scene() -> vm.Scene:
    scene = vm.Scene()
    for center, half in PILLARS:
        scene.add_obstacle(*box_mesh(*half, center=center))
    return scene


def pillar_body() -> vm.Body:
    return vm.Body.from_mesh(*box_mesh(0.35, 0.15, 0.1))


def pillar_keys() -> Any:
    q = np.array(
        [
            axis_angle([0, 0, 1], 0.0),
            axis_angle([0.3, 1.0, 0.2], 1.2),
            axis_angle([1, 0, 0], 2.0),
            axis_angle([0, 0, 1], -0.5),
        ]
    )
    t = np.array([[-3.0, -1.2, 0.0], [-0.5, 1.4, 0.3], [1.0, -1.3, -0.2], [3.0, 1.0, 0.0]])
    return q, t


def attempt(function: Callable[[], Any]) -> str:
    """``"ok"``, or the type and message of what ``function()`` raised."""
    try:
        function()
    except Exception as exc:  # reported, judged by the parent
        return f"{type(exc).__name__}: {exc}"
    return "ok"


def handle_state(obj: Any, spy: FreeSpy) -> Dict[str, Any]:
    return {
        "closed": obj.closed,
        "frees": spy.calls,
        # None with a binding that does not tell (the parent then fails on it).
        "released": getattr(obj, "_released", None),
    }


SCENARIOS: Dict[str, Callable[..., Dict[str, Any]]] = {}


def scenario(function: Callable[..., Dict[str, Any]]) -> Callable[..., Dict[str, Any]]:
    SCENARIOS[function.__name__] = function
    return function


def _close_in_progress(
    objects: Dict[str, Any],
    run: Callable[[Callable[[Any], Any]], Any],
    reuse: Dict[str, Callable[[], Any]],
) -> Dict[str, Any]:
    """Runs ``run(progress)`` whose progress callback closes every object of ``objects`` at
    its first call (and keeps the computation going); reports what the callback saw, how
    the computation ended and the objects' state afterwards."""
    spies = {name: FreeSpy(obj) for name, obj in objects.items()}
    calls: List[int] = []
    during: Dict[str, Any] = {}

    def progress(p: Any) -> bool:
        calls.append(1)
        if len(calls) == 1:
            for name, obj in objects.items():
                obj.close()
            gc.collect()
            for name, obj in objects.items():
                during[name] = handle_state(obj, spies[name])
                during[name]["use"] = attempt(reuse[name])
        return False

    try:
        result = run(progress)
        outcome = "ok"
    except Exception as exc:
        result = None
        outcome = f"{type(exc).__name__}: {exc}"
    after = {name: handle_state(obj, spies[name]) for name, obj in objects.items()}
    for name in objects:
        after[name]["use"] = attempt(reuse[name])
    return {
        "outcome": outcome,
        "callbacks": len(calls),
        "during": during,
        "after": after,
        "result": result,
    }


@scenario
def close_in_solve_progress(what: str, method: str) -> Dict[str, Any]:
    """``body.close()`` / ``scene.close()`` (or both) from the progress callback of a
    running :func:`vm.solve`."""
    body = pillar_body()
    scene = pillar_scene()
    q, t = pillar_keys()
    objects = {
        name: obj for name, obj in (("body", body), ("scene", scene)) if what in (name, "both")
    }
    reuse = {
        "body": body.mass_properties,
        "scene": lambda: len(scene),
    }
    use_scene = scene if method != "vmd" else None

    def run(progress: Callable[[Any], Any]) -> Any:
        motion = vm.solve(
            body, q, t, scene=use_scene, method=method, clearance=0.05, samples=100,
            progress=progress,
        )
        # The motion has its own copy of the body: it samples after the body is gone.
        a, b = motion.sample(0.5 * sum(motion.time_range))
        return {
            "method": motion.report.method,
            "finite": bool(np.isfinite(a).all() and np.isfinite(b).all()),
        }

    report = _close_in_progress(objects, run, reuse)
    report["resolve"] = attempt(lambda: vm.solve(body, q, t, scene=use_scene, method="vmd"))
    return report


@scenario
def close_in_smooth_progress() -> Dict[str, Any]:
    """``body.close()`` from the progress callback of :func:`vm.smooth_motion`."""
    body = pillar_body()
    rng = np.random.default_rng(3)
    n = 60
    angles = np.linspace(0.0, 2.0, n) + 0.05 * rng.standard_normal(n)
    q = np.array([axis_angle([0.2, 1.0, 0.3], a) for a in angles])
    t = np.column_stack([np.linspace(0, 3, n), 0.05 * rng.standard_normal(n), np.zeros(n)])
    fixed = np.zeros(n, dtype=bool)
    fixed[[0, n // 2, n - 1]] = True

    def run(progress: Callable[[Any], Any]) -> Any:
        motion = vm.smooth_motion(body, q, t, fixed=fixed, max_iterations=20, progress=progress)
        return {"iterations": motion.report.iterations}

    return _close_in_progress({"body": body}, run, {"body": body.mass_properties})


@scenario
def close_in_plan_path_progress() -> Dict[str, Any]:
    """``scene.close()`` from the progress callback of :func:`vm.plan_path`."""
    scene = pillar_scene()

    def run(progress: Callable[[Any], Any]) -> Any:
        path = vm.plan_path(PATH_KEYS, scene=scene, clearance=0.08, progress=progress)
        return {"certified": path.report.certified}

    return _close_in_progress({"scene": scene}, run, {"scene": lambda: len(scene)})


@scenario
def close_in_curve_progress() -> Dict[str, Any]:
    """``surface.close()`` from the progress callback of :func:`vm.curve_on_surface`."""
    surface = vm.Surface.sphere()

    def run(progress: Callable[[Any], Any]) -> Any:
        curve = vm.curve_on_surface(
            surface, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], samples=101, progress=progress
        )
        return {"on_sphere": float(np.abs(np.linalg.norm(curve.points, axis=1) - 1).max())}

    return _close_in_progress(
        {"surface": surface}, run, {"surface": lambda: surface.project([2.0, 0.0, 0.0])}
    )


@scenario
def close_in_implicit_function() -> Dict[str, Any]:
    """``surface.close()`` from inside the implicit function of the surface being used."""
    calls: List[int] = []
    during: Dict[str, Any] = {}
    holder: Dict[str, Any] = {}

    def sphere(p: np.ndarray) -> Any:
        calls.append(1)
        if len(calls) == 50:
            surface = holder["surface"]
            surface.close()
            gc.collect()
            during.update(handle_state(surface, holder["spy"]))
            during["use"] = attempt(lambda: surface.project([2.0, 0.0, 0.0]))
        return float(p @ p - 1.0), 2.0 * p

    surface = vm.Surface.implicit(sphere, 1.0)
    holder["surface"] = surface
    holder["spy"] = spy = FreeSpy(surface)
    try:
        curve = vm.curve_on_surface(surface, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], samples=101)
        outcome = "ok"
        result: Optional[Dict[str, Any]] = {
            "on_sphere": float(np.abs(np.linalg.norm(curve.points, axis=1) - 1).max())
        }
    except Exception as exc:
        outcome, result = f"{type(exc).__name__}: {exc}", None
    after = handle_state(surface, spy)
    after["use"] = attempt(lambda: surface.project([2.0, 0.0, 0.0]))
    del holder["surface"]
    return {
        "outcome": outcome, "calls": len(calls), "during": during, "after": after,
        "result": result,
    }


def _sampling_round(obj: Any, n_threads: int) -> Dict[str, Any]:
    """Closes ``obj`` while ``n_threads`` threads sample it; returns what happened."""
    spy = FreeSpy(obj)
    lo, hi = obj.time_range
    ts = np.linspace(lo, hi, 101)
    counts = [0] * n_threads
    endings: List[str] = [""] * n_threads
    bad: List[str] = []

    def sampler(index: int) -> None:
        i = 0
        try:
            while True:
                i += 1
                if i % 7 == 0:
                    values = obj.sample_many(ts[:10])
                else:
                    values = obj.sample(ts[i % len(ts)])
                if not all(np.isfinite(v).all() for v in values):
                    bad.append(f"non-finite sample {values}")
                counts[index] += 1
        except Exception as exc:  # ValueError once closed; anything else is reported
            endings[index] = f"{type(exc).__name__}: {exc}"[:300]

    workers = [threading.Thread(target=sampler, args=(k,)) for k in range(n_threads)]
    for worker in workers:
        worker.start()
    deadline = time.monotonic() + 10.0
    while min(counts) < 20 and time.monotonic() < deadline:
        time.sleep(0.001)
    obj.close()
    at_close = spy.calls
    for worker in workers:
        worker.join(30.0)
    return {
        "alive": sum(worker.is_alive() for worker in workers),
        "min_samples": min(counts),
        "endings": sorted(set(endings)),
        "bad": bad[:3],
        "frees_at_close": at_close,
        "after": handle_state(obj, spy),
        "use": attempt(lambda: obj.sample(lo)),
        "spy": spy,
    }


@scenario
def close_while_sampling(kind: str, threads: str, handle_class: str, rounds: str) -> Dict[str, Any]:
    """``close()`` of a Motion (or Path) while ``threads`` threads sample it in a loop
    (``sample`` and, every 7th call, ``sample_many``), ``rounds`` times."""
    if handle_class == "locked":
        _handle.HANDLE_CLASS = _handle._LockedHandle  # the protocol of builds without a GIL
    elif handle_class != "default":
        raise ValueError(handle_class)
    body = vm.Body.from_mesh(*box_mesh(1.0, 2.0, 3.0))
    q, t = big_rotation_keys()
    reports = []
    for _ in range(int(rounds)):
        if kind == "motion":
            report = _sampling_round(vm.solve(body, q, t, method="vmd", samples=201), int(threads))
        elif kind == "path":
            report = _sampling_round(vm.plan_path(PATH_KEYS, sample_count=201), int(threads))
        else:
            raise ValueError(kind)
        gc.collect()  # the object is gone: its __del__ must not release it again
        report["frees_after_gc"] = report.pop("spy").calls
        reports.append(report)
    return {"rounds": reports}


@scenario
def add_obstacle_in_solve_progress() -> Dict[str, Any]:
    """``scene.add_obstacle`` (a call that needs the scene to itself) and a distance query
    (one that shares it) from the progress callback of a solve using the scene."""
    body = pillar_body()
    scene = pillar_scene()
    q, t = pillar_keys()
    seen: Dict[str, Any] = {}

    def progress(p: Any) -> bool:
        if not seen:
            far_box = box_mesh(0.1, 0.1, 0.1, center=(0, 0, 9))
            seen["add"] = attempt(lambda: scene.add_obstacle(*far_box))
            seen["add_file"] = attempt(lambda: scene.add_obstacle_file("/nonexistent.obj"))
            seen["distance"] = attempt(lambda: scene.distance(body, q[0], t[0]))
            seen["count"] = attempt(lambda: len(scene))
        return False

    outcome = attempt(
        lambda: vm.solve(
            body, q, t, scene=scene, method="enclosing_ball", clearance=0.05, samples=100,
            progress=progress,
        )
    )
    count_after_solve = len(scene)
    add_after = attempt(lambda: scene.add_obstacle(*box_mesh(0.1, 0.1, 0.1, center=(0, 0, 9))))
    return {
        "outcome": outcome, "seen": seen, "count_after_solve": count_after_solve,
        "add_after": add_after, "count_end": len(scene),
    }


def main(argv: List[str]) -> None:
    name, *args = argv
    report = SCENARIOS[name](*args)
    sys.stdout.flush()
    print(json.dumps(report))


if __name__ == "__main__":
    main(sys.argv[1:])
