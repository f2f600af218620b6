"""One frame over many workers: bricks rendered apart, composited in view order.

Plan (client, from headers only): a k-d split of the level-0 domain into `count` bricks
balanced by cell count (kdtree.split). Per brick (worker): load the boxes meeting the
brick grown by `ghost` level-0 cells (brick_reader), build the stitch mesh of that part,
render with every camera ray clipped to the brick's world box into a premultiplied RGBA
image. Reduce (workers): the k-d tree composites its children with the over operator,
the nearer one in front (composite.reduce_tree). Only the final image reaches the client.

Why one level-0 cell of ghost layer makes the bricks exact: a mesh cell that meets a
brick has its corners on lattice points (cell centres) less than one level-0 cell from
the brick, and whether it exists, its shape and its corner values depend only on the
hierarchy cells holding those points and the finer cells inside them. Brick faces are
level-0 cell faces, so those cells, of every level, lie inside the brick grown by one
level-0 cell, where the cut hierarchy equals the whole one; the cells the cut changes
lie outside the brick and the clip discards them (tests/test_dask_bricks.py checks the
interpolant inside every brick bit for bit, and that no ghost layer fails). The clip
cuts each ray at the shared brick faces exactly so that neighbouring bricks' pieces of
a cell composite to the whole cell (render(clip=...), renderer.*).
"""

from __future__ import annotations

import inspect
import os
import resource
import sys
import time
import uuid
from dataclasses import dataclass

import numpy as np

from .brick_reader import crop_hierarchy, header_value_range, load_region, plotfile_layout
from .composite import over, reduce_tree
from .kdtree import Brick, Layout, Node, layout_of_hierarchy, split
from .settings import (
    CameraSpec,
    Domain,
    RenderSettings,
    level_weights,
    refuse_level_choice,
    transfer_function,
)

DEFAULT_GHOST = 1  # level-0 cells; see the module docstring


@dataclass(frozen=True)
class BrickPlan:
    """Everything the workers need besides the file: the split and the shared view."""

    source: object  # a path (any worker can read it) or, in-process only, a Hierarchy
    layout: Layout
    bricks: tuple[Brick, ...]
    tree: Node
    ghost: int
    domain: Domain
    field: str | int | None = None
    max_level: int | None = None

    def region(self, index: int) -> Brick:
        return self.bricks[index].grown(self.ghost, Brick(*self.layout.domain))

    def clip_box(self, index: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return self.layout.world(self.bricks[index])


def _domain_of_layout(
    layout: Layout, value_range: tuple[float, float] | None, field: str
) -> Domain:
    """Bounds, field and the data's min..max (linear): a frame planned from headers."""
    lo, hi = layout.world(Brick(*layout.domain))
    vr = value_range if value_range is not None else (float("nan"), float("nan"))
    return Domain(lo, hi, vr, len(layout.boxes), layout.num_cells, field)


def plan(
    source: str | os.PathLike | object,
    count: int,
    ghost: int = DEFAULT_GHOST,
    field: str | int | None = None,
    max_level: int | None = None,
) -> BrickPlan:
    """Split a frame into `count` bricks. A plotfile is planned from its headers (no data
    read); an in-memory Hierarchy from its boxes; other files are loaded here once."""
    from .._core import Hierarchy
    from ..io import detect_format, load
    from ..io._common import choose_field
    from ..io.plotfile import read_header

    if ghost < 1:
        raise ValueError(f"ghost {ghost} must be >= 1 level-0 cell")
    if isinstance(source, Hierarchy):
        h = source
    elif detect_format(source) == "plotfile":
        header = read_header(source, max_level)
        layout = plotfile_layout(header)
        comp = choose_field(str(header.path), header.fields, field)
        bricks, tree = split(layout, count)
        domain = _domain_of_layout(layout, header_value_range(header, comp), header.fields[comp])
        src = os.fspath(source)
        return BrickPlan(src, layout, tuple(bricks), tree, ghost, domain, field, max_level)
    else:
        h = load(source, field=field, max_level=max_level)
        source = os.fspath(source)
    layout = layout_of_hierarchy(h)
    bricks, tree = split(layout, count)
    domain = _domain_of_layout(layout, tuple(float(v) for v in h.value_range), h.field)
    return BrickPlan(source, layout, tuple(bricks), tree, ghost, domain, field, max_level)


def _has_clip() -> bool:
    from ..render import render

    return "clip" in inspect.signature(render).parameters


def _peak_rss_bytes() -> int:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak) * (1 if sys.platform == "darwin" else 1024)


