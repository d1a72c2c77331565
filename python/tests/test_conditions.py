"""Each controller's stability conditions (docs/MODEL.md §5) from Python, and
the tuning objective that keeps to them unless told not to."""

import pickle

import numpy as np
import pytest
import qtra


def test_every_controller_declares_conditions_with_a_source():
    for name in qtra.CONTROLLERS:
        conds = qtra.stability_conditions(name)
        assert conds, name
        assert {c["channel"] for c in conds} == {"roll", "pitch", "yaw"}
        for c in conds:
            assert c["source"] and c["name"]
            assert c["holds"] == (c["lhs"] > c["rhs"] or ("≥" in c["name"] and c["lhs"] >= c["rhs"]))


def test_smc_eta_against_case_3s_bound_and_a_gains_override():
    d = np.array([c["rhs"] for c in qtra.stability_conditions("smc")])
    # D = |a| + |b| + (1 − 1/1.1)·u_max/I of Table 1 (docs/MODEL.md §5).
    np.testing.assert_allclose(d, [0.8 + 12 / 4.568 / 11, 0.8 + 12 / 3.109 / 11, 0.5 + 4 / 2.796 / 11], rtol=1e-12)
    assert all(c["holds"] for c in qtra.stability_conditions("smc", {"eta": d * 1.01}))
    assert not any(c["holds"] for c in qtra.stability_conditions("smc", {"eta": d * 0.99}))
    # A heavier aircraft has a smaller torque-limited acceleration, so a smaller D.
    heavy = qtra.Aircraft(ixx=9.0, iyy=6.0, izz=5.5)
    d_heavy = np.array([c["rhs"] for c in qtra.stability_conditions("smc", aircraft=heavy)])
    assert np.all(d_heavy < d)


def test_a_cnnsmc_whose_network_outweighs_eta_costs_the_penalty():
    # H·W_max = 8 against η = 2 on every channel (the cnnsmc tuned before the
    # conditions had 4.4–28 against η < 0.04).
    big = {"w_max": [2.0, 2.0, 2.0], "eta": [2.0, 2.0, 2.0], "weights": np.zeros((3, 4))}
    conds = qtra.stability_conditions("cnnsmc", big)
    assert not any(c["holds"] for c in conds)
    p = qtra.TuningProblem("cnnsmc", ["step"])
    free = qtra.TuningProblem("cnnsmc", ["step"], constrained=False)
    assert p.constrained and not free.constrained
    x = p.x0.copy()
    for k in range(3):
        x[p.names.index(f"w_max[{k}]")] = np.log10(2.0)
        x[p.names.index(f"eta[{k}]")] = np.log10(2.0)
    conds = qtra.stability_conditions("cnnsmc", p.gains(x))
    violation = sum((c["rhs"] - c["lhs"]) / max(abs(c["lhs"]), abs(c["rhs"])) for c in conds)
    assert violation == pytest.approx(3 * 0.75, rel=1e-12)
    assert p(x) == pytest.approx(1e6 * (1 + violation), rel=1e-12)
    assert free(x) < 10.0
    # The boundary H·W_max = η is admitted (the condition is ≥).
    x[p.names.index("w_max[0]")] = np.log10(2.0 / 4)
    assert all(c["holds"] for c in qtra.stability_conditions("cnnsmc", p.gains(x)) if c["channel"] == "roll")


def test_constrained_travels_with_the_problem():
    free = qtra.TuningProblem("smc", ["step"], constrained=False)
    back = pickle.loads(pickle.dumps(free))
    assert not back.constrained
    assert "constrained=False" in repr(free)
    assert back(back.x0) == free(free.x0)


@pytest.mark.parametrize("bad", [0, 1, "yes", None.__class__])
def test_constrained_must_be_a_bool(bad):
    with pytest.raises(qtra.QtraError, match="constrained must be True or False"):
        qtra.TuningProblem("smc", ["step"], constrained=bad)


def test_bad_controller_and_gains_are_named():
    with pytest.raises(qtra.QtraError, match="controller"):
        qtra.stability_conditions("pid")
    with pytest.raises(qtra.QtraError, match="eta"):
        qtra.stability_conditions("smc", {"eta": [1.0, 2.0]})


def test_the_shipped_tuning_header_is_what_reproduce_tune_repeats():
    run = qtra.shipped_tuning()
    assert run["method"] == "mcbdcs" and run["evaluations"] % run["particles"] == 0
    assert set(run["scenarios"]) == set(qtra.SCENARIOS) and set(run["plants"]) == set(qtra.PLANTS)
    assert "qtra-tune" in run["command"]
    # The objective it names exists and is inside the conditions at the shipped gains.
    p = qtra.TuningProblem("smc", list(run["scenarios"]), plant="+".join(run["plants"]))
    assert p(p.x0) < 1e6
