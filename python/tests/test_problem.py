"""qtra.TuningProblem: the closed-loop cost of qtra.tune as an object any
optimizer calls (docs/API.md); pycma runs on it unchanged."""

import threading
import time

import cma
import numpy as np
import pytest
import qtra


def inside(p, n, seed=0):
    lo, hi = p.bounds
    return lo + np.random.default_rng(seed).random((n, p.dim)) * (hi - lo)


@pytest.mark.parametrize("controller", qtra.CONTROLLERS)
def test_every_controller_has_named_coordinates_a_box_and_its_shipped_gains_as_x0(controller):
    p = qtra.TuningProblem(controller, ["step"])
    lo, hi = p.bounds
    assert p.dim == len(p.names) == lo.shape[0] == hi.shape[0] == p.x0.shape[0] > 0
    assert len(set(p.names)) == p.dim and all("[" in n for n in p.names)
    assert np.all(lo < hi) and np.all(lo <= p.x0) and np.all(p.x0 <= hi)
    shipped = qtra.default_gains(controller)
    g = p.gains(p.x0)
    assert set(g) == set(shipped)
    for k, v in shipped.items():
        assert g[k].shape == v.shape, k
        np.testing.assert_allclose(g[k], v, rtol=1e-12, err_msg=k)
    qtra.simulate(controller, "step", duration=0.2, gains=g)


def test_the_repr_and_the_attributes_say_what_the_problem_is():
    p = qtra.TuningProblem("smc_sat", ("step", "noise"), plant="rigid_body")
    assert repr(p) == (
        "TuningProblem(controller='smc_sat', scenarios=('step', 'noise'), plant='rigid_body', constrained=True, dim=9)"
    )
    assert (p.controller, p.scenarios, p.plant) == ("smc_sat", ("step", "noise"), "rigid_body")
    assert qtra.TuningProblem("smc", ["step"]).plant == "nominal"
    assert p.names[:3] == ["c[0]", "c[1]", "c[2]"]
    # x0 is a fresh array each time: writing to it changes nothing.
    p.x0[0] = 99.0
    assert p.x0[0] != 99.0


def test_evaluate_is_bit_identical_to_one_call_per_row_on_any_threads():
    p = qtra.TuningProblem("smc_sat", ["step", "disturbance"])
    X = np.vstack([p.x0, inside(p, 5)])
    one = np.array([p(x) for x in X])
    assert np.all(np.isfinite(one)) and len(set(one.tolist())) == len(one)
    for threads in (1, 2, None):
        many = p.evaluate(X, threads=threads)
        assert many.shape == (len(X),)
        assert many.tobytes() == one.tobytes(), threads
    assert p.evaluate(np.empty((0, p.dim))).shape == (0,)


def test_evaluate_releases_the_gil():
    # Unconstrained: every point is flown (outside the stability conditions a
    # point costs the penalty without a run, too fast to time).
    p = qtra.TuningProblem("smc_sat", ["step", "noise", "disturbance", "tracking"], constrained=False)
    X = inside(p, 8)
    done = threading.Event()
    ticks = 0

    def work():
        p.evaluate(X, threads=1)
        done.set()

    t = threading.Thread(target=work)
    t0 = time.perf_counter()
    t.start()
    while not done.is_set():
        ticks += 1
    t.join()
    # 32 runs of 10 s take tens of ms; with the GIL held this loop would not run.
    assert time.perf_counter() - t0 > 0.01
    assert ticks > 1000, ticks


def test_tune_runs_mcbdcs_on_exactly_this_cost():
    tr = qtra.tune("smc_sat", ["step"], particles=8, communities=2, iterations=2, seed=1)
    p = qtra.TuningProblem("smc_sat", ["step"])
    assert tr.x.shape == (p.dim,)
    assert p(tr.x) == tr.best_fitness
    assert p.evaluate(tr.x[None, :])[0] == tr.best_fitness
    g = p.gains(tr.x)
    for k, v in tr.gains.items():
        assert g[k].tobytes() == v.tobytes(), k


def test_the_rigid_body_cost_flies_the_rigid_body():
    nominal = qtra.TuningProblem("smc_sat", ["step"], constrained=False)
    rigid = qtra.TuningProblem("smc_sat", ["step"], plant="rigid_body", constrained=False)
    a, b = nominal(nominal.x0), rigid(rigid.x0)
    assert np.isfinite(a) and np.isfinite(b) and a != b


