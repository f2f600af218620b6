"""amrstitch: crack-free volume rendering of adaptive mesh refinement data."""

from ._core import Hierarchy, HierarchyError

__all__ = ["Hierarchy", "HierarchyError"]
__version__ = "0.1.0"
