"""Object > Bake Selected to Active (bumpbake): the active object is the low mesh, the other
selected ones the high; both evaluated with their modifiers, in world space, passed to
`bumpbake.Baker.transfer` as arrays (no files in between), and the maps written into Blender
images. The low mesh's frame is Blender's own: its loop normals and MikkTSpace tangents
(`Mesh.calc_tangents`), as Cycles' tangent-space bake uses them. What the high objects carry
goes too: their active colour attribute, their UVs, and each material slot's Principled BSDF
Base Color (its Image Texture's pixels, or its value), for the colour, base colour, ID and
curvature maps."""

import time

import bpy
import numpy as np

MAPS = [
    ("NORMAL", "Normal", "the high mesh's normals in the low mesh's frame"),
    ("AO", "Ambient occlusion", "the unoccluded fraction of the AO rays"),
    ("THICKNESS", "Thickness", "the mean distance through the high mesh, over [0, distance]"),
    ("BENT", "Bent normals", "the mean unoccluded direction"),
    ("COLOR", "Color attribute", "the high objects' active colour attribute at the hits"),
    ("ALBEDO", "Base color", "the Principled BSDF's Base Color: its image through the high object's UVs, or its value"),
    ("MATERIAL_ID", "Material ID", "one flat colour per material"),
    ("OBJECT_ID", "Object ID", "one flat colour per high object"),
    ("CURVATURE", "Curvature", "the high mesh's mean curvature, 0.5 flat, over [-K, K] (K in the report)"),
]
OUTPUT = {
    "NORMAL": "normals",
    "AO": "ao",
    "THICKNESS": "thickness",
    "BENT": "bent_normals",
    "COLOR": "color",
    "ALBEDO": "albedo",
    "MATERIAL_ID": "material_id",
    "OBJECT_ID": "object_id",
    "CURVATURE": "curvature",
}
# Maps whose values are colours (a float image in linear light), not data.
COLOURS = {"COLOR", "ALBEDO", "MATERIAL_ID", "OBJECT_ID"}


def srgb_encode(v):
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def base_color(material):
    """A material's Base Color as `Baker.transfer` takes it: (factor, texture or None), the
    texture an (H, W, 4) float array of sRGB values, its top row first."""
    if material is None or not material.use_nodes:
        return [0.8, 0.8, 0.8, 1.0], None
    node = next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if node is None:
        return list(material.diffuse_color), None
    socket = node.inputs["Base Color"]
    link = socket.links[0] if socket.is_linked else None
    if link is not None and link.from_node.type == "TEX_IMAGE" and link.from_node.image is not None:
        image = link.from_node.image
        w, h = image.size
        px = np.empty(w * h * 4, np.float32)
        image.pixels.foreach_get(px)
        px = px.reshape(h, w, 4)[::-1]
        # Byte sRGB images hold their codes; float and non-colour ones linear values.
        if image.is_float or image.colorspace_settings.name != "sRGB":
            px = np.concatenate([srgb_encode(px[..., :3]), px[..., 3:]], -1)
        return [1.0, 1.0, 1.0, 1.0], np.ascontiguousarray(px, dtype=np.float32)
    return list(socket.default_value), None


def carried_arrays(obj, mesh, vertex, out):
    """Adds what `obj`'s evaluated `mesh` carries to its corner arrays `out`: the active colour
    attribute (linear), the active render UV map, each triangle's material and the materials'
    base colours."""
    loops = len(mesh.loops)
    attr = mesh.color_attributes.active_color if hasattr(mesh, "color_attributes") else None
    if attr is not None:
        c = np.empty(len(attr.data) * 4, np.float32)
        attr.data.foreach_get("color", c)
        c = c.reshape(-1, 4)
        out["colors"] = c[vertex] if attr.domain == "POINT" else c
    layer = next((u for u in mesh.uv_layers if u.active_render), mesh.uv_layers.active)
    if layer is not None:
        uv = np.empty(loops * 2, np.float32)
        layer.data.foreach_get("uv", uv)
        out["uvs"] = uv.reshape(-1, 2)
    index = np.empty(len(mesh.loop_triangles), np.int32)
    mesh.loop_triangles.foreach_get("material_index", index)
    slots = [s.material for s in obj.material_slots] or [None]
    materials = []
    for k, m in enumerate(slots):
        factor, texture = base_color(m)
        entry = {"name": m.name if m is not None else f"{obj.name} slot {k}", "base_color": factor}
        if texture is not None:
            entry["textures"] = {"base_color": texture}
        materials.append(entry)
    out["materials"] = materials
    out["material_ids"] = np.clip(index, 0, len(materials) - 1)


