"""qtra.Scenario: your own reference and disturbance (docs/API.md, docs/MODEL.md §4, §6)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
import qtra
from reference_model import chirp, closed_loop_world, gust, tensor

HEAVY = dict(mass=9.0, ixx=6.2, iyy=4.4, izz=3.9, ixz=0.05, torque_limit=(16.0, 16.0, 6.0))


class PD:
    """A PD law with feedforward on the aircraft's own inertia (a Python controller)."""

    def __init__(self, inertia: np.ndarray) -> None:
        self.inertia = inertia

    def __call__(self, t, y, ref):
        e, ed = y[0::2] - ref[:, 0], y[1::2] - ref[:, 1]
        return self.inertia @ (ref[:, 2] - 30.0 * e - 9.0 * ed)

    def update(self, t, y, ref):
        return self(t, y, ref)


def wind(t: float) -> np.ndarray:
    """A disturbance callable, rad/s²."""
    return np.array([0.2 * np.sin(3.1 * t), -0.1 * np.cos(1.7 * t) + 0.05, 0.03 * t])


def test_the_bar_own_aircraft_reference_disturbance_and_controller_agree_with_model_md():
    aircraft = qtra.Aircraft(**HEAVY)
    scenario = qtra.Scenario(
        reference=qtra.reference.chirp(
            amplitude=[0.05, 0.03, 0.02], f0=0.2, f1=1.5, sweep=2.0, offset=[0.0, 0.01, 0.0]
        ),
        disturbance=qtra.disturbance.gust(start=0.7, duration=0.8, amplitude=[0.4, -0.3, 0.2])
        + qtra.disturbance.function(wind),
        duration=3.0,
        inertia_scale=1.05,
        name="bar",
    )
    model = tensor(6.2, 4.4, 3.9, 0.05)
    res = qtra.simulate(PD(model), scenario, aircraft=aircraft)
    assert res.scenario == "bar" and res.duration == 3.0 and len(res.t) == 3000

    def reference(t):
        return chirp([0.05, 0.03, 0.02], 0.2, 1.5, 2.0, [0.0, 0.01, 0.0], t)

    def disturbance(t):
        return gust(0.7, 0.8, [0.4, -0.3, 0.2], t) + wind(t)

    states, controls = closed_loop_world(
        PD(model), tensor(6.2, 4.4, 3.9, 0.05, 1.05), HEAVY["torque_limit"], reference, disturbance, 1e-3, 3.0
    )
    err = np.max(np.abs(res.state - states))
    assert err < 1e-9, err
    assert np.max(np.abs(res.control - controls)) < 1e-7
    assert np.max(np.abs(res.state)) > 0.02, "the run moved"


def test_a_callable_reference_equals_its_table_and_the_paper_case_is_bit_for_bit():
    paper = qtra.Scenario.paper("tracking")
    np.testing.assert_array_equal(
        qtra.simulate("annsmc", paper, duration=2.0).state, qtra.simulate("annsmc", "tracking", duration=2.0).state
    )
    for name in qtra.SCENARIOS:
        a = qtra.simulate("smc_sat", qtra.Scenario.paper(name), duration=1.0, seed=3)
        b = qtra.simulate("smc_sat", name, duration=1.0, seed=3)
        np.testing.assert_array_equal(a.state, b.state)
        assert a.scenario == name

    def full(t):
        r, rd, rdd = chirp([0.05, 0.03, 0.02], 0.2, 1.5, 2.0, [0.0, 0.0, 0.0], t)
        return np.stack([r, rd, rdd])

    built_in = qtra.Scenario(qtra.reference.chirp([0.05, 0.03, 0.02], 0.2, 1.5, 2.0), duration=2.0)
    a = qtra.simulate("smc_sat", built_in)
    b = qtra.simulate("smc_sat", qtra.Scenario(full, duration=2.0))
    assert np.max(np.abs(a.state - b.state)) < 1e-12
    # t -> r only: derivatives by central differences (error ~ δ²·r⁽³⁾/6).
    c = qtra.simulate("smc_sat", qtra.Scenario(lambda t: full(t)[0], duration=2.0))
    assert np.max(np.abs(c.reference - a.reference)) < 1e-6
    assert np.max(np.abs(c.state - a.state)) < 1e-7


