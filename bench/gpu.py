#!/usr/bin/env python3
"""The GPU back end's speed (issue #21), in one call on a machine with a GPU.

Renders the Cornell box (and the 1M-triangle mesh scene when its data is in
target/bench/mesh-scene and the GPU accepts it) at --spp samples per pixel with
  - lumos `--device gpu`, its `path` as a megakernel (the default) and as a wavefront
    (LUMOS_GPU_KERNEL=wavefront),
  - lumos on the CPU (the machine's cores),
  - Mitsuba 3 `cuda_ad_rgb` when `import mitsuba` works and the variant loads (skipped otherwise,
    with the reason),
and prints samples/s and efficiency 1 / (wall time × MSE) against the converged reference,
away from the lamp as bench/efficiency.py measures it, with the device named. Targets
(issue #21): lumos GPU ≥ Mitsuba `cuda_ad_rgb` in efficiency, and ≥ 50× lumos on the 2-core
development machine (its CPU figure is in docs/benchmarks.md; this script prints the CPU of the
machine it runs on).

Run from the repository root: python3 bench/gpu.py [--spp 1024] [--scenes cornell,mesh]
(builds the release CLI itself; needs numpy).
"""
import argparse, os, subprocess, sys, tempfile, time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import efficiency as ef  # noqa: E402
import mitsuba_cornell as mc  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spp", type=int, default=1024)
    p.add_argument("--scenes", default="cornell,mesh")
    p.add_argument("--threads", type=int, default=os.cpu_count())
    p.add_argument("--mitsuba-depth", type=int, default=8)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    a.spectral, a.make_mesh_reference, a.variant = False, False, "cuda_ad_rgb"
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "lumos-cli"], cwd=ef.ROOT, check=True)
    try:
        smi = subprocess.run(["nvidia-smi", "--query-gpu=name,driver_version", "--format=csv,noheader"], capture_output=True, text=True).stdout.strip()
    except OSError:
        smi = "no nvidia-smi (the summary line of lumos names the device wgpu chose)"
    print(f"# GPU benchmark, {time.strftime('%Y-%m-%d')}: {smi}; {a.threads} CPU threads\n")
    try:
        import mitsuba as mi
        mi.set_variant(a.variant)
        mitsuba = None
    except Exception as e:  # no wheel, no driver, no CUDA: said, not fatal
        mitsuba = f"Mitsuba 3 `{a.variant}` unavailable: {e}"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.scenes.split(","):
            if name == "mesh" and not os.path.exists(os.path.join(ef.MESH_DATA, "reference-16x1024.npy")):
                print(f"{name}: skipped (no reference in {ef.MESH_DATA}: bench/efficiency.py --make-mesh-reference)")
                continue
            scene_file, scene, ref, ref_var = ef.scene_files(name, a)
            mask = ef.away_mask(ref)
            pixels = ref.shape[0] * ref.shape[1] * a.spp

            def mse(img):
                return float((((img - ref) ** 2).mean(axis=2)[mask]).mean() - ref_var.mean(axis=2)[mask].mean())

            # The GPU's `path` both ways (issue #21 asks which design, measured): one kernel per
            # pixel, and kernels over queues of paths sorted by material.
            for label, extra, kernel in (("lumos GPU", "--device gpu", "megakernel"), ("lumos GPU wavefront", "--device gpu", "wavefront"), ("lumos CPU", "", "")):
                a.lumos_args = extra
                os.environ["LUMOS_GPU_KERNEL"] = kernel
                try:
                    img, wall = ef.render_lumos(a, scene_file, a.spp, a.seed, os.path.join(tmp, f"{name}.pfm"))
                except SystemExit as e:
                    print(f"{name}, {label}: {e}")
                    continue
                rows.append((name, label, wall, pixels / wall, 1.0 / (wall * max(mse(img), 1e-30))))
            if mitsuba is None:
                img, wall = ef.render_mitsuba(a, scene, a.spp, a.seed)
                rows.append((name, f"Mitsuba {a.variant}", wall, pixels / wall, 1.0 / (wall * max(mse(img), 1e-30))))
    if mitsuba:
        print(mitsuba + "\n")
    print(f"| scene | renderer | wall (s) | M samples/s | efficiency 1/(s·MSE) |\n|---|---|---:|---:|---:|")
    for name, label, wall, rate, eff in rows:
        print(f"| {name} | {label} | {wall:.2f} | {rate / 1e6:.2f} | {eff:.4g} |")
    for name in dict.fromkeys(r[0] for r in rows):
        by = {r[1]: r for r in rows if r[0] == name}
        if "lumos GPU" in by:
            for other in [k for k in by if k != "lumos GPU"]:
                print(f"{name}: lumos GPU / {other}: {by['lumos GPU'][4] / by[other][4]:.2f}× in efficiency, {by['lumos GPU'][3] / by[other][3]:.2f}× in samples/s")


if __name__ == "__main__":
    main()
