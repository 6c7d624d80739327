#!/usr/bin/env python3
"""bdpt's speed: against `path` on the Cornell box, and against Mitsuba 3's particle tracer
(`ptracer`, llvm_ad_rgb) on caustic scenes, each pair measured in the same run.

Efficiency = 1 / (render time × MSE against a converged reference), at each of the sample
counts users render with; the ratio of two renderers' efficiencies is how much faster one
reaches a given error (equal-time RMSE follows from it: RMSE ∝ 1/√time for both).

1. Cornell box (tests/data/cornell-box.json, lumos --max-depth 7 = Mitsuba 8): lumos `bdpt`
   against lumos `path`, RMSE against the repository's Mitsuba reference (16384 spp), over the
   whole image and over the pixels more than 3 px from any pixel whose reference exceeds 1 (the
   lamp and its edge: issue #20's mask). There the two references differ by more than noise
   (lumos's lamp edge is not Mitsuba's, pixel for pixel), an error both renderers share that
   hides their difference; so the whole image is also measured against lumos's own reference:
   `path` at --ref-spp, in two halves of different seeds whose difference estimates the
   reference's noise (subtracted). The target of issue #17: bdpt reaches path's RMSE in at
   most 2× its time, i.e. efficiency(bdpt) / efficiency(path) ≥ 0.5.
2. `caustic` (a point light through a glass ball onto a floor) and `mirrored-lamp` (a point
   light beside a mirror) at 160 × 120, bench variants of the built-in scenes with the
   materials both renderers share (diffuse, mirror, glass): lumos `bdpt` against Mitsuba
   `ptracer`, and `path` for the record (it cannot converge there: its RMSE stalls at the light
   it misses). The reference is lumos bdpt at --ref-spp (default 16384); the image means of
   Mitsuba and lumos are printed against it, so a mistranslated scene shows. The pixels that
   see the mirror or the glass directly are left out: the particle tracer joins light paths
   to the camera only, so it cannot render what is seen in a mirror or through glass.

Setup: the Mitsuba venv of bench/mitsuba_cornell.py (target/bench/mitsuba-venv), and
`cargo build --release -p lumos-cli`. Run from the repository root:

    python3 bench/bdpt.py [--spp 16,64,256,1024] [--threads 2] [--ref-spp 16384] [--only cornell|caustic|mirrored-lamp]

Timing: lumos = the render time of its summary line (scene load is milliseconds here); Mitsuba
= mi.render after a warm-up render of the same scene (JIT kernels compiled and cached).
"""
import argparse, json, os, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_cornell as mc  # noqa: E402  (read_pfm, ensure_env, the scene translation's helpers)

ROOT = mc.ROOT
LUMOS = mc.LUMOS


def lumos_scene(name):
    """The bench variant of a built-in scene: 160 × 120, materials both renderers have."""
    if name == "caustic":
        return json.load(open(os.path.join(ROOT, "scenes", "caustic.json"))) | {"film": {"width": 160, "height": 120}}
    if name == "mirrored-lamp":
        s = json.load(open(os.path.join(ROOT, "scenes", "mirrored-lamp.json")))
        s["film"] = {"width": 160, "height": 120}
        s["materials"]["floor"] = {"type": "diffuse", "reflectance": 0.6}
        s["materials"]["red"] = {"type": "diffuse", "reflectance": [0.7, 0.12, 0.1]}
        s["objects"] = [o for o in s["objects"] if o["shape"] != "box"]  # the frame: a box
        return s
    raise ValueError(name)


