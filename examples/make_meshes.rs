//! Writes the bundled example meshes: `examples/sphere.obj` (a UV sphere whose UVs are the
//! lat/long map's), `examples/cube.obj` (a cube with each face in a cell of a 3×2 atlas,
//! one face mirrored), both built by the same code the mesh tests use, and
//! `examples/sphere_high.ply`, the high mesh `bumpbake transfer` bakes into the sphere: a
//! 256×128 UV sphere displaced by `examples/height.png` (65 k triangles, no normals in the
//! file, so the transfer makes area-weighted ones; `report::transfer_pair`), and
//! `examples/rounded_box.ply`, the high mesh of the hard-edged cube: the cube with its edges
//! rounded to radius 0.1, 48×48 quads a face, with its exact normals (docs/transfer.md).
//!
//! `cargo run --example make_meshes` regenerates them.

#[path = "../tests/common/meshes.rs"]
mod meshes;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    meshes::write_obj(&meshes::uv_sphere(48, 24), &dir.join("sphere.obj"), meshes::Write::default());
    meshes::write_obj(&meshes::atlas_cube(), &dir.join("cube.obj"), meshes::Write::default());
    let height = bumpbake::io::load_height(&dir.join("height.png"), &Default::default()).expect("examples/height.png reads");
    let high = bumpbake::report::transfer_pair::displaced_sphere(&height, 256, 128);
    bumpbake::io::mesh::ply::write(&dir.join("sphere_high.ply"), &high.positions, None, &high.indices).expect("writes sphere_high.ply");
    let rounded = meshes::rounded_box(0.5, 0.1, 48);
    bumpbake::io::mesh::ply::write(&dir.join("rounded_box.ply"), &rounded.positions, Some(&rounded.normals), &rounded.indices)
        .expect("writes rounded_box.ply");
    println!(
        "wrote examples/sphere.obj, examples/cube.obj, examples/sphere_high.ply ({} triangles) and examples/rounded_box.ply ({} triangles)",
        high.triangles(),
        rounded.indices.len() / 3
    );
}
