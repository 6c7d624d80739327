"""Images: lumos.write / lumos.read through the CLI's image code, and lumos.Image in Jupyter."""

import json

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits


@pytest.fixture(scope="module")
def image():
    return lumos.render(lumos.load("phong-grid", width=40, height=30, spp=2))


@pytest.mark.parametrize("ext", ["exr", "pfm"])
def test_float_formats_round_trip_exactly(image, tmp_path, ext):
    lumos.write(tmp_path / f"i.{ext}", image)
    back = lumos.read(tmp_path / f"i.{ext}")
    assert isinstance(back, lumos.Image) and back.dtype == np.float32
    assert_same_bits(back, image)


def test_hdr_keeps_rgbe_precision(image, tmp_path):
    lumos.write(tmp_path / "i.hdr", image)
    back = np.asarray(lumos.read(tmp_path / "i.hdr"))
    # A shared 8-bit exponent with 8-bit mantissas: within max(r, g, b)/128 per pixel.
    bound = image.max(axis=2, keepdims=True) / 128
    assert np.all(np.abs(back - image) <= bound + 1e-12)


def test_png_holds_the_tone_mapped_bytes(image, tmp_path):
    lumos.write(tmp_path / "i.png", image, exposure=1.0)
    codes = lumos.tonemap(image, exposure=1.0)
    assert codes.dtype == np.uint8 and codes.shape == (30, 40, 3)
    # Reading decodes sRGB; encoding again gives the stored codes.
    assert np.array_equal(lumos.tonemap(lumos.read(tmp_path / "i.png")), codes)
    # The closed form of the PNG writer: round(255·srgb(min(v·2^e, 1))).
    v = np.clip(image.astype(np.float64) * 2.0, 0, 1)
    srgb = np.where(v < 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    assert np.max(np.abs(np.round(255 * srgb) - codes)) <= 1


def test_jupyter_shows_the_png_the_writer_and_the_cli_make(cli, tmp_path):
    scene = lumos.load("spotlight", width=32, height=24, spp=2)
    image = lumos.render(scene)
    png = image._repr_png_()
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    lumos.write(tmp_path / "py.png", image)
    assert (tmp_path / "py.png").read_bytes() == png
    cli("render", "spotlight", "--width", 32, "--height", 24, "--spp", 2, "-o", "cli.png", "--quiet", cwd=tmp_path)
    assert (tmp_path / "cli.png").read_bytes() == png
    brighter = lumos.show(image, exposure=2)
    assert brighter._repr_png_() != png and np.array_equal(brighter, image)
    cli("render", "spotlight", "--width", 32, "--height", 24, "--spp", 2, "-o", "cli2.png", "--quiet", "--exposure", 2, cwd=tmp_path)
    assert (tmp_path / "cli2.png").read_bytes() == brighter._repr_png_()
    assert lumos.Image(np.zeros((4, 5, 4)))._repr_png_() is None, "not an RGB image"
    assert image[..., 0]._repr_png_().startswith(b"\x89PNG"), "a grey (H, W) slice shows too"


def test_tone_mappings_follow_their_formulas_and_the_scene(cli, tmp_path):
    """Each display transform on greys from 1e-3 to 1e3: reinhard against x/(1 + x), every one
    monotonic from 0 to 255; the image a render returns carries its scene's film.tonemap, which
    Jupyter and lumos.write show as the CLI's PNG does."""
    greys = np.geomspace(1e-3, 1e3, 20, dtype=np.float32)
    row = np.repeat(greys[None, :, None], 3, axis=2)
    srgb = lambda v: np.where(v < 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    assert np.array_equal(lumos.tonemap(row, tone_mapping="reinhard")[0, :, 0], np.round(255 * srgb(greys.astype(np.float64) / (1 + greys))).astype(np.uint8))
    for t in lumos.TONE_MAPPINGS:
        codes = lumos.tonemap(row, tone_mapping=t)[0, :, 1].astype(int)
        assert np.all(np.diff(codes) >= 0) and lumos.tonemap(np.zeros((1, 1, 3)), tone_mapping=t)[0, 0, 0] == 0, t
        assert codes[-1] >= 240, f"{t}: 1000 shows near white, {codes[-1]}"
    scene = lumos.load("spotlight", width=32, height=24, spp=2)
    scene.film.tonemap = "aces"
    image = lumos.render(scene)
    assert image.tone_mapping == "aces" and np.array_equal(image.tonemap(), lumos.tonemap(image, tone_mapping="aces"))
    (tmp_path / "s.json").write_text(json.dumps(scene.to_dict()))
    cli("render", "s.json", "-o", "cli.png", "--quiet", cwd=tmp_path)
    assert (tmp_path / "cli.png").read_bytes() == image._repr_png_()
    lumos.write(tmp_path / "py.png", image)
    assert (tmp_path / "py.png").read_bytes() == image._repr_png_()
    assert lumos.show(image, tone_mapping="agx")._repr_png_() != image._repr_png_()
    with pytest.raises(ValueError, match="tone_mapping: expected one of 'clamp', 'reinhard', 'aces', 'agx', 'pbr-neutral', found 'filmic'"):
        lumos.tonemap(row, tone_mapping="filmic")


def test_bad_images_and_files_raise_clear_errors(image, tmp_path):
    with pytest.raises(ValueError, match=r"unsupported extension `\.tga`"):
        lumos.write(tmp_path / "x.tga", image)
    with pytest.raises(FileNotFoundError, match="missing-dir/x.png"):
        lumos.write(tmp_path / "missing-dir" / "x.png", image)
    with pytest.raises(FileNotFoundError, match="nothing.exr"):
        lumos.read(tmp_path / "nothing.exr")
    with pytest.raises(ValueError, match=r"expected an image of shape \(height, width, 3\) or \(height, width\), found shape \(2, 3, 4\)"):
        lumos.write(tmp_path / "x.exr", np.zeros((2, 3, 4)))
    with pytest.raises(ValueError, match="image has zero size"):
        lumos.write(tmp_path / "x.exr", np.zeros((0, 3, 3)))
    with pytest.raises(ValueError, match="exposure: expected a finite number of stops"):
        lumos.write(tmp_path / "x.png", image, exposure=float("nan"))
    (tmp_path / "bad.pfm").write_bytes(b"PF\n2 2\n-1.0\n\x00\x00")
    with pytest.raises(OSError, match="bad.pfm"):
        lumos.read(tmp_path / "bad.pfm")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.pfm"], "no partial files"


def test_a_grey_array_is_written_as_rgb(tmp_path):
    grey = np.linspace(0, 1, 12, dtype=np.float64).reshape(3, 4)
    lumos.write(tmp_path / "g.pfm", grey)
    back = lumos.read(tmp_path / "g.pfm")
    assert back.shape == (3, 4, 3)
    assert np.array_equal(back, np.repeat(grey.astype(np.float32)[:, :, None], 3, axis=2))
