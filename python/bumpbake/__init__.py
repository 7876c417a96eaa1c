"""bumpbake: bakes height fields into normal maps with Vulkan compute shaders.

    import numpy as np, bumpbake
    baker = bumpbake.Baker()
    n = baker.bake(height, kernel="sobel", strength=4.0, wrap="repeat")   # (H, W, 3) float32
    h = baker.height(n, kernel="sobel", strength=4.0, wrap="repeat")      # (H, W) float32

Settings are keyword arguments named as the scene keys (docs/scenes.md), with the same
values, defaults and rules. Errors are ``UsageError`` (the CLI's exit 2), ``BakeError``
(exit 1) and ``NoDeviceError`` (exit 3), each with the CLI's one-line message.
"""

from ._bumpbake import (
    BAKE_KEYWORDS,
    FILE_KEYWORDS,
    HEIGHT_FILE_KEYWORDS,
    HEIGHT_KEYWORDS,
    MAPS,
    BakeError,
    Baker,
    BumpbakeError,
    NoDeviceError,
    UsageError,
    __version__,
    batch,
    devices,
)

__all__ = [
    "BAKE_KEYWORDS",
    "FILE_KEYWORDS",
    "HEIGHT_FILE_KEYWORDS",
    "HEIGHT_KEYWORDS",
    "MAPS",
    "BakeError",
    "Baker",
    "BumpbakeError",
    "NoDeviceError",
    "UsageError",
    "__version__",
    "batch",
    "devices",
]
