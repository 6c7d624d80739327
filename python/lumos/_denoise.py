"""Denoising with Intel Open Image Denoise (OIDN), through the ``pyoidn`` wheel from PyPI, which
ships the library: ``pip install "lumos[denoise]"`` (or ``pip install pyoidn``)."""

from typing import Any, Optional

import numpy as np

from ._image import Image

__all__ = ["denoise"]

_MISSING = (
    "lumos.denoise uses Intel Open Image Denoise through the pyoidn package, which is not "
    'installed: pip install "lumos[denoise]" (or pip install pyoidn)'
)


def _plane(value: Any, name: str, shape: Optional[tuple] = None) -> np.ndarray:
    a = np.ascontiguousarray(np.asarray(value, dtype=np.float32))
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{name}: expected an (H, W, 3) image, found shape {a.shape}")
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name}: expected the image's shape {shape}, found {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name}: expected finite values (NaN or infinity found)")
    return a


def denoise(image: Any, albedo: Any = None, normal: Any = None, *, emission: Any = None, quality: str = "high") -> Image:
    """Denoises a render: a linear HDR image (H, W, 3), with the ``albedo`` and ``normal`` AOVs
    of the same render when given (``lumos.render(scene, aovs=["albedo", "normal"])``), which
    keep edges and textures sharp. With its ``emission`` AOV (the emitters and sky seen
    directly, which carry no path-tracing noise) that part is kept out of the denoiser and added
    back, so that lamps keep their edges. ``image`` may also be the dict such a render returns
    (its ``"image"``, ``"albedo"``, ``"normal"`` and ``"emission"``). ``quality``: ``"high"``,
    ``"balanced"`` or ``"fast"``. Returns a new float32 image; raises ImportError, saying how to
    install it, when pyoidn is missing."""
    if isinstance(image, dict):
        if albedo is None:
            albedo = image.get("albedo")
        if normal is None:
            normal = image.get("normal")
        if emission is None:
            emission = image.get("emission")
        if "image" not in image:
            raise ValueError('image: a dict of images needs its "image"')
        image = image["image"]
    if normal is not None and albedo is None:
        raise ValueError("normal: Open Image Denoise takes a normal image only with an albedo image")
    if quality not in ("high", "balanced", "fast"):
        raise ValueError(f"quality: expected 'high', 'balanced' or 'fast', found {quality!r}")
    try:
        import pyoidn
    except ImportError as e:
        raise ImportError(_MISSING) from e
    color = _plane(image, "image")
    aux = [None if a is None else _plane(a, n, color.shape) for a, n in ((albedo, "albedo"), (normal, "normal"))]
    direct = None if emission is None else _plane(emission, "emission", color.shape)
    # OIDN takes non-negative HDR colour; what the emission leaves is the noisy part.
    noisy = color if direct is None else np.maximum(color - direct, 0.0)
    out = np.asarray(pyoidn.denoise(noisy, aux[0], aux[1], hdr=True, quality=quality), dtype=np.float32)
    if direct is not None:
        out = out + direct
    return out.view(Image)
