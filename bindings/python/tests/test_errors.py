"""Every failure becomes the right exception class with a message; progress callbacks."""

from __future__ import annotations

import pickle
import traceback

import numpy as np
import pytest
import varmotion as vm
from varmotion import _errors

# ----------------------------------------------------------------------------------------------
# The exception classes
# ----------------------------------------------------------------------------------------------

CLASSES = {
    1: vm.NullPointerError,
    2: vm.InvalidArgumentError,
    3: vm.InvalidMeshError,
    4: vm.KeyCollisionError,
    5: vm.InfeasibleError,
    6: vm.CancelledError,
    7: vm.BufferTooSmallError,
    8: vm.UnsupportedError,
    9: vm.LimitError,
    10: vm.InternalError,
}


@pytest.mark.parametrize("status", sorted(CLASSES))
def test_status_maps_to_its_class(status: int) -> None:
    exc = _errors.error_for_status(status, "what went wrong", vm.status_name(status))
    assert type(exc) is CLASSES[status]
    assert isinstance(exc, vm.VarmotionError)
    assert exc.status == status == CLASSES[status].STATUS
    assert exc.status_name == vm.status_name(status)
    assert exc.message == "what went wrong"
    assert str(exc) == f"{vm.status_name(status)}: what went wrong"
    copy = pickle.loads(pickle.dumps(exc))
    assert type(copy) is type(exc)
    assert (copy.status, copy.status_name, copy.message) == (status, exc.status_name, exc.message)


def test_unknown_status_is_the_base_class() -> None:
    exc = _errors.error_for_status(42, "from a newer library", "VM_ERR_SOMETHING_NEW")
    assert type(exc) is vm.VarmotionError
    assert exc.status == 42 and exc.status_name == "VM_ERR_SOMETHING_NEW"


def test_invalid_argument_is_a_value_error() -> None:
    assert issubclass(vm.InvalidArgumentError, ValueError)
    assert issubclass(vm.InvalidArgumentError, vm.VarmotionError)
    exc = vm.InvalidArgumentError("direct")
    assert exc.status == 2 and exc.status_name == "VM_ERR_INVALID_ARGUMENT"


# ----------------------------------------------------------------------------------------------
# Bad solve arguments
# ----------------------------------------------------------------------------------------------


def _expect(exc_type: type, call, *words: str) -> vm.VarmotionError:
    with pytest.raises(exc_type) as info:
        call()
    exc = info.value
    assert isinstance(exc, vm.VarmotionError)
    assert exc.message, "every error carries a message"
    assert exc.status == exc_type.STATUS
    assert exc.status_name == vm.status_name(exc.status)
    for word in words:
        assert word in exc.message, (word, exc.message)
    return exc


def test_bad_quaternion_norm(box_body: vm.Body, keys: tuple) -> None:
    q, t = keys
    q = q.copy()
    q[1] *= 1.01
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, q, t), "key 1", "norm")


@pytest.mark.parametrize("count", [0, 1])
def test_too_few_keys(box_body: vm.Body, keys: tuple, count: int) -> None:
    q, t = keys
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, q[:count], t[:count]), "2")


def test_non_increasing_times(box_body: vm.Body, keys: tuple) -> None:
    for times in ([0, 1, 1, 2, 3], [0, 1, 3, 2, 4], [4, 3, 2, 1, 0]):
        _expect(
            vm.InvalidArgumentError,
            lambda times=times: vm.solve(box_body, *keys, times=times),
            "increas",
        )


@pytest.mark.parametrize("where", ["quaternion", "translation", "time"])
def test_nan(box_body: vm.Body, keys: tuple, where: str) -> None:
    q, t = (a.copy() for a in keys)
    times = np.arange(5.0)
    if where == "quaternion":
        q[2, 1] = np.nan
    elif where == "translation":
        t[4, 0] = np.nan
    else:
        times[3] = np.nan
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, q, t, times=times))


def test_equal_consecutive_keys_need_times(box_body: vm.Body, keys: tuple) -> None:
    q, t = keys
    q2, t2 = q[[0, 1, 1, 2]], t[[0, 1, 1, 2]]
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, q2, t2), "same pose")


@pytest.mark.parametrize(
    "quaternions, translations, word",
    [
        (np.zeros((5, 3)), np.zeros((5, 3)), "shape"),
        (np.zeros((5, 4)), np.zeros((5, 4)), "shape"),
        (np.tile([1.0, 0, 0, 0], (5, 1)), np.zeros((4, 3)), "translations"),
    ],
)
def test_shapes(box_body: vm.Body, quaternions, translations, word: str) -> None:
    _expect(
        vm.InvalidArgumentError, lambda: vm.solve(box_body, quaternions, translations), word
    )


