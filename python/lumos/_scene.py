"""Scenes: loading from files, dicts and the built-ins, and parameter edits.

A :class:`Scene` keeps its description — the scene file's JSON as dicts and lists — next to the
scene built from it. An edit (``scene.set("lights[0].intensity", 5.0)``, or
``scene.lights[0].intensity = 5.0``) makes a new description, validates it as a whole with the
loader of scene files, and builds it into the scene already built: the BVH is kept unless the
geometry changed. A failed edit raises and changes nothing.
"""

from __future__ import annotations

import contextlib
import copy
import json
import os
from collections.abc import Mapping
from typing import Any, Iterator, Optional, Union

from . import _lumos
from . import _paths

__all__ = ["Scene", "load", "load_dict", "builtin", "builtins"]

_MISSING = object()
_DELETE = object()

# load()'s keyword overrides: the CLI's flags, written into the description.
_OVERRIDES = {
    "width": ("film", "width"),
    "height": ("film", "height"),
    "spp": ("render", "spp"),
    "seed": ("render", "seed"),
    "max_depth": ("render", "max_depth"),
    "integrator": ("render", "integrator"),
}


def _json_loads(text: str) -> Any:
    """JSON text as Python values, with the numbers serde_json (the CLI's parser) reads."""
    return json.loads(text, parse_float=_lumos.parse_float, parse_int=_lumos.parse_int)


def _scene_error(label: str, message: str) -> Exception:
    """A SceneError about the whole scene (no JSON path), as the loader raises them."""
    e = _lumos.SceneError(f"{label}: {message}")
    e.path, e.file, e.line, e.column, e.message = "", label, None, None, message
    return e


