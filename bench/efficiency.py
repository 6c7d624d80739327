#!/usr/bin/env python3
"""Efficiency against Mitsuba 3 at the sample counts users render with (issue #20).

Efficiency = 1 / (wall time × MSE against a converged reference). The ratio of two renderers'
efficiencies is how much faster one reaches a given error. Both renderers run on --threads
threads (default 2), one after the other in this run, at each of --spp (default 16, 64, 256,
1024), Mitsuba max_depth 8 = lumos --max-depth 7:

- lumos: the wall time of the whole `lumos render` process (parse, build, render, write);
- Mitsuba 3 (`llvm_ad_rgb`, --variant): mi.load_dict + mi.render in this process, after a
  warm-up render that compiled and cached the JIT kernels (what a user who renders more than
  once sees).

The MSE is taken over the pixels more than 3 px from any pixel whose reference exceeds 1 (on
the Cornell box: away from the lamp and its edge, 98.9 % of the image; the whole image is
reported too), and the reference's own noise, the mean of its per-pixel variance (var1024 / 16
for a reference of 16 batches of 1024 spp), is subtracted from it.

Scenes (--scene):
- `cornell`: tests/data/cornell-box.json, against tests/data/cornell-box-mitsuba.pfm and its
  variance (Mitsuba 3.9.1, 16 × 1024 spp).
- `mesh`: the 1M-triangle mesh scene of bench/mitsuba_mesh.py (written once to
  target/bench/mesh-scene), against a Mitsuba reference of 16 × 1024 spp with its variance,
  rendered once by this script (`--make-mesh-reference`, about 10 minutes on two cores) and
  kept in that folder.

`--spectral` renders lumos `--spectral` against Mitsuba `llvm_ad_spectral` and the spectral
reference (tests/data/cornell-box-mitsuba-spectral.pfm and its variance; Cornell box only).

lumos runs with its default sampler; `--lumos-args "--sampler stratified"` passes more flags
(e.g. the previous sampler, for comparison).

Setup: the Mitsuba venv of bench/mitsuba_cornell.py (target/bench/mitsuba-venv) and
`cargo build --release -p lumos-cli`. Run from the repository root:

    python3 bench/efficiency.py [--scene cornell,mesh] [--spp 16,64,256,1024] [--repeat 1] [--spectral]
"""
import argparse, os, shlex, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_cornell as mc  # noqa: E402
import mitsuba_mesh as mm  # noqa: E402

ROOT = mc.ROOT
MESH_DATA = os.path.join(ROOT, "target", "bench", "mesh-scene")
TARGETS = {"cornell": 2.0, "mesh": 3.0}


def away_mask(ref):
    """The pixels more than 3 px (Chebyshev) from any pixel whose reference exceeds 1."""
    import numpy as np
    bright = ref.max(axis=2) > 1
    near = np.zeros_like(bright)
    h, w = bright.shape
    pad = np.pad(bright, 3)
    for dy in range(7):
        for dx in range(7):
            near |= pad[dy:dy + h, dx:dx + w]
    return ~near


def scene_files(name, a):
    """(lumos scene file, scene dict, reference, per-pixel variance of the reference)."""
    import json
    import numpy as np
    if name == "cornell":
        ref, var = (mc.REF_SPECTRAL, mc.REF_VAR_SPECTRAL) if a.spectral else (mc.REF, mc.REF_VAR)
        return mc.SCENE, json.load(open(mc.SCENE)), mc.read_pfm(ref), mc.read_pfm(var) / 16.0
    if a.spectral:
        sys.exit("--spectral: only the Cornell box has a spectral reference with its variance (tests/data)")
    os.makedirs(MESH_DATA, exist_ok=True)
    js, scene = mm.write_scene(MESH_DATA)
    ref_f, var_f = os.path.join(MESH_DATA, "reference-16x1024.npy"), os.path.join(MESH_DATA, "var1024.npy")
    if not os.path.exists(ref_f):
        if not a.make_mesh_reference:
            sys.exit(f"{ref_f} is missing: run once with --make-mesh-reference (about 10 minutes)")
        batches = []
        for seed in range(16):
            t = time.perf_counter()
            batches.append(render_mitsuba(a, scene, 1024, seed)[0])
            print(f"mesh reference batch {seed + 1}/16: {time.perf_counter() - t:.1f} s", file=sys.stderr, flush=True)
        stack = np.stack(batches)
        np.save(var_f, stack.var(axis=0, ddof=1))
        np.save(ref_f, stack.mean(axis=0))
    return js, scene, np.load(ref_f), np.load(var_f) / 16.0


_loaded = {}


def render_mitsuba(a, scene, spp, seed):
    """(image, wall time of load_dict + render) with the JIT kernels already compiled."""
    import numpy as np
    import drjit as dr
    import mitsuba as mi
    if not _loaded:
        mi.set_variant(a.variant)
        mi.set_log_level(mi.LogLevel.Warn)
        dr.set_thread_count(a.threads)
        _loaded["mi"] = mi
    key = id(scene)
    if key not in _loaded:  # warm-up: compile (or fetch from ~/.drjit) this scene's kernels
        ms = mi.load_dict(mc.mitsuba_scene(mi, scene, 16, a.mitsuba_depth, a.threads))
        np.array(mi.render(ms, spp=16, seed=12345))
        dr.sync_thread()
        _loaded[key] = True
    t0 = time.perf_counter()
    ms = mi.load_dict(mc.mitsuba_scene(mi, scene, spp, a.mitsuba_depth, a.threads))
    img = np.array(mi.render(ms, spp=spp, seed=seed), dtype=np.float64)
    dr.sync_thread()
    return img[..., :3], time.perf_counter() - t0


