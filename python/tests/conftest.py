"""Shared fixtures: the spw command line (the reference the package must
match bit for bit) and random states where the wrist reaches."""

import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import spw

ROOT = pathlib.Path(__file__).resolve().parents[2]


def spw_bin() -> str:
    """The spw command: $SPW_BIN (scripts/test.sh sets it), else target/release/spw."""
    path = os.environ.get("SPW_BIN") or str(ROOT / "target" / "release" / "spw")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        pytest.fail(
            f"the spw command is missing at {path}: build it with `cargo build --release` "
            "(or run scripts/test.sh, which does)"
        )
    return path


@pytest.fixture(scope="session")
def cli():
    return spw_bin()


@pytest.fixture(scope="session")
def spw_eval(cli):
    """Sends requests to `spw eval` (one process for the whole list); returns the replies."""

    def run(requests):
        text = "".join(json.dumps(r) + "\n" for r in requests)
        out = subprocess.run(
            [cli, "eval"], input=text, capture_output=True, text=True, check=True, cwd=ROOT
        )
        replies = [json.loads(line) for line in out.stdout.splitlines()]
        assert len(replies) == len(requests)
        return replies

    return run


@pytest.fixture(scope="session")
def states():
    """200 reachable states (q, qd, tau) around the paper's path, from a seeded generator."""
    rng = np.random.default_rng(2026)
    mech = spw.Mechanism()
    p = np.column_stack(
        [rng.uniform(-0.03, 0.03, 200), rng.uniform(-0.03, 0.03, 200), rng.uniform(0.08, 0.12, 200)]
    )
    q = spw.inverse_kinematics(mech, p)
    qd = rng.uniform(-2.0, 2.0, (200, 3))
    tau = rng.uniform(-0.1, 0.1, (200, 3))
    qdd = rng.uniform(-20.0, 20.0, (200, 3))
    return {"p": p, "q": q, "qd": qd, "tau": tau, "qdd": qdd}


@pytest.fixture
def tmp_out(tmp_path):
    yield tmp_path
    shutil.rmtree(tmp_path, ignore_errors=True)


def read_csv(path):
    """A CSV file of numbers as dict column -> float64 array (exactly the
    printed doubles; an empty field, a gain a controller does not have, is NaN)."""
    lines = pathlib.Path(path).read_text().splitlines()
    header = lines[0].split(",")
    rows = [[float(x) if x else np.nan for x in line.split(",")] for line in lines[1:]]
    data = np.array(rows, dtype=np.float64)
    return {name: data[:, i] for i, name in enumerate(header)}
