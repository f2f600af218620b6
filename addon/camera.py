"""The scene camera as matrices for amrstitch.Camera.from_matrices.

Blender computes the projection itself (`calc_matrix_camera`: perspective or
orthographic, sensor fit, shift, pixel aspect), so the renderer maps a world point to
exactly the pixel Blender's `world_to_camera_view` gives.
"""

import bpy
import numpy as np
from mathutils import Matrix


def render_size(scene: bpy.types.Scene) -> tuple[int, int]:
    r = scene.render
    # As Blender sizes its render result: integer division (48 px at 33 % is 15 px).
    pct = r.resolution_percentage
    return max(1, r.resolution_x * pct // 100), max(1, r.resolution_y * pct // 100)


def camera_matrices(
    scene: bpy.types.Scene,
    data_to_world: Matrix | None = None,
    depsgraph: bpy.types.Depsgraph | None = None,
    camera: bpy.types.Object | None = None,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(data_to_camera 4x4, projection 4x4, width, height) of the scene camera.

    data_to_world places the dataset in the world (the dataset's root empty); the
    renderer works in data coordinates, so it is folded into the view matrix.
    depsgraph: the evaluated state to read (a render engine's; default: the context's);
    camera: another camera object than the scene's (a render's camera override).
    """
    cam = camera or scene.camera
    if cam is None or cam.type != "CAMERA":
        raise ValueError("The scene has no camera (set Scene > Camera)")
    width, height = render_size(scene)
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    cam_eval = cam.evaluated_get(depsgraph)
    projection = cam_eval.calc_matrix_camera(
        depsgraph,
        x=width,
        y=height,
        scale_x=scene.render.pixel_aspect_x,
        scale_y=scene.render.pixel_aspect_y,
    )
    view = cam_eval.matrix_world.inverted()
    if data_to_world is not None:
        view = view @ data_to_world
    return np.array(view, dtype=np.float64), np.array(projection, dtype=np.float64), width, height
