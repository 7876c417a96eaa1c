//! Meshes read into the triangle corners a bake knows: glTF, OBJ and PLY files (`read.rs`, with
//! MikkTSpace tangents where a file has none), PLY's own reader and writer (`ply.rs`), and a
//! program's arrays (`arrays.rs`), checked as a file is.

internal! {
    mod arrays;
    mod ply;
    mod read;
}

pub use arrays::MeshArrays;
pub use read::{files, generate_tangents, load_high_mesh, load_mesh, LoadedMesh};
use read::{bad, finish, finish_high, Soup};
