"""qtra/Attitude-v0 and its native vector env (issue 17)."""

from __future__ import annotations

import os
import pathlib
import re
import select
import signal

import numpy as np
import pytest
import qtra

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from qtra.gym import AttitudeEnv, AttitudeVectorEnv  # noqa: E402

SHORT = {"duration": 0.5}


ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_docs_give_the_vector_env_s_thread_constants_of_the_source() -> None:
    # docs/API.md repeats two constants of the Rust source; this keeps them one.
    env_rs = (ROOT / "crates/qtra-py/src/env.rs").read_text()
    crew_rs = (ROOT / "crates/qtra-sim/src/crew.rs").read_text()
    parallel = re.search(r"const PARALLEL_ENVS: usize = (\d+);", env_rs)
    awake = re.search(r"const AWAKE: Duration = Duration::from_micros\((\d+)\);", crew_rs)
    assert parallel and awake
    api = " ".join((ROOT / "docs/API.md").read_text().split())
    assert f"from {parallel[1]} envs on, the calling thread" in api
    assert f"the helpers spinning {awake[1]} µs after each step" in api


def test_check_env_passes_on_make() -> None:
    env = gymnasium.make("qtra/Attitude-v0", **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    check_env(gymnasium.make("qtra/Attitude-v0", plant="rigid_body", scenario="noise", **SHORT).unwrapped)


def rollout(env: AttitudeEnv, seed: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=seed)
    out, rewards = [obs], []
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def test_a_seeded_reset_replays_the_episode_and_another_seed_differs() -> None:
    sampler = qtra.ScenarioSampler("noise", {"inertia_scale": qtra.draw.uniform(0.7, 1.3)})
    env = AttitudeEnv(scenario=sampler, **SHORT)
    a, ra = rollout(env, 3, 30)
    b, rb = rollout(env, 3, 30)
    c, _ = rollout(env, 4, 30)
    assert a.tobytes() == b.tobytes() and ra.tobytes() == rb.tobytes()
    assert a.tobytes() != c.tobytes()
    # Not the same episode twice without a seed: the generator moves on.
    env.reset(seed=3)
    first = env.reset()[0]
    second = env.reset()[0]
    assert first.tobytes() != second.tobytes(), "noise differs between episodes"


def test_the_observation_fields_are_what_the_docs_say() -> None:
    env = AttitudeEnv(scenario="step", **SHORT)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (21,)
    # Step case: x0 = 0, reference a constant step, no noise.
    np.testing.assert_array_equal(obs[0:6], 0.0)
    np.testing.assert_allclose(obs[6:9], np.radians([3.0, 1.0, 2.0]), rtol=1e-6)
    np.testing.assert_array_equal(obs[9:15], 0.0)
    np.testing.assert_allclose(obs[15:18], -obs[6:9])
    obs, r, *_ = env.step(np.zeros(3, np.float32))
    assert r == pytest.approx(-np.sum(np.abs(obs[15:18])), rel=1e-5)


def test_full_torque_leaves_the_envelope_and_the_horizon_truncates() -> None:
    env = AttitudeEnv(duration=5.0, max_angle=0.3)
    env.reset(seed=0)
    steps = 0
    for _ in range(500):
        _, _, term, trunc, _ = env.step(np.ones(3, np.float32))
        steps += 1
        if term:
            break
    assert term and not trunc and steps < 500
    env = AttitudeEnv(duration=0.1, control_dt=0.01)
    env.reset(seed=0)
    flags = [env.step(np.zeros(3, np.float32))[3] for _ in range(10)]
    assert flags == [False] * 9 + [True]


def test_the_vector_env_is_n_single_envs_bit_for_bit() -> None:
    n, steps = 5, 40
    sampler = qtra.ScenarioSampler("noise", {"inertia_scale": qtra.draw.uniform(0.7, 1.3)})
    venv = gymnasium.make_vec(
        "qtra/Attitude-v0", num_envs=n, vectorization_mode="vector_entry_point", scenario=sampler,
        duration=0.2, plant="rigid_body",
    )
    assert isinstance(venv.unwrapped, AttitudeVectorEnv)
    assert venv.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 3)).astype(np.float32)
    obs, _ = venv.reset(seed=10)
    vec = [obs]
    for a in actions:
        vec.append(venv.step(a)[0])
    vec_arr = np.array(vec)
    for i in range(n):
        env = AttitudeEnv(scenario=sampler, duration=0.2, plant="rigid_body")
        single = [env.reset(seed=10 + i)[0]]
        done = False
        for a in actions:
            if done:
                # NEXT_STEP autoreset: the vector env's next episode.
                single.append(env.reset()[0])
                done = False
                continue
            o, _, te, tr, _ = env.step(a[i])
            single.append(o)
            done = te or tr
        assert np.array(single).tobytes() == vec_arr[:, i].tobytes(), f"env {i}"


