#!/usr/bin/env python3
"""Ray casting side by side: the lumos BVH and Embree 3 on the same mesh and the same rays (issue #5).

Writes a ~1M-triangle bumpy sphere and 4M incoherent + 4M coherent rays once (`lumos-raycast
gen`, files in --data, default target/bench/raycast), then on --threads threads:
  - lumos: `lumos-raycast trace` (scene build = BVH build; closest hit without surface geometry),
  - Embree 3.13 (Debian's libembree-dev) through its C API: bench/embree_raycast.cpp, with
    rtcIntersect1 and with rtcIntersect8/16 packets,
  - Embree 4 through PyPI's embreex (bench/embreex_raycast.py; skipped when its venv,
    $EMBREEX_PYTHON or target/bench/embreex-venv/bin/python, is missing),
and compares every ray's hit with the fastest Embree run's: same triangle, or t within 1e-4
relative. Prints a Markdown section (build time, Mrays/s, ratios, agreement, memory per
triangle); bench/run.py includes it in docs/benchmarks.md.

Run from the repository root: python3 bench/raycast.py   (needs g++ and libembree-dev;
builds the release lumos-raycast itself).
"""
import argparse, json, os, shutil, statistics, struct, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RAYCAST = os.path.join(ROOT, "target", "release", "lumos-raycast")
LUMOS = "lumos `Scene::hit`, one ray per call (8-wide BVH, AVX2 where the CPU has it; 4-triangle SSE2 leaves)"
LUMOS_BATCH = "lumos `Scene::hit_batch`, 8 rays in flight, interleaved"
LUMOS_PACKETS = "lumos `Scene::hit_packets`, packets of 32 consecutive rays"
# Embree 4 through PyPI's embreex, in a venv of its own (bench/embreex_raycast.py has the setup).
EMBREEX_PYTHON = os.environ.get("EMBREEX_PYTHON", os.path.join(ROOT, "target", "bench", "embreex-venv", "bin", "python"))


def run_json(cmd, env=None):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=None if env is None else {**os.environ, **env}).stdout
    return json.loads(out.strip().splitlines()[-1])


def read_hits(path):
    with open(path, "rb") as f:
        data = f.read()
    return list(struct.iter_unpack("<fI", data))


def agreement(a, b):
    """Fraction of rays on which two hit lists agree: both miss, the same triangle, or t within 1e-4 relative."""
    same = 0
    for (ta, pa), (tb, pb) in zip(a, b):
        if pa == pb or (pa != 0xFFFFFFFF and pb != 0xFFFFFFFF and abs(ta - tb) <= 1e-4 * max(abs(ta), abs(tb))):
            same += 1
    return same / len(a)


def embree_headers():
    """Whether g++ is here and finds <embree3/rtcore.h> on its include path."""
    if not shutil.which("g++"):
        return False
    probe = subprocess.run(["g++", "-E", "-x", "c++", "-"], input="#include <embree3/rtcore.h>\n",
                           capture_output=True, text=True)
    return probe.returncode == 0


