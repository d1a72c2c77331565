"""Every bad argument raises qtra.QtraError naming the argument and the value;
nothing ends in a PanicException, a TypeError from the binding, or a crash."""

import contextlib
import math

import numpy as np
import pytest
import qtra


def fails(match=None, **kwargs):
    args = {"controller": "smc_sat", "scenario": "step", "duration": 0.05}
    args.update(kwargs)
    controller, scenario = args.pop("controller"), args.pop("scenario")
    with pytest.raises(qtra.QtraError, match=match) as info:
        qtra.simulate(controller, scenario, **args)
    return str(info.value)


def names_the_value(msg, value):
    """The message ends with the offending value: the number itself (Rust's
    spelling: 0, NaN, inf) or the Python repr for non-numbers."""
    got = msg.rsplit("got ", 1)[1]
    if got.endswith(")") and " (" in got:  # "1.5 (float)": the repr and its type
        got = got.rsplit(" (", 1)[0]
    if isinstance(value, float):
        shown = float(got)
        assert shown == value or (math.isnan(shown) and math.isnan(value)), msg
    else:
        assert repr(value) in got, msg


def test_the_api_example_message():
    assert fails(dt=-0.001) == "dt must be finite and > 0, got -0.001"


@pytest.mark.parametrize("value", ["foo", "SMC", "", " smc", 3, None, b"smc", ["smc"]])
def test_an_unknown_controller_is_refused_listing_the_names(value):
    msg = fails(controller=value)
    assert "controller" in msg and "smc_sat" in msg  # the choices are listed


@pytest.mark.parametrize("value", ["Step", "nope", 0, None, 1.5])
def test_an_unknown_scenario_is_refused_listing_the_names(value):
    msg = fails(scenario=value)
    assert "scenario" in msg and "tracking" in msg


@pytest.mark.parametrize("value", ["rigid", "Nominal", None, 1])
def test_an_unknown_plant_is_refused_listing_the_names(value):
    msg = fails(plant=value)
    assert "plant" in msg and "nominal" in msg


@pytest.mark.parametrize("value", [0.0, -0.001, math.nan, math.inf, -math.inf, 0.5, "0.001", None, True, [1e-3], 1j])
def test_a_bad_dt_is_refused_showing_the_value(value):
    msg = fails(dt=value)
    assert msg.startswith("dt must be")
    names_the_value(msg, value)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, 1e-9, 1e12, "10", False])
def test_a_bad_duration_is_refused_showing_the_value(value):
    msg = fails(duration=value)
    assert msg.startswith("duration must be")
    names_the_value(msg, value)


def test_duration_none_is_the_scenario_s():
    # A name flies 10 s; a qtra.Scenario its own duration.
    assert len(qtra.simulate("smc", "step", duration=None).t) == 10_000
    s = qtra.Scenario(qtra.reference.step(0.01), duration=0.25)
    assert len(qtra.simulate("smc", s).t) == 250


def test_duration_beyond_the_recorded_sample_cap_is_refused_before_allocating():
    msg = fails(duration=2e4)  # 2e7 samples at 1 kHz, ~6 GB of records
    assert "duration" in msg and "1e7" in msg


@pytest.mark.parametrize("value", [-1, 2**64, 1.0, 0.5, "1", None, True, math.nan, [0]])
def test_a_bad_seed_is_refused_showing_the_value(value):
    msg = fails(seed=value)
    assert msg.startswith("seed must be an integer")
    names_the_value(msg, value)


def test_large_and_numpy_seeds_are_fine():
    qtra.simulate("smc_sat", "noise", duration=0.01, seed=2**64 - 1)
    qtra.simulate("smc_sat", "noise", duration=0.01, seed=np.uint64(7))
    qtra.simulate("smc_sat", "noise", duration=0.01, seed=np.int64(7))


@pytest.mark.parametrize(
    "gains, pieces",
    [
        ([1, 2, 3], ["gains must be None or a dict"]),
        ("c", ["gains must be None or a dict"]),
        ({"zz": [1, 2, 3]}, ["unknown gains key", "'zz'", "c, eta, phi"]),
        ({"kp": [1, 2, 3]}, ["unknown gains key", "'kp'", "smc_sat"]),
        ({1: [1, 2, 3]}, ["gains keys must be str"]),
        ({"c": [1, 2]}, ['gains["c"] must have shape (3,), got shape (2,) (2 values)']),
        ({"c": [1, 2, 3, 4]}, ['gains["c"] must have shape (3,), got shape (4,) (4 values)']),
        ({"c": 5.0}, ['gains["c"] must have shape (3,), got shape () (1 values)']),
        ({"c": []}, ['gains["c"] must have shape (3,), got shape (0,) (0 values)']),
        ({"c": np.ones((3, 3))}, ['gains["c"] must have shape (3,), got shape (3, 3) (9 values)']),
        ({"c": np.ones((3, 1))}, ['gains["c"] must have shape (3,), got shape (3, 1) (3 values)']),
        ({"c": [-1, 2, 3]}, ['gains["c"][0] must be finite and > 0, got -1']),
        ({"c": [1, 0, 3]}, ['gains["c"][1] must be finite and > 0, got 0']),
        ({"c": [1, 2, math.nan]}, ['gains["c"][2] must be finite and > 0, got NaN']),
        ({"eta": [1, 2, math.inf]}, ['gains["eta"][2] must be finite and >= 0, got inf']),
        ({"eta": [-1, 2, 3]}, ['gains["eta"][0] must be finite and >= 0, got -1']),
        ({"phi": [0, 1, 1]}, ['gains["phi"][0] must be finite and > 0, got 0']),
        ({"c": "abc"}, ['gains["c"] must be a sequence of numbers', "'abc'"]),
        ({"c": ["1", "2", "3"]}, ['gains["c"] must be a sequence of real numbers']),
        ({"c": [1j, 2, 3]}, ['gains["c"] must be a sequence of real numbers']),
        ({"c": [True, True, True]}, ['gains["c"] must be a sequence of real numbers']),
        ({"c": [[1, 2], [3]]}, ['gains["c"] must be a sequence of numbers']),
        ({"c": None}, ['gains["c"] must be a sequence of real numbers']),
        ({"c": object()}, ['gains["c"] must be a sequence of real numbers']),
    ],
)
def test_bad_gains_are_refused_naming_the_key(gains, pieces):
    msg = fails(gains=gains)
    for p in pieces:
        assert p in msg, (p, msg)


