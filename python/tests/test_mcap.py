"""qtra's MCAP logs read with the real Python ``mcap`` package, as Foxglove
would read them: topics, one message per sample, JSON that validates against
the channel's JSON Schema, ``foxglove.FrameTransform`` quaternions that are
the logged Euler angles, metadata, and logs cut short.

The logs are written by the Rust writer: through ``qtra.simulate(..., log=)``
when the bindings are installed, else by the Rust example ``log_run``
(``cargo run --release --example log_run``).
"""

from __future__ import annotations

import errno
import io
import json
import math
import os
import random
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest

pytest.importorskip("mcap.reader")

from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk

ROOT = Path(__file__).resolve().parents[2]
TOPICS_PER_SAMPLE = ("/attitude", "/control", "/tf")


def _write_with_bindings(path: Path, controller: str, scenario: str, plant: str, duration: float):
    try:
        import qtra  # type: ignore
    except ImportError:
        return None
    try:
        return qtra.simulate(controller, scenario, plant=plant, duration=duration, seed=3, log=str(path))
    except (TypeError, ValueError) as e:
        # Bindings built before log= was wired: use the Rust example.
        if isinstance(e, TypeError) or "not available" in str(e):
            return None
        raise


def _write_with_example(path: Path, controller: str, scenario: str, plant: str, duration: float) -> None:
    exe = ROOT / "target" / "release" / "examples" / "log_run"
    if not exe.exists():
        if shutil.which("cargo") is None:
            pytest.skip("neither the qtra bindings nor cargo are available")
        subprocess.run(
            ["cargo", "build", "--release", "--example", "log_run"], cwd=ROOT, check=True
        )
    subprocess.run(
        [str(exe), str(path), controller, scenario, str(duration), f"--plant={plant}"],
        check=True,
        stdout=subprocess.DEVNULL,
    )


CASES = [
    ("smc_sat", "tracking", "nominal"),
    ("dipid", "step", "nominal"),
    ("stsmc", "noise", "nominal"),
    ("smc_sat", "disturbance", "rigid_body"),
]


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[tuple[str, str, str], Path]:
    out = {}
    d = tmp_path_factory.mktemp("mcap")
    for controller, scenario, plant in CASES:
        path = d / f"{controller}-{scenario}-{plant}.mcap"
        if _write_with_bindings(path, controller, scenario, plant, 2.0) is None:
            _write_with_example(path, controller, scenario, plant, 2.0)
        out[(controller, scenario, plant)] = path
    return out


