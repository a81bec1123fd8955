"""report.html in headless Chromium: the pages of simulate, compare, sweep and
workspace load with no console error and no request; the 3D view draws the
mechanism; the time scrubber moves the platform and the plots' cursor; the
platform position the page shows is forward kinematics of the logged joint
angles (`spw fk`); legend clicks hide traces (the contract: docs/report.md)."""

import csv
from pathlib import Path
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


# Runs before the page's scripts: records what the page holds at the moment
# it marks itself interactive and ready (a MutationObserver's callback runs
# right after the script that set the attribute, before any later task).
SNAPSHOT = """
window.__spw = {};
new MutationObserver(() => {
  const b = document.body;
  for (const name of ["interactive", "ready"]) {
    if (b && b.hasAttribute("data-" + name) && !window.__spw[name]) {
      const state = document.querySelector("[data-run]");
      window.__spw[name] = {
        canvases: document.querySelectorAll("canvas").length,
        view3d: document.querySelectorAll("#view3d canvas").length,
        surfaces: document.querySelectorAll("[id^=surface-] canvas").length,
        plots: document.querySelectorAll("[id^=plot-].js-plotly-plot").length,
        time: state && state.dataset.time,
        position: state && state.dataset.platformPosition,
        ruleTime: (document.querySelector("[data-rule-run]") || { dataset: {} }).dataset.time,
      };
    }
  }
}).observe(document, { attributes: true, subtree: true, attributeFilter: ["data-interactive", "data-ready"] });
"""


def test_page_becomes_interactive(reports, open_report):
    """The page is interactive (body[data-interactive]: the scrubber, the
    state hooks and the Rule Viewer's hooks work) before any WebGL scene is
    created; then the 3D view is drawn (body[data-ready]), and the scenes
    off screen (the control surfaces) only after it. Both times, by the
    page's own clock from navigation start, go to
    target/browser/interactive-seconds.txt. The target is 2 s on a quiet
    machine; a timed assertion on a shared one would be flaky, so the test
    bounds only a hang and the numbers are reported (docs/report.md)."""
    o = open_report(reports["simulate"], ready="body[data-interactive='1']", init=SNAPSHOT)
    page = o.page
    page.wait_for_selector("body[data-ready='1']", timeout=30_000)
    snap = page.evaluate("window.__spw")
    first, ready = snap["interactive"], snap["ready"]
    # Interactive: no WebGL yet, but the hooks hold the first logged sample.
    assert first["canvases"] == 0, first
    rows = rows_by_time(OUT / "simulate")
    t0 = next(iter(rows))
    assert first["time"] == t0 and first["ruleTime"] == t0, first
    assert [float(v) for v in first["position"].split()] == fk([rows[t0][f"q_{j}"] for j in (1, 2, 3)])
    # Ready: the 3D view drawn first; the plots and control surfaces (off
    # screen) not yet.
    assert ready["view3d"] >= 1 and ready["surfaces"] == 0 and ready["plots"] == 0, ready
    interactive_s = int(page.evaluate("document.body.dataset.interactiveMs")) / 1000
    ready_s = int(page.evaluate("document.body.dataset.readyMs")) / 1000
    assert interactive_s <= ready_s
    # The scrubber works at once, whatever is still being drawn.
    set_time(page, 1.0)
    (_, t, _), = states(page)
    assert abs(float(t) - 1.0) <= 0.0005
    # Graphs on screen are drawn before those off screen: opened scrolled to
    # the control surfaces (a link to #surface-0-1), the page draws them
    # before the 3D view and the 2D plots.
    scrolled = open_report(reports["simulate"], init=SNAPSHOT, fragment="#surface-0-1")
    at_ready = scrolled.page.evaluate("window.__spw.ready")
    assert scrolled.page.evaluate("window.scrollY") > 1000
    assert at_ready["surfaces"] >= 1 and at_ready["plots"] == 0, at_ready
    assert_clean(scrolled)
    (OUT / "interactive-seconds.txt").write_text(
        f"{interactive_s:.3f} interactive, {ready_s:.3f} 3D view drawn (page clock), {o.load_s:.3f} interactive as the test saw it (wall clock)\n"
    )
    print(f"report.html of the paper's experiment interactive after {interactive_s:.3f} s, 3D view after {ready_s:.3f} s")
    assert o.load_s <= 30.0, f"interactive after {o.load_s:.3f} s"
    assert_clean(o)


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


def rule_state(page, sel):
    return page.eval_on_selector(
        sel,
        "e => [e.dataset.ruleRun, e.dataset.time, e.dataset.ruleInputs, e.dataset.ruleFiring, e.dataset.ruleOutputs]",
    )


