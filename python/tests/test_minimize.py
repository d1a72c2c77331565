"""minimize: API shape, determinism across threads, Python callables, errors."""

import numpy as np
import pytest
import qtra

FUNCTIONS = ("sphere", "rosenbrock", "rastrigin", "ackley", "griewank")


METHODS = ("mcbdcs", "pso", "cmaes", "bipop-cmaes", "acmaes", "bipop-acmaes", "acmaes-transform")


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", FUNCTIONS)
def test_builtin_functions_improve_and_report_their_budget(name, method):
    r = qtra.minimize(name, 5, evaluations=4000, method=method, seed=1)
    assert r.x.shape == (5,) and r.x.dtype == np.float64
    assert r.evaluations == 4000 and r.method == method
    assert np.all(np.abs(r.x) <= 5.12)
    h = r.history
    assert h.ndim == 1 and len(h) in (r.iterations, r.iterations + 1)
    assert len(r.history_evaluations) == len(h) and r.history_evaluations[-1] == r.evaluations
    assert np.all(np.diff(h) <= 0)  # the best never gets worse
    assert h[-1] == r.fun and r.fun < h[0]


def test_same_seed_same_result_for_any_threads():
    a = qtra.minimize("rastrigin", 10, evaluations=5000, seed=7, threads=1)
    b = qtra.minimize("rastrigin", 10, evaluations=5000, seed=7, threads=2)
    c = qtra.minimize("rastrigin", 10, evaluations=5000, seed=7)
    assert a.fun == b.fun == c.fun
    np.testing.assert_array_equal(a.x, b.x)
    d = qtra.minimize("rastrigin", 10, evaluations=5000, seed=8)
    assert d.fun != a.fun


@pytest.mark.parametrize("method", METHODS)
def test_every_method_gives_the_same_result_on_1_and_2_threads(method):
    # A Python callable, so that candidates go through the pool's workers.
    f = qtra.BenchmarkFunction("ackley", 6, seed=4)
    a = qtra.minimize(lambda x: f(x), 6, bounds=f.bounds, evaluations=1500, method=method, seed=3, threads=1)
    b = qtra.minimize(lambda x: f(x), 6, bounds=f.bounds, evaluations=1500, method=method, seed=3, threads=2)
    assert a.fun == b.fun and a.evaluations == b.evaluations == 1500
    np.testing.assert_array_equal(a.history, b.history)
    # The native path agrees with the callable bit for bit.
    c = qtra.minimize(f, 6, evaluations=1500, method=method, seed=3)
    assert c.fun == a.fun


@pytest.mark.parametrize("name", FUNCTIONS)
def test_benchmark_functions_plain_and_shifted_rotated(name):
    plain = qtra.BenchmarkFunction(name, 7)
    assert plain.seed is None and plain.dim == 7 and plain.name == name
    assert plain(plain.optimum) == pytest.approx(0.0, abs=1e-12)
    g = qtra.BenchmarkFunction(name, 7, seed=11)
    lo, hi = g.bounds
    np.testing.assert_array_equal(lo, plain.bounds[0])
    assert np.all(g.optimum > lo) and np.all(g.optimum < hi)
    assert g(g.optimum) == pytest.approx(0.0, abs=1e-12)
    assert g(plain.optimum) > 1e-3  # the optimum moved off the plain one
    assert not np.allclose(g.optimum, qtra.BenchmarkFunction(name, 7, seed=12).optimum)
    assert repr(g) == f'BenchmarkFunction("{name}", 7, seed=11)'
    # The plain one on its own box is the named function on that box.
    a = qtra.minimize(plain, 7, evaluations=800, seed=1)
    b = qtra.minimize(name, 7, bounds=(lo[0], hi[0]), evaluations=800, seed=1)
    assert a.fun == b.fun


def test_benchmark_function_misuse_is_refused_by_name():
    with pytest.raises(qtra.QtraError, match="unknown name 'himmelblau'; expected one of: sphere"):
        qtra.BenchmarkFunction("himmelblau", 2)
    with pytest.raises(qtra.QtraError, match="dim must be an integer"):
        qtra.BenchmarkFunction("sphere", 0)
    with pytest.raises(qtra.QtraError, match="seed must be an integer"):
        qtra.BenchmarkFunction("sphere", 2, seed=-1)
    f = qtra.BenchmarkFunction("sphere", 3, seed=0)
    with pytest.raises(qtra.QtraError, match="x must have dim=3 values, got 2"):
        f([1.0, 2.0])
    with pytest.raises(qtra.QtraError, match="bounds must be None for a BenchmarkFunction"):
        qtra.minimize(f, 3, bounds=(-1, 1), evaluations=100)
    with pytest.raises(qtra.QtraError, match="dim must be the BenchmarkFunction's dimension 3, got 4"):
        qtra.minimize(f, 4, evaluations=100)


