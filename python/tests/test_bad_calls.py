"""An outside battery of bad calls (issue 9).

Every case must raise ``qtra.QtraError`` (a ``ValueError``) whose message
names the argument and shows the offending value; never a ``PanicException``
(a ``BaseException``, which ``pytest.raises(QtraError)`` would not catch and
so fails the case), a ``TypeError`` or a crash. Cases for parts of the API
that are not in this build (``allocate``, ``minimize``, ``tune``, MCAP
logging and reading, ``faults=``) are skipped, not passed, until they land.

``BATTERY`` is built once at import; ``test_the_battery_holds_at_least_150_bad_calls`` prints its size.
"""

from __future__ import annotations

import math
import os
import tempfile

import numpy as np
import pytest
import qtra

NAN, INF = math.nan, math.inf


def shown(value) -> list[str]:
    """How a bad value may appear in a message (Rust's or Python's spelling)."""
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return ["NaN", "nan"]
        if math.isinf(v):
            return ["-inf"] if v < 0 else ["inf"]
        out = [repr(v), str(v)]
        if v == int(v):
            out.append(str(int(v)))  # Rust prints 0.0 as "0"
        return out
    if isinstance(value, (bool, np.bool_)):
        return [repr(bool(value))]
    if isinstance(value, (int, np.integer)):
        return [str(int(value))]
    if isinstance(value, str):
        return [repr(value), f'"{value}"']  # Python's or Rust's quoting
    return [repr(value)[:40]]


class Case:
    def __init__(self, name, call, arg, value=None, show_value=True):
        self.name, self.call, self.arg, self.value, self.show_value = name, call, arg, value, show_value

    def __repr__(self):
        return self.name


BATTERY: list[Case] = []


def case(name, call, arg, value=None, show_value=True):
    BATTERY.append(Case(name, call, arg, value, show_value))


def sim(**kw):
    args = {"controller": "smc_sat", "scenario": "step", "duration": 0.02}
    args.update(kw)
    c, s = args.pop("controller"), args.pop("scenario")
    return lambda: qtra.simulate(c, s, **args)


PLANTS = tuple(getattr(qtra, "PLANTS", ("nominal",)))
HAS_RIGID = "rigid_body" in PLANTS

# --- names -----------------------------------------------------------------
for v in ["foo", "SMC", "", "annsmc ", "pid"]:
    case(f"controller={v!r}", sim(controller=v), "controller", v)
for v in ["Step", "hover", "", "tracking2"]:
    case(f"scenario={v!r}", sim(scenario=v), "scenario", v)
for v in ["rigid", "Nominal", "", "rigidbody"]:
    case(f"plant={v!r}", sim(plant=v), "plant", v)
for v in ["JSON", "protobuf", "", "ros2"]:
    case(f"log_encoding={v!r}", sim(log_encoding=v), "log_encoding", v)
case("log_encoding=3", sim(log_encoding=3), "log_encoding", 3)
case("default_gains('nope')", lambda: qtra.default_gains("nope"), "controller", "nope")
case("simulate_many controller", lambda: qtra.simulate_many("lqr", "step", duration=0.01), "controller", "lqr")

# --- dt and duration ---------------------------------------------------------
for plant in PLANTS:
    for v in [0.0, -1e-3, NAN, INF, -INF]:
        case(f"{plant} dt={v}", sim(plant=plant, dt=v), "dt", v)
    for v in [0.0, -1.0, NAN, INF, -INF]:
        case(f"{plant} duration={v}", sim(plant=plant, duration=v), "duration", v)
# Above the RK4 stability limit of each plant: 20 ms nominal, 10 ms rigid body.
case("nominal dt above the stability limit", sim(dt=0.021, duration=1.0), "dt", 0.021)
if HAS_RIGID:
    case("rigid_body dt above the stability limit", sim(plant="rigid_body", dt=0.015, duration=1.0), "dt", 0.015)
for v in [0.0, -1e-3, NAN, INF]:
    case(f"simulate_many dt={v}", lambda v=v: qtra.simulate_many("smc", "step", dt=v, duration=0.01), "dt", v)
    case(f"simulate_many duration={v}", lambda v=v: qtra.simulate_many("smc", "step", duration=v), "duration", v)
for v in [-1, 1.5, NAN]:
    case(f"seed={v}", sim(seed=v), "seed", v)

