"""Shared fixtures: the repository, the CLI binary (renders are compared with its output bit for
bit) and small scenes."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import lumos

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli_path():
    given = os.environ.get("LUMOS_CLI")
    candidates = [pathlib.Path(given)] if given else [ROOT / "target" / "debug" / "lumos", ROOT / "target" / "release" / "lumos"]
    built = [c for c in candidates if c.is_file()]
    if not built:
        pytest.fail("the lumos CLI is not built: run `cargo build -p lumos-cli` (make test does) or set LUMOS_CLI")
    return str(max(built, key=lambda c: c.stat().st_mtime))


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI: cli(*args, cwd=dir) → CompletedProcess (asserts success unless check=False)."""
    path = _cli_path()

    def run(*args, cwd, check=True):
        r = subprocess.run([path, *map(str, args)], cwd=cwd, capture_output=True, text=True)
        if check:
            assert r.returncode == 0, r.stderr
        return r

    run.path = path
    return run


@pytest.fixture
def cli_render(cli, tmp_path):
    """Renders with the CLI to a PFM and reads it back: cli_render(scene, *flags) → float32 (H, W, 3).
    `scene` is a built-in's name or a dict (written to a file first)."""
    counter = iter(range(1_000_000))

    def run(scene, *flags):
        n = next(counter)
        if isinstance(scene, dict):
            path = tmp_path / f"cli-scene-{n}.json"
            path.write_text(json.dumps(scene))
            scene = path
        out = tmp_path / f"cli-{n}.pfm"
        cli("render", scene, *flags, "-o", out, "--quiet", cwd=tmp_path)
        return np.asarray(lumos.read(out))

    return run


def bits(a):
    """The float32 bit patterns of an image, for exact comparison (NaN-safe, -0 != +0)."""
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def assert_same_bits(a, b):
    assert a.shape == b.shape, (a.shape, b.shape)
    different = np.count_nonzero(bits(a) != bits(b))
    assert different == 0, f"{different} of {a.size} values differ"


def good_scene():
    """The valid scene of the broken-scene table (tests/scenes/good.json), as a dict."""
    return json.loads((ROOT / "tests" / "scenes" / "good.json").read_text())


@pytest.fixture
def top_view():
    """An orthographic view straight down on a Lambertian floor (reflectance 0.5, a 1×1 quad
    inside a 2×2 view, so the border is background) under a directional light shining straight
    down with intensity `intensity`: the floor's radiance is K_D·I·cos 0 = 0.5·I (docs/scene-format.md)."""

    def make(intensity=1.0, size=16):
        return {
            "film": {"width": size, "height": size},
            "camera": {"type": "orthographic", "position": [0, 5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 2},
            "render": {"integrator": "local", "spp": 1},
            "materials": {"floor": {"type": "diffuse", "reflectance": 0.5}},
            "lights": [{"type": "directional", "direction": [0, -1, 0], "intensity": intensity}],
            "objects": [{"shape": "quad", "origin": [-0.5, 0, 0.5], "edge_u": [1, 0, 0], "edge_v": [0, 0, -1], "material": "floor"}],
        }

    return make
