# The realistic pair of `bumpbake bench --transfer` (docs/transfer.md): a sculpt over its game
# mesh, made from Blender's own Suzanne.
#
#   blender -b --factory-startup -noaudio --python-exit-code 1 -P bench/make_realistic.py -- LOW.obj HIGH.ply
#
# HIGH: Suzanne cut twice, subdivided three levels and displaced along its normals by a
# clouds texture (about 0.5 M triangles, smooth shading). LOW: Suzanne subdivided once and
# decimated to about 1.5 k triangles, its UVs from Smart UV Project (islands at 66°, as
# artists unwrap a game mesh), smooth shading. Both are written as they are in Blender's
# space (no axis conversion), the low mesh with its normals and UVs, the high with its normals.
import sys

import bpy

low_path, high_path = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)


def apply_all(obj):
    bpy.context.view_layer.objects.active = obj
    for m in list(obj.modifiers):
        bpy.ops.object.modifier_apply(modifier=m.name)


def only(obj):
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


bpy.ops.mesh.primitive_monkey_add(size=2.0)
high = bpy.context.active_object
high.name = "suzanne_high"
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="SELECT")
bpy.ops.mesh.subdivide(number_cuts=2)
bpy.ops.object.mode_set(mode="OBJECT")
sub = high.modifiers.new("subdivision", "SUBSURF")
sub.levels = sub.render_levels = 3
clouds = bpy.data.textures.new("sculpt", "CLOUDS")
clouds.noise_scale = 0.12
clouds.noise_depth = 3
disp = high.modifiers.new("sculpt", "DISPLACE")
disp.texture = clouds
disp.texture_coords = "LOCAL"
disp.strength = 0.04
disp.mid_level = 0.5
high.modifiers.new("triangles", "TRIANGULATE")
apply_all(high)
for p in high.data.polygons:
    p.use_smooth = True

bpy.ops.mesh.primitive_monkey_add(size=2.0)
low = bpy.context.active_object
low.name = "suzanne_low"
sub = low.modifiers.new("subdivision", "SUBSURF")
sub.levels = sub.render_levels = 1
dec = low.modifiers.new("decimate", "DECIMATE")
dec.ratio = 0.4
low.modifiers.new("triangles", "TRIANGULATE")
apply_all(low)
for p in low.data.polygons:
    p.use_smooth = True
only(low)
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="SELECT")
bpy.ops.uv.smart_project(angle_limit=1.15192, island_margin=0.01)
bpy.ops.object.mode_set(mode="OBJECT")

only(low)
bpy.ops.wm.obj_export(filepath=low_path, export_selected_objects=True, forward_axis="Y", up_axis="Z", export_materials=False,
                      export_normals=True, export_uv=True, apply_modifiers=True)
only(high)
bpy.ops.export_mesh.ply(filepath=high_path, use_selection=True, use_normals=True, use_uv_coords=False, use_colors=False,
                        axis_forward="Y", axis_up="Z")
print("REALISTIC", len(low.data.polygons), "low triangles,", len(high.data.polygons), "high triangles")