# --- gains: NaN / ±inf in every key of every controller ----------------------
for c in qtra.CONTROLLERS:
    for key, default in qtra.default_gains(c).items():
        flat = np.asarray(default, dtype=float).ravel()
        for bad in [NAN, INF, -INF]:
            v = flat.copy()
            v[-1] = bad
            case(f"{c} gains[{key}][-1]={bad}", sim(controller=c, gains={key: v}), f'gains["{key}"]', bad)
        # Wrong shape from numpy.
        case(f"{c} gains[{key}] one short", sim(controller=c, gains={key: flat[:-1]}), f'gains["{key}"]',
             len(flat) - 1)
    case(f"{c} unknown gain key", sim(controller=c, gains={"zeta": [1, 2, 3]}), "gains key", "zeta")

# Widths <= 0 and boundary layer <= 0.
for c in ("annsmc", "cnnsmc"):
    w = np.asarray(qtra.default_gains(c)["widths"], dtype=float).copy()
    for bad in [0.0, -0.5]:
        w2 = w.copy()
        w2.flat[5] = bad
        case(f"{c} widths={bad}", sim(controller=c, gains={"widths": w2}), 'gains["widths"]', bad)
for bad in [0.0, -0.01]:
    case(f"smc_sat phi={bad}", sim(gains={"phi": [0.02, bad, 0.02]}), 'gains["phi"]', bad)
# Other signs that break a rule.
case("smc c<0", sim(controller="smc", gains={"c": [5, -5, 5]}), 'gains["c"]', -5.0)
case("dipid i_max=0", sim(controller="dipid", gains={"i_max": [0.5, 0.5, 0.0]}), 'gains["i_max"]', 0.0)
case("stsmc k2<0", sim(controller="stsmc", gains={"k2": [-1, 1, 1]}), 'gains["k2"]', -1.0)

# Wrong dtypes and shapes from numpy.
DTYPES = {
    "complex": np.array([1 + 1j, 2, 3]),
    "bool": np.array([True, True, False]),
    "str": np.array(["1", "2", "3"]),
    "object": np.array([1, None, 3], dtype=object),
    "datetime": np.array(["2020-01-01"] * 3, dtype="datetime64[D]"),
    "bytes": np.array([b"a", b"b", b"c"]),
}
for label, arr in DTYPES.items():
    case(f"gains c dtype {label}", sim(gains={"c": arr}), 'gains["c"]', show_value=False)
# (3, 1, 1) is fine: any shape with the right number of values is accepted.
for shape in [(1,), (0,), (2, 3)]:
    case(f"gains c shape {shape}", sim(gains={"c": np.ones(shape)}), 'gains["c"]', int(np.prod(shape)))
case("gains not a dict", sim(gains=[("c", [1, 2, 3])]), "gains", show_value=False)
case("gains key not str", sim(gains={3: [1, 2, 3]}), "gains keys", 3)
case("gains ragged", sim(gains={"c": [[1, 2], [3]]}), 'gains["c"]', show_value=False)

# --- simulate_many -----------------------------------------------------------
for label, kw, arg, value in [
    ("seeds negative", dict(seeds=[1, -2]), "seeds[1]", -2),
    ("seeds float", dict(seeds=[0.5]), "seeds[0]", 0.5),
    ("seeds empty", dict(seeds=[]), "seeds", None),
    ("inertia_scale nan", dict(inertia_scale=[1.0, NAN]), "inertia_scale[1]", NAN),
    ("inertia_scale inf", dict(inertia_scale=[INF]), "inertia_scale[0]", INF),
    ("inertia_scale zero", dict(inertia_scale=[0.0]), "inertia_scale[0]", 0.0),
    ("inertia_scale negative", dict(inertia_scale=np.array([-0.2])), "inertia_scale[0]", -0.2),
    ("inertia_scale str dtype", dict(inertia_scale=np.array(["1"])), "inertia_scale", None),
    ("threads zero", dict(threads=0), "threads", 0),
    ("threads negative", dict(threads=-2), "threads", -2),
    ("after nan", dict(after=NAN), "after", NAN),
    ("after negative", dict(after=-1.0), "after", -1.0),
    ("gains nan", dict(gains={"eta": [NAN, 1, 1]}), 'gains["eta"]', NAN),
]:
    case(f"simulate_many {label}",
         lambda kw=kw: qtra.simulate_many("smc", "step", duration=0.01, **kw), arg, value,
         show_value=value is not None)

# --- log: not a path (a path the OS refuses is an OSError: OS_REFUSALS) ------
case("log=int", sim(log=3), "log", 3)

