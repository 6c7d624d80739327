#!/usr/bin/env python3
"""Writes a lumos sensor file (docs/camera.md, "Sensor response") from a camera's measured
spectral sensitivities: the three curves as measured, and the 3×3 matrix from the camera's raw
values to CIE XYZ, fitted here.

The matrix is the least-squares fit of the curves to the CIE 1931 colour-matching functions
under D65, minimising ∫ |M·s(λ) − (x̄, ȳ, z̄)(λ)|² D65(λ) dλ over 380–780 nm (the Luther–Ives
condition as nearly as the sensor allows it), then scaled row by row so that D65 itself maps
exactly to its XYZ (white stays white). The CIE functions and D65 are read from
crates/lumos-core/src/spectrum/tables.rs, so the fit uses the numbers lumos renders with.

    .venv/bin/python tools/sensor_fit.py tests/data/sensors/canon-eos-5d-mark-ii.csv \\
        --name "Canon EOS 5D Mark II" --source "..." -o tests/data/sensors/canon-eos-5d-mark-ii.json
"""
import argparse, csv, json, os, re

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TABLES = os.path.join(ROOT, "crates", "lumos-core", "src", "spectrum", "tables.rs")


def table(text, name):
    m = re.search(rf"pub const {name}: \[f32; \d+\] = \[(.*?)\];", text, re.S)
    return np.array([float(v) for v in m.group(1).replace("\n", " ").split(",") if v.strip()])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv", help="wavelength,R,G,B rows (nm, any scale)")
    ap.add_argument("--name", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    rows = [r for r in csv.DictReader(open(a.csv))]
    lam = np.array([float(r["wavelength"]) for r in rows])
    s = np.array([[float(r[k]) for k in "RGB"] for r in rows])
    text = open(TABLES).read()
    nm = np.arange(360, 831)
    cmf = np.stack([table(text, f"CIE_{c}") for c in "XYZ"], axis=1)
    d65 = np.interp(nm, np.arange(300, 831, 5), table(text, "D65"))
    # The sensor at 1 nm (linear between its samples, 0 outside them), weighted by D65.
    s1 = np.stack([np.interp(nm, lam, s[:, k], left=0, right=0) for k in range(3)], axis=1)
    inside = (nm >= lam[0]) & (nm <= lam[-1])
    w = np.sqrt(d65[inside])[:, None]
    m, *_ = np.linalg.lstsq(s1[inside] * w, cmf[inside] * w, rcond=None)
    m = m.T  # XYZ = M · raw
    # raw = ∫ L s dλ / ∫ ȳ dλ, XYZ likewise: D65's raw and XYZ, and the row scales that match them.
    y_int = cmf[:, 1].sum()
    raw_white = (d65[:, None] * s1).sum(axis=0) / y_int
    xyz_white = (d65[:, None] * cmf).sum(axis=0) / y_int
    m = m * (xyz_white / (m @ raw_white))[:, None]
    out = {
        "name": a.name,
        "source": a.source,
        "wavelengths": lam.tolist(),
        "r": s[:, 0].tolist(),
        "g": s[:, 1].tolist(),
        "b": s[:, 2].tolist(),
        "to_xyz": [[round(float(v), 6) for v in row] for row in m],
    }
    # One key per line, each list on its line.
    lines = [f" {json.dumps(k)}: {json.dumps(v)}" for k, v in out.items()]
    with open(a.output, "w") as f:
        f.write("{\n" + ",\n".join(lines) + "\n}\n")
    print("to_xyz =", out["to_xyz"])


if __name__ == "__main__":
    main()
