"""lumos.load reads glTF 2.0 (.gltf with its buffers, .glb) as the CLI does: the same image bit
for bit, with the file's camera and lights."""

import base64
import json
import struct

import numpy as np

import lumos
from conftest import assert_same_bits


def write_gltf(path):
    """A floor quad and a point light of 10 cd above it, seen by the file's camera; the
    buffer is a base64 data URI."""
    positions = [-2, 0, -2, 2, 0, -2, 2, 0, 2, -2, 0, 2]
    indices = [0, 3, 2, 0, 2, 1]
    data = struct.pack("<12f", *positions) + struct.pack("<6I", *indices)
    doc = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10.0}]}},
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [
            {"mesh": 0},
            {"camera": 0, "translation": [0, 1, 6]},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0, 1, 0]},
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.1}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, 0, -2], "max": [2, 0, 2]},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
        "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}],
    }
    path.write_text(json.dumps(doc))
    return path


def test_load_gltf_renders_as_the_cli(tmp_path, cli_render):
    path = write_gltf(tmp_path / "floor.gltf")
    scene = lumos.load(path, width=24, height=16, spp=2)
    lights = scene.get("lights")
    assert len(lights) == 1 and abs(lights[0]["intensity"][0] - 10 / np.pi) < 1e-5, "candela / π"
    image = np.asarray(lumos.render(scene))
    assert image.shape == (16, 24, 3) and image.max() > 0
    assert_same_bits(image, cli_render(path, "--width", "24", "--height", "16", "--spp", "2"))
