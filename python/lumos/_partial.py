"""Partial films: the exact sums of some sample indices of a render, which merge bit for bit."""

from __future__ import annotations

import os
from typing import Dict, Iterable, List, Optional, Tuple, Union

from . import _lumos
from ._image import Image

__all__ = ["Partial", "merge"]


class Partial:
    """A partial film: the fixed-point sums of the sample indices ``samples`` of one render.

    ``lumos.render(scene, samples=(a, b))`` returns one; ``lumos render --samples A..B -o
    part.exr`` and checkpoints write one (:meth:`load` reads it). Films of the same render
    holding other indices add up (``a + b``, :func:`merge`) exactly: the films of samples 0..k
    and k..n give the image of the 0..n render bit for bit, and so do the films of tiles side by
    side holding the same samples. A partial film pickles as the bytes of its OpenEXR file (what
    :mod:`lumos.cluster` sends between Ray workers).
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_lumos.NativePartial") -> None:
        self._native = native

    @staticmethod
    def from_bytes(data: bytes) -> "Partial":
        """The partial film in ``data``, the bytes of its OpenEXR file."""
        return Partial(_lumos.NativePartial.from_bytes(data))

    @staticmethod
    def load(path: Union[str, "os.PathLike[str]"]) -> "Partial":
        """Reads the partial film in the OpenEXR file ``path``."""
        return Partial(_lumos.NativePartial.load(os.fspath(path)))

    def to_bytes(self) -> bytes:
        """The bytes of its OpenEXR file."""
        return self._native.to_bytes()

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes it to the OpenEXR file ``path`` (atomically); ``lumos merge`` reads it."""
        self._native.save(os.fspath(path))

    @property
    def samples(self) -> List[Tuple[int, int]]:
        """The sample indices held, as sorted ranges ``(start, end)`` (end excluded)."""
        return [tuple(r) for r in self._native.info()["samples"]]

    @property
    def count(self) -> int:
        """How many sample indices it holds."""
        return self._native.info()["count"]

    @property
    def spp(self) -> int:
        """The render's samples per pixel (the indices its sampler stratifies over)."""
        return self._native.info()["spp"]

    @property
    def scene(self) -> str:
        """The name of the scene rendered."""
        return self._native.info()["scene"]

    @property
    def region(self) -> Tuple[int, int, int, int]:
        """The pixels whose samples it holds, ``(x0, y0, x1, y1)``: the image, or a tile."""
        return tuple(self._native.info()["region"])

    @property
    def complete(self) -> bool:
        """Whether it holds exactly the samples ``0..spp`` of every pixel: the whole render."""
        info = self._native.info()
        return [tuple(r) for r in info["samples"]] == [(0, info["spp"])] and tuple(info["region"]) == (0, 0, info["width"], info["height"])

    @property
    def image(self) -> Image:
        """The image of the samples it holds: float32 (height, width, 3), linear (for a tile, the
        tile's pixels)."""
        return self._native.layer("image").view(Image)

    def aovs(self) -> Dict[str, Image]:
        """The AOV layers it holds (rendered with ``aovs=``), by name."""
        names = self._native.info()["layers"][1:]
        return {name: self._native.layer(name).view(Image) for name in names}

    def __iadd__(self, other: "Partial") -> "Partial":
        if not isinstance(other, Partial):
            return NotImplemented
        self._native.merge(other._native)
        return self

    def __add__(self, other: "Partial") -> "Partial":
        if not isinstance(other, Partial):
            return NotImplemented
        total = Partial(self._native.copy())
        total += other
        return total

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Partial) and self._native.equals(other._native)

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self):
        return (Partial.from_bytes, (self.to_bytes(),))

    def __repr__(self) -> str:
        info = self._native.info()
        ranges = ",".join(f"{a}..{b}" for a, b in info["samples"]) or "-"
        x0, y0, x1, y1 = info["region"]
        tile = "" if (x0, y0, x1, y1) == (0, 0, info["width"], info["height"]) else f" tile {x0},{y0},{x1},{y1}"
        return f"<lumos.Partial {info['scene']} {info['width']}x{info['height']}{tile} samples {ranges} of {info['spp']} spp>"


def merge(partials: Iterable[Partial]) -> Partial:
    """The sum of partial films of one render (a new film; the inputs are unchanged).

    Raises ValueError when they come from different renders (scene or settings), hold a sample
    index twice, or are tiles that do not lie side by side holding the same samples (merge a
    tile's sample ranges first, then neighbouring tiles). ``merge(parts).image`` is the render of their samples, bit for bit.
    """
    parts = list(partials)
    if not parts:
        raise ValueError("merge: no partial film to merge")
    total: Optional[Partial] = None
    for p in parts:
        if not isinstance(p, Partial):
            raise TypeError(f"merge: expected lumos.Partial films, found {type(p).__name__}")
        if total is None:
            total = Partial(p._native.copy())
        else:
            total += p
    assert total is not None
    return total
