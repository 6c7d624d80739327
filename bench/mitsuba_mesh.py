#!/usr/bin/env python3
"""A 1M-triangle mesh on a diffuse floor under an area light: Mitsuba 3 and lumos (issue #5).

Writes the scene once (in --data, default target/bench/mesh-scene): a bumpy UV sphere of about
1M triangles (the surface of bench/raycast's mesh) as mesh.obj, and scene.json, the lumos scene
that references it: the mesh (diffuse 0.7, 0.6, 0.5, flat shaded) above a diffuse floor quad
(0.5), lit by an emissive quad, black background. Mitsuba renders the same scene from a dict
translated from scene.json (bench/mitsuba_cornell.py's translation; the OBJ with
`face_normals`, as lumos shades meshes without normals flat). A converged reference is rendered
once with Mitsuba (--ref-spp, default 4096) and cached in the data folder. Then both render at
--spp (default 256), 256x256, path tracing (Mitsuba max_depth 8 = lumos --max-depth 7), on
--threads threads, and the script prints a Markdown table: scene load, render and wall times,
samples/s, RMSE against the reference, and the speed ratio.

Setup and environment as bench/mitsuba_cornell.py (its docstring); run from the repository
root: python3 bench/mitsuba_mesh.py [--spp 256] [--ref-spp 4096]
"""
import argparse, json, os, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_cornell as mc  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZE = 256