def render_lumos(a, scene_file, spp, seed, out):
    cmd = [mc.LUMOS, "render", scene_file, "--spp", str(spp), "--max-depth", str(a.mitsuba_depth - 1),
           "--threads", str(a.threads), "--seed", str(seed), "--quiet", "-o", out] + shlex.split(a.lumos_args)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"lumos failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return mc.read_pfm(out), wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="cornell,mesh")
    ap.add_argument("--spp", default="16,64,256,1024")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=1, help="runs per renderer and spp (seeds seed, seed+1, ...): times and MSEs averaged")
    ap.add_argument("--variant", help="Mitsuba variant (default llvm_ad_rgb, with --spectral llvm_ad_spectral)")
    ap.add_argument("--spectral", action="store_true", help="lumos --spectral against Mitsuba llvm_ad_spectral and the spectral reference (Cornell box)")
    ap.add_argument("--lumos-args", default="", help="more flags for lumos render")
    ap.add_argument("--make-mesh-reference", action="store_true")
    ap.add_argument("--venv", default=os.environ.get("MITSUBA_VENV", os.path.join(ROOT, "target", "bench", "mitsuba-venv")))
    a = ap.parse_args()
    a.mitsuba_depth = 8
    a.variant = a.variant or ("llvm_ad_spectral" if a.spectral else "llvm_ad_rgb")
    if a.spectral:
        a.lumos_args = (a.lumos_args + " --spectral").strip()
    if not os.access(mc.LUMOS, os.X_OK):
        sys.exit(f"{mc.LUMOS} not found: build it first with `cargo build --release -p lumos-cli`")
    mc.ensure_env(a)
    import numpy as np
    import mitsuba as mi
    spps = [int(s) for s in a.spp.split(",")]
    verdicts = []
    with tempfile.TemporaryDirectory(prefix="lumos-eff-") as tmp:
        for name in a.scene.split(","):
            scene_file, scene, ref, ref_var = scene_files(name, a)
            away = away_mask(ref)
            whole = np.ones(away.shape, bool)
            print(f"\n### {name}, {ref.shape[1]}×{ref.shape[0]}: lumos {a.lumos_args or '(defaults)'} against Mitsuba {mi.__version__} "
                  f"{a.variant}, {a.threads} threads, {a.repeat} run(s) each\n")
            print(f"Away from bright pixels: {away.mean() * 100:.1f} % of the image. MSE minus the reference's own variance "
                  f"({float(ref_var[away].mean()):.2e} away, {float(ref_var.mean()):.2e} whole).\n")
            print("| spp | lumos (s) | Mitsuba (s) | time ratio | RMSE lumos | RMSE Mitsuba | RMSE ratio | **efficiency** | "
                  "RMSE ratio, whole | efficiency, whole |")
            print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
            for spp in spps:
                tl = tm = 0.0
                se = {("l", 0): 0.0, ("l", 1): 0.0, ("m", 0): 0.0, ("m", 1): 0.0}
                for r in range(a.repeat):
                    img_l, t = render_lumos(a, scene_file, spp, a.seed + r, os.path.join(tmp, "l.pfm"))
                    tl += t / a.repeat
                    img_m, t = render_mitsuba(a, scene, spp, a.seed + r)
                    tm += t / a.repeat
                    for k, img in (("l", img_l), ("m", img_m)):
                        for i, m in enumerate((away, whole)):
                            se[(k, i)] += (float(np.mean(((img - ref) ** 2)[m])) - float(ref_var[m].mean())) / a.repeat
                eff = [(tm * se[("m", i)]) / (tl * se[("l", i)]) for i in (0, 1)]
                rr = [np.sqrt(se[("l", i)] / se[("m", i)]) for i in (0, 1)]
                print(f"| {spp} | {tl:.2f} | {tm:.2f} | {tm / tl:.2f}× | {np.sqrt(se[('l', 0)]):.5f} | {np.sqrt(se[('m', 0)]):.5f} | "
                      f"{rr[0]:.3f} | **{eff[0]:.2f}×** | {rr[1]:.3f} | {eff[1]:.2f}× |", flush=True)
                verdicts.append((name, spp, eff[0]))
    print()
    for name in dict.fromkeys(v[0] for v in verdicts):
        effs = [(s, e) for n, s, e in verdicts if n == name]
        target = TARGETS.get(name, 2.0)
        met = all(e >= target for _, e in effs)
        print(f"{name}: efficiency {min(e for _, e in effs):.2f}–{max(e for _, e in effs):.2f}× Mitsuba (target ≥ {target}× at every spp): "
              f"{'met' if met else 'NOT met at ' + ', '.join(str(s) for s, e in effs if e < target) + ' spp'}")


if __name__ == "__main__":
    main()