def test_the_lane_engine_is_the_scalar_loop_bit_for_bit() -> None:
    # Seven envs (a padded lane group), envs that leave the envelope and
    # restart while the others fly on, noise drawn through held substeps,
    # sampled inertia, a disturbance and a tracking reference.
    sampler = qtra.ScenarioSampler("noise", {"inertia_scale": qtra.draw.uniform(0.7, 1.3)})
    n, steps = 7, 60
    actions = np.random.default_rng(3).uniform(-1, 1, (steps, n, 3)).astype(np.float32)
    actions[:, 2] *= 30.0  # clipped to ±1: full torque, env 2 leaves the envelope
    for scenario in (sampler, "disturbance", "tracking"):
        for substeps in (1, 3):
            runs = {}
            for engine, threads in (("scalar", 1), ("lanes", 1), ("lanes", 2)):
                env = AttitudeVectorEnv(
                    n, threads=threads, scenario=scenario, engine=engine, control_dt=0.01 * substeps,
                    sim_substeps=substeps, duration=0.3 * substeps, max_angle=0.05, copy=True,
                )
                assert env.batch.engine == engine
                out = [env.reset(seed=4)[0].tobytes()]
                for a in actions:
                    o, r, te, tr, info = env.step(a)
                    out += [o.tobytes(), r.tobytes(), te.tobytes(), tr.tobytes(), info["t"].tobytes()]
                runs[engine, threads] = out
            assert runs["lanes", 1] == runs["scalar", 1], (scenario, substeps)
            assert runs["lanes", 2] == runs["scalar", 1], (scenario, substeps)
    assert AttitudeVectorEnv(3).batch.engine == "lanes"
    assert AttitudeVectorEnv(3, plant="rigid_body").batch.engine == "scalar"


def test_bad_options_raise_qtra_error_naming_them() -> None:
    cases = {
        "plant": {"plant": "rocket"},
        "scenario": {"scenario": "storm"},
        "control_dt": {"control_dt": -1.0},
        "sim_substeps": {"sim_substeps": 0},
        "duration": {"duration": float("nan")},
        "max_angle": {"max_angle": 0.0},
        "reward_weights": {"reward_weights": (1.0, -1.0, 0.0)},
        "aircraft": {"aircraft": "big"},
        "windy": {"windy": True},
        "allocator": {"allocator": "fast"},
        "render_mode": {"render_mode": "human"},
        "engine": {"engine": "warp"},
    }
    for name, opts in cases.items():
        with pytest.raises(qtra.QtraError, match=name):
            AttitudeEnv(**opts)
    # h above the plant's RK4 limit, named by the core.
    with pytest.raises(qtra.QtraError, match="dt"):
        AttitudeEnv(control_dt=1.0, sim_substeps=1)
    with pytest.raises(qtra.QtraError, match="engine 'lanes' needs the nominal plant"):
        AttitudeEnv(plant="rigid_body", engine="lanes")
    env = AttitudeVectorEnv(3)
    with pytest.raises(qtra.QtraError, match="actions"):
        env.step(np.zeros((2, 3), np.float32))
    with pytest.raises(qtra.QtraError, match="seeds"):
        env.reset(seed=[1, 2])


