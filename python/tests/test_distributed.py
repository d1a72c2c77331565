"""The distributed engine (qtra.distributed, docs/distributed.md): the same
answer, bit for bit, locally, on a local two-CPU Ray cluster and on process
and thread pools, for any chunking; every result type pickles into an equal
object; a worker killed mid-campaign is retried and changes nothing; a chunk
that fails deterministically raises its own error once."""

import concurrent.futures as cf
import multiprocessing
import os
import pickle

import numpy as np
import pytest
import qtra
import ray
import ray_faults
from qtra import distributed

# Short runs: the equality does not depend on their length, the CI time does.
RUNS = dict(duration=1.0, after=0.5)
M = 23  # odd, prime: no chunk size below divides it


def campaign(**kw):
    rng = np.random.default_rng(7)
    return qtra.simulate_many(
        "smc_sat", "step", seeds=rng.integers(0, 2**63, M, dtype=np.uint64),
        inertia_scale=rng.uniform(0.7, 1.3, M), **RUNS, **kw,
    )


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR", log_to_driver=False)
    ray.cloudpickle.register_pickle_by_value(ray_faults)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def local():
    return campaign()


def same_batch(a, b):
    """Every array and metric equal, element for element (and by __eq__)."""
    assert np.array_equal(a.seeds, b.seeds) and np.array_equal(a.inertia_scale, b.inertia_scale)
    assert np.array_equal(a.max_error_after, b.max_error_after, equal_nan=True)
    assert list(a.metrics) == list(b.metrics)
    for k in a.metrics:
        assert np.array_equal(a.metrics[k], b.metrics[k], equal_nan=True), k
    assert (a.controller, a.scenario, a.plant, a.after) == (b.controller, b.scenario, b.plant, b.after)
    assert a == b


# -- pickling ---------------------------------------------------------------


@pytest.mark.parametrize("plant", ["nominal", "rigid_body"])
def test_sim_result_pickles_into_an_equal_read_only_result(plant):
    r = qtra.simulate("smc_sat", "step", plant=plant, duration=0.3)
    back = pickle.loads(pickle.dumps(r, protocol=5))
    assert back == r and back is not r
    assert (back.rotor_speed is None) == (plant == "nominal")
    assert np.array_equal(back.state, r.state) and back.metrics.keys() == r.metrics.keys()
    assert not back.state.flags.writeable and not back.metrics["iae"].flags.writeable
    # Equality can fail: another seed is another record.
    assert qtra.simulate("smc_sat", "step", plant=plant, duration=0.3, seed=1) != r


def test_python_controller_results_pickle_with_their_nan_columns():
    r = qtra.simulate(lambda t, m, ref: [0.0, 0.0, 0.0], "step", duration=0.2)
    back = pickle.loads(pickle.dumps(r))
    assert back.controller == "python" and np.isnan(back.sliding).all() and back == r


def test_batch_and_tune_results_and_aircraft_pickle(local):
    assert pickle.loads(pickle.dumps(local)) == local
    assert local != campaign(gains={**qtra.default_gains("smc_sat"), "eta": [1.0, 1.0, 1.0]})
    t = qtra.tune("smc_sat", particles=6, communities=2, iterations=2)
    back = pickle.loads(pickle.dumps(t))
    assert back == t and back.elapsed == t.elapsed and np.array_equal(back.history, t.history)
    a = qtra.Aircraft(ixx=0.05)
    assert pickle.loads(pickle.dumps(a)) == a


def test_result_arrays_travel_out_of_band_as_ray_sends_them(local):
    # Protocol 5 with a buffer callback is how Ray serialises: every array is
    # a buffer handed over as it is (zero-copy in the object store), and the
    # pickle stream keeps only the small rest.
    buffers = []
    data = pickle.dumps(local, protocol=5, buffer_callback=buffers.append)
    arrays = 2 + 1 + len(local.metrics)  # seeds, inertia_scale, max_error_after, metrics
    assert len(buffers) == arrays
    assert sum(b.raw().nbytes for b in buffers) == M * (8 + 8 + 24 * (1 + len(local.metrics)))
    assert len(data) < 2000
    assert pickle.loads(data, buffers=buffers) == local


