//! A mesh a program holds as arrays ([`MeshArrays`]: Python's dicts, Blender's evaluated
//! objects), checked and read as `crate::io::mesh` reads a file.

use crate::io::mesh::{bad, finish, finish_high, load_high_mesh, load_mesh, LoadedMesh, Soup};
use crate::error::Result;
use crate::math::mesh::carried::HighMaterial;
use crate::math::mesh::transfer::HighMesh;
use std::path::Path;

/// A mesh a program holds as indexed arrays (Python's dicts of numpy arrays, Blender's
/// evaluated objects): each vertex's position, normal, texture coordinate (v up, as OBJ and
/// Blender have them) and optional tangent (xyz and the sign w), and three indices a triangle.
/// It is checked as a file is, and named by `name` in errors and for `--match name`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshArrays {
    /// What errors and name matching call it.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals (a high mesh may leave them out: area-weighted ones are made).
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, v up (a high mesh needs none).
    pub uvs: Vec<[f32; 2]>,
    /// Three vertex indices a triangle.
    pub indices: Vec<u32>,
    /// Tangents with their sign (MikkTSpace's are made where none are given).
    pub tangents: Vec<[f32; 4]>,
    /// A high mesh's vertex colours, linear RGBA (none: empty).
    pub colors: Vec<[f32; 4]>,
    /// A high mesh's materials (none: the default one, white).
    pub materials: Vec<HighMaterial>,
    /// Per triangle, its material, an index into `materials` (none: all material 0).
    pub triangle_materials: Vec<u32>,
}

impl MeshArrays {
    /// Adds a material to a high mesh and returns its index (for `triangle_materials`):
    /// `base_color` its factor (linear RGBA), its textures added by [`MeshArrays::add_texture`].
    pub fn add_material(&mut self, name: &str, base_color: [f32; 4]) -> u32 {
        use crate::math::mesh::carried::MaterialSlot;
        let slots = vec![MaterialSlot { slot: "base_color", texture: None, factor: base_color }];
        self.materials.push(HighMaterial { name: name.to_string(), slots });
        self.materials.len() as u32 - 1
    }

    /// Gives material `material` a texture in `slot` (`base_color`, `roughness`, … as
    /// `--high-texture` names them): `width` × `height` texels of `channels` (1, 3 or 4) values
    /// over [0, 1], row-major, the top row v = 1 as an image's is; sRGB-encoded for the colour
    /// slots (`base_color`, `emissive`, `specular`), linear for the rest.
    pub fn add_texture(&mut self, material: u32, slot: &str, width: u32, height: u32, channels: usize, values: &[f32]) -> Result<()> {
        use crate::math::mesh::carried::{MaterialSlot, TextureRef, TextureSource, TextureWrap, SLOTS};
        let mesh = self.name.clone();
        let Some(m) = self.materials.get_mut(material as usize) else {
            return Err(bad(Path::new(&mesh), format!("material {material}: there are {} materials", self.materials.len())));
        };
        let what = |msg: String| bad(Path::new(&mesh), format!("material '{}', texture '{slot}': {msg}", m.name));
        let known = SLOTS.iter().find(|(n, _)| *n == slot).map(|(n, _)| *n);
        let slot = known.ok_or_else(|| what("not a slot (use base_color, roughness, metallic, metallic_roughness, occlusion, emissive, opacity, specular)".into()))?;
        let (w, h, c) = (width as usize, height as usize, channels);
        if ![1, 3, 4].contains(&c) || values.len() != w * h * c || w == 0 || h == 0 {
            return Err(what(format!("{} values for {w}x{h} texels of {c} channel(s) (1, 3 or 4)", values.len())));
        }
        let code = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        let rgba: Vec<u8> = values
            .chunks_exact(c)
            .flat_map(|t| match c {
                1 => [code(t[0]), code(t[0]), code(t[0]), 255],
                3 => [code(t[0]), code(t[1]), code(t[2]), 255],
                _ => [code(t[0]), code(t[1]), code(t[2]), code(t[3])],
            })
            .collect();
        let srgb = matches!(slot, "base_color" | "emissive" | "specular");
        let source = TextureSource::Pixels { name: format!("{mesh} material '{}' {slot}", m.name), width, height, rgba: std::sync::Arc::new(rgba) };
        let texture = TextureRef { source, srgb, wrap: [TextureWrap::Repeat; 2], channel: (c == 1).then_some(0) };
        // The base colour's factor multiplies its texture; another slot's texture is its value.
        let factor = m.slot("base_color").filter(|_| slot == "base_color").map_or([1.0; 4], |s| s.factor);
        m.slots.retain(|s| s.slot != slot);
        m.slots.push(MaterialSlot { slot, texture: Some(texture), factor });
        Ok(())
    }

