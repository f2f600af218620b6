"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from . import series  # time series: discovery, header times, the step cache
from ._core import (  # render
    Camera,
    Hierarchy,
    HierarchyError,
    Mesh,
    RenderControl,
    TransferFunction,
)
from ._version import __version__ as __version__  # written by the build from blender_manifest.toml
from .io import load, save_npz, write_plotfile  # readers
from .render import RenderPass, ViewLevels, render, render_image, view_levels  # render

__all__ = ["Hierarchy", "HierarchyError", "Mesh"]
__all__ += ["load", "save_npz", "write_plotfile"]  # readers
__all__ += ["Camera", "RenderControl", "RenderPass", "TransferFunction"]  # render
__all__ += ["ViewLevels", "render", "render_image", "view_levels"]  # render
__all__ += ["series"]
