"""How a dataset looks: colour-map presets, the contour style, background, legend.

Settings live in `collection.amr.look` (saved in the .blend). `transfer_rgba` turns
them and the dataset's colour ramp into the table the renderer takes; it is called by
render_job.snapshot so the operator, the CLI and the render engine agree.
"""

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty

from amrstitch import colormaps
from amrstitch.cli import DEFAULT_BACKGROUND, slab_opacity

from . import transfer

_PRESET_ITEMS = [("DEFAULT", "Default", "Deep blue through teal and amber to white")] + [
    (name.upper(), name.capitalize(), desc)
    for name, desc in (
        ("viridis", "Perceptually uniform: blue, green, yellow"),
        ("inferno", "Perceptually uniform: black, red, yellow, white"),
        ("magma", "Perceptually uniform: black, purple, orange, pale yellow"),
        ("plasma", "Perceptually uniform: blue, magenta, yellow"),
        ("cividis", "Perceptually uniform and readable with colour-vision deficiency"),
        ("coolwarm", "Diverging: blue through grey to red (Moreland)"),
    )
]


def apply_preset(ramp: bpy.types.ColorRamp, preset: str) -> None:
    """Replace the ramp's colours by a preset, keeping its opacity profile."""
    if preset == "DEFAULT":
        from amrstitch.cli import DEFAULT_STOPS

        transfer.set_ramp(ramp, DEFAULT_STOPS)
        return
    count = 17
    alpha = [ramp.evaluate(float(t))[3] for t in np.linspace(0.0, 1.0, count)]
    transfer.set_ramp(ramp, colormaps.preset_stops(preset.lower(), alpha, count))


def _preset_update(self: "AMRLookSettings", _context: bpy.types.Context) -> None:
    ramp = self.id_data.amr.ramp
    if ramp is not None:
        apply_preset(ramp.color_ramp, self.colormap)


class AMRLookSettings(bpy.types.PropertyGroup):
    """Colour map, opacity style, background and legend of one dataset's renders."""

    colormap: EnumProperty(
        name="Colour Map",
        description="Preset colours for the transfer function's ramp (its opacity is "
        "kept; the ramp stays editable)",
        items=_PRESET_ITEMS,
        default="DEFAULT",
        update=_preset_update,
    )
    style: EnumProperty(
        name="Style",
        description="How the ramp becomes opacity",
        items=(
            ("RAMP", "Ramp", "Opacity is the ramp's alpha"),
            (
                "CONTOURS",
                "Contours",
                "Narrow Gaussian opacity bands across the range, "
                "coloured by the ramp (yt's layers)",
            ),
        ),  # fmt: skip
        default="RAMP",
    )
    contour_count: IntProperty(
        name="Contours",
        description="Number of bands, evenly spaced across the value range",
        default=5,
        min=1,
        max=64,
        soft_max=16,
    )
    contour_width: FloatProperty(
        name="Width",
        description="Width (standard deviation) of each band as a fraction of the spacing",
        default=0.12,
        min=0.01,
        max=1.0,
        subtype="FACTOR",
    )
    background: FloatVectorProperty(
        name="Background",
        description="Colour behind the volume in PNG previews (the EXR keeps alpha)",
        subtype="COLOR",
        size=3,
        min=0.0,
        max=1.0,
        default=DEFAULT_BACKGROUND,
    )
    transparent: BoolProperty(
        name="Transparent",
        description="Write PNG previews with alpha instead of the background colour",
        default=False,
    )
    legend: BoolProperty(
        name="Write Legend",
        description="Write a colour bar (field, range, ticks, level colours) beside the "
        "render as <dataset>_legend.png",
        default=False,
    )
    boxes_in_render: BoolProperty(
        name="Boxes in Render",
        description="Draw the grid boxes of the levels shown in the viewport into the "
        "render in the level colours; in the final image lines behind the volume are dimmed "
        "by it (one more render), in the progressive passes they are drawn over it",
        default=False,
    )
    box_line_width: FloatProperty(
        name="Line Width",
        description="Width of the box lines in pixels",
        default=1.0,
        min=0.5,
        max=20.0,
        soft_max=6.0,
        subtype="PIXEL",
    )
    box_opacity: FloatProperty(
        name="Line Opacity",
        description="Opacity of the box lines",
        default=0.8,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
    )
    legend_in_image: BoolProperty(
        name="Legend in Image",
        description="Composite the colour bar into the final image's PNG",
        default=False,
    )


def png_background(coll: bpy.types.Collection) -> tuple[float, float, float] | None:
    """The PNG preview's background colour, or None for a transparent preview."""
    look = coll.amr.look
    return None if look.transparent else tuple(look.background)


def transfer_unit(coll: bpy.types.Collection) -> float:
    """The slab thickness (data units) the table's alpha refers to: the domain's mean
    chord, so the table does not saturate on a tiny domain or vanish on a huge one."""
    size = coll.amr.domain_size
    return float(size) if size > 0 else 1.0


