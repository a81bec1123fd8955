"""Fixtures of the co-simulation tests: the FMUs and the MJCF of the
paper's scenario, exported once per session by the spw under test."""

import pytest

import master


@pytest.fixture(scope="session")
def built():
    try:
        master.require_build()
    except RuntimeError as e:
        pytest.fail(str(e))


@pytest.fixture(scope="session")
def fmus(built, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    return {
        "plant": master.export_fmu("plant", d / "plant.fmu"),
        "controller": master.export_fmu("controller", d / "controller.fmu"),
    }


@pytest.fixture(scope="session")
def mjcf(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("mjcf") / "wrist.xml"
    master.run_spw("export", "mjcf", "--out", out)
    return out


@pytest.fixture()
def spw_eval(built):
    e = master.Eval()
    yield e
    e.close()
