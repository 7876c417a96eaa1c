//! Reading a transfer's high mesh ([`load_high_mesh`]): indexed triangles with their normals,
//! and what they carry for the maps read off the hits: texture coordinates, vertex colours
//! (linear), materials and parts.

use super::read::{bad, read_soup};
use crate::error::Result;
use crate::math::mesh::carried::srgb_to_linear;
use crate::math::mesh::transfer::HighMesh;
use glam::Vec3;
use std::path::Path;

/// Reads a mesh whose surface rays hit (a transfer's high mesh) by its extension (.ply, .obj,
/// .gltf or .glb): indexed triangles, with the file's vertex normals or, where it has none,
/// area-weighted ones; its texture coordinates, colours (PLY's and OBJ's sRGB made linear) and
/// materials where it has them. A PLY file is one part and one material, both named by its stem.
pub fn load_high_mesh(path: &Path) -> Result<HighMesh> {
    let is_ply = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply"));
    let stem = || path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let high = if is_ply {
        let p = crate::io::mesh::ply::read(path)?;
        let parts = vec![(stem(), 0..(p.indices.len() / 3) as u32)];
        let colors = p.colors.iter().map(|c| [srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), c[3]]).collect();
        let mut material = crate::math::mesh::carried::HighMaterial::default_material();
        material.name = stem();
        HighMesh { positions: p.positions, normals: p.normals, indices: p.indices, parts, uvs: p.uvs, colors, materials: vec![material], ..HighMesh::default() }
    } else {
        let soup = read_soup(path, true)?;
        // Corners sharing a file vertex are one vertex.
        let mut index = vec![u32::MAX; soup.next_vertex as usize];
        let mut high = HighMesh::default();
        let (any_uvs, any_colors) = (soup.uvs.iter().any(|uv| !uv[0].is_nan()), soup.any_colors);
        for (k, &v) in soup.vertices.iter().enumerate() {
            let slot = &mut index[v as usize];
            if *slot == u32::MAX {
                *slot = high.positions.len() as u32;
                high.positions.push(soup.positions[k]);
                high.normals.push(soup.normals[k]);
                if any_uvs {
                    high.uvs.push(soup.uvs[k]);
                }
                if any_colors {
                    high.colors.push(soup.colors[k]);
                }
            }
            high.indices.push(*slot);
        }
        if soup.missing_normals {
            high.normals.clear();
        }
        // Each part's triangles, in the file's order; a part met again later is one more range.
        for (t, &part) in soup.triangle_parts.iter().enumerate() {
            let name = &soup.parts[part as usize];
            match high.parts.last_mut() {
                Some((n, range)) if n == name && range.end == t as u32 => range.end += 1,
                _ => high.parts.push((name.clone(), t as u32..t as u32 + 1)),
            }
        }
        high.materials = soup.materials;
        high.triangle_materials = soup.triangle_materials;
        high.warnings = soup.warnings;
        high
    };
    finish_high(path, high)
}

/// Checks a high mesh, and gives it area-weighted normals where it has none (or a zero one).
pub(super) fn finish_high(path: &Path, mut high: HighMesh) -> Result<HighMesh> {
    high.check().map_err(|m| bad(path, m))?;
    let zero = high.normals.iter().any(|n| n.iter().all(|&v| v == 0.0));
    if high.normals.len() != high.positions.len() || zero {
        high.generate_normals();
    } else {
        for n in &mut high.normals {
            *n = Vec3::from(*n).normalize().to_array();
        }
    }
    Ok(high)
}
