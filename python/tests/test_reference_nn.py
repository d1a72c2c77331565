"""The paper's controller (annsmc) and its classical NN-SMC baseline (cnnsmc)
against an independent numpy implementation of docs/MODEL.md §5
(reference_nn.py), with the shipped gains and with the spec's defaults.

Both are judged step by step: fed the Rust run's measurements and
references, the reference law gives the same torque (and, for annsmc, the
same μ_N) to 1e-12 at every step. Their closed loops can amplify rounding:
cnnsmc's switching feeds a weight adaptation as fast as γ = 2000 (a 1e-16
difference grows to 1e-3 rad over 10 s with the defaults), and the shipped
annsmc's loop grows it by ~1e8 in 10 s (README, rounding growth), so whole
free-running trajectories are compared only where they do not: annsmc with
the spec's defaults, to 1e-9 rad.
"""

import numpy as np
import pytest
import qtra
import reference_model as ref
import reference_nn as nn

SCENARIOS = ["step", "noise", "disturbance", "tracking"]
GAINS = {"shipped": lambda name: None, "defaults": lambda name: nn.DEFAULTS[name]()}


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("gains", sorted(GAINS))
def test_annsmc_torques_match_the_numpy_reimplementation_step_by_step(gains, scenario):
    res = qtra.simulate("annsmc", scenario, gains=GAINS[gains]("annsmc"))
    law = nn.Annsmc(res.gains)
    control, mu = np.empty_like(res.control), np.empty_like(res.mu)
    for k in range(len(res.t)):
        r, rd, rdd = ref.reference(scenario, k * res.dt)
        control[k] = np.clip(law(res.measured[k], r, rd, rdd, res.dt), -ref.U_MAX, ref.U_MAX)
        mu[k] = law.mu
    np.testing.assert_allclose(res.control, control, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.mu, mu, rtol=0, atol=1e-12)
    assert res.mu.min() >= 0.0  # eq (26) needs μ_N ≥ 0


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_annsmc_trajectories_with_the_spec_defaults_match_the_numpy_reimplementation(scenario):
    res = qtra.simulate("annsmc", scenario, gains=nn.DEFAULTS["annsmc"]())
    noise = res.measured - res.state if scenario == "noise" else None
    law = nn.Annsmc(res.gains)
    mu = []

    def recording(*args):
        u = law(*args)
        mu.append(law.mu.copy())
        return u

    state, control = ref.closed_loop(recording, scenario, res.dt, res.duration, noise)
    np.testing.assert_allclose(res.state, state, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.control, control, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.mu, np.array(mu), rtol=0, atol=1e-9)


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("gains", sorted(GAINS))
def test_cnnsmc_torques_match_the_numpy_reimplementation_step_by_step(gains, scenario):
    res = qtra.simulate("cnnsmc", scenario, gains=GAINS[gains]("cnnsmc"))
    law = nn.Cnnsmc(res.gains)
    control = np.empty_like(res.control)
    for k in range(len(res.t)):
        r, rd, rdd = ref.reference(scenario, k * res.dt)
        control[k] = np.clip(law(res.measured[k], r, rd, rdd, res.dt), -ref.U_MAX, ref.U_MAX)
    np.testing.assert_allclose(res.control, control, rtol=0, atol=1e-12)
    r = np.array([ref.reference(scenario, k * res.dt)[0] for k in range(0, len(res.t), 101)])
    np.testing.assert_allclose(res.reference[::101, 0::2], r, rtol=0, atol=1e-15)
    # The estimate ℜ̂ is logged in the integrator slot; the projection bounds it.
    assert np.all(np.abs(res.integrator) <= law.g["w_max"] * nn.H + 1e-12)


def test_the_spec_defaults_are_a_complete_and_valid_gain_set():
    """Every key the controllers declare, nothing else, and what the shipped
    file holds for the fixed annsmc parameters equals the spec's defaults."""
    for name in ("annsmc", "cnnsmc"):
        declared = {p["name"] for p in qtra.gain_parameters(name)}
        assert set(nn.DEFAULTS[name]()) == declared
    shipped, spec = qtra.default_gains("annsmc"), nn.annsmc_defaults()
    for key in ("gamma", "kappa", "margin", "lambda", "w_max", "mu_max", "tau_s", "rho"):
        np.testing.assert_array_equal(shipped[key], spec[key], err_msg=key)