def test_sample_counts(box_body: vm.Body, keys: tuple) -> None:
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, *keys, samples=8), "8")
    _expect(vm.LimitError, lambda: vm.solve(box_body, *keys, samples=4_000_001), "4000000")
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, *keys, samples=-1), "samples")
    with pytest.raises(TypeError):
        vm.solve(box_body, *keys, samples=10.5)


@pytest.mark.parametrize(
    "option",
    [
        {"energy": "tension", "tension_weight": -1.0},
        {"energy": "tension", "tension_weight": np.nan},
        {"clearance": -0.1},
        {"clearance": np.inf},
        {"tolerance": -1e-9},
        {"tolerance": np.nan},
        {"max_iterations": -1},
        {"max_iterations": 2**32},
    ],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()),
)
def test_bad_numeric_options(box_body: vm.Body, keys: tuple, option: dict) -> None:
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, *keys, **option))


@pytest.mark.parametrize(
    "option, table",
    [
        ("energy", vm.ENERGIES),
        ("method", vm.METHODS),
        ("step_rule", vm.STEP_RULES),
        ("curve_scheme", vm.CURVE_SCHEMES),
        ("bspline_knots", vm.KNOT_KINDS),
    ],
)
def test_unknown_option_strings(box_body: vm.Body, keys: tuple, option: str, table: dict) -> None:
    for bad in ("E2" if option == "energy" else "nope", "", "cmd " if option == "method" else "x"):
        with pytest.raises(ValueError) as info:
            vm.solve(box_body, *keys, **{option: bad})
        message = str(info.value)
        assert repr(bad) in message
        for choice in table:
            assert repr(choice) in message
    with pytest.raises(TypeError):
        vm.solve(box_body, *keys, **{option: 2})


@pytest.mark.parametrize(
    "option, word",
    [
        ({"energy": "smoothing", "smoothing_weight": 0.0}, "smoothing"),
        ({"energy": "smoothing", "smoothing_weight": -1.0}, "smoothing"),
        ({"energy": "smoothing", "smoothing_weight": np.inf}, "smoothing"),
        ({"curve_scheme": "bspline", "bspline_degree": 0}, "degree"),
        ({"curve_scheme": "bspline", "bspline_degree": 5}, "degree"),
        ({"curve_scheme": "tension", "spline_tension": -1.0}, "tension"),
        ({"curve_scheme": "tension", "spline_tension": np.nan}, "tension"),
        ({"curve_scheme": "nu_spline", "nu": -2.0}, "nu[0]"),
        ({"curve_scheme": "nu_spline", "nu": [0.0, 1.0, np.nan, 0.0, 0.0]}, "nu[2]"),
        ({"curve_scheme": "nu_spline", "nu": [1.0, 2.0]}, "nu has 2 values"),
        ({"curve_scheme": "subdivision", "subdivision_rounds": 0}, "rounds"),
        ({"curve_scheme": "subdivision", "subdivision_rounds": 21}, "rounds"),
    ],
    ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) if isinstance(o, dict) else o,
)
def test_bad_scheme_and_energy_parameters(
    box_body: vm.Body, keys: tuple, option: dict, word: str
) -> None:
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, *keys, **option), word)


def test_bspline_degree_needs_enough_keys(box_body: vm.Body, keys: tuple) -> None:
    q, t = keys
    _expect(
        vm.InvalidArgumentError,
        lambda: vm.solve(
            box_body, q[:3], t[:3], method="cmd", curve_scheme="bspline", bspline_degree=3
        ),
        "at least 4 keys",
    )
    with pytest.raises(TypeError):
        vm.solve(box_body, *keys, curve_scheme="bspline", bspline_degree=2.5)
    _expect(
        vm.InvalidArgumentError,
        lambda: vm.solve(box_body, *keys, curve_scheme="bspline", bspline_degree=2**40),
        "int32_t",
    )


def test_e3_needs_three_keys(box_body: vm.Body, keys: tuple) -> None:
    q, t = keys
    _expect(vm.InvalidArgumentError, lambda: vm.solve(box_body, q[:2], t[:2], energy="e3"), "too few")


def test_full_shape_without_obstacles_is_vmd(box_body: vm.Body, keys: tuple) -> None:
    assert vm.solve(box_body, *keys, method="full_shape").report.method == "vmd"


