"""The public surface of docs/API.md: names, shapes, dtypes, zero-copy arrays."""

import inspect
import pathlib
import re

import numpy as np
import pytest
import qtra

ROOT = pathlib.Path(__file__).resolve().parents[2]
API_CONTROLLERS = ("annsmc", "cnnsmc", "dipid", "smc", "smc_sat", "stsmc")


def test_names_are_those_of_the_api():
    assert qtra.SCENARIOS == ("step", "noise", "disturbance", "tracking")
    assert isinstance(qtra.CONTROLLERS, tuple)
    # Every controller the build has is an API name, in the API's order.
    assert set(qtra.CONTROLLERS) <= set(API_CONTROLLERS)
    assert list(qtra.CONTROLLERS) == [c for c in API_CONTROLLERS if c in qtra.CONTROLLERS]
    assert {"dipid", "smc", "smc_sat", "stsmc"} <= set(qtra.CONTROLLERS)
    assert "nominal" in qtra.PLANTS


def test_qtra_error_is_a_value_error():
    assert issubclass(qtra.QtraError, ValueError)
    assert qtra.QtraError.__module__ == "qtra"


def test_simulate_signature_is_the_api_one():
    sig = inspect.signature(qtra.simulate)
    params = sig.parameters
    # docs/API.md's parameters in its order; later ones are additions.
    assert list(params)[:8] == ["controller", "scenario", "plant", "dt", "duration", "seed", "gains", "log"]
    assert list(params)[8:] == ["faults", "log_encoding", "allocator", "aircraft", "model"]
    additions = [("faults", None), ("log_encoding", "json"), ("allocator", None), ("aircraft", None), ("model", None)]
    for name, default in additions:
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY and params[name].default == default
    assert params["controller"].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
    # duration None: the scenario's (10 s for a name; a qtra.Scenario has its own).
    for name, default in [("plant", "nominal"), ("dt", 1e-3), ("duration", None), ("seed", 0),
                          ("gains", None), ("log", None)]:
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY
        assert params[name].default == default


@pytest.mark.parametrize("scenario", qtra.SCENARIOS)
@pytest.mark.parametrize("controller", qtra.CONTROLLERS)
def test_every_pair_runs_with_the_documented_shapes(controller, scenario):
    res = qtra.simulate(controller, scenario, duration=2.0)
    n = 2000
    assert len(res) == n
    for name, shape in [("t", (n,)), ("state", (n, 6)), ("measured", (n, 6)), ("reference", (n, 6)),
                        ("control", (n, 3)), ("sliding", (n, 3)), ("mu", (n, 3))]:
        arr = getattr(res, name)
        assert isinstance(arr, np.ndarray), name
        assert arr.shape == shape, name
        assert arr.dtype == np.float64, name
        assert arr.flags.c_contiguous, name
    assert res.fault.dtype == np.bool_ and res.fault.shape == (n,)
    assert res.saturated.dtype == np.bool_ and res.saturated.shape == (n, 3)
    assert list(res.metrics) == list(qtra.METRICS)
    for name, v in res.metrics.items():
        assert v.shape == (3,) and v.dtype == np.float64, name
    assert np.all(np.isfinite(res.state)) and np.all(np.isfinite(res.control))
    assert not res.fault.any()
    assert (res.controller, res.scenario, res.plant) == (controller, scenario, "nominal")


def test_arrays_are_views_of_rust_buffers_not_copies():
    res = qtra.simulate("smc_sat", "step", duration=1.0)
    for name in ("t", "state", "control", "sliding", "mu"):
        arr = getattr(res, name)
        # numpy does not own the memory: the base object holds Rust's Vec
        # (and returns it to the recording pool when the array is freed).
        assert not arr.flags.owndata, name
        assert type(arr.base).__name__ == "ResultBuffer", name
    # The attribute returns the same array each time (no per-access copy).
    assert res.state is res.state


def _columns(res):
    return {n: getattr(res, n).__array_interface__["data"][0] for n in ("state", "measured", "reference")}


