"""A camera that frames a dataset: used by the batch command and the sample scene."""

import bpy
import numpy as np
from mathutils import Vector


def dataset_bounds(coll: bpy.types.Collection) -> tuple[Vector, float]:
    """World-space centre and bounding-sphere radius of the dataset's level-0 boxes."""
    level0 = coll.amr.levels[0].collection.objects[0]
    corners = np.array([level0.matrix_world @ v.co for v in level0.data.vertices])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return Vector((lo + hi) / 2), float(np.linalg.norm(hi - lo) / 2)


def frame_camera(
    scene: bpy.types.Scene,
    coll: bpy.types.Collection,
    direction: tuple[float, float, float] = (1.0, -1.4, 0.9),
    lens: float = 50.0,
    fill: float = 1.05,
    target: tuple[float, float, float] | None = None,
) -> bpy.types.Object:
    """Point the scene camera (created if missing) at the dataset from `direction`.

    fill: distance in bounding-sphere radii that fit the view (smaller is closer);
    target: the world point to look at (default: the centre of the level-0 boxes).
    """
    cam = scene.camera
    if cam is None:
        cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        scene.collection.objects.link(cam)
        scene.camera = cam
    cam.data.lens = lens
    centre, radius = dataset_bounds(coll)
    if target is not None:
        centre = Vector(target)
    half_fov = 0.5 * min(cam.data.angle_x, cam.data.angle_y)
    view_dir = Vector(direction).normalized()
    cam.location = centre + view_dir * (fill * radius / np.sin(half_fov))
    cam.rotation_euler = (-view_dir).to_track_quat("-Z", "Y").to_euler()
    cam.data.clip_start = radius * 0.01
    cam.data.clip_end = radius * 100.0
    return cam