def _pycma_median_evaluations(cma, f, n, lo, hi):
    """pycma's defaults from x0 uniform in the box (seeds 0-10; pycma's own
    1-11), sigma0 = 0.3 of the box: the median evaluations to f < 1e-10."""
    needed = []
    for seed in range(11):
        x0 = np.random.default_rng(seed).uniform(lo, hi, n)
        opts = {"bounds": [lo, hi], "seed": seed + 1, "ftarget": 1e-10, "verbose": -9, "maxfevals": 40000}
        es = cma.CMAEvolutionStrategy(x0, 0.3 * (hi - lo), opts)
        es.optimize(f)
        assert es.result.fbest < 1e-10
        needed.append(es.result.evaluations)
    return np.median(needed)


def _median_evaluations(function, n, lo, hi, method, evaluations):
    """qtra.minimize's median over seeds 0-10 of the evaluations to f < 1e-10."""
    needed = []
    for seed in range(11):
        r = qtra.minimize(function, n, bounds=(lo, hi), evaluations=evaluations, method=method, seed=seed)
        h, e = r.history, r.history_evaluations
        assert h[-1] < 1e-10, (method, seed, h[-1])
        needed.append(int(e[np.argmax(h < 1e-10)]))
    return np.median(needed)


def test_cmaes_converges_on_the_sphere_as_fast_as_pycma():
    """The step-size and covariance adaptation of Hansen's CMA-ES: on the
    10-D sphere from a uniform point with sigma0 = 0.3 of the box, the median
    number of evaluations to f < 1e-10 over 11 seeds is pycma's within 15 %."""
    cma = pytest.importorskip("cma")
    theirs = _pycma_median_evaluations(cma, lambda x: float(np.sum(np.asarray(x) ** 2)), 10, -5.0, 5.0)
    ours = _median_evaluations("sphere", 10, -5.0, 5.0, "cmaes", 20000)
    assert ours == pytest.approx(theirs, rel=0.15), (ours, theirs)


def test_acmaes_learns_the_ellipsoid_about_as_fast_as_pycma():
    """pycma's covariance learning (the active update, its c_mu): on the
    10-D ellipsoid (condition 1e6) "acmaes" needs fewer evaluations to
    f < 1e-10 than "cmaes", and its median over 11 seeds is within 15 % of
    pycma's (measured 4 480 against 4 190, docs/optimizers.md)."""
    cma = pytest.importorskip("cma")
    n = 10
    scale = 10.0 ** (6.0 * np.arange(n) / (n - 1))

    def ellipsoid(x):
        return float(np.sum(scale * np.asarray(x) ** 2))

    theirs = _pycma_median_evaluations(cma, ellipsoid, n, -5.0, 5.0)
    active = _median_evaluations(ellipsoid, n, -5.0, 5.0, "acmaes", 8000)
    passive = _median_evaluations(ellipsoid, n, -5.0, 5.0, "cmaes", 8000)
    assert active < 0.85 * passive, (active, passive)
    assert active == pytest.approx(theirs, rel=0.15), (active, theirs)


def test_acmaes_transform_converges_onto_the_bounds_about_as_fast_as_pycma():
    """An optimum with five of ten coordinates on the upper bound (like
    dipid's tuning optimum): pycma's default bound transformation maps an
    interior point of its search space there, where the penalty of "acmaes"
    keeps the samples inside and converges slowly (median evaluations to
    f < 1e-10: 2 010 against 3 880, pycma 2 040)."""
    cma = pytest.importorskip("cma")

    def f(x):
        x = np.asarray(x)
        return float(np.sum((x[:5] - 7.0) ** 2 - 4.0) + np.sum((x[5:] - 1.0) ** 2))

    theirs = _pycma_median_evaluations(cma, f, 10, -5.0, 5.0)
    transform = _median_evaluations(f, 10, -5.0, 5.0, "acmaes-transform", 20000)
    penalty = _median_evaluations(f, 10, -5.0, 5.0, "acmaes", 20000)
    assert transform < 0.6 * penalty, (transform, penalty)
    assert transform == pytest.approx(theirs, rel=0.15), (transform, theirs)


