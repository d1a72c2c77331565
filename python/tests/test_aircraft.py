"""qtra.Aircraft: the aircraft as a validated value, flown by simulate and allocation (docs/API.md)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
import qtra

TABLE1 = dict(mass=6.25, ixx=4.568, iyy=3.109, izz=2.796, ixz=0.028)


def test_the_default_aircraft_is_table_1_and_round_trips():
    a = qtra.Aircraft()
    for k, v in TABLE1.items():
        assert getattr(a, k) == v
    assert a.torque_limit == (12.0, 12.0, 4.0)
    assert a == qtra.Aircraft.from_dict(a.to_dict())
    assert a == pickle.loads(pickle.dumps(a))
    assert a != qtra.Aircraft(mass=7.0)
    assert repr(a).startswith("Aircraft(mass=6.25, ixx=4.568")
    heavy = qtra.Aircraft(mass=9.0, ixx=6.0, torque_limit=[15, 15, 5])
    assert pickle.loads(pickle.dumps(heavy)) == heavy and heavy.torque_limit == (15.0, 15.0, 5.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(mass=0.0), "Aircraft: mass must be finite and > 0, got 0"),
        (dict(mass=math.nan), "Aircraft: mass must be finite and > 0, got NaN"),
        (dict(ixx=math.inf), "Aircraft: ixx must be finite and > 0, got inf"),
        (dict(ixz=4.0), "positive definite"),
        (dict(torque_limit=[1.0, 2.0]), "Aircraft: torque_limit must have 3 values, got 2"),
        (dict(torque_limit=[1.0, -2.0, 3.0]), "Aircraft: torque_limit[1] must be finite and > 0, got -2"),
        (dict(rotor_speed_min=900.0, rotor_speed_max=100.0), "rotor_speed_min must be < rotor_speed_max"),
        (dict(tilt_max=2.0), "tilt_max"),
        (dict(motor_tau=-1.0), "motor_tau"),
        (dict(mass="heavy"), "Aircraft: mass must be a real number"),
        (dict(mass=200.0), "the rotors cannot hover it"),
        (dict(rotor_speed_min=800.0), "the rotors cannot hover it"),
    ],
)
def test_a_bad_field_is_a_qtra_error_naming_it(kwargs, message):
    with pytest.raises(qtra.QtraError) as info:
        qtra.Aircraft(**kwargs)
    assert message in str(info.value)


def test_from_dict_refuses_unknown_fields():
    with pytest.raises(qtra.QtraError, match='unknown Aircraft field "wings"'):
        qtra.Aircraft.from_dict({"wings": 2})


def test_the_default_aircraft_flies_exactly_like_no_aircraft():
    for plant in ("nominal", "rigid_body"):
        a = qtra.simulate("annsmc", "disturbance", plant=plant, duration=2.0)
        b = qtra.simulate("annsmc", "disturbance", plant=plant, duration=2.0, aircraft=qtra.Aircraft())
        np.testing.assert_array_equal(a.state, b.state)


def test_a_heavier_aircraft_and_a_wrong_model_change_the_flight():
    heavy = qtra.Aircraft(ixx=1.3 * 4.568, iyy=1.3 * 3.109, izz=1.3 * 2.796)
    base = qtra.simulate("smc_sat", "step", duration=3.0)
    known = qtra.simulate("smc_sat", "step", duration=3.0, aircraft=heavy)
    wrong = qtra.simulate("smc_sat", "step", duration=3.0, aircraft=heavy, model=qtra.Aircraft())
    assert not np.array_equal(base.state, known.state)
    assert not np.array_equal(known.state, wrong.state)
    # A controller that knows the heavier aircraft tracks the step as closely
    # as the nominal one does; the torque it needs grows with the inertia.
    assert np.abs(known.control).max() > np.abs(base.control).max()
    # The model mismatch is what inertia_scale expresses too: the same run.
    scaled = qtra.simulate_many("smc_sat", "step", duration=3.0, inertia_scale=1.3, after=1.0)
    same = qtra.simulate_many("smc_sat", "step", duration=3.0, aircraft=heavy, model=qtra.Aircraft(), after=1.0)
    np.testing.assert_allclose(same.max_error_after, scaled.max_error_after, rtol=1e-12)


def test_simulate_many_flies_the_aircraft_like_simulate():
    heavy = qtra.Aircraft(mass=8.0, ixx=5.0)
    one = qtra.simulate("dipid", "noise", duration=2.0, seed=3, aircraft=heavy)
    many = qtra.simulate_many("dipid", "noise", duration=2.0, seeds=[3], aircraft=heavy, after=1.0)
    for name, value in one.metrics.items():
        np.testing.assert_array_equal(many.metrics[name][0], value, err_msg=name)


def test_allocation_and_effectiveness_use_the_aircraft():
    wide = qtra.Aircraft(arm=(0.5, 0.5, 0.4))
    assert qtra.effectiveness(wide)["arm"] == pytest.approx([0.5, 0.5, 0.4])
    w = [6.25 * 9.81, 1.0, 0.5, 0.2]
    for method in ("fast", "socp"):
        a = qtra.allocate(w, method=method)
        b = qtra.allocate(w, method=method, aircraft=wide)
        np.testing.assert_allclose(b.achieved, w, atol=1e-6)
        assert not np.allclose(a.thrusts, b.thrusts, atol=1e-9)


@pytest.mark.parametrize("call", ["simulate", "simulate_many", "allocate", "effectiveness"])
def test_an_aircraft_that_is_not_one_is_a_qtra_error(call):
    with pytest.raises(qtra.QtraError, match=r"aircraft must be a qtra\.Aircraft or None"):
        if call == "simulate":
            qtra.simulate("smc", "step", aircraft={"mass": 1.0})  # type: ignore[arg-type]
        elif call == "simulate_many":
            qtra.simulate_many("smc", "step", aircraft=6.25)  # type: ignore[arg-type]
        elif call == "allocate":
            qtra.allocate([60.0, 0, 0, 0], aircraft="heavy")  # type: ignore[arg-type]
        else:
            qtra.effectiveness(aircraft=object())  # type: ignore[arg-type]
    with pytest.raises(qtra.QtraError, match=r"model must be a qtra\.Aircraft or None"):
        qtra.simulate("smc", "step", model=1.0)  # type: ignore[arg-type]


def test_a_tuning_problem_flies_its_aircraft_and_pickles_with_it():
    heavy = qtra.Aircraft(ixx=6.0, iyy=4.0, izz=3.5)
    p = qtra.TuningProblem("smc_sat", ["step"], aircraft=heavy)
    q = qtra.TuningProblem("smc_sat", ["step"])
    assert p(p.x0) != q(q.x0)
    back = pickle.loads(pickle.dumps(p))
    assert back(back.x0) == p(p.x0)
    with pytest.raises(qtra.QtraError, match=r"aircraft must be a qtra\.Aircraft or None"):
        qtra.TuningProblem("smc_sat", ["step"], aircraft="heavy")  # type: ignore[arg-type]


def test_rotor_inertia_adds_the_rotor_torques_on_the_rigid_body_only():
    spun = qtra.Aircraft(rotor_inertia=2e-4)
    still = qtra.Aircraft(rotor_inertia=0.0)
    assert spun.rotor_inertia == 2e-4 and qtra.Aircraft().rotor_inertia == 2e-4
    with pytest.raises(qtra.QtraError, match="Aircraft: rotor_inertia must be finite and >= 0, got -1"):
        qtra.Aircraft(rotor_inertia=-1.0)
    # The nominal model has no rotors.
    a = qtra.simulate("smc_sat", "tracking", duration=2.0, aircraft=still)
    b = qtra.simulate("smc_sat", "tracking", duration=2.0, aircraft=spun)
    np.testing.assert_array_equal(a.state, b.state)
    # The truth plant feels them: yaw above all, where they are as large as the authority.
    a = qtra.simulate("smc_sat", "tracking", plant="rigid_body", duration=2.0, aircraft=still)
    b = qtra.simulate("smc_sat", "tracking", plant="rigid_body", duration=2.0, aircraft=spun)
    dev = np.abs(a.state - b.state).max(axis=0)
    assert dev[4] > 1e-6, dev
    np.testing.assert_array_equal(a.rotor_speed_cmd.shape, b.rotor_speed_cmd.shape)