def _plain(value: Any, depth: int = 0) -> Any:
    """A deep copy of ``value`` with scene nodes and numpy values turned into plain Python."""
    if depth > 130:
        return value  # Nested too deeply for a scene (maybe it contains itself): the loader says so.
    if isinstance(value, _Node):
        return copy.deepcopy(value._value())
    if isinstance(value, Mapping):
        return {k: _plain(v, depth + 1) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v, depth + 1) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return _plain(tolist(), depth + 1)
    return value  # Refused, with its path, by the loader.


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

    __slots__ = ("_desc", "_native", "_label", "_base_dir")

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("make a Scene with lumos.load(path), lumos.load_dict(d) or lumos.load_dict(lumos.builtin(name))")

    @classmethod
    def _create(cls, desc: Any, label: str, base_dir: str, source: Optional[str] = None, unlocated: tuple = (), imported: Optional["_lumos.ImportedScene"] = None) -> "Scene":
        desc = _plain(desc)
        native = _lumos.NativeScene(desc, label, base_dir, source, list(unlocated), imported)
        scene = object.__new__(cls)
        scene._desc, scene._native, scene._label, scene._base_dir = desc, native, label, base_dir
        return scene

    # --- reading ---------------------------------------------------------------------------

    def get(self, path: Union[str, tuple], default: Any = _MISSING) -> Any:
        """The value at ``path`` (e.g. ``"lights[0].intensity"``), as a copy; ``default`` (if
        given) when there is no such value, else KeyError."""
        try:
            return copy.deepcopy(self._lookup(_paths.parse(path)))
        except KeyError:
            if default is _MISSING:
                raise
            return default

    def _lookup(self, segments: tuple) -> Any:
        value = self._desc
        for i, s in enumerate(segments):
            try:
                if isinstance(value, list) and isinstance(s, int):
                    value = value[s]
                elif isinstance(value, dict) and isinstance(s, str):
                    value = value[s]
                else:
                    raise KeyError(s)
            except (KeyError, IndexError):
                raise KeyError(f"{_paths.text(segments[: i + 1])}: no such value in the scene description") from None
        return value

    def to_dict(self) -> dict:
        """The description (the JSON schema as dicts and lists), as a copy."""
        return copy.deepcopy(self._desc)

    def copy(self) -> "Scene":
        """An independent scene from the same description (built again)."""
        return Scene._create(self._desc, self._label, self._base_dir)

    @property
    def info(self) -> dict:
        """Facts about the built scene: width, height, spp, seed, integrator, max_depth,
        primitives, lights (area lights included), bvh_nodes."""
        return {k: v for k, v in self._native.info().items() if k not in ("ambient", "base_dir")}

    def describe(self) -> dict:
        """The scene as ``lumos check --json`` describes it: film, settings, counts and
        ``lights``, each with its ``type``, radiant ``power`` in lumos units and, for
        ``photometric`` lights, ``flux_lm`` (the profile's luminous flux × ``intensity``)."""
        return _json_loads(self._native.describe())

    def __reduce__(self) -> tuple:
        # Pickled (and deep-copied) as its description, built again on loading.
        return (Scene._create, (self._desc, self._label, self._base_dir))

    def __repr__(self) -> str:
        i = self._native.info()
        return f"<lumos.Scene {i['label']}: {i['width']}×{i['height']}, {i['primitives']} primitives, {i['lights']} lights, {i['integrator']}, {i['spp']} spp>"

    # --- editing ---------------------------------------------------------------------------

    def set(self, path: Union[str, tuple, Mapping], value: Any = _MISSING) -> None:
        """Sets the value at ``path`` and rebuilds what it changed:
        ``scene.set("lights[0].intensity", 5.0)``. Several at once (one rebuild):
        ``scene.set({"lights[0].intensity": 5.0, "camera.fov": 30})``. Missing keys are
        created; the whole description is then validated, and an invalid edit raises
        SceneError naming the JSON path and leaves the scene unchanged."""
        if value is _MISSING:
            if not isinstance(path, Mapping):
                raise TypeError("set(path, value) or set({path: value, ...})")
            self._apply([(_paths.parse(p), _plain(v)) for p, v in path.items()])
        else:
            self._apply([(_paths.parse(path), _plain(value))])

    def delete(self, path: Union[str, tuple]) -> None:
        """Removes the value at ``path`` (a key or a list item, e.g. ``"lights[1]"``)."""
        self._apply([(_paths.parse(path), _DELETE)])

    def _apply(self, edits: list) -> None:
        # A new description sharing everything the edits leave alone (the current one is never
        # changed in place), made current only once it is built.
        root = dict(self._desc)
        copied = {id(root)}
        for segments, value in edits:
            parent = root
            for i, s in enumerate(segments[:-1]):
                child = self._child(parent, s, segments[: i + 1], create=isinstance(segments[i + 1], str))
                if id(child) not in copied:
                    child = dict(child) if isinstance(child, dict) else list(child)
                    copied.add(id(child))
                    parent[s] = child
                parent = child
            last = segments[-1]
            where = _paths.text(segments)
            if value is _DELETE:
                self._child(parent, last, segments, create=False)
                del parent[last]
            elif isinstance(parent, list):
                if not isinstance(last, int):
                    raise KeyError(f"{where}: {_paths.text(segments[:-1]) or 'the scene'} is a list; index it with a number")
                if not -len(parent) <= last < len(parent):
                    raise KeyError(f"{where}: no such item (the list has {len(parent)}); add items with append()")
                parent[last] = value
            else:
                if not isinstance(last, str):
                    raise KeyError(f"{where}: {_paths.text(segments[:-1]) or 'the scene'} is an object; index it with a key")
                parent[last] = value
        self._native.update(root)
        self._desc = root

    @staticmethod
    def _child(parent: Any, s: Any, where: tuple, create: bool) -> Any:
        if isinstance(parent, dict) and isinstance(s, str):
            if s not in parent:
                if not create:
                    raise KeyError(f"{_paths.text(where)}: no such value in the scene description")
                parent[s] = {}
            return parent[s]
        if isinstance(parent, list) and isinstance(s, int):
            if not -len(parent) <= s < len(parent):
                raise KeyError(f"{_paths.text(where)}: no such item (the list has {len(parent)})")
            return parent[s]
        raise KeyError(f"{_paths.text(where)}: no such value in the scene description (the value above it is a {type(parent).__name__})")

    @contextlib.contextmanager
    def edit(self) -> Iterator[dict]:
        """Edits the description as a dict, rebuilt once at the end of the block::

            with scene.edit() as d:
                d["lights"][0]["intensity"] = 5.0
                d["camera"]["fov"] = 30

        An invalid result raises SceneError and, like an exception inside the block, leaves
        the scene unchanged."""
        draft = copy.deepcopy(self._desc)
        yield draft
        plain = _plain(draft)
        self._native.update(plain)
        self._desc = plain

    # --- attribute access: scene.lights[0].intensity = 5.0 ---------------------------------

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._desc:
            return _node(self, (name,))
        raise AttributeError(f"the scene description has no `{name}` (it has {', '.join(self._desc)}); "
                             f"set it with scene.set({name!r}, value)")

    def __setattr__(self, name: str, value: Any) -> None:
        if name in Scene.__slots__:
            object.__setattr__(self, name, value)
        else:
            self.set((name,), value)

    def __delattr__(self, name: str) -> None:
        self.delete((name,))

    def __dir__(self) -> list:
        return sorted(set(object.__dir__(self)) | set(self._desc))


