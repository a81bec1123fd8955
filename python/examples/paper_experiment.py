"""The paper's experiment from Python, with its figures drawn by matplotlib.

Runs the default scenario (the paper's path on the full model, the fuzzy
self-tuning computed-torque PD on the lumped estimate), then the four
controllers of `spw compare`, and draws the paper's figures 7, 8, 11 and 12
(tracking, tracking error, K_P and K_D of the fuzzy PD) and the comparison of
the controllers' task errors (Fig. 9 and 10), as PNG and SVG in out/python-paper/.

Needs matplotlib (`pip install matplotlib`; not a dependency of spw and not
in the test environment, so the tests do not run this example).

Run:  python python/examples/paper_experiment.py [OUT_DIR]
"""

import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import spw  # noqa: E402


def save(fig, out, stem):
    for ext in ("png", "svg"):
        fig.savefig(out / f"{stem}.{ext}", dpi=120)
    plt.close(fig)
    print(f"  wrote {out / stem}.png and .svg")


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/python-paper")
    out.mkdir(parents=True, exist_ok=True)
    sc = spw.Scenario.default()
    res = sc.run()
    ts, s = res.timeseries, res.summary
    print(f"scenario {sc.name}, controller {res.controller}: RMS task error {s['rms_task_error'] * 1e3:.4f} mm, "
          f"max {s['max_task_error'] * 1e3:.4f} mm, settling {s['settling_time']:.4f} s")
    t = ts["t"]

    # Fig. 7: the platform centre and its reference.
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, c in zip(axes, "xyz"):
        ax.plot(t, ts[f"p_ref_{c}"] * 1e3, "k--", label="reference")
        ax.plot(t, ts[f"p_{c}"] * 1e3, label="fuzzy CT-PD")
        ax.set_ylabel(f"{c} [mm]")
        ax.grid(True, alpha=0.3)
    axes[0].legend()
    axes[0].set_title("Tracking of the paper's path (Fig. 7)")
    axes[-1].set_xlabel("time [s]")
    save(fig, out, "tracking")

    # Fig. 8: joint and task errors.
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i in range(1, 4):
        a1.plot(t, np.degrees(ts[f"q_ref_{i}"] - ts[f"q_{i}"]), label=f"joint {i}")
    a1.set_ylabel("joint error [deg]")
    a1.legend()
    a1.grid(True, alpha=0.3)
    a1.set_title("Tracking error of the fuzzy computed-torque PD (Fig. 8)")
    a2.semilogy(t, np.maximum(ts["task_error"], 1e-9) * 1e3, label="|p_ref - p|")
    a2.set_ylabel("task error [mm]")
    a2.set_xlabel("time [s]")
    a2.legend()
    a2.grid(True, alpha=0.3)
    save(fig, out, "tracking_error")

    # Fig. 11 and 12: the self-tuned gains.
    for key, unit, stem, fig_no in (("kp", "1/s^2", "gain_kp", 11), ("kd", "1/s", "gain_kd", 12)):
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for i in range(1, 4):
            ax.plot(t, ts[f"{key}_{i}"], label=f"joint {i}")
        ax.set_title(f"Self-tuned K_{key[1].upper()} (Fig. {fig_no})")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"K_{key[1].upper()} [{unit}]")
        ax.legend()
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        save(fig, out, stem)

    # Fig. 9 and 10: the four controllers.
    table = spw.compare(sc)
    fig, ax = plt.subplots(figsize=(8, 4))
    for row in table["rows"]:
        run = table["runs"][row["controller"]]
        ax.semilogy(run.timeseries["t"], np.maximum(run.timeseries["task_error"], 1e-9) * 1e3, label=row["label"])
    ax.set_title("Task error under four controllers (Fig. 9 and 10)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("task error [mm]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, out, "compare_errors")
    print("\n| controller | RMS task error [mm] | settling time [s] |")
    print("|---|---|---|")
    for row in table["rows"]:
        settle = "never" if row["settling_time"] is None else f"{row['settling_time']:.4f}"
        print(f"| {row['label']} | {row['rms_task_error'] * 1e3:.4f} | {settle} |")


if __name__ == "__main__":
    main()
