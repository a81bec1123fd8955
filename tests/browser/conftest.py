"""Fixtures of the browser tests: the reports of `spw simulate`, `spw compare`,
`spw sweep` (a small study) and `spw workspace` (a coarse grid), written into
target/browser/ once per session, and headless Chromium driven by Playwright
with every request that is not the page itself blocked and recorded."""

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "target" / "browser"
SPW = ROOT / "target" / "release" / "spw"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]


def spw(*args):
    if not SPW.is_file():
        pytest.fail(f"{SPW} is missing: build it with `cargo build --release`")
    done = subprocess.run([str(SPW), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    if done.returncode != 0:
        pytest.fail(f"spw {' '.join(map(str, args))} failed:\n{done.stderr}")
    return done.stdout


@pytest.fixture(scope="session")
def reports():
    """The folder or file of each report, by command."""
    OUT.mkdir(parents=True, exist_ok=True)
    spw("simulate", "--out", OUT / "simulate")
    spw("compare", "--out", OUT / "compare")
    spw("sweep", ROOT / "tests" / "browser" / "small-study.toml", "--out", OUT / "sweep")
    spw("workspace", "--points", 15, "--out", OUT / "workspace.csv")
    return {
        "simulate": OUT / "simulate" / "report.html",
        "compare": OUT / "compare" / "report.html",
        "sweep": OUT / "sweep" / "report.html",
        "workspace": OUT / "workspace.html",
    }


@pytest.fixture(scope="session")
def browser():
    if not os.path.isfile(CHROMIUM):
        pytest.fail("chromium is missing: install it with `apt-get install -y chromium` (scripts/setup-test-env.sh does)")
    # launch() starts Chromium on a fresh temporary profile of its own.
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


class Opened:
    """A loaded report: the page, its console errors and the blocked requests."""

    def __init__(self, page, errors, blocked, load_s):
        self.page = page
        self.errors = errors
        self.blocked = blocked
        self.load_s = load_s


@pytest.fixture
def open_report(browser):
    contexts = []

    def open_(path, ready="body[data-ready='1']", init=None, fragment=""):
        ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
        contexts.append(ctx)
        page = ctx.new_page()
        if init:
            page.add_init_script(init)
        errors, blocked = [], []
        url = path.resolve().as_uri()
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))

        def route(r):
            if r.request.url == url:
                r.continue_()
            else:
                blocked.append(r.request.url)
                r.abort()

        page.route("**/*", route)
        start = time.perf_counter()
        page.goto(url + fragment)
        page.wait_for_selector(ready, timeout=20_000)
        load_s = time.perf_counter() - start
        return Opened(page, errors, blocked, load_s)

    yield open_
    for c in contexts:
        c.close()


def png_pixels(data):
    """Decodes an 8-bit RGB or RGBA PNG (what Chromium's screenshots are) into
    an array of shape (height, width, channels)."""
    import struct
    import zlib

    import numpy as np

    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), f"PNG depth {depth} colour type {colour}"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8)
    stride = width * channels
    rows = raw.reshape(height, stride + 1)
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(height):
        f, line = rows[y, 0], rows[y, 1:].copy()
        if f == 1:
            for c in range(channels):
                line[c::channels] = np.cumsum(line[c::channels], dtype=np.uint8)
        elif f == 2:
            line = line + prev
        elif f in (3, 4):
            cur = line.astype(np.int32)
            up = prev.astype(np.int32)
            for x in range(stride):
                left = cur[x - channels] if x >= channels else 0
                ul = up[x - channels] if x >= channels else 0
                if f == 3:
                    pred = (left + up[x]) // 2
                else:
                    p = left + up[x] - ul
                    pa, pb, pc = abs(p - left), abs(p - up[x]), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else (up[x] if pb <= pc else ul)
                cur[x] = (cur[x] + pred) & 255
            line = cur.astype(np.uint8)
        out[y] = line
        prev = line
    return out.reshape(height, width, channels)
