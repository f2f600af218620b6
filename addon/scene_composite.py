"""The volume with the scene's other objects: exact depth compositing.

Blender renders the scene's own objects twice in a temporary copy of the scene (the
user's scene and .blend are not touched): once in the chosen engine for their colour,
once in Cycles with every material replaced by the camera-space depth as emission (one
sample at the pixel centre, no bounces) for their distance. The AMR renderer then ends
every ray at that distance (``amrstitch.render(depth=...)``, which cuts the cell the
surface lies in) and the volume is composited over the scene with the premultiplied
over operator: the volume in front of a surface is kept, the volume behind is hidden.

The temporary renders exclude the dataset's collections (its wireframe boxes and any
exported Volume object), so only the other objects give colour and depth.
"""

import os
import tempfile
from contextlib import contextmanager

import bpy
import numpy as np
from mathutils import Matrix

from . import camera

COMPOSITE_ENGINES = (
    ("CYCLES", "Cycles", "Render the scene's objects with Cycles"),
    ("EEVEE", "EEVEE", "Render the scene's objects with EEVEE (needs a GPU context)"),
)


def _eevee_id() -> str:
    items = bpy.types.RenderSettings.bl_rna.properties["engine"].enum_items.keys()
    return "BLENDER_EEVEE_NEXT" if "BLENDER_EEVEE_NEXT" in items else "BLENDER_EEVEE"


def _exclude_datasets(view_layer: bpy.types.ViewLayer) -> None:
    def walk(layer_coll: bpy.types.LayerCollection) -> None:
        for child in layer_coll.children:
            if child.collection.amr.is_dataset:
                child.exclude = True
            else:
                walk(child)

    walk(view_layer.layer_collection)


@contextmanager
def temporary_scene(scene: bpy.types.Scene):  # noqa: ANN201
    """A linked copy of `scene` without the AMR datasets, removed afterwards."""
    tmp = scene.copy()
    world = bpy.data.worlds.new("AMR composite world")
    try:
        for layer in tmp.view_layers:
            _exclude_datasets(layer)
        yield tmp, world
    finally:
        bpy.data.scenes.remove(tmp)
        bpy.data.worlds.remove(world)


def _set_exr(settings: bpy.types.ImageFormatSettings) -> None:
    if hasattr(settings, "media_type"):  # Blender 5.0+
        settings.media_type = "IMAGE"
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGBA"


def _render_exr(scene: bpy.types.Scene, path: str) -> np.ndarray:
    """Render `scene` (a temporary one) into an EXR and read it back, row 0 on top."""
    scene.render.filepath = path
    scene.render.use_file_extension = False
    _set_exr(scene.render.image_settings)
    scene.render.use_compositing = False
    scene.render.use_sequencer = False
    with bpy.context.temp_override(scene=scene):
        bpy.ops.render.render(write_still=True, scene=scene.name)
    img = bpy.data.images.load(path, check_existing=False)
    try:
        img.colorspace_settings.is_data = True  # the file's numbers as they are
        w, h = img.size
        pixels = np.empty(w * h * 4, np.float32)
        img.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(img)
    return pixels.reshape(h, w, 4)[::-1].copy()


def _depth_material() -> bpy.types.Material:
    mat = bpy.data.materials.new("AMR composite depth")
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    cam = nodes.new("ShaderNodeCameraData")
    emit = nodes.new("ShaderNodeEmission")
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new(cam.outputs["View Z Depth"], emit.inputs["Color"])
    links.new(emit.outputs[0], out.inputs["Surface"])
    return mat


def scene_colour(scene: bpy.types.Scene, engine: str, folder: str) -> np.ndarray:
    """The other objects in `engine`, premultiplied RGBA (H, W, 4), scene-linear."""
    with temporary_scene(scene) as (tmp, _world):
        if scene.world is not None:
            tmp.world = scene.world
        tmp.render.engine = "CYCLES" if engine == "CYCLES" else _eevee_id()
        return _render_exr(tmp, os.path.join(folder, "scene_colour.exr"))


