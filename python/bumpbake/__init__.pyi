"""Type stubs of bumpbake (the Rust module `bumpbake._bumpbake`). Every setting keyword is
listed, typed and named as its scene key (docs/scenes.md); `None` is the key left out, its
default. python/tests/test_stub.py holds these lists to the module's own."""

import os
from typing import Any, Callable, Literal, Mapping, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
Kernel = Literal["forward", "central", "prewitt", "sobel", "scharr", "central4", "smooth5"]
WrapMode = Literal["clamp", "repeat", "mirror"]
MapName = Literal["normals", "derivatives", "ao", "curvature", "roughness"]
Heights = Union[npt.NDArray[np.uint8], npt.NDArray[np.uint16], npt.NDArray[np.float32], npt.NDArray[np.float64]]
Layer = Mapping[str, Any]
MeshArrays = Mapping[str, Any]
"""A mesh as arrays: positions (N, 3), normals (N, 3), uvs (N, 2, v up), indices (M, 3),
optional tangents (N, 4) and name; a high mesh's optional colors (N, 3 or 4, linear),
material_ids (M,) and materials (a list of dicts: name, base_color (linear), textures: slot
name to an (H, W[, C]) uint8 or float array, sRGB for base_color, emissive and specular)."""
TransferMap = Literal[
    "normals", "misses", "height", "position", "ao", "thickness", "bent_normals", "color", "albedo", "material_id", "object_id",
    "uv_islands", "curvature", "roughness", "metallic", "metallic_roughness", "occlusion", "emissive", "opacity", "specular",
]
Report = dict[str, Any]
ProgressHook = Callable[[str, int, int], object]
"""progress(pass, done, total): each tile of the bake, AO slice and height-solve iteration as it
is submitted; an exception it raises (or Ctrl-C) stops the work and is raised, nothing written."""

BAKE_KEYWORDS: list[str]
"""The settings `Baker.bake` takes."""
HEIGHT_KEYWORDS: list[str]
"""The settings `Baker.height` takes."""
FILE_KEYWORDS: list[str]
"""Every key of a scene's bake job: the settings `Baker.bake_file` takes."""
HEIGHT_FILE_KEYWORDS: list[str]
"""Every key of a scene's height job."""
MAPS: list[str]
"""The maps `Baker.bake` returns: normals, derivatives, ao, curvature, roughness."""

class BumpbakeError(Exception):
    """Every error bumpbake raises."""

class UsageError(BumpbakeError):
    """A bad setting, value, file name or array: the CLI's exit code 2."""

class BakeError(BumpbakeError):
    """A bake, a read or a write failed: the CLI's exit code 1."""

class NoDeviceError(BumpbakeError):
    """No Vulkan loader or device: the CLI's exit code 3."""