def _node(scene: Scene, segments: tuple) -> Any:
    value = scene._lookup(segments)
    return _Node(scene, segments) if isinstance(value, (dict, list)) else value


class _Node:
    """A dict or list inside a scene's description, read and written through the scene:
    ``scene.lights[0].intensity = 5.0`` is ``scene.set("lights[0].intensity", 5.0)``."""

    __slots__ = ("_scene", "_path")

    def __init__(self, scene: Scene, path: tuple) -> None:
        object.__setattr__(self, "_scene", scene)
        object.__setattr__(self, "_path", path)

    def _value(self) -> Any:
        return self._scene._lookup(self._path)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if not isinstance(self._value(), dict):
            raise AttributeError(f"{_paths.text(self._path)} is a list: index it with a number")
        try:
            return _node(self._scene, self._path + (name,))
        except KeyError as e:
            raise AttributeError(str(e.args[0])) from None

    def __setattr__(self, name: str, value: Any) -> None:
        self._scene.set(self._path + (name,), value)

    def __delattr__(self, name: str) -> None:
        self._scene.delete(self._path + (name,))

    def __getitem__(self, key: Any) -> Any:
        return _node(self._scene, self._path + (key,))

    def __setitem__(self, key: Any, value: Any) -> None:
        self._scene.set(self._path + (key,), value)

    def __delitem__(self, key: Any) -> None:
        self._scene.delete(self._path + (key,))

    def append(self, value: Any) -> None:
        """Appends an item to a list (``scene.lights.append({...})``)."""
        items = self._value()
        if not isinstance(items, list):
            raise TypeError(f"{_paths.text(self._path)} is not a list")
        self._scene.set(self._path, items + [_plain(value)])

    def __len__(self) -> int:
        return len(self._value())

    def __iter__(self) -> Iterator[Any]:
        value = self._value()
        if isinstance(value, dict):
            return iter(list(value))
        return (_node(self._scene, self._path + (i,)) for i in range(len(value)))

    def __contains__(self, item: Any) -> bool:
        return item in self._value()

    def __eq__(self, other: Any) -> bool:
        return self._value() == (other._value() if isinstance(other, _Node) else other)

    __hash__ = None  # type: ignore[assignment]

    def __array__(self, dtype: Any = None, copy: Any = None) -> Any:
        import numpy as np

        return np.asarray(self._value(), dtype=dtype)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        hint = "; render with lumos.render(scene)" if self._path == ("render",) else ""
        raise TypeError(f"scene.{_paths.text(self._path)} is part of the scene description, not a method{hint}")

    def __repr__(self) -> str:
        return repr(self._value())

    def __dir__(self) -> list:
        value = self._value()
        return sorted(value) if isinstance(value, dict) else []


