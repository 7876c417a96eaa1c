"""Blender as a real client: Debian's blender imports the wheel in background mode, the add-on
(contrib/blender/bumpbake_normal) bakes a height image loaded into Blender, Blender saves the
normal map, and it equals the CLI's 8-bit PNG of the same heights to one code."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT, run_cli, terrain

BLENDER = shutil.which("blender")
WHEELS = sorted((ROOT / "target" / "wheels").glob("bumpbake-*.whl"))


def addon_env(tmp_path):
    """The wheel and the add-on installed where Blender looks for modules and add-ons (a
    scratch BLENDER_USER_SCRIPTS): the environment to run Blender in, validation on."""
    assert BLENDER, "blender is missing (make test-blender installs it)"
    assert WHEELS, "no wheel in target/wheels (make wheel)"
    scripts = tmp_path / "scripts"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", scripts / "addons" / "modules", WHEELS[-1]], check=True)
    shutil.copytree(ROOT / "contrib" / "blender" / "bumpbake_normal", scripts / "addons" / "bumpbake_normal")
    return dict(os.environ, BLENDER_USER_SCRIPTS=str(scripts), BUMPBAKE_VALIDATION="1")


def operator_report(tmp_path, script, size):
    """Runs contrib/blender/`script` headless with the add-on (`addon_env`): the JSON report it
    writes."""
    import json

    env = addon_env(tmp_path)
    out = tmp_path / "report.json"
    p = subprocess.run(
        [BLENDER, "--background", "--factory-startup", "--python-exit-code", "1", "--python", ROOT / "contrib" / "blender" / script, "--", out, str(size)],
        capture_output=True, text=True, env=env, timeout=600,
    )
    assert p.returncode == 0 and out.exists(), p.stdout + p.stderr
    return json.loads(out.read_text())


@pytest.mark.skipif(BLENDER is None and not os.environ.get("CI"), reason="*** no blender here: make test-blender installs it")
@pytest.mark.parametrize("kernel, green, wrap", [("sobel", "up", "clamp"), ("scharr", "down", "repeat")])
def test_the_blender_add_on_bakes_what_the_cli_bakes(cli, tmp_path, kernel, green, wrap):
    env = addon_env(tmp_path)
    z = terrain(96, 128, seed=7)
    Image.fromarray(np.round(z * 65535).astype(np.uint16), mode="I;16").save(tmp_path / "h.png")
    args = [tmp_path / "h.png", tmp_path / "blender_n.png", "6", kernel, green, wrap]
    p = subprocess.run(
        [BLENDER, "--background", "--factory-startup", "--python", ROOT / "contrib" / "blender" / "blender_test.py", "--", *args],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert p.returncode == 0 and "wrote" in p.stdout, p.stdout + p.stderr
    run_cli("bake", tmp_path / "h.png", "-o", tmp_path / "cli_n.png", "--bits", "8", "--strength", "6", "--kernel", kernel, "--green", green, "--wrap", wrap)
    ours = np.asarray(Image.open(tmp_path / "blender_n.png").convert("RGB"), dtype=np.int16)
    theirs = np.asarray(Image.open(tmp_path / "cli_n.png"), dtype=np.int16)
    assert ours.shape == theirs.shape == (96, 128, 3)
    diff = np.abs(ours - theirs)
    assert diff.max() <= 1, (diff.max(), (diff > 0).mean())
    assert theirs[..., :2].std(axis=(0, 1)).min() > 5, "the map has slopes, so the comparison says something"
    print(f"blender vs CLI: {(diff > 0).mean():.4%} of the codes differ by one")


@pytest.mark.skipif(BLENDER is None and not os.environ.get("CI"), reason="*** no blender here: make test-blender installs it")
def test_the_selected_to_active_operator_bakes_what_cycles_bakes(tmp_path):
    """Object > Bake Selected to Active (bumpbake) on a low plane and a subdivided bumpy grid,
    both moved and turned, against Cycles' own tangent-space bake of the same objects."""
    r = operator_report(tmp_path, "blender_transfer_test.py", 256)
    print(f"operator vs Cycles: mean {r['mean_deg']:.4f}°, p99 {r['p99_deg']:.4f}° (the map's detail: {r['detail_deg']:.2f}° from flat); "
          f"operator {r['ours_s']:.2f} s, Cycles' bake call {r['cycles_bake_s']:.2f} s")
    assert r["detail_deg"] > 5, "the map has detail, so the comparison says something"
    assert r["mean_deg"] < 0.05, r
    assert r["into_node_image"], "with an active Image Texture node the operator bakes into its image"
    assert 0.5 < r["ao_mean"] < 1.0, r
    # A curved low mesh (MikkTSpace's per-pixel frame, as Cycles decodes it) and a hard-edged one
    # (rays along its split normals, as Cycles casts them), against Cycles' own bakes.
    for case in ("curved", "hard_edged"):
        c = r[case]
        print(f"{case}: operator vs Cycles over {c['texels']} texels: mean {c['mean_deg']:.4f}°, p99 {c['p99_deg']:.4f}° "
              f"(detail {c['detail_deg']:.2f}°); operator {c['ours_s']:.2f} s, Cycles' bake call {c['cycles_bake_s']:.2f} s")
        assert 1000 < c["texels"] < 0.9 * 256 * 256 and c["detail_deg"] > 1, (case, c)
        assert c["mean_deg"] < 0.05, (case, c)
    # The refusals are operator errors (reported, cancelled), not tracebacks from the add-on.
    assert "no active mesh object" in r["no_active"] and "Traceback" not in r["no_active"], r
    assert "nothing selected beside low" in r["nothing_selected"], r


@pytest.mark.skipif(BLENDER is None and not os.environ.get("CI"), reason="*** no blender here: make test-blender installs it")
def test_the_operator_bakes_the_colours_cycles_bakes(tmp_path):
    """The operator's base colour (a Principled BSDF's image through the high object's turned
    UVs) and colour attribute against Cycles' Selected to Active diffuse colour bake of the same
    objects (colour pass only), in 8-bit sRGB codes; one colour per material and per object."""
    r = operator_report(tmp_path, "blender_carried_test.py", 128)
    for case in ("albedo", "color"):
        c = r[case]
        print(f"{case}: operator vs Cycles' diffuse colour: mean {c['mean_codes']:.3f} codes, p99 {c['p99_codes']:.0f}, max {c['max_codes']:.0f} "
              f"(the map's spread: {c['spread_codes']:.1f} codes)")
        assert c["spread_codes"] > 10, "the map varies, so the comparison says something"
        assert c["mean_codes"] <= 2, (case, c)
    assert r["material_id_colours"] == 1 and r["object_id_colours"] == 1, r
    assert r["curvature_spread"] > 0.01, r
