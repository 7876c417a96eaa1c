"""Shared by the Python tests: the repository, the CLI they compare against, a baker on the
real Vulkan path with the validation layer on, and files written by independent writers
(Pillow, the OpenEXR bindings)."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import bumpbake

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("BUMPBAKE_CLI", ROOT / "target" / "debug" / "bumpbake"))


def _baker():
    try:
        return bumpbake.Baker(validation=True)
    except bumpbake.NoDeviceError as e:
        if os.environ.get("CI"):
            raise
        pytest.skip(f"\n*** SKIPPED: no Vulkan device here ({e}).\n*** make deps installs lavapipe; under CI this fails.")


@pytest.fixture(scope="session")
def baker():
    return _baker()


@pytest.fixture(scope="session")
def cli():
    if not CLI.exists():
        pytest.fail(f"{CLI}: no bumpbake binary (cargo build, or set BUMPBAKE_CLI)")
    return CLI


def run_cli(*args, check=True, env=None):
    """Runs the CLI with the validation layer on; returns the CompletedProcess."""
    full = dict(os.environ, BUMPBAKE_VALIDATION="1", **(env or {}))
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, env=full)
    if check and p.returncode != 0:
        raise AssertionError(f"bumpbake {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


def terrain(h, w, seed=1):
    """A smooth height field in [0, 1]: a few sines and a bump, so every kernel sees slopes."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    z = 0.5 + 0.2 * np.sin(x / 5.0 + rng.random()) * np.cos(y / 7.0) + 0.2 * np.exp(-((x - w / 2) ** 2 + (y - h / 2) ** 2) / (w * h / 8))
    return np.clip(z, 0.0, 1.0)


def write_exr(path, channels):
    """Writes float32 channels ({name: (H, W) array}) with the official OpenEXR bindings."""
    import OpenEXR

    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in channels.items()}).write(str(path))


def read_exr(path):
    """An EXR's channels as numpy arrays ({name: array}), by the OpenEXR bindings."""
    import OpenEXR

    return {k: v.pixels for k, v in OpenEXR.File(str(path)).channels().items()}


def same_bits(a, b):
    """Whether two float32 arrays hold the same bits (NaNs and signed zeros included)."""
    a, b = np.asarray(a, dtype=np.float32), np.asarray(b, dtype=np.float32)
    return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))
