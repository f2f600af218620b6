"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from ._core import Hierarchy, HierarchyError, Mesh
from .io import load, save_npz, write_plotfile  # readers

__all__ = ["Hierarchy", "HierarchyError", "Mesh"]
__all__ += ["load", "save_npz", "write_plotfile"]  # readers
__version__ = "0.1.0"
