"""A tour of lumos from Python (docs/python.md walks through it; the tests run it).

    python examples/python_tour.py [OUTPUT_DIR]

Loads the Cornell box, renders it, makes its light brighter and warmer without rebuilding the
BVH, renders again, writes EXR and PNG files, and shows how a notebook displays an image.
"""

import os
import sys

import numpy as np

import lumos

out = sys.argv[1] if len(sys.argv) > 1 else "."
os.makedirs(out, exist_ok=True)

# A built-in scene is a dict in the schema of the JSON files: change what you like, then load it.
d = lumos.builtin("cornell-box")
d["film"].update(width=128, height=128)
d["render"]["spp"] = 16
scene = lumos.load_dict(d)
print(scene)

# Render: a float32 numpy array (height, width, 3) of linear radiance.
image = lumos.render(scene)
print(f"rendered {image.shape} in {image.stats['seconds']:.2f} s, mean radiance {image.mean():.4f}")

# Edit parameters: the light's emission, a wall's colour, the camera. The BVH is kept.
scene.materials.light.emission = [30.0, 25.0, 15.0]
scene.materials.red.reflectance = [0.2, 0.3, 0.7]
scene.camera.fov = 45
edited = lumos.render(scene)
print(f"edited: mean radiance {edited.mean():.4f}")

# The per-term images (AOVs): the emission seen directly, and everything else the path tracer
# adds (indirect); they sum to the image.
layers = lumos.render(scene, spp=4, aovs=("emission", "indirect"))
print("AOVs:", ", ".join(f"{k} {v.mean():.4f}" for k, v in layers.items()))

# Write: EXR and PFM keep the floats exactly; PNG is sRGB after `exposure` stops.
lumos.write(os.path.join(out, "cornell.exr"), image)
lumos.write(os.path.join(out, "cornell-edited.png"), edited, exposure=0.5)
assert np.array_equal(lumos.read(os.path.join(out, "cornell.exr")), image)

# In a notebook, an image shows itself (its _repr_png_ is the PNG the writer makes):
#     image                          # the last expression of a cell
#     lumos.show(edited, exposure=1)  # brighter
png = lumos.show(edited, exposure=0.5)._repr_png_()
with open(os.path.join(out, "cornell-edited.png"), "rb") as f:
    assert f.read() == png
print(f"wrote {out}/cornell.exr and {out}/cornell-edited.png")
