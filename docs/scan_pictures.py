"""Renders docs/transfer.md's scanned pair (and, run by Python as `docs/scan_pictures.py --sheet
DIR OUT.png`, puts DIR's albedo, colour, material ID and UV island maps side by side): inside `blender -b SCENE.blend --python-exit-code 1
-P docs/scan_pictures.py -- ALBEDO.png NORMALS.png OUT.png` (SCENE.blend from
bench/make_scan.py), the high mesh with its own textures on the left, and on the right its low
mesh shaded by what `bumpbake transfer` baked from it: the reprojected albedo as its Base Color
and the tangent-space normal map (Cycles, 64 samples, one sun and a grey world)."""

import math
import sys

if sys.argv[1:2] == ["--sheet"]:
    from PIL import Image

    folder, out = sys.argv[2:4]
    maps = [Image.open(f"{folder}/{m}.png").convert("RGB").resize((240, 240), Image.LANCZOS) for m in ("albedo", "color", "mid", "islands")]
    sheet = Image.new("RGB", (4 * 250 - 10, 240), (255, 255, 255))
    for k, m in enumerate(maps):
        sheet.paste(m, (250 * k, 0))
    sheet.save(out)
    sys.exit(0)

import bpy

albedo_path, normals_path, out_path = sys.argv[sys.argv.index("--") + 1 :][:3]
scene = bpy.context.scene
high, low = bpy.data.objects["scan_high"], bpy.data.objects["scan_low"]
low.location.x, high.location.x = 1.5, -1.5
low.data.materials.clear()
mat = bpy.data.materials.new("baked")
mat.use_nodes = True
nodes, links = mat.node_tree.nodes, mat.node_tree.links
bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
bsdf.inputs["Roughness"].default_value = 0.8
albedo = nodes.new("ShaderNodeTexImage")
albedo.image = bpy.data.images.load(albedo_path)
links.new(albedo.outputs["Color"], bsdf.inputs["Base Color"])
normal = nodes.new("ShaderNodeTexImage")
normal.image = bpy.data.images.load(normals_path)
normal.image.colorspace_settings.name = "Non-Color"
node = nodes.new("ShaderNodeNormalMap")
links.new(normal.outputs["Color"], node.inputs["Color"])
links.new(node.outputs["Normal"], bsdf.inputs["Normal"])
low.data.materials.append(mat)
for m in high.data.materials:
    b = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    b.inputs["Roughness"].default_value = 0.8

cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
scene.collection.objects.link(cam)
cam.location = (0.0, -8.6, 0.6)
cam.rotation_euler = (math.radians(86), 0.0, 0.0)
cam.data.lens = 50
scene.camera = cam
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 4.0
sun.rotation_euler = (math.radians(50), math.radians(20), math.radians(-30))
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("grey")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.25, 0.25, 0.27, 1.0)
scene.world = world
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 64
scene.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y = 960, 440
scene.render.filepath = out_path
bpy.ops.render.render(write_still=True)
print("wrote", out_path)
