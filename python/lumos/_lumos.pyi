"""The native part of the lumos package; use it through `lumos` (python/lumos/)."""

import os
from typing import Any, Callable, Optional, Union

import numpy as np

__version__: str

_Path = Union[str, "os.PathLike[str]"]

class SceneError(ValueError):
    """A scene that cannot be loaded or edited. str(e) is the message the CLI prints, e.g.
    `scene.json:14:27: objects[3].radius: expected a number > 0, found -1`, or for a dict
    `<dict>: objects[3].radius: ...`. Attributes: `path` (the JSON path, '' for the whole
    scene), `file` (the file or label, or None), `line` and `column` (1-based, or None),
    `message` (what was expected and found).
    """

    path: str
    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    message: str

class RenderCancelled(RuntimeError):
    """A render stopped because its `cancel` event was set."""

class InternalError(RuntimeError):
    """A bug in lumos: the native code panicked. str(e) is `internal error: <what> at <file:line>
    (please report)`; the scene or call that caused it is worth reporting."""

def set_max_memory(limit: Optional[int]) -> None:
    """Sets the memory limit in bytes (None: the memory available), as the CLI's --max-memory:
    scenes and renders that need more are refused with `lumos.SceneError`."""

class NativeScene:
    """A built scene and the description it was built from."""

    def __init__(self, desc: Any, label: str, base_dir: _Path, source: Optional[str] = None, unlocated: list[str] = ..., imported: Optional[ImportedScene] = None) -> None: ...
    def update(self, desc: Any) -> bool:
        """Replaces the description with an edited one and rebuilds what it changed: the BVH only
        when the geometry changed. Returns True when the BVH was kept. On an error the scene is
        unchanged.
        """
    def describe(self) -> str:
        """The JSON text of `lumos check --json` for this scene (lumos_scene::report::describe)."""
    def info(self) -> dict[str, Any]:
        """Facts about the built scene: film size, render settings, counts."""

def render_scene(
    scene: NativeScene,
    spp: Optional[int] = None,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    threads: Optional[int] = None,
    aovs: list[str] = ...,
    progress: Optional[Callable[[int, int], Any]] = None,
    cancel: Any = None,
    spectral: Optional[bool] = None,
    samples: Optional[tuple[int, int]] = None,
    region: Optional[tuple[int, int, int, int]] = None,
    sampler: Optional[str] = None,
    device: Optional[str] = None,
) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, Any], Optional[NativePartial]]:
    """Renders `scene` with its settings, `spp`, `integrator`, `seed` and `max_depth` replacing
    the scene's as the CLI's flags do, on `threads` threads (None: all cores). Returns
    (image, {aov: image}, stats, partial). `progress(done, total)` is called with pixel-sample
    counts; `cancel` is an object with `is_set()` (a threading.Event) that stops the render;
    `spectral` replaces the scene's `render.spectral`. `samples` = (start, end) renders only
    those sample indices of every pixel, `region` = (x0, y0, x1, y1) only those pixels (a
    tile); with either, `partial` is their partial film (else None). `sampler` ('sobol',
    'stratified' or 'independent') replaces the scene's `render.sampler`. `device`: 'cpu' (the
    default) or 'gpu' (lumos_gpu: the first adapter wgpu finds, or `$LUMOS_GPU_ADAPTER`'s), which
    renders whole images only (no `region` or `threads`; `samples` makes a partial film as on
    the CPU) and refuses, with a ValueError naming it, what it does not render yet.
    """

class NativePartial:
    """A partial film: the fixed-point sums of some sample indices of one render."""

    @staticmethod
    def from_bytes(data: bytes) -> NativePartial:
        """The partial film in `data`, the bytes of its OpenEXR file."""
    @staticmethod
    def load(path: _Path) -> NativePartial:
        """The partial film in the OpenEXR file `path`."""
    def to_bytes(self) -> bytes:
        """The bytes of its OpenEXR file."""
    def save(self, path: _Path) -> None:
        """Writes it to the OpenEXR file `path`, atomically."""
    def merge(self, other: NativePartial) -> None:
        """Adds the samples of `other`, a partial film of the same render holding other indices of
        the same pixels, or the same indices of a tile beside this one's; ValueError otherwise
        (and this one is unchanged).
        """
    def layer(self, layer: str) -> np.ndarray:
        """The developed layer `layer` ("image" or an AOV name) as a float32 (H, W, 3) array over
        the film's window (the image for a film of the whole image).
        """
    def info(self) -> dict[str, Any]:
        """Facts: width, height (the image's), region and window ((x0, y0, x1, y1): the pixels
        whose samples it holds, and those its layers cover), spp, samples (list of (start, end)),
        count, scene, render, layers, variance.
        """
    def copy(self) -> NativePartial:
        """A copy."""
    def equals(self, other: NativePartial) -> bool:
        """Whether both hold the same film bit for bit."""