def numbers(text):
    """'a b;c d;e f' -> [[a, b], [c, d], [e, f]] as floats."""
    return [[float(v) for v in part.split()] for part in text.split(";")]


def check_rule_viewer(page, sel, run_dir, times, plot_run):
    """At each scrubbed time the rule viewer of `sel` shows, for the logged
    sample nearest that time, per joint: the inputs E, EC the controller
    formed from the logged errors, and every rule's firing strength, the
    crisp outputs and the aggregated sets as `spw fuzzy rules` computes them
    at those inputs; and the crisp outputs reproduce the logged gains."""
    import tomllib

    c = tomllib.loads((run_dir / "scenario.toml").read_text())["controller"]
    rows = rows_by_time(run_dir)
    step = float(rows["0.001"]["t"])  # the logging period
    for t in times:
        set_time(page, t)
        name, t_text, inputs, firing, outputs = rule_state(page, sel)
        assert name == run_dir.name or (name == "." and run_dir.name == "simulate"), name
        row = rows[t_text]  # exactly a logged time
        # The shown sample is the nearest of 500 spread over 5,001 samples.
        assert abs(float(t_text) - t) <= 6 * step, (t, t_text)
        inputs, firing, outputs = numbers(inputs), numbers(firing), numbers(outputs)
        for j in range(3):
            e = float(row[f"q_ref_{j + 1}"]) - float(row[f"q_meas_{j + 1}"])
            de = float(row[f"dq_ref_{j + 1}"]) - float(row[f"dq_meas_{j + 1}"])
            E = min(max(c["k_e"][j] * e, -3.0), 3.0)
            EC = min(max(c["k_ec"][j] * de, -3.0), 3.0)
            assert inputs[j] == [E, EC], (t_text, j, inputs[j], E, EC)
            view = json.loads(spw("fuzzy", "rules", "default", "--samples", c["samples"], "--json", "--", repr(E), repr(EC)))
            assert firing[j] == [r["firing"] for r in view["rules"]], (t_text, j)
            assert outputs[j] == [o["value"] for o in view["outputs"]], (t_text, j)
            dkp, dkd = outputs[j]
            assert float(row[f"kp_{j + 1}"]) == c["kp"][j] + c["g_p"][j] * dkp, (t_text, j)
            assert float(row[f"kd_{j + 1}"]) == c["kd"][j] + c["g_d"][j] * dkd, (t_text, j)
            for o, out in enumerate(view["outputs"]):
                trace = page.evaluate(f"document.getElementById('rules-output-{plot_run}-{o}').data[{j}]")
                assert np.allclose(trace["x"], out["x"], rtol=0, atol=1e-6), (t_text, j, o)
                # Drawn to 1/65535 (16 bits per degree of membership).
                assert np.abs(np.array(trace["y"]) - np.array(out["aggregate"])).max() <= 1e-5, (t_text, j, o)
        drawn = page.evaluate(f"document.getElementById('rules-firing-{plot_run}').data.map(d => Array.from(d.marker.color))")
        assert drawn == firing


def test_rule_viewer_shows_the_librarys_rule_firing_at_the_logged_inputs(reports, open_report):
    o = open_report(reports["simulate"])
    page = o.page
    page.wait_for_selector("body[data-fuzzy-ready='1']", timeout=30_000)
    ids = page.eval_on_selector_all(".js-plotly-plot", "els => els.map(e => e.id)")
    for i in ["rules-firing-0", "rules-input-0-0", "rules-input-0-1", "rules-output-0-0",
              "rules-output-0-1", "surface-0-0", "surface-0-1"]:
        assert i in ids, (i, ids)
    check_rule_viewer(page, "#rules-0", OUT / "simulate", [0.0, 0.0123, 0.2, 1.5, 4.2, 5.0], 0)
    # The README's picture of the Rule Viewer: its heading, table and first plots.
    set_time(page, 0.08)  # in the transient, where many rules fire
    top = page.evaluate(
        "document.getElementById('rules-0').closest('.panel').parentElement.getBoundingClientRect().top + window.scrollY"
    )
    page.screenshot(path=str(OUT / "report-rules.png"), full_page=True,
                    clip={"x": 0, "y": top, "width": 1400, "height": 1000})
    # The surfaces are the system's: a few grid points against `spw fuzzy eval`,
    # and each joint's dot lies at its inputs and outputs.
    for k in (0, 1):
        s = page.evaluate(f"document.getElementById('surface-0-{k}').data[0]")
        assert s["type"] == "surface" and len(s["x"]) == len(s["y"]) == 31
        for i, j in [(0, 0), (15, 15), (7, 23), (30, 12)]:
            out = json.loads(spw("fuzzy", "eval", "default", "--json", "--", repr(s["x"][i]), repr(s["y"][j])))["values"]
            assert s["z"][j][i] == pytest.approx(out[k], rel=1e-6, abs=1e-7), (k, i, j)
        dots = page.evaluate(f"document.getElementById('surface-0-{k}').data[1]")
        _, _, inputs, _, outputs = rule_state(page, "#rules-0")
        assert dots["x"] == [x[0] for x in numbers(inputs)]
        assert dots["y"] == [x[1] for x in numbers(inputs)]
        assert dots["z"] == [y[k] for y in numbers(outputs)]
    assert_clean(o)


