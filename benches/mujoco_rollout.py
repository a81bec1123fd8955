"""MuJoCo's rollout of the wrist spw exports (`spw export mjcf`): 50,000
steps of the MJCF's own timestep (0.1 ms, RK4: the 5 s of the paper's
experiment), the motors holding about the torque that carries the wrist at
the start. The README's Performance section times this whole process with
hyperfine beside `spw simulate --no-figures`, and prints the loop alone.

    target/venv/bin/python benches/mujoco_rollout.py wrist.xml
"""

import sys
import time

import mujoco
import numpy as np


def main(path, steps=50_000):
    m = mujoco.MjModel.from_xml_path(path)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("initial").id)
    mujoco.mj_forward(m, d)
    # The bias forces of the motor joints at the start: about what holds the
    # wrist up (the rollout's cost hardly depends on the torque).
    d.ctrl[:] = d.qfrc_bias[:3]
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    loop = time.perf_counter() - start
    if not np.all(np.isfinite(d.qpos)):
        sys.exit("the rollout diverged")
    print(f"{steps} MuJoCo steps of {m.opt.timestep} s: {loop * 1e3:.1f} ms (loop only), t = {d.time:.3f} s")


if __name__ == "__main__":
    main(sys.argv[1])