def test_a_freed_result_s_buffers_record_the_next_run():
    """A 10 s run records 2.7 MB: freed to the C allocator, the next run
    faulted those pages in again (≈ 30 % of its time, BENCHMARKS.md §4), so
    the buffers of a freed result are recycled instead."""
    duration = 7.3137  # a length no other test records: no other freed buffer fits better
    res = qtra.simulate("smc_sat", "step", duration=duration)
    freed = set(_columns(res).values())
    del res
    again = qtra.simulate("annsmc", "noise", duration=duration)
    assert set(_columns(again).values()) == freed
    ref = qtra.simulate("annsmc", "noise", duration=duration, gains=qtra.default_gains("annsmc"))
    assert np.array_equal(again.state, ref.state) and np.array_equal(again.mu, ref.mu)


def test_a_live_result_is_never_recorded_over():
    keep = qtra.simulate("smc_sat", "disturbance", duration=2.0)
    state, mu, t = keep.state.copy(), keep.mu.copy(), keep.t.copy()
    view = keep.state[::7]  # a view alone keeps the buffer too
    del keep
    for controller in ("annsmc", "dipid", "stsmc"):
        res = qtra.simulate(controller, "noise", duration=2.0)
        assert not np.shares_memory(res.state, view)
        del res
    np.testing.assert_array_equal(view, state[::7])
    assert mu.shape == (2000, 3) and t[-1] == pytest.approx(1.999)


def test_docs_give_the_recording_pool_s_bound_of_the_source():
    pool_rs = (ROOT / "crates/qtra-py/src/pool.rs").read_text()
    keep = re.search(r"const KEEP_BYTES: usize = (\d+) << 20;", pool_rs)
    assert keep
    assert f"(up to {keep[1]} MiB in all)" in " ".join((ROOT / "docs/API.md").read_text().split())


def test_repeated_runs_fault_no_fresh_pages_in():
    resource = pytest.importorskip("resource")
    qtra.simulate("smc_sat", "step")
    faults = []
    for _ in range(5):
        before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        res = qtra.simulate("smc_sat", "step")  # the last result is alive meanwhile
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
    assert len(res) == 10_000
    # 2.7 MB of columns are ≈ 660 pages; ≈ 320 of them faulted in before the pool.
    assert sorted(faults)[2] < 50, faults


def _arrays(obj):
    """Every numpy array a result exposes: attributes and dict values."""
    for name in dir(obj):
        if name.startswith("_"):
            continue
        v = getattr(obj, name)
        if isinstance(v, np.ndarray):
            yield name, v
        elif isinstance(v, dict):
            yield from ((f"{name}[{k!r}]", a) for k, a in v.items() if isinstance(a, np.ndarray))


@pytest.mark.parametrize("plant", ["nominal", "rigid_body"])
def test_result_arrays_are_read_only_so_a_write_cannot_change_the_run(plant):
    res = qtra.simulate("smc_sat", "step", plant=plant, duration=0.1)
    batch = qtra.simulate_many("smc_sat", "step", plant=plant, duration=0.1, seeds=[1, 2], after=0.05)
    names = []
    for label, obj in (("SimResult", res), ("BatchResult", batch)):
        for name, arr in _arrays(obj):
            names.append(f"{label}.{name}")
            assert not arr.flags.writeable, f"{label}.{name}"
    assert {"SimResult.state", "SimResult.metrics['iae']", "BatchResult.max_error_after"} <= set(names)
    if plant == "rigid_body":
        assert "SimResult.rotor_speed" in names
    before = res.state[0, 0]
    with pytest.raises(ValueError, match="read-only"):
        res.state[0, 0] = 1.0
    assert res.state[0, 0] == before
    # A copy is the caller's to change.
    mine = res.state.copy()
    mine[0, 0] = 1.0
    assert mine[0, 0] == 1.0 and res.state[0, 0] == before


def test_n_is_round_duration_over_dt():
    assert len(qtra.simulate("dipid", "step", dt=1e-3, duration=0.0104)) == 10
    assert len(qtra.simulate("dipid", "step", dt=1e-3, duration=0.0106)) == 11
    assert len(qtra.simulate("dipid", "step", dt=2e-3, duration=1.0)) == 500
    assert len(qtra.simulate("dipid", "step", dt=1e-3, duration=0.001)) == 1


def test_nan_where_a_controller_has_no_such_quantity():
    res = qtra.simulate("dipid", "step", duration=0.5)
    assert np.isnan(res.sliding).all() and np.isnan(res.mu).all()
    res = qtra.simulate("smc_sat", "step", duration=0.5)
    assert np.isfinite(res.sliding).all() and np.isnan(res.mu).all()


