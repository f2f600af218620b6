"""Blender-side scene setup shared by the Send to Volume and Render over Scene tests:
script text run inside the bare Blender of blender_harness.run_in_blender."""

SETUP = """
import importlib, os
import numpy as np
import amrstitch
from amrstitch import volume_export

def mod(name):
    return importlib.import_module(ADDON + ".addon." + name)

def blob_dataset(tmp):
    # A Gaussian blob on a two-level hierarchy: a refined box in the middle.
    def field(x, y, z):
        r2 = (x - 1.0) ** 2 + (y - 1.0) ** 2 + (z - 1.0) ** 2
        return np.exp(-r2 / 0.18)
    boxes = [(0, (0, 0, 0), (15, 15, 15)), (1, (10, 10, 10), (21, 21, 21))]
    arrays = []
    for level, lo, hi in boxes:
        dx = 0.125 / 2**level
        axes = [(np.arange(lo[a], hi[a] + 1) + 0.5) * dx for a in range(3)]
        arrays.append((level, lo, hi, field(*np.meshgrid(*axes, indexing="ij"))))
    h = amrstitch.Hierarchy.from_arrays((0.0, 0.0, 0.0), 0.125, [2], arrays, field="blob")
    return str(amrstitch.save_npz(h, os.path.join(tmp, "blob.npz")))

def green_cube(size, location):
    # A cube whose material emits pure green: any of it in an image is the cube.
    bpy.ops.mesh.primitive_cube_add(size=size, location=location)
    cube = bpy.context.object
    green = bpy.data.materials.new("green")
    green.use_nodes = True
    nodes = green.node_tree.nodes
    nodes.clear()
    emit = nodes.new("ShaderNodeEmission")
    emit.inputs["Color"].default_value = (0.0, 1.0, 0.0, 1.0)
    out = nodes.new("ShaderNodeOutputMaterial")
    green.node_tree.links.new(emit.outputs[0], out.inputs["Surface"])
    cube.data.materials.append(green)
    return cube

for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
scene = bpy.context.scene
assert bpy.ops.import_scene.amr_hierarchy(filepath=blob_dataset(ARGS["tmp"])) == {"FINISHED"}
coll = scene.amr.dataset
s = coll.amr
s.value_min, s.value_max, s.value_scale = 0.2, 1.0, "LINEAR"
stops = ((0.0, (1.0, 0.4, 0.1, 0.0)), (1.0, (1.0, 0.8, 0.3, 1.0)))
mod("transfer").set_ramp(s.ramp.color_ramp, stops)
s.density = 6.0
"""
