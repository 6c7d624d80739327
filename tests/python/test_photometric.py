"""Photometric lights from Python: a manufacturer's IES file read by hand and by lumos, and the
illuminance on a floor point under a downlight, computed from the file and measured in a render
(the worked example of docs/photometric.md)."""

import math

import numpy as np
import pytest

import lumos

from conftest import ROOT

DOWNLIGHT = ROOT / "tests" / "data" / "photometric" / "rab-7.ies"


def read_axial_ies(path):
    """The γ angles and candela of an axially symmetric IES file (one C plane), by hand: the
    numbers after TILT=NONE are lamps, lumens, multiplier, #γ, #C, type, units, width, length,
    height, ballast, future use, watts, then the γ angles, the C angle, the candela values."""
    text = path.read_text(encoding="latin-1")
    numbers = [float(t) for t in text[text.index("TILT=NONE") + 9 :].split()]
    multiplier, n_gamma, n_c, ballast = numbers[2], int(numbers[3]), int(numbers[4]), numbers[10]
    assert n_c == 1
    body = numbers[13:]
    gammas = body[:n_gamma]
    candela = [v * multiplier * ballast for v in body[n_gamma + 1 : 2 * n_gamma + 1]]
    return gammas, candela


def test_the_profile_reads_as_the_file_says():
    gammas, candela = read_axial_ies(DOWNLIGHT)
    p = lumos.Profile(str(DOWNLIGHT))
    assert p.gamma == gammas and p.c == [0.0]
    assert p.table == [candela]
    assert p.candela(123.0, 37.5) == pytest.approx(np.interp(37.5, gammas, candela), rel=1e-12)
    # RAB's DLED6R8Y: 531.98 lm by Photometric Toolbox.
    assert p.flux_lm == pytest.approx(531.98, rel=0.005)
    assert lumos.Profile("builtin:downlight").table == p.table
    with pytest.raises(lumos.SceneError, match="cannot read the profile"):
        lumos.Profile("no-such-lamp.ies")


def test_lux_on_a_floor_point_under_a_downlight():
    # By hand: the downlight hangs 2.5 m above the floor; the point lies 1.2 m off its axis.
    # γ = atan(1.2 / 2.5), d² = 2.5² + 1.2²; the illuminance is E = I(γ)·cos γ / d² lux.
    h, x = 2.5, 1.2
    gammas, candela = read_axial_ies(DOWNLIGHT)
    gamma = math.degrees(math.atan2(x, h))
    d2 = h * h + x * x
    lux = np.interp(gamma, gammas, candela) * math.cos(math.radians(gamma)) / d2
    # Measured: a white Lambertian floor (reflectance 1) seen from above through a 2 cm
    # orthographic window at the point. In lumos's units such a floor shows E as its pixel value
    # (I_L / d² at normal incidence, docs/scene-format.md): the render reads in lux.
    scene = lumos.load_dict(
        {
            "film": {"width": 3, "height": 3},
            "camera": {"type": "orthographic", "position": [x, 1, 0], "look_at": [x, 0, 0], "up": [0, 0, -1], "height": 0.02},
            "render": {"integrator": "local", "spp": 16},
            "objects": [{"shape": "quad", "origin": [-5, 0, 5], "edge_u": [10, 0, 0], "edge_v": [0, 0, -10], "material": {"type": "diffuse", "reflectance": 1}}],
            "lights": [{"type": "photometric", "position": [0, h, 0], "profile": str(DOWNLIGHT)}],
        }
    )
    image = np.asarray(lumos.render(scene))
    measured = float(image[1, 1].mean())
    # Over the 7 mm pixel E changes by < 0.1 %.
    assert measured == pytest.approx(lux, rel=2e-3), (measured, lux)
    info = scene.describe()
    assert info["lights"][0]["type"] == "photometric"
    assert info["lights"][0]["flux_lm"] == pytest.approx(531.98, rel=0.005)
    assert info["lights"][0]["power"] == pytest.approx(math.pi * info["lights"][0]["flux_lm"], rel=1e-5)
