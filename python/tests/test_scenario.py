"""Scenario.run against `spw simulate`, compare against `spw compare`, sweep
against `spw sweep`: the same numbers to the last bit."""

import csv
import json
import subprocess

import numpy as np
import pytest

import spw
from conftest import ROOT, read_csv

PAPER = ROOT / "scenarios" / "paper.toml"


def simulate(cli, scenario_path, out):
    subprocess.run([cli, "simulate", str(scenario_path), "--out", str(out), "--no-figures"],
                   check=True, capture_output=True, cwd=ROOT)
    return read_csv(out / "timeseries.csv"), json.loads((out / "summary.json").read_text())


def same_summary(ours, theirs):
    """Every key of summary.json equal, but the wall-clock time."""
    ours, theirs = dict(ours), dict(theirs)
    ours.pop("run_time_s")
    theirs.pop("run_time_s")
    assert ours == theirs


def test_default_run_equals_spw_simulate(cli, tmp_path):
    sc = spw.Scenario.default()
    res = sc.run()
    csv_cols, summary = simulate(cli, PAPER, tmp_path / "cli")
    assert list(res.timeseries) == list(csv_cols)
    for k, v in csv_cols.items():
        assert res.timeseries[k].dtype == np.float64
        assert np.array_equal(res.timeseries[k], v, equal_nan=True), k
    same_summary(res.summary, summary)
    assert res.completed and res.controller == "fuzzy CT-PD"
    assert spw.Scenario.load(PAPER).to_toml() == sc.to_toml()


def test_warnings_are_the_lines_spw_simulate_prints(cli, tmp_path):
    sc = spw.Scenario.default()
    assert sc.warnings() == []
    sc.set("sim.duration", 0.2)
    sc.set("plant.friction.coulomb", [0.005, 0.005, 0.005])
    warnings = sc.warnings()
    assert len(warnings) == 1 and "sim.integrator.step <= 2.00e-4 s" in warnings[0]
    path = tmp_path / "friction.toml"
    path.write_text(sc.to_toml())
    printed = subprocess.run([cli, "simulate", str(path), "--out", str(tmp_path / "out"), "--no-figures"],
                             check=True, capture_output=True, text=True, cwd=ROOT).stderr
    assert [line.removeprefix("warning: ") for line in printed.splitlines()
            if line.startswith("warning: ")] == warnings
    sc.set("sim.integrator.step", 2e-4)
    assert sc.warnings() == []


def test_set_then_run_equals_the_file_spw_writes(cli, tmp_path):
    sc = spw.Scenario.load(PAPER)
    # A new kind replaces the whole table (the rule of scenario files).
    sc.set("controller", {"kind": "computed_torque", "kp": [500, 500, 500], "kd": [45.0, 45.0, 45.0]})
    sc.set("sim.duration", 0.5)
    sc.set("plant.payload_mass", 0.01)
    assert sc.get("controller.kp") == [500, 500, 500]
    assert sc.get("sim.duration") == 0.5
    path = tmp_path / "changed.toml"
    path.write_text(sc.to_toml())
    again = spw.Scenario.load(path)
    assert again.to_toml() == sc.to_toml()
    res = sc.run()
    csv_cols, summary = simulate(cli, path, tmp_path / "cli")
    for k, v in csv_cols.items():
        assert np.array_equal(res.timeseries[k], v, equal_nan=True), k
    same_summary(res.summary, summary)
    assert res.timeseries["kp_1"][0] == 500.0 and len(res.timeseries["t"]) == 501


