//! Meshes read into the triangle corners a bake knows: glTF, OBJ and PLY files (`read.rs`, with
//! MikkTSpace tangents where a file has none), PLY's own reader and writer (`ply.rs`), and a
//! program's arrays (`arrays.rs`), checked as a file is; a high mesh's own reader (`high.rs`), its
//! materials and the textures they name (`materials.rs`); MikkTSpace tangents (`tangents.rs`); what a file names by URI (`uri.rs`).

internal! {
    mod arrays;
    mod high;
    mod materials;
    mod ply;
    mod read;
    mod tangents;
    mod uri;
}

pub use arrays::MeshArrays;
pub use high::load_high_mesh;
pub use materials::load_texture;
pub use read::{files, load_mesh, LoadedMesh};
pub use tangents::generate_tangents;
use high::finish_high;
use read::{bad, finish, Soup};
