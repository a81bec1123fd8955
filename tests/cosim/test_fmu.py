"""The FMUs under FMPy: valid, exact against spw's own integration and
`spw simulate`, rollback, several instances, errors with messages."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

import master
from master import Slave, joints


def test_both_fmus_pass_fmpy_validation(fmus):
    for part, path in fmus.items():
        assert validate_fmu(str(path)) == [], part


def test_model_descriptions_list_the_issue_variables(fmus):
    plant = Slave(fmus["plant"], "p")
    for name in joints("tau") + joints("q") + joints("qd") + ["px", "py", "pz", "cond_J"]:
        assert name in plant.vr, name
    for name in ["plant.master_mass", "plant.payload_mass", "plant.friction.viscous[1]",
                 "sim.integrator.kind", "sim.integrator.step", "q0_1", "qd0_3"]:
        assert name in plant.vr, name
    ctrl = Slave(fmus["controller"], "c")
    for name in joints("q_ref") + joints("qdd_ref") + joints("tau") + joints("kp") + joints("kd"):
        assert name in ctrl.vr, name
    assert ctrl.md.modelVariables[ctrl.vr["controller.fis"]].start == "default_self_tuning.fis"
    plant.fmu.freeInstance()
    ctrl.fmu.freeInstance()


def test_plant_under_a_torque_table_matches_spws_integration_to_1e_12(fmus, spw_eval):
    """FMPy's simulate_fmu against RK4 in Python over spw's own forward
    dynamics (`spw eval`): the same held torques, one RK4 step per 1 ms (the exported default)."""
    plant = Slave(fmus["plant"], "p")
    start = {v.name: float(v.start) for v in plant.md.modelVariables if v.name in ("q0_1", "q0_2", "q0_3", "qd0_1", "qd0_2", "qd0_3")}
    plant.fmu.freeInstance()
    q0 = [start[f"q0_{i}"] for i in (1, 2, 3)]
    qd0 = [start[f"qd0_{i}"] for i in (1, 2, 3)]
    g = spw_eval(op="dynamics", q=q0, qd=[0, 0, 0])["g"]
    h, n = 1e-3, 200
    times = [k * h for k in range(n + 1)]
    table = [[g[i] + 0.02 * math.sin(2 * math.pi * 5 * t + i) for i in range(3)] for t in times]
    signals = np.array([(t, *tau) for t, tau in zip(times, table)],
                       dtype=[("time", float), ("tau1", float), ("tau2", float), ("tau3", float)])
    result = simulate_fmu(str(fmus["plant"]), stop_time=n * h, step_size=h, output_interval=h,
                          input=signals, output=joints("q") + joints("qd"))
    assert len(result) == n + 1

    def f(t, x, tau):
        qdd = spw_eval(op="forward_dynamics", q=list(x[:3]), qd=list(x[3:]), tau=tau)["qdd"]
        return np.concatenate([x[3:], qdd])

    x = np.array(q0 + qd0)
    worst = 0.0
    for k in range(n + 1):
        row = result[k]
        assert abs(row["time"] - times[k]) < 1e-12
        got = np.array([row[name] for name in joints("q") + joints("qd")])
        worst = max(worst, np.abs(got - x).max())
        if k < n:
            # The exported scenario's integrator: RK4 at 1 ms, one step per period.
            x = master.rk4_advance(lambda t, s: f(t, s, table[k]), times[k], times[k] + h, x, 1e-3)
    assert worst <= 1e-12, worst


def test_cosimulation_of_both_fmus_reproduces_spw_simulate_to_1e_9_rad(fmus, tmp_path):
    out = tmp_path / "run"
    master.run_spw("simulate", "--no-figures", "--out", out)
    rows = master.read_timeseries(out / "timeseries.csv")
    reference = master.paper_reference(1e-3)
    assert len(reference) == len(rows) == 5001
    # The reference the master feeds is the one spw simulate used.
    for r, row in zip(reference, rows):
        for i in range(3):
            assert r["q"][i] == float(row[f"q_ref_{i + 1}"])
            assert r["qd"][i] == float(row[f"dq_ref_{i + 1}"])
    ts, qs, qds, taus, _ = master.cosimulate(fmus["plant"], fmus["controller"], reference)
    q_err = max(abs(q[i] - float(row[f"q_{i + 1}"])) for q, row in zip(qs, rows) for i in range(3))
    qd_err = max(abs(qd[i] - float(row[f"dq_{i + 1}"])) for qd, row in zip(qds, rows) for i in range(3))
    assert q_err <= 1e-9, q_err
    assert qd_err <= 1e-7, qd_err
    # The run is not trivial: the wrist moved through about 80 degrees.
    assert max(abs(q[0] - qs[0][0]) for q in qs) > 0.5


def test_rollback_with_get_and_set_state_reproduces_a_step_exactly(fmus, tmp_path):
    # The paper's controller is a static map of the sample; a PID keeps an
    # integrator, the state a rollback must restore.
    scenario = tmp_path / "pid.toml"
    scenario.write_text('name = "pid"\n[controller]\nkind = "pid"\nki = 50.0\n')
    pid = master.export_fmu("controller", tmp_path / "pid.fmu", scenario)
    for part, path in (("plant", fmus["plant"]), ("controller", pid)):
        s = Slave(path, part)
        s.initialize()
        outs = [v.name for v in s.md.modelVariables if v.causality == "output"]
        if part == "controller":
            s.set("q1", 0.5)
        else:
            s.fmu.setReal(s.refs(joints("tau")), [0.1, -0.05, 0.02])
        s.fmu.doStep(0.0, 1e-3)
        state = s.fmu.getFMUstate()
        s.fmu.doStep(1e-3, 1e-3)
        first = s.get(outs)
        s.fmu.doStep(2e-3, 1e-3)
        assert s.get(outs) != first
        s.fmu.setFMUstate(state)
        s.fmu.doStep(1e-3, 1e-3)
        assert s.get(outs) == first, part
        # The same through serialisation.
        blob = s.fmu.serializeFMUstate(state)
        s.fmu.doStep(2e-3, 1e-3)
        restored = s.fmu.deSerializeFMUstate(blob)
        s.fmu.setFMUstate(restored)
        s.fmu.doStep(1e-3, 1e-3)
        assert s.get(outs) == first, part
        s.fmu.freeFMUstate(state)
        s.fmu.freeFMUstate(restored)
        # Reset: back to the start values, ready to initialise again.
        s.fmu.reset()
        s.initialize()
        s.free()
        assert s.errors() == []


def test_two_plant_instances_in_one_process_do_not_interfere(fmus):
    def run(slave, tau, steps):
        out = []
        for k in range(steps):
            slave.fmu.setReal(slave.refs(joints("tau")), tau)
            slave.fmu.doStep(k * 1e-3, 1e-3)
            out.append(slave.get(joints("q") + joints("qd")))
        return out

    alone_a = Slave(fmus["plant"], "a")
    alone_a.initialize()
    expect_a = run(alone_a, [0.1, 0.0, -0.1], 20)
    alone_a.free()
    a = Slave(fmus["plant"], "a")
    b = Slave(fmus["plant"], "b")
    a.initialize()
    b.initialize(q0_1=0.6, qd0_2=0.5)
    got_a, got_b = [], []
    for k in range(20):
        got_a += run_one(a, [0.1, 0.0, -0.1], k)
        got_b += run_one(b, [-0.2, 0.3, 0.0], k)
    assert got_a == expect_a
    assert got_b != got_a
    a.free()
    b.free()


def run_one(slave, tau, k):
    slave.fmu.setReal(slave.refs(joints("tau")), tau)
    slave.fmu.doStep(k * 1e-3, 1e-3)
    return [slave.get(joints("q") + joints("qd"))]


def test_bad_parameter_values_give_fmi2error_with_a_message(fmus):
    s = Slave(fmus["plant"], "p")
    s.fmu.setupExperiment(startTime=0.0)
    s.set("plant.master_mass", -1.0)
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        s.fmu.exitInitializationMode()
    assert e.value.status == 3
    assert any("master_mass" in m and "-1" in m for m in s.errors()), s.log
    s.fmu.freeInstance()

    s = Slave(fmus["plant"], "p")
    with pytest.raises(FMICallException) as e:
        s.set("plant.gravity", float("nan"))
    assert e.value.status == 3
    assert any("plant.gravity" in m and "finite" in m for m in s.errors()), s.log
    with pytest.raises(FMICallException):
        s.set("sim.integrator.kind", 7)
    assert any("Integrator" in m for m in s.errors())
    with pytest.raises(FMICallException):
        s.fmu.setReal([s.vr["q1"]], [0.0])
    assert any("output" in m for m in s.errors())
    s.fmu.freeInstance()

    # A fixed parameter cannot change after initialisation.
    s = Slave(fmus["plant"], "p")
    s.initialize()
    with pytest.raises(FMICallException):
        s.set("plant.platform_mass", 0.1)
    assert any("fixed parameter" in m for m in s.errors())
    s.free()

    # An unreachable initial state, and a step into a singular one: errors, no NaN.
    s = Slave(fmus["plant"], "p")
    s.fmu.setupExperiment(startTime=0.0)
    for i in (1, 2, 3):
        s.set(f"q0_{i}", math.pi / 2)  # every knee straight up: the serial singularity
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.fmu.exitInitializationMode()
    assert any("initial state" in m and "singular" in m for m in s.errors()), s.log
    s.fmu.freeInstance()

    s = Slave(fmus["plant"], "p")
    s.initialize()
    before = s.get(joints("q"))
    s.fmu.setReal(s.refs(joints("tau")), [1e6, 1e6, 1e6])
    s.fmu.setReal([s.vr["tau1"]], [1e6])
    with pytest.raises(FMICallException) as e:
        for k in range(1000):
            s.fmu.doStep(k * 1e-3, 1e-3)
    assert e.value.status == 3
    assert s.errors() and "fmi2DoStep" in s.errors()[-1]
    after = s.get(joints("q") + joints("qd"))
    assert all(math.isfinite(v) for v in after)
    assert after[:3] != before
    s.fmu.freeInstance()


def test_controller_samples_once_per_period_and_says_so(fmus):
    s = Slave(fmus["controller"], "c")
    s.initialize()
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, 2e-3)
    assert any("samples every" in m for m in s.errors())
    s.free()


def test_a_wrong_guid_is_refused(fmus):
    from fmpy.fmi2 import FMU2Slave
    md = master.read_model_description(fmus["plant"])
    d = master.extract(fmus["plant"])
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=d,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    with pytest.raises(Exception, match="instantiate"):
        fmu.instantiate()
