"""lumos.load reads Mitsuba 3 XML as the CLI does: the same image bit for bit, the overrides
of load(), and SceneError with the file, line and column of the element at fault."""

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits

XML = """<scene version="3.0.0">
    <default name="spp" value="2"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world"><lookat origin="0, 1, 4" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="16"/><rfilter type="box"/></film>
    </sensor>
    <shape type="obj"><string name="filename" value="meshes/floor.obj"/><bsdf type="diffuse"/></shape>
    <shape type="sphere"><point name="center" x="0" y="0.5" z="0"/><float name="radius" value="0.5"/></shape>
    <emitter type="point"><point name="position" x="2" y="2" z="2"/><rgb name="intensity" value="20"/></emitter>
</scene>
"""


@pytest.fixture
def xml_scene(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "floor.obj").write_text("v -3 0 -3\nv 3 0 -3\nv 3 0 3\nv -3 0 3\nf 1 3 2\nf 1 4 3\n")
    path = tmp_path / "scene.xml"
    path.write_text(XML)
    return path


def test_load_xml_renders_as_the_cli(xml_scene, cli_render):
    scene = lumos.load(xml_scene)
    assert scene.info["width"] == 24 and scene.info["spp"] == 2
    assert scene.get("render.max_depth") == 2, "Mitsuba's max_depth counts the camera segment"
    image = np.asarray(lumos.render(scene))
    assert image.shape == (16, 24, 3) and image.max() > 0
    assert_same_bits(image, cli_render(xml_scene))


def test_load_xml_takes_the_overrides(xml_scene):
    scene = lumos.load(xml_scene, width=12, height=8, spp=1)
    assert np.asarray(lumos.render(scene)).shape == (8, 12, 3)


def test_broken_xml_raises_with_line_and_column(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text(XML.replace('<float name="radius" value="0.5"/>', '<float name="radius" value="half"/>'))
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load(path)
    e = raised.value
    assert (e.file, e.line, e.column) == (str(path), 11, 89), str(e)
    assert "`half` is not a finite number" in str(e)


def test_a_loader_error_points_at_the_xml_element(xml_scene):
    xml_scene.write_text(XML.replace('value="0.5"/></shape>', 'value="-1"/></shape>'))
    with pytest.raises(lumos.SceneError) as raised:
        lumos.load(xml_scene)
    e = raised.value
    assert e.path == "objects[1].radius" and e.line == 11 and e.column == 5, str(e)
