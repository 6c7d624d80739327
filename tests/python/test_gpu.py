"""lumos.render(device="gpu"): the GPU back end from Python (lavapipe on the test machines, which
`make test` installs): the CPU's image where the two compute the same numbers, the same image
statistically elsewhere, refusals as ValueErrors naming what is missing."""

import threading

import numpy as np
import pytest

import lumos


def lambert_floor():
    """A white Lambertian floor under a directional light 60° from its normal: I·cos 60° everywhere."""
    return {
        "film": {"width": 16, "height": 16},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 4},
        "render": {"integrator": "local", "spp": 1},
        "lights": [{"type": "directional", "direction": [0, -0.5, -0.8660254], "intensity": 2}],
        "objects": [{"shape": "quad", "origin": [-4, 0, 4], "edge_u": [8, 0, 0], "edge_v": [0, 0, -8], "material": {"type": "diffuse", "reflectance": 1}}],
    }


def test_local_on_the_gpu_is_the_closed_form_and_the_cpu_image():
    image = lumos.render(lambert_floor(), device="gpu")
    assert isinstance(image, lumos.Image) and image.dtype == np.float32 and image.shape == (16, 16, 3)
    np.testing.assert_allclose(image, 1.0, rtol=1e-5)
    # The phong-grid figure: every pixel within 1e-4 of the CPU's.
    scene = lumos.load("phong-grid", width=48, height=32, spp=2)
    gpu, cpu = lumos.render(scene, device="gpu"), lumos.render(scene, device="cpu")
    assert gpu.max() > 0.1
    np.testing.assert_allclose(gpu, cpu, rtol=1e-4, atol=1e-6)
    assert gpu.stats["samples"] == 48 * 32 * 2


def test_path_on_the_gpu_agrees_with_the_cpu():
    # Means of 6 seeds each: |difference| < 5 standard errors (t with 10 dof: p ≈ 5·10⁻⁴).
    scene = lumos.load("cornell-box", width=24, height=24, spp=16)
    gpu = [lumos.render(scene, seed=s, device="gpu").mean() for s in range(6)]
    cpu = [lumos.render(scene, seed=100 + s).mean() for s in range(6)]
    se = np.sqrt(np.var(gpu, ddof=1) / 6 + np.var(cpu, ddof=1) / 6)
    assert abs(np.mean(gpu) - np.mean(cpu)) < 5 * se, (np.mean(gpu), np.mean(cpu), se)
    assert se < 0.02 * np.mean(cpu)


def test_gpu_aovs_sum_to_the_image():
    out = lumos.render(lumos.load("cornell-box", width=16, height=16, spp=4), aovs=True, device="gpu")
    assert set(out) == {"image", *lumos.AOV_NAMES}
    terms = sum(out[name] for name in ("emission", "ambient", "diffuse", "specular", "indirect"))
    np.testing.assert_allclose(terms, out["image"], rtol=1e-5, atol=1e-6)
    assert out["albedo"].max() > 0.3


def test_gpu_progress_and_cancel():
    seen = []
    lumos.render(lumos.load("phong-grid", width=16, height=70, spp=1), device="gpu", progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (16 * 70, 16 * 70)
    stop = threading.Event()
    stop.set()
    with pytest.raises(lumos.RenderCancelled):
        lumos.render(lumos.load("phong-grid", width=16, height=70, spp=1), device="gpu", cancel=stop)


def test_what_the_gpu_lacks_is_refused_with_its_name():
    with pytest.raises(ValueError, match="the `bdpt` integrator.*device='cpu'"):
        lumos.render(lumos.load("caustic", width=8, height=8, spp=1), device="gpu")
    with pytest.raises(ValueError, match="spectral mode"):
        lumos.render(lambert_floor(), device="gpu", spectral=True)
    with pytest.raises(ValueError, match="region: not with device='gpu'"):
        lumos.render(lambert_floor(), device="gpu", region=(0, 0, 2, 2))
    with pytest.raises(ValueError, match="device: expected 'cpu' or 'gpu'"):
        lumos.render(lambert_floor(), device="tpu")


def test_gpu_partial_films_merge_into_its_whole_render_bit_for_bit():
    """The GPU adds samples to the film in its fixed point, as the CPU does: partial films of a
    split merge into the whole GPU render, image and AOVs, bit for bit; and a film started on
    the CPU merges with one finished on the GPU (the same numbers, within float rounding)."""
    scene = lumos.load("cornell-box", width=16, height=12)
    whole = lumos.render(scene, spp=6, aovs=["albedo"], device="gpu")
    a = lumos.render(scene, spp=6, samples=(0, 2), aovs=["albedo"], device="gpu")
    b = lumos.render(scene, spp=6, samples=(2, 6), aovs=["albedo"], device="gpu")
    assert isinstance(a, lumos.Partial) and a.samples == [(0, 2)] and not a.complete
    merged = a + b
    assert merged.complete
    assert np.array_equal(merged.image.view(np.uint32), whole["image"].view(np.uint32))
    assert np.array_equal(merged.aovs()["albedo"].view(np.uint32), whole["albedo"].view(np.uint32))
    cpu_start = lumos.render(scene, spp=6, samples=(0, 2), aovs=["albedo"], device="cpu")
    mixed = (cpu_start + b).image
    assert np.allclose(mixed, whole["image"], rtol=1e-4, atol=1e-6)