class Baker:
    """One Vulkan device, kept, and the bakes run on it (the GIL released while they run).

    `device` is an index from `bumpbake devices` (None: the best one); `validation` turns the
    Khronos validation layer on and fails any bake it reports on."""

    def __init__(self, device: int | None = None, validation: bool | None = None) -> None: ...
    @property
    def device(self) -> str:
        """The device's name and kind."""

    @overload
    def bake(
        self,
        height: Heights,
        outputs: MapName | None = None,
        layers: Sequence[Layer] | None = None,
        mips: bool | int | None = None,
        progress: ProgressHook | None = None,
        *,
        kernel: Kernel | None = None,
        strength: float | None = None,
        texel_size: float | Sequence[float] | None = None,
        height_range: float | None = None,
        surface: Literal["flat", "sphere"] | None = None,
        radius: float | None = None,
        tangent_s: float | Sequence[float] | None = None,
        tangent_t: float | Sequence[float] | None = None,
        uv_scale: float | Sequence[float] | None = None,
        uv_offset: float | Sequence[float] | None = None,
        uv_rotate: float | None = None,
        wrap: WrapMode | None = None,
        wrap_u: WrapMode | None = None,
        wrap_v: WrapMode | None = None,
        green: Literal["up", "down"] | None = None,
        replace_nonfinite: float | None = None,
        ao_radius: float | None = None,
        ao_directions: int | None = None,
        curvature_radius: float | None = None,
        mesh: PathLike | None = None,
        space: Literal["tangent", "object"] | None = None,
        padding: int | None = None,
        mip_normals: Literal["average", "slope"] | None = None,
        base_roughness: float | None = None,
        roughness_in: PathLike | None = None,
    ) -> npt.NDArray[np.float32] | list[npt.NDArray[np.float32]]: ...
    @overload
    def bake(
        self,
        height: Heights,
        outputs: Sequence[MapName],
        layers: Sequence[Layer] | None = None,
        mips: bool | int | None = None,
        progress: ProgressHook | None = None,
        *,
        kernel: Kernel | None = None,
        strength: float | None = None,
        texel_size: float | Sequence[float] | None = None,
        height_range: float | None = None,
        surface: Literal["flat", "sphere"] | None = None,
        radius: float | None = None,
        tangent_s: float | Sequence[float] | None = None,
        tangent_t: float | Sequence[float] | None = None,
        uv_scale: float | Sequence[float] | None = None,
        uv_offset: float | Sequence[float] | None = None,
        uv_rotate: float | None = None,
        wrap: WrapMode | None = None,
        wrap_u: WrapMode | None = None,
        wrap_v: WrapMode | None = None,
        green: Literal["up", "down"] | None = None,
        replace_nonfinite: float | None = None,
        ao_radius: float | None = None,
        ao_directions: int | None = None,
        curvature_radius: float | None = None,
        mesh: PathLike | None = None,
        space: Literal["tangent", "object"] | None = None,
        padding: int | None = None,
        mip_normals: Literal["average", "slope"] | None = None,
        base_roughness: float | None = None,
        roughness_in: PathLike | None = None,
    ) -> dict[str, npt.NDArray[np.float32] | list[npt.NDArray[np.float32]]]:
        """Bakes a 2-D array of heights (uint8 codes / 255, uint16 codes / 65535, floats as
        they are). One map (the normals by default) returns its array: normals (H, W, 3),
        derivatives (H, W, 2) as (B_u, B_v), AO, curvature and roughness (H, W); a list returns
        a dict. `mips=True` (or a level count) makes the mip chain: normals and roughness then
        come as lists of levels, level 0 first.
        `layers` are dicts of layer keys (`input`, `strength`, `uv_scale`, `mask`, ...)."""

    def height(
        self,
        normals: Union[npt.NDArray[np.float32], npt.NDArray[np.float64], npt.NDArray[np.uint8], npt.NDArray[np.uint16]],
        progress: ProgressHook | None = None,
        *,
        kernel: Kernel | None = None,
        strength: float | None = None,
        texel_size: float | Sequence[float] | None = None,
        wrap: WrapMode | None = None,
        wrap_u: WrapMode | None = None,
        wrap_v: WrapMode | None = None,
        green: Literal["up", "down"] | None = None,
        replace_nonfinite: bool | None = None,
        tolerance: float | None = None,
    ) -> npt.NDArray[np.float32]:
        """Integrates an (H, W, 3) normal map back into the (H, W) heights whose bake with the
        same settings it is (`bumpbake height`); the heights' mean is 0."""

    def bake_file(
        self,
        input: PathLike,
        output: PathLike | Sequence[PathLike] | None = None,
        layers: Sequence[Layer] | None = None,
        progress: ProgressHook | None = None,
        *,
        derivatives: PathLike | None = None,
        preview: PathLike | None = None,
        ao: PathLike | None = None,
        ao_radius: float | None = None,
        ao_directions: int | None = None,
        curvature: PathLike | None = None,
        curvature_radius: float | None = None,
        pack: str | Sequence[str] | None = None,
        kernel: Kernel | None = None,
        strength: float | None = None,
        texel_size: float | Sequence[float] | None = None,
        height_range: float | None = None,
        surface: Literal["flat", "sphere"] | None = None,
        radius: float | None = None,
        tangent_s: float | Sequence[float] | None = None,
        tangent_t: float | Sequence[float] | None = None,
        uv_scale: float | Sequence[float] | None = None,
        uv_offset: float | Sequence[float] | None = None,
        uv_rotate: float | None = None,
        wrap: WrapMode | None = None,
        wrap_u: WrapMode | None = None,
        wrap_v: WrapMode | None = None,
        green: Literal["up", "down"] | None = None,
        invert: bool | None = None,
        srgb: bool | None = None,
        replace_nonfinite: float | None = None,
        channel: str | None = None,
        depth: str | None = None,
        compression: str | None = None,
        bits: int | None = None,
        png_compression: str | None = None,
        format: str | None = None,
        dds_legacy: bool | None = None,
        zstd: int | None = None,
        mips: int | None = None,
        mip_normals: Literal["average", "slope"] | None = None,
        roughness: PathLike | None = None,
        base_roughness: float | None = None,
        roughness_in: PathLike | None = None,
        mesh: PathLike | None = None,
        space: Literal["tangent", "object"] | None = None,
        padding: int | None = None,
        projection: str | None = None,
        view_from: float | Sequence[float] | None = None,
        fov: float | None = None,
        layer: str | Sequence[str] | None = None,
        view: str | None = None,
        preview_size: int | None = None,
        light: float | Sequence[float] | None = None,
        light_colour: float | Sequence[float] | None = None,
        albedo: float | Sequence[float] | None = None,
        ambient: float | None = None,
        specular: float | None = None,
        shininess: float | None = None,
        yaw: float | None = None,
    ) -> Report:
        """Bakes the height map file `input` into files, exactly as `bumpbake bake` does (the
        same bytes); returns the run's report. `layer` takes the CLI's `FILE,KEY=V` text,
        `layers` dicts of layer keys."""
    def transfer(
        self,
        low: PathLike | MeshArrays,
        high: PathLike | MeshArrays | Sequence[PathLike | MeshArrays],
        outputs: TransferMap | Sequence[TransferMap] | None = None,
        progress: ProgressHook | None = None,
        *,
        size: int | str | None = None,
        ray_front: float | None = None,
        ray_back: float | None = None,
        match: Literal["none", "name"] | None = None,
        cage: PathLike | None = None,
        space: Literal["tangent", "object"] | None = None,
        tangent_frame: Literal["mikktspace", "vertex-bitangent", "orthonormal"] | None = None,
        ray_normals: Literal["averaged", "mesh"] | None = None,
        backfaces: Literal["ignore", "hit"] | None = None,
        green: Literal["up", "down"] | None = None,
        samples: Literal[1, 4, 9, 16, 64] | None = None,
        padding: int | None = None,
        ao_rays: int | None = None,
        ao_distance: float | None = None,
        ao_scope: Literal["own", "all"] | None = None,
        thickness_distance: float | None = None,
        curvature_range: float | None = None,
    ) -> Any:
        """The high mesh baked into the low mesh's UV layout by ray queries (docs/transfer.md):
        the (H, W, 3) normals, or the maps `outputs` names (a dict for a list)."""
    def transfer_file(
        self,
        low: PathLike,
        high: PathLike | Sequence[PathLike],
        output: PathLike | Sequence[PathLike] | None = None,
        progress: ProgressHook | None = None,
        *,
        size: int | str | None = None,
        ray_front: float | None = None,
        ray_back: float | None = None,
        match: Literal["none", "name"] | None = None,
        cage: PathLike | None = None,
        space: Literal["tangent", "object"] | None = None,
        tangent_frame: Literal["mikktspace", "vertex-bitangent", "orthonormal"] | None = None,
        ray_normals: Literal["averaged", "mesh"] | None = None,
        backfaces: Literal["ignore", "hit"] | None = None,
        green: Literal["up", "down"] | None = None,
        samples: Literal[1, 4, 9, 16, 64] | None = None,
        padding: int | None = None,
        misses: PathLike | None = None,
        height: PathLike | None = None,
        ao: PathLike | None = None,
        ao_rays: int | None = None,
        ao_distance: float | None = None,
        ao_scope: Literal["own", "all"] | None = None,
        thickness: PathLike | None = None,
        thickness_distance: float | None = None,
        bent_normals: PathLike | None = None,
        color: PathLike | None = None,
        albedo: PathLike | None = None,
        high_texture: str | Sequence[str] | None = None,
        material_id: PathLike | None = None,
        object_id: PathLike | None = None,
        uv_islands: PathLike | None = None,
        curvature: PathLike | None = None,
        curvature_range: float | None = None,
        pack: str | Sequence[str] | None = None,
        position: PathLike | None = None,
        preview: PathLike | None = None,
        view_from: Sequence[float] | None = None,
        depth: Literal["f16", "f32"] | None = None,
        compression: Literal["none", "rle", "zip", "piz"] | None = None,
        bits: Literal[8, 16] | None = None,
        png_compression: str | None = None,
        format: Literal["bc5", "bc5-snorm", "rg8", "rgba8", "rg16", "rgba16f"] | None = None,
        dds_legacy: bool | None = None,
        zstd: int | None = None,
        mips: int | None = None,
        mip_normals: Literal["average", "slope"] | None = None,
        roughness: PathLike | None = None,
        base_roughness: float | None = None,
    ) -> Report:
        """The mesh files baked into files exactly as `bumpbake transfer` bakes them; returns
        the summary its `--json` prints."""

def devices() -> list[dict[str, Any]]:
    """The Vulkan devices, as `bumpbake devices` lists them: index (what `Baker(device=)`
    takes), name, type, api_version, compute, timestamps, memory_path and the limits."""

def batch(
    scene: PathLike | Mapping[str, Any],
    force: bool = False,
    shard: tuple[int, int] | None = None,
    dry_run: bool = False,
    root: PathLike | None = None,
    device: int | None = None,
    validation: bool | None = None,
    progress: Callable[[Report, int, int], object] | None = None,
) -> Report:
    """Runs a scene (its file, or its tables as a dict with paths relative to `root`) as
    `bumpbake batch` does: up-to-date jobs skipped. Returns the report `--json` writes;
    `progress(job, done, total)` hears each job as it ends."""
