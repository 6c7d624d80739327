"""The studio in a real browser (headless Chromium, WebGL2 through SwiftShader): its live
preview is `lumos render --integrator local`, moving a light moves the light in both the
preview and the render, and a progressive render ends on the CLI's image.

Tolerances (issue #18): the preview and `local` agree to a mean absolute difference of at most
1.5/255 and 98 % of pixels within 3/255; what differs is where an edge cuts a pixel (the preview
averages a fixed k × k grid of points, `local` jittered samples) and float rounding.
"""

import json
import os
import subprocess
import tempfile
import urllib.request

import numpy as np
import pytest

from conftest import ROOT, SCREENSHOTS, cli_path, cli_render, open_studio, preview_pixels

# Scenes of every light the preview shades exactly (point, spot, photometric, directional and
# ambient lights; phong, diffuse and pbr materials), and one area light (its 16 stand-in points).
EXACT = ["phong-grid", "phong-terms", "point-light", "spotlight", "lambert-spheres", "directional-ambient", "ambient-only", "pbr-spheres", "photometric", "area-light",
         # image, checker and normal-mapped textures (a scene file, served with its folder)
         str(ROOT / "scenes" / "textures" / "textured.json")]


def compare(preview, expected):
    """(mean absolute difference, share of pixels within 3/255 on every channel), in 1/255."""
    diff = np.abs(preview[..., :3].astype(np.int32) - expected.astype(np.int32))
    return float(diff.mean()), float(np.mean(diff.max(axis=2) <= 3))


@pytest.mark.parametrize("scene", EXACT, ids=lambda s: os.path.basename(s))
def test_the_preview_is_local(studio, page, scene):
    s = studio(scene)
    open_studio(page, s.url)
    preview = preview_pixels(page)
    expected = cli_render(scene, "--integrator", "local")
    assert preview.shape[:2] == expected.shape[:2], "the preview is drawn at the film's size"
    mad, within = compare(preview, expected)
    assert mad <= 1.5 and within >= 0.98, f"{scene}: mean |Δ| {mad:.3f}/255, {within:.2%} of pixels within 3/255"


def assert_render_is_the_clis(studio_url, desc, integrator, spp, what):
    """The studio's latest render (its PNG) is `lumos render` of `desc` at `spp`, byte for byte."""
    with urllib.request.urlopen(studio_url.rstrip("/") + "/api/render.png") as r:
        studio_png = r.read()
    with tempfile.TemporaryDirectory() as tmp:
        scene, out = os.path.join(tmp, "scene.json"), os.path.join(tmp, "cli.png")
        with open(scene, "w") as f:
            json.dump(desc, f)
        subprocess.run([cli_path(), "render", scene, "--integrator", integrator, "--spp", str(spp), "-o", out, "--quiet"], check=True)
        assert open(out, "rb").read() == studio_png, what


def test_moving_a_light_moves_it_in_the_preview_and_the_render(studio, page):
    s = studio("point-light")
    open_studio(page, s.url)
    before = preview_pixels(page)
    position = page.evaluate("() => window.lumos.model.lights[0].position")
    moved = [position[0] + 1.5, position[1], position[2] - 1.0]
    page.evaluate("(p) => window.lumos.setLightPosition(0, p)", moved)
    page.evaluate("() => window.lumos.idle()")
    desc = page.evaluate("() => window.lumos.desc")
    assert desc["lights"][0]["position"] == pytest.approx(moved), "the drag edits the description"
    after = preview_pixels(page)
    assert compare(after, before[..., :3])[0] > 1.0, "the preview changed"
    expected = cli_render(desc, "--integrator", "local")
    mad, within = compare(after, expected)
    assert mad <= 1.5 and within >= 0.98, f"the moved light: mean |Δ| {mad:.3f}/255, {within:.2%} within 3/255"
    # The render follows the edit: `local` at the scene's spp, the CLI's image of the edited
    # scene byte for byte.
    final = page.evaluate("() => window.lumos.render('local', 4)")
    assert final["done"] and final["spp"] == 4
    assert_render_is_the_clis(s.url, desc, "local", 4, "the studio's render of the moved light is the CLI's")


def test_a_progressive_path_render_ends_on_the_clis_image(studio, page):
    s = studio("lambert-spheres")
    open_studio(page, s.url)
    final = page.evaluate("() => window.lumos.render('path', 64)")
    assert final["done"] and final["spp"] == 64 and final["target"] == 64
    desc = page.evaluate("() => window.lumos.desc")
    assert_render_is_the_clis(s.url, desc, "path", 64, "64 spp of path in the studio are the CLI's 64 spp")
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / "studio-render.png"))


def test_screenshots_of_the_studio(studio, page):
    """The studio as a user sees it (docs/studio.md shows these): a sphere of the Phong grid
    selected with its material's sliders, and the specular term alone."""
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    s = studio("phong-grid")
    open_studio(page, s.url)
    box = page.locator("#overlay").bounding_box()
    page.mouse.click(box["x"] + 0.66 * box["width"], box["y"] + 0.83 * box["height"])
    page.wait_for_function("document.querySelector('#selection-body input') !== null", timeout=30_000)
    page.screenshot(path=str(SCREENSHOTS / "studio-phong-grid.png"))
    for term in ("emission", "ambient", "diffuse"):
        page.locator(f"label:has(#term-{term})").click()
    assert page.evaluate("() => [...document.querySelectorAll('#toolbar input[id^=term-]')].map(i => i.checked)") == [False, False, False, True]
    page.evaluate("() => window.lumos.previewPixels()")
    page.screenshot(path=str(SCREENSHOTS / "studio-specular-term.png"))