def test_bad_scenarios_raise_with_spw_messages(tmp_path):
    sc = spw.Scenario.default()
    before = sc.to_toml()
    with pytest.raises(spw.SpwError, match="sim.control_rate"):
        sc.set("sim.control_rate", -5.0)
    with pytest.raises(spw.SpwError, match=r"controller\.kpp: unknown key"):
        sc.set("controller.kpp", 1.0)
    assert sc.to_toml() == before  # unchanged after an error
    with pytest.raises(spw.FileError, match="cannot read scenario"):
        spw.Scenario.load(tmp_path / "missing.toml")
    with pytest.raises(spw.SpwError, match="unknown section or key `mechanis`"):
        spw.Scenario.from_toml("[mechanis]\nbase_radius = 0.02\n")
    with pytest.raises(spw.SpwError, match="not a value spw can take"):
        sc.set("controller.kp", object())
    with pytest.raises(spw.SpwError, match="the scenario has no key `sim.nothing`"):
        sc.get("sim.nothing")
    # A reference that leaves the workspace fails its pre-run check, before any step.
    far = spw.Scenario.from_toml('[trajectory]\nkind = "quintic"\nstart = [0, 0, 0.1]\nend = [0, 0, 0.5]\nmove_time = 1.0\n')
    with pytest.raises(spw.SpwError, match="pre-run check"):
        far.run()


def test_compare_equals_spw_compare(cli, tmp_path):
    sc = spw.Scenario.default()
    sc.set("sim.duration", 1.0)
    path = tmp_path / "short.toml"
    path.write_text(sc.to_toml())
    table = spw.compare(sc)
    subprocess.run([cli, "compare", str(path), "--out", str(tmp_path / "cmp"), "--no-figures"],
                   check=True, capture_output=True, cwd=ROOT)
    with open(tmp_path / "cmp" / "compare.csv", newline="") as f:
        expected = list(csv.DictReader(f))
    assert [r["controller"] for r in table["rows"]] == [r["controller"] for r in expected]
    for ours, theirs in zip(table["rows"], expected):
        for key, text in theirs.items():
            if key == "run_time_s":
                continue
            value = ours[key]
            if isinstance(value, float) or isinstance(value, int) and not isinstance(value, bool):
                assert value == float(text), key
            elif value is None:
                assert text == "", key
            else:
                assert str(value) == text, key
        run = table["runs"][ours["controller"]]
        cols = read_csv(tmp_path / "cmp" / ours["controller"] / "timeseries.csv")
        assert all(np.array_equal(run.timeseries[k], v, equal_nan=True) for k, v in cols.items())


def test_sweep_equals_spw_sweep(cli, tmp_path):
    study = ROOT / "studies" / "paper-robustness.toml"
    res = spw.sweep(study, runs=range(6))
    subprocess.run([cli, "sweep", str(study), "--runs", "0-5", "--out", str(tmp_path / "sw"), "--no-figures"],
                   check=True, capture_output=True, cwd=ROOT)
    with open(tmp_path / "sw" / "runs.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        expected = list(reader)
    assert res["columns"] == header
    assert [r["run"] for r in res["rows"]] == list(range(6))
    for ours, theirs in zip(res["rows"], expected):
        for key, text in zip(header, theirs):
            value = ours[key]
            if value is None:
                assert text == "", key
            elif isinstance(value, bool):
                assert str(value).lower() == text, key
            elif isinstance(value, int):
                assert value == int(text), key
            elif isinstance(value, float):
                assert value == float(text), key
            else:
                assert value == text, key
    summary = json.loads((tmp_path / "sw" / "summary.json").read_text())
    assert res["summary"] == summary
    with pytest.raises(spw.SpwError, match="run 99999 does not exist"):
        spw.sweep(study, runs=[99999])
    with pytest.raises(spw.FileError):
        spw.sweep(tmp_path / "missing.toml")


def test_the_readme_example_runs():
    """The README's Python example, as written, runs (from the repository's root)."""
    import os
    import re

    text = (ROOT / "README.md").read_text()
    section = text.split("## Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "the README's Python section has no example"
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        scope = {}
        exec(compile(blocks[0], "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    assert scope["res"].completed and scope["row"]["t"] == 5.0
    assert scope["q"].shape == (3,) and scope["qdd"].shape == (3,)