def test_a_python_callable_agrees_with_the_builtin_of_the_same_function():
    sphere = lambda x: float(np.sum(x * x))  # noqa: E731
    py = qtra.minimize(sphere, 4, evaluations=3000, seed=2, threads=2)
    rs = qtra.minimize("sphere", 4, evaluations=3000, seed=2)
    assert py.fun == pytest.approx(rs.fun, rel=1e-12, abs=1e-300)
    np.testing.assert_allclose(py.x, rs.x, rtol=1e-12)
    assert py.fun < 1e-6


def test_per_dimension_bounds_are_respected():
    lo, hi = np.array([1.0, -2.0, 0.5]), np.array([2.0, -1.0, 0.75])
    seen = []

    def f(x):
        seen.append(x.copy())
        return float(np.sum(x**2))

    r = qtra.minimize(f, 3, bounds=(lo, hi), evaluations=600, threads=1)
    seen = np.array(seen)
    assert np.all(seen >= lo) and np.all(seen <= hi)
    np.testing.assert_allclose(r.x, [1.0, -1.0, 0.5], atol=1e-3)


def test_an_exception_in_the_callable_is_raised_and_stops_the_run():
    calls = []

    def f(x):
        calls.append(1)
        if len(calls) > 50:
            raise ZeroDivisionError("boom")
        return 1.0

    with pytest.raises(ZeroDivisionError, match="boom"):
        qtra.minimize(f, 3, evaluations=100000)
    assert len(calls) < 2000  # stopped soon after, not at the budget


@pytest.mark.parametrize("ret", ["a", None, [1.0], True, 1j])
def test_a_callable_returning_a_non_number_is_a_qtra_error(ret):
    with pytest.raises(qtra.QtraError, match="function must return a real number"):
        qtra.minimize(lambda x: ret, 3, evaluations=200)


def test_a_nan_returning_callable_ranks_worst_but_does_not_fail():
    r = qtra.minimize(lambda x: float("nan") if x[0] > 0 else float(np.sum(x**2)), 2, evaluations=2000)
    assert np.isfinite(r.fun) and r.x[0] <= 0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(function="foo"), "unknown function 'foo'"),
        (dict(bounds=(1.0, 1.0)), "bounds must have hi > lo"),
        (dict(function=3), "function must be a callable"),
        (dict(dim=0), r"dim must be an integer in \[1, 10000\], got 0"),
        (dict(dim=2.5), "dim must be an integer"),
        (dict(dim="3"), "dim must be an integer"),
        (dict(bounds=(1.0, 0.0)), "bounds.hi"),
        (dict(bounds=(0.0,)), "bounds must be a pair"),
        (dict(bounds="ab"), "bounds must be a pair"),
        (dict(bounds=(0.0, np.inf)), "must be finite"),
        (dict(bounds=([0, 0], [1, 1, 1])), "bounds lo must have 1 or dim=3 values, got 2"),
        (dict(evaluations=0), "evaluations must be an integer"),
        (dict(evaluations=1.5), "evaluations must be an integer"),
        (dict(method="ga"), "unknown method 'ga'; expected one of: mcbdcs, pso"),
        (dict(seed=-1), "seed must be an integer"),
        (dict(threads=0), "threads must be None or an integer >= 1"),
    ],
)
def test_bad_minimize_arguments_are_refused_naming_the_argument(kwargs, match):
    args = dict(function="sphere", dim=3, evaluations=100)
    args.update(kwargs)
    with pytest.raises(qtra.QtraError, match=match):
        qtra.minimize(args.pop("function"), args.pop("dim"), **args)


def test_minimize_works_in_a_forked_child():
    import os

    if not hasattr(os, "fork"):
        pytest.skip("needs os.fork")
    parent = qtra.minimize("sphere", 4, evaluations=1000, seed=1)  # the pool is used before the fork
    pid = os.fork()
    if pid == 0:
        ok = False
        try:
            ok = qtra.minimize("sphere", 4, evaluations=1000, seed=1).fun == parent.fun
        finally:
            os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
