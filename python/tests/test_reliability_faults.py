"""Fault injection from Python (issue 9): ``simulate(..., faults=[...])``.

Sensor NaN and dropout for one sample and for N samples, on every plant
available; a rotor that fails or sticks mid-flight on the rigid body; a
saturating demand. Every run is seeded: the same call gives the same arrays.
"""

from __future__ import annotations

import numpy as np
import pytest
import qtra

HOLD = 20  # HOLD_STEPS of the core: faulty samples that hold the last torque
PLANTS = tuple(getattr(qtra, "PLANTS", ("nominal",)))
RIGID = "rigid_body" in PLANTS

pytestmark = pytest.mark.skipif(
    "faults" not in qtra.simulate.__code__.co_varnames, reason="this build has no faults= keyword"
)


def run(controller="smc_sat", scenario="disturbance", plant="nominal", duration=4.0, faults=None, **kw):
    return qtra.simulate(controller, scenario, plant=plant, duration=duration, seed=3, faults=faults, **kw)


def fault_window(res, start, n):
    k0 = int(np.searchsorted(res.t, start - 1e-12))
    return k0, np.arange(k0, k0 + n)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("controller", qtra.CONTROLLERS)
@pytest.mark.parametrize(
    "fault, n",
    [
        ({"kind": "sensor_nan", "component": 1, "start": 2.0, "steps": 1}, 1),
        ({"kind": "sensor_nan", "component": 4, "start": 2.0, "steps": 50}, 50),
        ({"kind": "sensor_dropout", "start": 2.0, "steps": 1}, 1),
        ({"kind": "sensor_dropout", "start": 2.0, "end": 2.1}, 100),
    ],
    ids=["nan-1", "nan-50", "dropout-1", "dropout-100"],
)
def test_sensor_fault_is_flagged_held_then_zeroed_and_recovered(plant, controller, fault, n):
    res = run(controller, plant=plant, duration=6.0, faults=[fault])
    k0, window = fault_window(res, 2.0, n)
    # Exactly the N faulty samples are flagged, and their measurement has a NaN.
    assert res.fault.sum() == n
    assert res.fault[window].all()
    assert np.isnan(res.measured[window]).any(axis=1).all()
    assert np.isfinite(res.measured[k0 + n :]).all()
    # No NaN reaches the actuators, ever.
    assert np.isfinite(res.control).all() and np.isfinite(res.state).all()
    # Held for HOLD samples, then zero torque until the sensor is back.
    held = window[:HOLD]
    np.testing.assert_array_equal(res.control[held], np.broadcast_to(res.control[k0 - 1], (len(held), 3)))
    if n > HOLD:
        assert (res.control[window[HOLD:]] == 0.0).all()
    # Integrators and adaptation frozen while it lasts.
    for name in ("integrator", "mu"):
        a = getattr(res, name)[window]
        before = getattr(res, name)[k0 - 1]
        assert np.array_equal(a, np.broadcast_to(before, a.shape), equal_nan=True), name
    # And the attitude comes back (true state, last 0.5 s).
    err = np.abs(res.state[-500:, 0::2] - res.reference[-500:, 0::2]).max()
    assert err < 0.01, err


def test_faulty_runs_are_reproducible():
    faults = [{"kind": "sensor_dropout", "start": 1.0, "steps": 30}]
    a = run("annsmc", "noise", faults=faults)
    b = run("annsmc", "noise", faults=faults)
    for name in ("state", "measured", "control", "mu", "fault"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    c = run("annsmc", "noise", faults=None)
    assert not np.array_equal(a.control, c.control)


def test_no_faults_is_the_default_run():
    a = run("stsmc", faults=[])
    b = run("stsmc")
    assert np.array_equal(a.control, b.control)
    assert not a.fault.any()


@pytest.mark.skipif(not RIGID, reason="rigid_body plant not in this build")
@pytest.mark.parametrize("rotor", [0, 3])
def test_a_failed_rotor_stops_and_the_allocation_flags_the_shortfall(rotor):
    res = run("annsmc", "step", plant="rigid_body", faults=[{"kind": "rotor_failed", "rotor": rotor, "start": 2.0}])
    after = res.t >= 2.0
    assert (res.rotor_speed_cmd[after, rotor] == 0.0).all()
    assert (res.rotor_speed_cmd[~after, rotor] > 0.0).all()
    assert res.rotor_speed[-1, rotor] < 1e-6
    assert np.isfinite(res.control).all() and np.isfinite(res.rotor_speed_cmd).all()
    # Roll/pitch balance on three corners asks the opposite rotor for less
    # than its minimum: the allocation reports what it cannot deliver.
    status = np.asarray(res.allocation_status)
    if status.dtype.kind in "iu":
        saturated = status == list(qtra.ALLOC_STATUS).index("saturated")
    else:
        saturated = status == "saturated"
    assert saturated[after].mean() > 0.9
    assert np.abs(res.undelivered[after, 1:3]).max() > 0.0


@pytest.mark.skipif(not RIGID, reason="rigid_body plant not in this build")
def test_a_stuck_rotor_holds_its_speed_and_the_attitude_is_kept():
    res = run("smc_sat", "step", plant="rigid_body", faults=[{"kind": "rotor_stuck", "rotor": 2, "start": 2.0}])
    k0 = int(np.searchsorted(res.t, 2.0))
    speed = res.rotor_speed[k0 + 1 :, 2]
    assert np.ptp(speed) < 1e-9
    err = np.abs(res.state[-500:, 0::2] - res.reference[-500:, 0::2]).max()
    assert err < np.radians(0.5)


def test_a_saturating_demand_is_clamped_and_flagged():
    # A surface slope of 200/s asks for far more than the 12 / 12 / 4 N·m limits.
    res = run("smc", "step", duration=2.0, gains={"c": [200.0, 200.0, 200.0], "eta": [50.0, 50.0, 50.0]})
    assert res.saturated.any()
    limit = np.array([12.0, 12.0, 4.0])
    assert (np.abs(res.control) <= limit + 1e-12).all()
    assert np.isfinite(res.state).all()


@pytest.mark.parametrize(
    "fault",
    [
        {"kind": "sensor_nan", "component": 0, "start": 4.0, "steps": 1},
        {"kind": "sensor_dropout", "start": 9.0, "end": 9.5},
        {"kind": "sensor_dropout", "start": -1.0, "end": 0.5},
        {"kind": "rotor_failed", "rotor": 0, "start": 4.0},
        {"kind": "rotor_stuck", "rotor": 1, "start": 12.5},
    ],
)
def test_a_fault_that_starts_outside_the_run_is_a_qtra_error_naming_its_start(fault):
    plant = "rigid_body" if fault["kind"].startswith("rotor") else "nominal"
    if plant not in PLANTS:
        pytest.skip("no rigid-body plant in this build")
    msg = rf'^faults\[0\]\["start"\] must be in \[0, duration\) = \[0, 4\) s, got {fault["start"]:g}$'
    with pytest.raises(qtra.QtraError, match=msg):
        run(plant=plant, duration=4.0, faults=[fault])
