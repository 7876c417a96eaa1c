//! Where a texel outside the map reads, for a whole bake's settings: the texture transform's
//! repeat, the sphere's poles, or each axis's edge rule ([`Wrap`]).

use crate::vocab::{BakeSettings, Surface, Wrap};

/// The texel that (c, r) of a `w` × `h` map reads under `settings`, (c, r) possibly outside the
/// map: a texture transform makes the map repeat; a lat/long sphere repeats in longitude and
/// continues across its poles; otherwise each axis follows its edge rule. The GPU halo gather
/// and the CPU reference both resolve edges here.
pub fn resolve_texel(settings: &BakeSettings, w: usize, h: usize, c: i64, r: i64) -> (usize, usize) {
    if !settings.uv.is_identity() {
        (Wrap::Repeat.resolve(c, w), Wrap::Repeat.resolve(r, h))
    } else if matches!(settings.surface, Surface::Sphere { .. }) {
        super::surface::pole_resolve(c, r, w, h)
    } else {
        (settings.wrap_u.resolve(c, w), settings.wrap_v.resolve(r, h))
    }
}
