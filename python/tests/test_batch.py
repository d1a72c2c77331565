"""simulate_many: the same numbers as one simulate per run, for any thread
count, and usable after os.fork()."""

import os

import numpy as np
import pytest
import qtra


def test_each_run_equals_the_corresponding_single_simulation():
    seeds = [0, 5, 9]
    batch = qtra.simulate_many("smc_sat", "noise", duration=4.0, seeds=seeds, after=3.0)
    assert len(batch) == 3 and batch.max_error_after.shape == (3, 3)
    for i, s in enumerate(seeds):
        res = qtra.simulate("smc_sat", "noise", duration=4.0, seed=s)
        for name in qtra.METRICS:
            np.testing.assert_array_equal(batch.metrics[name][i], res.metrics[name], err_msg=name)
        late = res.t >= 3.0 - res.dt / 2
        e = np.abs(res.state[late][:, 0::2] - res.reference[late][:, 0::2]).max(axis=0)
        np.testing.assert_array_equal(batch.max_error_after[i], e)


@pytest.mark.parametrize("after, duration", [(2.0, 2.0), (3.0, 2.0), (25.5, 10.0)])
def test_an_after_at_or_past_the_end_is_a_qtra_error_not_a_perfect_score(after, duration):
    with pytest.raises(qtra.QtraError, match=rf"^after must be < duration \({duration:g}\), got {after:g}$"):
        qtra.simulate_many("smc_sat", "step", duration=duration, after=after)


def test_the_default_after_of_3_s_needs_a_run_longer_than_3_s():
    with pytest.raises(qtra.QtraError, match=r"^after must be < duration \(2\), got 3$"):
        qtra.simulate_many("smc_sat", "step", duration=2.0)
    last = qtra.simulate_many("smc_sat", "step", duration=2.0, after=1.999)
    assert (last.max_error_after > 0).all()  # the last sample is in the window


def test_inertia_scale_multiplies_the_scenarios_own_mismatch():
    # disturbance already runs the plant at 1.1x nominal: a scale of 1 is that case.
    one = qtra.simulate_many("dipid", "disturbance", duration=2.0, inertia_scale=[1.0], after=1.0)
    res = qtra.simulate("dipid", "disturbance", duration=2.0)
    np.testing.assert_array_equal(one.metrics["iae"][0], res.metrics["iae"])
    heavier = qtra.simulate_many("dipid", "step", duration=2.0, inertia_scale=[0.8, 1.0, 1.2], after=1.0)
    rise = heavier.metrics["rise_time"][:, 0]
    assert not np.all(rise == rise[0])  # the plant really changed
    np.testing.assert_array_equal(heavier.inertia_scale, [0.8, 1.0, 1.2])
    np.testing.assert_array_equal(heavier.seeds, [0, 0, 0])


def test_same_result_for_any_thread_count():
    kw = dict(duration=1.0, seeds=range(16), inertia_scale=np.linspace(0.8, 1.2, 16), after=0.5)
    a = qtra.simulate_many("stsmc", "noise", threads=1, **kw)
    b = qtra.simulate_many("stsmc", "noise", threads=2, **kw)
    c = qtra.simulate_many("stsmc", "noise", threads=None, **kw)
    for name in qtra.METRICS:
        np.testing.assert_array_equal(a.metrics[name], b.metrics[name])
        np.testing.assert_array_equal(a.metrics[name], c.metrics[name])


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_parallel_runs_work_in_a_forked_child():
    # Use the thread pool in the parent first, then fork: a global rayon pool
    # would leave the child with no workers and hang; the per-call pool cannot.
    parent = qtra.simulate_many("smc", "step", duration=0.5, seeds=range(4), threads=2, after=0.0)
    pid = os.fork()
    if pid == 0:  # child: exit code says whether it agreed with the parent
        ok = False
        try:
            child = qtra.simulate_many("smc", "step", duration=0.5, seeds=range(4), threads=2, after=0.0)
            ok = np.array_equal(child.metrics["iae"], parent.metrics["iae"])
        finally:
            os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0


def test_the_gil_is_released_while_a_batch_runs():
    """While a batch runs in Rust, another Python thread keeps running."""
    import threading
    import time

    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=ticker)
    th.start()
    try:
        t0 = time.perf_counter()
        qtra.simulate_many("smc_sat", "step", duration=10.0, seeds=range(100), threads=1)
        t1 = time.perf_counter()
    finally:
        stop.set()
        th.join()
    during = [t for t in ticks if t0 < t < t1]
    # With the GIL held for the whole call the ticker could not run at all
    # (0 ticks inside the window); released, it ticks about every 1 ms.
    # The bar is low because the machine may be shared and loaded.
    assert len(during) >= 5, (len(during), t1 - t0)
