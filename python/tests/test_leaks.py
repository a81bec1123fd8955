"""No reference or memory leaks over 10,000 calls: the reference counts of the
arguments and the traced Python memory come back to where they were."""

import gc
import sys
import tracemalloc

import numpy as np
import pytest

import spw

CALLS = 10_000


def calls():
    mech = spw.Mechanism()
    full = spw.FullModel(mech)
    fis = spw.FuzzySystem.default_self_tuning()
    q = spw.inverse_kinematics(mech, np.array([0.01, 0.0, 0.1]))
    qd = np.array([0.1, -0.2, 0.3])
    tau = np.array([0.05, 0.05, 0.05])
    batch = np.tile(q, (4, 1))
    x = np.array([0.3, -0.2])
    bad = np.array([0.0, 0.0, 1.0])
    sc = spw.Scenario.default()
    plant = spw.Plant(sc)
    q0 = sc.reference(0.0)["q"]
    hold = full.gravity(q0)
    plant.reset(q0, np.zeros(3))

    still = np.zeros(3)  # made once: `np.zeros(3)` without a dtype keeps a reference to float64 per call (NumPy 2.4.6)

    def advance():
        if plant.t > 0.05:
            plant.reset(q0, still)
        plant.advance(hold, 1e-3)

    long = spw.Scenario.default()
    long.set("sim.control_rate", 3000.0)  # 15,001 control steps: enough for every call
    sim = spw.Simulation(long)
    return {
        "plant_advance": (advance, (plant, hold)),
        "simulation_step": (lambda: sim.step(), (sim,)),
        "forward_dynamics": (lambda: full.forward_dynamics(q, qd, tau), (full, q, qd, tau)),
        "batch_mass_matrix": (lambda: full.mass_matrix(batch), (full, batch)),
        "energy": (lambda: full.energy(q, qd), (full, q, qd)),
        "inverse_kinematics": (lambda: spw.inverse_kinematics(mech, batch[0] * 0 + [0.01, 0, 0.1]), (mech,)),
        "jacobian": (lambda: spw.jacobian(mech, q), (mech, q)),
        "fuzzy": (lambda: fis.evaluate(x), (fis, x)),
        "unreachable_error": (lambda: _raises(lambda: spw.inverse_kinematics(mech, bad)), (mech, bad)),
        "params": (lambda: mech.params, (mech,)),
    }


def _raises(f):
    try:
        f()
    except spw.SpwError:
        return None
    raise AssertionError("expected an SpwError")


@pytest.mark.parametrize("name", list(calls()))
def test_no_leak_over_10000_calls(name):
    f, args = calls()[name]
    for _ in range(100):  # warm up caches (compiled fuzzy system, interned strings)
        f()
    # The float64 descriptor too: the binding hands NumPy a new reference
    # to it for every array it makes.
    args = (*args, np.dtype(np.float64))
    gc.collect()
    counts = [sys.getrefcount(a) for a in args]
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(CALLS):
        f()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    assert [sys.getrefcount(a) for a in args] == counts
    grown = sum(s.size_diff for s in after.compare_to(before, "filename"))
    # A leak of one small object per call would be >= 10,000 x 16 bytes.
    assert grown < 20_000, f"{grown} bytes more after {CALLS} calls"
