#!/usr/bin/env python3
"""Scaling of the lumos core (issue #5): time per ray and memory per triangle against mesh size,
and time per path-traced sample against the number of emissive triangles.

Also the render loop's speed-up from 1 to --threads threads.

1. Meshes of 10k, 100k, 1M and 10M triangles (the bumpy sphere of `lumos-raycast gen`), 1M
   incoherent rays each, closest hit on --threads threads: ns per ray (it should grow like
   log n) and bytes per triangle of the acceleration structure and the tables.
2. A diffuse floor lit from above by a ceiling made of N emissive triangles (N = 10 … 100k,
   the same total area and power), rendered with `path`: time per sample. Light selection is a
   CDF over the triangles' powers, so the time may grow like log N only.

Run from the repository root: python3 bench/scaling.py  (builds the release binaries itself).
bench/run.py includes its section in docs/benchmarks.md.
"""
import argparse, json, math, os, re, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RAYCAST = os.path.join(ROOT, "target", "release", "lumos-raycast")
LUMOS = os.path.join(ROOT, "target", "release", "lumos")
SUMMARY = re.compile(r"render ([\d.]+) s, ([\d.]+) M samples/s")


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def emissive_scene(n_target, path):
    """A 2×2 ceiling of ~n_target emissive triangles over a diffuse floor."""
    k = max(1, int(round(math.sqrt(n_target / 2))))
    pos, idx = [], []
    for j in range(k + 1):
        for i in range(k + 1):
            pos += [-1 + 2 * i / k, 1.0, -1 + 2 * j / k]
    for j in range(k):
        for i in range(k):
            a = j * (k + 1) + i
            b = a + k + 1
            idx += [a, a + 1, b, a + 1, b + 1, b]
    scene = {
        "film": {"width": 256, "height": 256},
        "camera": {"type": "perspective", "position": [0, 0, 3.5], "look_at": [0, 0, 0], "fov": 40},
        "render": {"integrator": "path", "spp": 64, "max_depth": 4, "seed": 0},
        "materials": {"floor": {"type": "diffuse", "reflectance": 0.7},
                      "light": {"type": "diffuse", "reflectance": 0.0, "emission": [4, 4, 4]}},
        "lights": [],
        "objects": [
            {"shape": "quad", "origin": [-3, -1, 3], "edge_u": [6, 0, 0], "edge_v": [0, 0, -6], "material": "floor"},
            {"shape": "mesh", "positions": pos, "indices": idx, "material": "light"},
        ],
    }
    with open(path, "w") as f:
        json.dump(scene, f)
    return len(idx) // 3


def section(threads, data):
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "lumos-bench", "-p", "lumos-cli"], cwd=ROOT, check=True)
    s = ["## Scaling (issue #5)\n",
         "Rerun with `python3 bench/scaling.py` (also part of `python3 bench/run.py`); %d threads.\n" % threads,
         "| triangles | BVH build (s) | ns per incoherent ray | M rays/s | acceleration structure (bytes/triangle) | all per-triangle data (bytes/triangle) |",
         "|---:|---:|---:|---:|---:|---:|"]
    ns, per_tri = [], []
    for n in (10_000, 100_000, 1_000_000, 10_000_000):
        d = os.path.join(data, "mesh-%d" % n)
        if not os.path.exists(os.path.join(d, "incoherent.rays")):
            run_json([RAYCAST, "gen", d, str(n), "1000000"])
        r = run_json([RAYCAST, "trace", d, os.path.join(d, "incoherent.rays"), os.path.join(d, "hits"), str(threads)])
        tris = r["triangles"]
        ns.append(threads * 1e3 / r["mrays_per_s"])
        per_tri.append(r["bvh_bytes"] / tris)
        s.append("| %s | %.3f | %.0f | %.2f | %.1f | %.1f |" % (format(tris, ","), r["build_s"], threads * 1e3 / r["mrays_per_s"], r["mrays_per_s"], r["bvh_bytes"] / tris, (r["bvh_bytes"] + r["mesh_bytes"] + r["table_bytes"]) / tris))
    s.append("\nns per ray = threads / throughput (the time one thread spends on a ray). From 10k to 10M triangles log n grows 1.75×, the time per ray %.1f×: past the caches (nodes and leaf blocks take about %.0f bytes a triangle, %.0f MB at 10M triangles) more of the levels of the tree are cache misses; from 2^17 nodes on (the 10M-triangle mesh, not the 1M one) the nodes are quantised, 128 bytes instead of 224 (bench/raycast_cache.py counts the misses).\n" % (ns[-1] / ns[0], per_tri[-1], per_tri[-1] * 1e7 / 1e6))
    s += ["| emissive triangles | render (s) | M samples/s | µs per sample (per thread) |", "|---:|---:|---:|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        for n in (10, 100, 1_000, 10_000, 100_000):
            path = os.path.join(tmp, "emitters-%d.json" % n)
            real = emissive_scene(n, path)
            p = subprocess.run([LUMOS, "render", path, "-o", os.path.join(tmp, "out.pfm"), "--threads", str(threads)], capture_output=True, text=True, check=True)
            m = SUMMARY.search(p.stderr)
            render, msps = float(m.group(1)), float(m.group(2))
            s.append("| %s | %.3f | %.2f | %.2f |" % (format(real, ","), render, msps, threads / msps))
    s.append("\nThe ceiling keeps its area and power as it is split into more triangles (256², 64 spp, `path`, depth 4). Light selection is one CDF lookup (binary search) per sample, then one more for the triangle within the light.\n")
    s += ["", "| scene | 1 thread (M samples/s) | %d threads (M samples/s) | speed-up |" % threads, "|---|---:|---:|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in (("Cornell box, `path`, 64 spp", ["cornell-box", "--spp", "64"]), ("`whitted` scene, 16 spp", ["whitted"])):
            rates = []
            for t in (1, threads):
                p = subprocess.run([LUMOS, "render", *args, "-o", os.path.join(tmp, "out.pfm"), "--threads", str(t)], capture_output=True, text=True, check=True)
                rates.append(float(SUMMARY.search(p.stderr).group(2)))
            s.append("| %s | %.2f | %.2f | %.2f× |" % (name, rates[0], rates[1], rates[1] / rates[0]))
    s.append("\nThread scaling of the render loop (one 16×16 tile per rayon task; target of issue #5: ≥ 1.85× from 1 to 2 threads).\n")
    return "\n".join(s)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--data", default=os.path.join(ROOT, "target", "bench", "raycast"))
    a = ap.parse_args()
    os.makedirs(a.data, exist_ok=True)
    print(section(a.threads, a.data))


if __name__ == "__main__":
    sys.exit(main())
