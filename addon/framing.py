"""Cameras that frame a dataset: on import, on demand (AMR > Frame Camera), in batch.

The fit itself (how far back a camera must stand so every corner of the domain lies
inside its frame with a margin) is amrstitch.defaults.fit_distance, shared with the
batch command line; here it gets the camera's own frustum from Blender (lens, sensor
fit, shift, render aspect) through calc_matrix_camera.
"""

import bpy
import numpy as np
from mathutils import Matrix, Vector

from amrstitch import defaults

from . import camera


def dataset_corners(coll: bpy.types.Collection) -> np.ndarray:
    """World-space corners (8, 3) of the dataset's level-0 boxes' bounding box."""
    level0 = coll.amr.levels[0].collection.objects[0]
    count = len(level0.data.vertices)
    co = np.empty(count * 3, dtype=np.float64)
    level0.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    lo, hi = co.min(axis=0), co.max(axis=0)
    m = np.array(level0.matrix_world, dtype=np.float64)
    local = defaults.box_corners(lo, hi)
    return local @ m[:3, :3].T + m[:3, 3]


def dataset_bounds(coll: bpy.types.Collection) -> tuple[Vector, float]:
    """World-space centre and bounding-sphere radius of the dataset's level-0 boxes."""
    corners = dataset_corners(coll)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return Vector((lo + hi) / 2), float(np.linalg.norm(hi - lo) / 2)


def _ensure_camera(scene: bpy.types.Scene) -> tuple[bpy.types.Object, bool]:
    cam = scene.camera
    if cam is not None and cam.type == "CAMERA":
        return cam, False
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam, True


def _frustum(scene: bpy.types.Scene, cam: bpy.types.Object) -> tuple:
    """(is_ortho, x (lo, hi), y (lo, hi)): the frame's edges as tangents (perspective)
    or in world units per unit of ortho_scale, from Blender's projection matrix."""
    width, height = camera.render_size(scene)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    p = np.array(
        cam.evaluated_get(depsgraph).calc_matrix_camera(
            depsgraph,
            x=width,
            y=height,
            scale_x=scene.render.pixel_aspect_x,
            scale_y=scene.render.pixel_aspect_y,
        )
    )
    ortho = cam.data.type == "ORTHO"
    # ndc_x = p00 * (x / depth) - p02 (perspective) or p00 * x + p03 (orthographic).
    off_x, off_y = (p[0, 3], p[1, 3]) if ortho else (-p[0, 2], -p[1, 2])
    tx = ((-1.0 - off_x) / p[0, 0], (1.0 - off_x) / p[0, 0])
    ty = ((-1.0 - off_y) / p[1, 1], (1.0 - off_y) / p[1, 1])
    if ortho:
        s = cam.data.ortho_scale
        tx, ty = (tx[0] / s, tx[1] / s), (ty[0] / s, ty[1] / s)
    if not (tx[0] < 0 < tx[1] and ty[0] < 0 < ty[1]):  # a shift past the centre
        half_x, half_y = abs(tx[1] - tx[0]) / 2, abs(ty[1] - ty[0]) / 2
        tx, ty = (-half_x, half_x), (-half_y, half_y)
    return ortho, tx, ty


def aim_camera(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection,
    direction: tuple[float, float, float] | None = None,
    margin: float = defaults.FRAME_MARGIN,
) -> bpy.types.Object:
    """Place the scene camera (created if missing) so the whole domain fits its frame.

    The camera keeps its orientation (a new camera looks along the default direction,
    or `direction` from the target towards the eye when given), its lens and its
    sensor; it moves along its view axis to the domain's centre, and an orthographic
    camera gets the ortho scale that fits. Render resolution is left alone.
    """
    cam, created = _ensure_camera(scene)
    if created or direction is not None:
        view = Vector(direction or defaults.DEFAULT_DIRECTION).normalized()
        cam.rotation_mode = "XYZ"
        cam.rotation_euler = (-view).to_track_quat("-Z", "Y").to_euler()
    bpy.context.view_layer.update()
    rot = np.array(cam.matrix_world.to_3x3().normalized(), dtype=np.float64)
    right, up, forward = rot[:, 0], rot[:, 1], -rot[:, 2]
    corners = dataset_corners(coll)
    target = (corners.min(axis=0) + corners.max(axis=0)) / 2
    size = float(np.ptp(corners, axis=0).max())
    ortho, tx, ty = _frustum(scene, cam)
    if ortho:
        cam.data.ortho_scale = defaults.fit_ortho_scale(corners, target, right, up, tx, ty, margin)
        distance = 2.0 * size
    else:
        distance = defaults.fit_distance(corners, target, right, up, forward, tx, ty, margin)
    location = target - forward * distance
    cam.matrix_world = Matrix.Translation(Vector(location)) @ Matrix(rot).to_4x4()
    # Clip planes that hold the domain at any scale (a 1.6 cm plotfile included).
    cam.data.clip_start = min(cam.data.clip_start, max(1e-6, 0.01 * size))
    cam.data.clip_end = max(cam.data.clip_end, distance + 2.0 * size)
    return cam


def camera_frames(scene: bpy.types.Scene, coll: bpy.types.Collection, fill: float = 0.5) -> bool:
    """True when the scene camera sees every corner of the domain in its frame and the
    domain spans at least `fill` of the frame's width or height."""
    from bpy_extras.object_utils import world_to_camera_view

    cam = scene.camera
    if cam is None or cam.type != "CAMERA":
        return False
    bpy.context.view_layer.update()
    views = np.array([world_to_camera_view(scene, cam, Vector(c)) for c in dataset_corners(coll)])
    depth = views[:, 2]  # along the view axis, for both camera types
    inside = (views[:, :2] >= 0).all() and (views[:, :2] <= 1).all()
    in_clip = bool(((depth > cam.data.clip_start) & (depth < cam.data.clip_end)).all())
    span = np.ptp(views[:, :2], axis=0).max()
    return bool(inside and in_clip and span >= fill)


def frame_camera(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection,
    direction: tuple[float, float, float] = defaults.DEFAULT_DIRECTION,
    lens: float | None = None,
    fill: float | None = None,
    target: tuple[float, float, float] | None = None,
) -> bpy.types.Object:
    """Point the scene camera (created if missing) at the dataset from `direction`.

    Without fill and target the whole domain is fitted to the frame (aim_camera);
    fill: distance in bounding-sphere radii that fit the view (smaller is closer);
    target: the world point to look at (default: the centre of the level-0 boxes).
    """
    cam, _created = _ensure_camera(scene)
    if lens is not None:
        cam.data.lens = lens
    if fill is None and target is None:
        return aim_camera(scene, coll, direction=direction)
    centre, radius = dataset_bounds(coll)
    if target is not None:
        centre = Vector(target)
    half_fov = 0.5 * min(cam.data.angle_x, cam.data.angle_y)
    view_dir = Vector(direction).normalized()
    cam.location = centre + view_dir * ((fill or 1.05) * radius / np.sin(half_fov))
    cam.rotation_euler = (-view_dir).to_track_quat("-Z", "Y").to_euler()
    cam.data.clip_start = radius * 0.01
    cam.data.clip_end = radius * 100.0
    return cam
