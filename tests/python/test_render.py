"""lumos.render: numpy images that are the CLI's renders, bit for bit."""

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits, good_scene


def rust_owned(a):
    """True when the array's memory is a buffer handed over by Rust (no copy into numpy)."""
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return type(a).__name__ == "PySliceContainer"


def test_a_dict_scene_renders_float32_hwc_equal_to_the_cli(cli_render):
    d = good_scene()
    d["film"] = {"width": 40, "height": 30}
    d["render"]["spp"] = 3
    image = lumos.render(lumos.load_dict(d))
    assert isinstance(image, np.ndarray) and isinstance(image, lumos.Image)
    assert image.dtype == np.float32 and image.shape == (30, 40, 3)
    assert image.flags.c_contiguous and rust_owned(image), "the array owns the Rust buffer"
    assert image.max() > 0.1, "the sphere is lit"
    assert_same_bits(image, cli_render(d))


@pytest.mark.parametrize("name", lumos.builtins())
def test_every_builtin_equals_the_cli(name, cli_render):
    scene = lumos.load(name, width=24, height=18, spp=2)
    image = lumos.render(scene)
    assert_same_bits(image, cli_render(name, "--width", 24, "--height", 18, "--spp", 2))
    # The built-in's dict, loaded as a dict, is the same scene.
    d = lumos.builtin(name)
    d["film"].update(width=24, height=18)
    d["render"]["spp"] = 2
    assert_same_bits(lumos.render(d), image)


def test_render_arguments_are_the_cli_flags(cli_render):
    scene = lumos.load("cornell-box", width=20, height=20)
    for kwargs, flags in [
        (dict(spp=3, seed=5), ("--spp", 3, "--seed", 5)),
        (dict(spp=2, integrator="whitted", max_depth=2), ("--spp", 2, "--integrator", "whitted", "--max-depth", 2)),
        (dict(spp=1, integrator="local"), ("--spp", 1, "--integrator", "local")),
        (dict(spp=2, integrator="bdpt", max_depth=3), ("--spp", 2, "--integrator", "bdpt", "--max-depth", 3)),
        (dict(spp=2, max_depth=-1, seed=1), ("--spp", 2, "--max-depth", -1, "--seed", 1)),
        (dict(spp=4, sampler="stratified"), ("--spp", 4, "--sampler", "stratified")),
        (dict(spp=4, sampler="independent"), ("--spp", 4, "--sampler", "independent")),
    ]:
        assert_same_bits(lumos.render(scene, **kwargs), cli_render("cornell-box", "--width", 20, "--height", 20, *flags))
    # The arguments apply to one render: the scene keeps its own settings.
    assert scene.info["spp"] == 64 and scene.info["integrator"] == "path"


def test_aovs_are_the_cli_term_images_and_sum_to_the_image(cli, tmp_path):
    scene = lumos.load("phong-terms", width=32, height=24, spp=2)
    out = lumos.render(scene, aovs=("emission", "ambient", "diffuse", "specular"))
    assert list(out) == ["image", "emission", "ambient", "diffuse", "specular"]
    cli("render", "phong-terms", "--width", 32, "--height", 24, "--spp", 2, "-o", "t.pfm", "--quiet",
        "--aov", "emission,ambient,diffuse,specular", cwd=tmp_path)
    assert_same_bits(out["image"], lumos.read(tmp_path / "t.pfm"))
    for term in ("emission", "ambient", "diffuse", "specular"):
        assert_same_bits(out[term], lumos.read(tmp_path / f"t.{term}.pfm"))
    total = sum(out[t].astype(np.float64) for t in ("emission", "ambient", "diffuse", "specular"))
    np.testing.assert_allclose(total, out["image"], rtol=1e-5, atol=1e-6)
    assert all(out[t].max() > 0 for t in ("ambient", "diffuse", "specular"))
    assert set(lumos.render(scene, spp=1, aovs=True)) == {"image", *lumos.AOV_NAMES}


def test_the_image_does_not_depend_on_the_thread_count():
    scene = lumos.load("area-light", width=40, height=30, spp=2)
    assert_same_bits(lumos.render(scene, threads=1), lumos.render(scene, threads=2))


def test_stats_count_the_samples():
    image = lumos.render(lumos.load("point-light", width=16, height=12, spp=3))
    assert image.stats["samples"] == 16 * 12 * 3
    assert image.stats["rays"] >= image.stats["samples"] and image.stats["nonfinite"] == 0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(spp=0), "spp: expected samples per pixel in 1..="),
        (dict(spp=-2), "spp: expected a number of samples per pixel >= 1, found -2"),
        (dict(seed=-1), "seed: expected a seed >= 0, found -1"),
        (dict(max_depth=-2), "max_depth: expected a depth >= 0, or -1 for unbounded, found -2"),
        (dict(integrator="photon"), "integrator: expected 'local', 'whitted', 'path' or 'bdpt', found \"photon\""),
        (dict(threads=0), "threads: expected at least 1 thread, found 0"),
        (dict(sampler="halton"), "sampler: expected one of 'sobol', 'stratified', 'independent', found \"halton\""),
        (dict(aovs=["glow"]), 'aovs: unknown AOV "glow"; expected any of emission, ambient, diffuse, specular, indirect, albedo, normal'),
    ],
)
def test_bad_render_arguments_raise_value_errors_naming_them(kwargs, message):
    scene = lumos.load("point-light", width=8, height=6, spp=1)
    with pytest.raises(ValueError) as e:
        lumos.render(scene, **kwargs)
    assert str(e.value).startswith(message), str(e.value)


def test_path_warns_that_it_ignores_ambient_lights():
    scene = lumos.load("directional-ambient", width=8, height=6, spp=1)
    with pytest.warns(UserWarning, match="ignores ambient"):
        lumos.render(scene, integrator="path")


def test_spectral_mode_is_the_cli_flag_and_renders_emitters_in_their_colour(cli_render):
    scene = lumos.load("cornell-box", width=20, height=20, spp=2)
    assert scene.info["spectral"] is False
    spectral = lumos.render(scene, spectral=True)
    assert_same_bits(spectral, cli_render("cornell-box", "--width", 20, "--height", 20, "--spp", 2, "--spectral"))
    assert not np.array_equal(spectral, lumos.render(scene)), "spectral mode is its own estimate"
    # A spectral built-in renders in RGB mode with spectral=False, as its RGB twin.
    metals = lumos.load("metals", width=16, height=8, spp=1)
    assert metals.info["spectral"] is True
    d = lumos.builtin("metals")
    d["film"].update(width=16, height=8)
    d["render"].update(spp=1, spectral=False)
    assert_same_bits(lumos.render(metals, spectral=False), lumos.render(d))
    # An emitter of colour c seen directly renders as c (within 0.5 % + noise: 64×64 px, 16 spp).
    c = [0.8, 0.3, 0.1]
    quad = {
        "film": {"width": 64, "height": 64},
        "camera": {"type": "orthographic", "position": [0, 0, 5], "look_at": [0, 0, 0], "height": 1},
        "render": {"spp": 16, "max_depth": 0},
        "objects": [{"shape": "quad", "origin": [-2, -2, 0], "edge_u": [4, 0, 0], "edge_v": [0, 4, 0],
                     "material": {"type": "emitter", "radiance": c}}],
    }
    image = lumos.render(quad, spectral=True)
    mean = image.reshape(-1, 3).mean(axis=0)
    se = image.reshape(-1, 3).std(axis=0) / np.sqrt(64 * 64)
    assert np.all(np.abs(mean - c) < 0.005 * max(c) + 5 * se), (mean, se)
