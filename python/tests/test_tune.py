"""tune: API shape, determinism across threads, the tuned gains run, errors."""

import numpy as np
import pytest
import qtra

SMALL = dict(particles=6, communities=2, iterations=3)


def test_tune_returns_gains_that_simulate_accepts():
    tr = qtra.tune("smc_sat", ("step",), **SMALL)
    assert set(tr.gains) == set(qtra.default_gains("smc_sat"))
    assert tr.history.ndim == 1 and np.all(np.diff(tr.history) <= 0)
    assert tr.best_fitness == tr.history[-1]
    assert 6 * 3 <= tr.evaluations <= 6 * 4 and tr.fitness == "closed_loop"
    res = qtra.simulate("smc_sat", "step", gains=tr.gains, duration=1.0)
    for k, v in tr.gains.items():
        np.testing.assert_array_equal(res.gains[k], v)


def test_same_seed_same_result_for_any_threads():
    a = qtra.tune("dipid", ("step",), seed=3, threads=1, **SMALL)
    b = qtra.tune("dipid", ("step",), seed=3, threads=2, **SMALL)
    assert a.best_fitness == b.best_fitness
    for k in a.gains:
        np.testing.assert_array_equal(a.gains[k], b.gains[k])


def test_eq28_fits_annsmc_networks():
    if "annsmc" not in qtra.CONTROLLERS:
        pytest.skip("annsmc not in this build")
    tr = qtra.tune("annsmc", ("disturbance",), fitness="eq28", **SMALL)
    assert tr.fitness == "eq28" and tr.gains["centers"].shape == (3, 4, 2)
    # The fit moves the networks, and only them, and beats the default ones
    # under the same eq. 28 cost (history is a running best: its first entry
    # could not be beaten by construction).
    default = qtra.default_gains("annsmc")
    moved = {k for k in default if not np.array_equal(default[k], tr.gains[k])}
    assert moved == {"centers", "widths", "weights"}, moved
    assert tr.best_fitness == tr.history[-1] < tr.default_fitness, (tr.best_fitness, tr.default_fitness)
    with pytest.raises(qtra.QtraError, match="eq28"):
        qtra.tune("smc", fitness="eq28", **SMALL)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(controller="nope"), "unknown controller 'nope'"),
        (dict(scenarios="step"), "scenarios must be a sequence of names"),
        (dict(scenarios=()), "at least one scenario"),
        (dict(scenarios=("hover",)), "unknown scenario 'hover'"),
        (dict(particles=0), "particles must be an integer"),
        (dict(particles=2.5), "particles must be an integer"),
        (dict(communities=0), "communities must be an integer"),
        (dict(communities=7), "communities must be <= particles"),
        (dict(iterations=0), "iterations must be an integer"),
        (dict(seed=-1), "seed must be an integer"),
        (dict(threads=0), "threads must be None or an integer >= 1"),
        (dict(fitness="itae"), "unknown fitness 'itae'"),
        (dict(progress="yes"), "progress must be True or False"),
    ],
)
def test_bad_tune_arguments_are_refused_naming_the_argument(kwargs, match):
    args = dict(controller="smc", scenarios=("step",), **SMALL)
    args.update(kwargs)
    with pytest.raises(qtra.QtraError, match=match):
        qtra.tune(args.pop("controller"), args.pop("scenarios"), **args)
