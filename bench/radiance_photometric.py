#!/usr/bin/env python3
"""The photometric light against Radiance (issue #16): the illuminance on a floor under real
manufacturer IES files, lumos's render against Radiance's ies2rad + rtrace, point by point.

For each profile (default: the RAB downlight, the asymmetric RAB high bay, the bilateral RAB
wall pack, all in tests/data/photometric) the luminaire hangs `--height` metres above a floor
(Radiance's frame: z up, the luminaire at the origin aiming down −z, C = 0° along +x) and, at
each point of a `--grid` × `--grid` lattice over ±`--half` metres:

- Radiance: `ies2rad -dm -i 0.005` (the profile as a 5 mm `illum` sphere, a near-point source),
  `oconv`, then `rtrace -I -ab 0` gives the irradiance (W/m²) at the point facing up; × 179 lm/W
  (Radiance's white efficacy, the one ies2rad divides candela by) gives lux.
- lumos: the same luminaire as a `photometric` light (direction [0, 0, −1], c0 [1, 0, 0]) over
  a white Lambertian floor, the `local` integrator, one pixel of an orthographic camera 1 mm
  wide at the point: in lumos's units that pixel value is the illuminance in lux
  (docs/photometric.md).

It prints a Markdown table: per profile, the points compared, the median and largest relative
difference over points lit above 1 % of the profile's peak illuminance, and the largest
absolute difference relative to that peak.

Setup (once; needs network access to PyPI):

    python3 -m venv target/bench/radiance-venv
    target/bench/radiance-venv/bin/pip install pyradiance

Run from the repository root after `cargo build --release`:

    python3 bench/radiance_photometric.py [--grid 9] [--height 2.5] [--half 3]
"""
import argparse, glob, json, os, shutil, statistics, struct, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data", "photometric")
EFFICACY = 179.0


def radiance_bin(venv):
    found = glob.glob(os.path.join(venv, "lib", "python3*", "site-packages", "pyradiance", "bin"))
    if not found:
        sys.exit(f"pyradiance is not installed in {venv}: see this script's docstring")
    return found[0]


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = f.read()
    fmt = "<" if scale < 0 else ">"
    return struct.unpack(f"{fmt}{3 * w * h}f", data[: 12 * w * h])


def radiance_lux(binary, profile, points, work):
    env = dict(os.environ, RAYPATH=os.pathsep.join([work, os.path.join(binary, "..", "lib")]))
    shutil.copy(profile, os.path.join(work, "lamp.ies"))
    subprocess.run([os.path.join(binary, "ies2rad"), "-dm", "-i", "0.005", "-o", "lamp", "lamp.ies"], cwd=work, env=env, check=True, capture_output=True)
    with open(os.path.join(work, "lamp.oct"), "wb") as out:
        subprocess.run([os.path.join(binary, "oconv"), "lamp.rad"], cwd=work, env=env, check=True, stdout=out)
    rays = "".join(f"{x} {y} {z} 0 0 1\n" for x, y, z in points)
    r = subprocess.run([os.path.join(binary, "rtrace"), "-h", "-I", "-ab", "0", "-dj", "0", "-ds", "0", "lamp.oct"], cwd=work, env=env, input=rays, capture_output=True, text=True, check=True)
    values = [list(map(float, line.split())) for line in r.stdout.strip().splitlines()]
    return [EFFICACY * (0.265 * v[0] + 0.670 * v[1] + 0.065 * v[2]) for v in values]


def lumos_lux(cli, profile, points, work):
    out = []
    for i, (x, y, z) in enumerate(points):
        scene = {
            "film": {"width": 1, "height": 1},
            "camera": {"type": "orthographic", "position": [x, y, z + 1.0], "look_at": [x, y, z], "up": [0, 1, 0], "height": 0.001},
            "render": {"integrator": "local", "spp": 1},
            "objects": [{"shape": "quad", "origin": [-50, -50, z], "edge_u": [100, 0, 0], "edge_v": [0, 100, 0], "material": {"type": "diffuse", "reflectance": 1}}],
            "lights": [{"type": "photometric", "position": [0, 0, 0], "direction": [0, 0, -1], "c0": [1, 0, 0], "profile": os.path.abspath(profile)}],
        }
        path = os.path.join(work, "point.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        image = os.path.join(work, f"p{i}.pfm")
        subprocess.run([cli, "render", path, "-o", image, "--quiet"], check=True)
        out.append(read_pfm(image)[0])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--profiles", nargs="+", default=["rab-7.ies", "rab-3.ies", "rab-8.ies"])
    ap.add_argument("--grid", type=int, default=9)
    ap.add_argument("--height", type=float, default=2.5)
    ap.add_argument("--half", type=float, default=3.0)
    ap.add_argument("--venv", default=os.path.join(ROOT, "target", "bench", "radiance-venv"))
    ap.add_argument("--cli", default=os.path.join(ROOT, "target", "release", "lumos"))
    args = ap.parse_args()
    binary = radiance_bin(args.venv)
    n = args.grid
    points = [(-args.half + 2 * args.half * i / (n - 1), -args.half + 2 * args.half * j / (n - 1), -args.height) for j in range(n) for i in range(n)]
    print(f"Floor {args.height} m below the luminaire, {n}×{n} points over ±{args.half} m; lux, Radiance (ies2rad + rtrace -I) against lumos (`local`).\n")
    print("| profile | points | lit points (> 1 % of peak) | median difference | largest difference | largest / peak |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name in args.profiles:
        profile = os.path.join(DATA, name) if not os.path.isfile(name) else name
        with tempfile.TemporaryDirectory() as work:
            rad = radiance_lux(binary, profile, points, work)
            lum = lumos_lux(args.cli, profile, points, work)
        peak = max(rad)
        lit = [(r, l) for r, l in zip(rad, lum) if r > 0.01 * peak]
        rel = [abs(l / r - 1) for r, l in lit]
        worst_abs = max(abs(l - r) for r, l in zip(rad, lum)) / peak
        print(f"| {name} | {len(points)} | {len(lit)} | {100 * statistics.median(rel):.2f} % | {100 * max(rel):.2f} % | {100 * worst_abs:.2f} % |")


if __name__ == "__main__":
    main()