def write_scene(data):
    """mesh.obj and scene.json in `data` (kept: the OBJ takes a few seconds to write)."""
    import numpy as np
    obj, js = os.path.join(data, "mesh.obj"), os.path.join(data, "scene.json")
    if not os.path.exists(obj):
        rings = 500
        segs = 2 * rings
        th = np.linspace(0.0, np.pi, rings + 1)[:, None]
        ph = np.linspace(0.0, 2 * np.pi, segs + 1)[None, :]
        r = 1.0 + 0.06 * np.sin(7 * th) * np.sin(9 * ph) + 0.02 * np.sin(23 * th + 17 * ph)
        x, y, z = r * np.sin(th) * np.cos(ph), r * np.cos(th) + 1.1, r * np.sin(th) * np.sin(ph)
        v = np.stack([x, y, z], axis=-1).reshape(-1, 3)
        i = np.arange((rings + 1) * (segs + 1)).reshape(rings + 1, segs + 1)
        a, b, c, d = i[:-1, :-1], i[1:, :-1], i[1:, 1:], i[:-1, 1:]
        # Counter-clockwise seen from outside (y is the polar axis here).
        tris = np.concatenate([np.stack([a, c, b], -1)[1:].reshape(-1, 3), np.stack([a, d, c], -1)[:-1].reshape(-1, 3)])
        tmp = obj + ".tmp"
        with open(tmp, "w") as f:
            f.write("".join("v %.6f %.6f %.6f\n" % tuple(p) for p in v))
            f.write("".join("f %d %d %d\n" % tuple(t) for t in tris + 1))
        os.replace(tmp, obj)
    scene = {
        "film": {"width": SIZE, "height": SIZE, "filter": "box"},
        "camera": {"type": "perspective", "position": [0, 1.8, 4.8], "look_at": [0, 0.9, 0], "fov": 40},
        "render": {"integrator": "path", "spp": 64, "max_depth": 7},
        "materials": {"floor": {"type": "diffuse", "reflectance": 0.5},
                      "mesh": {"type": "diffuse", "reflectance": [0.7, 0.6, 0.5]},
                      "light": {"type": "diffuse", "reflectance": 0, "emission": 12}},
        "objects": [
            {"shape": "quad", "origin": [-6, 0, 6], "edge_u": [12, 0, 0], "edge_v": [0, 0, -12], "material": "floor"},
            {"shape": "mesh", "file": obj, "material": "mesh"},
            {"shape": "quad", "origin": [-0.5, 3.6, -0.5], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2], "material": "light"},
        ],
    }
    with open(js, "w") as f:
        json.dump(scene, f, indent=1)
    return js, scene


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--data", default=os.path.join(ROOT, "target", "bench", "mesh-scene"))
    ap.add_argument("--venv", default=os.environ.get("MITSUBA_VENV", os.path.join(ROOT, "target", "bench", "mitsuba-venv")))
    a = ap.parse_args()
    a.mitsuba_depth, a.warmup_spp, a.no_warmup = 8, 16, False
    if not os.access(mc.LUMOS, os.X_OK):
        sys.exit(f"{mc.LUMOS} not found: build it first with `cargo build --release -p lumos-cli`")
    mc.ensure_env(a)
    import numpy as np
    import mitsuba as mi
    os.makedirs(a.data, exist_ok=True)
    js, scene = write_scene(a.data)
    ref_path = os.path.join(a.data, "reference-%d.npy" % a.ref_spp)
    if not os.path.exists(ref_path):
        print(f"rendering the {a.ref_spp}-spp Mitsuba reference (once) ...", file=sys.stderr)
        spp = a.spp
        a.spp = a.ref_spp
        np.save(ref_path, mc.render_mitsuba(a, scene)["img"])
        a.spp = spp
    ref = np.load(ref_path)
    print(f"{SIZE}x{SIZE}, {a.spp} spp, {a.threads} threads; rendering with Mitsuba ...", file=sys.stderr)
    ms = mc.render_mitsuba(a, scene)
    print("rendering with lumos ...", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="lumos-mesh-") as tmp:
        mc.SCENE = js
        lu = mc.render_lumos(a, os.path.join(tmp, "lumos.pfm"))
        samples = SIZE * SIZE * a.spp
        for r in (ms, lu):
            r["sps"] = samples / r["render"]
            r["rmse"] = mc.rmse(r["img"], ref)
            r["mean"] = float(r["img"].mean())
        print("rendering with lumos at Mitsuba's RMSE ...", file=sys.stderr)
        eq = mc.equal_rmse(a, ms["rmse"], ref, lu, os.path.join(tmp, "lumos-eq.pfm"))
    f3 = lambda x: f"{x:.3f}"
    tris = sum(1 for line in open(os.path.join(a.data, "mesh.obj")) if line.startswith("f "))
    print(f"\n### {tris:,}-triangle mesh on a floor under an area light, {SIZE}x{SIZE}, {a.spp} spp, {a.threads} threads, path (Mitsuba max_depth 8)\n")
    print("| renderer | variant | scene load (s) | render (s) | wall time (s) | samples/s | CPU use (cores) | RMSE vs reference | image mean |")
    print("|---|---|---|---|---|---|---|---|---|")
    print(f"| Mitsuba {mi.__version__} | {ms['variant']} | {f3(ms['load'])} | {f3(ms['render'])} | {f3(ms['wall'])} | "
          f"{ms['sps'] / 1e6:.2f} M | {ms['cpu_util']:.2f} | {ms['rmse']:.5f} | {ms['mean']:.5f} |")
    print(f"| lumos | {lu['variant']} | – | {f3(lu['render'])} | {f3(lu['wall'])} | {lu['sps'] / 1e6:.2f} M | "
          f"{lu['cpu_util']:.2f} | {lu['rmse']:.5f} | {lu['mean']:.5f} |")
    print(f"| reference | Mitsuba {mi.__version__}, {a.ref_spp} spp | | | | | | 0 | {float(ref.mean()):.5f} |")
    print(f"\nlumos/Mitsuba speed (samples/s): **{lu['sps'] / ms['sps']:.2f}x**; wall time (load + render) Mitsuba/lumos:"
          f" {ms['wall'] / lu['wall']:.2f}x. lumos's wall time includes parsing the OBJ and building the BVH"
          f" (its render time is the render alone).")
    mc.print_equal_rmse(ms, eq, a.spp)
    print(f"lumos image mean within {100 * abs(lu['mean'] / float(ref.mean()) - 1):.2f}% of the reference mean,"
          f" Mitsuba within {100 * abs(ms['mean'] / float(ref.mean()) - 1):.2f}%.")


if __name__ == "__main__":
    main()
