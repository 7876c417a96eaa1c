# The peer of `bumpbake bench --transfer`: Blender's own high-to-low bake of the same pair,
# Cycles on the CPU (Embree), "Selected to Active", tangent-space normals.
#
#   blender -b --factory-startup -noaudio --python-exit-code 1 -P bench/blender_transfer.py -- \
#       LOW.obj HIGH.ply OUT.png SIZE SAMPLES FRONT BACK MARGIN [TANGENT|OBJECT|AO DISTANCE]
#
# SIZE is W or WxH. AO bakes Cycles' ambient occlusion instead, SAMPLES rays a texel (one AO
# ray a sample) reaching DISTANCE (the world's AO distance), the low mesh hidden from the rays.
#
# cage_extrusion = FRONT and max_ray_distance = FRONT + BACK: rays start FRONT out along the low
# normal and reach BACK past the surface, as bumpbake's --ray-front/--ray-back. Denoising is off
# (Debian's Blender has no OpenImageDenoise; with it on, a bake writes zeros). Prints one line,
# "BENCH {json}", with the import and bake times apart: Blender's Python PLY import is slow.
import json
import sys
import time

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
low_path, high_path, out_path, size, samples, front, back, margin = args[:8]
space = args[8] if len(args) > 8 else "TANGENT"
ao_distance = float(args[9]) if space == "AO" else 0.0
width, height = (int(v) for v in size.split("x")) if "x" in size else (int(size), int(size))
samples, margin = int(samples), int(margin)
front, back = float(front), float(back)

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene

t0 = time.perf_counter()
# Both files as they are: no axis conversion (Blender's OBJ import turns Y-up into Z-up by default).
if hasattr(bpy.ops.wm, "obj_import"):
    bpy.ops.wm.obj_import(filepath=low_path, forward_axis="Y", up_axis="Z")
else:
    bpy.ops.import_scene.obj(filepath=low_path, axis_forward="Y", axis_up="Z")
low = bpy.context.selected_objects[0]
t1 = time.perf_counter()
bpy.ops.import_mesh.ply(filepath=high_path)
high = bpy.context.selected_objects[0]
t2 = time.perf_counter()
# Smooth shading: the files' vertex normals, interpolated, as bumpbake's. Blender uses a mesh's
# custom (imported) normals only with auto smooth on; without it, it makes its own, which on a
# coarse UV sphere lean several degrees off the file's.
for o in (low, high):
    for p in o.data.polygons:
        p.use_smooth = True
    o.data.use_auto_smooth = True
    o.data.auto_smooth_angle = 3.14159
custom = [o.data.has_custom_normals for o in (low, high)]

image = bpy.data.images.new("transfer", width, height, alpha=False, float_buffer=False, is_data=True)
image.colorspace_settings.name = "Non-Color"
material = bpy.data.materials.new("bake")
material.use_nodes = True
node = material.node_tree.nodes.new("ShaderNodeTexImage")
node.image = image
material.node_tree.nodes.active = node
low.data.materials.clear()
low.data.materials.append(material)

scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = samples
scene.cycles.use_denoising = False
scene.render.bake.use_selected_to_active = True
scene.render.bake.cage_extrusion = front
scene.render.bake.max_ray_distance = front + back
scene.render.bake.margin = margin

bpy.ops.object.select_all(action="DESELECT")
high.select_set(True)
low.select_set(True)
bpy.context.view_layer.objects.active = low
t3 = time.perf_counter()
if space == "AO":
    if scene.world is None:
        scene.world = bpy.data.worlds.new("world")
    scene.world.light_settings.distance = ao_distance
    for flag in ("visible_diffuse", "visible_glossy", "visible_transmission", "visible_volume_scatter", "visible_shadow"):
        setattr(low, flag, False)
    bpy.ops.object.bake(type="AO", use_selected_to_active=True, cage_extrusion=front, max_ray_distance=front + back, margin=margin)
else:
    bpy.ops.object.bake(type="NORMAL", normal_space=space, use_selected_to_active=True,
                        cage_extrusion=front, max_ray_distance=front + back, margin=margin)
t4 = time.perf_counter()
image.filepath_raw = out_path
image.file_format = "PNG"
image.save()
t5 = time.perf_counter()
print("BENCH " + json.dumps({
    "blender": bpy.app.version_string,
    "import_low_s": t1 - t0,
    "import_high_s": t2 - t1,
    "bake_s": t4 - t3,
    "save_s": t5 - t4,
    "high_triangles": sum(len(p.vertices) - 2 for p in high.data.polygons),
    "custom_normals": custom,
}))
