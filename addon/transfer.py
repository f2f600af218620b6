"""The base transfer function, edited as a Blender colour ramp.

A ColorRamp needs a host datablock; a Blend texture with `use_color_ramp` is the
lightest one that exists in every Blender since 2.8, works in background mode and is
saved with the .blend (the dataset's settings point at it, which keeps it alive).
"""

import bpy
import numpy as np

from amrstitch.cli import DEFAULT_STOPS as DEFAULT_RAMP  # shared with the batch CLI


def new_ramp_texture(name: str, stops: tuple = DEFAULT_RAMP) -> bpy.types.Texture:
    tex = bpy.data.textures.new(name, "BLEND")
    tex.use_color_ramp = True
    set_ramp(tex.color_ramp, stops)
    return tex


def set_ramp(ramp: bpy.types.ColorRamp, stops: tuple) -> None:
    """Replace the ramp's stops by [(position, (r, g, b, a)), ...]."""
    elements = ramp.elements
    while len(elements) > 1:
        elements.remove(elements[-1])
    elements[0].position = stops[0][0]
    elements[0].color = stops[0][1]
    for position, colour in stops[1:]:
        elements.new(position).color = colour


def sample_ramp(ramp: bpy.types.ColorRamp, count: int = 256) -> np.ndarray:
    """The ramp evaluated at `count` evenly spaced positions: (count, 4) float32 RGBA."""
    positions = np.linspace(0.0, 1.0, count)
    return np.array([ramp.evaluate(float(t)) for t in positions], dtype=np.float32)
