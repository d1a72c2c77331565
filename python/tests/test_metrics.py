"""docs/MODEL.md §7 metrics recomputed in numpy from the returned arrays equal the
metrics Rust streamed during the run."""

import numpy as np
import pytest
import qtra

DEG = np.pi / 180


def numpy_metrics(res):
    h, n = res.dt, len(res.t)
    T = n * h
    t = res.t
    ang, r = res.state[:, 0::2], res.reference[:, 0::2]
    e = ang - r
    ae = np.abs(e)
    a = np.array([3.0, 1.0, 2.0]) * DEG  # step size: the step, or the A term of tracking
    out = {}
    z = ang / a
    rise, settle, over = [], [], []
    for ch in range(3):
        i10 = np.flatnonzero(z[:, ch] >= 0.1)
        i90 = np.flatnonzero(z[:, ch] >= 0.9)
        rise.append(t[i90[0]] - t[i10[0]] if len(i10) and len(i90) else np.nan)
        outside = np.flatnonzero(ae[:, ch] > 0.02 * a[ch])
        if len(outside) == 0:
            settle.append(0.0)
        elif outside[-1] == n - 1:
            settle.append(np.nan)
        else:
            settle.append((outside[-1] + 1) * h)
        over.append(100 * max(0.0, (e[:, ch] * np.sign(a[ch])).max()) / a[ch])
    out["rise_time"], out["settling_time"], out["overshoot"] = rise, settle, over
    late = t >= T - 1 - h / 2
    after = t >= 1 - h / 2
    out["steady_state_error"] = ae[late].mean(axis=0)
    out["iae"] = h * ae.sum(axis=0)
    out["ise"] = h * (e**2).sum(axis=0)
    out["itae"] = h * (t[:, None] * ae).sum(axis=0)
    out["rms_error"] = np.sqrt((e**2).mean(axis=0))
    out["rms_error_after_1s"] = np.sqrt((e[after] ** 2).mean(axis=0))
    out["max_tracking_error_pct"] = 100 * ae[after].max(axis=0) / np.abs(r).max(axis=0)
    out["control_effort"] = h * (res.control**2).sum(axis=0)
    out["chattering"] = np.abs(np.diff(res.control, axis=0)).sum(axis=0) / T
    out["saturation_fraction"] = res.saturated.mean(axis=0)
    return out


@pytest.mark.parametrize("scenario", qtra.SCENARIOS)
@pytest.mark.parametrize("controller", qtra.CONTROLLERS)
def test_rust_metrics_equal_numpy_metrics_of_the_arrays(controller, scenario):
    res = qtra.simulate(controller, scenario, duration=6.0)
    mine = numpy_metrics(res)
    assert set(mine) == set(res.metrics) == set(qtra.METRICS)
    for name, value in mine.items():
        np.testing.assert_allclose(res.metrics[name], value, rtol=1e-9, atol=1e-13, err_msg=name)


def test_saturation_flags_agree_with_the_clamped_control():
    res = qtra.simulate("smc", "disturbance")
    u_max = np.array([12.0, 12.0, 4.0])
    at_limit = np.isclose(np.abs(res.control), u_max, rtol=0, atol=0)
    # A saturated channel sits exactly at its limit.
    assert np.all(at_limit[res.saturated])