def section(threads, data, repeat):
    """The Markdown section, or an explanation of what is missing."""
    if not embree_headers():
        return "## Ray casting vs Embree (issue #5)\n\nEmbree is not installed (`apt-get install libembree-dev`); no figure.\n"
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "lumos-bench"], cwd=ROOT, check=True)
    embree = os.path.join(data, "embree_raycast")
    embreex = EMBREEX_PYTHON if os.path.exists(EMBREEX_PYTHON) else None
    subprocess.run(["g++", "-O2", "-std=c++17", os.path.join(ROOT, "bench", "embree_raycast.cpp"), "-o", embree, "-lembree3", "-lpthread"], check=True)
    if not os.path.exists(os.path.join(data, "coherent.rays")):
        run_json([RAYCAST, "gen", data])
    rows, agree = [], []
    # Every run of a tracer makes the same build, so its build time is best judged over all of
    # them: lumos's runs and Embree 3's (rtcIntersect1/8/16 on both ray sets).
    builds = {"lumos": [], "Embree 3": []}
    for kind in ("incoherent", "coherent"):
        rays = os.path.join(data, kind + ".rays")
        lumos_cmd = lambda out: [RAYCAST, "trace", data, rays, out, str(threads)]
        sides = [(LUMOS, lumos_cmd, {"LUMOS_TRACE": "single"}), (LUMOS_BATCH, lumos_cmd, {"LUMOS_TRACE": "interleaved"}), (LUMOS_PACKETS, lumos_cmd, {"LUMOS_TRACE": "packets"})]
        for p in (1, 8, 16):
            name = "Embree 3 rtcIntersect%d" % p
            sides.append((name, lambda out, p=p: [embree, data, rays, out, str(threads), str(p)], None))
        if embreex:
            sides.append(("Embree 4 (embreex, one rtcIntersect1 call per ray)", lambda out: [embreex, os.path.join(ROOT, "bench", "embreex_raycast.py"), data, rays, out, str(threads)], None))
        results = {}
        for name, cmd, env in sides:
            out = os.path.join(data, "%s.%d.hits" % (kind, len(results)))
            runs = [run_json(cmd(out), env) for _ in range(repeat)]
            for tracer in builds:
                if name.startswith(tracer):
                    builds[tracer].extend(r["build_s"] for r in runs)
            results[name] = (statistics.median(r["build_s"] for r in runs), statistics.median(r["mrays_per_s"] for r in runs), runs[-1], out)
        best_embree = max((n for n in results if n.startswith("Embree")), key=lambda n: results[n][1])
        lumos = results[LUMOS]
        single_hits = read_hits(lumos[3])
        a = agreement(single_hits, read_hits(results[best_embree][3]))
        same = single_hits == read_hits(results[LUMOS_BATCH][3]) and single_hits == read_hits(results[LUMOS_PACKETS][3])
        agree.append((kind, best_embree, a, same))
        for name, (build, mrays, last, _) in results.items():
            rows.append((kind, name, build, mrays, mrays / results[best_embree][1], lumos[0] / build if not name.startswith("lumos") else None))
        mem = lumos[2]
    tris = mem["triangles"]
    # The builds once more, lumos's and Embree 3's alternating in pairs (processes that read the
    # mesh and 1,024 rays, build, trace them): a drift of the shared machine's speed between the
    # blocks of runs above then falls on both sides alike.
    few = os.path.join(data, "few.rays")
    with open(os.path.join(data, "coherent.rays"), "rb") as f:
        head = f.read(8 + 24 * 1024)
    with open(few, "wb") as f:
        f.write(b"LRAY" + struct.pack("<I", 1024) + head[8:])
    pairs = []
    for _ in range(2 * repeat + 6):
        lumos_build = run_json([RAYCAST, "trace", data, few, os.path.join(data, "few.0.hits"), str(threads)], {"LUMOS_TRACE": "single"})["build_s"]
        embree_build = run_json([embree, data, few, os.path.join(data, "few.1.hits"), str(threads), "1"])["build_s"]
        pairs.append((lumos_build, embree_build))
    s = ["## Ray casting vs Embree (issue #5)\n",
         "Rerun with `python3 bench/raycast.py` (also part of `python3 bench/run.py`). A bumpy UV sphere of %s triangles; 4M incoherent rays (origins uniform in [−1.5, 1.5]³, uniform directions) and 4M coherent pinhole-camera rays in 4×4-pixel tiles; the same ray files for every side; closest hit, %d threads, median of %d runs. lumos traces with `Scene::hit` (no surface geometry), one ray per call, or with `Scene::hit_batch`, which keeps 8 rays of each 1024-ray share in flight and switches between them at every node or leaf visit, so that one ray's wait for memory overlaps the others' work (the same hits; it pays for incoherent rays, not for coherent ones, whose nodes are in the cache), or with `Scene::hit_packets`, which traverses 32 consecutive rays (two tiles of coherent rays) together: each node is loaded and its children ordered and pushed once for the packet, its boxes tested by every ray that entered it (the same hits; it pays where the rays travel alike), Embree 3 with `rtcIntersect1` or packets of 8/16 (`RTCRayHit8/16`), Embree 4 through embreex (numpy arrays in, one `rtcIntersect1` per ray, Python threads over shares of the rays; its build time includes the scene's lazy commit); all build with their defaults.\n" % (format(tris, ","), threads, repeat),
         "| rays | tracer | build (s) | M rays/s | vs fastest Embree | lumos build / this build |",
         "|---|---|---:|---:|---:|---:|"]
    for kind, name, build, mrays, ratio, build_ratio in rows:
        s.append("| %s | %s | %.3f | %.2f | %.2f× | %s |" % (kind, name, build, mrays, ratio, "%.2f×" % build_ratio if build_ratio else "–"))
    s.append("")
    for kind, name, a, same in agree:
        s.append("Hit agreement of lumos with %s, %s rays: %.4f%% (same triangle, or t within 1e-4 relative; target ≥ 99.99%%); `hit_batch`, `hit_packets` and `hit` give %s." % (name, kind, 100 * a, "the same hits bit for bit" if same else "DIFFERENT hits"))
    s.append("\nlumos memory per triangle: BVH + triangle data (the nodes, and the leaf blocks with each triangle's vertices and index, the data traversal reads) %.1f bytes (target of issue #5: ≤ 64); besides, the indexed mesh the scene keeps for shading %.1f bytes and the object and shape tables %.1f bytes (%d bytes for the whole scene: nothing is stored per triangle): %.1f in all." % (mem["bvh_bytes"] / tris, mem["mesh_bytes"] / tris, mem["table_bytes"] / tris, mem["table_bytes"], (mem["bvh_bytes"] + mem["mesh_bytes"] + mem["table_bytes"]) / tris))
    lb, eb = statistics.median(builds["lumos"]), statistics.median(builds["Embree 3"])
    s.append("Build time over all runs (each run of a tracer makes the same build, so the per-row figures above differ by noise alone): lumos median %.3f s (%d runs), Embree 3 median %.3f s (%d runs): **%.2f×**." % (lb, len(builds["lumos"]), eb, len(builds["Embree 3"]), lb / eb))
    pl, pe = statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)
    s.append("Builds alternating in pairs (%d pairs, each process reading the mesh and 1,024 rays): lumos median %.3f s, Embree 3 median %.3f s: **%.2f×** (the pairs' own ratios %.2f–%.2f×, median %.2f×)." % (len(pairs), pl, pe, pl / pe, min(a / b for a, b in pairs), max(a / b for a, b in pairs), statistics.median(a / b for a, b in pairs)))
    s.append("Targets of issue #5 against the faster Embree: throughput ≥ 0.8× on both ray sets, build time ≤ 1.5×.\n")
    return "\n".join(s)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--data", default=os.path.join(ROOT, "target", "bench", "raycast"))
    a = ap.parse_args()
    os.makedirs(a.data, exist_ok=True)
    print(section(a.threads, a.data, a.repeat))


if __name__ == "__main__":
    sys.exit(main())