def test_render_draws_an_rgb_array() -> None:
    env = AttitudeEnv(render_mode="rgb_array", **SHORT)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(3, np.float32))
    img = env.render()
    assert img is not None and img.dtype == np.uint8 and img.shape[2] == 3
    assert img.min() < 128 < img.max(), "something is drawn"


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_a_vector_env_made_before_a_fork_steps_in_the_child_as_in_the_parent() -> None:
    # Its helper threads do not survive the fork: the child steps every env
    # on its one thread, and gets the parent's bits.
    env = AttitudeVectorEnv(301, threads=2, scenario="noise", duration=0.1)
    env.reset(seed=3)
    a = np.random.default_rng(1).uniform(-1, 1, (301, 3)).astype(np.float32)
    env.step(a)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            os.write(write, env.step(a)[0].tobytes())
        finally:
            os._exit(0)
    os.close(write)
    chunks = []
    while select.select([read], [], [], 30.0)[0]:
        chunk = os.read(read, 1 << 16)
        if not chunk:
            break
        chunks.append(chunk)
    else:
        os.kill(pid, signal.SIGKILL)
    os.close(read)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, "the child hung or failed"
    assert b"".join(chunks) == env.step(a)[0].tobytes()


def test_the_vector_env_is_the_same_for_any_thread_count_and_a_mask_resets_only_its_envs() -> None:
    sampler = qtra.ScenarioSampler("noise", {"inertia_scale": qtra.draw.uniform(0.7, 1.3)})
    # 301 envs: stepped by more than the calling thread (from 128), in
    # blocks of uneven size, the last lane group padded.
    runs = []
    for threads, engine in ((1, "lanes"), (2, "lanes"), (3, "lanes"), (2, "scalar")):
        env = AttitudeVectorEnv(301, threads=threads, scenario=sampler, duration=0.1, engine=engine)
        obs = [env.reset(seed=5)[0]]
        a = np.random.default_rng(2).uniform(-1, 1, (301, 3)).astype(np.float32)
        for _ in range(15):
            obs.append(env.step(a)[0])
        runs.append(np.array(obs))
    assert all(r.tobytes() == runs[0].tobytes() for r in runs[1:])
    env = AttitudeVectorEnv(4, scenario="noise")
    env.reset(seed=0)
    before = env.step(np.zeros((4, 3), np.float32))[0]
    mask = np.array([True, False, True, False])
    after, _ = env.reset(seed=[7, 8, 9, 10], options={"reset_mask": mask})
    assert np.array_equal(after[~mask], before[~mask]), "unmasked envs untouched"
    assert np.all(env.batch.time[mask] == 0.0) and np.all(env.batch.time[~mask] > 0.0)


def test_finished_episodes_are_logged_to_mcap_with_the_simulate_topics(tmp_path) -> None:
    env = AttitudeEnv(scenario="noise", duration=0.05, control_dt=0.01, sim_substeps=10, log_dir=tmp_path)
    obs = [env.reset(seed=1)[0]]
    done = False
    while not done:
        o, _, te, tr, _ = env.step(np.full(3, 0.2, np.float32))
        obs.append(o)
        done = te or tr
    log = qtra.read_log(tmp_path / "env0_episode1.mcap")
    assert log.controller == "python" and log.scenario == "noise"
    assert len(log.t) == 50  # 5 control steps of 10 substeps
    # The observation at each control step is the logged measurement there.
    np.testing.assert_array_equal(np.array(obs[:-1])[:, :6], log.measured[::10].astype(np.float32))
    np.testing.assert_allclose(log.control, 0.2 * np.array(env.batch.u_max)[None, :].repeat(50, 0))
    with pytest.raises(qtra.QtraError, match="log_dir"):
        AttitudeEnv(log_dir=tmp_path / "missing")


