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
