"""qtra's MCAP logs read with the real Python ``mcap`` package, as Foxglove
would read them: topics, one message per sample, JSON that validates against
the channel's JSON Schema, ``foxglove.FrameTransform`` quaternions that are
the logged Euler angles, metadata, and logs cut short.

The logs are written by the Rust writer: through ``qtra.simulate(..., log=)``
when the bindings are installed, else by the Rust example ``log_run``
(``cargo run --release --example log_run``).
"""

from __future__ import annotations

import io
import json
import math
import os
import random
import shutil
import subprocess
from pathlib import Path

import pytest

mcap_reader = pytest.importorskip("mcap.reader")
jsonschema = pytest.importorskip("jsonschema")

from mcap.reader import NonSeekingReader, make_reader  # noqa: E402
from mcap.records import Chunk, Message  # noqa: E402
from mcap.stream_reader import StreamReader, breakup_chunk  # noqa: E402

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
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            yield schema, channel, message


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
    # DIPID has no sliding variable or mu: their channels are absent.
    for _, channel, message in _messages(logs[("dipid", "step", "nominal")]):
        text = message.data.decode()
        assert "NaN" not in text and "Infinity" not in text
        if channel.topic == "/control":
            msg = json.loads(text)
            assert msg["sliding"] == {} and msg["mu"] == {}
            assert set(msg["u"]) == {"roll", "pitch", "yaw"}
            break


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
        worst = max(worst, *(abs(a - b) for a, b in zip(q, (r["x"], r["y"], r["z"], r["w"]))))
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


def test_rigid_body_actuators(logs):
    statuses = set()
    for _, channel, message in _messages(logs[("smc_sat", "disturbance", "rigid_body")]):
        if channel.topic == "/actuators":
            m = json.loads(message.data)
            for key in ("rotor_speed", "tilt", "rotor_speed_cmd", "tilt_cmd"):
                assert set(m[key]) == {"rotor0", "rotor1", "rotor2", "rotor3"}
            # MODEL.md §1: rotor speed range 100-900 rad/s, tilt range +-15 deg
            assert all(100.0 - 1e-9 <= v <= 900.0 + 1e-9 for v in m["rotor_speed"].values())
            assert all(abs(v) <= math.radians(15.0) + 1e-9 for v in m["tilt"].values())
            statuses.add(m["status"])
    assert statuses <= {"solved", "saturated", "fallback"} and statuses


def _attitude_per_chunk(data: bytes) -> list[tuple[int, int]]:
    """(end offset, /attitude messages in the chunk) of every chunk, in file order."""
    summary = make_reader(io.BytesIO(data)).get_summary()
    att_id = next(cid for cid, c in summary.channels.items() if c.topic == "/attitude")
    indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    chunks = [r for r in StreamReader(io.BytesIO(data), emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) == len(indexes)
    out = []
    for ci, chunk in zip(indexes, chunks):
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
        except Exception:  # noqa: BLE001 - the cut itself: EndOfFile, a short record...
            pass
        assert got == expected, f"cut at {cut} of {len(data)}"
