//! Packed textures: `--pack OUT=SPEC` parsed for flags and scene keys alike (`spec.rs`), and each
//! channel's levels made from its source and written (`write.rs`).

internal! {
    mod spec;
    mod write;
}

pub use spec::PackSource;
pub use write::{write_pack_exr, write_pack_png, write_pack_texture, PackInputs, PackLevel};
pub(crate) use write::{load_pack_files, make_packs};
