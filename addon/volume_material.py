"""A volume material that applies the dataset's transfer function to an exported grid.

The shader reproduces the renderer's emission-absorption model per unit length (see
amrstitch's transfer function): a ramp position t from the value (linear or log10),
the ramp's colour and alpha at t, the level's opacity and saturation weights looked up
from the `level` grid, extinction sigma = -ln(1 - min(w * a, 1 - 1e-6)) / unit with
a = 1 - exp(-alpha * density) the opacity of a slab `unit` data units thick (the
dataset's look), and emission colour * sigma. Cycles then adds
scattering of the scene's lights (albedo = colour) and shadows. The ramp is a copy of
the dataset's: edit either, then run Send to Volume again to copy it over.
"""

import math

import bpy

VALUE_GRID = "value"
LEVEL_GRID = "level"


class _Nodes:
    """Small helper that places nodes left to right and links them."""

    def __init__(self, tree: bpy.types.NodeTree) -> None:
        self.tree = tree
        self.x = -1600

    def add(self, kind: str, **props: object) -> bpy.types.Node:
        node = self.tree.nodes.new(kind)
        node.location = (self.x, 0)
        self.x += 180
        for key, value in props.items():
            setattr(node, key, value)
        return node

    def math(self, op: str, a: object, b: object = None) -> bpy.types.NodeSocket:
        node = self.add("ShaderNodeMath", operation=op)
        for index, value in enumerate((a, b)):
            if value is None:
                continue
            if isinstance(value, bpy.types.NodeSocket):
                self.tree.links.new(value, node.inputs[index])
            else:
                node.inputs[index].default_value = float(value)
        return node.outputs[0]

    def link(self, out: bpy.types.NodeSocket, into: bpy.types.NodeSocket) -> None:
        self.tree.links.new(out, into)


def _copy_ramp(src: bpy.types.ColorRamp, dst: bpy.types.ColorRamp) -> None:
    dst.interpolation = src.interpolation
    dst.color_mode = src.color_mode
    while len(dst.elements) > 1:
        dst.elements.remove(dst.elements[-1])
    dst.elements[0].position = src.elements[0].position
    dst.elements[0].color = src.elements[0].color
    for element in src.elements[1:]:
        dst.elements.new(element.position).color = element.color


def _level_ramp(ramp: bpy.types.ColorRamp, weights: list[float]) -> None:
    """A constant-interpolated ramp holding weights[l] at position (l + 0.5) / n."""
    n = max(1, len(weights))
    ramp.interpolation = "CONSTANT"
    while len(ramp.elements) > 1:
        ramp.elements.remove(ramp.elements[-1])
    ramp.elements[0].position = 0.0
    ramp.elements[0].color = (weights[0],) * 3 + (1.0,) if weights else (1, 1, 1, 1)
    for level in range(1, n):
        ramp.elements.new(level / n).color = (weights[level],) * 3 + (1.0,)


def build_material(
    name: str,
    settings: bpy.types.PropertyGroup,
    data_unit: float,
    unit: float,
    threshold: float,
    emission: float,
) -> bpy.types.Material:
    """The material of the dataset's volume object (replaced if it exists)."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    n = _Nodes(tree)
    value = n.add("ShaderNodeAttribute", attribute_name=VALUE_GRID).outputs["Fac"]
    level = n.add("ShaderNodeAttribute", attribute_name=LEVEL_GRID).outputs["Fac"]
    lo, hi = settings.value_min, settings.value_max
    inside = n.math("GREATER_THAN", value, threshold)  # background voxels are empty
    if settings.value_scale == "LOG":
        value = n.math("LOGARITHM", value, 10.0)
        lo, hi = math.log10(lo), math.log10(hi)
    t = n.math("MULTIPLY", n.math("SUBTRACT", value, lo), 1.0 / (hi - lo))
    ramp = n.add("ShaderNodeValToRGB")
    n.link(n.math("MINIMUM", n.math("MAXIMUM", t, 0.0), 1.0), ramp.inputs["Fac"])
    if settings.ramp is not None:
        _copy_ramp(settings.ramp.color_ramp, ramp.color_ramp)
    count = max(1, len(settings.levels))
    level_t = n.math("MULTIPLY", n.math("ADD", level, 0.5), 1.0 / count)
    opacity = n.add("ShaderNodeValToRGB", label="Level opacity")
    _level_ramp(opacity.color_ramp, [lv.opacity for lv in settings.levels])
    n.link(level_t, opacity.inputs["Fac"])
    saturation = n.add("ShaderNodeValToRGB", label="Level saturation")
    _level_ramp(saturation.color_ramp, [lv.saturation for lv in settings.levels])
    n.link(level_t, saturation.inputs["Fac"])
    hsv = n.add("ShaderNodeHueSaturation")
    n.link(ramp.outputs["Color"], hsv.inputs["Color"])
    n.link(saturation.outputs["Color"], hsv.inputs["Saturation"])
    # Opacity of a slab `unit` thick, weighted, then back to extinction per world unit.
    slab = n.math("MULTIPLY", ramp.outputs["Alpha"], settings.density)
    a = n.math("SUBTRACT", 1.0, n.math("EXPONENT", n.math("MULTIPLY", slab, -1.0)))
    a = n.math("MINIMUM", n.math("MULTIPLY", a, opacity.outputs["Color"]), 1.0 - 1e-6)
    sigma = n.math("MULTIPLY", n.math("LOGARITHM", n.math("SUBTRACT", 1.0, a), math.e), -1.0)
    sigma = n.math("MULTIPLY", n.math("MULTIPLY", sigma, 1.0 / (unit * data_unit)), inside)
    shader = n.add("ShaderNodeVolumePrincipled")
    n.link(hsv.outputs["Color"], shader.inputs["Color"])
    n.link(sigma, shader.inputs["Density"])
    n.link(hsv.outputs["Color"], shader.inputs["Emission Color"])
    n.link(n.math("MULTIPLY", sigma, emission), shader.inputs["Emission Strength"])
    out = n.add("ShaderNodeOutputMaterial")
    n.link(shader.outputs["Volume"], out.inputs["Volume"])
    return mat
