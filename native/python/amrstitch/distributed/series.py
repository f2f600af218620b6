"""Render every step of a series, one Dask task per step.

Each task loads its step on the worker, builds the mesh, renders the complete image and
writes `<frame>.exr` and `<frame>.png` into the output folder under a temporary name in
that folder, renamed when complete (cli.write_pass), so a frame is there whole or not at
all. The client sends file names and settings and gets back a few numbers per step; no
step's data ever reaches it. A task whose worker dies is rerun elsewhere by the
scheduler; one that raises is retried `retries` times.
"""

from __future__ import annotations

import math
import os
import socket
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

from .cluster import dask_client, require_distributed
from .settings import (
    CameraPath,
    Domain,
    RenderSettings,
    domain_of,
    level_weights,
    refuse_level_choice,
)
from .settings import transfer_function as make_transfer_function
from .steps import expand_steps, frame_name


class SeriesError(RuntimeError):
    """Some steps failed; `failures` maps each failed step to its error text."""

    def __init__(self, failures: dict[str, str], done: int) -> None:
        self.failures = failures
        lines = [f"  {step}: {err}" for step, err in failures.items()]
        super().__init__(
            f"{len(failures)} of {len(failures) + done} steps failed:\n" + "\n".join(lines)
        )


def describe_step(path: str, settings: RenderSettings) -> Domain:
    """World bounds, field and default value range and scale of one step, chosen as
    `python -m amrstitch render` chooses them (runs on a worker)."""
    from ..cli import load_default_field

    h = load_default_field(path, settings.field, settings.max_level, settings.dtype)
    auto = settings.range is None or not (settings.log or settings.linear)
    return domain_of(h, auto=auto)


def render_step(
    path: str,
    out_dir: str,
    index: int,
    count: int,
    cameras: CameraPath,
    settings: RenderSettings,
    domain: Domain,
    skip_existing: bool = False,
) -> dict:
    """Load, build, render and write one step; returns its timings and file names.

    `domain` is the series' reference (its first step): framing and the default transfer
    function range come from it, so every frame of the series shares them.
    """
    from .. import Mesh, load, render_image
    from ..cli import write_pass

    name = frame_name(path)
    stem = os.path.join(out_dir, name)
    info = {"index": index, "step": path, "name": name, "files": [f"{stem}.exr", f"{stem}.png"]}
    info.update(host=socket.gethostname(), pid=os.getpid())
    if skip_existing and all(os.path.exists(f) for f in info["files"]):
        return {**info, "skipped": True}
    t0 = time.perf_counter()
    # The series' field.
    h = load(path, field=domain.field, max_level=settings.max_level, dtype=settings.dtype)
    t1 = time.perf_counter()
    mesh = Mesh(h)
    t2 = time.perf_counter()
    camera = cameras.at(index, count, domain, settings.size).build(settings.size, domain)
    n = h.num_levels
    rendered = render_image(
        mesh,
        camera,
        make_transfer_function(settings, domain),
        level_opacity=level_weights(settings.opacity, n),
        level_saturation=level_weights(settings.saturation, n),
        samples_per_cell=settings.samples_per_cell,
        mapping=settings.mapping,
        integration=settings.integration,
        min_cell_pixels=settings.min_cell_pixels,
        threads=settings.threads,
    )
    t3 = time.perf_counter()
    os.makedirs(out_dir, exist_ok=True)
    files = write_pass(rendered.image, stem, settings.background)
    t4 = time.perf_counter()
    return {
        **info,
        "files": files,
        "skipped": False,
        "cells": int(h.num_cells),
        "load_s": t1 - t0,
        "mesh_s": t2 - t1,
        "render_s": t3 - t2,
        "write_s": t4 - t3,
    }


def print_progress(result: dict, done: int, total: int) -> None:
    """Default progress report: one line per finished step, on stderr."""
    if result.get("skipped"):
        what = "already there, skipped"
    else:
        what = (
            f"load {result['load_s']:.2f} s, mesh {result['mesh_s']:.2f} s, "
            f"render {result['render_s']:.2f} s on {result['host']}:{result['pid']}"
        )
    print(f"amrstitch: [{done}/{total}] {result['name']}: {what}", file=sys.stderr, flush=True)


