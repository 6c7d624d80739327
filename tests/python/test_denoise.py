"""Denoising with Intel Open Image Denoise (pyoidn): on the Cornell box at 16 spp the denoised
image is at least 3× closer to the converged reference (RMSE) than the noisy one (issue #19's
target), and a missing pyoidn gives an error that says how to install it."""

import pathlib
import sys

import numpy as np
import pytest

import lumos

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rmse(a, b):
    return float(np.sqrt(np.mean((np.asarray(a, np.float64) - b) ** 2)))


def away_from_the_lamp(reference):
    """The pixels more than 3 px from any whose reference exceeds 1 (issue #20's mask for the
    Cornell box's figures): on and around the lamp's edge the error is the antialiasing of the
    lamp seen directly, not path-tracing noise, and a denoiser is not there to blur it."""
    bright = reference.max(axis=2) > 1
    near = bright.copy()
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            near |= np.roll(np.roll(bright, dy, 0), dx, 1)
    return ~near


def test_denoising_the_cornell_box_at_16_spp_cuts_its_error_by_three():
    # Mitsuba 3's converged render of the same scene, as the path tests compare against.
    reference = np.asarray(lumos.read(ROOT / "tests" / "data" / "cornell-box-mitsuba.pfm"), np.float64)
    scene = lumos.load(ROOT / "tests" / "data" / "cornell-box.json")
    out = lumos.render(scene, spp=16, integrator="path", max_depth=7, aovs=["albedo", "normal", "emission"])
    denoised = lumos.denoise(out)
    m = away_from_the_lamp(reference)
    noisy, clean = rmse(out["image"][m], reference[m]), rmse(denoised[m], reference[m])
    assert clean <= noisy / 3, f"denoised RMSE {clean:.5f} against noisy {noisy:.5f} (away from the lamp)"
    # The whole image improves too: the lamp, seen directly, is kept out of the denoiser.
    assert rmse(denoised, reference) < rmse(out["image"], reference)
    # With the image alone the denoiser works too (and blurs more).
    alone = lumos.denoise(out["image"])
    assert alone.shape == out["image"].shape and alone.dtype == np.float32


def test_bad_inputs_are_refused_with_their_name():
    image = np.zeros((4, 6, 3), np.float32)
    with pytest.raises(ValueError, match="albedo: expected the image's shape"):
        lumos.denoise(image, albedo=np.zeros((4, 5, 3)))
    with pytest.raises(ValueError, match="normal: Open Image Denoise takes a normal image only with an albedo"):
        lumos.denoise(image, normal=image)
    with pytest.raises(ValueError, match="image: expected finite values"):
        lumos.denoise(np.full((4, 6, 3), np.nan))
    with pytest.raises(ValueError, match="quality"):
        lumos.denoise(image, quality="best")


def test_a_missing_pyoidn_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyoidn", None)  # `import pyoidn` now raises ImportError
    with pytest.raises(ImportError, match=r'pip install "lumos\[denoise\]"'):
        lumos.denoise(np.zeros((4, 6, 3), np.float32))


def _oidn_library():
    import pyoidn

    folder = pathlib.Path(pyoidn.__file__).parent / "oidn" / "lib"
    return str(next(folder.glob("libOpenImageDenoise.so*")))


def test_the_cli_denoises_as_python_does(cli, tmp_path):
    import os
    import subprocess

    reference = np.asarray(lumos.read(ROOT / "tests" / "data" / "cornell-box-mitsuba.pfm"), np.float64)
    scene = ROOT / "tests" / "data" / "cornell-box.json"
    args = [cli.path, "render", str(scene), "--integrator", "path", "--spp", "16", "--max-depth", "7", "--quiet"]
    env = dict(os.environ, LUMOS_OIDN_LIBRARY=_oidn_library())
    subprocess.run(args + ["--denoise", "-o", str(tmp_path / "clean.pfm")], env=env, check=True)
    subprocess.run(args + ["-o", str(tmp_path / "noisy.pfm")], check=True)
    m = away_from_the_lamp(reference)
    clean = np.asarray(lumos.read(tmp_path / "clean.pfm"), np.float64)
    noisy = np.asarray(lumos.read(tmp_path / "noisy.pfm"), np.float64)
    assert rmse(clean[m], reference[m]) <= rmse(noisy[m], reference[m]) / 3
    # The same denoiser on the same inputs as lumos.denoise (the render is the CLI's, bit for bit).
    out = lumos.render(lumos.load(scene), spp=16, integrator="path", max_depth=7, aovs=["albedo", "normal", "emission"])
    assert np.abs(clean - lumos.denoise(out)).max() < 1e-3


def test_the_cli_says_how_to_get_the_denoiser(cli, tmp_path):
    import ctypes.util
    import os
    import subprocess

    args = [cli.path, "render", "cornell-box", "--spp", "1", "--denoise", "-o", str(tmp_path / "x.png")]
    r = subprocess.run(args, env=dict(os.environ, LUMOS_OIDN_LIBRARY=str(tmp_path / "missing.so")), capture_output=True, text=True)
    assert r.returncode == 1 and "LUMOS_OIDN_LIBRARY" in r.stderr and "cannot load" in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists(), "refused before rendering: no output"
    if ctypes.util.find_library("OpenImageDenoise") is None:
        # No system library, and a PATH whose python3 has no pyoidn.
        env = {k: v for k, v in os.environ.items() if k != "LUMOS_OIDN_LIBRARY"} | {"PATH": str(tmp_path)}
        r = subprocess.run(args, env=env, capture_output=True, text=True)
        assert r.returncode == 1 and "pip install pyoidn" in r.stderr, r.stderr


def test_the_cli_denoises_a_gpu_render(cli, tmp_path):
    """`--device gpu --denoise`: the GPU renders the image and its features, the CPU denoises
    them; the result is at least 3× closer to Mitsuba's reference than the noisy GPU image."""
    import os
    import subprocess

    reference = np.asarray(lumos.read(ROOT / "tests" / "data" / "cornell-box-mitsuba.pfm"), np.float64)
    scene = ROOT / "tests" / "data" / "cornell-box.json"
    args = [cli.path, "render", str(scene), "--integrator", "path", "--spp", "16", "--max-depth", "7", "--device", "gpu", "--quiet"]
    env = dict(os.environ, LUMOS_OIDN_LIBRARY=_oidn_library(), XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", str(tmp_path)))
    subprocess.run(args + ["--denoise", "-o", str(tmp_path / "clean.pfm")], env=env, check=True)
    subprocess.run(args + ["-o", str(tmp_path / "noisy.pfm")], env=env, check=True)
    m = away_from_the_lamp(reference)
    clean = np.asarray(lumos.read(tmp_path / "clean.pfm"), np.float64)
    noisy = np.asarray(lumos.read(tmp_path / "noisy.pfm"), np.float64)
    assert rmse(clean[m], reference[m]) <= rmse(noisy[m], reference[m]) / 3
