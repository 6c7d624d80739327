"""Renders and Python threads: the GIL is released while rendering, Ctrl-C stops a render and
raises KeyboardInterrupt, a cancel event stops a render in another thread, progress is reported,
and the process stays usable after every one of them."""

import _thread
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import lumos
from conftest import assert_same_bits

# A render that would take minutes on two cores (64×64 pixels of 200 000 path-traced samples),
# so that any of these tests finishing at all shows that the render was stopped.
LONG_SPP = 200_000


@pytest.fixture
def cornell():
    return lumos.load("cornell-box", width=64, height=64)


def test_ctrl_c_stops_a_render_within_a_second_and_leaves_the_process_usable(cornell):
    timer = threading.Timer(0.3, _thread.interrupt_main)
    with pytest.raises(KeyboardInterrupt):
        timer.start()
        start = time.monotonic()
        lumos.render(cornell, spp=LONG_SPP)
    stopped = time.monotonic() - start - 0.3
    timer.join()
    # A generous bound for a loaded machine; the render itself polls every 50 ms and stops
    # within one pixel's samples (about 0.1 s here).
    assert stopped < 1.5, f"stopped {stopped:.2f} s after the interrupt"
    assert lumos.render(cornell, spp=1).shape == (64, 64, 3)


def test_sigint_from_outside_interrupts_a_render(tmp_path):
    child = textwrap.dedent(
        f"""
        import lumos
        scene = lumos.load("cornell-box", width=64, height=64)
        try:
            print("rendering", flush=True)
            lumos.render(scene, spp={LONG_SPP})
            print("finished")
        except KeyboardInterrupt:
            print("interrupted", flush=True)
        print("usable" if lumos.render(scene, spp=1).max() > 0 else "broken", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "rendering"
    time.sleep(0.3)
    os.kill(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    assert out.split() == ["interrupted", "usable"]


def test_other_python_threads_run_during_a_render():
    scene = lumos.load("cornell-box", width=32, height=32)
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    spinner = threading.Thread(target=spin)
    spinner.start()
    try:
        before = count[0]
        image = lumos.render(scene, spp=256, threads=1)
        during = count[0] - before
    finally:
        stop.set()
        spinner.join()
    # Holding the GIL for the render would leave the counter where it was.
    assert during > 10_000, f"the other thread counted {during} during {image.stats['seconds']:.2f} s of rendering"


def test_two_threads_render_one_scene_at_once():
    scene = lumos.load("whitted", width=32, height=24, spp=2)
    results = [None, None]

    def work(i):
        results[i] = lumos.render(scene, threads=1)

    workers = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert_same_bits(results[0], results[1])
    assert_same_bits(results[0], lumos.render(scene))


def test_a_render_in_a_thread_stops_when_its_cancel_event_is_set(cornell):
    cancel, started = threading.Event(), threading.Event()
    outcome = {}

    def work():
        try:
            # Progress is first reported at the first poll, once the render runs.
            lumos.render(cornell, spp=LONG_SPP, cancel=cancel, progress=lambda done, total: started.set())
        except lumos.RenderCancelled as e:
            outcome["error"] = e

    worker = threading.Thread(target=work)
    worker.start()
    assert started.wait(timeout=30)
    # Editing a scene while it renders is refused (and changes nothing).
    with pytest.raises(RuntimeError, match="rendering in another thread"):
        cornell.set("camera.fov", 20)
    assert cornell.camera.fov == 39.3077
    cancel.set()
    worker.join(timeout=10)
    assert not worker.is_alive()
    assert isinstance(outcome.get("error"), lumos.RenderCancelled)
    cornell.set("camera.fov", 20)
    assert lumos.render(cornell, spp=1).shape == (64, 64, 3)


def test_progress_reports_pixel_samples_and_its_exceptions_stop_the_render(cornell):
    calls = []
    image = lumos.render(cornell, spp=8, progress=lambda done, total: calls.append((done, total)))
    total = 64 * 64 * 8
    assert calls and all(t == total for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls), "done only grows"
    assert calls[-1] == (total, total)
    assert image.max() > 0

    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop

    start = time.monotonic()
    with pytest.raises(Stop):
        lumos.render(cornell, spp=LONG_SPP, progress=stop)
    assert time.monotonic() - start < 2.0


def test_a_progress_bar_goes_to_stderr(capsys):
    lumos.render(lumos.load("point-light", width=16, height=12, spp=1), progress=True)
    err = capsys.readouterr().err
    assert "100.0%" in err and err.endswith("\n")
    assert np.asarray(lumos.render(lumos.load("point-light", width=16, height=12, spp=1))).max() > 0
