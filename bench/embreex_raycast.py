#!/usr/bin/env python3
"""Embree 4 through PyPI's `embreex` on the mesh and rays of `lumos-raycast gen` (issue #5).

    embreex_raycast.py DIR RAYS OUT THREADS

Builds an embreex scene over DIR/mesh.bin, traces the RAYS file closest-hit (embreex's
`EmbreeScene.run`, which calls rtcIntersect1 once per ray and releases the GIL, so THREADS
Python threads each trace a contiguous share), writes per ray f32 t (∞ on a miss) and u32
triangle index (u32::MAX on a miss) to OUT, and prints one JSON line like `lumos-raycast
trace`. Needs numpy and embreex (a venv: `python3 -m venv target/bench/embreex-venv &&
target/bench/embreex-venv/bin/pip install embreex numpy`); bench/raycast.py runs it with that venv.
"""
import json, struct, sys, threading, time

import numpy as np
import embreex.mesh_construction as mc
import embreex.rtcore_scene as rs


def read_mesh(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"LMSH":
        sys.exit("%s: not a lumos-raycast mesh" % path)
    nv, nt = struct.unpack_from("<II", data, 4)
    v = np.frombuffer(data, dtype="<f4", count=3 * nv, offset=12).reshape(nv, 3)
    i = np.frombuffer(data, dtype="<u4", count=3 * nt, offset=12 + 12 * nv).reshape(nt, 3).astype(np.int32)
    return v, i


def read_rays(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"LRAY":
        sys.exit("%s: not a lumos-raycast ray file" % path)
    (n,) = struct.unpack_from("<I", data, 4)
    r = np.frombuffer(data, dtype="<f4", count=6 * n, offset=8).reshape(n, 6)
    return np.ascontiguousarray(r[:, :3]), np.ascontiguousarray(r[:, 3:])


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    dir_, rays_path, out, threads = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    v, idx = read_mesh(dir_ + "/mesh.bin")
    o, d = read_rays(rays_path)
    t0 = time.perf_counter()
    scene = rs.EmbreeScene()
    mc.TriangleMesh(scene=scene, vertices=v, indices=idx)
    # The BVH is built on the first query (the scene commits lazily): trace one ray to time it.
    scene.run(o[:1], d[:1], output=1)
    build_s = time.perf_counter() - t0
    n = len(o)
    t = np.full(n, np.inf, dtype=np.float32)
    prim = np.full(n, 0xFFFFFFFF, dtype=np.uint32)
    bounds = [n * k // threads for k in range(threads + 1)]

    def work(a, b):
        r = scene.run(o[a:b], d[a:b], output=1)
        hit = r["geomID"] >= 0
        t[a:b] = np.where(hit, r["tfar"], np.inf)
        prim[a:b] = np.where(hit, r["primID"].astype(np.uint32), 0xFFFFFFFF)

    t1 = time.perf_counter()
    workers = [threading.Thread(target=work, args=(bounds[k], bounds[k + 1])) for k in range(threads)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    trace_s = time.perf_counter() - t1
    rec = np.empty(n, dtype=[("t", "<f4"), ("p", "<u4")])
    rec["t"], rec["p"] = t, prim
    rec.tofile(out)
    print(json.dumps({"build_s": round(build_s, 4), "trace_s": round(trace_s, 4), "mrays_per_s": round(n / trace_s / 1e6, 3), "hits": int((prim != 0xFFFFFFFF).sum()), "triangles": len(idx)}))


if __name__ == "__main__":
    main()
