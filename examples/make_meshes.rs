//! Writes the bundled example meshes: `examples/sphere.obj` (a UV sphere whose UVs are the
//! lat/long map's) and `examples/cube.obj` (a cube with each face in a cell of a 3×2 atlas,
//! one face mirrored). They are built by the same code the mesh tests use.
//!
//! `cargo run --example make_meshes` regenerates them.

#[path = "../tests/common/meshes.rs"]
mod meshes;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    meshes::write_obj(&meshes::uv_sphere(48, 24), &dir.join("sphere.obj"), meshes::Write::default());
    meshes::write_obj(&meshes::atlas_cube(), &dir.join("cube.obj"), meshes::Write::default());
    println!("wrote examples/sphere.obj and examples/cube.obj");
}
