"""The type stub lists every setting: an editor completes each keyword the module takes."""

import ast
import pathlib

import bumpbake

STUB = pathlib.Path(bumpbake.__file__).with_name("__init__.pyi")


def methods():
    tree = ast.parse(STUB.read_text())
    baker = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Baker")
    out = {}
    for f in baker.body:
        if isinstance(f, ast.FunctionDef):
            out.setdefault(f.name, []).append(f.args)
    return out


def keywords(args):
    return [a.arg for a in args.kwonlyargs]


def test_the_stub_lists_every_keyword_of_each_method():
    m = methods()
    assert len(m["bake"]) == 2 and all(keywords(a) == bumpbake.BAKE_KEYWORDS for a in m["bake"])
    assert all([a.arg for a in args.args] == ["self", "height", "outputs", "layers", "mips", "progress"] for args in m["bake"])
    assert keywords(m["height"][0]) == bumpbake.HEIGHT_KEYWORDS
    file_args = m["bake_file"][0]
    assert [a.arg for a in file_args.args] == ["self", "input", "output", "layers", "progress"]
    assert [a.arg for a in m["height"][0].args] == ["self", "normals", "progress"]
    assert ["output", *keywords(file_args)] == bumpbake.FILE_KEYWORDS


def test_the_wheel_carries_the_stub_and_its_marker():
    assert STUB.exists() and STUB.with_name("py.typed").exists()


def test_the_transfer_stubs_list_the_commands_flags(cli):
    import re
    import subprocess

    help = subprocess.run([str(cli), "transfer", "--help"], capture_output=True, text=True, check=True).stdout
    flags = [f.replace("-", "_") for f in re.findall(r"^  (?:-\w, |    )--([a-z0-9-]+)", help, re.M)]
    command_only = {"output", "high", "json", "timings", "device", "validation", "help"}
    m = methods()
    file_args = m["transfer_file"][0]
    assert [a.arg for a in file_args.args] == ["self", "low", "high", "output", "progress"]
    assert keywords(file_args) == [f for f in flags if f not in command_only]
    # The arrays' call takes the settings, not the files.
    files = {"misses", "height", "ao", "thickness", "bent_normals", "color", "albedo", "high_texture", "material_id", "object_id", "uv_islands", "curvature", "pack", "position", "preview", "view_from", "depth", "compression", "bits", "png_compression", "format", "dds_legacy", "zstd", "mips", "mip_normals", "roughness", "base_roughness"}
    assert keywords(m["transfer"][0]) == [k for k in keywords(file_args) if k not in files]
