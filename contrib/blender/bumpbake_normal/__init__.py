"""Blender add-on: bake the active image (a height map) into a new normal-map image with
bumpbake, in process (`bumpbake.Baker.bake` on the image's pixels); and Object > Bake Selected
to Active (bumpbake), the selected meshes into the active one's UV layout by ray queries
(`transfer.py`, `bumpbake.Baker.transfer` on the evaluated meshes' arrays).

Install the wheel where Blender looks for modules, and this folder as an add-on:

    pip install --target ~/.config/blender/3.4/scripts/addons/modules target/wheels/bumpbake-*.whl
    cp -r contrib/blender/bumpbake_normal ~/.config/blender/3.4/scripts/addons/

then enable "bumpbake normal map" in Preferences > Add-ons; the operators are in the Image
Editor's Image menu ("Bake Normal Map (bumpbake)", `bpy.ops.image.bumpbake_normal_map()`) and
the 3D Viewport's Object menu ("Bake Selected to Active (bumpbake)",
`bpy.ops.object.bumpbake_selected_to_active(maps={"NORMAL", "AO"})`).
"""

import bpy
import numpy as np

from . import transfer

bl_info = {
    "name": "bumpbake normal map",
    "author": "bumpbake",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Image Editor > Image > Bake Normal Map (bumpbake); 3D Viewport > Object > Bake Selected to Active (bumpbake)",
    "description": "Bakes height images into normal maps, and high meshes into a low mesh's maps, with bumpbake (Vulkan)",
    "category": "Image",
}

KERNELS = ["forward", "central", "prewitt", "sobel", "scharr", "central4", "smooth5"]

_baker = None


def baker():
    """One bumpbake.Baker for the session: the device opens once."""
    global _baker
    if _baker is None:
        import bumpbake

        _baker = bumpbake.Baker()
    return _baker


def heights_of(image):
    """The image's first channel as an (H, W) float32 array, row 0 at the top (Blender's rows
    run bottom to top)."""
    w, h = image.size
    rgba = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(rgba)
    return np.ascontiguousarray(rgba.reshape(h, w, 4)[::-1, :, 0])


def normal_image(name, normals):
    """A new float image holding (H, W, 3) normals as colours n * 0.5 + 0.5, Non-Color."""
    h, w, _ = normals.shape
    image = bpy.data.images.new(name, width=w, height=h, alpha=False, float_buffer=True, is_data=True)
    image.colorspace_settings.name = "Non-Color"
    rgba = np.ones((h, w, 4), dtype=np.float32)
    rgba[..., :3] = normals * 0.5 + 0.5
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1]).ravel())
    image.update()
    return image


class BUMPBAKE_OT_normal_map(bpy.types.Operator):
    """Bake the active height image into a new normal-map image with bumpbake"""

    bl_idname = "image.bumpbake_normal_map"
    bl_label = "Bake Normal Map (bumpbake)"
    bl_options = {"REGISTER", "UNDO"}

    image_name: bpy.props.StringProperty(name="Image", description="The height image (empty: the Image Editor's)", default="")
    strength: bpy.props.FloatProperty(name="Strength", description="Height units per texel", default=4.0, min=0.0)
    kernel: bpy.props.EnumProperty(name="Kernel", items=[(k, k, "") for k in KERNELS], default="sobel")
    green: bpy.props.EnumProperty(name="Green", items=[("up", "Up (OpenGL)", ""), ("down", "Down (DirectX)", "")], default="up")
    wrap: bpy.props.EnumProperty(
        name="Edges", items=[("clamp", "Clamp", ""), ("repeat", "Repeat (tiling)", ""), ("mirror", "Mirror", "")], default="clamp"
    )

    def source(self, context):
        if self.image_name:
            return bpy.data.images.get(self.image_name)
        space = getattr(context, "space_data", None)
        return getattr(space, "image", None)

    def execute(self, context):
        import bumpbake

        image = self.source(context)
        if image is None or image.size[0] == 0:
            self.report({"ERROR"}, "no height image: open one in the Image Editor or give image_name")
            return {"CANCELLED"}
        try:
            n = baker().bake(heights_of(image), kernel=self.kernel, strength=self.strength, green=self.green, wrap=self.wrap)
        except bumpbake.BumpbakeError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        result = normal_image(f"{image.name}_normal", n)
        space = getattr(context, "space_data", None)
        if getattr(space, "type", None) == "IMAGE_EDITOR":
            space.image = result
        self.report({"INFO"}, f"baked {result.name} ({n.shape[1]}x{n.shape[0]})")
        return {"FINISHED"}


def menu(self, context):
    self.layout.operator(BUMPBAKE_OT_normal_map.bl_idname)


def register():
    bpy.utils.register_class(BUMPBAKE_OT_normal_map)
    bpy.types.IMAGE_MT_image.append(menu)
    transfer.register()


def unregister():
    transfer.unregister()
    bpy.types.IMAGE_MT_image.remove(menu)
    bpy.utils.unregister_class(BUMPBAKE_OT_normal_map)