def test_measured_equals_state_without_noise_and_differs_with_it():
    clean = qtra.simulate("smc_sat", "step", duration=1.0)
    np.testing.assert_array_equal(clean.measured, clean.state)
    noisy = qtra.simulate("smc_sat", "noise", duration=1.0, seed=3)
    assert np.abs(noisy.measured - noisy.state).max() > 1e-3


def test_seed_drives_the_noise():
    a = qtra.simulate("smc_sat", "noise", duration=1.0, seed=1)
    b = qtra.simulate("smc_sat", "noise", duration=1.0, seed=1)
    c = qtra.simulate("smc_sat", "noise", duration=1.0, seed=2)
    np.testing.assert_array_equal(a.measured, b.measured)
    assert not np.array_equal(a.measured, c.measured)


def test_gains_override_and_default_gains_round_trip():
    d = qtra.default_gains("smc_sat")
    assert set(d) == {"c", "eta", "phi"}
    base = qtra.simulate("smc_sat", "step", duration=1.0)
    same = qtra.simulate("smc_sat", "step", duration=1.0, gains=d)
    np.testing.assert_array_equal(base.state, same.state)
    faster = qtra.simulate("smc_sat", "step", duration=1.0, gains={"c": np.asarray(d["c"]) * 2})
    np.testing.assert_array_equal(faster.gains["c"], np.asarray(d["c"]) * 2)
    np.testing.assert_array_equal(faster.gains["eta"], d["eta"])
    # The override reaches the controller: the surface s = c·e + ė changes.
    assert not np.array_equal(faster.sliding, base.sliding)


@pytest.mark.parametrize(
    "value",
    [[5, 5, 5], (5.0, 5.0, 5.0), np.array([5.0, 5, 5]), np.array([5, 5, 5], dtype=np.int32), np.float32([5, 5, 5])],
)
def test_gains_values_accept_any_sequence_or_array(value):
    res = qtra.simulate("smc", "step", duration=0.1, gains={"c": value})
    np.testing.assert_array_equal(res.gains["c"], [5.0, 5.0, 5.0])


def test_the_documented_gains_keys():
    assert set(qtra.default_gains("smc")) == {"c", "eta"}
    assert set(qtra.default_gains("stsmc")) == {"c", "k1", "k2"}
    assert {"kp", "ki", "kd"} <= set(qtra.default_gains("dipid"))


def test_every_controller_settles_on_the_step():
    for c in qtra.CONTROLLERS:
        res = qtra.simulate(c, "step", duration=5.0)
        assert np.all(res.metrics["steady_state_error"] < 1e-3), c


def test_rbf_controllers_have_the_api_keys_and_shapes():
    for c in ("annsmc", "cnnsmc"):
        if c not in qtra.CONTROLLERS:
            pytest.skip(f"{c} not in this build")
        g = qtra.default_gains(c)
        assert {"c", "eta", "centers", "widths", "weights"} <= set(g)
        assert g["centers"].shape == (3, 4, 2)
        assert g["widths"].shape == (3, 4) and g["weights"].shape == (3, 4)
        # The shaped arrays go back in as they came out, and flat ones too.
        res = qtra.simulate(c, "step", duration=0.5, gains=g)
        np.testing.assert_array_equal(res.gains["centers"], g["centers"])
        flat = qtra.simulate(c, "step", duration=0.5, gains={"centers": g["centers"].ravel()})
        np.testing.assert_array_equal(flat.gains["centers"], g["centers"])
        with pytest.raises(qtra.QtraError, match=r'gains\["centers"\] must have shape \(3, 4, 2\) or \(24,\)'):
            qtra.simulate(c, "step", duration=0.1, gains={"centers": g["centers"].reshape(4, 3, 2)})


def test_annsmc_alone_is_meaningful_on_tracking():
    if "annsmc" not in qtra.CONTROLLERS:
        pytest.skip("annsmc not in this build")
    res = qtra.simulate("annsmc", "tracking")
    assert np.all(res.mu >= 0)  # docs/MODEL.md §5: μ_N ≥ 0 at all times
    assert np.all(np.isfinite(res.mu))
    # README's figure, to its three digits: 0.032 % (the paper's: 1.89 %).
    assert round(float(res.metrics["max_tracking_error_pct"].max()), 3) == 0.032


