"""Runs inside `blender --background --factory-startup --python contrib/blender/blender_test.py
-- HEIGHTS.png OUT.png STRENGTH KERNEL GREEN WRAP`: loads the height map into Blender, enables
the add-on, runs its operator on the image, and saves the normal map through Blender as an
8-bit PNG (python/tests/test_blender.py compares it with the CLI's)."""

import sys

import addon_utils
import bpy

heights, out, strength, kernel, green, wrap = sys.argv[sys.argv.index("--") + 1 :]
addon_utils.enable("bumpbake_normal", default_set=True)
image = bpy.data.images.load(heights)
image.colorspace_settings.name = "Non-Color"  # heights are data: no sRGB decode
result = bpy.ops.image.bumpbake_normal_map(image_name=image.name, strength=float(strength), kernel=kernel, green=green, wrap=wrap)
assert result == {"FINISHED"}, result
normal = bpy.data.images[f"{image.name}_normal"]
normal.file_format = "PNG"
normal.filepath_raw = out
normal.save()
print("bumpbake blender test: wrote", out)
