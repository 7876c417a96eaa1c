//! Every setting of a job, one name each, from either door: a bake's flags ([`JobSpec`] with its
//! AO, curvature and preview parts, `bake.rs`), the number parsers every flag and key shares
//! (`numbers.rs`), how its normal map is encoded, the same for every command that writes one
//! (`textures.rs`: [`TextureSpec`]), a scene's TOML tables read as those flags (`table.rs`), and where a setting
//! came from, so an error names it as its user wrote it (`origin.rs`).

internal! {
    mod bake;
    mod numbers;
    mod origin;
    mod table;
    mod textures;
}

pub use bake::{JobSpec, LightSpec, ProjectionArg, SpaceArg, SurfaceArg, SurfaceMapSpec, ViewArg};
pub(crate) use textures::parse_bits;
pub use textures::TextureSpec;
#[cfg(all(feature = "cli", feature = "internals"))]
pub use bake::spec_command;
pub use origin::Origin;