def test_a_callable_disturbance_is_called_at_the_stage_times_only_before_the_run():
    calls: list[float] = []

    def d(t):
        calls.append(t)
        return np.array([0.1, 0.0, -0.1]) * np.sin(t)

    s = qtra.Scenario(qtra.reference.step([0.01, 0.0, 0.0]), disturbance=d, duration=0.01)
    qtra.simulate("smc_sat", s)
    t = np.arange(10) * 1e-3
    want = np.stack([t, t + 0.5e-3, t + 1e-3], axis=1).reshape(-1)
    assert calls == list(want)


def test_samples_are_splined_and_a_chirp_from_samples_tracks_the_analytic_one():
    t = np.linspace(0.0, 3.0, 601)
    r = np.stack([0.05 * np.sin(2 * t), 0.02 * np.cos(t), 0.01 * t], axis=1)
    s = qtra.Scenario((t, r), duration=3.0)
    res = qtra.simulate("smc_sat", s)
    tk = res.t
    want_r = np.stack([0.05 * np.sin(2 * tk), 0.02 * np.cos(tk), 0.01 * tk], axis=1)
    want_rd = np.stack([0.1 * np.cos(2 * tk), -0.02 * np.sin(tk), 0.01 + 0 * tk], axis=1)
    assert np.max(np.abs(res.reference[:, 0::2] - want_r)) < 1e-8
    assert np.max(np.abs(res.reference[:, 1::2] - want_rd)) < 1e-5
    with pytest.raises(qtra.QtraError, match=r"reference: samples cover \[0, 3\] s but the run needs t = 3.001 s"):
        qtra.simulate("smc_sat", s, duration=3.002)


def test_a_scenario_is_a_value_that_round_trips():
    s = qtra.Scenario(
        qtra.reference.sine(0.02, [1.0, 2.0, 3.0]),
        disturbance=qtra.disturbance.gust(1.0, 0.5, 0.3) + qtra.disturbance.turbulence(0.1, tau=0.4, seed=7),
        noise=0.001,
        inertia_scale=1.2,
        initial_state=[0.01, 0, 0, 0, 0, 0],
        name="mine",
    )
    assert s == qtra.Scenario.from_dict(s.to_dict())
    assert s == pickle.loads(pickle.dumps(s))
    # Shapes are stored canonical: one number is every channel's.
    assert qtra.reference.step(0.1) == qtra.reference.step([0.1, 0.1, 0.1])
    assert qtra.reference.step(0.1).params == {"target": [0.1, 0.1, 0.1]}
    assert s != s.replace(noise=0.002)
    assert "qtra.reference.sine(" in repr(s) and "qtra.disturbance.turbulence(" in repr(s)
    import json

    assert qtra.Scenario.from_dict(json.loads(json.dumps(s.to_dict()))) == s
    # A callable travels as itself: pickled by reference.
    f = qtra.Scenario(qtra.reference.function(np.sin), duration=1.0)
    assert pickle.loads(pickle.dumps(f)) == f


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: qtra.Scenario(42), "reference must be a qtra.reference shape"),
        (lambda: qtra.reference.step([0.1, 0.2]), "reference.target must be a number or 3 values"),
        (lambda: qtra.reference.sine(0.1, [1, -1, 0]), r"reference.omega\[1\] must be finite and >= 0, got -1"),
        (lambda: qtra.reference.chirp(0.1, 1.0, 2.0, sweep=0.0), "reference.sweep must be finite and > 0"),
        (lambda: qtra.reference.ramp([0.1, 0, 0], hold=[-1.0, 0, 0]), "reference.hold"),
        (lambda: qtra.reference.multisine(np.ones((9, 3)), np.ones((9, 3))), "1 to 8 components"),
        (lambda: qtra.reference.samples([0, 1, 2], [[0, 0, 0]] * 3), "at least 4 samples"),
        (lambda: qtra.reference.samples([0, 1, 1, 2], [[0, 0, 0]] * 4), "strictly increasing"),
        (lambda: qtra.disturbance.gust(0.0, -1.0, 0.1), "disturbance.duration must be finite and > 0"),
        (lambda: qtra.disturbance.turbulence(0.1, tau=0.0), "disturbance.tau must be finite and > 0"),
        (lambda: qtra.disturbance.turbulence([0.1, -0.1, 0], tau=0.5), r"disturbance.sigma\[1\]"),
        (lambda: qtra.disturbance.constant(math.nan), r"disturbance.value\[0\] must be finite"),
        (
            lambda: (
                qtra.disturbance.constant(1.0)
                + qtra.disturbance.constant(1.0)
                + qtra.disturbance.constant(1.0)
                + qtra.disturbance.constant(1.0)
                + qtra.disturbance.constant(1.0)
            ),
            "at most 4 parts",
        ),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), disturbance="gust"), "disturbance must be None"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), noise=-1.0), "noise must be >= 0"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), noise="x"), "noise must be a real number"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), duration=0.0), "duration must be > 0"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), inertia_scale=math.inf), "inertia_scale must be finite"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), initial_state=[0.0] * 5), "initial_state must be 6 finite"),
        (lambda: qtra.Scenario(qtra.reference.step(0.0), name=3), "name must be a str"),
        (
            lambda: qtra.Scenario.from_dict({"reference": {"kind": "step", "target": 0.0}, "wind": 1}),
            "unknown key 'wind'",
        ),
        (lambda: qtra.Reference.from_dict({"kind": "spiral"}), "unknown reference kind 'spiral'"),
        (lambda: qtra.Disturbance("storm"), "unknown disturbance kind 'storm'"),
        (lambda: qtra.ScenarioSampler("step", {"inertia_scale": qtra.draw.uniform(1.2, 0.8)}), "uniform's hi"),
        (lambda: qtra.ScenarioSampler("step", {"inertia_scale": 0.9}), "draws must be a mapping"),
        (lambda: qtra.ScenarioSampler(42, {}), "template must be a qtra.Scenario"),
        (lambda: qtra.Draw("beta"), "unknown draw kind 'beta'"),
        (lambda: qtra.Scenario.paper("hover"), "unknown name 'hover'"),
    ],
)
def test_bad_input_for_every_new_argument_is_a_qtra_error_naming_it(make, message):
    with pytest.raises(qtra.QtraError, match=message):
        make()