def test_annsmc_chatters_at_the_readmes_0_04_of_plain_smc_on_the_step():
    if "annsmc" not in qtra.CONTROLLERS:
        pytest.skip("annsmc not in this build")
    a = qtra.simulate("annsmc", "step").metrics["chattering"][0]
    s = qtra.simulate("smc", "step").metrics["chattering"][0]
    assert round(float(a / s), 2) == 0.04, a / s


def test_rigid_body_plant_records_its_actuators():
    if "rigid_body" not in qtra.PLANTS:
        pytest.skip("no rigid_body plant in this build")
    res = qtra.simulate("smc_sat", "step", plant="rigid_body", duration=2.0)
    n = len(res)
    for name in ("rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd", "undelivered"):
        arr = getattr(res, name)
        assert arr.shape == (n, 4) and arr.dtype == np.float64, name
    assert res.allocation_status.shape == (n,)
    assert set(np.unique(res.allocation_status)) <= set(range(len(qtra.ALLOC_STATUS)))
    assert res.plant == "rigid_body"
    nominal = qtra.simulate("smc_sat", "step", duration=2.0)
    assert nominal.rotor_speed is None and nominal.allocation_status is None
    # Different truth model, same controller: close but not identical.
    assert not np.array_equal(res.state, nominal.state)
    assert np.abs(res.state[-1, 0::2] - nominal.state[-1, 0::2]).max() < np.radians(0.5)


def test_stubs_and_all_cover_the_native_module():
    """Every public name of qtra._qtra is in the hand-written stub and is
    re-exported by qtra (its __all__)."""
    import ast
    import pathlib

    from qtra import _qtra

    stub = pathlib.Path(qtra.__file__).with_name("_qtra.pyi")
    tree = ast.parse(stub.read_text())
    declared = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
    public = {n for n in dir(_qtra) if not n.startswith("_")} | {"__version__"}
    assert public <= declared, public - declared
    assert public - {"__version__"} <= set(qtra.__all__) | {"__version__"}, public - set(qtra.__all__)
    assert (pathlib.Path(qtra.__file__).with_name("py.typed")).exists()


@pytest.mark.parametrize("controller", qtra.CONTROLLERS)
def test_gain_parameters_declare_every_default_key_with_its_shape_and_search(controller):
    params = qtra.gain_parameters(controller)
    gains = qtra.default_gains(controller)
    assert [p["name"] for p in params] == list(gains)
    for p in params:
        assert tuple(gains[p["name"]].shape) == p["shape"], p["name"]
        assert p["unit"] and p["doc"] and p["rule"]
        if p["search"] is not None:
            assert p["search"]["scale"] in ("log", "linear")
            for lo, hi in p["search"]["ranges"]:
                assert lo < hi
    # The declared rule is the one enforced: a value breaking it is refused by key.
    first = params[0]
    bad = np.full(first["shape"], -1.0)
    with pytest.raises(qtra.QtraError, match=first["name"]):
        qtra.simulate(controller, "step", duration=0.01, gains={first["name"]: bad})


def test_gain_parameters_of_an_unknown_controller_is_a_qtra_error():
    with pytest.raises(qtra.QtraError, match="controller"):
        qtra.gain_parameters("lqr")


def test_the_readme_tours_case_3_figures():
    # README's tour: after 2 s of Case 3 dipid still swings by up to X° on
    # roll, its worst channel, and smc_sat stays within Y° on every channel;
    # both figures are checked to the digits README prints.
    tour = re.search(
        r"by up to ([0-9.]+)° \(roll\), the boundary-layer SMC stays within\s+([0-9.]+)°",
        (ROOT / "README.md").read_text(encoding="utf-8"),
    )
    assert tour, "README's tour no longer states the Case 3 figures"

    def worst_after_2_s(controller: str) -> np.ndarray:
        res = qtra.simulate(controller, "disturbance")
        late = res.t >= 2.0
        return np.degrees(np.abs(res.reference[late, 0::2] - res.state[late, 0::2])).max(axis=0)

    def as_printed(value: float, printed: str) -> bool:
        return f"{value:.{len(printed.split('.')[1])}f}" == printed

    dipid = worst_after_2_s("dipid")
    assert as_printed(float(dipid[0]), tour[1]) and dipid[0] == dipid.max(), dipid
    smc_sat = worst_after_2_s("smc_sat")
    assert as_printed(float(smc_sat.max()), tour[2]), smc_sat
