"""The rigid-body plant with rotor inertia agrees with an independent
re-implementation of docs/MODEL.md §3 (rigid_body_reference.py) fed the run's
recorded actuator commands, to 1e-9."""

from __future__ import annotations

import numpy as np
import pytest
import qtra
from reference_model import disturbance
from rigid_body_reference import replay


@pytest.mark.parametrize("rotor_inertia", [0.0, 2e-4])
@pytest.mark.parametrize(("controller", "scenario"), [("annsmc", "disturbance"), ("stsmc", "tracking")])
def test_the_rigid_body_equals_an_independent_implementation_fed_its_commands(controller, scenario, rotor_inertia):
    aircraft = qtra.Aircraft(rotor_inertia=rotor_inertia)
    res = qtra.simulate(controller, scenario, plant="rigid_body", duration=3.0, aircraft=aircraft)
    scale = 1.1 if scenario == "disturbance" else 1.0
    att, speed, tilt = replay(res, aircraft, scale, lambda t: disturbance(scenario, t))
    assert np.abs(att - res.state).max() < 1e-9
    assert np.abs(speed - res.rotor_speed).max() < 1e-9 * 900
    assert np.abs(tilt - res.tilt).max() < 1e-9


def test_the_reference_tells_rotor_inertia_apart():
    # The check can fail: replaying a run with J_r on as if J_r were 0 misses.
    on = qtra.Aircraft(rotor_inertia=2e-4)
    res = qtra.simulate("stsmc", "tracking", plant="rigid_body", duration=3.0, aircraft=on)
    att, _, _ = replay(res, qtra.Aircraft(rotor_inertia=0.0))
    assert np.abs(att - res.state).max() > 1e-6
