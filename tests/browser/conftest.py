"""Fixtures of the studio's browser tests: the lumos CLI, a running `lumos serve`, headless
Chromium (Debian's, WebGL2 through SwiftShader) driven by Playwright, and the 8-bit image the
CLI's PNG writer would make of a linear render."""

import json
import os
import pathlib
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCREENSHOTS = ROOT / "target" / "studio-screenshots"


def cli_path():
    given = os.environ.get("LUMOS_CLI")
    candidates = [pathlib.Path(given)] if given else [ROOT / "target" / "release" / "lumos", ROOT / "target" / "debug" / "lumos"]
    built = [c for c in candidates if c.is_file()]
    if not built:
        pytest.fail("the lumos CLI is not built: run `cargo build --release -p lumos-cli` (make test-browser does) or set LUMOS_CLI")
    return str(max(built, key=lambda c: c.stat().st_mtime))


def chromium_path():
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    pytest.fail("Chromium is not installed: scripts/install-chromium.sh (make test-browser runs it)")


class Studio:
    """A `lumos serve` process on a free port."""

    def __init__(self, scene, token=None):
        args = [cli_path(), "serve", scene, "--port", "0"]
        if token:
            args += ["--token", token]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        m = re.match(r"lumos studio: (http://\S+)", line)
        if not m:
            self.proc.kill()
            pytest.fail(f"lumos serve did not start: {line!r} {self.proc.stderr.read()}")
        self.url = m.group(1)

    def close(self):
        self.proc.kill()
        self.proc.wait()


@pytest.fixture
def studio():
    """studio(scene) → a running Studio (killed after the test)."""
    started = []

    def start(scene, token=None):
        s = Studio(scene, token)
        started.append(s)
        return s

    yield start
    for s in started:
        s.close()


@pytest.fixture(scope="session")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=chromium_path(),
            headless=True,
            args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist", "--no-sandbox"],
        )
        yield b
        b.close()


@pytest.fixture
def page(browser):
    """A fresh page; console errors of the app fail the test."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})
    page = context.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    yield page
    context.close()
    assert not errors, f"errors in the page: {errors}"


def open_studio(page, url):
    """Loads the studio and waits for its first preview frame."""
    page.goto(url)
    page.wait_for_function("window.lumos && window.lumos.ready", timeout=60_000)
    page.evaluate("() => window.lumos.ready")
    return page


def preview_pixels(page):
    """The preview as an (h, w, 4) uint8 array, top row first."""
    p = page.evaluate("() => window.lumos.previewPixels().then(p => ({width: p.width, height: p.height, data: Array.from(p.data)}))")
    return np.array(p["data"], dtype=np.uint8).reshape(p["height"], p["width"], 4)


def render_pixels(page):
    p = page.evaluate("() => window.lumos.renderImage().then(p => ({width: p.width, height: p.height, data: Array.from(p.data)}))")
    return np.array(p["data"], dtype=np.uint8).reshape(p["height"], p["width"], 4)


def srgb8(linear):
    """The bytes lumos's PNG writer makes of linear values (exposure 0): NaN → 0, clamp to
    [0, 1], the exact sRGB curve, rounded (crates/lumos-scene/src/image_io: png_byte)."""
    v = np.nan_to_num(linear.astype(np.float64), nan=0.0)
    v = np.clip(v, 0.0, 1.0)
    s = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    return np.clip(np.round(s * 255.0), 0, 255).astype(np.uint8)


def read_pfm(path):
    with open(path, "rb") as f:
        kind = f.readline().strip()
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(), dtype="<f4" if scale < 0 else ">f4")
    channels = 3 if kind == b"PF" else 1
    return np.flipud(data.reshape(h, w, channels)).astype(np.float64)


def cli_render(scene_or_desc, *args):
    """The CLI's render of a built-in scene name or a description (dict) as 8-bit sRGB (h, w, 3)."""
    with tempfile.TemporaryDirectory() as tmp:
        if isinstance(scene_or_desc, dict):
            scene = os.path.join(tmp, "scene.json")
            with open(scene, "w") as f:
                json.dump(scene_or_desc, f)
        else:
            scene = scene_or_desc
        out = os.path.join(tmp, "out.pfm")
        r = subprocess.run([cli_path(), "render", scene, "-o", out, "--quiet", *map(str, args)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return srgb8(read_pfm(out))