def test_compare_shows_the_rule_viewer_of_its_fuzzy_run(reports, open_report):
    o = open_report(reports["compare"])
    page = o.page
    page.wait_for_selector("body[data-fuzzy-ready='1']", timeout=30_000)
    viewers = page.eval_on_selector_all("[data-rule-run]", "els => els.map(e => [e.id, e.dataset.ruleRun])")
    assert [v[1] for v in viewers] == ["fuzzy_ct_pd"], viewers
    index = viewers[0][0].removeprefix("rules-")
    check_rule_viewer(page, "#" + viewers[0][0], OUT / "compare" / "fuzzy_ct_pd", [0.3, 2.0], index)
    assert_clean(o)


SUGENO_SCENARIO = """name = "sugeno"
[controller]
kind = "fuzzy_computed_torque"
fis = "sugeno-tuning.fis"
"""


def test_rule_viewer_draws_a_sugeno_systems_rule_outputs(open_report, tmp_path):
    """A Sugeno tuning system (constant consequents for dKp, linear ones for
    dKd; tests/browser/sugeno-tuning.fis): each output's plot shows every
    firing rule's output z as a spike as high as its firing strength, as
    `spw fuzzy rules` computes them at the shown inputs, and the crisp value
    is their weighted average."""
    import shutil

    shutil.copy(Path(__file__).parent / "sugeno-tuning.fis", tmp_path / "sugeno-tuning.fis")
    (tmp_path / "scenario.toml").write_text(SUGENO_SCENARIO)
    spw("simulate", tmp_path / "scenario.toml", "--out", tmp_path / "out")
    o = open_report(tmp_path / "out" / "report.html")
    page = o.page
    page.wait_for_selector("body[data-fuzzy-ready='1']", timeout=60_000)
    fis = str(tmp_path / "sugeno-tuning.fis")
    checked = 0
    for t in [0.0, 0.05, 0.3, 2.0]:
        set_time(page, t)
        _, t_text, inputs, firing, outputs = rule_state(page, "#rules-0")
        inputs, firing, outputs = numbers(inputs), numbers(firing), numbers(outputs)
        for j in range(3):
            E, EC = inputs[j]
            view = json.loads(spw("fuzzy", "rules", fis, "--json", "--", repr(E), repr(EC)))
            assert view["kind"] == "sugeno"
            assert firing[j] == [r["firing"] for r in view["rules"]], (t_text, j)
            assert outputs[j] == [v["value"] for v in view["outputs"]], (t_text, j)
            for o_ in range(2):
                trace = page.evaluate(f"document.getElementById('rules-output-0-{o_}').data[{j}]")
                xs, ys = trace["x"], trace["y"]
                # Spikes: (z, 0), (z, w), gap; one per firing rule, in rule order.
                fired = [(r["sugeno_output"][o_], r["firing"]) for r in view["rules"] if r["firing"] != 0]
                assert len(xs) == len(ys) == 3 * len(fired), (t_text, j, o_, xs)
                for k, (z, w) in enumerate(fired):
                    assert xs[3 * k] == xs[3 * k + 1] == pytest.approx(z, rel=1e-6, abs=1e-7), (t_text, j, o_, k)
                    assert ys[3 * k] == 0 and ys[3 * k + 1] == w and xs[3 * k + 2] is None
                # wtaver: the crisp value is the firing-weighted mean of the spikes.
                mean = sum(z * w for z, w in fired) / sum(w for _, w in fired)
                assert outputs[j][o_] == pytest.approx(mean, rel=1e-6, abs=1e-6)
                crisp = page.evaluate(f"document.getElementById('rules-output-0-{o_}').data[{3 + j}].x")
                assert crisp == [outputs[j][o_]] * 2
                checked += 1
    assert checked == 24
    title = page.evaluate("document.getElementById('rules-output-0-1').layout.title.text")
    assert "each rule's output" in title and "wtaver" in title, title
    assert_clean(o)
