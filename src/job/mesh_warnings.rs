//! What a mesh job warns about, once its passes ran: what the mesh file held that the bake left
//! out, and what of its UV layout deserves a look.

use crate::bake::MeshBaked;
use crate::io::LoadedMesh;

/// What a mesh job warns about: dropped triangles and primitives, overlapping islands, a map no
/// triangle covers.
pub(super) fn mesh_warnings(name: &str, loaded: &LoadedMesh, m: &MeshBaked) -> Vec<String> {
    let mut w = Vec::new();
    if loaded.degenerate > 0 {
        w.push(format!("{name}: skipped {} degenerate triangle(s) (no area in space or in UV space)", loaded.degenerate));
    }
    if loaded.skipped_primitives > 0 {
        w.push(format!("{name}: skipped {} primitive(s) that are not triangles", loaded.skipped_primitives));
    }
    if m.covered == 0 {
        w.push(format!("{name}: no triangle covers a texel of the map (UVs outside [0, 1] need --wrap repeat)"));
    }
    if m.overlap_texels > 0 {
        w.push(format!(
            "{name}: UV islands overlap: {} texel(s) are covered by more than one triangle ({} triangle(s) lose texels); each such texel takes the first triangle in the file",
            m.overlap_texels, m.overlapping_triangles
        ));
    }
    w
}
