"""Runs inside `blender --background --factory-startup --python
contrib/blender/blender_transfer_test.py -- OUT.json SIZE`: builds a low plane and a high
bumpy grid (its detail from a Subdivision Surface modifier), both moved and turned in the
world, runs Object > Bake Selected to Active (bumpbake) on them, then Cycles' own Selected to
Active tangent-space bake of the same objects (CPU, denoising off), and writes both maps'
agreement and times as JSON (python/tests/test_blender.py reads it). The operator's refusals
(no active object, nothing selected beside it) are recorded too."""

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
addon_utils.enable("bumpbake_normal", default_set=True)
bpy.ops.wm.read_factory_settings(use_empty=True)
addon_utils.enable("bumpbake_normal", default_set=True)
scene = bpy.context.scene


low, _ = grid("low", 8, -1.0, 1.0, uv=lambda s, t: (s, t))
high, _ = grid("high", 96, -1.1, 1.1, z=lambda x, y: 0.05 * np.sin(2 * np.pi * x) * np.sin(2 * np.pi * y) + 0.02 * np.cos(5 * x + 3 * y))
modifier = high.modifiers.new("subdivision", "SUBSURF")
modifier.levels = modifier.render_levels = 2
for o in (low, high):
    o.location = (0.3, -0.2, 0.5)
    o.rotation_euler = (0.4, -0.3, math.radians(30))
bpy.context.view_layer.update()

bake = scene.render.bake
bake.cage_extrusion, bake.max_ray_distance, bake.margin = 0.15, 0.3, 4
report = {"size": size, "high_triangles": 96 * 96 * 16 * 2}


def call(**kwargs):
    try:
        return bpy.ops.object.bumpbake_selected_to_active(**kwargs), None
    except RuntimeError as e:
        return {"CANCELLED"}, str(e)


# The refusals: no active object; nothing selected beside it.
bpy.ops.object.select_all(action="DESELECT")
bpy.context.view_layer.objects.active = None
report["no_active"] = call()[1]
low.select_set(True)
bpy.context.view_layer.objects.active = low
report["nothing_selected"] = call()[1]

high.select_set(True)
t0 = time.perf_counter()
result, error = call(maps={"NORMAL", "AO"}, width=size, height=size, ao_rays=16)
report["ours_normals_and_ao_s"] = time.perf_counter() - t0
assert result == {"FINISHED"}, (result, error)


def vectors(img):
    px = np.asarray(img.pixels[:], dtype=np.float64).reshape(size, size, 4)[..., :3] * 2 - 1
    return px / np.linalg.norm(px, axis=-1, keepdims=True)


def bake_target(obj, name):
    """A float Non-Color image, the active Image Texture node of obj's only material: where
    Cycles' bake of obj goes."""
    img = bpy.data.images.new(name, size, size, alpha=False, float_buffer=True, is_data=True)
    img.colorspace_settings.name = "Non-Color"
    mat = bpy.data.materials.new(f"bake_{name}")
    mat.use_nodes = True
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    mat.node_tree.nodes.active = tex
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    return img


mine = vectors(bpy.data.images["low_normals"])
report["ao_mean"] = float(np.asarray(bpy.data.images["low_ao"].pixels[:]).reshape(-1, 4)[:, 0].mean())

# Cycles' own bake of the same objects into a float image.
image = bake_target(low, "cycles")
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 1
scene.cycles.use_denoising = False
t0 = time.perf_counter()
bpy.ops.object.bake(type="NORMAL", normal_space="TANGENT", use_selected_to_active=True, cage_extrusion=0.15, max_ray_distance=0.3, margin=4)
report["cycles_bake_s"] = time.perf_counter() - t0
cycles = vectors(image)
angles = np.degrees(np.arccos(np.clip((mine * cycles).sum(-1), -1, 1)))
report["mean_deg"] = float(angles.mean())
report["p99_deg"] = float(np.percentile(angles, 99))
report["max_deg"] = float(angles.max())
# How far the map is from flat: what the agreement is measured against.
report["detail_deg"] = float(np.degrees(np.arccos(np.clip(cycles[..., 2], -1, 1))).mean())