def test_a_corrupt_state_is_refused_naming_the_field(local):
    state = local.__reduce__()[1][0]
    with pytest.raises(qtra.QtraError, match=r"state\['seeds'\] must be an \(M,\) uint64 array"):
        qtra.BatchResult._from_state({**state, "seeds": state["seeds"].astype(np.int64)})
    with pytest.raises(qtra.QtraError, match=r"max_error_after.*must have 23 rows"):
        qtra.BatchResult._from_state({**state, "max_error_after": state["max_error_after"][:5]})
    with pytest.raises(qtra.QtraError, match="unknown state\\['controller'\\] 'pid'"):
        qtra.BatchResult._from_state({**state, "controller": "pid"})
    with pytest.raises(qtra.QtraError, match="field 'after'"):
        qtra.BatchResult._from_state({k: v for k, v in state.items() if k != "after"})


# -- the same answer everywhere ------------------------------------------------


def test_chunks_in_process_give_the_local_bits(local):
    for size in (1, 2, 5, M - 1, M, 1000):
        same_batch(campaign(chunk_size=size), local)


def test_a_shared_seed_or_scale_is_shared_by_every_chunk():
    one = qtra.simulate_many("smc_sat", "step", seeds=3, inertia_scale=[0.9, 1.0, 1.1, 1.2, 1.3], **RUNS)
    same_batch(qtra.simulate_many("smc_sat", "step", seeds=3, inertia_scale=[0.9, 1.0, 1.1, 1.2, 1.3],
                                  chunk_size=2, executor=cf.ThreadPoolExecutor(2), **RUNS), one)


def test_ray_gives_the_local_bits_for_any_chunking(cluster, local):
    same_batch(campaign(executor="ray"), local)  # the default: one chunk of all 23
    for size in (M - 1, 7, 4, 1):
        same_batch(campaign(executor="ray", chunk_size=size), local)
    same_batch(campaign(executor=distributed.RayExecutor(num_cpus=2), chunk_size=10), local)


def test_process_and_thread_pools_give_the_local_bits(local):
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        same_batch(campaign(executor=pool, chunk_size=5), local)
    with cf.ThreadPoolExecutor(3) as pool:
        same_batch(campaign(executor=pool, chunk_size=3, threads=1), local)


def test_tune_on_ray_equals_the_local_run(cluster):
    kw = dict(particles=9, communities=3, iterations=4, seed=5)
    here = qtra.tune("smc_sat", **kw)
    there = qtra.tune("smc_sat", executor="ray", **kw)
    assert there == here
    assert there.best_fitness == here.best_fitness and np.array_equal(there.x, here.x)
    assert np.array_equal(there.history, here.history) and there.evaluations == here.evaluations
    # A TuningProblem's own cost, split finer than a community.
    problem = qtra.TuningProblem("smc_sat", ("step", "tracking"))
    assert qtra.tune(problem, executor="ray", chunk_size=2, **kw) == qtra.tune(problem, **kw)


def test_tune_by_name_rebuilds_the_cost_of_the_scenarios_given():
    kw = dict(particles=6, communities=2, iterations=2, seed=3)
    with cf.ThreadPoolExecutor(2) as pool:
        there = qtra.tune("smc_sat", ("noise", "step"), executor=pool, chunk_size=4, **kw)
    assert there == qtra.tune("smc_sat", ("noise", "step"), **kw)
    assert there != qtra.tune("smc_sat", ("step",), **kw)  # the scenarios matter: the test can fail


def test_evaluate_on_ray_equals_the_local_costs(cluster):
    problem = qtra.TuningProblem("smc_sat", ("step",))
    lo, hi = problem.bounds
    x = np.random.default_rng(1).uniform(lo, hi, (7, problem.dim))
    here = problem.evaluate(x)
    assert np.array_equal(problem.evaluate(x, executor="ray", chunk_size=3), here, equal_nan=True)
    with cf.ThreadPoolExecutor(2) as pool:
        assert np.array_equal(problem.evaluate(x, executor=pool), here, equal_nan=True)


