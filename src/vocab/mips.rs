//! The mip chain's words: how each level's normals are made from level 0's.

/// How a level's normals are made from level 0's (`--mip-normals`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum MipNormals {
    /// The normalized mean of the level-0 unit normals over the footprint.
    #[default]
    Average,
    /// The normal of the mean slope over the footprint: the normal of the box-filtered
    /// height field.
    Slope,
}
