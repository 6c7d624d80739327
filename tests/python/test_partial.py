"""Partial films from Python: lumos.render(..., samples=(a, b)) and lumos.Partial merge into the
whole render bit for bit, mix with the CLI's `--samples` files, pickle, and refuse mismatches."""

import pickle

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits


def small(**changes):
    scene = lumos.builtin("cornell-box")
    scene["film"].update(width=40, height=30)
    scene.update(changes)
    return lumos.load_dict(scene)


def test_ranges_merge_into_the_whole_render_bit_for_bit():
    scene = small()
    whole = lumos.render(scene, spp=8, aovs=["albedo"], threads=2)
    for k in (1, 5):
        a = lumos.render(scene, spp=8, samples=(0, k), aovs=["albedo"], threads=1)
        b = lumos.render(scene, spp=8, samples=(k, 8), aovs=["albedo"], threads=2)
        assert isinstance(a, lumos.Partial) and a.samples == [(0, k)] and a.spp == 8 and not a.complete
        merged = b + a
        assert merged.complete and merged.count == 8
        assert_same_bits(merged.image, whole["image"])
        assert_same_bits(merged.aovs()["albedo"], whole["albedo"])
        assert lumos.merge([a, b]) == merged
        # `+` leaves its operands; `+=` adds in place.
        assert a.samples == [(0, k)]
        a += b
        assert a == merged


def test_python_and_cli_parts_merge(cli, tmp_path):
    """A JSON scene's render id is the same from the CLI and from Python: their parts merge."""
    d = lumos.builtin("cornell-box")
    d["film"].update(width=32, height=24)
    path = tmp_path / "scene.json"
    path.write_text(__import__("json").dumps(d, indent=2))
    cli("render", path, "--spp", "6", "--samples", "0..2", "-o", tmp_path / "cli-part.exr", "--quiet", cwd=tmp_path)
    cli("render", path, "--spp", "6", "-o", tmp_path / "full.pfm", "--quiet", cwd=tmp_path)
    mine = lumos.render(lumos.load(path), spp=6, samples=(2, 6))
    merged = lumos.Partial.load(tmp_path / "cli-part.exr") + mine
    assert_same_bits(merged.image, lumos.read(tmp_path / "full.pfm"))
    mine.save(tmp_path / "py-part.exr")
    cli("merge", tmp_path / "m.pfm", tmp_path / "cli-part.exr", tmp_path / "py-part.exr", "--quiet", cwd=tmp_path)
    assert_same_bits(lumos.read(tmp_path / "m.pfm"), lumos.read(tmp_path / "full.pfm"))


def test_partials_pickle_and_round_trip_exactly():
    part = lumos.render(small(), spp=4, samples=(1, 3))
    back = pickle.loads(pickle.dumps(part))
    assert back == part and back.samples == [(1, 3)] and back.scene == "dict"
    assert lumos.render(lumos.load_dict(lumos.builtin("cornell-box")), spp=1, samples=(0, 1)).scene == "dict"
    assert lumos.render(lumos.load("cornell-box"), spp=1, samples=(0, 1)).scene == "cornell-box"
    assert lumos.Partial.from_bytes(part.to_bytes()) == part
    assert "samples 1..3 of 4 spp" in repr(part)


def test_mismatches_are_refused(tmp_path):
    scene = small()
    a = lumos.render(scene, spp=4, samples=(0, 2))
    with pytest.raises(ValueError, match="both films hold samples 1..2"):
        a + lumos.render(scene, spp=4, samples=(1, 4))
    with pytest.raises(ValueError, match="another render"):
        a + lumos.render(scene, spp=4, seed=3, samples=(2, 4))
    with pytest.raises(ValueError, match="another render"):
        a + lumos.render(small(background=[0.2, 0.2, 0.2]), spp=4, samples=(2, 4))
    with pytest.raises(ValueError, match="samples"):
        lumos.render(scene, spp=4, samples=(3, 3))
    with pytest.raises(ValueError, match="no partial film"):
        lumos.merge([])
    lumos.write(tmp_path / "plain.exr", np.zeros((2, 2, 3), np.float32))
    with pytest.raises(OSError, match="plain.exr: not a lumos partial film"):
        lumos.Partial.load(tmp_path / "plain.exr")
    with pytest.raises(OSError, match="<bytes>.exr"):
        lumos.Partial.from_bytes(b"junk")


def test_tiles_merge_into_the_whole_image():
    d = lumos.builtin("cornell-box")
    d["film"].update(width=30, height=20, filter="lanczos")
    scene = lumos.load_dict(d)
    whole = lumos.render(scene, spp=4)
    left = lumos.render(scene, spp=4, region=(0, 0, 12, 20))
    right = lumos.render(scene, spp=4, region=(12, 0, 30, 20), samples=(0, 1)) + lumos.render(scene, spp=4, region=(12, 0, 30, 20), samples=(1, 4))
    assert left.region == (0, 0, 12, 20) and not left.complete and "tile 0,0,12,20" in repr(left)
    assert left.image.shape == (20, 12, 3), "the tile's pixels (a filter's samples land in their own pixel)"
    merged = left + right
    assert merged.complete
    assert_same_bits(merged.image, whole)
    with pytest.raises(ValueError, match="same samples"):
        left + lumos.render(scene, spp=4, region=(12, 0, 30, 20), samples=(0, 2))
    with pytest.raises(ValueError, match="region"):
        lumos.render(scene, spp=4, region=(0, 0, 31, 20))
    with pytest.raises(ValueError, match="bdpt"):
        lumos.render(scene, spp=4, region=(0, 0, 10, 10), integrator="bdpt")