def test_wrong_object_types(box_body: vm.Body, keys: tuple) -> None:
    with pytest.raises(TypeError):
        vm.solve("not a body", *keys)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        vm.solve(box_body, *keys, scene="not a scene")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        vm.solve(box_body, *keys, progress=42)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------------------------
# Progress callbacks
# ----------------------------------------------------------------------------------------------


def test_progress_reports_every_iterate(l_body: vm.Body, keys: tuple) -> None:
    seen: list = []

    def record(p: vm.Progress) -> None:
        seen.append(p)

    motion = vm.solve(
        l_body, *keys, method="vmd", max_iterations=150, tolerance=1e-8, progress=record
    )
    assert motion.report.converged
    assert seen, "the callback was called"
    assert all(isinstance(p, vm.Progress) for p in seen)
    assert [p.iteration for p in seen] == list(range(len(seen)))
    assert all(p.max_iterations == 150 for p in seen)
    # VMD replaces the CMD start's barycenter path by its optimum (Thm. 6) before iterating
    # on the rotations, so the first iterate is already at or below the CMD energy.
    assert seen[0].energy <= motion.report.energy_initial * (1 + 1e-12)
    assert seen[0].energy >= motion.report.energy_final * (1 - 1e-12)
    energies = np.array([p.energy for p in seen])
    assert np.all(np.diff(energies) <= 1e-9 * energies[0])
    assert seen[-1].iteration <= motion.report.iterations
    assert seen[-1].energy == pytest.approx(motion.report.energy_final, rel=1e-9)


def test_progress_false_values_continue(l_body: vm.Body, keys: tuple) -> None:
    for value in (None, False, 0, "", []):
        motion = vm.solve(l_body, *keys, method="vmd", progress=lambda p, v=value: v)
        assert motion.report.iterations > 0


@pytest.mark.parametrize("value", [True, 1, "stop", [0]])
def test_progress_truthy_cancels(l_body: vm.Body, keys: tuple, value: object) -> None:
    calls: list = []

    def cancel_at_two(p: vm.Progress) -> object:
        calls.append(p.iteration)
        return value if p.iteration == 2 else None

    exc = _expect(
        vm.CancelledError,
        lambda: vm.solve(l_body, *keys, method="vmd", progress=cancel_at_two),
        "cancel",
    )
    assert exc.status == 6
    assert calls == [0, 1, 2]


class _CallbackFailure(Exception):
    """An exception type the library and binding never raise themselves."""


def test_exception_in_callback_is_reraised_unchanged(l_body: vm.Body, keys: tuple) -> None:
    raised = _CallbackFailure("from the callback")
    calls: list = []

    def explode(p: vm.Progress) -> None:
        calls.append(p.iteration)
        if p.iteration == 1:
            raise raised

    with pytest.raises(_CallbackFailure) as info:
        vm.solve(l_body, *keys, method="vmd", progress=explode)
    assert info.value is raised
    assert calls == [0, 1]  # the solve stopped right there
    frames = [frame.name for frame in traceback.extract_tb(info.value.__traceback__)]
    assert "explode" in frames


def test_base_exceptions_in_callback_propagate(l_body: vm.Body, keys: tuple) -> None:
    def interrupt(p: vm.Progress) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        vm.solve(l_body, *keys, method="vmd", progress=interrupt)


def test_exception_from_the_callbacks_truth_value(l_body: vm.Body, keys: tuple) -> None:
    class Undecidable:
        def __bool__(self) -> bool:
            raise _CallbackFailure("no truth value")

    with pytest.raises(_CallbackFailure, match="no truth value"):
        vm.solve(l_body, *keys, method="vmd", progress=lambda p: Undecidable())


def test_callback_may_call_the_library(l_body: vm.Body, keys: tuple) -> None:
    masses: list = []

    def nested(p: vm.Progress) -> None:
        masses.append(l_body.mass_properties().mass)
        with pytest.raises(vm.InvalidArgumentError):
            vm.Body.from_points([[0, 0, 0]])

    motion = vm.solve(l_body, *keys, method="vmd", progress=nested)
    assert masses and motion.report.iterations > 0


def test_solve_works_after_a_failed_callback(l_body: vm.Body, keys: tuple) -> None:
    with pytest.raises(_CallbackFailure):
        vm.solve(l_body, *keys, method="vmd", progress=lambda p: (_ for _ in ()).throw(
            _CallbackFailure("x")
        ))
    assert vm.solve(l_body, *keys, method="vmd").report.iterations > 0


def test_cmd_never_calls_the_callback(box_body: vm.Body, keys: tuple) -> None:
    calls: list = []
    vm.solve(box_body, *keys, method="cmd", progress=calls.append)
    assert calls == []
