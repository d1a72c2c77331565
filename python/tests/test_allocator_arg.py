"""``simulate(..., allocator=...)`` and ``simulate_many(..., allocator=...)``:
the rigid body flies the fast allocator by default (today's results, bit for
bit) or the SOCP; the nominal plant takes no allocator; bad names are
``QtraError``s naming the argument and the value."""

from __future__ import annotations

import numpy as np
import pytest
import qtra

pytestmark = pytest.mark.skipif("rigid_body" not in qtra.PLANTS, reason="no rigid_body plant in this build")

FALLBACK = qtra.ALLOC_STATUS.index("fallback")


def test_allocators_are_fast_and_socp():
    assert qtra.ALLOCATORS == ("fast", "socp")


def test_the_fast_allocator_is_the_default_bit_for_bit():
    default = qtra.simulate("smc_sat", "disturbance", plant="rigid_body", duration=2.0)
    fast = qtra.simulate("smc_sat", "disturbance", plant="rigid_body", duration=2.0, allocator="fast")
    for name in ("state", "control", "rotor_speed_cmd", "tilt_cmd", "undelivered", "allocation_status"):
        np.testing.assert_array_equal(getattr(default, name), getattr(fast, name), err_msg=name)
    for name, v in default.metrics.items():
        np.testing.assert_array_equal(v, fast.metrics[name], err_msg=name)


def test_the_rigid_body_flies_the_socp_without_falling_back():
    res = qtra.simulate("annsmc", "step", plant="rigid_body", duration=2.0, allocator="socp")
    assert res.allocation_status is not None
    assert not np.any(res.allocation_status == FALLBACK)
    assert np.all(np.isfinite(res.state))
    # The step is flown: the roll error at the end is a small part of the step.
    assert abs(res.state[-1, 0] - res.reference[-1, 0]) < 0.1 * abs(res.reference[-1, 0])
    fast = qtra.simulate("annsmc", "step", plant="rigid_body", duration=2.0)
    # Another allocator, another run, but the same flight to the eye.
    assert not np.array_equal(res.rotor_speed_cmd, fast.rotor_speed_cmd)
    np.testing.assert_allclose(res.state[-1], fast.state[-1], atol=1e-2)


def test_simulate_many_takes_the_allocator():
    kw = dict(plant="rigid_body", duration=1.0, seeds=[0, 1], after=0.5)
    default = qtra.simulate_many("smc_sat", "noise", **kw)
    fast = qtra.simulate_many("smc_sat", "noise", allocator="fast", **kw)
    socp = qtra.simulate_many("smc_sat", "noise", allocator="socp", **kw)
    np.testing.assert_array_equal(default.max_error_after, fast.max_error_after)
    np.testing.assert_array_equal(default.metrics["iae"], fast.metrics["iae"])
    assert socp.metrics["iae"].shape == (2, 3)
    assert np.all(np.isfinite(socp.metrics["iae"]))


@pytest.mark.parametrize("allocator", ["fast", "socp"])
def test_an_allocator_on_the_nominal_plant_is_an_error(allocator):
    with pytest.raises(qtra.QtraError, match=f"allocator.*'{allocator}'"):
        qtra.simulate("smc", "step", allocator=allocator, duration=0.1)
    with pytest.raises(qtra.QtraError, match=f"allocator.*'{allocator}'"):
        qtra.simulate_many("smc", "step", allocator=allocator, duration=0.1)


@pytest.mark.parametrize("bad", ["lp", "SOCP", "", 3, 1.5, ["socp"]])
def test_a_bad_allocator_is_an_error_naming_it(bad):
    with pytest.raises(qtra.QtraError, match="allocator") as e:
        qtra.simulate("smc", "step", plant="rigid_body", allocator=bad, duration=0.1)
    assert repr(bad) in str(e.value) or str(bad) in str(e.value)
    with pytest.raises(qtra.QtraError, match="allocator"):
        qtra.simulate_many("smc", "step", plant="rigid_body", allocator=bad, duration=0.1)