def mesh_arrays(obj, depsgraph, frame, carried=False):
    """`obj` evaluated (modifiers applied) as the dict `Baker.transfer` takes: one vertex per
    corner (loop), so split normals, UV seams and tangents stay exact (a high mesh smooth
    everywhere keeps its shared vertices, unless it is `carried`); positions, normals and
    tangents carried to world space. `frame` adds the UVs and tangents (the low mesh),
    `carried` the high mesh's colours, UVs and materials."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        mesh.calc_loop_triangles()
        if not frame and not carried and smooth_everywhere(mesh):
            return vertex_arrays(obj, mesh)
        if frame:
            if not mesh.uv_layers:
                raise ValueError(f"{obj.name} has no UV map to bake into")
            mesh.calc_tangents(uvmap=mesh.uv_layers.active.name)
        else:
            mesh.calc_normals_split()
        loops = len(mesh.loops)
        co = np.empty(len(mesh.vertices) * 3, np.float32)
        mesh.vertices.foreach_get("co", co)
        vertex = np.empty(loops, np.int32)
        mesh.loops.foreach_get("vertex_index", vertex)
        normals = np.empty(loops * 3, np.float32)
        mesh.loops.foreach_get("normal", normals)
        tris = np.empty(len(mesh.loop_triangles) * 3, np.int32)
        mesh.loop_triangles.foreach_get("loops", tris)
        m = np.array(obj.matrix_world, dtype=np.float64)
        linear, offset = m[:3, :3], m[:3, 3]
        to_world_normal = np.linalg.inv(linear).T
        unit = lambda v: v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-30)
        out = {
            "name": obj.name,
            "positions": (co.reshape(-1, 3)[vertex] @ linear.T + offset).astype(np.float32),
            "normals": unit(normals.reshape(-1, 3) @ to_world_normal.T).astype(np.float32),
            "indices": tris.reshape(-1, 3).astype(np.uint32),
        }
        if frame:
            uv = np.empty(loops * 2, np.float32)
            mesh.uv_layers.active.data.foreach_get("uv", uv)
            tangent = np.empty(loops * 3, np.float32)
            mesh.loops.foreach_get("tangent", tangent)
            sign = np.empty(loops, np.float32)
            mesh.loops.foreach_get("bitangent_sign", sign)
            # A mirroring transform flips the frame's handedness.
            sign *= np.sign(np.linalg.det(linear)) or 1.0
            t = unit(tangent.reshape(-1, 3) @ linear.T)
            out["uvs"] = uv.reshape(-1, 2)
            out["tangents"] = np.concatenate([t, sign[:, None]], axis=1).astype(np.float32)
        if carried:
            carried_arrays(obj, mesh, vertex, out)
        return out
    finally:
        evaluated.to_mesh_clear()


def smooth_everywhere(mesh):
    """Whether every corner's normal is its vertex's: all faces smooth, no auto smooth
    splitting them, no custom normals."""
    if mesh.use_auto_smooth or mesh.has_custom_normals:
        return False
    smooth = np.empty(len(mesh.polygons), bool)
    mesh.polygons.foreach_get("use_smooth", smooth)
    return bool(smooth.all())


def vertex_arrays(obj, mesh):
    """A smooth high mesh as shared vertices (a sixth of the corners' data for a quad mesh)."""
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    normals = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("normal", normals)
    tris = np.empty(len(mesh.loop_triangles) * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", tris)
    m = np.array(obj.matrix_world, dtype=np.float64)
    linear, offset = m[:3, :3], m[:3, 3]
    n = normals.reshape(-1, 3) @ np.linalg.inv(linear)
    return {
        "name": obj.name,
        "positions": (co.reshape(-1, 3) @ linear.T + offset).astype(np.float32),
        "normals": (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)).astype(np.float32),
        "indices": tris.reshape(-1, 3).astype(np.uint32),
    }


def target_image(low):
    """The image the bake writes: the low material's active Image Texture node's (as
    Blender's own bake), else None (new images of `size`)."""
    material = low.active_material
    if material is None or not material.use_nodes:
        return None
    node = material.node_tree.nodes.active
    if node is not None and node.bl_idname == "ShaderNodeTexImage" and node.image is not None:
        return node.image
    return None


def write_image(name, values, into=None, colour=False):
    """(H, W), (H, W, 3) or (H, W, 4) values, row 0 at the top, into a float image (a new one
    named `name`, or `into`): normals as n * 0.5 + 0.5 and gray maps in every colour channel of
    a Non-Color image, or with `colour` linear colours as they are."""
    h, w = values.shape[:2]
    image = into
    if image is None or tuple(image.size) != (w, h):
        image = bpy.data.images.get(name)
        if image is None or tuple(image.size) != (w, h):
            image = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=True, is_data=not colour)
    image.colorspace_settings.name = "Linear" if colour else "Non-Color"
    rgba = np.ones((h, w, 4), dtype=np.float32)
    if colour:
        rgba[..., : values.shape[2]] = values if values.ndim == 3 else values[..., None]
    else:
        rgba[..., :3] = values * 0.5 + 0.5 if values.ndim == 3 else values[..., None]
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())
    image.update()
    return image