def render_brick(
    plan_: BrickPlan, index: int, camera: CameraSpec, settings: RenderSettings
) -> dict:
    """Load, build and render one brick; {"image": (H, W, 4) float32, "stats": {...}}."""
    from .. import Mesh, render_image

    if not _has_clip():
        raise NotImplementedError(
            "this amrstitch build's render() has no clip argument; bricked rendering needs "
            "rays clipped to the brick (per-pixel ray ranges from the renderer)"
        )
    width, height = (int(v) for v in settings.size)
    t0, c0 = time.perf_counter(), time.process_time()
    region = plan_.region(index)
    if isinstance(plan_.source, (str, os.PathLike)):
        h = load_region(plan_.source, region, plan_.field, plan_.max_level, settings.dtype)
    else:
        h = crop_hierarchy(plan_.source, region)
    t1, c1 = time.perf_counter(), time.process_time()
    stats = {"index": index, "brick": plan_.bricks[index], "region": region, "pid": os.getpid()}
    if h is None:
        image = np.zeros((height, width, 4), dtype=np.float32)
        stats.update(cells=0, load_s=t1 - t0, mesh_s=0.0, render_s=0.0)
        return {"image": image, "stats": {**stats, "peak_rss": _peak_rss_bytes()}}
    mesh = Mesh(h)
    t2, c2 = time.perf_counter(), time.process_time()
    n = h.num_levels
    rendered = render_image(
        mesh,
        camera.build(settings.size, plan_.domain),
        transfer_function(settings, plan_.domain),
        level_opacity=level_weights(settings.opacity, n),
        level_saturation=level_weights(settings.saturation, n),
        samples_per_cell=settings.samples_per_cell,
        mapping=settings.mapping,
        integration=settings.integration,
        threads=settings.threads,
        clip=plan_.clip_box(index),
    )
    t3, c3 = time.perf_counter(), time.process_time()
    # CPU seconds beside wall seconds: on a shared machine they measure the work itself.
    stats.update(load_cpu_s=c1 - c0, mesh_cpu_s=c2 - c1, render_cpu_s=c3 - c2)
    stats.update(
        cells=int(h.num_cells),
        data_bytes=int(h.memory_bytes),
        mesh_bytes=int(mesh.memory_bytes),
        load_s=t1 - t0,
        mesh_s=t2 - t1,
        render_s=t3 - t2,
        peak_rss=_peak_rss_bytes(),
    )
    return {"image": np.asarray(rendered.image, dtype=np.float32), "stats": stats}


def _image(part: object) -> np.ndarray:
    return part["image"] if isinstance(part, dict) else part


def composite_parts(front: object, back: object) -> np.ndarray:
    """over() on brick results or already composited images (a reduction task)."""
    return over(_image(front), _image(back))


def _stats(part: dict) -> dict:
    return part["stats"]


