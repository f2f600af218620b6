"""render-series over a Dask LocalCluster (two worker processes): frames equal the serial
render and `python -m amrstitch render` bit for bit, camera paths, a lost worker's step
is redone, clear errors, and no worker process outlives a run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import OpenImageIO as oiio
import psutil
import pytest

import amrstitch
from amrstitch.cli import main
from amrstitch.distributed import (
    CameraPath,
    CameraSpec,
    Domain,
    RenderSettings,
    SchedulerUnreachable,
    SeriesError,
    expand_steps,
    load_camera_path,
    render_series,
)
from amrstitch.distributed.series import describe_step

from amr_cases import build, case_boxes, smooth_field
from shared_data import DATA

CLAW = DATA / "amrclaw" / "euler_3d_radial_r22"
SIZE = (40, 30)


def read_exr(path: str | os.PathLike) -> np.ndarray:
    inp = oiio.ImageInput.open(str(path))
    assert inp is not None, oiio.geterror()
    try:
        return inp.read_image(oiio.FLOAT)
    finally:
        inp.close()


def series(tmp: Path, count: int = 3) -> list[str]:
    """`count` .npz steps of one layout whose field moves with the step."""
    boxes, ratios = case_boxes("touching")
    paths = []
    for s in range(count):

        def field(x, y, z, s=s):
            return smooth_field(x + 0.1 * s, y, z) + 2.0

        p = tmp / f"step{s:04d}.npz"
        amrstitch.save_npz(build(boxes, ratios, field=field), p)
        paths.append(str(p))
    return paths


def test_frames_equal_serial_and_render_command(tmp_path, client):
    steps = series(tmp_path)
    settings = RenderSettings(size=SIZE, range=(1.0, 3.5), samples_per_cell=2)
    cams = CameraPath(orbit_deg=60.0)
    dist = render_series(steps, tmp_path / "dask", cams, settings, client=client, on_step=None)
    serial = render_series(steps, tmp_path / "serial", cams, settings, workers=0, on_step=None)
    assert [r["name"] for r in dist] == ["step0000_npz", "step0001_npz", "step0002_npz"]
    assert len({r["pid"] for r in dist} - {os.getpid()}) >= 1  # ran in the workers
    images = []
    for i, (d, s) in enumerate(zip(dist, serial, strict=True)):
        a, b = read_exr(d["files"][0]), read_exr(s["files"][0])
        assert a.shape == (SIZE[1], SIZE[0], 4)
        np.testing.assert_array_equal(a, b)
        assert a[..., 3].max() > 0.05  # not blank
        images.append(a)
        # The batch render command, given this step's camera, writes the same final image.
        cam = cams.at(i, len(steps), describe_step(steps[0], settings), SIZE)
        cli = tmp_path / f"cli{i}"
        argv = ["render", steps[i], "--out", str(cli), "--size", *map(str, SIZE)]
        argv += ["--eye", *map(str, cam.eye), "--target", *map(str, cam.target)]
        argv += ["--range", "1.0", "3.5", "--samples-per-cell", "2"]
        assert main(argv) == 0
        np.testing.assert_array_equal(read_exr(cli / f"step{i:04d}_npz.exr"), a)
    assert not np.array_equal(images[0], images[2])  # the orbit and the data moved


def test_integration_option_reaches_every_step(tmp_path):
    # render-series --integration preintegrated writes the render command's image of the
    # same step, camera and option, which is not the Riemann-sum image.
    steps = series(tmp_path, 1)
    common = ["--size", *map(str, SIZE), "--range", "1.0", "3.5", "--samples-per-cell", "2"]
    common += ["--eye", "3", "-4", "2.5", "--target", "0.5", "0.5", "0.5"]
    images = {}
    for integration in ("samples", "preintegrated"):
        out = tmp_path / f"series_{integration}"
        argv = ["render-series", steps[0], "--out", str(out), "--workers", "0"]
        assert main([*argv, *common, "--integration", integration]) == 0
        images[integration] = read_exr(out / "step0000_npz.exr")
    cli = tmp_path / "cli"
    argv = ["render", steps[0], "--out", str(cli), *common, "--integration", "preintegrated"]
    assert main(argv) == 0
    np.testing.assert_array_equal(read_exr(cli / "step0000_npz.exr"), images["preintegrated"])
    assert np.abs(images["preintegrated"] - images["samples"]).max() > 1e-5


def test_dtype_option_reaches_every_step(tmp_path):
    # The field varies by 1e-6 around 2, below float32's resolution there (2.4e-7 per
    # step) at the scale of the range: render-series --dtype float32 must show the
    # float32-rounded values (the render command's image of a copy of the step whose
    # values numpy rounded), visibly not the float64 ones.
    boxes, ratios = case_boxes("touching")
    h = build(boxes, ratios, field=lambda x, y, z: 2.0 + 1e-6 * smooth_field(x, y, z))
    step = tmp_path / "step0000.npz"
    amrstitch.save_npz(h, step)
    rounded = tmp_path / "rounded" / "step0000.npz"
    rounded.parent.mkdir()
    items = [
        (lev, tuple(lo), tuple(hi), h.data(lev, b).astype(np.float32).astype(np.float64))
        for lev in range(h.num_levels)
        for b, (lo, hi) in enumerate(h.boxes(lev))
    ]
    amrstitch.save_npz(amrstitch.Hierarchy.from_arrays(h.origin, h.dx(0), h.ratios, items,
                                                       domain=h.domain(0)), rounded)  # fmt: skip
    common = ["--size", *map(str, SIZE), "--range", "1.999999", "2.000001"]
    common += ["--eye", "3", "-4", "2.5", "--target", "0.5", "0.5", "0.5"]
    images = {}
    for dtype in ("float64", "float32"):
        out = tmp_path / f"series_{dtype}"
        argv = ["render-series", str(step), "--out", str(out), "--workers", "0"]
        assert main([*argv, *common, "--dtype", dtype]) == 0
        images[dtype] = read_exr(out / "step0000_npz.exr")
    cli = tmp_path / "cli"
    assert main(["render", str(rounded), "--out", str(cli), *common]) == 0
    np.testing.assert_array_equal(read_exr(cli / "step0000_npz.exr"), images["float32"])
    assert main(["render", str(step), "--out", str(cli), *common, "--dtype", "float32"]) == 0
    np.testing.assert_array_equal(read_exr(cli / "step0000_npz.exr"), images["float32"])
    assert np.abs(images["float32"] - images["float64"]).max() > 1e-2


def test_camera_json_list_keyframes_and_errors(tmp_path, client):
    steps = series(tmp_path, 2)
    eyes = [[4.0, -3.0, 2.5], [-3.0, -4.0, 2.0]]
    path = tmp_path / "cams.json"
    path.write_text(json.dumps([{"eye": e, "target": [0.8, 0.8, 0.8], "fov": 35} for e in eyes]))
    settings = RenderSettings(size=SIZE, range=(1.0, 3.5), samples_per_cell=1)
    res = render_series(steps, tmp_path / "o", load_camera_path(path), settings,
                        client=client, on_step=None)  # fmt: skip
    for r, eye in zip(res, eyes, strict=True):
        cam = CameraPath(cameras=(CameraSpec(eye=tuple(eye), target=(0.8,) * 3, fov=35),))
        ref = render_series(
            [r["step"]], tmp_path / f"ref{r['index']}", cam, settings, workers=0, on_step=None
        )
        np.testing.assert_array_equal(read_exr(r["files"][0]), read_exr(ref[0]["files"][0]))
    # Keyframes interpolate eye, target, up and fov linearly and clamp outside.
    path.write_text(json.dumps({"keyframes": [
        {"step": 2, "eye": [0, -4, 0], "target": [0, 0, 0], "fov": 30},
        {"step": 6, "eye": [4, 0, 0], "target": [0, 0, 2], "fov": 50},
    ]}))  # fmt: skip
    keys = load_camera_path(path)
    dom = Domain((0.0,) * 3, (1.0,) * 3, (0.0, 1.0))
    assert keys.at(0, 10, dom, SIZE).eye == (0.0, -4.0, 0.0)
    mid = keys.at(3, 10, dom, SIZE)
    assert mid.eye == (1.0, -3.0, 0.0) and mid.target == (0.0, 0.0, 0.5) and mid.fov == 35.0
    assert keys.at(9, 10, dom, SIZE).eye == (4.0, 0.0, 0.0)
    path.write_text(json.dumps({"eye": [1, 2], "target": [0, 0, 0]}))
    with pytest.raises(ValueError, match="eye must be 3 finite numbers"):
        load_camera_path(path)
    path.write_text(json.dumps({"eyes": [1, 2, 3]}))
    with pytest.raises(ValueError, match="unknown keys"):
        load_camera_path(path)
    two = CameraPath(cameras=(CameraSpec(), CameraSpec()))
    with pytest.raises(ValueError, match="2 cameras for 3 steps"):
        two.at(0, 3, dom, SIZE)


def test_lost_worker_step_is_rerun(tmp_path, client):
    """A worker is restarted while it renders a step; the step finishes elsewhere and the
    frame equals the serial one."""
    steps = series(tmp_path, 4)  # several chances to find a worker mid-step
    settings = RenderSettings(size=(200, 150), range=(1.0, 3.5), samples_per_cell=16)
    killed = []

    def kill_a_busy_worker():
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not killed:
            busy = [w for w, keys in client.processing().items()
                    if any(str(k).startswith("render-") for k in keys)]  # fmt: skip
            if busy:
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                psutil.Process(pid).kill()  # the worker dies mid-task; its nanny restarts it
                killed.append(pid)
            time.sleep(0.01)

    killer = threading.Thread(target=kill_a_busy_worker)
    killer.start()
    res = render_series(steps, tmp_path / "d", None, settings, client=client, on_step=None)
    killer.join()
    assert killed, "no worker was busy long enough to be killed"
    assert all(r["pid"] != killed[0] for r in res)  # finished by a live worker
    ref = render_series(steps, tmp_path / "s", None, settings, workers=0, on_step=None)
    for r, s in zip(res, ref, strict=True):
        np.testing.assert_array_equal(read_exr(r["files"][0]), read_exr(s["files"][0]))
    client.wait_for_workers(2, timeout=30)


def test_unreachable_scheduler_is_a_clear_error_in_time(tmp_path, capsys):
    t0 = time.monotonic()
    with pytest.raises(SchedulerUnreachable, match="cannot reach the Dask scheduler at"):
        render_series(series(tmp_path, 1), tmp_path / "o", scheduler="tcp://127.0.0.1:9",
                      timeout=2)  # fmt: skip
    assert time.monotonic() - t0 < 20
    argv = ["render-series", str(tmp_path / "*.npz"), "--out", str(tmp_path / "o")]
    assert main([*argv, "--scheduler", "tcp://127.0.0.1:9", "--timeout", "1"]) == 4
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def _children() -> set[int]:
    """Child processes, without multiprocessing's resource tracker: it starts with the
    first worker pool of the interpreter and lives as long as the interpreter does, so a
    test run alone (not after another that started it) would count it as left over."""
    out = set()
    for p in psutil.Process().children(recursive=True):
        try:
            if "multiprocessing.resource_tracker" not in " ".join(p.cmdline()):
                out.add(p.pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _wait_for_children(want: set[int], seconds: float = 30.0) -> set[int]:
    """The child processes once they are `want` again, or after `seconds`."""
    deadline = time.monotonic() + seconds
    while _children() != want and time.monotonic() < deadline:
        time.sleep(0.1)
    return _children()


def test_cli_glob_on_shared_series_local_cluster_closed_after(tmp_path, capsys):
    before = _children()
    out = tmp_path / "frames"
    argv = ["render-series", str(CLAW / "fort.q*"), "--out", str(out), "--workers", "2"]
    argv += ["--size", *map(str, SIZE), "--samples-per-cell", "1", "--mapping", "linear"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "LocalCluster of 2 worker processes" in err
    assert "[1/2]" in err and "[2/2]" in err  # the progress counter
    for name in ("fort_q0000", "fort_q0003"):
        img = read_exr(out / f"{name}.exr")
        assert img.shape == (SIZE[1], SIZE[0], 4) and img[..., 3].max() > 0
        assert (out / f"{name}.png").is_file()
    assert not list(out.glob("*partial*"))  # written under a temporary name, then renamed
    assert _wait_for_children(before) == before  # no worker outlives the command


def test_failed_step_reported_others_written_cluster_closed(tmp_path):
    before = _children()
    steps = series(tmp_path, 2)
    settings = RenderSettings(size=(16, 12), samples_per_cell=1)
    bad = tmp_path / "step0005.npz"
    bad.write_bytes(b"PK\x03\x04 this is not a zip archive")
    with pytest.raises(SeriesError) as err:
        render_series([*steps, str(bad)], tmp_path / "bad", None, settings, workers=2,
                      retries=0, on_step=None)  # fmt: skip
    assert list(err.value.failures) == [str(bad)] and "step0005.npz" in str(err.value)
    assert (tmp_path / "bad" / "step0001_npz.exr").is_file()  # the good steps are written
    assert _wait_for_children(before) == before


def test_core_and_cli_work_without_dask(tmp_path):
    """With `distributed` unimportable, amrstitch and `render` work and `render-series`
    says how to install the extra."""
    code = (
        "import sys; sys.modules['distributed'] = None\n"
        "import amrstitch, amrstitch.distributed\n"
        "from amrstitch.cli import main\n"
        f"assert main(['render', {series(tmp_path, 1)[0]!r}, '--out', {str(tmp_path)!r},"
        " '--size', '8', '8']) == 0\n"
        f"sys.exit(main(['render-series', {str(tmp_path / '*.npz')!r}, '--out', "
        f"{str(tmp_path / 's')!r}, '--workers', '2']))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=os.environ.copy(), timeout=120)  # fmt: skip
    assert run.returncode == 1, run.stderr
    assert "pip install 'amrstitch[dask]'" in run.stderr


def test_bricked_series_equals_unbricked(tmp_path, client):
    """--bricks: each step split into bricks over the workers (plotfiles, so each worker
    reads only its boxes), frames within 1e-6 of the whole-step frames."""
    steps = [
        str(amrstitch.write_plotfile(amrstitch.load(p), tmp_path / f"plt{i:05d}"))
        for i, p in enumerate(series(tmp_path, 2))
    ]
    settings = RenderSettings(size=SIZE, range=(1.0, 3.5), samples_per_cell=2)
    cams = CameraPath(orbit_deg=40.0)
    whole = render_series(steps, tmp_path / "w", cams, settings, client=client, on_step=None)
    split = render_series(steps, tmp_path / "b", cams, settings, client=client, bricks=3,
                          on_step=None)  # fmt: skip
    here = render_series(steps, tmp_path / "h", cams, settings, workers=0, bricks=2,
                         on_step=None)  # fmt: skip
    for w, b, h in zip(whole, split, here, strict=True):
        ref = read_exr(w["files"][0])
        assert ref[..., 3].max() > 0.05
        assert len(b["bricks"]) == 3 and b["name"] == w["name"]
        np.testing.assert_allclose(read_exr(b["files"][0]), ref, rtol=0, atol=1e-6)
        np.testing.assert_allclose(read_exr(h["files"][0]), ref, rtol=0, atol=1e-6)


def test_steps_from_globs_folders_and_series(tmp_path):
    steps = series(tmp_path, 3)
    (tmp_path / "notes.txt").write_text("not a step")
    assert expand_steps([str(tmp_path / "step*")]) == steps
    assert expand_steps([str(tmp_path)]) == steps  # a folder: the series in it
    assert expand_steps([steps[1]], whole_series=True) == steps
    assert expand_steps([steps[2], steps[0], steps[2]]) == [steps[2], steps[0]]  # order kept
    claw = expand_steps([str(CLAW / "fort.*")])  # fort.t and fort.q of a frame: one step
    assert [Path(p).name for p in claw] == ["fort.q0000", "fort.q0003"]
    with pytest.raises(FileNotFoundError, match="matches no AMR step"):
        expand_steps([str(tmp_path / "*.txt")])
    with pytest.raises(ValueError, match="unknown format"):
        expand_steps([str(tmp_path / "notes.txt")])
    with pytest.raises(FileNotFoundError, match="no such file"):
        expand_steps([str(tmp_path / "missing.npz")])


def test_defaults_equal_render_command_defaults(tmp_path, client):
    """No camera, range or field given: the series takes the render command's defaults
    from its first step, so that step's frame is the command's final image."""
    steps = series(tmp_path, 2)
    settings = RenderSettings(size=SIZE, samples_per_cell=2)
    res = render_series(steps, tmp_path / "d", None, settings, client=client, on_step=None)
    argv = ["render", steps[0], "--out", str(tmp_path / "cli"), "--size", *map(str, SIZE)]
    assert main([*argv, "--samples-per-cell", "2"]) == 0
    want = read_exr(tmp_path / "cli" / "step0000_npz.exr")
    assert want[..., 3].max() > 0.05
    np.testing.assert_array_equal(read_exr(res[0]["files"][0]), want)
    png = tmp_path / "cli" / "step0000_npz.png"
    np.testing.assert_array_equal(read_exr(res[0]["files"][1]), read_exr(png))  # backdrop


def test_scheduler_address_connects_and_leaves_the_cluster_running(tmp_path, client, capsys):
    steps = series(tmp_path, 2)
    address = client.scheduler.address
    argv = ["render-series", *steps, "--out", str(tmp_path / "o"), "--scheduler", address]
    assert main([*argv, "--size", "16", "12", "--samples-per-cell", "1"]) == 0
    err = capsys.readouterr().err
    assert f"scheduler {address}" in err and "[2/2]" in err
    assert (tmp_path / "o" / "step0001_npz.exr").is_file()
    assert len(client.scheduler_info()["workers"]) == 2  # someone else's cluster: kept


MAKE_BLEND = """
import sys
import bpy
bpy.ops.wm.read_homefile(use_empty=True)
scene = bpy.context.scene
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
scene.camera = cam
scene.frame_start, scene.frame_end = 1, 2
cam.rotation_euler = (1.1, 0.0, 0.6)
for frame, loc in ((1, (4.0, -3.0, 2.5)), (2, (-3.0, -4.0, 2.0))):
    cam.location = loc
    cam.keyframe_insert("location", frame=frame)
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
"""

READ_BLEND = """
import json, sys
import numpy as np
from amrstitch.distributed import RenderSettings, load_camera_path, render_series
path = load_camera_path(sys.argv[1], (40, 30))
eyes = [np.linalg.inv(np.array(c.world_to_camera))[:3, 3].tolist() for c in path.cameras]
settings = RenderSettings(size=(40, 30), range=(1.0, 3.5), samples_per_cell=1)
res = render_series(sys.argv[2:], sys.argv[1] + "_out", path, settings, workers=0, on_step=None)
print(json.dumps({"eyes": eyes, "files": [r["files"][0] for r in res]}))
"""


def test_camera_path_from_a_blend(tmp_path):
    """The scene camera of a .blend, one per frame of its frame range (bpy on the client,
    in a subprocess here so the test process keeps no Blender state)."""
    blend = tmp_path / "cams.blend"
    env = {k: v for k, v in os.environ.items() if not k.startswith("BLENDER_")}
    subprocess.run([sys.executable, "-c", MAKE_BLEND, str(blend)], check=True, env=env,
                   capture_output=True, timeout=120)  # fmt: skip
    steps = series(tmp_path, 2)
    out = subprocess.run([sys.executable, "-c", READ_BLEND, str(blend), *steps], env=env,
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    np.testing.assert_allclose(r["eyes"], [[4.0, -3.0, 2.5], [-3.0, -4.0, 2.0]], atol=1e-5)
    a, b = (read_exr(f) for f in r["files"])
    assert a[..., 3].max() > 0.05 and not np.array_equal(a, b)
    three = CameraPath(cameras=(CameraSpec(), CameraSpec(), CameraSpec()))
    with pytest.raises(ValueError, match="frame range"):
        three.at(0, 2, Domain((0.0,) * 3, (1.0,) * 3, (0.0, 1.0)), SIZE)


def test_level_choice_over_a_series_and_refused_for_bricks(tmp_path):
    """min_cell_pixels reaches every step's render; bricks refuse it (each brick would
    choose its levels from its own boxes)."""
    steps = series(tmp_path, 2)
    base = dict(size=SIZE, range=(1.0, 3.5), samples_per_cell=2)
    cams = CameraPath(orbit_deg=40.0)

    def frames(name: str, **kw) -> list[np.ndarray]:
        res = render_series(steps, tmp_path / name, cams, RenderSettings(**base, **kw),
                            workers=0, on_step=None)  # fmt: skip
        return [read_exr(r["files"][0]) for r in res]

    coarse = frames("lod", min_cell_pixels=1e9)  # no level but 0 has cells that large
    level0 = frames("l0", max_level=0)
    full = frames("all")
    for c, z, f in zip(coarse, level0, full, strict=True):
        np.testing.assert_allclose(c, z, rtol=0, atol=1e-6)
        assert np.abs(c - f).max() > 1e-4  # level 1 was left out (a smooth field: 8e-4)
    settings = RenderSettings(**base, min_cell_pixels=1.0)
    with pytest.raises(ValueError, match="min_cell_pixels needs whole steps"):
        render_series(steps, tmp_path / "b", cams, settings, workers=0, bricks=2, on_step=None)
    args = ["render-series", *steps, "--out", str(tmp_path / "cli"), "--workers", "0",
            "--size", "8", "8", "--min-cell-pixels", "1", "--bricks", "2"]  # fmt: skip
    assert main(args) == 1