def render_series(
    inputs: Iterable[str | os.PathLike] | str,
    out_dir: str | os.PathLike,
    cameras: CameraPath | None = None,
    settings: RenderSettings | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client: object | None = None,
    retries: int = 2,
    timeout: float = 10.0,
    skip_existing: bool = False,
    bricks: int = 1,
    whole_series: bool = False,
    on_step: Callable[[dict, int, int], None] | None = print_progress,
) -> list[dict]:
    """Render every step of a series; returns one result dict per step, in step order.

    inputs: step paths, globs, folders holding a series (steps.expand_steps; with
    whole_series each step stands for its whole series). out_dir: where
    `<frame>.exr/.png` go (frame = the step's name, as `python -m amrstitch render`
    names its final image). cameras: one camera, a list, keyframes or an orbit
    (default: framed on the first step). settings: field, transfer function, quality.
    Where it runs: `client` (an existing distributed.Client), else `scheduler` (an
    address), else a LocalCluster of `workers` processes started and closed here;
    workers=0 renders serially in this process without Dask (the reference the
    distributed frames equal bit for bit). bricks > 1 splits every step into that many
    bricks over the workers (bricks.py; for frames too large for one worker), the
    composite written by a worker. Failed steps raise SeriesError at the end, after
    every other frame is written.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    steps = expand_steps(inputs, whole_series)
    cameras = cameras or CameraPath()
    settings = settings or RenderSettings()
    out = os.fspath(out_dir)
    os.makedirs(out, exist_ok=True)
    if bricks < 1:
        raise ValueError(f"bricks {bricks} must be >= 1")
    if bricks > 1:
        refuse_level_choice(settings)
    job = _Job(steps, out, cameras, settings, retries, skip_existing, on_step, bricks)
    run = _bricked if bricks > 1 else _distributed
    if workers == 0 and client is None and scheduler is None:
        return _serial(job)
    if client is not None:
        return run(client, job)
    if scheduler is None and settings.threads == 0:
        # Share this machine's cores between the local workers' native thread pools.
        n = workers if workers else max(1, (os.cpu_count() or 2) // 2)
        job = replace(job, settings=_with_threads(settings, max(1, (os.cpu_count() or 1) // n)))
    with dask_client(scheduler, workers, timeout=timeout) as c:
        return run(c, job)


@dataclass(frozen=True)
class _Job:
    """One series run's steps and options, as every way of running it takes them."""

    steps: Sequence[str]
    out: str
    cameras: CameraPath
    settings: RenderSettings
    retries: int
    skip_existing: bool
    on_step: Callable[[dict, int, int], None] | None
    bricks: int

    def finished(self, results: dict[str, dict], step: str, result: dict) -> None:
        results[step] = result
        if self.on_step:
            self.on_step(result, len(results), len(self.steps))

    def in_order(self, results: dict[str, dict], failures: dict[str, str]) -> list[dict]:
        """The results in step order, or SeriesError naming the failed steps."""
        if failures:
            raise SeriesError(failures, len(results))
        return [results[s] for s in self.steps]


def _with_threads(settings: RenderSettings, threads: int) -> RenderSettings:
    return RenderSettings(**{**settings.to_dict(), "threads": threads})


def _serial(job: _Job) -> list[dict]:
    steps, settings = job.steps, job.settings
    domain = describe_step(steps[0], settings)
    results, failures = {}, {}
    for i, step in enumerate(steps):
        try:
            if job.bricks > 1:
                from .bricks import plan, render_bricked_here

                p = replace(plan(step, job.bricks, field=domain.field,
                                 max_level=settings.max_level), domain=domain)  # fmt: skip
                cam = job.cameras.at(i, len(steps), domain, settings.size)
                image = render_bricked_here(p, cam, settings)
                r = write_bricked(image, [], step, job.out, i, settings.background)
            else:
                r = render_step(step, job.out, i, len(steps), job.cameras, settings, domain,
                                job.skip_existing)  # fmt: skip
        except Exception as e:  # noqa: BLE001 - reported per step, like the Dask path
            failures[step] = f"{type(e).__name__}: {e}"
            continue
        job.finished(results, step, r)
    return job.in_order(results, failures)


