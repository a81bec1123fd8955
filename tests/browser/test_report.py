"""report.html in headless Chromium: the pages of simulate, compare, sweep and
workspace load with no console error and no request; the 3D view draws the
mechanism; the time scrubber moves the platform and the plots' cursor; the
platform position the page shows is forward kinematics of the logged joint
angles (`spw fk`); legend clicks hide traces (the contract: docs/report.md)."""

import csv
import json

import numpy as np
import pytest

from conftest import OUT, png_pixels, spw

MAX_BYTES = 10_000_000


def set_time(page, t):
    page.eval_on_selector(
        "#time",
        "(e, t) => { e.value = String(t); e.dispatchEvent(new Event('input', {bubbles: true})); "
        "e.dispatchEvent(new Event('change', {bubbles: true})); }",
        t,
    )
    page.wait_for_timeout(250)


def states(page):
    return page.eval_on_selector_all(
        "[data-run]",
        "els => els.map(e => [e.dataset.run, e.dataset.time, e.dataset.platformPosition])",
    )


def view_pixels(page):
    return png_pixels(page.locator("#view3d").screenshot()).astype(np.int32)


def rows_by_time(run_dir):
    with open(run_dir / "timeseries.csv", newline="") as f:
        return {row["t"]: row for row in csv.DictReader(f)}


def assert_clean(o):
    assert o.errors == [], f"console errors: {o.errors}"
    assert o.blocked == [], f"requests left the file: {o.blocked}"


@pytest.mark.parametrize("kind", ["simulate", "compare", "sweep", "workspace"])
def test_report_loads_offline_without_console_errors(reports, open_report, kind):
    path = reports[kind]
    o = open_report(path)
    if kind in ("simulate", "compare"):
        o.page.wait_for_selector("body[data-plots-ready='1']", timeout=30_000)
    assert_clean(o)
    assert path.stat().st_size < MAX_BYTES, f"{path} is {path.stat().st_size} bytes"
    plots = o.page.eval_on_selector_all(".js-plotly-plot", "els => els.length")
    assert plots >= (1 if kind == "workspace" else 8), f"{plots} plots drawn"
    if kind != "sweep":
        box = o.page.locator("#view3d canvas").first.bounding_box()
        assert box["width"] >= 100 and box["height"] >= 100, box
        px = view_pixels(o.page)
        drawn = np.any(np.abs(px[:, :, :3] - 255) > 40, axis=2).mean()
        colours = len(np.unique(px[:, :, :3].reshape(-1, 3) // 16, axis=0))
        assert drawn > 0.01 and colours > 10, f"3D view looks blank: {drawn:.4f} drawn, {colours} colours"


def test_sweep_has_paired_distributions_and_log_heat_maps(reports, open_report):
    o = open_report(reports["sweep"])
    ids = o.page.eval_on_selector_all(".js-plotly-plot", "els => els.map(e => e.id)")
    assert any(i.startswith("dist-rms_task_error") for i in ids), ids
    assert any(i.startswith("paired-rms_task_error") for i in ids), ids
    heat = [i for i in ids if i.startswith("heatmap-")]
    assert len(heat) == 10, heat  # five metrics, two controllers
    trace = o.page.evaluate(f"document.getElementById('{heat[0]}').data[0]")
    assert trace["x"] == ["0", "0.01", "0.02"] and trace["y"] == ["500", "1000"], trace
    assert "log scale" in trace["colorbar"]["title"]["text"]
    assert_clean(o)


def test_page_becomes_interactive(reports, open_report):
    """Time from navigation to a working 3D view and scrubber (body[data-ready]),
    written to target/browser/interactive-seconds.txt. The target is 2 s on a
    quiet machine; a timed assertion on a shared one would be flaky, so the
    test bounds only a hang and the number is reported (docs/report.md)."""
    o = open_report(reports["simulate"])
    (OUT / "interactive-seconds.txt").write_text(f"{o.load_s:.3f}\n")
    print(f"report.html of the paper's experiment interactive after {o.load_s:.3f} s")
    assert o.load_s <= 30.0, f"interactive after {o.load_s:.3f} s"


def test_scrubbing_moves_the_platform_and_the_plot_cursor(reports, open_report):
    o = open_report(reports["simulate"])
    page = o.page
    page.wait_for_selector("body[data-plots-ready='1']", timeout=30_000)
    set_time(page, 0.0)
    before = view_pixels(page)
    # Still while not playing.
    page.wait_for_timeout(400)
    assert np.array_equal(before, view_pixels(page)), "the 3D view changed on its own"
    set_time(page, 2.5)
    after = view_pixels(page)
    changed = np.any(before != after, axis=2).sum()
    assert changed > 200, f"only {changed} pixels changed"
    (_, t, _), = states(page)
    assert abs(float(t) - 2.5) <= 0.0005
    for plot in ["task_error", "joint_error", "tracking_z", "torque", "energy"]:
        x0 = page.evaluate(f"document.getElementById('plot-{plot}').layout.shapes[0].x0")
        assert x0 == pytest.approx(2.5, abs=1e-12), (plot, x0)
    page.screenshot(path=str(OUT / "report-simulate.png"))
    assert_clean(o)


def fk(q):
    return json.loads(spw("fk", "--si", "--json", "--", *q))["p"]


def check_positions(page, run_dirs, times):
    for t in times:
        set_time(page, t)
        shown = states(page)
        assert sorted(s[0] for s in shown) == sorted(run_dirs), shown
        for name, t_text, position in shown:
            row = rows_by_time(run_dirs[name])[t_text]  # exactly a logged time
            q = [row[f"q_{i}"] for i in (1, 2, 3)]
            p = [float(v) for v in position.split()]
            assert p == fk(q), (name, t_text, p)
            assert [float(row[f"p_{a}"]) for a in "xyz"] == p


def test_shown_position_is_forward_kinematics_of_the_logged_angles(reports, open_report):
    o = open_report(reports["simulate"])
    check_positions(o.page, {".": OUT / "simulate"}, [0.0, 0.0004, 1.2345, 2.5, 4.9999, 5.0])
    assert_clean(o)


def test_compare_shows_each_run_with_its_own_kinematics(reports, open_report):
    o = open_report(reports["compare"])
    runs = {n: OUT / "compare" / n for n in ["pid", "ct_pd", "fuzzy_ct_pd", "ct_pd_full"]}
    check_positions(o.page, runs, [0.1, 3.3])
    o.page.screenshot(path=str(OUT / "report-compare.png"))
    assert_clean(o)


def test_legend_click_hides_a_trace(reports, open_report):
    o = open_report(reports["simulate"])
    page = o.page
    page.wait_for_selector("body[data-plots-ready='1']", timeout=30_000)
    sel = "#plot-joint_error"
    count = lambda: page.eval_on_selector_all(f"{sel} .scatterlayer .trace", "els => els.length")
    assert count() == 3
    page.locator(f"{sel} .legend .traces").first.click()
    page.wait_for_timeout(300)
    assert page.evaluate("document.getElementById('plot-joint_error').data[0].visible") == "legendonly"
    assert count() == 2
    assert_clean(o)


def test_report_command_rebuilds_the_same_page(reports, tmp_path):
    import shutil

    for kind in ["simulate", "compare"]:
        src = OUT / kind
        dst = tmp_path / kind
        shutil.copytree(src, dst)
        (dst / "report.html").unlink()
        spw("report", dst)
        assert (dst / "report.html").read_bytes() == (src / "report.html").read_bytes(), kind