def _messages(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        yield from reader.iter_messages(log_time_order=False)


def _quat_zyx(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """q = qz(yaw) * qy(pitch) * qx(roll), as (x, y, z, w), w >= 0."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    w = cr * cp * cy + sr * sp * sy
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return x, y, z, w


@pytest.mark.parametrize("case", CASES)
def test_every_topic_has_one_message_per_sample(logs, case):
    path = logs[case]
    seen: dict[str, list[tuple[int, int]]] = {}
    for _, channel, message in _messages(path):
        assert channel.message_encoding == "json"
        seen.setdefault(channel.topic, []).append((message.sequence, message.log_time))
    n = 2000
    topics = TOPICS_PER_SAMPLE + (("/actuators",) if case[2] == "rigid_body" else ())
    assert set(seen) == set(topics) | {"/metrics"}
    for topic in topics:
        assert len(seen[topic]) == n, topic
        assert [s for s, _ in seen[topic]] == list(range(n)), topic
        # log time = simulation time t_k = k * 1 ms, in ns
        assert [t for _, t in seen[topic]] == [k * 1_000_000 for k in range(n)], topic
    assert len(seen["/metrics"]) == 1
    assert seen["/metrics"][0][1] == n * 1_000_000


@pytest.mark.parametrize("case", CASES)
def test_every_message_validates_against_its_channel_schema(logs, case):
    jsonschema = pytest.importorskip("jsonschema")
    validators = {}
    counts: dict[str, int] = {}
    for schema, channel, message in _messages(logs[case]):
        assert schema is not None and schema.encoding == "jsonschema"
        if schema.id not in validators:
            doc = json.loads(schema.data)
            cls = jsonschema.validators.validator_for(doc)
            cls.check_schema(doc)
            validators[schema.id] = cls(doc)
        data = json.loads(message.data)  # strict JSON: no NaN tokens
        validators[schema.id].validate(data)
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
    expected = {"/attitude", "/control", "/tf", "/metrics"}
    if case[2] == "rigid_body":
        expected.add("/actuators")
    assert set(counts) == expected


def test_nan_fields_are_left_out_not_written_as_nan(logs):
    # DIPID has no sliding variable or mu: their channels are absent, in
    # every message (not just the first).
    controls = 0
    for _, channel, message in _messages(logs[("dipid", "step", "nominal")]):
        text = message.data.decode()
        assert "NaN" not in text and "Infinity" not in text
        if channel.topic == "/control":
            msg = json.loads(text)
            assert msg["sliding"] == {} and msg["mu"] == {}
            assert set(msg["u"]) == {"roll", "pitch", "yaw"}
            controls += 1
    assert controls > 1, controls


@pytest.mark.parametrize("case", CASES)
def test_frame_transform_is_foxglove_and_matches_the_euler_angles(logs, case):
    attitude = {}
    tf = {}
    for schema, channel, message in _messages(logs[case]):
        if channel.topic == "/attitude":
            attitude[message.sequence] = json.loads(message.data)["state"]
        elif channel.topic == "/tf":
            assert schema.name == "foxglove.FrameTransform"
            m = json.loads(message.data)
            assert set(m) == {"timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"}
            assert list(m["rotation"]) == ["x", "y", "z", "w"]
            assert (m["parent_frame_id"], m["child_frame_id"]) == ("world", "body")
            ts = m["timestamp"]
            assert ts["sec"] * 1_000_000_000 + ts["nsec"] == message.log_time
            tf[message.sequence] = m["rotation"]
    assert len(tf) == len(attitude) == 2000
    worst = 0.0
    for k, s in attitude.items():
        q = _quat_zyx(s["roll"], s["pitch"], s["yaw"])
        r = tf[k]
        worst = max(worst, *(abs(a - b) for a, b in zip(q, (r["x"], r["y"], r["z"], r["w"]), strict=True)))
    assert worst < 1e-12


def test_run_parameters_are_metadata(logs):
    with open(logs[("smc_sat", "tracking", "nominal")], "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        summary = reader.get_summary()
    run = meta["qtra.run"]
    assert run["controller"] == "smc_sat" and run["scenario"] == "tracking"
    assert float(run["dt"]) == 1e-3 and float(run["duration"]) == 2.0
    assert run["steps"] == "2000"
    for key in ("c", "eta", "phi"):
        values = json.loads(run[f"gains.{key}"])
        assert len(values) == 3 and all(isinstance(v, float) for v in values)
    assert summary is not None
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    counts = summary.statistics.channel_message_counts
    topics = {summary.channels[cid].topic: n for cid, n in counts.items()}
    assert topics == {"/attitude": 2000, "/control": 2000, "/tf": 2000, "/metrics": 1}


def test_the_rigid_body_logs_actuators_inside_their_ranges(logs):
    statuses = set()
    for _, channel, message in _messages(logs[("smc_sat", "disturbance", "rigid_body")]):
        if channel.topic == "/actuators":
            m = json.loads(message.data)
            for key in ("rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd"):
                assert set(m[key]) == {"rotor0", "rotor1", "rotor2", "rotor3"}
            # docs/MODEL.md §1: rotor speed range 100-900 rad/s, tilt range +-15 deg
            assert all(100.0 - 1e-9 <= v <= 900.0 + 1e-9 for v in m["rotor_speed"].values())
            assert all(abs(v) <= math.radians(15.0) + 1e-9 for v in m["tilt"].values())
            statuses.add(m["status"])
    assert statuses <= {"solved", "saturated", "fallback"} and statuses


# --- the binary encoding: ROS 2 messages, CDR, read by mcap-ros2-support -----

def _decoded(path: Path):
    """(schema, channel, message, decoded) with the ROS 2 decoder Foxglove's ecosystem uses."""
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        yield from reader.iter_decoded_messages(log_time_order=False)


def _same(cdr_value: float, json_obj: dict, key: str) -> bool:
    """A JSON log leaves NaN out; the CDR log keeps it."""
    if key not in json_obj:
        return math.isnan(cdr_value)
    return cdr_value == json_obj[key] and math.copysign(1, cdr_value) == math.copysign(1, json_obj[key])


@pytest.fixture(scope="module")
def cdr_logs(tmp_path_factory) -> dict[tuple[str, str, str], Path]:
    qtra = _bindings_with_log()
    d = tmp_path_factory.mktemp("mcap-cdr")
    out = {}
    for controller, scenario, plant in CASES:
        if plant not in qtra.PLANTS:
            continue
        path = d / f"{controller}-{scenario}-{plant}.mcap"
        qtra.simulate(controller, scenario, plant=plant, duration=2.0, seed=3, log=path, log_encoding="cdr")
        out[(controller, scenario, plant)] = path
    return out


@pytest.mark.parametrize("case", CASES)
def test_a_cdr_log_decodes_to_the_values_of_the_json_log(logs, cdr_logs, case):
    if case not in cdr_logs:
        pytest.skip(f"no {case[2]} plant in this build")
    json_msgs = {(c.topic, m.sequence): json.loads(m.data) for _, c, m in _messages(logs[case])}
    n = 0
    expected_schema = {
        "/attitude": "qtra_msgs/msg/Attitude",
        "/control": "qtra_msgs/msg/Control",
        "/actuators": "qtra_msgs/msg/Actuators",
        "/tf": "foxglove_msgs/msg/FrameTransform",
        "/metrics": "qtra_msgs/msg/Metrics",
    }
    for schema, channel, message, d in _decoded(cdr_logs[case]):
        topic = channel.topic
        assert (channel.message_encoding, schema.encoding) == ("cdr", "ros2msg")
        assert schema.name == expected_schema[topic]
        j = json_msgs[(topic, message.sequence)]
        n += 1
        if topic == "/attitude":
            assert d.t == j["t"]
            for part in ("state", "measured", "reference"):
                for k in ("roll", "roll_rate", "pitch", "pitch_rate", "yaw", "yaw_rate"):
                    assert _same(getattr(getattr(d, part), k), j[part], k), (part, k, message.sequence)
        elif topic == "/control":
            for part in ("u", "sliding", "sliding_rate", "mu", "integrator"):
                for k in ("roll", "pitch", "yaw"):
                    assert _same(getattr(getattr(d, part), k), j[part], k), (part, k)
            assert d.fault == j["fault"]
            assert {k: getattr(d.saturated, k) for k in ("roll", "pitch", "yaw")} == j["saturated"]
        elif topic == "/actuators":
            for part in ("rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd"):
                got = [getattr(getattr(d, part), f"rotor{i}") for i in range(4)]
                assert got == [j[part][f"rotor{i}"] for i in range(4)]
            assert d.status == j["status"]
        elif topic == "/tf":
            assert d.timestamp.sec * 1_000_000_000 + d.timestamp.nanosec == message.log_time
            assert (d.parent_frame_id, d.child_frame_id) == ("world", "body")
            assert [d.rotation.x, d.rotation.y, d.rotation.z, d.rotation.w] == [j["rotation"][k] for k in "xyzw"]
        elif topic == "/metrics":
            for name, axes in j.items():
                for k in ("roll", "pitch", "yaw"):
                    assert _same(getattr(getattr(d, name), k), axes, k), (name, k)
    assert n == len(json_msgs)


def test_a_cdr_log_is_smaller_and_reads_back_exactly(tmp_path):
    qtra = _bindings_with_log()
    import numpy as np

    res = qtra.simulate("annsmc", "noise", duration=1.0, seed=2, log=tmp_path / "c.mcap", log_encoding="cdr")
    qtra.simulate("annsmc", "noise", duration=1.0, seed=2, log=tmp_path / "j.mcap")
    back = qtra.read_log(tmp_path / "c.mcap")
    for name in ("t", "state", "measured", "reference", "control", "sliding", "mu", "integrator"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name), err_msg=name)
    assert (tmp_path / "c.mcap").stat().st_size < (tmp_path / "j.mcap").stat().st_size


def _attitude_per_chunk(data: bytes) -> list[tuple[int, int]]:
    """(end offset, /attitude messages in the chunk) of every chunk, in file order."""
    summary = make_reader(io.BytesIO(data)).get_summary()
    att_id = next(cid for cid, c in summary.channels.items() if c.topic == "/attitude")
    indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    chunks = [r for r in StreamReader(io.BytesIO(data), emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) == len(indexes)
    out = []
    for ci, chunk in zip(indexes, chunks, strict=True):
        n = sum(1 for r in breakup_chunk(chunk) if isinstance(r, Message) and r.channel_id == att_id)
        out.append((ci.chunk_start_offset + ci.chunk_length, n))
    return out


def test_a_file_cut_at_any_byte_streams_every_complete_chunk(logs):
    data = logs[("stsmc", "noise", "nominal")].read_bytes()
    per_chunk = _attitude_per_chunk(data)
    assert len(per_chunk) > 3 and sum(n for _, n in per_chunk) == 2000
    rng = random.Random(0)
    ends = {end for end, _ in per_chunk}
    cuts = sorted({rng.randrange(len(data)) for _ in range(40)} | ends | {e - 1 for e in ends} | {e + 1 for e in ends})
    for cut in cuts:
        expected = sum(n for end, n in per_chunk if end <= cut)
        got = 0
        try:
            reader = NonSeekingReader(io.BytesIO(data[:cut]), validate_crcs=True)
            for _, channel, _ in reader.iter_messages(log_time_order=False):
                if channel.topic == "/attitude":
                    got += 1
        except Exception:
            pass
        assert got == expected, f"cut at {cut} of {len(data)}"


# --- through the bindings: simulate(log=...) and read_log --------------------

def _bindings_with_log():
    try:
        import qtra  # type: ignore
    except ImportError:
        pytest.skip("qtra bindings not installed")
    if "mcap" not in getattr(qtra, "FEATURES", ()):
        pytest.skip("this build of qtra has no MCAP logging")
    return qtra


@pytest.mark.parametrize(
    "controller,scenario,plant",
    [("annsmc", "tracking", "nominal"), ("dipid", "noise", "nominal"), ("stsmc", "disturbance", "rigid_body")],
)
def test_simulate_log_reads_back_equal_to_the_returned_arrays(tmp_path, controller, scenario, plant):
    qtra = _bindings_with_log()
    import numpy as np

    if plant not in qtra.PLANTS:
        pytest.skip(f"no {plant} plant in this build")
    path = tmp_path / "run.mcap"
    res = qtra.simulate(controller, scenario, plant=plant, duration=1.5, seed=4, log=path)
    back = qtra.read_log(path)
    for name in ("t", "state", "measured", "reference", "control", "sliding", "sliding_rate", "mu", "integrator"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name), err_msg=name)
    np.testing.assert_array_equal(back.fault, res.fault)
    np.testing.assert_array_equal(back.saturated, res.saturated)
    for name in ("rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd", "undelivered", "allocation_status"):
        a, b = getattr(res, name, None), getattr(back, name, None)
        if a is None:
            assert b is None, name
        else:
            np.testing.assert_array_equal(b, a, err_msg=name)
    assert set(back.metrics) == set(res.metrics)
    for k in res.metrics:
        np.testing.assert_array_equal(back.metrics[k], res.metrics[k], err_msg=k)
    for k in res.gains:
        np.testing.assert_array_equal(np.ravel(back.gains[k]), np.ravel(res.gains[k]), err_msg=k)
    assert (back.controller, back.scenario, back.plant, back.seed) == (controller, scenario, plant, 4)
    # And the file is what the outside reader expects.
    with open(path, "rb") as f:
        counts = make_reader(f).get_summary().statistics.channel_message_counts
    assert sorted(counts.values())[-1] == len(res)


def test_an_unwritable_log_path_is_an_os_error_raised_before_the_run():
    qtra = _bindings_with_log()
    for path, errno_, kind in [
        ("/nonexistent_dir_qtra/run.mcap", errno.ENOENT, FileNotFoundError),
        ("/proc/nope/x.mcap", errno.ENOENT, FileNotFoundError),
        ("/proc/version/x.mcap", errno.ENOTDIR, NotADirectoryError),
    ]:
        with pytest.raises(OSError) as info:
            qtra.simulate("smc", "step", duration=0.1, log=path)
        e = info.value
        # The OS refused the file: not bad input, so not a QtraError
        # (a ValueError), and Python's own subclass for the errno.
        assert not isinstance(e, (qtra.QtraError, ValueError)), repr(e)
        assert type(e) is kind and e.errno == errno_ and e.filename == path, repr(e)
        assert e.strerror.startswith("log: cannot create the MCAP file"), e.strerror
        assert str(e) == f"[Errno {errno_}] {e.strerror}: {path!r}"


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_warns_and_still_returns_the_results():
    qtra = _bindings_with_log()
    with pytest.warns(RuntimeWarning, match="No space left"):
        res = qtra.simulate("smc_sat", "step", duration=0.5, log="/dev/full")
    assert len(res) == 500 and res.metrics["iae"].shape == (3,)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_warning_made_an_error_reaches_the_caller_as_itself():
    # -W error turns the warning into an exception: it must arrive as the
    # RuntimeWarning it is, not relabelled as bad input.
    qtra = _bindings_with_log()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        with pytest.raises(RuntimeWarning, match="No space left") as info:
            qtra.simulate("smc_sat", "step", duration=0.5, log="/dev/full")
    assert not isinstance(info.value, qtra.QtraError)


def test_read_log_refuses_what_is_not_a_qtra_log(tmp_path):
    qtra = _bindings_with_log()
    bad = tmp_path / "not.mcap"
    bad.write_text("t,phi\n0,0\n")
    with pytest.raises(qtra.QtraError, match="not an MCAP file"):
        qtra.read_log(bad)
    # A missing file is the OS's answer, not a bad log.
    missing = tmp_path / "missing.mcap"
    with pytest.raises(FileNotFoundError) as info:
        qtra.read_log(missing)
    assert not isinstance(info.value, qtra.QtraError)
    assert info.value.errno == errno.ENOENT and info.value.filename == str(missing)
    assert "path: cannot read the MCAP file" in str(info.value)
    with pytest.raises(IsADirectoryError):
        qtra.read_log(tmp_path)
    # Cut short: read_log wants a complete log.
    good = tmp_path / "good.mcap"
    qtra.simulate("smc", "step", duration=1.0, log=good)
    data = good.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(qtra.QtraError, match="truncated"):
        qtra.read_log(cut)
