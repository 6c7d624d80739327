"""Parameter edits: they change the image as the closed forms say, keep the BVH (counted by
lumos._lumos.bvh_build_count, the core's BVH_BUILD_COUNT), and give exactly the image of the
edited description loaded afresh."""

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits
from lumos import _lumos


class BvhBuilds:
    """BVH builds since it was made (the counter is process-wide; the tests run one at a time)."""

    def __init__(self):
        self.start = _lumos.bvh_build_count()

    @property
    def count(self):
        return _lumos.bvh_build_count() - self.start


def assert_equals_fresh_load(scene):
    """The edited scene renders as its description loaded afresh, bit for bit."""
    assert_same_bits(lumos.render(scene), lumos.render(lumos.load_dict(scene.to_dict())))


def test_doubling_a_directional_light_doubles_the_lit_pixels_without_a_bvh_build(top_view):
    scene = lumos.load_dict(top_view(intensity=1.0))
    before = np.asarray(lumos.render(scene))
    lit = before[..., 0] > 0
    # K_D·I·cos 0 = 0.5 on the floor, which covers the middle half of the view; black around it.
    assert 0.2 < lit.mean() < 0.3
    np.testing.assert_allclose(before[lit], 0.5, rtol=1e-6)
    assert np.all(before[~lit] == 0)
    builds = BvhBuilds()
    scene.set("lights[0].intensity", 2.0)
    after = np.asarray(lumos.render(scene))
    assert builds.count == 0, "no BVH build for a light edit"
    # Radiance is linear in I: every lit pixel doubles exactly (×2 is exact in floating point).
    assert np.array_equal(after, 2 * before)
    assert_equals_fresh_load(scene)


def test_moving_a_point_light_follows_the_inverse_square_law():
    # Point light above the centre of a Lambertian floor (K_D = 0.8), seen straight down: the
    # pixel under it has radiance K_D·I/h²; from h = 1 to h = 2 it falls to a quarter.
    d = {
        "film": {"width": 9, "height": 9},
        "camera": {"type": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "height": 0.009},
        "render": {"integrator": "local", "spp": 1},
        "materials": {"floor": {"type": "diffuse", "reflectance": 0.8}},
        "lights": [{"type": "point", "position": [0, 1, 0], "intensity": 3}],
        "objects": [{"shape": "quad", "origin": [-1, 0, 1], "edge_u": [2, 0, 0], "edge_v": [0, 0, -2], "material": "floor"}],
    }
    scene = lumos.load_dict(d)
    near = lumos.render(scene)[4, 4, 0]
    np.testing.assert_allclose(near, 0.8 * 3 / 1**2, rtol=1e-4)
    builds = BvhBuilds()
    scene.lights[0].position = [0, 2, 0]
    far = lumos.render(scene)[4, 4, 0]
    np.testing.assert_allclose(far, 0.8 * 3 / 2**2, rtol=1e-4)
    assert builds.count == 0
    assert_equals_fresh_load(scene)


@pytest.mark.parametrize(
    "name, path, value",
    [
        ("cornell-box", "materials.red.reflectance", [0.2, 0.6, 0.3]),
        ("cornell-box", "materials.light.emission", [30, 20, 10]),
        ("phong-grid", "materials", None),  # every shininess doubled, below
        ("spotlight", "lights[1].cutoff", 25),
        ("point-light", "lights[0].position", [1.5, 2.5, 0.5]),
        ("area-light", "lights", None),  # the area light's radiance, below
        ("whitted", "camera.fov", 30),
        ("whitted", "camera.position", [0.5, 2.2, 7]),
        ("color-bleeding", "background", [0.1, 0.2, 0.3]),
        ("refraction", "film", {"width": 20, "height": 30}),
    ],
)
def test_shading_edits_keep_the_bvh_and_equal_a_fresh_load(name, path, value):
    scene = lumos.load(name, width=24, height=18, spp=2)
    original = lumos.render(scene)
    if path == "materials":
        value = scene.get("materials")
        for m in value.values():
            if "shininess" in m:
                m["shininess"] *= 2
    elif path == "lights":
        value = scene.get("lights")
        area = next(light for light in value if light["type"] == "area")
        area["radiance"] = 2 * np.asarray(area["radiance"], dtype=float)
    builds = BvhBuilds()
    scene.set(path, value)
    assert builds.count == 0, f"{name}: editing {path} keeps the BVH"
    edited = lumos.render(scene)
    assert not np.array_equal(edited, original), "the edit changed the image"
    assert_equals_fresh_load(scene)


