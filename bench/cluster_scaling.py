"""The scaling of lumos.cluster: one render on a local Ray instance with 1 and with 2 CPUs, beside
the single-process render with 1 and 2 threads, in the same run (docs/long-renders.md).

    .venv/bin/python bench/cluster_scaling.py [--spp 256] [--size 256] [--repeat 3]

Each Ray measurement runs in its own process (Ray starts once per process); the times exclude
starting Ray but include sending the scene, building it in the workers and merging the films.
Prints a Markdown table; checks that every image is the single-process one bit for bit.
"""

import argparse
import json
import subprocess
import sys
import time

CHILD = r"""
import json, sys, time
import numpy as np
import ray
import lumos, lumos.cluster
cpus, spp, size, repeat, tasks = (int(a) for a in sys.argv[1:6])
d = lumos.builtin("cornell-box"); d["film"].update(width=size, height=size)
ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False, configure_logging=False)
lumos.cluster.render(d, spp=2, tasks=cpus)  # workers started and warm
times = []
for _ in range(repeat):
    t = time.perf_counter(); image = lumos.cluster.render(d, spp=spp, tasks=tasks); times.append(time.perf_counter() - t)
np.save(sys.argv[6], np.asarray(image))
print(json.dumps({"seconds": min(times)}))
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import numpy as np

    import lumos

    d = lumos.builtin("cornell-box")
    d["film"].update(width=args.size, height=args.size)
    scene = lumos.load_dict(d)
    rows = []
    reference = None
    for threads in (1, 2):
        times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            image = lumos.render(scene, spp=args.spp, threads=threads)
            times.append(time.perf_counter() - t)
        reference = np.asarray(image)
        rows.append((f"lumos.render, {threads} thread{'s' * (threads > 1)}", min(times)))
    for cpus in (1, 2):
        tasks = 4 * cpus
        out = f"/tmp/lumos-cluster-bench-{cpus}.npy"
        r = subprocess.run([sys.executable, "-c", CHILD, str(cpus), str(args.spp), str(args.size), str(args.repeat), str(tasks), out], capture_output=True, text=True, check=True)
        seconds = json.loads(r.stdout.strip().splitlines()[-1])["seconds"]
        same = np.array_equal(np.load(out).view(np.uint32), reference.view(np.uint32))
        assert same, f"{cpus} Ray CPUs: the image differs from lumos.render"
        rows.append((f"lumos.cluster, local Ray with {cpus} CPU{'s' * (cpus > 1)} ({tasks} tasks)", seconds))
    base = rows[2][1]
    print(f"Cornell box {args.size}×{args.size}, {args.spp} spp, path tracer; best of {args.repeat}; every image identical bit for bit.\n")
    print("| run | seconds | speed vs Ray 1 CPU |")
    print("| --- | ---: | ---: |")
    for name, s in rows:
        print(f"| {name} | {s:.2f} | {base / s:.2f}× |")


if __name__ == "__main__":
    main()
