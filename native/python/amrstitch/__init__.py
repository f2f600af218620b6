"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from ._core import Hierarchy, HierarchyError
from .io import load, save_npz, write_plotfile

__all__ = ["Hierarchy", "HierarchyError", "load", "save_npz", "write_plotfile"]
__version__ = "0.1.0"
