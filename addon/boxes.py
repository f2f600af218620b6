"""Grid boxes as wireframe meshes: one mesh per level, 8 vertices and 12 edges per box."""

import bpy
import numpy as np

from amrstitch.colormaps import LEVEL_COLOURS  # shared with legends

# Corner c of a box takes hi on axis a where bit a of c is set.
_CORNER_BITS = np.array([[(c >> a) & 1 for a in range(3)] for c in range(8)], dtype=bool)
# The 12 edges join corners that differ in exactly one bit.
_BOX_EDGES = np.array(
    [(c, c | (1 << a)) for c in range(8) for a in range(3) if not c & (1 << a)], dtype=np.int32
)


def level_colour(level: int) -> tuple[float, float, float, float]:
    return LEVEL_COLOURS[level % len(LEVEL_COLOURS)]


def box_wireframe(
    lo: np.ndarray, hi: np.ndarray, origin: np.ndarray, dx: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (8n, 3) and edges (12n, 2) of n boxes with inclusive cell indices lo/hi.

    Box corners are cell faces: lo * dx and (hi + 1) * dx from the origin.
    """
    lo_x = origin + lo * dx
    hi_x = origin + (hi + 1) * dx
    verts = np.where(_CORNER_BITS[None, :, :], hi_x[:, None, :], lo_x[:, None, :])
    edges = _BOX_EDGES[None, :, :] + 8 * np.arange(len(lo), dtype=np.int32)[:, None, None]
    return verts.reshape(-1, 3), edges.reshape(-1, 2)


def level_mesh(name: str, hierarchy: object, level: int) -> bpy.types.Mesh:
    """A mesh holding every box of `level` in the hierarchy's physical coordinates."""
    boxes = np.asarray(hierarchy.boxes(level))
    verts, edges = box_wireframe(
        boxes[:, 0, :].astype(np.float64),
        boxes[:, 1, :].astype(np.float64),
        np.asarray(hierarchy.origin, dtype=np.float64),
        np.asarray(hierarchy.dx(level), dtype=np.float64),
    )
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(verts))
    mesh.vertices.foreach_set("co", verts.astype(np.float32).ravel())
    mesh.edges.add(len(edges))
    mesh.edges.foreach_set("vertices", edges.ravel())
    mesh.update(calc_edges=False)
    mesh.validate(verbose=False)
    return mesh


def level_material(name: str, level: int) -> bpy.types.Material:
    """A material whose viewport colour is the level's colour."""
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = level_colour(level)
    return mat
