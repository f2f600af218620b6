"""No input reachable from Python crashes or hangs the process (issue 12, item 3).
Each case that used to segfault, abort or hang runs in a fresh interpreter, so a
regression fails the test instead of killing pytest."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from test_render_cases import ramp_tf, two_level

import amrstitch

PRELUDE = """
import sys
sys.path.insert(0, {tests!r})
import numpy as np
import amrstitch
from test_render_cases import ramp_tf, two_level
"""


def script(code):
    tests = os.path.dirname(os.path.abspath(__file__))
    return PRELUDE.format(tests=tests) + textwrap.dedent(code)


def run_isolated(code, timeout=120):
    proc = subprocess.run(
        [sys.executable, "-c", script(code)], capture_output=True, text=True, timeout=timeout
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def test_mesh_of_none_is_a_type_error():
    out = run_isolated(
        """
        try:
            amrstitch.Mesh(None)
        except TypeError as e:
            print("TypeError:", e)
        """
    )
    assert "TypeError: Mesh: hierarchy must be an amrstitch.Hierarchy, not None" in out


def test_thread_limits():
    h = two_level()
    cam = amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 35, 16, 16)
    with pytest.raises(ValueError, match=r"threads must be in 0\.\.1024"):
        amrstitch.render_image(amrstitch.Mesh(h), cam, ramp_tf(), threads=2000)
    with pytest.raises(ValueError, match=r"threads must be in 0\.\.1024"):
        amrstitch.render_image(amrstitch.Mesh(h), cam, ramp_tf(), threads=-1)


def test_threads_that_cannot_start_fall_back_to_fewer():
    # Under an address-space limit most of 1024 threads (8 MiB stacks) cannot start: the
    # pass must run on those that did and give the single-thread image, not abort.
    out = run_isolated(
        """
        import resource
        h = two_level()
        mesh = amrstitch.Mesh(h)
        cam = amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 35, 48, 48)
        one = amrstitch.render_image(mesh, cam, ramp_tf(), threads=1).image
        with open("/proc/self/status") as f:
            vm = [int(l.split()[1]) for l in f if l.startswith("VmSize")][0] * 1024
        resource.setrlimit(resource.RLIMIT_AS, (vm + (512 << 20), resource.RLIM_INFINITY))
        many = amrstitch.render_image(mesh, cam, ramp_tf(), threads=1024, tile_size=4).image
        print("same", bool((many == one).all()))
        """
    )
    assert "same True" in out


def test_packed_structured_field_is_read_correctly():
    # A field of a packed structured array has byte strides that are not multiples of 8.
    rng = np.random.default_rng(5)
    rec = np.zeros((8, 8, 8), dtype=np.dtype([("flag", "u1"), ("v", "<f8")], align=False))
    rec["v"] = rng.random((8, 8, 8))
    view = rec["v"]
    assert any(s % 8 for s in view.strides)
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (7, 7, 7), view)])
    np.testing.assert_array_equal(np.asarray(h.data(0, 0)), rec["v"])
    # A misaligned view into a byte buffer, and a transposed, strided view.
    raw = np.zeros(8 * 512 + 3, np.uint8)
    mis = raw[3:].view("<f8").reshape(8, 8, 8)
    mis[...] = rec["v"]
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (7, 7, 7), mis)])
    np.testing.assert_array_equal(np.asarray(h.data(0, 0)), rec["v"])
    big = rng.random((16, 8, 24))
    t = big[::2, :, ::3]
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], [(0, (0, 0, 0), (7, 7, 7), t)])
    np.testing.assert_array_equal(np.asarray(h.data(0, 0)), t)


def test_render_limits_are_validated_early():
    h = two_level()
    mesh = amrstitch.Mesh(h)
    cam = amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 35, 8, 8)
    with pytest.raises(ValueError, match=r"samples_per_cell must be in 1\.\.4096"):
        amrstitch.render_image(mesh, cam, ramp_tf(), samples_per_cell=65536)
    with pytest.raises(ValueError, match=r"65536 x 65536 pixels is more than the 2\^28"):
        amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 35, 65536, 65536)
    with pytest.raises(ValueError, match=r"background values must be finite"):
        amrstitch.render_image(mesh, cam, ramp_tf(), background=(0, 0, 0, float("inf")))


def test_ctrl_c_stops_a_long_pass_promptly():
    # A pass of about a minute (1024^2 pixels at 512 samples per cell, one thread); SIGINT
    # one second in must surface as KeyboardInterrupt within a couple of seconds.
    code = script(
        """
        import time
        h = two_level()
        mesh = amrstitch.Mesh(h)
        cam = amrstitch.Camera.look_at((-5, -7, -9), (4, 4, 4), (0, 0, 1), 35, 1024, 1024)
        print("start", flush=True)
        t0 = time.perf_counter()
        try:
            amrstitch.render_image(mesh, cam, ramp_tf(), samples_per_cell=512, threads=1,
                                   check_watertight=True)
            print("finished", time.perf_counter() - t0)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t0)
        """
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "start"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert out.startswith("interrupted"), out
    assert float(out.split()[1]) < 4.0, out


def test_one_cell_thick_domain_is_a_clear_error():
    layer = [(0, (0, 0, 0), (7, 7, 0), np.ones((8, 8, 1)))]
    h = amrstitch.Hierarchy.from_arrays((0, 0, 0), 1.0, [], layer, source="slab2d.npz")
    with pytest.raises(
        amrstitch.HierarchyError,
        match=r"slab2d\.npz: the mesh is empty.*one "
        r"cell thick along z",
    ):
        amrstitch.Mesh(h)