    /// The arrays' lengths checked against the positions', and the indices against them.
    fn check(&self, low: bool) -> Result<()> {
        let path = Path::new(&self.name);
        let n = self.positions.len();
        let given = |len: usize, what: &str, needed: bool| -> Result<()> {
            match len {
                0 if needed => Err(bad(path, format!("the mesh has no {what}"))),
                0 => Ok(()),
                l if l != n => Err(bad(path, format!("{l} {what} for {n} positions: give one a vertex"))),
                _ => Ok(()),
            }
        };
        given(self.normals.len(), "normals", low)?;
        given(self.uvs.len(), "texture coordinates (uvs)", low)?;
        given(self.tangents.len(), "tangents", false)?;
        given(self.colors.len(), "colours", false)?;
        if self.indices.len() % 3 != 0 {
            return Err(bad(path, format!("{} indices: give three a triangle", self.indices.len())));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(path, format!("index {i} is past the {n} vertices")));
        }
        let (tris, m) = (self.indices.len() / 3, self.materials.len().max(1));
        if !self.triangle_materials.is_empty() && self.triangle_materials.len() != tris {
            return Err(bad(path, format!("{} material ids for {tris} triangles: give one a triangle", self.triangle_materials.len())));
        }
        if let Some(i) = self.triangle_materials.iter().find(|&&i| i as usize >= m) {
            return Err(bad(path, format!("material id {i} is past the {m} materials")));
        }
        Ok(())
    }

    /// The low mesh these arrays are, read as a file's corners are (degenerate triangles
    /// dropped, MikkTSpace tangents where none are given).
    pub(crate) fn low(&self) -> Result<LoadedMesh> {
        self.check(true)?;
        let mut soup = Soup::indexed(self.name.clone(), &self.positions, &self.normals, &self.uvs, &self.indices);
        // Given tangents are one a vertex: each corner takes its vertex's.
        soup.all_tangents = !self.tangents.is_empty();
        soup.tangents = self.indices.iter().filter_map(|&i| self.tangents.get(i as usize).copied()).collect();
        finish(Path::new(&self.name), soup)
    }

    /// The high mesh these arrays are: one part, named `name`.
    pub(crate) fn high(&self) -> Result<HighMesh> {
        self.check(false)?;
        let parts = vec![(self.name.clone(), 0..(self.indices.len() / 3) as u32)];
        let high = HighMesh {
            positions: self.positions.clone(),
            normals: self.normals.clone(),
            indices: self.indices.clone(),
            generated_normals: false,
            parts,
            uvs: self.uvs.clone(),
            colors: self.colors.clone(),
            materials: self.materials.clone(),
            triangle_materials: self.triangle_materials.clone(),
            ..HighMesh::default()
        };
        finish_high(Path::new(&self.name), high)
    }

    /// The arrays of a mesh file: a low mesh's corners (each its own vertex, as the bake reads
    /// them), or with `high` its shared vertices, parts joined.
    pub fn load(path: &Path, high: bool) -> Result<MeshArrays> {
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if high {
            let h = load_high_mesh(path)?;
            return Ok(MeshArrays {
                name,
                positions: h.positions,
                normals: h.normals,
                uvs: h.uvs,
                indices: h.indices,
                colors: h.colors,
                materials: h.materials,
                triangle_materials: h.triangle_materials,
                ..MeshArrays::default()
            });
        }
        let m = load_mesh(path)?.mesh;
        let indices = (0..m.positions.len() as u32).collect();
        Ok(MeshArrays { name, positions: m.positions, normals: m.normals, uvs: m.uvs, indices, tangents: m.tangents, ..MeshArrays::default() })
    }
}