def scene_depth(scene: bpy.types.Scene, folder: str) -> np.ndarray:
    """Camera-space depth (world units along the view axis) of the nearest surface at
    every pixel centre, inf where no surface is hit."""
    mat = _depth_material()
    try:
        with temporary_scene(scene) as (tmp, world):
            tmp.world = world  # black, and transparent film below
            tmp.render.engine = "CYCLES"
            tmp.render.film_transparent = True
            tmp.cycles.samples = 1
            tmp.cycles.use_denoising = False
            tmp.cycles.max_bounces = 0
            tmp.cycles.pixel_filter_type = "BOX"
            tmp.cycles.filter_width = 0.01  # one sample at the pixel centre
            tmp.cycles.use_adaptive_sampling = False
            tmp.view_settings.view_transform = "Standard"
            for layer in tmp.view_layers:
                layer.material_override = mat
            rgba = _render_exr(tmp, os.path.join(folder, "scene_depth.exr"))
    finally:
        bpy.data.materials.remove(mat)
    z = rgba[..., 0].astype(np.float64)
    return np.where(rgba[..., 3] > 0.5, z, np.inf)


def ray_depth(
    scene: bpy.types.Scene,
    data_to_world: Matrix | None,
    z_depth: np.ndarray,
    data_camera: object,
) -> np.ndarray:
    """Blender's camera-space depth turned into t along the renderer's rays (data frame).

    The surface point is rebuilt in the world from the world camera's pixel ray, moved
    into the data frame and measured along the data camera's ray, which also handles a
    scaled dataset and orthographic cameras.
    """
    import amrstitch

    view, projection, width, height = camera.camera_matrices(scene, None)
    world_cam = amrstitch.Camera.from_matrices(view, projection, width, height)
    o_w, d_w = world_cam.rays()
    forward = -np.linalg.inv(view)[:3, 2]
    forward /= np.linalg.norm(forward)
    hit = np.isfinite(z_depth)
    t_world = np.where(hit, z_depth, 0.0) / np.einsum("hwk,k->hw", d_w, forward)
    p_world = o_w + t_world[..., None] * d_w
    to_data = np.linalg.inv(np.array(data_to_world, dtype=np.float64)) if data_to_world else None
    p_data = p_world if to_data is None else p_world @ to_data[:3, :3].T + to_data[:3, 3]
    o_d, d_d = data_camera.rays()
    t = np.einsum("hwk,hwk->hw", p_data - o_d, d_d)
    return np.where(hit, np.maximum(t, 0.0), np.inf)


def over(front: np.ndarray, back: np.ndarray) -> np.ndarray:
    """Premultiplied `front` over `back`."""
    return front + (1.0 - front[..., 3:4]) * back


def composite_folder() -> str:
    return tempfile.mkdtemp(prefix="amr-composite-", dir=bpy.app.tempdir or None)


def render_over_scene(
    scene: bpy.types.Scene, engine: str, control: object | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(composite, volume, scene colour), each (H, W, 4) premultiplied, row 0 on top.

    The volume is rendered progressively like any AMR render, each ray ended at the
    scene's surfaces; the last (complete) pass is composited over the scene colour.
    """
    import shutil

    import amrstitch

    from . import render_job

    snap = render_job.snapshot(scene)
    coll = render_job.active_dataset(scene)
    root = coll.amr.root
    folder = composite_folder()
    try:
        colour = scene_colour(scene, engine, folder)
        z = scene_depth(scene, folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
    depth = ray_depth(scene, root.matrix_world if root else None, z, cam)
    volume = None
    for rendered in render_job.passes(snap, control, depth=depth):
        volume = rendered.image
    if volume is None:
        raise RuntimeError("AMR render was cancelled")
    return over(volume, colour), volume, colour
