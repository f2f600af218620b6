"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from ._core import Hierarchy, HierarchyError, Mesh

__all__ = ["Hierarchy", "HierarchyError", "Mesh"]
__version__ = "0.1.0"