def test_pycma_fmin2_runs_on_the_problem_unchanged():
    p = qtra.TuningProblem("smc_sat", ["step"])
    lo, hi = p.bounds
    opts = {"bounds": [lo, hi], "maxfevals": 40, "seed": 3, "verbose": -9}
    x, es = cma.fmin2(p, p.x0, 0.3, opts)
    assert np.all(lo <= x) and np.all(x <= hi)
    assert es.result.fbest == p(es.result.xbest) and np.isfinite(es.result.fbest)


def test_pycma_ask_and_tell_runs_on_evaluate():
    p = qtra.TuningProblem("smc", ["step"])
    lo, hi = p.bounds
    es = cma.CMAEvolutionStrategy(p.x0, 0.3, {"bounds": [lo, hi], "seed": 5, "verbose": -9, "popsize": 6})
    best = np.inf
    for _ in range(3):
        X = es.ask()
        f = p.evaluate(X)
        assert np.all(np.isfinite(f))
        es.tell(X, f.tolist())
        best = min(best, f.min())
    assert es.result.evaluations == 18 and es.result.fbest == best


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p: p([1.0, 2.0]), r"x must have shape \(6,\)"),
        (lambda p: p(np.zeros((1, 6))), r"x must have shape \(6,\).*got shape \(1, 6\)"),
        (lambda p: p("abc"), "x must be a sequence of numbers"),
        (lambda p: p(np.where(np.arange(6) == 2, np.nan, p.x0)), r"x\[2\] \(c\[2\]\) must be finite, got NaN"),
        (lambda p: p(p.bounds[1] + 1.0), r"x\[0\] \(c\[0\]\) must be inside the box"),
        (lambda p: p.gains(p.bounds[0] - 1e-9), r"x\[0\] \(c\[0\]\) must be inside the box"),
        (lambda p: p.evaluate(p.x0), r"X must have shape \(n, 6\).*got shape \(6,\)"),
        (lambda p: p.evaluate(np.zeros((2, 5))), r"X must have shape \(n, 6\)"),
        (lambda p: p.evaluate(np.vstack([p.x0, p.x0 + 1e3])), r"X\[1, 0\] \(c\[0\]\) must be inside the box"),
        (lambda p: p.evaluate(np.full((1, 6), np.inf)), r"X\[0, 0\] \(c\[0\]\) must be finite"),
        (lambda p: p.evaluate(p.x0[None, :], threads=0), "threads must be None or an integer >= 1"),
    ],
)
def test_bad_points_are_refused_naming_the_argument(call, match):
    p = qtra.TuningProblem("smc", ["step"])
    with pytest.raises(qtra.QtraError, match=match):
        call(p)


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("pid", ["step"]), {}, "unknown controller 'pid'"),
        (("smc", "step"), {}, "scenarios must be a sequence of names"),
        (("smc", []), {}, "scenarios must name at least one"),
        (("smc", ["gust"]), {}, "unknown scenario 'gust'"),
        (("smc", ["step"]), {"plant": "rigid"}, "unknown plant 'rigid'"),
        (("smc", ["step"]), {"plant": 3}, "plant must be a str"),
    ],
)
def test_bad_problems_are_refused_naming_the_argument(args, kwargs, match):
    with pytest.raises(qtra.QtraError, match=match):
        qtra.TuningProblem(*args, **kwargs)


def test_tune_of_a_problem_minimises_its_own_cost_plant_included():
    p = qtra.TuningProblem("smc_sat", ["step"], plant="rigid_body")
    tr = qtra.tune(p, particles=8, communities=2, iterations=2, seed=2)
    assert tr.controller == "smc_sat" and tr.evaluations == 16
    assert p(tr.x) == tr.best_fitness
    # The nominal problem's tune is another run with another cost.
    nominal = qtra.tune("smc_sat", particles=8, communities=2, iterations=2, seed=2)
    assert qtra.TuningProblem("smc_sat", ["step"])(nominal.x) == nominal.best_fitness
    assert nominal.best_fitness != tr.best_fitness


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p: qtra.tune(p, ["step"]), "scenarios must be None when controller is a TuningProblem"),
        (lambda p: qtra.tune(p, fitness="eq28"), "not a TuningProblem's cost"),
        (lambda p: qtra.tune(3), "controller must be a name, one of: annsmc.*or a qtra.TuningProblem"),
    ],
)
def test_tune_refuses_what_a_problem_already_fixes(call, match):
    with pytest.raises(qtra.QtraError, match=match):
        call(qtra.TuningProblem("smc", ["step"]))


def test_a_problem_pickles_to_the_same_cost():
    import pickle

    p = qtra.TuningProblem("stsmc", ["step", "tracking"], plant="rigid_body")
    q = pickle.loads(pickle.dumps(p))
    assert repr(q) == repr(p) and q.names == p.names
    assert q(p.x0) == p(p.x0)
