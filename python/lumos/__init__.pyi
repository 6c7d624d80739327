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

import os
from collections.abc import Mapping
from contextlib import AbstractContextManager
from typing import Any, Callable, Dict, Iterable, Optional, Protocol, Union, overload

import numpy as np

__version__: str

#: The per-term images a render can return (emission, ambient, diffuse, specular, indirect) and the denoiser's features (albedo, normal).
AOV_NAMES: tuple[str, ...]

#: The display transforms of 8-bit output, as ``film.tonemap`` and ``--tonemap`` name them.
TONE_MAPPINGS: tuple[str, ...]

_Path = Union[str, "os.PathLike[str]"]

class _Cancel(Protocol):
    """What stops a render when set: a threading.Event, or anything with is_set()."""
    def is_set(self) -> bool: ...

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

class Scene:
    """A scene ready to render: its description and the scene built from it.

    Make one with :func:`load`, :func:`load_dict` or ``load_dict(builtin(name))``; render it
    with :func:`lumos.render`. Read the description with :meth:`get` or attributes
    (``scene.camera.fov``, ``scene.lights[0].intensity``, ``scene.materials["red"].kd``) and
    edit it with :meth:`set`, :meth:`delete`, attribute assignment or :meth:`edit`. Edits of
    lights, materials, the camera, the background, the film size or the render settings keep
    the BVH; edits of objects' geometry (or of an area light's shape) build it again. Either
    way the scene then renders exactly as the edited description loaded afresh.
    """

    def get(self, path: Union[str, tuple], default: Any = ...) -> Any:
        """The value at ``path`` (e.g. ``"lights[0].intensity"``), as a copy; ``default`` (if
        given) when there is no such value, else KeyError.
        """
    def set(self, path: Union[str, tuple, Mapping[str, Any]], value: Any = ...) -> None:
        """Sets the value at ``path`` and rebuilds what it changed:
        ``scene.set("lights[0].intensity", 5.0)``. Several at once (one rebuild):
        ``scene.set({"lights[0].intensity": 5.0, "camera.fov": 30})``. Missing keys are
        created; the whole description is then validated, and an invalid edit raises
        SceneError naming the JSON path and leaves the scene unchanged.
        """
    def delete(self, path: Union[str, tuple]) -> None:
        """Removes the value at ``path`` (a key or a list item, e.g. ``"lights[1]"``)."""
    def edit(self) -> AbstractContextManager[dict]:
        """Edits the description as a dict, rebuilt once at the end of the block::

            with scene.edit() as d:
                d["lights"][0]["intensity"] = 5.0
                d["camera"]["fov"] = 30

        An invalid result raises SceneError and, like an exception inside the block, leaves
        the scene unchanged.
        """
    def to_dict(self) -> dict:
        """The description (the JSON schema as dicts and lists), as a copy."""
    def copy(self) -> Scene:
        """An independent scene from the same description (built again)."""
    def describe(self) -> dict:
        """The scene as ``lumos check --json`` describes it: film, settings, counts and
        ``lights``, each with its ``type``, radiant ``power`` in lumos units and, for
        ``photometric`` lights, ``flux_lm`` (the profile's luminous flux × ``intensity``)."""
    @property
    def info(self) -> dict:
        """Facts about the built scene: width, height, spp, seed, integrator, max_depth,
        primitives, lights (area lights included), bvh_nodes.
        """
    # The description's top-level keys, read and written as attributes (scene.camera.fov = 30).
    film: Any
    camera: Any
    render: Any
    background: Any
    materials: Any
    lights: Any
    objects: Any

