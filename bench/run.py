#!/usr/bin/env python3
"""lumos benchmarks (issues #2-#5, #15, #17): BVH/scene build time, samples/s, rays/s and peak memory of the
`local` integrator on the Cornell box and on a generated 1M-triangle mesh.

Run from the repository root:  python3 bench/run.py  (writes docs/benchmarks.md)
Each figure is the median of --repeat runs of the release binary on this machine.
"""
import argparse, json, math, os, platform, re, statistics, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LUMOS = os.path.join(ROOT, "target", "release", "lumos")
SUMMARY = re.compile(r"scene ([\d.]+) s \((\d+) primitives\), render ([\d.]+) s, ([\d.]+) M samples/s, ([\d.]+) M rays/s")


def write_sphere_obj(path, n_tri):
    """A UV sphere with about n_tri triangles (2·rings·segments)."""
    rings = int(math.sqrt(n_tri / 4))
    segs = 2 * rings
    with open(path, "w") as f:
        for i in range(rings + 1):
            th = math.pi * i / rings
            st, ct = math.sin(th), math.cos(th)
            f.write("".join(f"v {st*math.cos(2*math.pi*j/segs):.6f} {ct:.6f} {st*math.sin(2*math.pi*j/segs):.6f}\n" for j in range(segs + 1)))
        lines = []
        for i in range(rings):
            for j in range(segs):
                a = i * (segs + 1) + j + 1
                b = a + segs + 1
                lines.append(f"f {a} {b} {a+1}\nf {a+1} {b} {b+1}\n")
        f.write("".join(lines))
    return 2 * rings * segs