def test_a_ray_task_runs_on_the_cpus_it_was_given(cluster):
    threads = ray.remote(distributed._task_threads)
    assert ray.get(threads.options(num_cpus=2).remote(None, "ray")) == 2
    assert ray.get(threads.options(num_cpus=1).remote(None, "ray")) == 1
    assert ray.get(threads.options(num_cpus=1).remote(3, "ray")) == 3
    # Elsewhere: 1 in a pool worker, every core in this process.
    assert distributed._task_threads(None, "pool") == 1 and distributed._task_threads(None, "here") is None


# -- faults -----------------------------------------------------------------------


def test_a_worker_killed_mid_campaign_changes_nothing(cluster, local, tmp_path):
    marker = tmp_path / "died"
    gains = ray_faults.DieOnce(qtra.default_gains("smc_sat"), marker)
    killed = campaign(executor="ray", chunk_size=5, gains=gains)
    assert marker.exists(), "no worker died: the test tested nothing"
    assert int(marker.read_text()) != os.getpid()  # a worker, not this process
    same_batch(killed, local)


def test_a_deterministic_failure_is_raised_once_as_itself(cluster, tmp_path):
    log = tmp_path / "attempts"
    gains = ray_faults.BadInWorker(qtra.default_gains("smc_sat"), log)
    with pytest.raises(qtra.QtraError, match="no_such_gain") as e:
        campaign(executor="ray", chunk_size=M, gains=gains)
    assert type(e.value) is qtra.QtraError
    assert log.read_text().count("\n") == 1  # one attempt, not 1 + max_retries


def test_a_failing_batch_stops_tune_and_raises_its_error():
    pool = cf.ThreadPoolExecutor(1)
    pool.shutdown()  # every submit now raises RuntimeError
    with pytest.raises(RuntimeError, match="after shutdown"):
        qtra.tune("smc_sat", particles=6, communities=2, iterations=200, executor=pool)


def test_bad_input_fails_before_any_chunk_leaves_naming_its_campaign_index(cluster):
    with pytest.raises(qtra.QtraError, match=r"seeds\[5\] must be an integer"):
        qtra.simulate_many("smc_sat", "step", seeds=[0, 1, 2, 3, 4, -1], executor="ray", chunk_size=2, **RUNS)
    with pytest.raises(qtra.QtraError, match="X\\[1, 0\\]"):
        problem = qtra.TuningProblem("smc_sat", ("step",))
        problem.evaluate(np.vstack([problem.x0, problem.x0 + 1e9]), executor="ray")


def test_bad_executor_chunk_size_and_progress_are_refused():
    for bad in ("dask", 3, object()):
        with pytest.raises(qtra.QtraError, match="executor must be None, 'ray'"):
            campaign(executor=bad)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(qtra.QtraError, match="chunk_size must be None or an int >= 1"):
            campaign(chunk_size=bad)
    with pytest.raises(qtra.QtraError, match="progress must be True or False"):
        campaign(progress="yes")
    with pytest.raises(qtra.QtraError, match="executor applies to fitness 'closed_loop'"):
        qtra.tune("annsmc", fitness="eq28", iterations=1, executor=cf.ThreadPoolExecutor(1))
    with pytest.raises(qtra.QtraError, match="chunk_size applies with an executor"):
        qtra.tune("smc_sat", iterations=1, chunk_size=4)
    problem = qtra.TuningProblem("smc_sat", ("step",))
    with pytest.raises(qtra.QtraError, match="chunk_size applies with an executor"):
        problem.evaluate(problem.x0[None, :], chunk_size=4)
    with pytest.raises(qtra.QtraError, match="chunk_size must be None or an int >= 1"):
        problem.evaluate(problem.x0[None, :], chunk_size=0, executor=cf.ThreadPoolExecutor(1))
    with pytest.raises(qtra.QtraError, match="num_cpus must be a number > 0"):
        distributed.RayExecutor(num_cpus=0)


def test_progress_counts_runs_across_workers(cluster, local, capsys):
    same_batch(campaign(executor="ray", chunk_size=6, progress=True), local)
    err = capsys.readouterr().err
    assert f"{M}/{M}" in err and "runs/s" in err and "ETA" in err
