"""allocate / effectiveness: the returned actuators really produce the
reported wrench through the reported matrix, within the reported limits."""

import numpy as np
import pytest
import qtra

HOVER = 6.25 * 9.81  # m·g, N


def methods():
    out = ["fast"]
    try:
        qtra.allocate([HOVER, 0, 0, 0], method="socp")
        out.append("socp")
    except qtra.QtraError as e:
        assert "socp" in str(e)
    return out


def check_consistent(res, failed=None):
    eff = qtra.effectiveness()
    T, g = res.thrusts, res.tilts
    v = np.concatenate([T * np.cos(g), T * np.sin(g)])
    full = eff["matrix"] @ v
    np.testing.assert_allclose(full[:4], res.achieved, rtol=0, atol=1e-9)
    assert abs(full[4]) < 1e-6  # Fx row held at zero
    tol = 1e-9
    working = [i for i in range(4) if i != failed]
    assert np.all(T[working] <= eff["thrust_max"] + tol)
    assert np.all(T[working] >= eff["thrust_min"] - tol)
    assert np.all(np.abs(g[working]) <= eff["tilt_max"] + tol)
    if failed is not None:
        assert T[failed] == 0.0


def test_effectiveness_shapes_and_names():
    eff = qtra.effectiveness()
    assert eff["matrix"].shape == (5, 8)
    assert eff["rows"] == ("Fz", "Mx", "My", "Mz", "Fx")
    assert eff["positions"].shape == (4, 3)
    assert eff["thrust_min"] < eff["thrust_max"]
    # Every vertical component contributes one newton of Fz.
    np.testing.assert_array_equal(eff["matrix"][0, :4], np.ones(4))


@pytest.mark.parametrize("method", methods())
def test_hover_with_small_moments_is_delivered_exactly(method):
    want = np.array([HOVER, 1.0, 0.5, 0.2])
    res = qtra.allocate(want, method=method)
    assert res.status == "solved" and res.method == method
    # The SOCP's small effort term biases its optimum off the exact wrench
    # (qtra-alloc docs); the fast allocator's pseudo-inverse is exact.
    tol = 1e-6 if method == "fast" else 1e-5 * np.abs(want).max()
    np.testing.assert_allclose(res.achieved, want, rtol=0, atol=tol)
    check_consistent(res)


@pytest.mark.parametrize("method", methods())
@pytest.mark.parametrize("failed", [0, 1, 2, 3])
def test_a_failed_rotor_produces_nothing(method, failed):
    res = qtra.allocate([HOVER, 0.5, 0.3, 0.1], method=method, failed_rotor=failed)
    assert res.failed_rotor == failed
    check_consistent(res, failed)


@pytest.mark.parametrize("method", methods())
def test_an_impossible_wrench_saturates_within_the_limits(method):
    want = np.array([3 * HOVER, 30.0, 0.5, 0.2])
    res = qtra.allocate(want, method=method)
    assert res.status in ("saturated", "fallback")
    np.testing.assert_allclose(res.undelivered, want - res.achieved, atol=1e-9)
    assert np.abs(res.undelivered).max() > 1.0
    check_consistent(res)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(wrench=[1, 2, 3]), r"wrench must have shape \(4,\)"),
        (dict(wrench=np.ones((2, 2))), r"wrench must have shape \(4,\)"),
        (dict(wrench=[1, 2, 3, np.nan]), r"wrench\[3\] must be finite, got NaN"),
        (dict(wrench=[1, 2, 3, np.inf]), r"wrench\[3\] must be finite"),
        (dict(wrench="abcd"), "wrench must be a sequence of numbers"),
        (dict(wrench=None), "wrench must be a sequence of real numbers"),
        (dict(method="cvx"), "unknown method 'cvx'; expected one of: socp, fast"),
        (dict(method=None), "method must be a str"),
        (dict(failed_rotor=4), "failed_rotor must be None or a rotor index 0-3, got 4"),
        (dict(failed_rotor=-1), "failed_rotor must be None or a rotor index 0-3, got -1"),
        (dict(failed_rotor=1.0), "failed_rotor must be None or a rotor index 0-3, got 1.0"),
        (dict(failed_rotor="0"), "failed_rotor must be None or a rotor index"),
    ],
)
def test_bad_allocate_arguments_are_refused_naming_the_argument(kwargs, match):
    args = dict(wrench=[HOVER, 0, 0, 0], method="fast")
    args.update(kwargs)
    with pytest.raises(qtra.QtraError, match=match):
        qtra.allocate(args.pop("wrench"), **args)
