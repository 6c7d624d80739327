"""Rendering across a Ray cluster: the sample range split into Ray tasks, merged bit for bit.

::

    import lumos.cluster
    image = lumos.cluster.render("scene.json", spp=1024)               # a local Ray instance
    image = lumos.cluster.render(scene, spp=4096, address="ray://head:10001")

    python -m lumos.cluster render scene.json -o out.exr --spp 1024 [--address ADDR] [--tasks K]

Each task renders a range of sample indices of every pixel (``lumos.render(scene,
samples=(a, b))``) and returns its partial film; the driver merges the films as they return.
The films' sums are exact integers, so the result is the single-process render bit for bit,
whatever the split, the order the tasks finish in and the machines they ran on. The scene's
description and the files it names (meshes, textures, profiles) go to the workers once, through
Ray's object store. A task whose worker dies, or that fails with an OSError or MemoryError, is
run again (Ray's retries): the image does not change. Ray is an optional dependency: ``pip install lumos[cluster]``. See
docs/long-renders.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import uuid
from collections.abc import Mapping
from typing import Any, Dict, List, Optional, Tuple, Union

from . import _render
from ._image import Image, write
from ._partial import Partial
from ._scene import Scene, builtin, builtins, load, load_dict

__all__ = ["render", "split", "main"]

#: Runs of a task whose worker dies, or that fails with an OSError or MemoryError (transient:
#: a full disk, a busy node), beyond the first (Ray's ``max_retries``). Other errors (a bad
#: scene) are raised at once.
RETRIES = 3

#: A film (with its AOV layers) larger than this many bytes is split into row bands, one film
#: per band, so that no worker holds the whole film (``tiles`` overrides it).
TILE_BYTES = 512 << 20

#: Bytes of a film per pixel and colour layer: its fixed-point sums and the developed image.
_FILM_BYTES_PER_PIXEL_LAYER = 36

#: With this environment variable naming a file, the first task to claim it (by creating it)
#: kills its own worker process halfway through its samples: how the tests check that a task
#: killed mid-way is retried and the image is unchanged.
TEST_KILL_ENV = "LUMOS_CLUSTER_TEST_KILL"


def _import_ray():
    try:
        import ray  # noqa: PLC0415 (optional dependency)
    except ImportError as e:
        raise ImportError("lumos.cluster needs Ray: pip install 'lumos[cluster]' (or pip install ray)") from e
    return ray


def split(spp: int, tasks: int) -> List[Tuple[int, int]]:
    """The sample indices 0..spp as ``tasks`` contiguous ranges of near-equal length (fewer when
    ``tasks`` > ``spp``)."""
    if spp < 1 or tasks < 1:
        raise ValueError(f"split: expected spp >= 1 and tasks >= 1, found {spp} and {tasks}")
    tasks = min(tasks, spp)
    bounds = [spp * i // tasks for i in range(tasks + 1)]
    return [(a, b) for a, b in zip(bounds, bounds[1:])]


def _as_scene(scene: Union[Scene, Mapping, str, "os.PathLike[str]"]) -> Scene:
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, Mapping):
        return load_dict(scene)
    text = os.fspath(scene)
    if not os.path.exists(text) and text in builtins():
        return Scene._create(builtin(text), f"<built-in {text}>", ".")
    return load(text)


def _files_of(desc: Any, base_dir: str) -> Dict[str, bytes]:
    """The files the description names (any string that is a file, relative to ``base_dir`` or
    absolute), by absolute path: what a worker on another machine needs beside the dict."""
    found: Dict[str, bytes] = {}

    def visit(value: Any) -> None:
        if isinstance(value, dict):
            for v in value.values():
                visit(v)
        elif isinstance(value, list):
            for v in value:
                visit(v)
        elif isinstance(value, str) and value and len(value) < 4096:
            path = os.path.abspath(os.path.join(base_dir, value))
            if path not in found and os.path.isfile(path):
                with open(path, "rb") as f:
                    found[path] = f.read()
                # An OBJ's MTL files and textures are named inside it: the folder's files go too.
                if path.lower().endswith(".obj"):
                    folder = os.path.dirname(path)
                    for name in os.listdir(folder):
                        other = os.path.join(folder, name)
                        if other not in found and os.path.isfile(other) and name.lower().rsplit(".", 1)[-1] in ("mtl", "png", "jpg", "jpeg", "exr", "hdr", "pfm"):
                            with open(other, "rb") as f:
                                found[other] = f.read()

    visit(desc)
    return found


# Scenes built in this worker process, by render key: a worker that runs several tasks of one
# render builds its scene (and BVH) once.
_WORKER_SCENES: Dict[str, Scene] = {}


def _worker_scene(payload: dict) -> Scene:
    key = payload["key"]
    scene = _WORKER_SCENES.get(key)
    if scene is None:
        # The files at their absolute paths mirrored under a private folder, so that the
        # description's relative names resolve there unchanged (and its identity is the same).
        root = tempfile.mkdtemp(prefix="lumos-cluster-")
        mirror = lambda p: os.path.join(root, os.path.abspath(p).lstrip(os.sep))  # noqa: E731
        for path, data in payload["files"].items():
            os.makedirs(os.path.dirname(mirror(path)), exist_ok=True)
            with open(mirror(path), "wb") as f:
                f.write(data)
        base = mirror(payload["base_dir"])
        os.makedirs(base, exist_ok=True)
        scene = Scene._create(payload["desc"], payload["label"], base)
        _WORKER_SCENES.clear()
        _WORKER_SCENES[key] = scene
    return scene


def _render_range(payload: dict, start: int, end: int, region: Optional[Tuple[int, int, int, int]], options: dict, kill_file: Optional[str]) -> bytes:
    """A Ray task: the partial film of samples start..end-1 (of the pixels of ``region``, or of
    the image), as the bytes of its EXR file."""
    scene = _worker_scene(payload)
    progress = None
    if kill_file:
        def progress(done: int, total: int) -> None:
            if done * 2 >= total:
                try:
                    os.close(os.open(kill_file, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
                except FileExistsError:
                    return
                os.kill(os.getpid(), 9)
    return _render.render(scene, samples=(start, end), region=region, progress=progress, **options).to_bytes()


class _Bar:
    """A progress line on stderr: tasks and samples merged."""

    def __init__(self, tasks: int, samples: int) -> None:
        self.tasks, self.samples, self.start = tasks, samples, time.monotonic()

    def __call__(self, tasks: int, samples: int) -> None:
        fraction = samples / self.samples
        bar = "#" * int(30 * fraction)
        sys.stderr.write(f"\rlumos.cluster: [{bar:<30}] {tasks}/{self.tasks} tasks, {100 * fraction:5.1f}% of the samples  {time.monotonic() - self.start:.1f} s")
        if tasks == self.tasks:
            sys.stderr.write("\n")
        sys.stderr.flush()


def render(
    scene: Union[Scene, Mapping, str, "os.PathLike[str]"],
    spp: Optional[int] = None,
    address: Optional[str] = None,
    tasks: Optional[int] = None,
    *,
    threads_per_task: int = 1,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    max_depth: Optional[int] = None,
    aovs: Any = (),
    spectral: Optional[bool] = None,
    sampler: Optional[str] = None,
    tiles: Optional[int] = None,
    progress: bool = False,
    partial: bool = False,
) -> Union[Image, Dict[str, Image], Partial]:
    """Renders ``scene`` on a Ray cluster: the image of ``lumos.render`` (and of ``lumos render``)
    with the same arguments, bit for bit.

    ``scene``: a :class:`lumos.Scene`, a dict, a scene file or a built-in scene's name.
    ``address``: the Ray cluster to use (``"auto"``, ``"ray://head:10001"``); None uses the Ray
    instance this process already started, or starts a local one with the machine's cores (and
    stops it after). ``tasks``: how many tasks to split the render into (default: four per task
    slot, for balance); each takes ``threads_per_task`` cores. ``tiles``: how many row bands
    of the image each sample range is split into, so that a worker holds only its band's film
    (default: 1, or enough bands to keep each film under :data:`TILE_BYTES`; not with bdpt,
    whose light tracing reaches every pixel). ``progress``: a progress line on stderr.
    ``partial``: return the merged :class:`lumos.Partial` instead of the image. The other
    arguments are :func:`lumos.render`'s. Failed tasks are retried (:data:`RETRIES` times).
    """
    ray = _import_ray()
    if threads_per_task < 1:
        raise ValueError(f"threads_per_task: expected at least 1, found {threads_per_task}")
    scene = _as_scene(scene)
    spp = int(spp if spp is not None else scene.info["spp"])
    started = False
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False) if address else ray.init(include_dashboard=False, log_to_driver=False, configure_logging=False)
        started = True
    info = scene.info
    width, height = info["width"], info["height"]
    layers = 1 + (len(_render.AOV_NAMES) if _render._aov_list(aovs) else 0)
    if tiles is None:
        tiles = 1 if (integrator or info["integrator"]) == "bdpt" else -(-width * height * layers * _FILM_BYTES_PER_PIXEL_LAYER // TILE_BYTES)
    if not 1 <= tiles <= height:
        raise ValueError(f"tiles: expected 1 to {height} row bands, found {tiles}")
    if tiles > 1 and (integrator or info["integrator"]) == "bdpt":
        raise ValueError("tiles: bdpt's light tracing reaches every pixel, so its film cannot be split into tiles")
    rows = [height * i // tiles for i in range(tiles + 1)]
    bands = [None] if tiles == 1 else [(0, y0, width, y1) for y0, y1 in zip(rows, rows[1:])]
    try:
        slots = max(1, int(ray.cluster_resources().get("CPU", 1)) // threads_per_task)
        ranges = split(spp, max(1, (tasks if tasks is not None else 4 * slots) // len(bands)))
        desc = scene.to_dict()
        payload = {"key": uuid.uuid4().hex, "desc": desc, "label": scene._label, "base_dir": os.path.abspath(scene._base_dir), "files": _files_of(desc, scene._base_dir)}
        payload_ref = ray.put(payload)
        options = {"spp": spp, "integrator": integrator, "seed": seed, "max_depth": max_depth, "aovs": aovs, "spectral": spectral, "sampler": sampler, "threads": threads_per_task}
        task = ray.remote(num_cpus=threads_per_task, max_retries=RETRIES, retry_exceptions=[OSError, MemoryError])(_render_range)
        kill_file = os.environ.get(TEST_KILL_ENV)
        band_of = {}
        pending = []
        for b, band in enumerate(bands):
            for a, z in ranges:
                ref = task.remote(payload_ref, a, z, band, options, kill_file)
                band_of[ref] = b
                pending.append(ref)
        bar = _Bar(len(pending), spp * len(bands)) if progress else None
        # Each band's sample ranges merged as they return; the bands then joined top to bottom.
        merged: List[Optional[Partial]] = [None] * len(bands)
        finished = 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            part = Partial.from_bytes(ray.get(ready[0]))
            b = band_of.pop(ready[0])
            if merged[b] is None:
                merged[b] = part
            else:
                merged[b] += part
            finished += 1
            if bar:
                bar(finished, sum(m.count for m in merged if m is not None))
    finally:
        if started:
            ray.shutdown()
    total = merged[0]
    for band in merged[1:]:
        total += band
    assert total is not None
    if partial:
        return total
    image = total.image
    names = _render._aov_list(aovs)
    if not names:
        return image
    layers = total.aovs()
    return {"image": image, **{n: layers[n] for n in names}}


def main(argv: Optional[List[str]] = None) -> int:
    """``python -m lumos.cluster render SCENE -o OUT --spp N [--address ADDR] [--tasks K]``."""
    parser = argparse.ArgumentParser(prog="python -m lumos.cluster", description="Render a lumos scene across a Ray cluster (bit for bit the single-process render).")
    commands = parser.add_subparsers(dest="command", required=True)
    r = commands.add_parser("render", help="render a scene file or built-in scene")
    r.add_argument("scene", help="scene file (.json, Mitsuba .xml, glTF) or built-in scene name")
    r.add_argument("-o", "--output", required=True, help="output image (.exr, .pfm, .png, .hdr); with --partial a partial film (.exr)")
    r.add_argument("--spp", type=int, help="samples per pixel (default: the scene's)")
    r.add_argument("--address", help="Ray cluster address (default: start a local Ray instance with this machine's cores)")
    r.add_argument("--tasks", type=int, help="number of sample ranges (default: four per task slot)")
    r.add_argument("--threads-per-task", type=int, default=1, help="cores each task takes (default 1)")
    r.add_argument("--tiles", type=int, help="row bands per sample range, for films too large for one worker (default: as needed)")
    r.add_argument("--integrator", choices=["local", "whitted", "path", "bdpt"])
    r.add_argument("--seed", type=int)
    r.add_argument("--max-depth", type=int)
    r.add_argument("--aov", default="", help="comma-separated AOVs, written as <out>.<name>.<ext>")
    r.add_argument("--partial", action="store_true", help="write the merged partial film instead of the image")
    r.add_argument("-q", "--quiet", action="store_true")
    args = parser.parse_args(argv)
    names = [a for a in args.aov.split(",") if a]
    start = time.monotonic()
    try:
        result = render(args.scene, spp=args.spp, address=args.address, tasks=args.tasks, threads_per_task=args.threads_per_task, tiles=args.tiles,
                        integrator=args.integrator, seed=args.seed, max_depth=args.max_depth, aovs=names, progress=not args.quiet, partial=args.partial)
    except (ValueError, OSError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.partial:
        result.save(args.output)
    else:
        images = result if isinstance(result, dict) else {"image": result}
        write(args.output, images["image"])
        stem, ext = os.path.splitext(args.output)
        for n in names:
            write(f"{stem}.{n}{ext}", images[n])
    if not args.quiet:
        print(f"{args.output}: rendered on Ray in {time.monotonic() - start:.2f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