# With an active Image Texture node, the operator bakes into its image, as Blender's bake does.
t0 = time.perf_counter()
result, error = call(maps={"NORMAL"})
report["ours_s"] = time.perf_counter() - t0
report["into_node_image"] = result == {"FINISHED"} and bool(np.abs(vectors(image) - mine).max() < 1e-6)


def against_cycles(name, low_obj, high_obj, extrusion, reach):
    """The operator's tangent map of low_obj from high_obj against Cycles' own, over the texels
    the low mesh covers (unpadded, margin 0: the operator leaves the others exactly flat), into
    report[name]."""
    bake.cage_extrusion, bake.max_ray_distance, bake.margin = extrusion, reach, 0
    bpy.ops.object.select_all(action="DESELECT")
    high_obj.select_set(True)
    low_obj.select_set(True)
    bpy.context.view_layer.objects.active = low_obj
    t0 = time.perf_counter()
    result, error = call(maps={"NORMAL"}, width=size, height=size)
    took = time.perf_counter() - t0
    assert result == {"FINISHED"}, (name, result, error)
    ours = vectors(bpy.data.images[f"{low_obj.name}_normals"])
    img = bake_target(low_obj, f"cycles_{name}")
    t0 = time.perf_counter()
    bpy.ops.object.bake(type="NORMAL", normal_space="TANGENT", use_selected_to_active=True, cage_extrusion=extrusion, max_ray_distance=reach, margin=0)
    cycles_s = time.perf_counter() - t0
    covered = np.abs(ours - np.array([0.0, 0.0, 1.0])).max(-1) > 1e-6
    theirs = vectors(img)
    angles = np.degrees(np.arccos(np.clip((ours * theirs).sum(-1), -1, 1)))[covered]
    report[name] = {
        "texels": int(covered.sum()),
        "mean_deg": float(angles.mean()),
        "p99_deg": float(np.percentile(angles, 99)),
        "detail_deg": float(np.degrees(np.arccos(np.clip(theirs[..., 2], -1, 1)))[covered].mean()),
        "ours_s": took,
        "cycles_bake_s": cycles_s,
    }


def shaded(obj, smooth):
    for p in obj.data.polygons:
        p.use_smooth = smooth
    return obj


# A curved low mesh: a coarse UV sphere over a displaced fine one, away from the plane.
bpy.ops.mesh.primitive_uv_sphere_add(segments=12, ring_count=6, radius=1.0, location=(4.0, 0.0, 0.0))
sphere_low = shaded(bpy.context.active_object, True)
sphere_low.name = "sphere_low"
bpy.ops.mesh.primitive_uv_sphere_add(segments=96, ring_count=48, radius=1.0, location=(4.0, 0.0, 0.0))
sphere_high = shaded(bpy.context.active_object, True)
clouds = bpy.data.textures.new("bumps", "CLOUDS")
clouds.noise_scale = 0.3
bumps = sphere_high.modifiers.new("bumps", "DISPLACE")
bumps.texture, bumps.strength, bumps.mid_level = clouds, 0.05, 0.5
against_cycles("curved", sphere_low, sphere_high, 0.15, 0.3)

# A hard-edged game mesh: a flat-shaded cube (split normals at every edge) over its bevel.
bpy.ops.mesh.primitive_cube_add(size=1.6, location=(-4.0, 0.0, 0.0))
cube_low = shaded(bpy.context.active_object, False)
cube_low.name = "cube_low"
bpy.ops.mesh.primitive_cube_add(size=1.6, location=(-4.0, 0.0, 0.0))
cube_high = bpy.context.active_object
bevel = cube_high.modifiers.new("bevel", "BEVEL")
bevel.width, bevel.segments = 0.1, 6
sub = cube_high.modifiers.new("subdivision", "SUBSURF")
sub.levels = sub.render_levels = 2
shaded(cube_high, True)
bpy.context.view_layer.update()
against_cycles("hard_edged", cube_low, cube_high, 0.15, 0.3)
with open(out_path, "w") as f:
    json.dump(report, f)
print("bumpbake blender transfer test:", json.dumps(report))
