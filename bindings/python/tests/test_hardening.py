"""Hardening (issue 17) through Python: key times of any magnitude, large sample counts."""

from __future__ import annotations

import numpy as np
import pytest
import varmotion as vm
from helpers import axis_angle, box_mesh

Q = np.array([axis_angle([0, 0, 1], 0.0), axis_angle([0, 0, 1], 0.8), axis_angle([1, 0, 0], 0.4)])
T = np.array([[-2.0, 0.1, 0.0], [0.0, 1.2, 0.2], [2.0, -0.1, 0.0]])


@pytest.fixture(scope="module")
def plank() -> vm.Body:
    v, f = box_mesh(0.5, 0.1, 0.1)
    return vm.Body.from_mesh(v, f)


def test_epoch_times_too_close_for_their_magnitude_are_refused(plank: vm.Body) -> None:
    times = np.array([1.7e9, 1.7e9 + 1e-5, 1.7e9 + 2e-5])
    with pytest.raises(vm.InvalidArgumentError, match="doubles are"):
        vm.solve(plank, Q, T, times=times, method="vmd")
    # As many poses as the times resolve: strictly increasing times, finite samples.
    m = vm.solve(plank, Q, T, times=times, method="vmd", samples=21)
    assert np.all(np.diff(m.times) > 0)
    for t in np.linspace(m.times[0], m.times[-1], 57):
        q, tr = m.sample(t)
        assert np.all(np.isfinite(q)) and np.all(np.isfinite(tr))


def test_epoch_shift_gives_the_same_motion(plank: vm.Body) -> None:
    base = np.array([0.0, 0.75, 2.0])
    a = vm.solve(plank, Q, T, times=base, method="vmd")
    b = vm.solve(plank, Q, T, times=base + 1.7e9, method="vmd")
    np.testing.assert_array_equal(a.translations, b.translations)
    np.testing.assert_array_equal(a.quaternions, b.quaternions)


def test_large_sample_counts_report_the_optimised_polygon(plank: vm.Body) -> None:
    small = vm.solve(plank, Q, T, method="vmd", samples=2001)
    large = vm.solve(plank, Q, T, method="vmd", samples=100_001)
    assert len(large) == 100_001
    assert small.report.optimised_nodes == 2001
    assert large.report.optimised_nodes < 100_001
    assert abs(large.report.energy_final - small.report.energy_final) <= 2e-3 * small.report.energy_final
    assert np.all(np.isfinite(large.translations))
