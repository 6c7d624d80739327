"""Rendering: lumos.render, the CLI's render from Python."""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Mapping
from typing import Any, Callable, Dict, Iterable, Optional, Tuple, Union

from . import _lumos
from ._image import Image
from ._partial import Partial
from ._scene import Scene, load_dict

__all__ = ["render", "AOV_NAMES"]

#: The per-term images a render can return: the terms of the local equation at the first hit
#: (emission with the background, ambient, diffuse, specular) and indirect light, which sum to
#: the image; then the denoiser's features, albedo and normal (docs/integrators.md).
AOV_NAMES = tuple(_lumos.aov_names())


class _ProgressBar:
    """A progress line on stderr, at most ten updates a second."""

    def __init__(self) -> None:
        self.start = time.monotonic()
        self.shown = -1.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.shown < 0.1:
            return
        self.shown = now
        fraction = done / total if total else 1.0
        bar = "#" * int(30 * fraction)
        sys.stderr.write(f"\rlumos: [{bar:<30}] {100 * fraction:5.1f}%  {now - self.start:.1f} s")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _aov_list(aovs: Union[bool, str, Iterable[str], None]) -> list:
    if aovs is True or aovs == "all":
        return list(AOV_NAMES)
    if not aovs:
        return []
    if isinstance(aovs, str):
        return [a.strip() for a in aovs.split(",") if a.strip()]
    return [str(a) for a in aovs]


def render(
    scene: Union[Scene, Mapping],
    spp: Optional[int] = None,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    threads: Optional[int] = None,
    aovs: Union[bool, str, Iterable[str]] = (),
    progress: Union[bool, Callable[[int, int], Any]] = False,
    cancel: Any = None,
    spectral: Optional[bool] = None,
    samples: Optional[Tuple[int, int]] = None,
    region: Optional[Tuple[int, int, int, int]] = None,
    sampler: Optional[str] = None,
    device: Optional[str] = None,
) -> Union[Image, Dict[str, Image], Partial]:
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
    if isinstance(scene, Mapping):
        scene = load_dict(scene)
    elif not isinstance(scene, Scene):
        raise TypeError(f"render() expects a lumos.Scene or a dict, not {type(scene).__name__}")
    names = _aov_list(aovs)
    if progress is True:
        callback: Optional[Callable[[int, int], Any]] = _ProgressBar()
    elif callable(progress):
        callback = progress
    elif not progress:
        callback = None
    else:
        raise TypeError("progress: expected True, False or a callable progress(done, total)")
    info = scene._native.info()
    if (integrator or info["integrator"]) == "path" and info["ambient"]:
        warnings.warn("`path` ignores ambient lights; it computes the indirect light they stand for", stacklevel=2)
    if samples is not None:
        start, end = (int(v) for v in samples)
        if start < 0 or end <= start:
            raise ValueError(f"samples: expected (start, end) with 0 <= start < end, found {samples!r}")
        samples = (start, end)
    image, layers, stats, partial = _lumos.render_scene(
        scene._native, spp=spp, integrator=integrator, seed=seed, max_depth=max_depth,
        threads=threads, aovs=names, progress=callback, cancel=cancel, spectral=spectral,
        samples=samples, region=None if region is None else tuple(int(v) for v in region), sampler=sampler,
        device=device,
    )
    if partial is not None:
        return Partial(partial)
    result = Image(image, tone_mapping=info["tonemap"])
    result.stats = stats
    if not names:
        return result
    out = {"image": result}
    out.update((name, Image(layers[name], tone_mapping=info["tonemap"])) for name in names)
    return out
