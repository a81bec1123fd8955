"""Times the paper's experiment as an FMPy co-simulation of the two FMUs
against `spw simulate` (the issue's target: within 5x). Run with the test
venv after building: target/venv/bin/python tests/cosim/timing.py"""

import json
import pathlib
import subprocess
import tempfile
import time

import master


def main():
    master.require_build()
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        plant = master.export_fmu("plant", d / "plant.fmu")
        ctrl = master.export_fmu("controller", d / "controller.fmu")
        reference = master.paper_reference(1e-3)
        best_fmu = min(master.cosimulate(plant, ctrl, reference)[4] for _ in range(3))
        best_spw, best_loop = float("inf"), float("inf")
        for k in range(3):
            start = time.perf_counter()
            master.run_spw("simulate", "--no-figures", "--out", d / f"run{k}")
            best_spw = min(best_spw, time.perf_counter() - start)
            summary = json.loads((d / f"run{k}" / "summary.json").read_text())
            best_loop = min(best_loop, summary["run_time_s"])
    print(f"FMPy co-simulation of the two FMUs (5000 steps): {best_fmu:.3f} s (loop only, best of 3)")
    print(f"spw simulate --no-figures: {best_spw:.3f} s wall clock (process), {best_loop:.3f} s in its loop (best of 3)")
    print(f"ratio: {best_fmu / best_spw:.2f}x the spw process, {best_fmu / best_loop:.2f}x its loop")


if __name__ == "__main__":
    main()