class ImportedScene:
    """A scene file of a foreign format as the importer read it: its lumos JSON, the source
    position of its parts, and what it read of the file (a glTF file's meshes), which
    `NativeScene` builds from without reading the file again.
    """

    def scene_json(self) -> str:
        """The scene as lumos JSON text."""

def import_scene(path: _Path) -> Optional[ImportedScene]:
    """Reads a scene file of a foreign format (by extension: `.xml` is Mitsuba 3, `.gltf`/`.glb`);
    None for `.json` and other extensions. Errors raise `lumos.SceneError` with the file, line
    and column.
    """

def check_json(text: str, label: str) -> None:
    """Validates JSON text as a scene (syntax and schema) with errors located in it and labelled
    `label`; raises `lumos.SceneError`.
    """

def parse_float(s: str) -> float:
    """The float serde_json (and so the CLI) reads from the JSON number text `s` (a `parse_float`
    for `json.loads`).
    """

def parse_int(s: str) -> Union[int, float]:
    """The number serde_json reads from the JSON integer text `s` (a `parse_int` for `json.loads`):
    an int when it fits 64 bits, otherwise a float, and `-0` as the float -0.0.
    """

def read_image(path: _Path) -> np.ndarray:
    """Reads an image file (.exr, .pfm, .hdr, .png; PNG decoded from sRGB to linear) as a float32
    array of shape (H, W, 3), top row first.
    """

def write_image(path: _Path, image: np.ndarray, exposure: float, tonemap: str = "clamp") -> None:
    """Writes a C-contiguous float32 (H, W, 3) array atomically, the format by the extension;
    `exposure` (stops) and the display transform `tonemap` apply to PNG only.
    """

def png_bytes(image: np.ndarray, exposure: float, tonemap: str = "clamp") -> bytes:
    """The bytes of the PNG file `write_image` would write for the array."""

def srgb8(image: np.ndarray, exposure: float, tonemap: str = "clamp") -> np.ndarray:
    """The 8-bit sRGB values the PNG writer stores for the array, as a uint8 (H, W, 3) array."""

def builtin_names() -> list[str]:
    """The names of the built-in scenes, in the order `lumos scenes` lists them."""

def builtin_text(name: str) -> Optional[str]:
    """The JSON text of built-in scene `name`, or None when there is no such scene."""

def bvh_build_count() -> int:
    """How many BVHs this process has built (lets tests check that parameter edits don't)."""

def aov_names() -> list[str]:
    """The names of the per-term images (AOVs) a render can return."""

class Profile:
    """A goniometric profile in type C photometry, symmetries expanded (docs/photometric.md).
    `Profile(path)` reads `path` (`.ies`, `.ldt`, or `builtin:NAME`) as a scene's `profile` is
    read; it raises `lumos.SceneError` naming the file and line of what is wrong."""

    def __init__(self, path: _Path) -> None: ...
    def candela(self, c: float, gamma: float) -> float:
        """Candela toward (C, γ) in degrees: linear in γ and in C between the file's angles, 0
        outside its γ range (the `photometric` light's I_L for intensity 1)."""
    @property
    def flux_lm(self) -> float:
        """Luminous flux in lumens: the exact integral of the interpolated distribution."""
    @property
    def peak(self) -> float:
        """The greatest candela value."""
    @property
    def c(self) -> list[float]:
        """The C-plane angles (degrees, 0 to 360 after expansion, or [0] for axial symmetry)."""
    @property
    def gamma(self) -> list[float]:
        """The γ angles (degrees from the nadir)."""
    @property
    def table(self) -> list[list[float]]:
        """Candela per C plane (rows) and γ angle (columns)."""