def load(path: Union[str, "os.PathLike[str]"], **overrides: Any) -> Scene:
    """Loads a scene file — lumos JSON, Mitsuba 3 XML (``.xml``, docs/mitsuba.md) or glTF 2.0
    (``.gltf``, ``.glb``, docs/gltf.md) — or, as
    the CLI does, a built-in scene by name.

    ``overrides`` are the CLI's flags — ``width``, ``height``, ``spp``, ``seed``,
    ``max_depth``, ``integrator`` — and are written into the description (``film.width``,
    ``render.spp``, ...). Errors raise SceneError with the CLI's message:
    ``scene.json:14:27: objects[3].radius: expected a number > 0, found -1``."""
    unknown = sorted(set(overrides) - set(_OVERRIDES))
    if unknown:
        raise TypeError(f"load() got an unexpected keyword argument {unknown[0]!r}; the overrides are {', '.join(_OVERRIDES)}")
    name = os.fspath(path)
    exists = os.path.exists(name)
    # Other formats (Mitsuba .xml, glTF) are read into the JSON schema by the native importers.
    imported = _lumos.import_scene(name) if exists else None
    if imported is not None:
        text, label, base_dir = None, name, os.path.dirname(os.path.abspath(name))
        desc = _json_loads(imported.scene_json())
    else:
        if not exists and not name.endswith(".json") and _lumos.builtin_text(name) is not None:
            text, label, base_dir = _lumos.builtin_text(name), f"<built-in {name}>", os.getcwd()
        else:
            try:
                with open(name, "rb") as f:
                    text = f.read().decode("utf-8")
            except FileNotFoundError:
                raise FileNotFoundError(f"{name}: no such scene file (nor a built-in scene: see lumos.builtins())") from None
            except UnicodeDecodeError as e:
                raise _scene_error(name, f"cannot read the scene file: it is not UTF-8 text ({e.reason} at byte {e.start})") from None
            label, base_dir = name, os.path.dirname(os.path.abspath(name))
        _lumos.check_json(text, label)
        desc = _json_loads(text)
    unlocated = []
    for key, value in overrides.items():
        if value is not None:
            section, field = _OVERRIDES[key]
            desc.setdefault(section, {})[field] = value
            unlocated.append(f"{section}.{field}")
    return Scene._create(desc, label, base_dir, text, tuple(unlocated), imported)


def load_dict(d: Mapping, base_dir: Union[str, "os.PathLike[str]", None] = None) -> Scene:
    """Loads a scene from a dict in the schema of the JSON files (docs/scene-format.md): the same
    validation, the same messages, raised as SceneError, named ``<dict>: lights[0].intensity:
    ...``. Values may be numpy scalars or arrays. ``base_dir`` resolves mesh and image files
    (default: the current directory). The dict is copied: later changes to it do nothing."""
    if not isinstance(d, Mapping):
        raise TypeError(f"load_dict() expects a dict, not {type(d).__name__}")
    root = os.path.abspath(os.fspath(base_dir)) if base_dir is not None else os.getcwd()
    return Scene._create(d, "<dict>", root)


def builtin(name: str) -> dict:
    """A built-in scene (the lecture figures, the Cornell box) as a dict to modify and load with
    :func:`load_dict`. :func:`builtins` lists the names."""
    text = _lumos.builtin_text(name)
    if text is None:
        raise ValueError(f"no built-in scene {name!r}; the built-ins are {', '.join(builtins())}")
    return _json_loads(text)


def builtins() -> list:
    """The names of the built-in scenes, as ``lumos scenes`` lists them."""
    return list(_lumos.builtin_names())