def test_geometry_edits_build_the_bvh_again():
    scene = lumos.load("cornell-box", width=16, height=16, spp=1)
    builds = BvhBuilds()
    scene.objects[0].origin = [-1.0, -0.9, 1.0]
    assert builds.count == 1
    assert_equals_fresh_load(scene)
    # Moving it back needs another build: the BVH of the first geometry is gone.
    builds = BvhBuilds()
    scene.set("objects[0].origin", [-1.0, -1.0, 1.0])
    assert builds.count == 1
    # Renaming an object or changing its material is not geometry.
    builds = BvhBuilds()
    scene.set({"objects[0].name": "the floor", "objects[0].material": "red"})
    assert builds.count == 0
    assert_equals_fresh_load(scene)


def test_a_failed_edit_changes_nothing():
    scene = lumos.load("point-light", width=16, height=12, spp=1)
    before = lumos.render(scene)
    description = scene.to_dict()
    with pytest.raises(lumos.SceneError) as raised:
        scene.set({"lights[0].intensity": 20, "materials.blue.reflectance": [0.2, -0.3, 0.4]})
    assert str(raised.value) == "<built-in point-light>: materials.blue.reflectance: expected a number >= 0, found -0.3"
    assert scene.to_dict() == description
    assert_same_bits(lumos.render(scene), before)
    with pytest.raises(KeyError, match=r"lights\[3\]: no such item \(the list has 1\)"):
        scene.set("lights[3].intensity", 1)
    with pytest.raises(lumos.SceneError, match="unknown field `intensty`"):
        scene.lights[0].intensty = 3
    with pytest.raises(ZeroDivisionError):
        with scene.edit() as d:
            d["lights"][0]["intensity"] = 99
            1 / 0
    assert scene.to_dict() == description
    scene.set("lights[0].intensity", 22)
    assert scene.get("lights[0].intensity") == 22


def test_the_ways_to_edit_read_naturally():
    scene = lumos.load_dict(lumos.builtin("cornell-box"))
    builds = BvhBuilds()
    # Attribute and item access, through the description.
    assert scene.camera.fov == 39.3077 and scene.film.width == 256
    assert scene.materials.red.reflectance == [0.570068, 0.043014, 0.044371]
    scene.camera.fov = 35
    scene.materials["white"].reflectance[1] = 0.5
    assert scene.get("materials.white.reflectance[1]") == 0.5
    assert scene.get('materials["white"].reflectance') == scene.materials.white.reflectance
    # Many changes, one rebuild.
    with scene.edit() as d:
        d["film"]["width"] = d["film"]["height"] = 32
        d["render"]["spp"] = 1
    assert scene.info["width"] == 32
    scene.set({"camera.up": [0, 1, 0.1], "render.seed": 4})
    assert scene.get("render.seed") == 4
    # Lists: append and delete.
    scene.lights.append({"type": "point", "position": [0, 0.9, 0], "intensity": 0.5})
    assert len(scene.lights) == 1 and scene.info["lights"] == 2
    del scene.lights[0]
    assert len(scene.lights) == 0
    assert builds.count == 0
    assert_equals_fresh_load(scene)
    # What reads return is a copy; writes go through set.
    position = scene.get("camera.position")
    position[0] = 100
    assert scene.camera.position[0] == 0.0
    with pytest.raises(TypeError, match="render with lumos.render"):
        scene.render()
    assert "materials" in dir(scene) and "reflectance" in dir(scene.materials.red)
    assert [m for m in scene.materials] == ["white", "green", "red", "light"]


def test_edits_do_not_touch_the_callers_dict():
    d = lumos.builtin("point-light")
    scene = lumos.load_dict(d)
    scene.lights[0].intensity = 1
    d["lights"][0]["intensity"] = 1000
    assert scene.lights[0].intensity == 1
    assert lumos.builtin("point-light")["lights"][0]["intensity"] == 11


def test_a_scene_pickles_as_its_description():
    import pickle

    scene = lumos.load("point-light", width=16, height=12, spp=1)
    scene.lights[0].intensity = 5
    again = pickle.loads(pickle.dumps(scene))
    assert again.to_dict() == scene.to_dict() and again is not scene
    assert_same_bits(lumos.render(again), lumos.render(scene))
    again.lights[0].intensity = 6
    assert scene.lights[0].intensity == 5, "independent"