def run(args):
    # A fresh wrapper process per run, so that the peak resident set is lumos's alone.
    wrapper = "import resource,subprocess,sys; r=subprocess.run(sys.argv[1:]); print('PEAK_KIB', resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, file=sys.stderr); sys.exit(r.returncode)"
    p = subprocess.run([sys.executable, "-c", wrapper, LUMOS, "render", *args], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(p.stderr)
    m = SUMMARY.search(p.stderr)
    if not m:
        sys.exit("cannot parse: " + p.stderr)
    peak = int(re.search(r"PEAK_KIB (\d+)", p.stderr)[1])
    return dict(build=float(m[1]), prims=int(m[2]), render=float(m[3]), msps=float(m[4]), mrps=float(m[5]), peak_kib=peak)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "benchmarks.md"))
    ap.add_argument("--raycast-data", default=os.path.join(ROOT, "target", "bench", "raycast"), help="where the ray-casting mesh and ray files go (written once)")
    ap.add_argument("--baseline", help="an older lumos binary: also run bench/rgb_regression.py against it (RGB mode's speed and bits)")
    ap.add_argument("--mitsuba", action="store_true", help="also run bench/mitsuba_cornell.py, bench/mitsuba_mesh.py and bench/spectral.py (Mitsuba 3 side by side; see their docstrings for the setup) and append their tables")
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "-p", "lumos-cli"], cwd=ROOT, check=True)
    tmp = tempfile.mkdtemp(prefix="lumos-bench-")
    tris = write_sphere_obj(os.path.join(tmp, "sphere.obj"), 1_000_000)
    scene = {
        "film": {"width": 512, "height": 512},
        "camera": {"type": "perspective", "position": [0, 0.5, 3], "look_at": [0, 0, 0], "fov": 45},
        "render": {"integrator": "local", "spp": 16},
        "lights": [{"type": "ambient", "intensity": 0.1}, {"type": "point", "position": [2, 3, 3], "intensity": 15},
                   {"type": "area", "radiance": 5, "shape": {"shape": "quad", "origin": [-1, 2, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2]}}],
        "objects": [{"shape": "mesh", "file": "sphere.obj", "material": {"type": "phong", "kd": [0.6, 0.5, 0.4], "ks": 0.3, "shininess": 40}},
                    {"shape": "quad", "origin": [-5, -1, 5], "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": {"type": "diffuse", "reflectance": 0.5}}],
    }
    with open(os.path.join(tmp, "mesh.json"), "w") as f:
        json.dump(scene, f)
    cases = [
        ("Cornell box (256², 64 spp, local)", ["cornell-box", "--integrator", "local"]),
        (f"UV sphere, {tris:,} triangles (512², 16 spp, local)", [os.path.join(tmp, "mesh.json")]),
        ("Whitted scene (640×480, 16 spp, whitted)", ["whitted"]),
    ]
    rows = []
    for name, args in cases:
        runs = []
        for _ in range(a.repeat):
            runs.append(run([*args, "--threads", str(a.threads), "-o", os.path.join(tmp, "out.exr")]))
        med = {k: statistics.median(r[k] for r in runs) for k in ("build", "render", "msps", "mrps")}
        rows.append((name, runs[0]["prims"], med, max(r["peak_kib"] for r in runs)))
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
    with open(a.out, "w") as f:
        f.write("# Benchmarks\n\n")
        f.write("Rerun with `python3 bench/run.py` (release build, 2 threads, median of 3 runs). ")
        f.write("Machine: " + cpu + f", {os.cpu_count()} cores. Date: {time.strftime('%Y-%m-%d')}.\n\n")
        f.write("## Scene build and render throughput (issues #2, #3)\n\n")
        f.write("Scene build = parsing, mesh loading and the parallel SAH BVH build. `local` and `whitted` take the default 16 light samples per area light per shading point; rays/s counts camera rays for `local`. Peak memory is the maximum resident set of the lumos process.\n\n")
        f.write("| scene | primitives | scene build (s) | render (s) | M samples/s | M rays/s | peak memory (MiB) |\n|---|---:|---:|---:|---:|---:|---:|\n")
        for name, prims, med, peak in rows:
            f.write(f"| {name} | {prims:,} | {med['build']:.3f} | {med['render']:.3f} | {med['msps']:.2f} | {med['mrps']:.2f} | {peak/1024:.0f} |\n")
        f.write("\nNo peer renders the notes' `local` model as such; the side-by-side comparisons are below (#3) and arrive with #4 and #5 (Mitsuba 3, pbrt-v4, Embree).\n")
        sys.path.insert(0, os.path.join(ROOT, "bench"))
        import whitted_pov
        f.write(whitted_pov.section(a.threads, a.repeat))
    # Ray casting side by side with Embree (issue #5).
    sys.path.insert(0, os.path.join(ROOT, "bench"))
    import raycast, scaling
    os.makedirs(a.raycast_data, exist_ok=True)
    with open(a.out, "a") as f:
        f.write("\n" + raycast.section(a.threads, a.raycast_data, a.repeat))
        f.write("\n" + scaling.section(a.threads, a.raycast_data))
    # Loading a 10M-triangle mesh as binary PLY and as OBJ (issue #7).
    p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "ply_load.py")], capture_output=True, text=True)
    with open(a.out, "a") as f:
        f.write("\n## Loading meshes: a 10M-triangle PLY vs OBJ (issue #7)\n\n"
                "Rerun with `python3 bench/ply_load.py` (also part of `python3 bench/run.py`; writes a height-field grid of about "
                "10M triangles once to target/bench/ply-bench as binary little-endian PLY and as OBJ; times the loader alone with "
                "`cargo run --release -p lumos-scene --example mesh_load`, then `lumos render` of an 8×8, 1 spp scene, whose "
                "\"scene\" time is file load + BVH build, 2 threads). " + time.strftime("%Y-%m-%d") + ".\n\n")
        f.write(p.stdout if p.returncode == 0 else "ply_load.py failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
    with open(os.path.join(ROOT, "bench", "profile.md")) as src, open(a.out, "a") as f:
        f.write("\n" + src.read())
    if a.baseline:
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "rgb_regression.py"), "--baseline", a.baseline], capture_output=True, text=True)
        with open(a.out, "a") as f:
            f.write(p.stdout if "| scene" in p.stdout else "\nrgb_regression.py failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
    if a.mitsuba:
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "mitsuba_cornell.py"), "--spp", "1024"], capture_output=True, text=True)
        with open(a.out, "a") as f:
            f.write("\n## `path` vs Mitsuba 3 (issue #4)\n\nRerun with `python3 bench/run.py --mitsuba` (or `python3 bench/mitsuba_cornell.py`; setup in its docstring). Target of issue #4: lumos no slower than Mitsuba 3 `llvm_ad_rgb` at equal spp with equal or lower RMSE.\n\n")
            f.write(p.stdout[p.stdout.find("| renderer"):] if "| renderer" in p.stdout else "Mitsuba run failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
            f.write("\nTargets of issue #5: lumos ≥ 2× faster than Mitsuba 3 `llvm_ad_rgb` on the Cornell box and ≥ 1.5× on the mesh scene below, at equal or lower RMSE. "
                    "Read as the time lumos takes to reach an RMSE no higher than Mitsuba's against Mitsuba's time (the *Equal RMSE* line: what a user waiting for a given image quality sees); "
                    "both run with their default samplers (Mitsuba's `independent`, lumos's stratified one, docs/integrators.md). The equal-spp ratio is given as well.\n")
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "mitsuba_mesh.py")], capture_output=True, text=True)
        with open(a.out, "a") as f:
            f.write("\n## A 1M-triangle mesh, `path` vs Mitsuba 3 (issue #5)\n\nRerun with `python3 bench/run.py --mitsuba` (or `python3 bench/mitsuba_mesh.py`; the scene, its OBJ and Mitsuba's converged reference are written once to target/bench/mesh-scene).\n")
            f.write(p.stdout[p.stdout.find("\n### "):] if "| renderer" in p.stdout else "Mitsuba run failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "spectral.py")], capture_output=True, text=True)
        with open(a.out, "a") as f:
            f.write(p.stdout if "| spp" in p.stdout else "\n## Spectral mode (issue #15)\n\nspectral.py failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
        p = subprocess.run([sys.executable, os.path.join(ROOT, "bench", "bdpt.py")], capture_output=True, text=True)
        with open(a.out, "a") as f:
            f.write(p.stdout if "| spp" in p.stdout else "\n## `bdpt` (issue #17)\n\nbdpt.py failed:\n\n```\n" + p.stderr[-2000:] + "\n```\n")
    print(open(a.out).read())


if __name__ == "__main__":
    main()