# --- allocate ----------------------------------------------------------------
if hasattr(qtra, "allocate"):
    hover = [61.3, 0.0, 0.0, 0.0]
    for i, bad in [(0, NAN), (1, INF), (2, -INF), (3, NAN)]:
        w = list(hover)
        w[i] = bad
        for method in ("fast", "socp"):
            case(
                f"allocate {method} wrench[{i}]={bad}", lambda w=w, m=method: qtra.allocate(w, method=m), "wrench", bad
            )
    for shape in [(3,), (5,), (0,), (2, 3)]:
        case(f"allocate wrench shape {shape}", lambda s=shape: qtra.allocate(np.ones(s) * 10, method="fast"),
             "wrench", show_value=False)
    case("allocate wrench str", lambda: qtra.allocate("61,0,0,0", method="fast"), "wrench", show_value=False)
    case("allocate wrench complex", lambda: qtra.allocate(np.array(hover) + 1j, method="fast"), "wrench",
         show_value=False)
    for bad in [4, -1, 99]:
        for method in ("fast", "socp"):
            case(f"allocate {method} failed_rotor={bad}",
                 lambda b=bad, m=method: qtra.allocate(hover, method=m, failed_rotor=b), "failed_rotor", bad)
    case("allocate failed_rotor float", lambda: qtra.allocate(hover, method="fast", failed_rotor=1.5),
         "failed_rotor", 1.5)
    case("allocate failed_rotor str", lambda: qtra.allocate(hover, method="fast", failed_rotor="0"),
         "failed_rotor", "0")
    case("allocate method", lambda: qtra.allocate(hover, method="qp"), "method", "qp")

# --- minimize ----------------------------------------------------------------
if hasattr(qtra, "minimize"):
    for label, kw, arg, value in [
        ("dim 0", dict(dim=0), "dim", 0),
        ("dim negative", dict(dim=-3), "dim", -3),
        ("bounds lo > hi", dict(bounds=(5.0, -5.0)), "bounds", None),
        ("bounds nan", dict(bounds=(NAN, 1.0)), "bounds", NAN),
        ("bounds inf", dict(bounds=(-INF, INF)), "bounds", None),
        ("bounds per-dim lo > hi", dict(bounds=([0, 0], [1, -1])), "bounds", None),
        ("bounds wrong length", dict(bounds=([0, 0, 0], [1, 1, 1])), "bounds", None),
        ("evaluations 0", dict(evaluations=0), "evaluations", 0),
        ("evaluations negative", dict(evaluations=-10), "evaluations", -10),
        ("method", dict(method="bfgs"), "method", "bfgs"),
        ("threads 0", dict(threads=0), "threads", 0),
        ("seed negative", dict(seed=-1), "seed", -1),
    ]:
        args = dict(function="sphere", dim=2, evaluations=200)
        args.update(kw)
        rest = {k: x for k, x in args.items() if k not in ("function", "dim")}
        case(f"minimize {label}", lambda a=args, r=rest: qtra.minimize(a["function"], a["dim"], **r),
             arg, value, show_value=value is not None)
    case("minimize unknown function", lambda: qtra.minimize("himmelblau2", 2, evaluations=100), "function",
         "himmelblau2")

# --- tune --------------------------------------------------------------------
if hasattr(qtra, "tune"):
    for label, kw, arg, value in [
        ("particles 0", dict(particles=0), "particles", 0),
        ("communities > particles", dict(particles=4, communities=8), "communities", 8),
        ("communities 0", dict(communities=0), "communities", 0),
        ("iterations 0", dict(iterations=0), "iterations", 0),
        ("unknown scenario", dict(scenarios=("hover",)), "scenario", "hover"),
        ("no scenarios", dict(scenarios=()), "scenarios", None),
        ("threads 0", dict(threads=0), "threads", 0),
        ("fitness", dict(fitness="open_loop"), "fitness", "open_loop"),
    ]:
        case(
            f"tune {label}",
            lambda kw=kw: qtra.tune("smc", **{"particles": 8, "communities": 2, "iterations": 2, **kw}),
            arg,
            value,
            show_value=value is not None,
        )
    case("tune unknown controller", lambda: qtra.tune("lqr", iterations=1), "controller", "lqr")

# --- MCAP reader: a file that is not MCAP --------------------------------------
_READER = None
for _name in ("read_mcap", "read_log", "load_log"):
    if hasattr(qtra, _name):
        _READER = getattr(qtra, _name)
        break
