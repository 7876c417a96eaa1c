//! The bytes of what bumpbake writes, pinned by their BLAKE3 hashes: EXR and PNG normal maps,
//! derivatives, previews, sphere, mesh and layered bakes, whole and streamed in tiles, and the
//! DDS/KTX2 textures with their roughness. A refactor must leave every one unchanged.
//!
//! The hashes were taken on lavapipe (Mesa 22.3, llvmpipe) with the bundled examples. When a
//! change is meant to alter an output, the failure prints the whole table as it now is: check
//! the new files by eye and with an independent reader, then paste the table here and say why
//! in the commit.

use std::path::Path;
use std::process::Command;

/// (name, bumpbake arguments after `bake`, the files it writes).
const BAKES: &[(&str, &[&str], &[&str])] = &[
    (
        "tangent",
        &["examples/height.png", "-o", "n.exr", "-o", "n.png", "--derivatives", "d.exr", "--preview", "p.png", "--strength", "16"],
        &["n.exr", "n.png", "d.exr", "p.png"],
    ),
    (
        "tiled",
        &["examples/height.png", "-o", "n.exr", "-o", "n.png", "--derivatives", "d.exr", "--strength", "16", "--tile", "48"],
        &["n.exr", "n.png", "d.exr"],
    ),
    ("repeat-scharr-8bit", &["examples/height.png", "-o", "n.png", "--kernel", "scharr", "--wrap", "repeat", "--bits", "8"], &["n.png"]),
    ("mirror-f32", &["examples/height.png", "-o", "n.exr", "--wrap", "mirror", "--depth", "f32", "--green", "down"], &["n.exr"]),
    ("uv-transform", &["examples/height.png", "-o", "n.png", "--uv-scale", "2,3", "--uv-rotate", "30", "--strength", "8"], &["n.png"]),
    ("sphere", &["examples/height.png", "-o", "n.exr", "--surface", "sphere", "--preview", "p.png"], &["n.exr", "p.png"]),
    (
        "mesh",
        &["examples/height.png", "--mesh", "examples/cube.obj", "-o", "n.png", "--preview", "p.png", "--strength", "8"],
        &["n.png", "p.png"],
    ),
    (
        "mesh-tangent",
        &["examples/height.png", "--mesh", "examples/cube.obj", "--space", "tangent", "-o", "n.exr", "--strength", "8"],
        &["n.exr"],
    ),
    (
        "layered",
        &[
            "examples/height.png",
            "--strength",
            "16",
            "--layer",
            "examples/weave.png,strength=6,uv_scale=4,mask=examples/weave_mask.png",
            "-o",
            "n.png",
            "-o",
            "n.exr",
            "--preview",
            "p.png",
        ],
        &["n.png", "n.exr", "p.png"],
    ),
    (
        "layered-tiled",
        &[
            "examples/height.png",
            "--strength",
            "16",
            "--layer",
            "examples/weave.png,strength=6,uv_scale=4,mask=examples/weave_mask.png",
            "-o",
            "n.png",
            "--tile",
            "40",
        ],
        &["n.png"],
    ),
    (
        "textures",
        &["examples/height.png", "-o", "n.dds", "-o", "n.ktx2", "--roughness", "r.dds", "--strength", "16"],
        &["n.dds", "n.ktx2", "r.dds"],
    ),
    (
        "textures-slope",
        &["examples/height.png", "-o", "n.dds", "--format", "rg16", "--mip-normals", "slope", "--roughness", "r.exr", "--strength", "16"],
        &["n.dds", "r.exr"],
    ),
];

