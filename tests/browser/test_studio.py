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

from conftest import ROOT, SCREENSHOTS, cli_path, cli_render, open_studio, preview_pixels, render_pixels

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


# The display transforms of crates/lumos-scene/src/image_io/tonemap.rs (Tonemap::apply), ported
# from their published formulas with the same constants and matrices (rows), in f64.
ACES_INPUT = np.array([[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]])
ACES_OUTPUT = np.array([[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]])
REC2020_TO_SRGB = np.array([[1.6605, -0.5876, -0.0728], [-0.1246, 1.1329, -0.0083], [-0.0182, -0.1006, 1.1187]])
AGX_INSET = np.array([[0.856627153315983, 0.0951212405381588, 0.0482516061458583], [0.137318972929847, 0.761241990602591, 0.101439036467562], [0.11189821299995, 0.0767994186031903, 0.811302368396859]])
AGX_OUTSET_INVERSE = np.array([[0.899796955911611, 0.0871996192028351, 0.013003424885555], [0.11142098895748, 0.875575586156966, 0.0130034248855548], [0.11142098895748, 0.0871996192028349, 0.801379391839686]])


def tonemap(name, c):
    """Tonemap::apply of a scene-linear colour (exposure applied): display-linear, in [0, 1]."""
    c = np.asarray(c, dtype=np.float64)
    if name == "clamp":
        out = c
    elif name == "reinhard":  # Reinhard et al. 2002
        out = np.maximum(c, 0) / (1 + np.maximum(c, 0))
    elif name == "aces":  # Stephen Hill's fit between three.js's input and output matrices
        v = ACES_INPUT @ (c / 0.6)
        out = ACES_OUTPUT @ ((v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081))
    elif name == "agx":  # three.js's AgX: Rec. 2020, inset, log2 over [-12.47393, 4.026069] EV, sigmoid, outset, 2.2
        v = AGX_INSET @ np.maximum(np.linalg.inv(REC2020_TO_SRGB) @ c, 0)
        x = np.clip((np.log2(np.maximum(v, 1e-10)) + 12.47393) / (4.026069 + 12.47393), 0, 1)
        v = 15.5 * x**6 - 40.14 * x**5 + 31.96 * x**4 - 6.868 * x**3 + 0.4298 * x**2 + 0.1191 * x - 0.00232
        out = REC2020_TO_SRGB @ np.maximum(np.linalg.inv(AGX_OUTSET_INVERSE) @ v, 0) ** 2.2
    else:  # Khronos PBR Neutral: F90 = 0.04, Ks = 0.76, Kd = 0.15
        c = np.maximum(c, 0)
        x = c.min()
        f = x - x * x / 0.16 if x <= 0.08 else 0.04
        p = (c - f).max()
        if p <= 0.76:
            out = c - f
        else:
            pn = 1 - 0.24 * 0.24 / (p + 1 - 1.52)
            g = 1 / (0.15 * (p - pn) + 1)
            out = (c - f) * pn / p * g + pn * (1 - g)
    return np.clip(out, 0, 1)


def srgb_code(v):
    """round(255·srgb(v)) of a display-linear value in [0, 1]."""
    return int(round(255 * (12.92 * v if v < 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055)))


def test_the_tonemap_select_changes_the_preview_and_the_render(studio, page, tmp_path):
    """A view filled by an emitter of radiance 1.5 seen with camera.exposure +1 stop: radiance 3
    at the film. Each transform of the #tonemap select shows the centre pixel as the PNG writer
    shows 3 (the formulas above), the preview applying the camera's response; the server's render
    and its PNG use the chosen transform too (the CLI's PNG of the edited scene, byte for byte)."""
    desc = {
        "film": {"width": 32, "height": 24},
        "camera": {"type": "perspective", "position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40, "exposure": {"stops": 1}},
        "render": {"integrator": "local", "spp": 1},
        "objects": [{"shape": "quad", "origin": [-10, -10, 0], "edge_u": [20, 0, 0], "edge_v": [0, 20, 0], "material": {"type": "emitter", "radiance": 1.5}}],
    }
    scene = tmp_path / "emitter.json"
    scene.write_text(json.dumps(desc))
    s = studio(str(scene))
    open_studio(page, s.url)
    film = page.evaluate("() => window.lumos.model.film")
    assert film["tonemap"] == "clamp" and film["response"] == [2, 0, 0, 0, 2, 0, 0, 0, 2], film
    assert page.eval_on_selector("#tonemap", "e => e.value") == "clamp", "the select shows the scene's transform"
    codes = {}
    for name in ("clamp", "reinhard", "aces", "agx", "pbr-neutral"):
        page.select_option("#tonemap", name)
        page.evaluate("() => window.lumos.idle()")
        edited = page.evaluate("() => window.lumos.desc.film")
        assert edited.get("tonemap") == (None if name == "clamp" else name), edited
        assert page.evaluate("() => window.lumos.model.film.tonemap") == name, "the server's model has it"
        preview = preview_pixels(page)
        expected = srgb_code(tonemap(name, [3.0, 3.0, 3.0])[1])
        centre = preview[preview.shape[0] // 2, preview.shape[1] // 2, :3].astype(int)
        assert np.abs(centre - expected).max() <= 1, f"{name}: the preview shows {centre}, the PNG writer {expected}"
        codes[name] = expected
    assert len(set(codes.values())) == 5, f"each transform shows 3 differently: {codes}"
    # The server's render of the scene as edited (pbr-neutral): its frames and /api/render.png.
    final = page.evaluate("() => window.lumos.render('local', 1)")
    assert final["done"]
    image = render_pixels(page)
    assert np.abs(image[12, 16, :3].astype(int) - codes["pbr-neutral"]).max() <= 1, image[12, 16]
    assert_render_is_the_clis(s.url, page.evaluate("() => window.lumos.desc"), "local", 1, "the studio's PNG uses the scene's tonemap")
