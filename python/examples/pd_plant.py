"""A computed-torque PD controller written in Python, driving spw's plant.

The paper's co-simulation: the controller in one program (here Python, in
the paper Simulink), the virtual prototype in another (here spw's full
rigid-body model, in the paper ADAMS), exchanging the torque and the joint
state once per control period under a zero-order hold.

The law is eq. 27 and 34: u = qdd_d + K_D (qd_d - qd) + K_P (q_d - q),
tau = M^(q) u + c^(q, qd) + g^(q) with the paper's lumped estimate, clipped
to the actuator limit. Given the same gains it reproduces spw's own
computed-torque run (`kind = "computed_torque"`) to the last bit.

Run:  python python/examples/pd_plant.py
"""

import time

import numpy as np

import spw


def run_pd(sc, kp, kd):
    """The closed loop of scenario `sc` with the PD law in Python.

    Returns a dict of arrays with one row per control step: t (s), q, qd
    (rad, rad/s), tau (N m), task_error (m).
    """
    rate = sc.get("sim.control_rate")
    duration = sc.get("sim.duration")
    dt = 1.0 / rate
    steps = round(duration / dt)
    t = np.arange(steps + 1) * dt  # t_k = k dt, as the closed loop samples
    ref = sc.reference(t)
    estimate = spw.LumpedModel(spw.Mechanism(**sc.get("mechanism")), variant=sc.get("estimate.variant"))
    mech = spw.Mechanism(**sc.get("mechanism"))
    plant = spw.Plant(sc)
    limit = plant.torque_limit
    kp, kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
    plant.reset(ref["q"][0] + np.asarray(sc.get("sim.initial_offset")), ref["qd"][0])
    q_log = np.empty((steps + 1, 3))
    qd_log = np.empty((steps + 1, 3))
    tau_log = np.empty((steps + 1, 3))
    for k in range(steps + 1):
        q, qd = plant.q, plant.qd
        u = ref["qdd"][k] + kd * (ref["qd"][k] - qd) + kp * (ref["q"][k] - q)
        tau = np.clip(estimate.inverse_dynamics(q, qd, u), -limit, limit)
        q_log[k], qd_log[k], tau_log[k] = q, qd, tau
        if k < steps:
            plant.advance(tau, dt, t=t[k])
    p = spw.forward_kinematics(mech, q_log)
    return {
        "t": t,
        "q": q_log,
        "qd": qd_log,
        "tau": tau_log,
        "task_error": np.linalg.norm(ref["p"] - p, axis=1),
    }


def main():
    sc = spw.Scenario.default()
    kp, kd = [400.0] * 3, [40.0] * 3
    start = time.perf_counter()
    log = run_pd(sc, kp, kd)
    elapsed = time.perf_counter() - start
    print(f"Python PD on spw.Plant: {len(log['t'])} control steps in {elapsed:.3f} s")
    print(f"  task error: RMS {np.sqrt(np.mean(log['task_error']**2)) * 1e3:.4f} mm, "
          f"final {log['task_error'][-1] * 1e3:.4f} mm")
    # The same law inside spw.
    sc.set("controller", {"kind": "computed_torque", "kp": kp, "kd": kd})
    res = sc.run()
    same = all(
        np.array_equal(log["q"][:, i], res.timeseries[f"q_{i + 1}"])
        and np.array_equal(log["tau"][:, i], res.timeseries[f"tau_{i + 1}"])
        for i in range(3)
    )
    print(f"  spw's own computed-torque run: RMS {res.summary['rms_task_error'] * 1e3:.4f} mm; "
          f"identical to the last bit: {same}")


if __name__ == "__main__":
    main()
