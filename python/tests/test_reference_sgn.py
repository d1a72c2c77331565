"""smc and stsmc against an independent numpy implementation of docs/MODEL.md
§5 (reference_sgn.py): whole trajectories to 1e-9 rad where the loop does
not amplify rounding (smc), and step by step — the Rust run's measurements
in, the same torque out — for both: to 1e-12 N·m, except that stsmc's
k1·|s|^½ has the slope k1/(2√|s|), which on the surface (|s| ~ 1e-12) turns
the 1e-17 by which the two implementations' s differ (the tracking
reference's own rounding) into ~1e-12 N·m: 1e-10 there."""

import numpy as np
import pytest
import qtra
import reference_model as ref
import reference_sgn as sgn

SCENARIOS = ["step", "noise", "disturbance", "tracking"]


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("controller", ["smc", "stsmc"])
def test_torques_match_the_numpy_reimplementation_step_by_step(controller, scenario):
    res = qtra.simulate(controller, scenario)
    law = {"smc": sgn.Smc, "stsmc": sgn.Stsmc}[controller](res.gains)
    control = np.empty_like(res.control)
    for k in range(len(res.t)):
        r, rd, rdd = ref.reference(scenario, k * res.dt)
        control[k] = np.clip(law(res.measured[k], r, rd, rdd, res.dt), -ref.U_MAX, ref.U_MAX)
    np.testing.assert_allclose(res.control, control, rtol=0, atol=1e-10 if controller == "stsmc" else 1e-12)


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_smc_trajectories_match_the_numpy_reimplementation(scenario):
    res = qtra.simulate("smc", scenario)
    noise = res.measured - res.state if scenario == "noise" else None
    state, _ = ref.closed_loop(sgn.Smc(res.gains), scenario, res.dt, res.duration, noise)
    np.testing.assert_allclose(res.state, state, rtol=0, atol=1e-9)