def render_bricked(
    source: str | os.PathLike | object,
    camera: CameraSpec,
    settings: RenderSettings | None = None,
    bricks: int = 4,
    *,
    ghost: int = DEFAULT_GHOST,
    client: object | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    timeout: float = 10.0,
    retries: int = 1,
) -> tuple[np.ndarray, list[dict]]:
    """Render one frame split into `bricks` bricks; returns (image, per-brick stats).

    camera: a CameraSpec (eye/target None: framed on the domain). settings.range None
    takes the plotfile headers' min/max. Where it runs: `client`, else `scheduler`,
    else a LocalCluster of `workers` processes; workers=0 renders the bricks one after
    another in this process (same images: the tests' fast path). The image equals the
    single-process render(mesh, camera, tf) up to rounding (1e-6 per channel).
    """
    settings = settings or RenderSettings()
    refuse_level_choice(settings)
    if workers == 0 and client is None and scheduler is None:
        p = plan(source, bricks, ghost, settings.field, settings.max_level)
        return render_bricked_here(p, _framed(p, camera, settings), settings, with_stats=True)
    from .._core import Hierarchy

    if isinstance(source, Hierarchy):
        raise TypeError("a Hierarchy in memory cannot go to workers; give its file path")
    source = os.fspath(source)
    from .cluster import dask_client

    if client is not None:
        return _on_cluster(client, source, bricks, ghost, camera, settings, retries)
    if scheduler is None and settings.threads == 0:
        # Share this machine's cores between the local workers' native thread pools.
        n = workers if workers else max(1, (os.cpu_count() or 2) // 2)
        threads = max(1, (os.cpu_count() or 1) // n)
        settings = RenderSettings(**{**settings.to_dict(), "threads": threads})
    with dask_client(scheduler, workers, timeout=timeout) as c:
        return _on_cluster(c, source, bricks, ghost, camera, settings, retries)


def _framed(p: BrickPlan, camera: CameraSpec, settings: RenderSettings) -> CameraSpec:
    if settings.range is None and not np.all(np.isfinite(p.domain.value_range)):
        raise ValueError(f"{p.source}: no value range in the headers; give settings.range")
    return camera.framed(p.domain, settings.size)


def render_bricked_here(
    p: BrickPlan, cam: CameraSpec, settings: RenderSettings, with_stats: bool = False
) -> np.ndarray | tuple[np.ndarray, list[dict]]:
    """Every brick in this process, one after another, composited in view order."""
    parts = [render_brick(p, i, cam, settings) for i in range(len(p.bricks))]
    view = cam.build(settings.size, p.domain)
    image = _image(reduce_tree(p.tree, p.layout, view, lambda i: parts[i], composite_parts))
    return (image, [q["stats"] for q in parts]) if with_stats else image


@dataclass
class FrameFutures:
    """The futures of one bricked frame on a cluster."""

    image: object  # the composited (H, W, 4) image
    stats: list  # one stats dict per brick
    held: list  # every future of the frame, kept referenced until it is done

    def cancel(self, client: object) -> None:
        # All dependents are held, so Dask's cancel cascade stays consistent.
        client.cancel(self.held)


def submit_frame(
    client: object, p: BrickPlan, cam: CameraSpec, settings: RenderSettings, retries: int
) -> FrameFutures:
    """Submit the bricks of a frame and its compositing tree; nothing waits here."""
    view = cam.build(settings.size, p.domain)  # for the view order
    run = uuid.uuid4().hex[:8]
    leaves = [
        client.submit(render_brick, p, i, cam, settings, retries=retries, key=f"brick-{i}-{run}")
        for i in range(len(p.bricks))
    ]
    held = list(leaves)

    def combine(front: object, back: object) -> object:
        key = f"over-{len(held) - len(leaves)}-{run}"
        f = client.submit(composite_parts, front, back, retries=retries, key=key)
        held.append(f)
        return f

    top = reduce_tree(p.tree, p.layout, view, lambda i: leaves[i], combine)
    stats = [client.submit(_stats, f, key=f"stats-{i}-{run}") for i, f in enumerate(leaves)]
    image = client.submit(_image, top, key=f"image-{run}")
    return FrameFutures(image, stats, [*held, *stats, image])


def _on_cluster(
    client: object,
    source: str,
    bricks: int,
    ghost: int,
    camera: CameraSpec,
    settings: RenderSettings,
    retries: int,
) -> tuple[np.ndarray, list[dict]]:
    # Planned on a worker: a plotfile needs only its headers, other formats are loaded
    # there, never on the client.
    p = client.submit(plan, source, bricks, ghost, settings.field, settings.max_level,
                      pure=False).result()  # fmt: skip
    cam = _framed(p, camera, settings)
    frame = submit_frame(client, p, cam, settings, retries)
    try:
        return frame.image.result(), client.gather(frame.stats)
    except BaseException:
        frame.cancel(client)  # stop what still runs
        raise
