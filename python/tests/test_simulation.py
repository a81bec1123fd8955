"""spw.Simulation stepped from Python equals Scenario.run() equals `spw
simulate`'s timeseries.csv, to the last bit."""

import subprocess

import numpy as np
import pytest

import spw
from conftest import ROOT, read_csv


def stepped(sc):
    sim = spw.Simulation(sc)
    rows = []
    while not sim.done:
        rows.append(sim.step())
    return sim, rows


@pytest.mark.parametrize(
    "changes",
    [
        {},  # the paper's experiment: fuzzy CT-PD
        {"controller": {"kind": "pid"}, "sim.duration": 1.0},
        {"sim.integrator": {"kind": "dormand_prince", "rtol": 1e-8, "atol": 1e-10, "max_step": 1e-3, "min_step": 1e-8}, "sim.duration": 1.0,
         "sim.sensors": {"encoder_counts": 4096, "angle_noise": 1e-4, "velocity": "difference", "seed": 7}},
    ],
)
def test_stepping_equals_run_equals_spw_simulate(changes, cli, tmp_path):
    sc = spw.Scenario.default()
    for k, v in changes.items():
        sc.set(k, v)
    path = tmp_path / "scenario.toml"
    path.write_text(sc.to_toml())
    subprocess.run([cli, "simulate", str(path), "--out", str(tmp_path / "cli"), "--no-figures"],
                   check=True, capture_output=True, cwd=ROOT)
    expected = read_csv(tmp_path / "cli" / "timeseries.csv")
    res = sc.run()
    sim, rows = stepped(sc)
    assert sim.step() is None and sim.outcome == {"status": "completed"}
    assert len(rows) == len(expected["t"]) == sim.rows_logged == sim.control_steps
    for k, v in expected.items():
        column = np.array([r[k] for r in rows])
        assert np.array_equal(column, v, equal_nan=True), k
        assert np.array_equal(res.timeseries[k], v, equal_nan=True), k
    whole = sim.result()
    for k, v in expected.items():
        assert np.array_equal(whole.timeseries[k], v, equal_nan=True), k
    a, b = dict(whole.summary), dict(res.summary)
    a.pop("run_time_s"), b.pop("run_time_s")
    assert a == b


def test_state_accessors_and_run():
    sc = spw.Scenario.default()
    sc.set("sim.duration", 0.01)
    sim = spw.Simulation(sc)
    assert sim.t == 0.0 and sim.tau is None and sim.gains is None and sim.outcome is None
    q0 = sim.q
    row = sim.step()
    assert row["t"] == 0.0 and [row[f"q_{i}"] for i in (1, 2, 3)] == q0.tolist()
    assert sim.t == sim.control_period == 1e-3
    assert sim.tau.tolist() == [row["tau_1"], row["tau_2"], row["tau_3"]]
    kp, kd = sim.gains
    assert kp.tolist() == [row["kp_1"], row["kp_2"], row["kp_3"]]
    assert not np.array_equal(sim.q, q0)
    rest = sim.run()
    assert sim.done and len(rest.timeseries["t"]) == 11
    full = sc.run()
    for k, v in full.timeseries.items():
        assert np.array_equal(rest.timeseries[k], v), k


def test_a_run_that_fails_stops_with_its_reason():
    sc = spw.Scenario.default()
    # Gains far too high for 1 kHz: the loop diverges and says so.
    sc.set("controller", {"kind": "computed_torque", "kp": [1e8] * 3, "kd": [1e5] * 3})
    sc.set("sim.torque_limit", [1e9] * 3)
    sim, rows = stepped(sc)
    assert sim.outcome["status"] == "stopped" and sim.outcome["kind"] == "diverged"
    assert "diverged at t =" in sim.outcome["message"]
    res = sc.run()
    assert not res.completed and res.summary["failure"]["kind"] == "diverged"
    assert len(res.timeseries["t"]) == len(rows)


def test_bad_settings_raise_at_start():
    sc = spw.Scenario.default()
    sc.set("sim.duration", 50.0)
    with pytest.raises(spw.SpwError, match="is longer than the reference"):
        spw.Simulation(sc)