@pytest.mark.parametrize(
    ("output", "message"),
    [
        (lambda t: [0.0, 0.0], r"reference returned shape \(2,\) at t = 0.0 s"),
        (
            lambda t: [0.0, math.nan if t > 0.0025 else 0.0, 0.0],
            r"reference returned a non-finite value at t = 0.003 s",
        ),
        (lambda t: "abc", "reference returned 'abc' at t = 0.0 s"),
    ],
)
def test_a_callable_returning_a_wrong_shape_or_nan_names_the_time(output, message):
    with pytest.raises(qtra.QtraError, match=message):
        qtra.simulate("smc_sat", qtra.Scenario(output, duration=0.01))
    bad = qtra.Scenario(
        qtra.reference.step(0.0), disturbance=lambda t: [0.0, 0.0, math.inf] if t > 0.004 else [0.0] * 3
    )
    with pytest.raises(qtra.QtraError, match=r"disturbance returned a non-finite value at t = 0\.0045\d* s"):
        qtra.simulate("smc_sat", bad, duration=0.01)


def test_simulate_many_and_the_sampler_draw_per_run_from_the_seed():
    template = qtra.Scenario.paper("step").replace(disturbance=qtra.disturbance.paper(), noise=0.01 / 3)
    sampler = qtra.ScenarioSampler(
        template,
        {
            "inertia_scale": qtra.draw.uniform(0.8, 1.2),
            "disturbance.a": qtra.draw.uniform(0.5, 1.5, relative=True),
            "disturbance.t_b": qtra.draw.uniform(0.3, 0.8),
        },
    )
    a, b = sampler.sample(1), sampler.sample(2)
    assert a != b and sampler.sample(1) == a
    assert 0.8 <= a.inertia_scale < 1.2
    batch = qtra.simulate_many("smc_sat", sampler, seeds=[1, 2], duration=1.0, after=0.5, threads=2)
    for i, s in enumerate((a, b)):
        one = qtra.simulate_many("smc_sat", s, seeds=[i + 1], duration=1.0, after=0.5)
        np.testing.assert_array_equal(batch.max_error_after[i], one.max_error_after[0])
    assert sampler == pickle.loads(pickle.dumps(sampler))
    with pytest.raises(qtra.QtraError, match="names no parameter"):
        qtra.ScenarioSampler(template, {"reference.omega": qtra.draw.uniform(0, 1)})
    with pytest.raises(qtra.QtraError, match="unknown sampler path"):
        qtra.ScenarioSampler(template, {"wind": qtra.draw.uniform(0, 1)})
    with pytest.raises(qtra.QtraError, match="built-in shapes only"):
        qtra.ScenarioSampler(qtra.Scenario(np.sin), {"noise": qtra.draw.uniform(0, 1)})
    with pytest.raises(qtra.QtraError, match="the draw of seed"):
        negative = qtra.ScenarioSampler(template, {"inertia_scale": qtra.draw.normal(0.0, 1.0)})
        qtra.simulate_many("smc_sat", negative, seeds=list(range(20)), duration=0.1, after=0.0)


