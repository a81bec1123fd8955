"""spw.Plant driven from Python: the example's PD equals spw's computed
torque to the last bit, and bad input raises."""

import sys

import numpy as np
import pytest

import spw
from conftest import ROOT

sys.path.insert(0, str(ROOT / "python" / "examples"))
import pd_plant  # noqa: E402


@pytest.mark.parametrize("extra", [{}, {"plant.payload_mass": 0.01, "plant.friction.viscous": [1e-3, 1e-3, 1e-3]}])
def test_python_pd_equals_spw_computed_torque(extra):
    sc = spw.Scenario.default()
    sc.set("sim.duration", 1.0)
    for k, v in extra.items():
        sc.set(k, v)
    kp, kd = [350.0, 400.0, 450.0], [35.0, 40.0, 45.0]
    log = pd_plant.run_pd(sc, kp, kd)
    sc.set("controller", {"kind": "computed_torque", "kp": kp, "kd": kd})
    res = sc.run().timeseries
    assert len(log["t"]) == len(res["t"]) == 1001
    assert np.array_equal(log["t"], res["t"])
    for i in range(3):
        assert np.array_equal(log["q"][:, i], res[f"q_{i + 1}"])
        assert np.array_equal(log["qd"][:, i], res[f"dq_{i + 1}"])
        assert np.array_equal(log["tau"][:, i], res[f"tau_{i + 1}"])
    assert np.array_equal(log["task_error"], res["task_error"])


def test_reference_equals_the_logged_reference():
    sc = spw.Scenario.default()
    res = sc.run().timeseries
    ref = sc.reference(res["t"])
    for i in range(3):
        assert np.array_equal(ref["q"][:, i], res[f"q_ref_{i + 1}"])
        assert np.array_equal(ref["qd"][:, i], res[f"dq_ref_{i + 1}"])
    for i, c in enumerate("xyz"):
        assert np.array_equal(ref["p"][:, i], res[f"p_ref_{c}"])
    one = sc.reference(0.5)
    assert one["q"].shape == (3,)


def test_plant_state_and_errors():
    sc = spw.Scenario.default()
    plant = spw.Plant(sc)
    q0 = sc.reference(0.0)["q"]
    plant.reset(q0, np.zeros(3))
    assert plant.t == 0.0 and np.array_equal(plant.q, q0)
    assert np.array_equal(plant.torque_limit, [2.0, 2.0, 2.0])
    q, qd = plant.advance(np.zeros(3), 1e-3)
    assert plant.t == 1e-3 and plant.integrator_steps == 1
    assert np.array_equal(q, plant.q) and np.array_equal(qd, plant.qd)
    # Gravity pulls the unpowered wrist: it moves, and energy is conserved
    # without friction (one RK4 step of 1 ms: far below 1e-9 J).
    full = spw.FullModel()
    e0 = sum(full.energy(q0, np.zeros(3)))
    e1 = sum(full.energy(q, qd))
    assert np.any(qd != 0) and abs(e1 - e0) < 1e-9
    with pytest.raises(spw.SpwError, match=r"`tau` must have shape \(3,\)"):
        plant.advance(np.zeros((2, 3)), 1e-3)
    with pytest.raises(spw.SpwError, match="non-finite number in `tau`"):
        plant.advance([np.nan, 0.0, 0.0], 1e-3)
    with pytest.raises(spw.SpwError, match=r"invalid value for `dt`: -0.001 \(the time to hold the torque must be positive and finite\)"):
        plant.advance(np.zeros(3), -1e-3)
    with pytest.raises(spw.SingularError):
        plant.reset([np.pi / 2] * 3)
    assert plant.t == 1e-3 and np.array_equal(plant.q, q)  # unchanged by the errors
