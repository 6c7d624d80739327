#!/usr/bin/env python3
"""Writes scenes/pool.json: a tiled pool seen from under the water, lit by a spot light through
a wavy water surface (an inline mesh: a height field with smooth normals).

The camera is under the surface, so the caustic network on the floor and walls is seen directly
(light, refraction, diffuse tile, camera: L S D E, the paths bdpt samples by light tracing);
seen from above, through the water, it would be L S D S E, which no bdpt strategy samples.

Run from the repository root: python3 scenes/generators/pool.py
"""
import json
import math

N = 60  # grid cells per side
HALF = 1.5  # the pool spans [-HALF, HALF]² in x and z
LEVEL = 1.0  # mean water level


def height(x, z):
    """Water level at (x, z): a few travelling-wave crests of different directions."""
    waves = [(0.012, 11.0, 0.0, 0.3), (0.010, 13.0, 1.1, 1.7), (0.008, 16.0, 2.3, 0.9), (0.006, 19.0, 0.6, 2.8)]
    y = LEVEL
    for a, k, angle, phase in waves:
        y += a * math.sin(k * (x * math.cos(angle) + z * math.sin(angle)) + phase)
    return y


def normal(x, z, e=1e-3):
    dx = (height(x + e, z) - height(x - e, z)) / (2 * e)
    dz = (height(x, z + e) - height(x, z - e)) / (2 * e)
    n = (-dx, 1.0, -dz)
    length = math.sqrt(sum(c * c for c in n))
    return [c / length for c in n]


def surface():
    positions, normals, indices = [], [], []
    for j in range(N + 1):
        for i in range(N + 1):
            x, z = -HALF + 2 * HALF * i / N, -HALF + 2 * HALF * j / N
            positions += [round(x, 4), round(height(x, z), 5), round(z, 4)]
            normals += [round(c, 5) for c in normal(x, z)]
    for j in range(N):
        for i in range(N):
            a = j * (N + 1) + i
            b, c, d = a + 1, a + N + 1, a + N + 2
            # Counter-clockwise seen from above: the true normal points up, out of the water.
            indices += [a, c, b, b, c, d]
    return positions, normals, indices


def main():
    positions, normals, indices = surface()
    tiles = {"checker": {"even": [0.85, 0.9, 0.92], "odd": [0.25, 0.55, 0.75], "scale": 8}}
    wall_tiles = {"checker": {"even": [0.85, 0.9, 0.92], "odd": [0.25, 0.55, 0.75], "scale": 5}}
    h = 1.6  # wall height
    scene = {
        "film": {"width": 400, "height": 300},
        "camera": {"type": "perspective", "position": [-0.9, 0.6, 1.35], "look_at": [0.3, 0.2, -0.5], "up": [0, 1, 0], "fov": 62},
        "render": {"integrator": "bdpt", "spp": 256, "max_depth": 8, "seed": 0},
        "background": 0.0,
        "materials": {
            "tiles": {"type": "diffuse", "reflectance": tiles},
            "wall tiles": {"type": "diffuse", "reflectance": wall_tiles},
            "water": {"type": "dielectric", "ior": 1.33, "tint": [0.92, 0.97, 1.0]},
        },
        "lights": [
            {"type": "spot", "position": [0.6, 7.0, 0.9], "target": [0, 0, 0], "intensity": 14, "cutoff": 18, "falloff_start": 15},
        ],
        "objects": [
            {"name": "pool floor", "shape": "quad", "origin": [-HALF, 0, HALF], "edge_u": [2 * HALF, 0, 0], "edge_v": [0, 0, -2 * HALF], "material": "tiles"},
            {"name": "back wall", "shape": "quad", "origin": [-HALF, 0, -HALF], "edge_u": [2 * HALF, 0, 0], "edge_v": [0, h, 0], "material": "wall tiles"},
            {"name": "right wall", "shape": "quad", "origin": [HALF, 0, -HALF], "edge_u": [0, 0, 2 * HALF], "edge_v": [0, h, 0], "material": "wall tiles"},
            {"name": "left wall", "shape": "quad", "origin": [-HALF, 0, HALF], "edge_u": [0, 0, -2 * HALF], "edge_v": [0, h, 0], "material": "wall tiles"},
            {"name": "front wall", "shape": "quad", "origin": [HALF, 0, HALF], "edge_u": [-2 * HALF, 0, 0], "edge_v": [0, h, 0], "material": "wall tiles"},
            {"name": "wavy water surface (a height field, smooth normals); the camera is under it", "shape": "mesh",
             "positions": positions, "normals": normals, "indices": indices, "material": "water"},
        ],
    }
    with open("scenes/pool.json", "w") as f:
        json.dump(scene, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
