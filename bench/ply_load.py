#!/usr/bin/env python3
"""Mesh loading speed: a 10M-triangle binary PLY vs the same mesh as OBJ (issue #7).

Writes once to target/bench/ply-bench: a 2237x2237-vertex height-field grid (about 10M
triangles) as binary_little_endian PLY (float x y z, uchar-count int vertex_indices) and
as OBJ; then times
  1. the loaders alone (`cargo run --release -p lumos-scene --example mesh_load`), and
  2. `lumos` loading a scene with each (scene = file load + BVH build), rendering 1 spp at 8x8.
Usage: python3 bench/ply_load.py [--triangles N]
"""
import argparse, os, re, subprocess, sys, time
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "target", "bench", "ply-bench")


def grid(n):
    """n x n vertices over [-1, 1]^2 with a bump, 2 (n-1)^2 triangles."""
    u = np.linspace(-1.0, 1.0, n, dtype=np.float32)
    x, z = np.meshgrid(u, u)
    y = 0.2 * np.sin(6 * x) * np.cos(6 * z)
    pos = np.stack([x, y, z], axis=-1).reshape(-1, 3).astype("<f4")
    i = np.arange(n - 1)
    a = (i[None, :] + n * i[:, None]).reshape(-1)
    tri = np.concatenate([np.stack([a, a + n, a + n + 1], -1), np.stack([a, a + n + 1, a + 1], -1)]).astype("<i4")
    return pos, tri


def write(pos, tri, ply, obj):
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(pos)}\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {len(tri)}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    faces = np.zeros(len(tri), dtype=np.dtype([("n", "u1"), ("i", "<i4", (3,))]))
    faces["n"], faces["i"] = 3, tri
    with open(ply, "wb") as f:
        f.write(header)
        f.write(pos.tobytes())
        f.write(faces.tobytes())
    with open(obj, "w") as f:
        np.savetxt(f, pos, fmt="v %.7g %.7g %.7g")
        np.savetxt(f, tri + 1, fmt="f %d %d %d")


def scene(mesh):
    return ('{"film": {"width": 8, "height": 8}, "camera": {"type": "perspective", "position": [0, 2, 3], "look_at": [0, 0, 0], "fov": 40},'
            ' "render": {"integrator": "local", "spp": 1}, "lights": [{"type": "directional", "direction": [0, -1, 0], "intensity": 1}],'
            f' "objects": [{{"shape": "mesh", "file": "{mesh}", "material": {{"type": "diffuse"}}}}]}}')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--triangles", type=float, default=10e6)
    args = ap.parse_args()
    n = int(round((args.triangles / 2) ** 0.5)) + 1
    os.makedirs(OUT, exist_ok=True)
    ply, obj = f"{OUT}/grid{n}.ply", f"{OUT}/grid{n}.obj"
    if not (os.path.exists(ply) and os.path.exists(obj)):
        t = time.time()
        write(*grid(n), ply, obj)
        print(f"wrote {ply} and {obj} in {time.time() - t:.1f} s", file=sys.stderr)
    env = dict(os.environ, CARGO_BUILD_JOBS=os.environ.get("CARGO_BUILD_JOBS", "1"))
    for target in (["-p", "lumos-cli"], ["-p", "lumos-scene", "--example", "mesh_load"]):
        subprocess.run(["cargo", "build", "--release", "-q", *target], cwd=ROOT, env=env, check=True)
    loader = os.path.join(ROOT, "target/release/examples/mesh_load")
    lumos = os.path.join(ROOT, "target/release/lumos")
    print(f"| file | size (MB) | loader alone (s) | lumos scene: load + BVH (s) |\n|---|---|---|---|")
    for mesh in (ply, obj):
        load = subprocess.run([loader, mesh], capture_output=True, text=True, check=True).stdout.strip()
        loader_s = float(re.search(r"loaded in ([0-9.]+) s", load).group(1))
        tris = re.search(r"(\d+) triangles", load).group(1)
        path = f"{OUT}/scene-{os.path.basename(mesh)}.json"
        with open(path, "w") as f:
            f.write(scene(os.path.basename(mesh)))
        r = subprocess.run([lumos, "render", path, "-o", f"{OUT}/out.exr", "--threads", "2"], capture_output=True, text=True, check=True)
        scene_s = float(re.search(r"scene ([0-9.]+) s", r.stderr).group(1))
        print(f"| {os.path.basename(mesh)} ({tris} triangles) | {os.path.getsize(mesh) / 1e6:.0f} | {loader_s:.2f} | {scene_s:.2f} |")


if __name__ == "__main__":
    main()
