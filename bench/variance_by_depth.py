#!/usr/bin/env python3
"""Where a path-traced image's noise lives, bounce by bounce (issue #20).

Renders the Cornell box (tests/data/cornell-box.json) with `lumos render --max-depth D` for
each D of --depths, --seeds times with seeds 0, 1, …, and prints per depth the per-pixel
variance over the seeds, averaged over the pixels more than 3 px from any pixel whose
reference exceeds 1 (the mask of bench/efficiency.py), and what each depth adds to it. The
variance of a depth-D render holds the noise of the paths' first D bounces, so the increments
say which bounces hold the noise (bench/profile.md, "Where the Cornell box's noise at 16 spp
lives"). Any extra flags for lumos go in --lumos-args (`--sampler independent`, say).

Setup: numpy (the Mitsuba venv of bench/mitsuba_cornell.py has it: run with
target/bench/mitsuba-venv/bin/python, or this script re-runs itself there) and
`cargo build --release -p lumos-cli`. Run from the repository root:

    python3 bench/variance_by_depth.py [--spp 16] [--seeds 12] [--depths 1,2,3,4,7]
"""
import argparse, os, sys, tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_cornell as mc  # noqa: E402
from efficiency import away_mask, render_lumos  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--seeds", type=int, default=12)
    ap.add_argument("--depths", default="1,2,3,4,7")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--lumos-args", default="")
    ap.add_argument("--venv", default=os.environ.get("MITSUBA_VENV", os.path.join(mc.ROOT, "target", "bench", "mitsuba-venv")))
    a = ap.parse_args()
    if a.seeds < 2:
        sys.exit("--seeds: at least 2 (the variance is over the seeds)")
    if not os.access(mc.LUMOS, os.X_OK):
        sys.exit(f"{mc.LUMOS} not found: build it first with `cargo build --release -p lumos-cli`")
    try:
        import numpy as np
    except ImportError:
        mc.ensure_env(a)
        import numpy as np
    away = away_mask(mc.read_pfm(mc.REF))
    print(f"### Variance by depth: Cornell box, {a.spp} spp, {a.seeds} seeds, lumos {a.lumos_args or '(defaults)'}\n")
    print(f"Away from bright pixels: {away.mean() * 100:.1f} % of the image.\n")
    print("| max depth | mean value | variance | added by this depth | share of the deepest |")
    print("|---:|---:|---:|---:|---:|")
    rows = []
    with tempfile.TemporaryDirectory(prefix="lumos-var-") as tmp:
        out = os.path.join(tmp, "v.pfm")
        for depth in [int(d) for d in a.depths.split(",")]:
            a.mitsuba_depth = depth + 1  # render_lumos passes --max-depth mitsuba_depth - 1
            stack = np.stack([render_lumos(a, mc.SCENE, a.spp, seed, out)[0] for seed in range(a.seeds)])
            rows.append((depth, float(stack.mean(axis=0)[away].mean()), float(stack.var(axis=0, ddof=1)[away].mean())))
    deepest = rows[-1][2]
    before = 0.0
    for depth, mean, var in rows:
        print(f"| {depth} | {mean:.4f} | {var:.3e} | {var - before:.3e} | {(var - before) / deepest * 100:.1f} % |")
        before = var


if __name__ == "__main__":
    main()
