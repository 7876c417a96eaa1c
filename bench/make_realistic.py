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
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from suzanne import game_mesh, only, sculpt  # noqa: E402

low_path, high_path = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)
high = sculpt("suzanne_high", 3)
low = game_mesh("suzanne_low")

only(low)
bpy.ops.wm.obj_export(filepath=low_path, export_selected_objects=True, forward_axis="Y", up_axis="Z", export_materials=False,
                      export_normals=True, export_uv=True, apply_modifiers=True)
only(high)
bpy.ops.export_mesh.ply(filepath=high_path, use_selection=True, use_normals=True, use_uv_coords=False, use_colors=False,
                        axis_forward="Y", axis_up="Z")
print("REALISTIC", len(low.data.polygons), "low triangles,", len(high.data.polygons), "high triangles")
