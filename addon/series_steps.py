"""A dataset as a series bound to the timeline: which step a frame shows, and where it is.

The steps live on the dataset's collection as plain custom properties (paths, numbers,
times: they survive without the add-on); the timeline binding is `coll.amr_series`.
Paths are stored as given (absolute, or '//...' once the .blend is saved) and resolved
here; discovery and the frame mapping are amrstitch.series' (shared with the CLIs).
"""

import math
import os

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from amrstitch import series

from . import dataset
from .properties import KEY_PATH

KEY_STEPS = "amr_steps"
KEY_NUMBERS = "amr_step_numbers"
KEY_TIMES = "amr_step_times"
KEY_SAVED_ABS = "amr_steps_abs"  # the absolute paths when last saved: a fallback


def _rebind(self: "AMRSeriesSettings", context: bpy.types.Context) -> None:
    from . import series_boxes  # the level objects follow the binding at once

    series_boxes.show_frame(self.id_data, context.scene.frame_current)


class AMRSeriesSettings(bpy.types.PropertyGroup):
    """How a dataset's steps map onto the timeline."""

    mapping: EnumProperty(
        name="Timing",
        description="How frames choose a step",
        items=(
            ("FRAMES", "Frames", "A new step every Frames per Step frames from Start Frame"),
            ("TIME", "Simulation Time", "The last step whose simulation time has been reached"),
        ),
        default="FRAMES",
        update=_rebind,
    )
    frame_start: IntProperty(
        name="Start Frame",
        description="Frame showing the first step (earlier frames hold it too)",
        default=1,
        update=_rebind,
    )
    frames_per_step: IntProperty(
        name="Frames per Step",
        description="Frames each step is shown for",
        default=1,
        min=1,
        soft_max=100,
        update=_rebind,
    )
    time_start: FloatProperty(
        name="Start Time",
        description="Simulation time at Start Frame",
        default=0.0,
        update=_rebind,
    )
    time_per_frame: FloatProperty(
        name="Time per Frame",
        description="Simulation time that passes from one frame to the next",
        default=1.0,
        min=1e-30,
        precision=6,
        update=_rebind,
    )
    shown: IntProperty(default=-1, options={"HIDDEN"})  # the step the boxes show
    error: StringProperty(options={"HIDDEN"})  # why the last step change failed


def step_paths(coll: bpy.types.Collection) -> list[str]:
    """The stored step paths (absolute or '//'); a dataset from before series: its file."""
    steps = coll.get(KEY_STEPS)
    return [str(p) for p in steps] if steps else [str(coll[KEY_PATH])]


def step_times(coll: bpy.types.Collection) -> list[float]:
    times = coll.get(KEY_TIMES)
    return [float(t) for t in times] if times else []


def step_index(coll: bpy.types.Collection, frame: float) -> int:
    """The step the dataset shows at `frame` (ends held)."""
    count = len(step_paths(coll))
    b = coll.amr_series
    times = step_times(coll)
    if b.mapping == "TIME" and len(times) == count:
        return series.step_for_time(
            b.time_start + (frame - b.frame_start) * b.time_per_frame, times
        )
    return series.step_for_frame(frame, count, b.frame_start, b.frames_per_step)


def frame_range(coll: bpy.types.Collection) -> tuple[int, int]:
    """The first frame and the first frame of the last step's hold: what an animation of
    the whole series renders."""
    b = coll.amr_series
    count = len(step_paths(coll))
    times = step_times(coll)
    if b.mapping == "TIME" and len(times) == count:
        last = b.frame_start + math.ceil((times[-1] - b.time_start) / b.time_per_frame - 1e-9)
        return b.frame_start, max(b.frame_start, last)
    return b.frame_start, b.frame_start + count * b.frames_per_step - 1


def resolve_step(coll: bpy.types.Collection, index: int) -> str:
    """The absolute path of step `index`: the stored path (relative to the .blend once
    saved), else where it was when the .blend was saved (the .blend moved without its
    data). ValueError saying how to fix it if neither exists."""
    stored = step_paths(coll)[index]
    path = dataset.resolve(stored)
    if os.path.exists(path):
        return path
    saved = coll.get(KEY_SAVED_ABS)
    if saved and len(saved) == len(step_paths(coll)) and os.path.exists(str(saved[index])):
        return str(saved[index])
    where = f" (stored as {stored})" if stored != path else ""
    raise ValueError(
        f"AMR data not found: {path}{where}. Put the data back there (a saved .blend "
        "finds it relative to itself), or point the dataset at its new place with "
        "AMR > Relocate Data"
    )