def ramp_rgba(coll: bpy.types.Collection) -> np.ndarray:
    """The base transfer function over [0, 1]: the ramp, or the contour style on its
    colours; alpha as the ramp holds it (what the legend shows)."""
    s = coll.amr
    rgba = transfer.sample_ramp(s.ramp.color_ramp) if s.ramp else colour_default()
    if s.look.style == "CONTOURS":
        rgba[:, 3] = colormaps.contour_alpha(
            np.linspace(0.0, 1.0, len(rgba)), s.look.contour_count, s.look.contour_width
        )
    return rgba


def transfer_rgba(coll: bpy.types.Collection) -> np.ndarray:
    """The renderer's (K, 4) table: ramp_rgba with alpha turned into the opacity of a
    slab `transfer_unit` thick (density is that slab's optical depth at alpha 1)."""
    rgba = ramp_rgba(coll)
    rgba[:, 3] = slab_opacity(rgba[:, 3], coll.amr.density)
    return rgba


def legend_request(coll: bpy.types.Collection) -> dict | None:
    """What a render's legend needs (plain data for the snapshot), None when off."""
    s = coll.amr
    if not (s.look.legend or s.look.legend_in_image):
        return None
    return {
        "field": s.field,
        "range": (s.value_min, s.value_max),
        "scale": s.value_scale.lower(),
        "rgba": ramp_rgba(coll),
        "levels": len(s.levels),
        "write": s.look.legend,
        "composite": s.look.legend_in_image,
    }


def boxes_request(coll: bpy.types.Collection) -> dict | None:
    """The box edges (data coordinates, from the level meshes) for drawing into the
    render, None when off."""
    s = coll.amr
    if not s.look.boxes_in_render:
        return None
    edges = []
    for level, item in enumerate(s.levels):
        if not item.show_boxes or item.collection is None or not item.collection.objects:
            continue
        mesh = item.collection.objects[0].data
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
        mesh.vertices.foreach_get("co", co)
        ends = np.empty(len(mesh.edges) * 2, dtype=np.int64)
        mesh.edges.foreach_get("vertices", ends)
        edges.append((level, co.reshape(-1, 3)[ends.reshape(-1, 2)]))
    return {"edges": edges, "width": s.look.box_line_width, "opacity": s.look.box_opacity}


def draw_boxes(request: dict | None, snap: object, image: np.ndarray, levels: tuple) -> np.ndarray:
    """A pass with the boxes of the levels it shows drawn in (unchanged when off)."""
    if request is None:
        return image
    import amrstitch
    from amrstitch import overlay

    cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
    edges = [(lev, e) for lev, e in request["edges"] if lev in levels]
    return overlay.draw_boxes(image, cam, edges, request["width"], request["opacity"])


def boxes_at_depth(request: dict | None, snap: object, image: np.ndarray) -> np.ndarray:
    """The complete image with every shown level's boxes, depth-correct: line points
    behind volume are dimmed by the volume's transmittance in front of them (one more
    render of the complete image, its rays ending at the lines)."""
    if request is None:
        return image
    import amrstitch
    from amrstitch import overlay

    from . import render_job

    cam = amrstitch.Camera.from_matrices(snap.view, snap.projection, snap.width, snap.height)
    layer, depth = overlay.line_layer(
        image.shape[:2], cam, request["edges"], request["width"], request["opacity"]
    )
    front = None
    for rendered in render_job.passes(snap, None, depth=depth, progressive=False):
        front = rendered.image
    if front is None:
        return draw_boxes(request, snap, image, tuple(range(64)))
    return overlay.composite_at_depth(image, front, layer)


def legend_outputs(request: dict | None, image: np.ndarray, stem: str) -> tuple:
    """(final image, files written): the colour bar beside the render as
    `<stem>_legend.png` and/or composited into the final image."""
    if request is None:
        return image, []
    from amrstitch import legend
    from amrstitch.cli import write_legend

    vmin, vmax = request["range"]

    def bar(height: int) -> object:
        return legend.colour_bar(
            request["field"], vmin, vmax, request["scale"], request["rgba"], height,
            levels=request["levels"],
        )  # fmt: skip

    # The file beside the render stays readable even for a thumbnail-sized render.
    written = (
        [write_legend(bar(max(image.shape[0], 160)), f"{stem}_legend.png")]
        if request["write"]
        else []
    )
    if request["composite"]:
        try:
            image = legend.composite(image, bar(image.shape[0]))
        except ValueError:  # too small an image for a bar: leave it as rendered
            pass
    return image, written


def colour_default() -> np.ndarray:
    from amrstitch.cli import stops_rgba

    return stops_rgba()


def register() -> None:
    bpy.utils.register_class(AMRLookSettings)


def unregister() -> None:
    bpy.utils.unregister_class(AMRLookSettings)