class Image(np.ndarray):
    """A rendered image: a float32 numpy array of shape (height, width, 3), linear RGB, top row
    first, which Jupyter shows as a picture as the PNG writer makes it (``exposure`` stops, the
    display transform ``tone_mapping``, the sRGB curve, 8 bits; a render's image has its scene's
    ``film.tonemap``). Everything numpy does works on it; ``stats`` holds the render's counters
    (seconds, samples, rays, nonfinite) when it came from :func:`lumos.render`.
    """

    exposure: float
    tone_mapping: str
    stats: Optional[dict]
    def __new__(cls, data: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> Image: ...
    def _repr_png_(self) -> Optional[bytes]:
        """The PNG Jupyter shows (None for arrays that are not images)."""
    def tonemap(self, exposure: Optional[float] = None, tone_mapping: Optional[str] = None) -> np.ndarray:
        """The 8-bit sRGB values a PNG of this image holds: uint8 (height, width, 3)."""

def load(path: _Path, **overrides: Any) -> Scene:
    """Loads a scene file — lumos JSON, Mitsuba 3 XML (``.xml``, docs/mitsuba.md) or glTF 2.0
    (``.gltf``, ``.glb``, docs/gltf.md) — or, as
    the CLI does, a built-in scene by name.

    ``overrides`` are the CLI's flags — ``width``, ``height``, ``spp``, ``seed``,
    ``max_depth``, ``integrator`` — and are written into the description (``film.width``,
    ``render.spp``, ...). Errors raise SceneError with the CLI's message:
    ``scene.json:14:27: objects[3].radius: expected a number > 0, found -1``.
    """

def load_dict(d: Mapping[str, Any], base_dir: Optional[_Path] = None) -> Scene:
    """Loads a scene from a dict in the schema of the JSON files (docs/scene-format.md): the same
    validation, the same messages, raised as SceneError, named ``<dict>: lights[0].intensity:
    ...``. Values may be numpy scalars or arrays. ``base_dir`` resolves mesh and image files
    (default: the current directory). The dict is copied: later changes to it do nothing.
    """

def builtin(name: str) -> dict:
    """A built-in scene (the lecture figures, the Cornell box) as a dict to modify and load with
    :func:`load_dict`. :func:`builtins` lists the names.
    """

def builtins() -> list[str]:
    """The names of the built-in scenes, as ``lumos scenes`` lists them."""

@overload
def render(
    scene: Union[Scene, Mapping[str, Any]],
    spp: Optional[int] = None,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    threads: Optional[int] = None,
    aovs: tuple[()] = (),
    progress: Union[bool, Callable[[int, int], Any]] = False,
    cancel: Optional[_Cancel] = None,
    spectral: Optional[bool] = None,
    samples: None = None,
    region: None = None,
    sampler: Optional[str] = None,
    device: Optional[str] = None,
) -> Image:
    """Renders a scene: the image of ``lumos render`` with the same scene, seed and spp, bit for bit.

    Returns the image as a float32 numpy array of shape (height, width, 3) — linear radiance,
    top row first, a :class:`lumos.Image` that shows itself in Jupyter. ``spp``,
    ``integrator`` (``'local'``, ``'whitted'``, ``'path'`` or ``'bdpt'``), ``seed`` and ``max_depth`` (-1:
    unbounded) replace the scene's for this render, as the CLI's flags do. ``threads``: worker
    threads (default: all cores); the image does not depend on it. ``aovs``: names from
    :data:`AOV_NAMES` (or ``True`` for all) — the result is then a dict of images, ``"image"``
    and one per name, the terms summing to the image. ``progress``: True for a progress line on
    stderr, or a callable ``progress(done, total)`` (pixel samples). ``cancel``: an object with
    ``is_set()``, such as a ``threading.Event``, that stops the render (RenderCancelled).
    ``spectral``: True renders in spectral mode (four wavelengths per sample, the film in CIE
    XYZ written as linear sRGB), False in RGB mode; None keeps the scene's ``render.spectral``.
    ``samples``: ``(start, end)`` renders only the sample indices start..end-1 of every pixel
    (of a render of ``spp`` samples) and returns their :class:`lumos.Partial` film, which
    merges with the films of the other indices into the whole render, bit for bit (as ``lumos
    render --samples A..B``, whose files it merges with). ``region``: ``(x0, y0, x1, y1)``
    renders only those pixels (a tile, for films too large for one machine) and returns their
    partial film too; tiles side by side with the same samples merge into the whole image.
    ``sampler``: ``'sobol'``, ``'stratified'`` or ``'independent'`` replaces the scene's
    ``render.sampler`` (as ``--sampler``). ``device``: ``'cpu'`` (the default) or ``'gpu'``, the
    GPU back end (as ``--device gpu``: any Vulkan, Metal or DX12 device, ``$LUMOS_GPU_ADAPTER``
    picking one): the same image statistically, not bit for bit; it renders whole images only
    (no ``region`` or ``threads``; ``samples`` makes a partial film, which merges with the
    GPU's others bit for bit) and raises ValueError, naming it, for what it does not render
    yet.

    The GIL is released while rendering, so other Python threads run. Ctrl-C
    (KeyboardInterrupt) stops the render within a fraction of a second and raises. ``scene``
    may also be a dict, loaded with :func:`lumos.load_dict`.
    """
@overload
def render(
    scene: Union[Scene, Mapping[str, Any]],
    spp: Optional[int] = None,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    threads: Optional[int] = None,
    *,
    aovs: Union[bool, str, Iterable[str]],
    progress: Union[bool, Callable[[int, int], Any]] = False,
    cancel: Optional[_Cancel] = None,
    spectral: Optional[bool] = None,
    samples: None = None,
    region: None = None,
    sampler: Optional[str] = None,
    device: Optional[str] = None,
) -> Dict[str, Image]: ...
@overload
def render(
    scene: Union[Scene, Mapping[str, Any]],
    spp: Optional[int] = None,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    threads: Optional[int] = None,
    aovs: Union[bool, str, Iterable[str]] = (),
    progress: Union[bool, Callable[[int, int], Any]] = False,
    cancel: Optional[_Cancel] = None,
    spectral: Optional[bool] = None,
    samples: Optional[tuple[int, int]] = None,
    region: Optional[tuple[int, int, int, int]] = None,
    sampler: Optional[str] = None,
    device: None = None,
) -> Partial: ...

class Partial:
    """A partial film: the fixed-point sums of the sample indices ``samples`` of one render.

    ``lumos.render(scene, samples=(a, b))`` returns one; ``lumos render --samples A..B -o
    part.exr`` and checkpoints write one (:meth:`load` reads it). Films of the same render
    holding other indices add up (``a + b``, :func:`merge`) exactly: the films of samples 0..k
    and k..n give the image of the 0..n render bit for bit, and so do the films of tiles side by
    side holding the same samples. A partial film pickles as the bytes of its OpenEXR file (what
    :mod:`lumos.cluster` sends between Ray workers).
    """

    @staticmethod
    def from_bytes(data: bytes) -> Partial:
        """The partial film in ``data``, the bytes of its OpenEXR file."""
    @staticmethod
    def load(path: _Path) -> Partial:
        """Reads the partial film in the OpenEXR file ``path``."""
    def to_bytes(self) -> bytes:
        """The bytes of its OpenEXR file."""
    def save(self, path: _Path) -> None:
        """Writes it to the OpenEXR file ``path`` (atomically); ``lumos merge`` reads it."""
    @property
    def samples(self) -> list[tuple[int, int]]:
        """The sample indices held, as sorted ranges ``(start, end)`` (end excluded)."""
    @property
    def count(self) -> int:
        """How many sample indices it holds."""
    @property
    def spp(self) -> int:
        """The render's samples per pixel (the indices its sampler stratifies over)."""
    @property
    def scene(self) -> str:
        """The name of the scene rendered."""
    @property
    def region(self) -> tuple[int, int, int, int]:
        """The pixels whose samples it holds, ``(x0, y0, x1, y1)``: the image, or a tile."""
    @property
    def complete(self) -> bool:
        """Whether it holds exactly the samples ``0..spp`` of every pixel: the whole render."""
    @property
    def image(self) -> Image:
        """The image of the samples it holds: float32 (height, width, 3), linear (for a tile, the
        tile's pixels).
        """
    def aovs(self) -> Dict[str, Image]:
        """The AOV layers it holds (rendered with ``aovs=``), by name."""
    def __add__(self, other: Partial) -> Partial: ...
    def __iadd__(self, other: Partial) -> Partial: ...

def merge(partials: Iterable[Partial]) -> Partial:
    """The sum of partial films of one render (a new film; the inputs are unchanged).

    Raises ValueError when they come from different renders (scene or settings), hold a sample
    index twice, or are tiles that do not lie side by side holding the same samples (merge a
    tile's sample ranges first, then neighbouring tiles). ``merge(parts).image`` is the render of their samples, bit for bit.
    """

def denoise(image: Any, albedo: Any = None, normal: Any = None, *, emission: Any = None, quality: str = "high") -> Image:
    """Denoises a render: a linear HDR image (H, W, 3), with the ``albedo`` and ``normal`` AOVs
    of the same render when given (``lumos.render(scene, aovs=["albedo", "normal"])``), which
    keep edges and textures sharp. With its ``emission`` AOV (the emitters and sky seen
    directly, which carry no path-tracing noise) that part is kept out of the denoiser and added
    back, so that lamps keep their edges. ``image`` may also be the dict such a render returns
    (its ``"image"``, ``"albedo"``, ``"normal"`` and ``"emission"``). ``quality``: ``"high"``,
    ``"balanced"`` or ``"fast"``. Returns a new float32 image; raises ImportError, saying how to
    install it, when pyoidn is missing."""

def write(path: _Path, image: Any, exposure: Optional[float] = None, tone_mapping: Optional[str] = None) -> None:
    """Writes an image file, the format by the extension: ``.exr`` and ``.pfm`` (float32, exact),
    ``.hdr`` (RGBE), ``.png`` (8-bit sRGB after ``exposure`` stops and the display transform
    ``tone_mapping``; defaults: the image's own, else 0 and ``'clamp'``). ``image`` is linear
    RGB, (H, W, 3) or (H, W). The write is atomic: a failed write leaves no partial file.
    """

def read(path: _Path) -> Image:
    """Reads an image file (.exr, .pfm, .hdr, .png) as linear RGB: an :class:`Image`,
    float32 (height, width, 3), top row first (PNG decoded from sRGB).
    """

def show(image: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> Image:
    """``image`` as a :class:`Image` that Jupyter shows with ``exposure`` stops and the display
    transform ``tone_mapping`` (the last expression of a cell is shown; elsewhere
    ``IPython.display.display(lumos.show(img))``).
    """

def tonemap(image: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> np.ndarray:
    """The 8-bit sRGB values the PNG writer stores for ``image`` (linear RGB, (H, W, 3) or
    (H, W)): value·2^exposure, the display transform ``tone_mapping`` (one of
    :data:`TONE_MAPPINGS`; ``'clamp'`` clamps to [0, 1]), the sRGB curve, rounded; uint8
    (H, W, 3).
    """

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
