//! A mesh a program holds as arrays ([`MeshArrays`]: Python's dicts, Blender's evaluated
//! objects), checked and read as `crate::io::mesh` reads a file.

use crate::io::mesh::{bad, finish, finish_high, load_high_mesh, load_mesh, LoadedMesh, Soup};
use crate::error::Result;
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
}

impl MeshArrays {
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
        if self.indices.len() % 3 != 0 {
            return Err(bad(path, format!("{} indices: give three a triangle", self.indices.len())));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(path, format!("index {i} is past the {n} vertices")));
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
            return Ok(MeshArrays { name, positions: h.positions, normals: h.normals, indices: h.indices, ..MeshArrays::default() });
        }
        let m = load_mesh(path)?.mesh;
        let indices = (0..m.positions.len() as u32).collect();
        Ok(MeshArrays { name, positions: m.positions, normals: m.normals, uvs: m.uvs, indices, tangents: m.tangents })
    }
}
