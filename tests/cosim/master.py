"""A co-simulation master in the paper's arrangement, for the tests and the
timing script: the controller FMU and the plant FMU exchange torques and
joint states once per control period (Gauss-Seidel: the controller samples
the plant's state at t_k, the plant integrates to t_k+1 with that torque
held), which is exactly the loop of `spw simulate`.

Also: spw's own commands the tests compare with (`spw eval`, `spw simulate`,
`spw trajectory`), and a thin wrapper over FMPy's FMU2Slave with the
importer's log captured.
"""

import csv
import json
import math
import os
import pathlib
import subprocess
import time
from ctypes import byref, c_double, c_uint

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPW = ROOT / "target" / "release" / "spw"
LIBRARY = ROOT / "target" / "release" / "libspw_fmu.so"


def require_build():
    """The spw binary and the FMU library, or a failure saying how to build them."""
    missing = [p for p in (SPW, LIBRARY) if not p.is_file()]
    if missing:
        raise RuntimeError(
            f"missing {', '.join(map(str, missing))}: build with "
            "`cargo build --release && cargo build --release -p spw-fmu` (scripts/test.sh does)"
        )


def run_spw(*args, **kw):
    """Runs spw, raising with its standard error on a failure."""
    r = subprocess.run([str(SPW), *map(str, args)], capture_output=True, text=True, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"spw {' '.join(map(str, args))} failed: {r.stderr}")
    return r.stdout


def export_fmu(part, out, scenario=None):
    args = ["export", "fmu"] + ([scenario] if scenario else []) + ["--part", part, "--out", out]
    run_spw(*args)
    return out


class Eval:
    """`spw eval` as a long-running process: one JSON request, one reply."""

    def __init__(self):
        self.p = subprocess.Popen(
            [str(SPW), "eval"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )

    def __call__(self, **req):
        self.p.stdin.write(json.dumps(req) + "\n")
        self.p.stdin.flush()
        reply = json.loads(self.p.stdout.readline())
        if "error" in reply:
            raise RuntimeError(reply["error"])
        return reply

    def close(self):
        self.p.stdin.close()
        self.p.wait()


class Slave:
    """An FMU instance through FMPy's FMU2Slave, with its log kept in
    `self.log` as (status, category, message) and value references by name."""

    def __init__(self, path, name, logging_on=False):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []

        def logger(env, instance, status, category, message):
            self.log.append((status, category.decode(), message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        addLoggerProxy(byref(self.callbacks))
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def refs(self, names):
        return [self.vr[n] for n in names]

    def initialize(self, **params):
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in params.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        if isinstance(value, str):
            self.fmu.setString([self.vr[name]], [value])
        elif isinstance(value, bool):
            self.fmu.setBoolean([self.vr[name]], [value])
        elif isinstance(value, int):
            self.fmu.setInteger([self.vr[name]], [value])
        else:
            self.fmu.setReal([self.vr[name]], [value])

    def get(self, names):
        return self.fmu.getReal(self.refs(names))

    def errors(self):
        return [m for s, _, m in self.log if s >= 3]

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


class Port:
    """Prebuilt C arrays for one fmi2GetReal/SetReal of fixed references:
    the master's hot loop then costs one C call per exchange."""

    def __init__(self, slave, names):
        self.slave = slave
        self.n = len(names)
        self.vr = (c_uint * self.n)(*slave.refs(names))
        self.buf = (c_double * self.n)()

    def get(self):
        self.slave.fmu.fmi2GetReal(self.slave.fmu.component, self.vr, self.n, self.buf)
        return self.buf

    def set(self, values):
        for i, v in enumerate(values):
            self.buf[i] = v
        self.slave.fmu.fmi2SetReal(self.slave.fmu.component, self.vr, self.n, self.buf)


def joints(name):
    return [f"{name}{i}" for i in (1, 2, 3)]


def paper_reference(step):
    """q_d, qd_d, qdd_d of the paper's trajectory every `step` s (spw trajectory)."""
    rows = json.loads(run_spw("trajectory", "--step", step, "--json"))
    return rows


def read_timeseries(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def cosimulate(plant_fmu, controller_fmu, reference, rate=1000.0):
    """The paper's experiment as a co-simulation: returns the times, the
    plant's q and qd at each sampling instant, the commanded torques and
    the wall-clock time of the loop (instantiation excluded)."""
    plant = Slave(plant_fmu, "plant")
    ctrl = Slave(controller_fmu, "controller")
    plant.initialize()
    ctrl.initialize()
    state = Port(plant, joints("q") + joints("qd"))
    torque_in = Port(plant, joints("tau"))
    inputs = Port(ctrl, joints("q") + joints("qd") + joints("q_ref") + joints("qd_ref") + joints("qdd_ref"))
    torque_out = Port(ctrl, joints("tau"))
    dt = 1.0 / rate
    steps = len(reference) - 1
    ts, qs, qds, taus = [], [], [], []
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt
        y = list(state.get())
        r = reference[k]
        inputs.set(y + r["q"] + r["qd"] + r["qdd"])
        tau = list(torque_out.get())
        ts.append(t)
        qs.append(y[:3])
        qds.append(y[3:])
        taus.append(tau)
        if k == steps:
            break
        torque_in.set(tau)
        plant.fmu.fmi2DoStep(plant.fmu.component, t, dt, 1)
        ctrl.fmu.fmi2DoStep(ctrl.fmu.component, t, dt, 1)
    elapsed = time.perf_counter() - start
    errors = plant.errors() + ctrl.errors()
    plant.free()
    ctrl.free()
    if errors:
        raise RuntimeError(f"the FMUs logged errors: {errors}")
    return ts, qs, qds, taus, elapsed


def rk4_advance(f, t0, t1, x, step):
    """spw's RK4 over one held-torque interval (src/sim/integrator.rs: the
    interval cut into equal steps no longer than `step`)."""
    n = max(1, math.ceil((t1 - t0) / step - 1e-9))
    h = (t1 - t0) / n
    for i in range(n):
        t = t0 + i * h
        k1 = f(t, x)
        k2 = f(t + 0.5 * h, x + k1 * (0.5 * h))
        k3 = f(t + 0.5 * h, x + k2 * (0.5 * h))
        k4 = f(t + h, x + k3 * h)
        x = x + (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0)
    return x


os.environ.setdefault("RUST_BACKTRACE", "0")