def test_a_nan_or_misshapen_key_of_every_controller_is_refused():
    for c in qtra.CONTROLLERS:
        for key, v in qtra.default_gains(c).items():
            bad = np.array(v, dtype=float).ravel()
            bad[0] = np.nan  # never valid (some keys, e.g. RBF centres, may be negative)
            with pytest.raises(qtra.QtraError, match=rf'gains\["{key}"\]'):
                qtra.simulate(c, "step", duration=0.01, gains={key: bad})
            with pytest.raises(qtra.QtraError, match=rf'gains\["{key}"\] must have shape'):
                qtra.simulate(c, "step", duration=0.01, gains={key: np.append(bad, 1.0)})


WEIRD = [None, True, -1, 0, 2**70, -1e308, 1e308, math.nan, "x", b"x", [], [[]], {}, object(), np.array([]),
         np.array(["a"]), 1j, slice(1), np.float64("nan")]


@pytest.mark.parametrize("arg", ["controller", "scenario", "plant", "dt", "duration", "seed", "gains"])
def test_no_input_panics_or_raises_anything_but_qtra_error(arg):
    for value in WEIRD:
        with contextlib.suppress(qtra.QtraError):
            qtra.simulate(**{"controller": "smc", "scenario": "step", "duration": 0.01, arg: value})
        # Anything else (TypeError, PanicException — a BaseException) fails the test.


def test_simulate_many_bad_arguments():
    cases = [
        (dict(seeds=-1), "seeds must be an integer"),
        (dict(seeds=[0, -1]), r"seeds\[1\] must be an integer"),
        (dict(seeds="abc"), "seeds must be an int or a sequence"),
        (dict(seeds=[]), "seeds must not be empty"),
        (dict(inertia_scale=[1.0, -0.5]), r"inertia_scale\[1\] must be finite and > 0, got -0.5"),
        (dict(inertia_scale=[]), "inertia_scale must not be empty"),
        (dict(seeds=[1, 2], inertia_scale=[1, 2, 3]), "same length"),
        (dict(threads=0), "threads must be None or an integer >= 1, got 0"),
        (dict(threads=1.5), "threads must be None"),
        (dict(after=-1.0), "after must be finite and >= 0, got -1"),
        (dict(after="x"), "after must be a real number"),
        (dict(dt=0.0), "dt must be finite and > 0"),
        (dict(dt=0.5), "dt must be <="),
        (dict(gains={"q": [1, 2, 3]}), "unknown gains key"),
    ]
    for kwargs, match in cases:
        with pytest.raises(qtra.QtraError, match=match):
            qtra.simulate_many("smc", "step", duration=0.01, **kwargs)


def test_default_gains_bad_name():
    with pytest.raises(qtra.QtraError, match="unknown controller"):
        qtra.default_gains("nope")


def test_a_bug_is_a_runtime_error_not_a_qtra_error():
    # A panic inside the binding's guard, the one way a bug reaches Python:
    # it must read as qtra's fault, not the caller's.
    with pytest.raises(RuntimeError, match=r"internal error \(please report\): a deliberate panic") as info:
        qtra._qtra._guarded_panic()
    assert not isinstance(info.value, (qtra.QtraError, ValueError))
    assert type(info.value) is RuntimeError  # not pyo3's PanicException


def test_the_three_error_classes_are_distinct():
    # Bad input is a ValueError; the OS and qtra's bugs are not.
    assert issubclass(qtra.QtraError, ValueError)
    assert not issubclass(qtra.QtraError, (OSError, RuntimeError))


def test_reproduce_reports_an_unwritable_out_in_one_line_and_exits_1(capsys):
    from qtra import cli

    assert cli.main(["reproduce", "--quick", "--out", "/proc/qtra_nope/results"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("qtra reproduce: cannot write the results: [Errno 2]") and "/proc/qtra_nope" in err, err
    assert err.count("\n") == 1, err


@pytest.mark.skipif("mcap" not in qtra.FEATURES, reason="built without MCAP")
def test_read_log_refuses_a_format_version_it_does_not_know(tmp_path):
    path = tmp_path / "run.mcap"
    qtra.simulate("smc", "step", duration=0.01, log=path)
    data = bytearray(path.read_bytes())
    # The metadata value is an MCAP string: u32 length 1, then "1".
    at = data.find(b"format_version\x01\x00\x00\x001")
    assert at > 0
    data[at + 18] = ord("9")
    path.write_bytes(bytes(data))
    with pytest.raises(qtra.QtraError, match=r'format_version "9" is not one this reader knows \(1\)'):
        qtra.read_log(path)
