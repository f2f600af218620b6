"""Series and huge frames over a Dask cluster (the optional extra ``amrstitch[dask]``).

- ``render_series``: one task per step; each worker loads, builds, renders and writes
  its frame (``python -m amrstitch render-series`` is the same from the shell).
- Bricks (``amrstitch.distributed.bricks``): one frame split into spatial bricks along
  lattice planes, rendered per worker and composited in view order.

Importing this package does not import Dask; the functions that need it say how to
install it when it is missing.
"""

from .cluster import SchedulerUnreachable, dask_client
from .series import SeriesError, render_series, render_step
from .settings import CameraPath, CameraSpec, Domain, RenderSettings, load_camera_path
from .steps import expand_steps, frame_name

__all__ = ["CameraPath", "CameraSpec", "Domain", "RenderSettings", "load_camera_path"]
__all__ += ["SchedulerUnreachable", "SeriesError", "dask_client"]
__all__ += ["expand_steps", "frame_name", "render_series", "render_step"]