def test_the_dict_observation_holds_the_flat_fields_and_passes_check_env() -> None:
    env = gymnasium.make("qtra/Attitude-v0", observation="dict", scenario="noise", **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    flat, fields = AttitudeEnv(scenario="noise", **SHORT), AttitudeEnv(observation="dict", scenario="noise", **SHORT)
    a, b = flat.reset(seed=7)[0], fields.reset(seed=7)[0]
    action = np.array([0.3, -0.2, 0.1], np.float32)
    for _ in range(3):
        assert set(b) == {name for name, _ in qtra.gym.OBS_FIELDS}
        for name, sl in qtra.gym.OBS_FIELDS:
            assert b[name].dtype == np.float32
            np.testing.assert_array_equal(b[name], a[sl])
        a, b = flat.step(action)[0], fields.step(action)[0]
    # The vector env: the same fields with a leading env axis.
    vec = AttitudeVectorEnv(5, observation="dict", **SHORT)
    obs, _ = vec.reset(seed=1)
    assert vec.observation_space.contains(obs)
    flat_vec = AttitudeVectorEnv(5, **SHORT).reset(seed=1)[0]
    for name, sl in qtra.gym.OBS_FIELDS:
        np.testing.assert_array_equal(obs[name], flat_vec[:, sl])


def test_the_vector_env_renders_its_first_envs_each_from_its_current_episode() -> None:
    # Episodes of 5 control steps: the 8th step is the 2nd of the next episode.
    env = AttitudeVectorEnv(6, render_mode="rgb_array", render_envs=2, duration=0.05, control_dt=0.01)
    env.reset(seed=0)
    for _ in range(8):
        env.step(np.zeros((6, 3), np.float32))
    frames = env.render()
    assert frames is not None and len(frames) == 2
    for img in frames:
        assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
        assert img.min() < 128 < img.max(), "something is drawn"
    # Each drawn history restarted at the autoreset: first observation + 2 steps.
    assert [len(h) for h in env._histories] == [3, 3]
    assert AttitudeVectorEnv(2).render() is None
    with pytest.raises(qtra.QtraError, match="render_envs"):
        AttitudeVectorEnv(2, render_mode="rgb_array", render_envs=0)
    with pytest.raises(qtra.QtraError, match="observation"):
        AttitudeEnv(observation="tree")


def test_actuator_actions_fly_the_rigid_body_without_the_allocator(tmp_path) -> None:
    opts = {"plant": "rigid_body", "action": "actuators", "duration": 0.05, "control_dt": 0.01, "sim_substeps": 10}
    env = gymnasium.make("qtra/Attitude-v0", **{**opts, "duration": 0.5})
    assert env.action_space.shape == (8,)
    check_env(env.unwrapped, skip_render_check=True)
    air = qtra.Aircraft()
    env = AttitudeEnv(scenario="step", log_dir=tmp_path, **opts)
    env.reset(seed=0)
    # Speeds at 60 % of the range, tilts at ±0.5 γ_max (out-of-range and
    # NaN entries: clipped, and the previous command held).
    action = np.array([0.2, 0.2, 0.2, 0.2, 0.5, -0.5, 0.5, -0.5], np.float32)
    speed = air.rotor_speed_min + 0.6 * (air.rotor_speed_max - air.rotor_speed_min)
    env.step(action)
    done = False
    while not done:
        nudged = action.copy()
        nudged[0], nudged[5] = 3.0, np.nan
        _, r, te, tr, _ = env.step(nudged)
        assert np.isfinite(r)
        done = te or tr
    log = qtra.read_log(tmp_path / "env0_episode1.mcap")
    assert len(log.t) == 50
    np.testing.assert_allclose(log.rotor_speed_cmd[:10], speed, rtol=1e-6)
    tilts = 0.5 * air.tilt_max * np.array([1.0, -1.0, 1.0, -1.0])
    np.testing.assert_allclose(log.tilt_cmd[:10], np.broadcast_to(tilts, (10, 4)), rtol=1e-6)
    later = log.rotor_speed_cmd[10:]
    np.testing.assert_allclose(later[:, 0], air.rotor_speed_max)  # 3.0 clipped to 1
    np.testing.assert_allclose(log.tilt_cmd[10:, 1], -0.5 * air.tilt_max, rtol=1e-6)  # NaN holds
    # The rotors' lag acts: the speeds move toward the command, not onto it.
    assert np.all(np.diff(log.rotor_speed[:10, 1]) != 0.0)
    assert np.all(np.abs(log.rotor_speed[:10, 1] - speed) > 0.0)
    # Only the rigid body has actuators; a bad name is named.
    with pytest.raises(qtra.QtraError, match="action"):
        AttitudeEnv(action="actuators")
    with pytest.raises(qtra.QtraError, match="action"):
        AttitudeEnv(plant="rigid_body", action="motors")
    vec = AttitudeVectorEnv(3, **opts)
    vec.reset(seed=0)
    with pytest.raises(qtra.QtraError, match=r"actions must have shape \(3, 8\)"):
        vec.step(np.zeros((3, 3), np.float32))
    assert vec.step(np.zeros((3, 8), np.float32))[0].shape == (3, 21)
