# The Suzanne pairs of bench/make_realistic.py and bench/make_scan.py, made alike inside Blender:
# the sculpt (Suzanne cut twice, subdivided, displaced along its normals by a clouds texture,
# smooth, triangulated) and its game mesh (subdivided once, decimated, Smart UV Project).
import bpy


def apply_all(obj):
    bpy.context.view_layer.objects.active = obj
    for m in list(obj.modifiers):
        bpy.ops.object.modifier_apply(modifier=m.name)


def only(obj):
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj


def unwrap(obj, margin):
    """Smart UV Project, islands at 66°, as artists unwrap a game mesh."""
    only(obj)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=1.15192, island_margin=margin)
    bpy.ops.object.mode_set(mode="OBJECT")


def sculpt(name, levels, before=None):
    """Suzanne cut twice, subdivided `levels` levels and displaced (strength 0.04, clouds 0.12,
    depth 3), triangulated and smooth; `before(obj)` runs on the cut mesh before the modifiers."""
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = name
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.mesh.subdivide(number_cuts=2)
    bpy.ops.object.mode_set(mode="OBJECT")
    if before is not None:
        before(obj)
    sub = obj.modifiers.new("subdivision", "SUBSURF")
    sub.levels = sub.render_levels = levels
    clouds = bpy.data.textures.new("sculpt", "CLOUDS")
    clouds.noise_scale = 0.12
    clouds.noise_depth = 3
    disp = obj.modifiers.new("sculpt", "DISPLACE")
    disp.texture = clouds
    disp.texture_coords = "LOCAL"
    disp.strength = 0.04
    disp.mid_level = 0.5
    obj.modifiers.new("triangles", "TRIANGULATE")
    apply_all(obj)
    for p in obj.data.polygons:
        p.use_smooth = True
    return obj


def game_mesh(name):
    """Suzanne subdivided once, decimated to 40 % (about 1.5 k triangles), triangulated, smooth,
    unwrapped by Smart UV Project."""
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = name
    sub = obj.modifiers.new("subdivision", "SUBSURF")
    sub.levels = sub.render_levels = 1
    dec = obj.modifiers.new("decimate", "DECIMATE")
    dec.ratio = 0.4
    obj.modifiers.new("triangles", "TRIANGULATE")
    apply_all(obj)
    for p in obj.data.polygons:
        p.use_smooth = True
    unwrap(obj, 0.01)
    return obj