def missing_report(coll: bpy.types.Collection) -> str:
    """'' if every step is on disk, else the first missing one's message and a count."""
    paths = step_paths(coll)
    gone = []
    for i in range(len(paths)):
        try:
            resolve_step(coll, i)
        except ValueError as exc:
            gone.append(f"{exc}")
    if not gone:
        return ""
    more = f" ({len(gone)} of {len(paths)} steps are missing)" if len(paths) > 1 else ""
    return f"{gone[0]}{more}"


def frame_path(coll: bpy.types.Collection, frame: float) -> str:
    return resolve_step(coll, step_index(coll, frame))


def bind(
    coll: bpy.types.Collection, steps: list[series.Step], times: list[float], frame_start: int
) -> None:
    """Store the steps and a timeline binding: one step per frame from `frame_start`;
    the time mapping's defaults give the same frames where steps are evenly spaced."""
    coll[KEY_STEPS] = [s.path for s in steps]
    coll[KEY_NUMBERS] = [s.number for s in steps]
    if len(times) == len(steps):
        coll[KEY_TIMES] = [float(t) for t in times]
    b = coll.amr_series
    b.frame_start = frame_start
    b.frames_per_step = 1
    if len(times) > 1 and times[-1] > times[0]:
        b.time_start = times[0]
        b.time_per_frame = (times[-1] - times[0]) / (len(times) - 1)
    elif times:
        b.time_start = times[0]


def discover(path: str, sequence: bool) -> tuple[list[series.Step], list[float]]:
    """The steps to import for `path` (only it unless `sequence`) and their times read
    from the headers (empty if a header has none)."""
    steps = series.discover(path) if sequence else [series.Step(0, path)]
    if len(steps) == 1:
        return [series.Step(steps[0].number, path)], []
    return steps, [series.step_time(s.path) for s in steps]


def plan_import(
    path: str, sequence: bool, scene: bpy.types.Scene
) -> tuple[list[series.Step], list[float], int]:
    """(steps, times, index of the step to load now) for importing `path`: the series
    bound from the scene's start frame, showing the current frame's step."""
    steps, times = discover(path, sequence)
    index = series.step_for_frame(scene.frame_current, len(steps), scene.frame_start, 1)
    return steps, times, index


def has_siblings(path: str) -> bool:
    """Whether `path` belongs to a series of more than one step (lists its folder)."""
    try:
        return len(series.discover(path)) > 1
    except Exception:
        return False


def datasets() -> list[bpy.types.Collection]:
    return [c for c in bpy.data.collections if c.amr.is_dataset]


def make_paths_relative(blend_path: str) -> int:
    """Store every dataset path relative to the .blend about to be written ('//...'),
    as Blender does for images; returns how many paths changed. Paths on another drive
    stay absolute."""
    start = os.path.dirname(os.path.abspath(blend_path))
    changed = 0

    def rel(stored: str) -> str:
        nonlocal changed
        path = dataset.resolve(stored)  # against the .blend's old place
        try:
            new = "//" + os.path.relpath(path, start).replace(os.sep, "/")
        except ValueError:  # another drive
            return stored
        changed += new != stored
        return new

    for coll in datasets():
        paths = step_paths(coll)
        absolute = []
        for i, stored in enumerate(paths):
            try:
                absolute.append(resolve_step(coll, i))
            except ValueError:
                absolute.append(dataset.resolve(stored))  # keep what there is
        coll[KEY_SAVED_ABS] = absolute
        coll[KEY_STEPS] = [rel(p) for p in absolute]
        if KEY_PATH in coll:
            shown = coll.amr_series.shown
            coll[KEY_PATH] = (
                coll[KEY_STEPS][shown]
                if 0 <= shown < len(paths)
                else rel(dataset.resolve(str(coll[KEY_PATH])))
            )
    return changed


def register() -> None:
    bpy.utils.register_class(AMRSeriesSettings)
    bpy.types.Collection.amr_series = bpy.props.PointerProperty(type=AMRSeriesSettings)


def unregister() -> None:
    del bpy.types.Collection.amr_series
    bpy.utils.unregister_class(AMRSeriesSettings)
