# The scanned pair of `bumpbake bench --transfer`'s carried maps and of docs/transfer.md: a high
# mesh as photogrammetry exports it (its own UV atlas, two materials each with its colour
# texture, vertex colours), over its decimated game mesh, made from Blender's own Suzanne.
#
#   blender -b --factory-startup -noaudio --python-exit-code 1 -P bench/make_scan.py -- LOW.obj HIGH.glb [TEXTURE_SIDE [CYCLES.exr SIZE DISTANCE [SCENE.blend]]]
#
# HIGH: Suzanne cut twice, subdivided two levels and displaced by a clouds texture (about 0.14 M
# triangles), unwrapped by Smart UV Project before the subdivision; its faces left of x = 0 take the material
# scan_left, the others scan_right, each with a TEXTURE_SIDE² (default 2048) texture: a
# procedural "stone and lichen" colour of the object's coordinates baked by Cycles (emission)
# through the UVs, as a scan's photos are projected into its atlas. Its vertex colours are the
# same colour at the vertices. Written as binary glTF, in Blender's axes (+Z up), with its
# textures and COLOR_0. LOW: Suzanne subdivided once, decimated to about 1.5 k triangles, Smart UV
# Project, as OBJ with its normals and UVs. With CYCLES.exr: Cycles' Selected to Active diffuse
# colour bake (colour pass only) of HIGH into LOW at SIZE², cage extrusion DISTANCE (a fraction of
# the high mesh's bounding-box diagonal, printed in units) and max ray distance twice that,
# margin 0, as a float EXR (what bumpbake's --albedo is held to; Debian's
# Blender 3.4 cannot import glTF with its numpy, so the pair is baked where it is made). With
# SCENE.blend the scene is saved too (docs/scan_pictures.py renders it).
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from suzanne import game_mesh, only, sculpt, unwrap  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
low_path, high_path = args[:2]
side = int(args[2]) if len(args) > 2 else 2048
cycles_path, cycles_size, distance = (args[3], int(args[4]), float(args[5])) if len(args) > 5 else (None, 0, 0.0)
blend_path = args[6] if len(args) > 6 else None
bpy.ops.wm.read_factory_settings(use_empty=True)
# The atlas is unwrapped before the sculpt, as a scan's is made on its smooth reconstruction:
# large islands that the subdivision and the displacement carry along.
high = sculpt("scan_high", 2, before=lambda obj: unwrap(obj, 0.004))

def stone(x, y, z):
    """The scan's colour at object coordinates (linear RGB): grey-brown stone, veined, with
    green-yellow lichen patches."""
    vein = (0.5 + 0.5 * np.sin(9.0 * x + 4.0 * np.sin(3.0 * y) + 2.0 * z)) ** 3
    base = np.stack([0.42 - 0.30 * vein, 0.36 - 0.27 * vein, 0.30 - 0.23 * vein], -1)
    patch = np.clip(1.5 * np.sin(5.0 * x + 1.3) * np.sin(4.0 * y - 0.7) * np.cos(3.0 * z + 0.4) - 0.2, 0.0, 1.0)[..., None]
    lichen = np.array([0.30, 0.45, 0.04])
    return base * (1 - patch) + lichen * patch


# The materials: an emission of the same colour, written as a node group of math nodes would be
# slow to build, so the colour is painted per vertex and each texture baked from it.
mesh = high.data
co = np.empty(len(mesh.vertices) * 3, np.float32)
mesh.vertices.foreach_get("co", co)
co = co.reshape(-1, 3)
colour = np.concatenate([stone(co[:, 0], co[:, 1], co[:, 2]), np.ones((len(co), 1))], -1).astype(np.float32)
attr = mesh.color_attributes.new("scan", "FLOAT_COLOR", "POINT")
attr.data.foreach_set("color", colour.ravel())
mesh.color_attributes.active_color = attr

images = []
for name in ("scan_left", "scan_right"):
    image = bpy.data.images.new(name, side, side)
    images.append(image)
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    emit = nodes.new("ShaderNodeEmission")
    attribute = nodes.new("ShaderNodeVertexColor")
    attribute.layer_name = "scan"
    links.new(attribute.outputs["Color"], emit.inputs["Color"])
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    nodes.active = tex
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    links.new(emit.outputs["Emission"], output.inputs["Surface"])
    mesh.materials.append(mat)
centres = np.empty(len(mesh.polygons) * 3, np.float32)
mesh.polygons.foreach_get("center", centres)
mesh.polygons.foreach_set("material_index", (centres.reshape(-1, 3)[:, 0] >= 0).astype(np.int32))

scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 1
scene.cycles.use_denoising = False
only(high)
bpy.ops.object.bake(type="EMIT", margin=8)
# Then each material shows its texture as its Base Color, as a scan's material does.
for mat, image in zip(mesh.materials, images):
    image.pack()
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    tex = next(n for n in nodes if n.type == "TEX_IMAGE")
    links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    links.new(bsdf.outputs["BSDF"], next(n for n in nodes if n.type == "OUTPUT_MATERIAL").inputs["Surface"])

low = game_mesh("scan_low")

only(low)
bpy.ops.wm.obj_export(filepath=low_path, export_selected_objects=True, forward_axis="Y", up_axis="Z", export_materials=False,
                      export_normals=True, export_uv=True, apply_modifiers=True)
only(high)
bpy.ops.export_scene.gltf(filepath=high_path, export_format="GLB", use_selection=True, export_yup=False, export_colors=True,
                          export_materials="EXPORT", export_normals=True, export_texcoords=True, export_apply=True)
if cycles_path:
    import time

    target = bpy.data.images.new("cycles", cycles_size, cycles_size, float_buffer=True)
    mat = bpy.data.materials.new("bake")
    mat.use_nodes = True
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = target
    mat.node_tree.nodes.active = node
    low.data.materials.append(mat)
    bpy.ops.object.select_all(action="DESELECT")
    high.select_set(True)
    low.select_set(True)
    bpy.context.view_layer.objects.active = low
    co = np.empty(len(high.data.vertices) * 3, np.float32)
    high.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    distance *= float(np.linalg.norm(co.max(0) - co.min(0)))
    print("DISTANCE", distance)
    t0 = time.perf_counter()
    bpy.ops.object.bake(type="DIFFUSE", pass_filter={"COLOR"}, use_selected_to_active=True, cage_extrusion=distance, max_ray_distance=2 * distance, margin=0)
    print("CYCLES_BAKE_S", time.perf_counter() - t0)
    # Saved as data: a colour image's save would apply the display transform (sRGB).
    target.colorspace_settings.is_data = True
    target.filepath_raw = cycles_path
    target.file_format = "OPEN_EXR"
    target.save()
if blend_path:
    import os

    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(blend_path))
print("SCAN", len(low.data.polygons), "low triangles,", len(high.data.polygons), "high triangles,", side, "textures")
