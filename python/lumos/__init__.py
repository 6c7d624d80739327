"""lumos from Python: scenes as dicts, renders as numpy arrays, images in Jupyter.

::

    import lumos

    scene = lumos.load_dict(lumos.builtin("cornell-box"))   # or lumos.load("scene.json")
    scene.lights[0].intensity = 5.0                          # an edit: no BVH rebuild
    image = lumos.render(scene, spp=64)                      # float32 (H, W, 3), linear
    lumos.write("cornell.exr", image)
    image                                                    # shows itself in Jupyter

A scene's description is the JSON schema of the scene files (docs/scene-format.md) as dicts and lists;
the renders are the CLI's, bit for bit. See docs/python.md for a tour.
"""

from ._lumos import InternalError, Profile, RenderCancelled, SceneError, __version__, set_max_memory
from ._image import TONE_MAPPINGS, Image, read, show, tonemap, write
from ._denoise import denoise
from ._partial import Partial, merge
from ._render import AOV_NAMES, render
from ._scene import Scene, builtin, builtins, load, load_dict

# The public classes present themselves as lumos.X (reprs, pickling, help()).
Image.__module__ = Scene.__module__ = Partial.__module__ = "lumos"

__all__ = [
    "AOV_NAMES",
    "Image",
    "InternalError",
    "Partial",
    "Profile",
    "RenderCancelled",
    "Scene",
    "SceneError",
    "TONE_MAPPINGS",
    "builtin",
    "builtins",
    "denoise",
    "load",
    "load_dict",
    "merge",
    "read",
    "render",
    "set_max_memory",
    "show",
    "tonemap",
    "write",
]
