#!/usr/bin/env python3
"""Cache misses per ray as the mesh grows, full-precision against quantised BVH nodes (issue #20).

This machine's CPU exposes no hardware counters to perf, so the misses are simulated: Valgrind's
callgrind with its cache model (`--cache-sim=yes`; first level 32 KiB per core as here,
last level --ll-mib, default 32 MiB, this machine's L3). It instruments nothing during the
build (`--instr-atstart=no`; lumos-raycast waits after the build, LUMOS_PAUSE_FILE) and
everything while the rays are traced, so the counts are the traversal's alone, per ray:
instructions, first-level data misses, last-level data misses.

For each mesh size (--triangles, default 1M and 10M; the bumpy sphere of bench/raycast.py
with --rays incoherent rays, written once to target/bench/raycast-cache/N) and each node
format (LUMOS_NODES=full, quantised), one thread, `Scene::hit` one ray per call
(LUMOS_TRACE=single: the walk's own misses, none hidden). The growth from the smallest mesh
to each larger one is set beside the growth of log2(triangles) — the depth of the tree, what
a walk's misses would follow if every level of it missed.

Run from the repository root: python3 bench/raycast_cache.py [--triangles 1000000,10000000]
[--rays 100000]   (needs valgrind; builds the release lumos-raycast itself; about 5 minutes).
"""
import argparse, json, math, os, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RAYCAST = os.path.join(ROOT, "target", "release", "lumos-raycast")


def counts(data, fmt, ll_mib, tmp):
    """(events per ray, dict) of one callgrind run over data's incoherent rays."""
    pause = os.path.join(tmp, f"go-{fmt}")
    out = os.path.join(tmp, f"callgrind-{fmt}.out")
    for f in (pause, out):
        if os.path.exists(f):
            os.remove(f)
    env = {**os.environ, "LUMOS_TRACE": "single", "LUMOS_NODES": fmt, "LUMOS_PAUSE_FILE": pause}
    cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--cache-sim=yes", "--D1=32768,8,64", "--I1=32768,8,64",
           f"--LL={ll_mib * 1024 * 1024},16,64", f"--callgrind-out-file={out}",
           RAYCAST, "trace", data, os.path.join(data, "incoherent.rays"), os.path.join(tmp, "hits"), "1"]
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if line.strip() == "built":
            break
    else:
        sys.exit(f"lumos-raycast ended before its build was done: {' '.join(cmd)}")
    subprocess.run(["callgrind_control", "-i", "on", str(p.pid)], check=True, capture_output=True)
    open(pause, "w").close()
    stdout, _ = p.communicate()
    if p.returncode != 0:
        sys.exit(f"valgrind failed ({p.returncode}): {' '.join(cmd)}")
    info = json.loads(stdout.strip().splitlines()[-1])
    events = summary = None
    with open(out) as f:
        for line in f:
            if line.startswith("events:"):
                events = line.split()[1:]
            elif line.startswith("summary:") or line.startswith("totals:"):
                summary = [int(x) for x in line.split()[1:]]
    if events is None or summary is None:
        sys.exit(f"{out}: no events or summary line")
    total = dict(zip(events, summary))
    with open(os.path.join(data, "incoherent.rays"), "rb") as f:
        f.read(4)
        n = int.from_bytes(f.read(4), "little")
    return {k: v / n for k, v in total.items()}, info


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--triangles", default="1000000,10000000")
    ap.add_argument("--rays", type=int, default=100000)
    ap.add_argument("--ll-mib", type=int, default=32)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "lumos-bench"], cwd=ROOT, check=True)
    sizes = [int(s) for s in a.triangles.split(",")]
    rows = []
    with tempfile.TemporaryDirectory(prefix="lumos-cache-") as tmp:
        for n in sizes:
            data = os.path.join(ROOT, "target", "bench", "raycast-cache", str(n))
            if not os.path.exists(os.path.join(data, "mesh.bin")):
                os.makedirs(data, exist_ok=True)
                subprocess.run([RAYCAST, "gen", data, str(n), str(a.rays)], check=True, capture_output=True)
            for fmt in ("full", "quantised"):
                t = time.perf_counter()
                c, info = counts(data, fmt, a.ll_mib, tmp)
                print(f"{n} triangles, {fmt}: {time.perf_counter() - t:.0f} s", file=sys.stderr, flush=True)
                rows.append((info["triangles"], fmt, c, info["bvh_bytes"] / info["triangles"]))
    base = {fmt: next(r for r in rows if r[1] == fmt) for fmt in ("full", "quantised")}
    print("| triangles | nodes | BVH + triangles (bytes/triangle) | instructions / ray | L1 data misses / ray | last-level data misses / ray "
          "| growth of last-level misses | growth of log2(triangles) |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|")
    for tris, fmt, c, bpt in rows:
        b = base[fmt]
        ll = c["DLmr"] + c.get("DLmw", 0)
        ll0 = b[2]["DLmr"] + b[2].get("DLmw", 0)
        print(f"| {tris:,} | {fmt} | {bpt:.1f} | {c['Ir']:.0f} | {c['D1mr'] + c.get('D1mw', 0):.1f} | {ll:.2f} | "
              f"{ll / ll0:.2f}× | {math.log2(tris) / math.log2(b[0]):.2f}× |")
    print(f"\nCallgrind's cache model (L1 32 KiB, last level {a.ll_mib} MiB), one thread, `Scene::hit`, {a.rays:,} incoherent rays "
          "(origins uniform in [−1.5, 1.5]³, uniform directions) per mesh; rerun with `python3 bench/raycast_cache.py`.")


if __name__ == "__main__":
    main()