def _collect(
    job: _Job, pending: dict, results: dict[str, dict], cancel: Callable[[], None]
) -> list[dict]:
    """Wait for `pending` (future -> step) as they finish, each reported on completion;
    on Ctrl-C or a lost client `cancel` stops what is not done yet."""
    dd = require_distributed()
    failures = {}
    try:
        for f in dd.as_completed(list(pending)):
            step = pending[f]
            if f.status == "error":
                exc = f.exception()
                failures[step] = f"{type(exc).__name__}: {exc}"
                continue
            job.finished(results, step, f.result())
    except BaseException:
        cancel()
        raise
    return job.in_order(results, failures)


def _distributed(client: object, job: _Job) -> list[dict]:
    steps = job.steps
    run = uuid.uuid4().hex[:8]
    domain = client.submit(describe_step, steps[0], job.settings, key=f"describe-{run}")
    futures = {}
    for i, step in enumerate(steps):
        f = client.submit(
            render_step,
            step,
            job.out,
            i,
            len(steps),
            job.cameras,
            job.settings,
            domain,  # resolved on the worker: the client never waits for it
            job.skip_existing,
            retries=job.retries,
            key=f"render-{frame_name(step)}-{run}",
        )
        futures[f] = step
    return _collect(job, futures, {}, lambda: client.cancel([f for f in futures if not f.done()]))


def write_bricked(
    image: object,
    stats: list[dict],
    step: str,
    out_dir: str,
    index: int,
    background: Sequence[float] | None = None,
) -> dict:
    """Write a composited frame (runs on a worker) and sum up its bricks' work."""
    from ..cli import write_pass

    name = frame_name(step)
    os.makedirs(out_dir, exist_ok=True)
    files = write_pass(image, os.path.join(out_dir, name), background)
    total = {k: max((st[k] for st in stats), default=0.0) for k in ("load_s", "mesh_s", "render_s")}
    return {"index": index, "step": step, "name": name, "files": files, "skipped": False,
            "host": socket.gethostname(), "pid": os.getpid(), "bricks": stats, **total}  # fmt: skip


def _bricked(client: object, job: _Job) -> list[dict]:
    """Every step split into bricks; all steps' graphs are submitted at once."""
    from .bricks import plan, submit_frame

    steps, settings = job.steps, job.settings
    plans = client.gather(
        [client.submit(plan, s, job.bricks, field=settings.field,
                       max_level=settings.max_level, pure=False) for s in steps]
    )  # fmt: skip
    domain = plans[0].domain  # from the headers: no step is loaded whole for it
    if settings.range is None and not all(map(math.isfinite, domain.value_range)):
        domain = client.submit(describe_step, steps[0], settings, pure=False).result()
    frames, writes, results = [], {}, {}
    for i, (step, p) in enumerate(zip(steps, plans, strict=True)):
        stem = os.path.join(job.out, frame_name(step))
        if job.skip_existing and all(os.path.exists(stem + ext) for ext in (".exr", ".png")):
            results[step] = {"index": i, "step": step, "name": frame_name(step),
                             "files": [stem + ".exr", stem + ".png"], "skipped": True}  # fmt: skip
            continue
        cam = job.cameras.at(i, len(steps), domain, settings.size)
        frame = submit_frame(client, replace(p, domain=domain), cam, settings, job.retries)
        frames.append(frame)
        w = client.submit(write_bricked, frame.image, frame.stats, step, job.out, i,
                          settings.background, pure=False)  # fmt: skip
        writes[w] = step

    def cancel() -> None:
        client.cancel(list(writes))
        for frame in frames:
            frame.cancel(client)

    return _collect(job, writes, results, cancel)
