"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from ._core import Camera, Hierarchy, HierarchyError, Mesh, RenderControl, TransferFunction
from .io import load, save_npz, write_plotfile  # readers
from .render import RenderPass, render, render_image

__all__ = [
    "Camera",
    "Hierarchy",
    "HierarchyError",
    "Mesh",
    "RenderControl",
    "RenderPass",
    "TransferFunction",
    "render",
    "render_image",
]
__all__ += ["load", "save_npz", "write_plotfile"]  # readers
__version__ = "0.1.0"
