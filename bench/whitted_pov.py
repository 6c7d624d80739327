#!/usr/bin/env python3
"""`whitted` against POV-Ray 3.7 (issue #3; rechecked by #20): whole-process wall time of the
built-in `whitted` scene and its POV-Ray equivalent bench/whitted.pov, both on --threads threads,
median of --repeat alternating runs.

Run from the repository root: python3 bench/whitted_pov.py  (needs `apt-get install povray` and
`cargo build --release -p lumos-cli`); bench/run.py includes its section in docs/benchmarks.md.
"""
import argparse, os, shutil, statistics, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LUMOS = os.path.join(ROOT, "target", "release", "lumos")


def times(threads, repeat, lumos=LUMOS):
    """(lumos median s, POV-Ray median s), or None when POV-Ray is not installed."""
    if not shutil.which("povray"):
        return None
    lumos_t, pov_t = [], []
    with tempfile.TemporaryDirectory(prefix="lumos-pov-") as tmp:
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run([lumos, "render", "whitted", "--threads", str(threads), "-o", os.path.join(tmp, "w.png"), "--quiet"], check=True)
            lumos_t.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            subprocess.run(["povray", "+I" + os.path.join(ROOT, "bench", "whitted.pov"), "+O" + os.path.join(tmp, "pov.png"), "+W640", "+H480", "+FN", "-D", "+A0.0", "+AM1", "+R4", f"+WT{threads}"],
                           check=True, capture_output=True)
            pov_t.append(time.perf_counter() - t0)
    return statistics.median(lumos_t), statistics.median(pov_t)


def section(threads, repeat, lumos=LUMOS):
    s = "\n## `whitted` vs POV-Ray 3.7 (issue #3)\n\n"
    t = times(threads, repeat, lumos)
    if t is None:
        return s + "POV-Ray is not installed (`apt-get install povray`); no figure.\n"
    lt, pt = t
    s += ("The built-in `whitted` scene (640×480, 16 spp, depth 5: a mirror sphere, a glass sphere with Fresnel reflection and refraction, a checkerboard, two shadowing point lights) and its POV-Ray equivalent `bench/whitted.pov` (same objects, lights, depth, branch cut-off — `adc_bailout 0.0001` = lumos's 10⁻⁴ — and resolution; `+A0.0 +AM1 +R4` = 16 samples in every pixel), whole-process wall time, both on %d threads; rerun with `python3 bench/whitted_pov.py`.\n\n" % threads)
    s += "| renderer | wall time (s) | speed vs POV-Ray |\n|---|---:|---:|\n"
    s += f"| lumos | {lt:.2f} | {pt/lt:.2f}× |\n| POV-Ray 3.7 (`+WT{threads}`) | {pt:.2f} | 1.00× |\n"
    return s + "\nTarget of issue #3: ≥ 3×. Install the peer with `apt-get install povray`.\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--lumos", default=LUMOS, help="the lumos binary (another build, for comparisons)")
    a = ap.parse_args()
    if not os.access(a.lumos, os.X_OK):
        sys.exit(f"{a.lumos} not found: build it first with `cargo build --release -p lumos-cli`")
    print(section(a.threads, a.repeat, a.lumos))


if __name__ == "__main__":
    main()