def test_a_turbulent_run_is_reproducible_from_its_seed_and_differs_between_seeds():
    # Variance and correlation time are tested in Rust (crates/qtra-core/src/scenario/disturbance.rs).
    def run(seed: int) -> qtra.SimResult:
        d = qtra.disturbance.turbulence([0.1, 0.2, 0.3], tau=0.5, seed=seed)
        return qtra.simulate("smc_sat", qtra.Scenario(qtra.reference.step(0.0), disturbance=d, duration=1.0))

    np.testing.assert_array_equal(run(1).state, run(1).state)
    assert np.max(np.abs(run(1).state - run(2).state)) > 1e-6


def test_the_cli_flies_a_scenario_from_json_and_says_what_is_wrong_in_one_line(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).parent / "qtra"
    s = qtra.Scenario(qtra.reference.sine(0.02, 2.0), disturbance=qtra.disturbance.gust(0.1, 0.2, 0.5), name="cli")
    path = tmp_path / "s.json"
    path.write_text(json.dumps(s.to_dict()))
    p = subprocess.run(
        [str(script), "simulate", "smc_sat", str(path), "--duration", "0.5"], capture_output=True, text=True
    )
    assert p.returncode == 0, p.stderr
    assert "scenario='cli'" in p.stdout.replace('"', "'")
    path.write_text(json.dumps({**s.to_dict(), "noise": -1.0}))
    p = subprocess.run([str(script), "simulate", "smc_sat", str(path)], capture_output=True, text=True)
    assert p.returncode == 2 and "noise must be >= 0" in p.stderr and "Traceback" not in p.stderr
    p = subprocess.run([str(script), "montecarlo"], capture_output=True, text=True)
    assert p.returncode == 2 and "CONTROLLER and SCENARIO are needed" in p.stderr
    p = subprocess.run([str(script), "montecarlo", "--study", "--runs", "2", "--quiet"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = p.stdout.splitlines()
    assert len(rows) == 2 + 12 and rows[2].startswith("| nominal | annsmc | ") and "/2 (" in rows[2]


def test_a_tuning_problem_takes_scenarios_and_a_paper_one_costs_what_its_name_does():
    # Unconstrained, so that every point is flown (docs/API.md).
    by_name = qtra.TuningProblem("smc_sat", ["step", "tracking"], constrained=False)
    paper = [qtra.Scenario.paper("step"), qtra.Scenario.paper("tracking")]
    by_object = qtra.TuningProblem("smc_sat", paper, constrained=False)
    assert by_object(by_object.x0) == by_name(by_name.x0)
    own = qtra.Scenario(qtra.reference.sine(0.03, 2.0), disturbance=qtra.disturbance.gust(2.0, 0.5, 0.4), name="own")
    p = qtra.TuningProblem("smc_sat", ["step", own], constrained=False)
    assert p.scenarios == ("step", "own")
    assert p(p.x0) != by_name(by_name.x0)
    back = pickle.loads(pickle.dumps(p))
    assert back(back.x0) == p(p.x0) and back.scenarios == p.scenarios
    with pytest.raises(qtra.QtraError, match=r"scenarios\[0\]: a TuningProblem flies scenarios of built-in shapes"):
        qtra.TuningProblem("smc_sat", [qtra.Scenario(np.sin)])
