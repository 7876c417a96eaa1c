//! MikkTSpace tangents for a mesh whose file has none ([`generate_tangents`]).

use crate::error::{Error, Result};
use crate::math::mesh::Mesh;
use glam::Vec3;

struct Mikk<'a>(&'a mut Mesh);

impl mikktspace::Geometry for Mikk<'_> {
    fn num_faces(&self) -> usize {
        self.0.triangles()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0.positions[3 * face + vert]
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.0.normals[3 * face + vert]
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.0.uvs[3 * face + vert]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.0.tangents[3 * face + vert] = tangent;
    }
}

/// Fills `mesh.tangents` with MikkTSpace's (the convention of Blender, Unity and Unreal).
pub fn generate_tangents(mesh: &mut Mesh) -> Result<()> {
    mesh.tangents = vec![[0.0; 4]; mesh.positions.len()];
    if !mikktspace::generate_tangents(&mut Mikk(mesh)) {
        return Err(Error::Codec("MikkTSpace could not generate tangents for this mesh".into()));
    }
    for t in &mut mesh.tangents {
        let v = Vec3::new(t[0], t[1], t[2]);
        let v = if v.length_squared() > 0.0 && v.is_finite() { v.normalize() } else { Vec3::X };
        *t = [v.x, v.y, v.z, if t[3] < 0.0 { -1.0 } else { 1.0 }];
    }
    Ok(())
}