def mitsuba_dict(mi, scene, integrator, spp):
    """Mitsuba scene for the bench variants: quads, spheres, diffuse/mirror/dielectric, point lights."""
    film, cam = scene["film"], scene["camera"]
    T = mi.ScalarTransform4f
    d = {
        "type": "scene",
        "integrator": integrator,
        "sensor": {
            "type": "perspective", "fov": float(cam["fov"]), "fov_axis": "y",
            "to_world": T().look_at(origin=cam["position"], target=cam["look_at"], up=cam.get("up", [0, 1, 0])),
            "film": {"type": "hdrfilm", "width": film["width"], "height": film["height"], "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    bg = scene.get("background", 0)
    if (bg if isinstance(bg, (int, float)) else max(bg)) > 0:
        d["background"] = {"type": "constant", "radiance": mc.rgb(bg)}
    for i, light in enumerate(scene.get("lights", [])):
        if light["type"] != "point":
            sys.exit(f"light {light['type']} not translated")
        # lumos's point light of intensity I radiates π·I W/sr.
        i_rgb = mc.rgb(light["intensity"])
        i_rgb["value"] = [3.141592653589793 * v for v in i_rgb["value"]]
        d[f"light{i}"] = {"type": "point", "position": light["position"], "intensity": i_rgb}
    mats = scene.get("materials", {})
    for i, obj in enumerate(scene["objects"]):
        m = obj["material"]
        m = mats[m] if isinstance(m, str) else m
        if obj["shape"] == "quad":
            o, u, v = obj["origin"], obj["edge_u"], obj["edge_v"]
            c = mc.add(o, mc.mul(mc.add(u, v), 0.5))
            n = mc.normalize(mc.cross(u, v))
            shape = {"type": "rectangle", "to_world": T([[u[r] / 2, v[r] / 2, n[r], c[r]] for r in range(3)] + [[0, 0, 0, 1]])}
        elif obj["shape"] == "sphere":
            shape = {"type": "sphere", "center": obj["center"], "radius": obj["radius"]}
        else:
            sys.exit(f"shape {obj['shape']} not translated")
        kind = m.get("type", "diffuse")
        # lumos shades both sides of a surface; Mitsuba's diffuse and conductor only the front.
        if kind == "diffuse":
            shape["bsdf"] = {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": mc.rgb(m.get("reflectance", 0.5))}}
        elif kind == "mirror":
            shape["bsdf"] = {"type": "twosided", "bsdf": {"type": "conductor", "material": "none", "specular_reflectance": mc.rgb(m.get("reflectance", 1.0))}}
        elif kind == "dielectric":
            shape["bsdf"] = {"type": "dielectric", "int_ior": float(m.get("ior", 1.5)), "ext_ior": 1.0}
        else:
            sys.exit(f"material {kind} not translated")
        d[f"shape{i}"] = shape
    return d


def run_lumos(scene_file, integrator, spp, depth, threads, seed, out):
    cmd = [LUMOS, "render", scene_file, "--integrator", integrator, "--spp", str(spp), "--max-depth", str(depth),
           "--threads", str(threads), "--seed", str(seed), "-o", out]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"lumos failed: {' '.join(cmd)}\n{p.stderr}")
    return float(mc.SUMMARY.search(p.stderr)[1]), mc.read_pfm(out)


def masks(ref):
    """All pixels, and those more than 3 px from any pixel whose reference exceeds 1."""
    import numpy as np
    bright = ref.max(axis=2) > 1
    near = bright.copy()
    for dy in range(-3, 4):
        for dx in range(-3, 4):
            near |= np.roll(np.roll(bright, dy, 0), dx, 1)
    return np.ones(bright.shape, bool), ~near


def delta_mask(scene, tmp):
    """The pixels whose camera ray first meets a mirror or glass (lumos `local` of the scene with
    those surfaces emitting and all else black): there Mitsuba's particle tracer cannot see
    (L … S+ E), so the comparison with it leaves them out."""
    s = json.loads(json.dumps(scene))
    s["lights"], s["background"] = [], 0
    s["render"] = {"integrator": "local", "spp": 16}
    mats = s.get("materials", {})
    for o in s["objects"]:
        m = o["material"]
        m = mats[m] if isinstance(m, str) else m
        o["material"] = {"type": "emitter", "radiance": 1, "two_sided": True} if m.get("type") in ("mirror", "dielectric") else {"type": "diffuse", "reflectance": 0}
    s.pop("materials", None)
    f = os.path.join(tmp, "mask.json")
    json.dump(s, open(f, "w"))
    _, img = run_lumos(f, "local", 16, 0, 2, 0, os.path.join(tmp, "mask.pfm"))
    return img.max(axis=2) <= 0


def mse(img, ref, mask):
    import numpy as np
    return float(np.mean(((img - ref) ** 2)[mask]))


def cornell(a, tmp):
    import numpy as np
    ref = mc.read_pfm(mc.REF)
    # The reference's own noise: 1/16 of a 1024-spp render's variance (16384 spp), subtracted
    # from every MSE (issue #20's method).
    ref_var = mc.read_pfm(mc.REF_VAR) / 16.0
    whole, away = masks(ref)
    # lumos's own reference: path at ref_spp in two halves; (A − B)²/4 estimates the variance
    # of their mean, per pixel.
    halves = []
    for seed in (1001, 1002):
        f = os.path.join(ROOT, "target", "bench", f"cornell-path-{a.ref_spp // 2}-seed{seed}.pfm")
        if not os.path.exists(f):
            print(f"(making lumos's reference: path, {a.ref_spp // 2} spp, seed {seed})", file=sys.stderr, flush=True)
            run_lumos(mc.SCENE, "path", a.ref_spp // 2, 7, a.threads, seed, f)
        halves.append(mc.read_pfm(f))
    own_ref = (halves[0] + halves[1]) / 2
    own_noise = float(np.mean((halves[0] - halves[1]) ** 2) / 4)
    print("\n### Cornell box, 256 × 256: bdpt against path (lumos, --max-depth 7)\n")
    print("RMSE against Mitsuba's 16384-spp reference, its own variance subtracted; \"away\": more than 3 px from any pixel whose reference exceeds 1; "
          f"\"own\": the whole image against lumos path at {a.ref_spp} spp (two seeds; their noise subtracted).\n")
    print("| spp | path (s) | bdpt (s) | time ratio | RMSE path | RMSE bdpt | efficiency bdpt/path (whole) | RMSE path, away from the lamp | RMSE bdpt, away | efficiency bdpt/path (away) | RMSE path, own ref | RMSE bdpt, own ref | efficiency bdpt/path (whole, own ref) |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    ratios = []
    for spp in a.spp:
        tp, ip = run_lumos(mc.SCENE, "path", spp, 7, a.threads, a.seed, os.path.join(tmp, "p.pfm"))
        tb, ib = run_lumos(mc.SCENE, "bdpt", spp, 7, a.threads, a.seed, os.path.join(tmp, "b.pfm"))
        row = [f"{spp}", f"{tp:.2f}", f"{tb:.2f}", f"{tb / tp:.2f}×"]
        eff = []
        for m in (whole, away):
            noise = float(np.mean(ref_var[m]))
            mp, mb = mse(ip, ref, m) - noise, mse(ib, ref, m) - noise
            eff.append((np.sqrt(mp), np.sqrt(mb), (tp * mp) / (tb * mb)))
        mp, mb = mse(ip, own_ref, whole) - own_noise, mse(ib, own_ref, whole) - own_noise
        eff.append((np.sqrt(mp), np.sqrt(mb), (tp * mp) / (tb * mb)))
        row += [f"{e:.5f}" if i < 2 else f"**{e:.2f}**" for r in eff for i, e in enumerate(r)]
        print("| " + " | ".join(row) + " |", flush=True)
        ratios.append((spp, eff[0][2], eff[1][2], eff[2][2]))

    def verdict(k, name):
        met = [r[0] for r in ratios if r[k] >= 0.5]
        return f"{name} {min(r[k] for r in ratios):.2f}–{max(r[k] for r in ratios):.2f}, met at {', '.join(map(str, met)) or 'no'} spp"
    print(f"\nTarget (issue #17): efficiency bdpt/path ≥ 0.5 (path's RMSE in at most 2× its time). {verdict(2, 'Away from the lamp')}; "
          f"{verdict(3, 'whole image against the lumos reference')}; whole image against Mitsuba's {min(r[1] for r in ratios):.2f}–{max(r[1] for r in ratios):.2f}.")


def caustic_scene(a, tmp, name):
    import numpy as np
    import mitsuba as mi
    mi.set_variant(a.variant)
    mi.set_log_level(mi.LogLevel.Warn)
    scene = lumos_scene(name)
    depth = scene["render"]["max_depth"]
    scene_file = os.path.join(tmp, f"{name}.json")
    json.dump(scene, open(scene_file, "w"))
    ref_file = os.path.join(ROOT, "target", "bench", f"{name}-bdpt-{a.ref_spp}.pfm")
    if not os.path.exists(ref_file):
        print(f"(making the reference: lumos bdpt, {a.ref_spp} spp)", file=sys.stderr, flush=True)
        run_lumos(scene_file, "bdpt", a.ref_spp, depth, a.threads, 12345, ref_file)
    ref = mc.read_pfm(ref_file)
    seen = delta_mask(scene, tmp)
    integrator = {"type": "ptracer", "max_depth": depth + 1, "hide_emitters": False}
    ms = mi.load_dict(mitsuba_dict(mi, scene, integrator, a.spp[0]))
    mi.render(ms, spp=a.spp[0], seed=1)  # warm-up: compiles and caches the kernels
    print(f"\n### {name}, 160 × 120: lumos bdpt against Mitsuba {mi.__version__} ptracer ({a.variant}), max_depth {depth} (Mitsuba {depth + 1})\n")
    print(f"Reference: lumos bdpt at {a.ref_spp} spp (its noise not subtracted). RMSE and means over the {int(seen.sum())} of "
          f"{seen.size} pixels that do not see the mirror or the glass directly (there the particle tracer, joining light paths "
          f"to the camera only, cannot reach: L … S+ E); reference mean there {ref[seen].mean():.5f}.\n")
    print("| spp | Mitsuba ptracer (s) | bdpt (s) | path (s) | RMSE ptracer | RMSE bdpt | RMSE path | mean ptracer | mean bdpt | efficiency bdpt/ptracer |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for spp in a.spp:
        t0 = time.perf_counter()
        im = np.array(mi.render(ms, spp=spp, seed=a.seed), dtype=np.float64)
        tm = time.perf_counter() - t0
        tb, ib = run_lumos(scene_file, "bdpt", spp, depth, a.threads, a.seed, os.path.join(tmp, "b.pfm"))
        tp, ip = run_lumos(scene_file, "path", spp, depth, a.threads, a.seed, os.path.join(tmp, "p.pfm"))
        mm, mb, mp = (mse(x, ref, seen) for x in (im, ib, ip))
        print(f"| {spp} | {tm:.2f} | {tb:.2f} | {tp:.2f} | {np.sqrt(mm):.5f} | {np.sqrt(mb):.5f} | {np.sqrt(mp):.5f} | {im[seen].mean():.5f} | {ib[seen].mean():.5f} | **{(tm * mm) / (tb * mb):.2f}** |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", default="16,64,256,1024")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ref-spp", type=int, default=16384)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--only", choices=["cornell", "caustic", "mirrored-lamp"])
    ap.add_argument("--venv", default=os.environ.get("MITSUBA_VENV", os.path.join(ROOT, "target", "bench", "mitsuba-venv")))
    a = ap.parse_args()
    a.spp = [int(s) for s in a.spp.split(",")]
    if not os.path.exists(LUMOS):
        sys.exit("build lumos first: cargo build --release -p lumos-cli")
    mc.ensure_env(a)  # numpy (and Mitsuba) from the venv
    if a.only != "cornell":
        import mitsuba as mi
        mi.set_variant(a.variant)
        import drjit as dr
        dr.set_thread_count(a.threads)
    print("\n## `bdpt` (issue #17): against `path`, and against Mitsuba 3's particle tracer\n")
    print("Rerun with `python3 bench/bdpt.py` (or `python3 bench/run.py --mitsuba`). Efficiency = 1 / (render time × MSE); "
          "a ratio of 0.5 means twice the time to the same RMSE.")
    with tempfile.TemporaryDirectory() as tmp:
        if a.only in (None, "cornell"):
            cornell(a, tmp)
        for name in ("caustic", "mirrored-lamp"):
            if a.only in (None, name):
                caustic_scene(a, tmp, name)


if __name__ == "__main__":
    main()
