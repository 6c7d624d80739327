"""Scene paths: the JSON paths errors name (``lights[0].intensity``, ``materials.red.kd``),
parsed into segments (str keys, int indices) and written back."""

from __future__ import annotations

import re
from typing import Iterable, Tuple, Union

Segment = Union[str, int]
Path = Tuple[Segment, ...]

# A key (anything but `.`, `[`, `]`), or `[3]`, `["a key"]`, `['a key']`.
_TOKEN = re.compile(
    r"""\[\s*(?P<index>-?\d+)\s*\]
      | \[\s*"(?P<dq>(?:[^"\\]|\\.)*)"\s*\]
      | \[\s*'(?P<sq>(?:[^'\\]|\\.)*)'\s*\]
      | (?P<key>[^.\[\]]+)""",
    re.X,
)
_PLAIN_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")


def parse(path: Union[str, Iterable[Segment]]) -> Path:
    """The segments of ``path``: ``"lights[0].intensity"`` → ``("lights", 0, "intensity")``.

    Keys that are not plain names go in brackets: ``materials["white paint"].kd``. A tuple or
    list of segments is taken as it is."""
    if not isinstance(path, str):
        segments = tuple(path)
        for s in segments:
            if isinstance(s, bool) or not isinstance(s, (str, int)):
                raise TypeError(f"a scene path segment is a str key or an int index, not {s!r}")
        return segments
    segments: list = []
    i = 0
    while i < len(path):
        if segments and path[i] == ".":
            i += 1
        m = _TOKEN.match(path, i)
        if m is None or (m.group("key") is not None and segments and path[i - 1] != "."):
            raise ValueError(f"invalid scene path {path!r} at character {i}: expected a key, `.key` or `[index]`")
        if m.group("index") is not None:
            segments.append(int(m.group("index")))
        elif m.group("key") is not None:
            segments.append(m.group("key"))
        else:
            quoted = m.group("dq") if m.group("dq") is not None else m.group("sq")
            segments.append(re.sub(r"\\(.)", r"\1", quoted))
        i = m.end()
    if not segments or path.endswith("."):
        raise ValueError(f"invalid scene path {path!r}: expected keys and indices, e.g. 'lights[0].intensity'")
    return tuple(segments)


def text(segments: Iterable[Segment]) -> str:
    """The text form of a path, as errors write it: ``lights[0].intensity``."""
    out = ""
    for s in segments:
        if isinstance(s, int):
            out += f"[{s}]"
        elif _PLAIN_KEY.match(s):
            out += f".{s}" if out else s
        else:
            out += "[" + '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"]'
    return out
