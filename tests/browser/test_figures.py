"""The static figures' SVGs parse as XML and hold what they should: a title,
axis labels, and data lines as paths with sub-pixel coordinates and real
dashes (plotters' own SVG output rounds to whole pixels)."""

import re
import xml.etree.ElementTree as ET

from conftest import OUT

NS = "{http://www.w3.org/2000/svg}"


def test_run_and_comparison_svgs_parse_with_their_elements(reports):
    files = sorted((OUT / "simulate").glob("*.svg")) + [OUT / "compare" / "errors.svg"]
    assert len(files) == 5, files  # tracking, tracking_error, gain_kp, gain_kd, errors
    for f in files:
        root = ET.parse(f).getroot()
        assert root.tag == NS + "svg", f
        texts = " ".join(t.text.strip() for t in root.iter(NS + "text") if t.text)
        assert "time t [s]" in texts, f
        paths = [p for p in root.iter(NS + "path") if p.get("d", "").startswith("M")]
        assert paths, f"{f}: no line paths"
        coords = re.findall(r"-?\d+\.\d+", " ".join(p.get("d") for p in paths))
        assert any(not c.endswith(".00") for c in coords), f"{f}: whole pixels only"
        for p in paths:
            assert p.get("clip-path", "").startswith("url(#"), f
    tracking = ET.parse(OUT / "simulate" / "tracking.svg").getroot()
    dashed = [p for p in tracking.iter(NS + "path") if p.get("stroke-dasharray")]
    assert len(dashed) == 3, "one dashed path per desired curve"
    # PID and PD hold their gains: no gain figures for them.
    assert not (OUT / "compare" / "pid" / "gain_kp.svg").exists()
    assert (OUT / "compare" / "fuzzy_ct_pd" / "gain_kp.svg").exists()


def test_study_svgs_parse(reports):
    files = sorted((OUT / "sweep").glob("*.svg"))
    assert any(f.name.startswith("heatmap_") for f in files)
    for f in files:
        assert ET.parse(f).getroot().tag == NS + "svg", f


def test_study_draws_paired_differences_when_the_draws_are_shared(reports):
    # Two controllers on the same three draws: one paired figure per metric.
    dists = sorted(f.stem for f in (OUT / "sweep").glob("dist_*.svg"))
    paired = sorted(f.stem for f in (OUT / "sweep").glob("paired_*.svg"))
    assert dists and [p.removeprefix("paired_") for p in paired] == [d.removeprefix("dist_") for d in dists]
    root = ET.parse(OUT / "sweep" / "paired_rms_task_error.svg").getroot()
    texts = " ".join(t.text.strip() for t in root.iter(NS + "text") if t.text)
    assert "fuzzy PD's RMS task error minus PD's, the same draw" in texts, texts
    assert "0.01, 500" in texts, texts


def test_workspace_figures_parse_with_their_axes(reports):
    for view in ["top", "side"]:
        assert (OUT / f"workspace_{view}.png").stat().st_size > 10_000
        root = ET.parse(OUT / f"workspace_{view}.svg").getroot()
        assert root.tag == NS + "svg"
        texts = " ".join(t.text.strip() for t in root.iter(NS + "text") if t.text)
        assert "x [mm]" in texts and ("y [mm]" if view == "top" else "z [mm]") in texts, texts
        assert "cond J" in texts and "grid points reachable" in texts, texts
        # Cells drawn: many filled rectangles or paths.
        cells = [e for e in root.iter() if e.tag in (NS + "rect", NS + "polygon", NS + "path")]
        assert len(cells) > 100, f"{view}: {len(cells)} shapes"
