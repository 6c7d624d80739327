"""Images: lumos.Image (a numpy array that shows itself in Jupyter), read, write, tonemap."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import numpy as np

from . import _lumos

__all__ = ["Image", "read", "write", "show", "tonemap", "TONE_MAPPINGS"]

#: The display transforms of 8-bit output, as ``film.tonemap`` and ``--tonemap`` name them.
TONE_MAPPINGS = ("clamp", "reinhard", "aces", "agx", "pbr-neutral")


def _rgb(image: Any) -> np.ndarray:
    """``image`` as a C-contiguous float32 (H, W, 3) array; (H, W) is grey."""
    a = np.asarray(image, dtype=np.float32)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"expected an image of shape (height, width, 3) or (height, width), found shape {a.shape}")
    return np.ascontiguousarray(a).view(np.ndarray)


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

    def __new__(cls, data: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> "Image":
        image = np.asarray(data, dtype=np.float32).view(cls)
        image.exposure = float(exposure)
        image.tone_mapping = _tone_mapping(tone_mapping)
        return image

    def __array_finalize__(self, obj: Any) -> None:
        self.exposure = getattr(obj, "exposure", 0.0)
        self.tone_mapping = getattr(obj, "tone_mapping", "clamp")
        self.stats = None

    def _repr_png_(self) -> Optional[bytes]:
        """The PNG Jupyter shows (None for arrays that are not images)."""
        if self.ndim not in (2, 3) or self.size == 0 or (self.ndim == 3 and self.shape[2] != 3):
            return None
        return _lumos.png_bytes(_rgb(self), float(self.exposure), self.tone_mapping)

    def tonemap(self, exposure: Optional[float] = None, tone_mapping: Optional[str] = None) -> np.ndarray:
        """The 8-bit sRGB values a PNG of this image holds: uint8 (height, width, 3)."""
        return tonemap(self, self.exposure if exposure is None else exposure, self.tone_mapping if tone_mapping is None else tone_mapping)


def _tone_mapping(name: Any) -> str:
    """``name`` if it is a display transform's name, else ValueError listing them."""
    if name not in TONE_MAPPINGS:
        raise ValueError(f"tone_mapping: expected one of {', '.join(repr(t) for t in TONE_MAPPINGS)}, found {name!r}")
    return str(name)


def show(image: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> Image:
    """``image`` as a :class:`Image` that Jupyter shows with ``exposure`` stops and the display
    transform ``tone_mapping`` (the last expression of a cell is shown; elsewhere
    ``IPython.display.display(lumos.show(img))``)."""
    return Image(image, exposure, tone_mapping)


def tonemap(image: Any, exposure: float = 0.0, tone_mapping: str = "clamp") -> np.ndarray:
    """The 8-bit sRGB values the PNG writer stores for ``image`` (linear RGB, (H, W, 3) or
    (H, W)): value·2^exposure, the display transform ``tone_mapping`` (one of
    :data:`TONE_MAPPINGS`; ``'clamp'`` clamps to [0, 1]), the sRGB curve, rounded; uint8
    (H, W, 3)."""
    return _lumos.srgb8(_rgb(image), float(exposure), _tone_mapping(tone_mapping))


def write(path: Union[str, "os.PathLike[str]"], image: Any, exposure: Optional[float] = None, tone_mapping: Optional[str] = None) -> None:
    """Writes an image file, the format by the extension: ``.exr`` and ``.pfm`` (float32, exact),
    ``.hdr`` (RGBE), ``.png`` (8-bit sRGB after ``exposure`` stops and the display transform
    ``tone_mapping``; defaults: the image's own, else 0 and ``'clamp'``). ``image`` is linear
    RGB, (H, W, 3) or (H, W). The write is atomic: a failed write leaves no partial file."""
    if exposure is None:
        exposure = getattr(image, "exposure", 0.0)
    if tone_mapping is None:
        tone_mapping = getattr(image, "tone_mapping", "clamp")
    _lumos.write_image(os.fspath(path), _rgb(image), float(exposure), _tone_mapping(tone_mapping))


def read(path: Union[str, "os.PathLike[str]"]) -> Image:
    """Reads an image file (.exr, .pfm, .hdr, .png) as linear RGB: an :class:`Image`,
    float32 (height, width, 3), top row first (PNG decoded from sRGB)."""
    return _lumos.read_image(os.fspath(path)).view(Image)
