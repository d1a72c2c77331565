"""A controller written in Python flown by the Rust loop (docs/API.md, simulate)."""

from __future__ import annotations

import numpy as np
import pytest
import qtra
from reference_model import SmcSat


class ReferenceSmcSat:
    """smc_sat written from docs/MODEL.md §5 (tests' reference model), as a qtra.Controller."""

    def __init__(self, gains: dict) -> None:
        self.law = SmcSat(gains)
        self.resets = 0
        self.calls: list[float] = []

    def reset(self) -> None:
        self.resets += 1

    def update(self, t, measured, reference):
        self.calls.append(t)
        assert measured.shape == (6,) and reference.shape == (3, 3)
        return self.law(measured, reference[:, 0], reference[:, 1], reference[:, 2], 1e-3)


@pytest.mark.parametrize("scenario", qtra.SCENARIOS)
def test_a_python_smc_sat_flies_like_the_built_in_one(scenario):
    gains = {k: np.asarray(v) for k, v in qtra.default_gains("smc_sat").items()}
    mine = ReferenceSmcSat(gains)
    py = qtra.simulate(mine, scenario, duration=3.0)
    rust = qtra.simulate("smc_sat", scenario, duration=3.0)
    assert py.controller == "python"
    assert mine.resets == 1
    assert mine.calls[:3] == [0.0, 1e-3, 2e-3] and len(mine.calls) == len(rust.t)
    # The same law from the same inputs: agreement to rounding, step by step.
    assert np.max(np.abs(py.state - rust.state)) < 1e-9
    assert np.max(np.abs(py.control - rust.control)) < 1e-9
    assert np.isnan(py.sliding).all() and np.isnan(py.mu).all()
    for name, value in rust.metrics.items():
        np.testing.assert_allclose(py.metrics[name], value, rtol=1e-6, atol=1e-12, err_msg=name)


def test_a_plain_function_is_a_controller_and_its_torque_is_clamped():
    res = qtra.simulate(lambda t, y, r: [100.0, -100.0, 0.0], "step", duration=0.05)
    assert (res.control[:, 0] == 12.0).all() and (res.control[:, 1] == -12.0).all()
    assert res.saturated[:, :2].all()


def test_a_python_controller_flies_the_rigid_body_and_is_logged(tmp_path):
    gains = {k: np.asarray(v) for k, v in qtra.default_gains("smc_sat").items()}
    path = tmp_path / "py.mcap"
    res = qtra.simulate(ReferenceSmcSat(gains), "step", plant="rigid_body", allocator="socp", duration=0.5, log=path)
    assert res.rotor_speed.shape == (500, 4)
    back = qtra.read_log(path)
    assert back.controller == "python" and back.gains == {}
    np.testing.assert_array_equal(back.state, res.state)


class Boom(Exception):
    pass


def test_an_exception_in_the_controller_propagates_as_itself_and_stops_the_run():
    calls = []

    def controller(t, y, r):
        calls.append(t)
        if len(calls) == 7:
            raise Boom("at the seventh step")
        return np.zeros(3)

    with pytest.raises(Boom, match="seventh") as info:
        qtra.simulate(controller, "step", duration=1.0)
    assert len(calls) == 7, "the run stopped at the failing step"
    assert any(frame.name == "controller" for frame in info.traceback), "its own traceback"


@pytest.mark.parametrize(
    ("output", "what"),
    [
        ([1.0, 2.0], "2 values"),
        (np.zeros((3, 1)), "shape"),
        ([0.0, np.nan, 0.0], "nan"),
        ("abc", "abc"),
        (None, "None"),
    ],
)
def test_a_wrong_output_is_a_qtra_error_naming_the_step(output, what):
    def controller(t, y, r):
        return np.zeros(3) if t < 0.0045 else output

    with pytest.raises(qtra.QtraError, match=r"step 5 \(t = 0\.005 s\)") as info:
        qtra.simulate(controller, "step", duration=0.1)
    assert what in str(info.value)


def test_gains_with_a_python_controller_and_a_non_controller_are_qtra_errors():
    with pytest.raises(qtra.QtraError, match="gains"):
        qtra.simulate(lambda t, y, r: np.zeros(3), "step", gains={"c": [1, 1, 1]})
    with pytest.raises(qtra.QtraError, match="controller must be a name"):
        qtra.simulate(42, "step")  # type: ignore[arg-type]
    # A dict has a callable update(), but it is data, not a controller.
    with pytest.raises(qtra.QtraError, match="controller must be a name"):
        qtra.simulate({}, "step")  # type: ignore[arg-type]
