"""Timings of the Python package against its targets (issue 11), printed as a
table for the README. A plain script, not a test: timings on a shared
machine are not pass/fail. Run after `pip install ./python`:

    python python/bench.py            # SPW_BIN or target/release/spw for the CLI timing

Each number is the median of several repeats (the minimum is printed too).
Two baselines, timed in the same run, show what is the binding's and what
is the machine's: `Model._noop(q, qd, tau)`, a PyO3 method that takes the
same three arguments and does nothing (the irreducible cost of a call from
Python), and `Model._noop_arrays(q, qd, tau)`, which also reads them as (3,)
states and returns a new (3,) array (every conversion `forward_dynamics`
makes, without the physics). The load average (`os.getloadavg()`, as
`uptime` prints it) is printed before and after: on a shared machine every
number scales with it.
"""

import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

# This folder holds the package's source (python/spw) without its compiled
# extension: import the installed package, not that.
HERE = pathlib.Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]
import spw  # noqa: E402

ROOT = HERE.parent


def per_call(f, number, repeat=7):
    """Median and minimum wall-clock seconds per call of f over `repeat`
    batches of `number` calls; the median CPU seconds of the process (every
    thread) per call are left in `per_call.cpu`: for a batch that runs on
    several threads it is their sum, and on a loaded machine it stays near
    the work itself while the wall clock waits for a core."""
    times, cpu = [], []
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - start) / number)
        cpu.append((time.process_time() - start_cpu) / number)
    per_call.cpu = statistics.median(cpu)
    return statistics.median(times), min(times)


def run_against_cli(sc, cli, repeat):
    """`sc.run()` and `spw simulate` of the default experiment, taken in
    turn (so that a change of load falls on both alike): the medians and
    minima of the Python run's wall clock and of the CLI's own "simulated
    ... in X s wall clock" figure, and the median CPU time of the Python run."""
    py, py_cpu, cli_times = [], [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeat):
            start, start_cpu = time.perf_counter(), time.process_time()
            sc.run()
            py.append(time.perf_counter() - start)
            py_cpu.append(time.process_time() - start_cpu)
            text = subprocess.run(
                [cli, "simulate", "--no-figures", "--out", out], capture_output=True, text=True, check=True
            ).stdout
            cli_times.append(float(re.search(r"simulated .* in ([0-9.]+) s wall clock", text).group(1)))
    med = statistics.median
    return (med(py), min(py), med(py_cpu)), (med(cli_times), min(cli_times))


def load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main():
    print(f"before: {load()}")
    rows = []
    mech = spw.Mechanism()
    full = spw.FullModel(mech)
    q = spw.inverse_kinematics(mech, np.array([0.01, 0.02, 0.09]))
    qd = np.array([0.3, -0.2, 0.1])
    tau = np.array([0.06, 0.05, 0.05])
    med, best = per_call(lambda: full._noop(q, qd, tau), 20000)
    rows.append(("baseline: a PyO3 method of 3 arguments doing nothing (`Model._noop`)", med, best, None, per_call.cpu))
    med, best = per_call(lambda: np.empty(3, dtype=np.float64), 20000)
    rows.append(("baseline: `np.empty(3)`, a new (3,) array from Python", med, best, None, per_call.cpu))
    med, best = per_call(lambda: full._noop_arrays(q, qd, tau), 20000)
    rows.append(("baseline: the conversions of forward_dynamics alone (`Model._noop_arrays`)", med, best, None, per_call.cpu))
    med, best = per_call(lambda: full.forward_dynamics(q, qd, tau), 20000)
    rows.append(("FullModel.forward_dynamics, one (3,) state", med, best, 2e-6, per_call.cpu))

    rng = np.random.default_rng(1)
    p = np.column_stack([rng.uniform(-0.03, 0.03, 100_000), rng.uniform(-0.03, 0.03, 100_000),
                         rng.uniform(0.08, 0.12, 100_000)])
    qb = spw.inverse_kinematics(mech, p)
    qdb = rng.uniform(-2, 2, (100_000, 3))
    taub = rng.uniform(-0.1, 0.1, (100_000, 3))
    med, best = per_call(lambda: full.forward_dynamics(qb, qdb, taub), 1, repeat=9)
    rows.append(("FullModel.forward_dynamics, batch of 100,000", med, best, 50e-3, per_call.cpu))

    sc = spw.Scenario.default()
    q0 = sc.reference(0.0)["q"]
    hold = full.gravity(q0)  # holds the wrist near where it starts

    def advancing(plant, calls=100):
        """`calls` periods of 1 ms from a reset (a reset is about one call)."""

        def f():
            plant.reset(q0, np.zeros(3))
            for k in range(calls):
                plant.advance(hold, 1e-3, t=k * 1e-3)

        return lambda: f(), calls

    fine = spw.Scenario.default()
    fine.set("sim.integrator", {"kind": "rk4", "step": 1e-4})
    f, calls = advancing(spw.Plant(fine))
    med, best = per_call(f, 20)
    rows.append(("Plant.advance, 1 ms, RK4 at 0.1 ms (10 steps)", med / calls, best / calls, None, per_call.cpu / calls))
    f, calls = advancing(spw.Plant(sc))
    med, best = per_call(f, 50)
    rows.append(("Plant.advance, 1 ms, paper integrator (RK4 at 1 ms: 1 step)", med / calls, best / calls, 5e-6, per_call.cpu / calls))

    cli = os.environ.get("SPW_BIN") or str(ROOT / "target" / "release" / "spw")
    (py_med, py_best, py_cpu), (cli_med, cli_best) = run_against_cli(sc, cli, 9)
    rows.append(("Scenario.run(), the default experiment", py_med, py_best, None, py_cpu))
    rows.append(("`spw simulate` of the same, in turn with it (its own wall-clock figure)", cli_med, cli_best, None, None))

    def fmt(s):
        return f"{s * 1e6:.2f} us" if s < 1e-3 else f"{s * 1e3:.1f} ms"

    print("| what | median | best | CPU (median) | target |")
    print("|---|---|---|---|---|")
    for name, med, best, target, cpu in rows:
        cpu = fmt(cpu) if cpu is not None else ""
        print(f"| {name} | {fmt(med)} | {fmt(best)} | {cpu} | {'<= ' + fmt(target) if target else ''} |")
    print(f"\nScenario.run() / CLI: {py_med / cli_med:.3f} (median), {py_best / cli_best:.3f} (best); target <= 1.10")
    print(f"Python {sys.version.split()[0]}, NumPy {np.__version__}, spw {spw.__version__}, {os.cpu_count()} cores")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