def bbox_diagonal(meshes):
    p = np.concatenate([m["positions"] for m in meshes])
    return float(np.linalg.norm(p.max(0) - p.min(0)))


class BUMPBAKE_OT_selected_to_active(bpy.types.Operator):
    """Bake the selected objects onto the active object's UV layout with bumpbake's ray queries"""

    bl_idname = "object.bumpbake_selected_to_active"
    bl_label = "Bake Selected to Active (bumpbake)"
    bl_options = {"REGISTER"}

    maps: bpy.props.EnumProperty(name="Maps", items=MAPS, options={"ENUM_FLAG"}, default={"NORMAL"})
    width: bpy.props.IntProperty(name="Width", description="Without an active Image Texture node", default=1024, min=1, max=16384)
    height: bpy.props.IntProperty(name="Height", description="Without an active Image Texture node", default=1024, min=1, max=16384)
    space: bpy.props.EnumProperty(name="Space", items=[("TANGENT", "Tangent", ""), ("OBJECT", "Object", "")], default="TANGENT")
    samples: bpy.props.EnumProperty(name="Samples", items=[(str(n), str(n), f"{n} rays a texel") for n in (1, 4, 9, 16, 64)], default="1")
    # Cycles casts along the low mesh's own (split) normals and counts a hit on either side of a
    # face: the operator does the same by default, so its map is Cycles' (docs/transfer.md).
    ray_normals: bpy.props.EnumProperty(
        name="Ray normals",
        items=[("MESH", "Mesh", "along the low mesh's own normals, split at hard edges, as Cycles"), ("AVERAGED", "Averaged", "along the normal averaged over each position: no seam at hard edges")],
        default="MESH",
    )
    backfaces: bpy.props.EnumProperty(
        name="Back faces",
        items=[("HIT", "Hit", "a hit counts from either side of a face, as Cycles"), ("IGNORE", "Ignore", "skip hits whose normal faces away from the ray")],
        default="HIT",
    )
    ao_rays: bpy.props.IntProperty(name="AO rays", default=64, min=1, max=4096)
    ao_distance: bpy.props.FloatProperty(name="AO distance", description="0: 10% of the high mesh's diagonal", default=0.0, min=0.0)
    cage_extrusion: bpy.props.FloatProperty(name="Extrusion", description="-1: the scene's bake setting", default=-1.0, min=-1.0)
    max_ray_distance: bpy.props.FloatProperty(name="Max ray distance", description="-1: the scene's bake setting (0 there: no limit)", default=-1.0, min=-1.0)

    def execute(self, context):
        import bumpbake

        low = context.view_layer.objects.active
        if low is None or low.type != "MESH":
            self.report({"ERROR"}, "no active mesh object: make the low mesh active")
            return {"CANCELLED"}
        highs = [o for o in context.selected_objects if o is not low and o.type == "MESH"]
        if not highs:
            self.report({"ERROR"}, f"nothing selected beside {low.name}: select the high meshes, then the low one last")
            return {"CANCELLED"}
        if not self.maps:
            self.report({"ERROR"}, "no map chosen")
            return {"CANCELLED"}
        bake = context.scene.render.bake
        if bake.use_cage and bake.cage_object is not None:
            self.report({"ERROR"}, "a cage object is not taken yet: use the extrusion (turn Cage off)")
            return {"CANCELLED"}
        t0 = time.perf_counter()
        depsgraph = context.evaluated_depsgraph_get()
        try:
            low_arrays = mesh_arrays(low, depsgraph, frame=True)
            carried = bool(self.maps & {"COLOR", "ALBEDO", "MATERIAL_ID", "OBJECT_ID"})
            high_arrays = [mesh_arrays(o, depsgraph, frame=False, carried=carried) for o in highs]
        except ValueError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        front = bake.cage_extrusion if self.cage_extrusion < 0 else self.cage_extrusion
        reach = bake.max_ray_distance if self.max_ray_distance < 0 else self.max_ray_distance
        # Blender's rays start `extrusion` out and reach `max_ray_distance` from there (0: no
        # limit, here the meshes' diagonal).
        back = reach - front if reach > 0 else bbox_diagonal([low_arrays, *high_arrays])
        target = target_image(low)
        w, h = tuple(target.size) if target is not None and target.size[0] > 0 else (self.width, self.height)
        keys = dict(size=f"{w}x{h}", ray_front=front, ray_back=max(back, 0.0), space=self.space.lower(), samples=int(self.samples), padding=bake.margin)
        # Blender's frame is MikkTSpace's per-pixel one (Cycles' normal map node), the default.
        keys.update(tangent_frame="mikktspace", ray_normals=self.ray_normals.lower(), backfaces=self.backfaces.lower())
        if self.maps & {"AO", "THICKNESS", "BENT"}:
            keys["ao_rays"] = self.ao_rays
            if self.ao_distance > 0:
                keys["ao_distance"] = self.ao_distance
        wanted = [m for m, _, _ in MAPS if m in self.maps]
        t1 = time.perf_counter()
        try:
            from . import baker

            result = baker().transfer(low_arrays, high_arrays, outputs=[OUTPUT[m] for m in wanted], **keys)
        except bumpbake.BumpbakeError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        t2 = time.perf_counter()
        curvature_range = None
        for m in wanted:
            into = target if m == "NORMAL" else None
            values = result[OUTPUT[m]]
            if m == "CURVATURE":
                # Over [-K, K], K the 99th percentile of |H| where it is not 0: 0.5 is flat.
                nonzero = np.abs(values[values != 0])
                curvature_range = float(np.percentile(nonzero, 99)) if nonzero.size else 1.0
                values = np.clip(values / curvature_range * 0.5 + 0.5, 0.0, 1.0)
            write_image(f"{low.name}_{OUTPUT[m]}", values, into, colour=m in COLOURS)
        k = f", curvature over ±{curvature_range:.4g} 1/units" if curvature_range else ""
        self.report({"INFO"}, f"baked {', '.join(OUTPUT[m] for m in wanted)} ({w}x{h}) from {len(highs)} object(s): meshes {t1 - t0:.2f} s, transfer {t2 - t1:.2f} s{k}")
        return {"FINISHED"}


def menu(self, context):
    self.layout.operator(BUMPBAKE_OT_selected_to_active.bl_idname)


def register():
    bpy.utils.register_class(BUMPBAKE_OT_selected_to_active)
    bpy.types.VIEW3D_MT_object.append(menu)


def unregister():
    bpy.types.VIEW3D_MT_object.remove(menu)
    bpy.utils.unregister_class(BUMPBAKE_OT_selected_to_active)
