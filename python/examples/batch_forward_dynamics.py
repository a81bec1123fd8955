"""100,000 forward-dynamics evaluations of the full model in one call.

The states are drawn where the wrist reaches (platform centre within
+-30 mm laterally, 80-120 mm high, joint rates within +-2 rad/s, torques
within +-0.1 N m); the batch runs in Rust without returning to Python per
state, on every core, without the GIL. The same numbers come out of a loop
over single states, only far slower.

Run:  python python/examples/batch_forward_dynamics.py
"""

import time

import numpy as np

import spw

N = 100_000


def main():
    rng = np.random.default_rng(2026)
    mech = spw.Mechanism()
    full = spw.FullModel(mech)
    p = np.column_stack([rng.uniform(-0.03, 0.03, N), rng.uniform(-0.03, 0.03, N), rng.uniform(0.08, 0.12, N)])
    q = spw.inverse_kinematics(mech, p)  # (N, 3), rad
    qd = rng.uniform(-2.0, 2.0, (N, 3))  # rad/s
    tau = rng.uniform(-0.1, 0.1, (N, 3))  # N m

    start = time.perf_counter()
    qdd = full.forward_dynamics(q, qd, tau)  # (N, 3), rad/s^2
    batch = time.perf_counter() - start
    print(f"{N} forward-dynamics evaluations in one call: {batch * 1e3:.1f} ms ({batch / N * 1e9:.0f} ns each)")

    # A check by physics: the inverse dynamics gives the torques back.
    back = full.inverse_dynamics(q, qd, qdd)
    print(f"  max |inverse_dynamics(q, qd, qdd) - tau| = {np.max(np.abs(back - tau)):.2e} N m")
    print(f"  |qdd| up to {np.max(np.abs(qdd)):.1f} rad/s^2, median {np.median(np.abs(qdd)):.2f} rad/s^2")

    # The same numbers, one state at a time from Python (a tenth of the batch).
    start = time.perf_counter()
    loop = np.array([full.forward_dynamics(q[i], qd[i], tau[i]) for i in range(N // 10)])
    one_by_one = (time.perf_counter() - start) * 10
    assert np.array_equal(loop, qdd[: N // 10])
    print(f"  a Python loop over single states would take about {one_by_one * 1e3:.0f} ms (same numbers)")


if __name__ == "__main__":
    main()
