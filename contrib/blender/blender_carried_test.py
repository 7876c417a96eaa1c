"""Runs inside `blender --background --factory-startup --python
contrib/blender/blender_carried_test.py -- OUT.json SIZE`: a low plane and a high bumpy grid
whose material's Base Color is an image through its own UVs (turned 30° and scaled against the
low's) and which carries a colour attribute, both moved and turned in the world; runs Object >
Bake Selected to Active (bumpbake) for the base colour, the colour attribute, the IDs and the
curvature, then Cycles' own Selected to Active diffuse colour bake (colour pass only, no
lighting) of the same objects, once with the image and once with the attribute as the Base
Color, and writes the agreement in 8-bit sRGB codes as JSON (python/tests/test_blender.py)."""

import json
import math
import os
import sys
import time

import addon_utils
import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_grid import grid  # noqa: E402

out_path, size = sys.argv[sys.argv.index("--") + 1 :][:2]
size = int(size)
bpy.ops.wm.read_factory_settings(use_empty=True)
addon_utils.enable("bumpbake_normal", default_set=True)
scene = bpy.context.scene


def srgb(v):
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


low, _ = grid("low", 8, -1.0, 1.0, uv=lambda s, t: (s, t))
c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
turned = lambda u, v: (0.5 + 0.8 * (c * (u - 0.5) - s * (v - 0.5)), 0.5 + 0.8 * (s * (u - 0.5) + c * (v - 0.5)))
high, verts = grid("high", 64, -1.1, 1.1, z=lambda x, y: 0.03 * np.sin(3 * x) * np.cos(2 * y), uv=turned)

# The high material: a smooth, periodic sRGB image as its Base Color, through its UVs.
n = 256
tu, tv = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
paint = np.stack([0.5 + 0.35 * np.sin(2 * np.pi * tu), 0.45 + 0.3 * np.cos(2 * np.pi * tv), 0.3 + 0.2 * np.sin(2 * np.pi * (tu + tv)), np.ones_like(tu)], -1)
image = bpy.data.images.new("paint", n, n)
image.pixels.foreach_set(np.concatenate([srgb(paint[..., :3]), paint[..., 3:]], -1).astype(np.float32).ravel())
image.pack()
mat = bpy.data.materials.new("painted")
mat.use_nodes = True
nodes = mat.node_tree.nodes
bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
tex = nodes.new("ShaderNodeTexImage")
tex.image = image
mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
high.data.materials.append(mat)

# Its colour attribute: linear colours smooth in position.
attr = high.data.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
x, y = verts[:, 0], verts[:, 1]
colours = np.stack([0.5 + 0.4 * np.sin(2 * x), 0.5 + 0.4 * np.cos(3 * y), 0.3 + 0.2 * x * y, np.ones_like(x)], -1)
attr.data.foreach_set("color", colours.astype(np.float32).ravel())
high.data.color_attributes.active_color = attr

for o in (low, high):
    o.location = (0.3, -0.2, 0.5)
    o.rotation_euler = (0.4, -0.3, math.radians(30))
bpy.context.view_layer.update()

bake = scene.render.bake
bake.cage_extrusion, bake.max_ray_distance, bake.margin = 0.15, 0.3, 0
bpy.ops.object.select_all(action="DESELECT")
high.select_set(True)
low.select_set(True)
bpy.context.view_layer.objects.active = low
report = {"size": size}
t0 = time.perf_counter()
result = bpy.ops.object.bumpbake_selected_to_active(maps={"ALBEDO", "COLOR", "MATERIAL_ID", "OBJECT_ID", "CURVATURE"}, width=size, height=size)
report["ours_s"] = time.perf_counter() - t0
assert result == {"FINISHED"}, result


def pixels(img):
    return np.asarray(img.pixels[:], dtype=np.float64).reshape(size, size, 4)


def codes(linear):
    return np.round(srgb(linear) * 255)


# Cycles' diffuse colour of the same objects into a float (linear) image.
target = bpy.data.images.new("cycles", size, size, alpha=False, float_buffer=True)
bake_mat = bpy.data.materials.new("bake")
bake_mat.use_nodes = True
node = bake_mat.node_tree.nodes.new("ShaderNodeTexImage")
node.image = target
bake_mat.node_tree.nodes.active = node
low.data.materials.append(bake_mat)
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 1
scene.cycles.use_denoising = False


def cycles_colour():
    t0 = time.perf_counter()
    bpy.ops.object.bake(type="DIFFUSE", pass_filter={"COLOR"}, use_selected_to_active=True, cage_extrusion=0.15, max_ray_distance=0.3, margin=0)
    return pixels(target)[..., :3], time.perf_counter() - t0


def agreement(name, ours, theirs, took):
    d = np.abs(codes(ours) - codes(theirs))
    report[name] = {"mean_codes": float(d.mean()), "p99_codes": float(np.percentile(d, 99)), "max_codes": float(d.max()), "spread_codes": float(codes(theirs).std()), "cycles_bake_s": took}


theirs, took = cycles_colour()
agreement("albedo", pixels(bpy.data.images["low_albedo"])[..., :3], theirs, took)
# The colour attribute as the Base Color.
col = nodes.new("ShaderNodeVertexColor")
col.layer_name = "Col"
mat.node_tree.links.new(col.outputs["Color"], bsdf.inputs["Base Color"])
theirs, took = cycles_colour()
agreement("color", pixels(bpy.data.images["low_color"])[..., :3], theirs, took)
ids = pixels(bpy.data.images["low_material_id"]).reshape(-1, 4)[:, :3]
report["material_id_colours"] = len(np.unique(np.round(ids, 6), axis=0))
report["object_id_colours"] = len(np.unique(np.round(pixels(bpy.data.images["low_object_id"]).reshape(-1, 4)[:, :3], 6), axis=0))
k = pixels(bpy.data.images["low_curvature"])[..., 0]
report["curvature_spread"] = float(k.std())
with open(out_path, "w") as f:
    json.dump(report, f)
print("bumpbake blender carried test:", json.dumps(report))
