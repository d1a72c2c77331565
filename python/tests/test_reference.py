"""The Rust closed loop against an independent numpy re-implementation of
docs/MODEL.md (reference_model.py): same trajectories to 1e-9 rad."""

import numpy as np
import pytest
import qtra
import reference_model as ref

LAWS = {"smc_sat": ref.SmcSat, "dipid": ref.Dipid}


@pytest.mark.parametrize("scenario", ["step", "disturbance", "tracking", "noise"])
@pytest.mark.parametrize("controller", ["smc_sat", "dipid"])
def test_rust_closed_loop_matches_numpy_reimplementation(controller, scenario):
    res = qtra.simulate(controller, scenario)
    # The noise is Rust's seeded generator; the numpy loop adds the very same
    # n_k = measured − state, so everything downstream is re-computed.
    noise = res.measured - res.state if scenario == "noise" else None
    if noise is not None:
        assert np.abs(noise).max() <= 0.01 + 1e-15  # docs/MODEL.md §6: clipped to ±0.01
        assert np.abs(noise).max() > 0.005
    law = LAWS[controller]({k: v for k, v in res.gains.items()})
    state, control = ref.closed_loop(law, scenario, res.dt, res.duration, noise)
    assert state.shape == res.state.shape
    np.testing.assert_allclose(res.state, state, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.control, control, rtol=0, atol=1e-7)
    t = np.arange(len(res.t)) * res.dt
    np.testing.assert_array_equal(res.t, t)
    r = np.array([ref.reference(scenario, tk)[0] for tk in t[::97]])
    np.testing.assert_allclose(res.reference[::97, 0::2], r, rtol=0, atol=1e-15)


def test_numpy_model_matches_the_written_out_equations():
    """The matrix form of f(ω) in reference_model agrees with docs/MODEL.md §2's
    Stevens & Lewis constants (so the reference is not wrong in the same way)."""
    m = ref.Model()
    rng = np.random.default_rng(0)
    d = ref.IXX * ref.IZZ - ref.IXZ**2
    for _ in range(20):
        p, q, r = rng.normal(size=3)
        f1 = ((ref.IZZ * (ref.IYY - ref.IZZ) - ref.IXZ**2) * q * r
              + ref.IXZ * (ref.IXX - ref.IYY + ref.IZZ) * p * q) / d
        f2 = ((ref.IZZ - ref.IXX) * p * r - ref.IXZ * (p**2 - r**2)) / ref.IYY
        f3 = ((ref.IXX * (ref.IXX - ref.IYY) + ref.IXZ**2) * p * q
              - ref.IXZ * (ref.IXX - ref.IYY + ref.IZZ) * q * r) / d
        np.testing.assert_allclose(m.f(np.array([p, q, r])), [f1, f2, f3], rtol=1e-12, atol=1e-14)
