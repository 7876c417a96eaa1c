"""The grids the headless Blender tests (blender_transfer_test.py, blender_carried_test.py)
bake between: an n×n quad grid over [lo, hi]² as a new object of the scene."""

import bpy
import numpy as np


def grid(name, n, lo, hi, z=None, uv=None):
    """Heights z(x, y) (flat where None), smooth shaded; with `uv` a UV map "UVMap" of
    uv(s, t), (s, t) ∈ [0, 1]² the grid's own coordinates. Returns the object and its
    vertices."""
    t = np.linspace(lo, hi, n + 1)
    x, y = np.meshgrid(t, t)
    h = np.zeros_like(x) if z is None else z(x, y)
    verts = np.stack([x, y, h], -1).reshape(-1, 3)
    i = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    faces = np.stack([i[:-1, :-1], i[:-1, 1:], i[1:, 1:], i[1:, :-1]], -1).reshape(-1, 4)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts.tolist(), [], faces.tolist())
    if uv is not None:
        layer = mesh.uv_layers.new(name="UVMap")
        loops = np.empty(len(mesh.loops), np.int32)
        mesh.loops.foreach_get("vertex_index", loops)
        s, tt = ((verts[loops, :2] - lo) / (hi - lo)).T
        layer.data.foreach_set("uv", np.stack(uv(s, tt), -1).astype(np.float32).ravel())
    for p in mesh.polygons:
        p.use_smooth = True
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj, verts
