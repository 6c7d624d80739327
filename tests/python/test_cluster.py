"""lumos.cluster on a local Ray instance with 2 CPUs: the Cornell box equals the CLI's render bit
for bit, a task whose worker is killed halfway is retried and the image is unchanged, and
`python -m lumos.cluster` writes the same file. Ray comes from the `cluster` extra, which
`make test-python` installs."""

import subprocess
import sys

import pytest
import ray

import lumos
import lumos.cluster
from conftest import assert_same_bits


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def cornell(width=64, height=48):
    d = lumos.builtin("cornell-box")
    d["film"].update(width=width, height=height)
    return d


def test_a_local_cluster_renders_the_cli_image(local_ray, cli_render):
    image = lumos.cluster.render(cornell(), spp=24, tasks=5)
    assert_same_bits(image, cli_render(cornell(), "--spp", "24"))
    # With AOVs, and the partial film itself.
    out = lumos.cluster.render(cornell(), spp=6, tasks=4, aovs=["albedo"])
    whole = lumos.render(lumos.load_dict(cornell()), spp=6, aovs=["albedo"])
    assert_same_bits(out["image"], whole["image"])
    assert_same_bits(out["albedo"], whole["albedo"])
    part = lumos.cluster.render(cornell(), spp=6, tasks=3, partial=True)
    assert part.complete
    assert_same_bits(part.image, whole["image"])


def test_tiles_assemble_into_the_cli_image(local_ray, cli_render):
    """Row bands × sample ranges, with a Lanczos filter (samples of signed weights)."""
    d = cornell(40, 30)
    d["film"]["filter"] = "lanczos"
    image = lumos.cluster.render(d, spp=8, tasks=6, tiles=3)
    assert_same_bits(image, cli_render(d, "--spp", "8"))
    with pytest.raises(ValueError, match="bdpt"):
        lumos.cluster.render(d, spp=2, tiles=2, integrator="bdpt")


def test_a_killed_task_is_retried_and_the_image_is_unchanged(local_ray, cli_render, tmp_path, monkeypatch):
    marker = tmp_path / "killed"
    monkeypatch.setenv(lumos.cluster.TEST_KILL_ENV, str(marker))
    image = lumos.cluster.render(cornell(), spp=32, tasks=4)
    assert marker.exists(), "a task killed its worker"
    assert_same_bits(image, cli_render(cornell(), "--spp", "32"))


def test_mesh_files_travel_with_the_scene(local_ray, tmp_path, cli_render):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tri.obj").write_text("v -0.5 0 -0.3\nv 0.5 0 -0.3\nv 0 0.8 -0.3\nf 1 2 3\n")
    d = cornell(32, 24)
    d["objects"].append({"shape": "mesh", "file": "meshes/tri.obj", "material": next(iter(d["materials"]))})
    scene = lumos.load_dict(d, base_dir=tmp_path)
    image = lumos.cluster.render(scene, spp=4, tasks=2)
    assert_same_bits(image, lumos.render(scene, spp=4))


def test_the_module_cli_writes_the_cli_image(cli, tmp_path):
    r = subprocess.run([sys.executable, "-m", "lumos.cluster", "render", "cornell-box", "-o", str(tmp_path / "ray.pfm"), "--spp", "2", "--tasks", "3", "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    cli("render", "cornell-box", "--spp", "2", "-o", tmp_path / "cli.pfm", "--quiet", cwd=tmp_path)
    assert (tmp_path / "ray.pfm").read_bytes() == (tmp_path / "cli.pfm").read_bytes()


def test_split_covers_the_samples_once():
    assert lumos.cluster.split(10, 3) == [(0, 3), (3, 6), (6, 10)]
    assert lumos.cluster.split(2, 8) == [(0, 1), (1, 2)]
    with pytest.raises(ValueError):
        lumos.cluster.split(0, 1)


def test_a_missing_ray_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"pip install 'lumos\[cluster\]'"):
        lumos.cluster.render(cornell(), spp=1)