/// The pinned hashes, `bake/file hash`, one a line.
const PINNED: &str = "\
tangent/n.exr 0cc3192013c401c0a2c1469382d2414e9539724c44286ac28f4ebd04bd502a03
tangent/n.png c117fe478959b9b4dcbad8e8c97c07e3b9bb5ba367f5eb91bc0dae12be97bf14
tangent/d.exr ac104f523762ce348383ad29cedb1a49ac5d23e1f4f24ed90aa0fc3c552abf8f
tangent/p.png 0d687f3460aff9280c67fd2f38489c6354b68ff17a579567cb38a0370d030cf4
tiled/n.exr 0cc3192013c401c0a2c1469382d2414e9539724c44286ac28f4ebd04bd502a03
tiled/n.png c117fe478959b9b4dcbad8e8c97c07e3b9bb5ba367f5eb91bc0dae12be97bf14
tiled/d.exr ac104f523762ce348383ad29cedb1a49ac5d23e1f4f24ed90aa0fc3c552abf8f
repeat-scharr-8bit/n.png ecbe7064f66cfd98f81a54cd9ba7b21994968c94cb41dd977274a9a9f326d332
mirror-f32/n.exr 90dce363a1f65ab7dd980f85438c039c0007138e1c2d8c20a4c6e6e5f3161b43
uv-transform/n.png 1c067044eb442008941c09d36939abdc0855acf8fc3578617a90da36ef1ef6b2
sphere/n.exr 6ac04cf6e46723e31ac270a3fc7e3b79502af2a97994af9a1d3c5b828698cb35
sphere/p.png c16bef91a25b9bef3326bc7f4e5a2a5095ae3d046d6f85d846f9ced814b72c62
mesh/n.png ffb69b8a0f3554ba79e7d8c41751d25502917a2fae45b297d0ace27a36bd52ca
mesh/p.png 110a2a9aedeb7b551f7eeb7daf6b70d5c4f42bde5966dbe045a50ee656fc3291
mesh-tangent/n.exr 4d610f60924e46a61f642011e798b93611e3120d7011ac8d51fdc55e37ac3d28
layered/n.png 48ba4d9d61d5c0469e68c5304d63243599531d5f57176b8a1613041edfee7e73
layered/n.exr 72d821af6cc9de30eac8726779c608dc42fa09cb8b2fa09d8a08831caa8821d8
layered/p.png 54275c4af8bbc12def1dcd10532c6fbbe36f2b30c42125041bae0f2a5ab84bdc
layered-tiled/n.png 48ba4d9d61d5c0469e68c5304d63243599531d5f57176b8a1613041edfee7e73
textures/n.dds 6f54ff37b8aacc85149b7ee61af037ca9dd8555115db83df702d93fcd43264e1
textures/n.ktx2 2e9062e706b7ebded8fb367cde0cd2ef446b4b44e9e0d1a49a9e043ed7ceb9a8
textures/r.dds 2776b91f8c51cb60a0ad2d25f761581f68cd9ab3a10f70912889f3fe9f96e196
textures-slope/n.dds 48ce52a5c705de7f77c3ecf82edb113fbb864301c0c81743737d9dcc21a98d4a
textures-slope/r.exr e3cc2f737a5e5a96c8d24f973b9833daf690dccced348c1250bc7aa845da8e1b
";

fn bake(dir: &Path, args: &[&str]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let examples = format!("{}/", root.join("examples").display());
    let args: Vec<String> = args.iter().map(|a| a.replace("examples/", &examples)).collect();
    let out = Command::new(env!("CARGO_BIN_EXE_bumpbake")).current_dir(dir).arg("bake").args(&args).output().unwrap();
    assert!(out.status.success(), "bake {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn every_output_keeps_its_pinned_bytes() {
    if bumpbake::list_devices().is_err() && std::env::var_os("CI").is_none() {
        eprintln!("\n*** SKIPPED: no Vulkan device here; install libvulkan1 mesa-vulkan-drivers (make deps). Under CI this fails.\n");
        return;
    }
    let mut table = String::new();
    for (name, args, files) in BAKES {
        let dir = tempfile::tempdir().unwrap();
        bake(dir.path(), args);
        for file in *files {
            let bytes = std::fs::read(dir.path().join(file)).unwrap();
            table.push_str(&format!("{name}/{file} {}\n", blake3::hash(&bytes).to_hex()));
        }
    }
    assert!(table == PINNED, "the outputs' bytes changed; now:\n{table}");
}
