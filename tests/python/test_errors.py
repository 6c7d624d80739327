"""Every class of the broken-scene table (tests/scenes/broken.json, shared with the CLI tests)
raises lumos.SceneError naming the JSON path: from a file with the CLI's message, line and
column; from a dict as `<dict>: path: message`."""

import json
import math
import re

import numpy as np
import pytest

import lumos
from conftest import ROOT, assert_same_bits, good_scene

GOOD = (ROOT / "tests" / "scenes" / "good.json").read_text()
CASES = json.loads((ROOT / "tests" / "scenes" / "broken.json").read_text())["cases"]
IDS = [c["case"] for c in CASES]


def broken_text(case):
    assert case["from"] in GOOD, case["case"]
    return GOOD.replace(case["from"], case["to"], 1)


def test_the_table_is_complete():
    assert len(CASES) >= 20
    assert lumos.render(lumos.load_dict(good_scene())).shape == (6, 8, 3), "the unbroken scene renders"


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_a_broken_file_raises_the_cli_message(case, tmp_path, cli):
    (tmp_path / "bad.json").write_text(broken_text(case))
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load(tmp_path / "bad.json")
    e = raised.value
    for expected in case["expected"]:
        assert expected in str(e), f"{expected!r} in {str(e)!r}"
    assert e.path == case["path"]
    assert e.file == str(tmp_path / "bad.json")
    lines = [int(m.group(1)) for x in case["expected"] for m in [re.match(r"bad\.json:(\d+):", x)] if m]
    if lines:
        assert e.line == lines[0] and e.column >= 1
        assert str(e).startswith(f"{tmp_path / 'bad.json'}:{e.line}:{e.column}: ")
    # Word for word what the CLI prints (run from the same directory, with the same file name).
    r = cli("check", "bad.json", cwd=tmp_path, check=False)
    assert r.returncode == 2
    assert r.stderr.strip() == "error: " + str(e).replace(str(tmp_path) + "/", "")


@pytest.mark.parametrize("case", [c for c in CASES if c.get("dict", {}) is not None], ids=[c["case"] for c in CASES if c.get("dict", {}) is not None])
def test_a_broken_dict_raises_naming_the_json_path(case, tmp_path):
    # Python's json reads NaN and 1e999 (as nan and inf), which a dict can hold.
    d = json.loads(broken_text(case))
    spec = case.get("dict") or {"path": case["path"], "expected": [x for x in case["expected"] if not x.startswith("bad.json")]}
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load_dict(d, base_dir=tmp_path)
    e = raised.value
    assert str(e).startswith("<dict>: ")
    for expected in spec["expected"]:
        assert expected in str(e), f"{expected!r} in {str(e)!r}"
    assert e.path == spec["path"]
    assert e.file == "<dict>" and e.line is None and e.column is None
    assert str(e) == "<dict>: " + (f"{e.path}: " if e.path else "") + e.message
    assert isinstance(e, ValueError)


@pytest.mark.parametrize(
    "edit, path, message",
    [
        (lambda d: d["lights"][0].update(intensity=math.inf), "lights[0].intensity", "expected a finite number, found inf"),
        (lambda d: d["materials"].update({3: {"type": "diffuse"}}), "materials", "expected string keys, found the int key 3"),
        (lambda d: d["objects"][0].update(center={0, 1}), "objects[0].center", "expected a JSON value (dict, list, str, number, bool or None), found set"),
        (lambda d: d["objects"][0].update(radius=10**400), "objects[0].radius", "expected a number, found an integer out of range"),
        (lambda d: d["camera"].update(fov="wide"), "camera.fov", "invalid type: string \"wide\", expected a number"),
    ],
)
def test_values_a_dict_holds_but_json_does_not_are_refused_with_their_path(edit, path, message):
    d = good_scene()
    edit(d)
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load_dict(d)
    assert raised.value.path == path and message in raised.value.message, str(raised.value)


def test_a_dict_that_contains_itself_is_refused():
    d = good_scene()
    d["objects"].append(d["objects"])
    with pytest.raises(lumos.SceneError, match="nested more than 128 levels deep"):
        lumos.load_dict(d)


def test_numpy_values_are_json_values():
    d = good_scene()
    plain = lumos.render(lumos.load_dict(d))
    d["materials"]["red"]["kd"] = np.array([0.6, 0.1, 0.1])
    d["lights"][0]["position"] = np.array([2, 4, 2], dtype=np.int32)
    d["lights"][0]["intensity"] = np.float64(10)
    d["render"]["spp"] = np.int64(1)
    assert_same_bits(lumos.render(lumos.load_dict(d)), plain)


def test_load_refuses_what_is_not_a_scene(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.json: no such scene file"):
        lumos.load(tmp_path / "nowhere.json")
    with pytest.raises(TypeError, match="unexpected keyword argument 'sp'"):
        lumos.load("cornell-box", sp=4)
    with pytest.raises(TypeError):
        lumos.load_dict([1, 2])
    with pytest.raises(ValueError, match="no built-in scene 'cornel-box'; the built-ins are cornell-box, "):
        lumos.builtin("cornel-box")
    (tmp_path / "latin1.json").write_bytes('{"film": "\xe9"}'.encode("latin-1"))
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load(tmp_path / "latin1.json")
    assert raised.value.path == "" and "cannot read the scene file: it is not UTF-8 text" in str(raised.value)


def test_an_invalid_override_names_its_path_without_a_misleading_position(tmp_path):
    (tmp_path / "s.json").write_text(GOOD)
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load(tmp_path / "s.json", spp=0)
    e = raised.value
    assert e.path == "render.spp" and e.line is None and "expected samples per pixel in 1..=" in e.message


def test_a_film_larger_than_the_memory_is_refused_naming_both_figures():
    scene = good_scene()
    scene["film"] = {"width": 65536, "height": 65536}
    with pytest.raises(lumos.SceneError) as e:
        lumos.load_dict(scene)
    assert e.value.path == "film.width"
    assert re.search(r"a 65536×65536 film needs \d+ GiB for its image buffers; .* available", str(e.value)), str(e.value)


def test_set_max_memory_limits_loads_and_renders():
    scene = lumos.load_dict(lumos.builtin("point-light"))
    try:
        # 1000×1000 fits the machine; under an 8 MiB limit it is refused, with the limit named.
        lumos.set_max_memory(8 << 20)
        big = lumos.builtin("point-light")
        big["film"] = {"width": 1000, "height": 1000}
        with pytest.raises(lumos.SceneError, match=r"the memory limit \(--max-memory\) is 8\.0 MiB"):
            lumos.load_dict(big)
        # A render with the per-term layers needs more than the image alone: refused at render.
        lumos.set_max_memory(12 << 20)
        scene.set("film", {"width": 300, "height": 300})
        lumos.render(scene, spp=1)
        with pytest.raises(lumos.SceneError, match="per-term layers"):
            lumos.render(scene, spp=1, aovs=["diffuse"])
        with pytest.raises(ValueError):
            lumos.set_max_memory(0)
    finally:
        lumos.set_max_memory(None)
    lumos.render(scene, spp=1, aovs=["diffuse"])


def test_an_internal_error_is_an_exception_with_one_line():
    with pytest.raises(lumos.InternalError) as e:
        lumos._lumos._test_panic()
    assert isinstance(e.value, RuntimeError)
    assert re.fullmatch(r"internal error: a test panic at .*\.rs:\d+ \(please report\)", str(e.value)), str(e.value)