if _READER is not None:
    _notmcap = os.path.join(tempfile.mkdtemp(prefix="qtra_bad_"), "not_mcap.mcap")
    with open(_notmcap, "wb") as _f:
        _f.write(b"this is not an MCAP file\n" * 10)
    _empty = os.path.join(os.path.dirname(_notmcap), "empty.mcap")
    open(_empty, "wb").close()
    case("read not-MCAP", lambda: _READER(_notmcap), "not_mcap.mcap", show_value=False)
    case("read empty", lambda: _READER(_empty), "empty.mcap", show_value=False)

# --- faults= -------------------------------------------------------------------
_HAS_FAULTS = "faults" in getattr(qtra.simulate, "__code__", type("x", (), {"co_varnames": ()})).co_varnames
if _HAS_FAULTS:
    for label, faults, arg, value in [
        ("unknown kind", [{"kind": "gremlin", "start": 1.0}], 'faults[0]["kind"]', "gremlin"),
        ("component 6", [{"kind": "sensor_nan", "component": 6, "start": 1.0, "end": 1.1}],
         'faults[0]["component"]', 6),
        ("component -1", [{"kind": "sensor_nan", "component": -1, "start": 1.0, "end": 1.1}],
         'faults[0]["component"]', -1),
        ("start nan", [{"kind": "sensor_dropout", "start": NAN, "end": 1.0}], 'faults[0]["start"]', NAN),
        ("end before start", [{"kind": "sensor_dropout", "start": 1.0, "end": 0.5}], 'faults[0]["end"]', 0.5),
        ("steps 0", [{"kind": "sensor_dropout", "start": 1.0, "steps": 0}], 'faults[0]["steps"]', 0),
        ("rotor 4", [{"kind": "rotor_failed", "rotor": 4, "start": 1.0}], 'faults[0]["rotor"]', 4),
        ("rotor on nominal", [{"kind": "rotor_stuck", "rotor": 0, "start": 1.0}], "rotor_fault", None),
        ("unknown field", [{"kind": "sensor_dropout", "start": 1.0, "end": 2.0, "when": 3}], 'faults[0]', "when"),
        ("not a list", {"kind": "sensor_dropout"}, "faults", None),
        ("two sensor faults", [{"kind": "sensor_dropout", "start": 1.0, "end": 2.0}] * 2, "faults[1]", None),
        ("start at the end", [{"kind": "sensor_dropout", "start": 2.0, "end": 3.0}], 'faults[0]["start"]', 2.0),
        ("start negative", [{"kind": "rotor_failed", "rotor": 0, "start": -0.5}], 'faults[0]["start"]', -0.5),
    ]:
        # A 2 s run, so that every start above but the last two is inside it.
        case(f"faults {label}", sim(faults=faults, duration=2.0), arg, value, show_value=value is not None)


@pytest.mark.parametrize("c", BATTERY, ids=repr)
def test_bad_call_raises_qtra_error_naming_the_argument_and_value(c):
    with pytest.raises(qtra.QtraError) as info:
        c.call()
    assert isinstance(info.value, ValueError)
    msg = str(info.value)
    assert c.arg in msg, f"{c.name}: {c.arg!r} not named in {msg!r}"
    if c.show_value:
        assert any(s in msg for s in shown(c.value)), f"{c.name}: value {c.value!r} not shown in {msg!r}"


# Paths the operating system refuses: not bad input but the machine's
# answer, so OSError with errno and filename, never QtraError.
OS_REFUSALS = [
    ("log in /proc", sim(log="/proc/qtra_cannot_write_here.mcap"), "/proc/qtra_cannot_write_here.mcap"),
    ("log in a missing directory", sim(log="/nonexistent_dir_qtra/run.mcap"), "/nonexistent_dir_qtra/run.mcap"),
    ("log is a directory", sim(log=tempfile.gettempdir()), tempfile.gettempdir()),
]
if _READER is not None:
    OS_REFUSALS.append(("read missing", lambda: _READER(_notmcap + ".missing"), _notmcap + ".missing"))


@pytest.mark.parametrize("name, call, path", OS_REFUSALS, ids=[r[0] for r in OS_REFUSALS])
def test_a_path_the_os_refuses_raises_os_error_naming_the_file(name, call, path):
    with pytest.raises(OSError) as info:
        call()
    e = info.value
    assert not isinstance(e, ValueError), f"{name}: {e!r} is a ValueError (QtraError)"
    assert e.errno is not None and e.filename == path, f"{name}: {e!r}"


def test_the_battery_holds_at_least_150_bad_calls(capsys):
    with capsys.disabled():
        print(f"\n[test_bad_calls] battery size: {len(BATTERY)} bad calls")
    assert len(BATTERY) >= 150
