"""A tuning objective over both plants (the shipped gains' objective)."""

import pickle

import pytest
import qtra


def test_both_plants_average_the_two_costs():
    one = {p: qtra.TuningProblem("smc_sat", ["step"], plant=p) for p in qtra.PLANTS}
    both = qtra.TuningProblem("smc_sat", ["step"], plant="nominal+rigid_body")
    assert both.plant == "nominal+rigid_body"
    x = both.x0
    assert both(x) == pytest.approx(0.5 * (one["nominal"](x) + one["rigid_body"](x)), rel=1e-12)
    back = pickle.loads(pickle.dumps(both))
    assert back.plant == both.plant and back(x) == both(x)


@pytest.mark.parametrize("bad", ["nominal+", "nominal+nominal", "rigid", "nominal+rigid"])
def test_a_bad_plant_list_is_named(bad):
    with pytest.raises(qtra.QtraError, match="plant"):
        qtra.TuningProblem("smc_sat", ["step"], plant=bad)
