"""FuzzySystem against `spw eval`'s fuzzy op, batches against loops, .fis files
in and out, and bad input."""

import numpy as np
import pytest

import spw
from conftest import ROOT

FIS = ROOT / "fis" / "self_tuning_pd.fis"

SUGENO = """[System]
Name='tipper_sugeno'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='prod'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

[Input1]
Name='service'
Range=[0 10]
NumMFs=2
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[-2 0 1 3]
MF2='delicious':'trapmf',[7 9 10 12]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=2
MF1='cheap':'constant',[5]
MF2='generous':'linear',[1 0.5 2]

[Rules]
1 1, 1 (1) : 2
2 2, 2 (0.8) : 1
"""


@pytest.fixture(scope="module")
def inputs():
    rng = np.random.default_rng(11)
    return rng.uniform(-3.5, 3.5, (150, 2))


@pytest.mark.parametrize("samples", [101, 0, 7, 1001])
def test_default_and_file_equal_spw_eval(samples, spw_eval, inputs):
    default = spw.FuzzySystem.default_self_tuning()
    loaded = spw.FuzzySystem.load(FIS)
    requests = [{"op": "fuzzy", "inputs": x.tolist(), "samples": samples} for x in inputs]
    requests += [{"op": "fuzzy", "fis": str(FIS), "inputs": x.tolist(), "samples": samples} for x in inputs]
    replies = spw_eval(requests)
    n = len(inputs)
    for i, x in enumerate(inputs):
        assert default.evaluate(x, samples=samples).tolist() == replies[i]["outputs"]
        assert loaded.evaluate(x, samples=samples).tolist() == replies[n + i]["outputs"]


def test_sugeno_equals_spw_eval(spw_eval, tmp_path, inputs):
    path = tmp_path / "tipper.fis"
    path.write_text(SUGENO)
    fis = spw.FuzzySystem.load(path)
    assert fis.kind == "sugeno" and fis.rules[1]["weight"] == 0.8
    x = np.abs(inputs) * 3
    replies = spw_eval([{"op": "fuzzy", "fis": str(path), "inputs": r.tolist()} for r in x])
    assert np.array_equal(fis.evaluate(x), np.array([r["outputs"] for r in replies]))


def test_batches_equal_loops(inputs):
    fis = spw.FuzzySystem.default_self_tuning()
    big = np.tile(inputs, (40, 1))  # 6000 rows: several threads, no GIL
    for samples in (101, 0):
        out = fis.evaluate(big, samples=samples)
        assert out.shape == (6000, 2) and out.dtype == np.float64
        assert np.array_equal(out, np.array([fis.evaluate(x, samples=samples) for x in big]))


def test_description_and_round_trip(tmp_path, inputs):
    fis = spw.FuzzySystem.load(FIS)
    assert [v["name"] for v in fis.inputs] == ["E", "EC"]
    assert [v["name"] for v in fis.outputs] == ["dKp", "dKd"]
    assert fis.inputs[0]["range"] == [-3.0, 3.0]
    assert fis.inputs[0]["terms"][0] == {"name": "NB", "type": "zmf", "params": [-3.0, -1.0]}
    assert len(fis.rules) == 49
    assert fis.rules[0]["connection"] == "and" and fis.rules[0]["text"] == "IF E is NB AND EC is NB THEN dKp is PB, dKd is PS (weight 1)"
    assert fis.methods["defuzzification"] == "centroid"
    out = tmp_path / "copy.fis"
    fis.save(out)
    again = spw.FuzzySystem.load(out)
    assert again.to_fis() == fis.to_fis()
    assert again.rules == fis.rules and again.inputs == fis.inputs and again.outputs == fis.outputs
    assert np.array_equal(again.evaluate(inputs), fis.evaluate(inputs))
    # The default system is the one the shipped file holds.
    assert np.array_equal(spw.FuzzySystem.default_self_tuning().evaluate(inputs), fis.evaluate(inputs))


def test_bad_input(tmp_path):
    fis = spw.FuzzySystem.default_self_tuning()
    with pytest.raises(spw.SpwError, match=r"`x` must have shape \(2,\) or \(N, 2\).* got \(3,\)"):
        fis.evaluate([0.0, 0.0, 0.0])
    with pytest.raises(spw.SpwError, match="non-finite number in `fuzzy input 2`"):
        fis.evaluate([0.0, np.nan])
    with pytest.raises(spw.SpwError, match="at least 2"):
        fis.evaluate([0.0, 0.0], samples=1)
    with pytest.raises(spw.FileError, match="No such file"):
        spw.FuzzySystem.load(tmp_path / "missing.fis")
    with pytest.raises(OSError):
        spw.FuzzySystem.load(tmp_path / "missing.fis")
    bad = tmp_path / "bad.fis"
    bad.write_text(SUGENO.replace("MF1='cheap':'constant',[5]", "MF1='cheap':'constant',[5 oops]"))
    with pytest.raises(spw.FisError, match=r"bad\.fis: line 32: MF1 parameters"):
        spw.FuzzySystem.load(bad)
    with pytest.raises(spw.FisError):
        spw.FuzzySystem.from_fis("[System]\nName='x'\n")
    with pytest.raises(spw.FileError, match="does not exist"):
        fis.save(tmp_path / "no" / "such" / "dir.fis")
    assert issubclass(spw.FisError, ValueError) and issubclass(spw.FileError, ValueError)
