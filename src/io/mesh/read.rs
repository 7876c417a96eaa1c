//! Reading meshes: glTF 2.0 (`.gltf` with its buffers, `.glb`) through the `gltf` crate,
//! Wavefront OBJ through `tobj` and PLY (`io::mesh::ply`), into the triangle corners of [`Mesh`], with MikkTSpace
//! tangents where the file has none. Every defect is an [`Error::Decode`] naming the file.

use crate::error::{Error, Result};
use crate::math::mesh::Mesh;
use super::tangents::generate_tangents;
use super::uri::{load_uri, percent_decode};
use crate::math::mesh::carried::{srgb_to_linear, HighMaterial};
use glam::{Mat3, Mat4, Vec3};
use std::path::{Path, PathBuf};

/// A mesh as read, with what reading it changed.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The triangles kept.
    pub mesh: Mesh,
    /// Triangles dropped because they have no area in space or in UV space.
    pub degenerate: usize,
    /// Whether the tangents were generated (MikkTSpace) rather than read.
    pub generated_tangents: bool,
    /// Primitives that are not triangles (points, lines), skipped.
    pub skipped_primitives: usize,
    /// The file's parts, by name: OBJ objects and groups (`o`, `g`), glTF nodes (or their
    /// meshes), the file's stem for PLY. What `transfer --match name` pairs.
    pub parts: Vec<String>,
    /// Per triangle kept, its part (an index into `parts`).
    pub triangle_parts: Vec<u32>,
}

pub(super) fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}

/// Corners read from a file, before checks: positions, normals and UVs (v up) per corner,
/// tangents if the file has them for every corner.
#[derive(Default)]
pub(super) struct Soup {
    pub(super) positions: Vec<[f32; 3]>,
    pub(super) normals: Vec<[f32; 3]>,
    pub(super) uvs: Vec<[f32; 2]>,
    pub(super) tangents: Vec<[f32; 4]>,
    pub(super) all_tangents: bool,
    pub(super) skipped_primitives: usize,
    /// Per corner, the file's vertex (unique across primitives): what shares a vertex.
    pub(super) vertices: Vec<u32>,
    /// Vertices read so far.
    pub(super) next_vertex: u32,
    /// Read as a high mesh: normals and texture coordinates may be missing (zeros then).
    pub(super) lenient: bool,
    /// Whether some corner had no normal in the file (lenient reads only).
    pub(super) missing_normals: bool,
    /// The parts' names, and each triangle's part.
    pub(super) parts: Vec<String>,
    pub(super) triangle_parts: Vec<u32>,
    /// Per corner, its linear RGBA colour (NaN where its vertex has none; lenient reads only).
    pub(super) colors: Vec<[f32; 4]>,
    /// Whether some corner has a colour.
    pub(super) any_colors: bool,
    /// The materials, and per triangle its material (lenient reads only).
    pub(super) materials: Vec<HighMaterial>,
    pub(super) triangle_materials: Vec<u32>,
    /// What reading warns of (a missing MTL file).
    pub(super) warnings: Vec<String>,
}

impl Soup {
    /// Indexed vertices (a PLY file's, a program's arrays) as one part's corners, each index's
    /// vertex copied to its corner. The indices are checked against the vertices before.
    pub(super) fn indexed(name: String, positions: &[[f32; 3]], normals: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[u32]) -> Soup {
        let mut soup = Soup { next_vertex: positions.len() as u32, ..Soup::default() };
        let part = soup.part(name);
        soup.triangle_parts = vec![part; indices.len() / 3];
        for &i in indices {
            let i = i as usize;
            soup.vertices.push(i as u32);
            soup.positions.push(positions[i]);
            soup.normals.push(normals[i]);
            soup.uvs.push(uvs[i]);
        }
        soup
    }

    /// The index of the default material, added on first use.
    pub(super) fn default_material(&mut self) -> u32 {
        match self.materials.iter().position(|m| *m == HighMaterial::default_material()) {
            Some(i) => i as u32,
            None => {
                self.materials.push(HighMaterial::default_material());
                self.materials.len() as u32 - 1
            }
        }
    }

    /// Starts a part named `name` (or continues the last one of that name).
    pub(super) fn part(&mut self, name: String) -> u32 {
        match self.parts.iter().position(|p| *p == name) {
            Some(i) => i as u32,
            None => {
                self.parts.push(name);
                self.parts.len() as u32 - 1
            }
        }
    }
}

/// The files a mesh reads: the file itself, for `.gltf` the buffer files it names, and the
/// textures its materials name (`io::mesh::materials`): what an up-to-date check must
/// fingerprint. A file that does not parse names only itself.
pub fn files(path: &Path) -> Vec<PathBuf> {
    let mut out = vec![path.to_path_buf()];
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf")) {
        if let Ok(g) = std::fs::read(path).map_err(drop).and_then(|b| gltf::Gltf::from_slice(&b).map_err(drop)) {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            for buffer in g.document.buffers() {
                if let gltf::buffer::Source::Uri(uri) = buffer.source() {
                    if !uri.starts_with("data:") {
                        out.push(base.join(percent_decode(uri)));
                    }
                }
            }
        }
    }
    out.extend(super::materials::texture_files(path));
    out
}

/// Reads `path` by its extension (.gltf, .glb, .obj or .ply).
pub fn load_mesh(path: &Path) -> Result<LoadedMesh> {
    finish(path, read_soup(path, false)?)
}

pub(super) fn read_soup(path: &Path, lenient: bool) -> Result<Soup> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let read = || -> Result<Soup> {
        match ext.as_deref() {
            Some("gltf" | "glb") => read_gltf(path, lenient),
            Some("obj") => read_obj(path, lenient),
            Some("ply") => read_ply_corners(path),
            _ => Err(Error::Usage(format!("{}: unknown mesh format (use .gltf, .glb, .obj or .ply)", path.display()))),
        }
    };
    // The readers index buffers the file describes; a panic there is a malformed file.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(read))
        .map_err(|_| bad(path, "malformed mesh (its accessors point outside its buffers)"))?
}

/// A PLY file as triangle corners (the mesh bake's and a transfer's low mesh).
fn read_ply_corners(path: &Path) -> Result<Soup> {
    let p = crate::io::mesh::ply::read(path)?;
    if p.normals.is_empty() {
        return Err(bad(path, "the mesh has no vertex normals (nx, ny, nz); export it with normals"));
    }
    if p.uvs.is_empty() {
        return Err(bad(path, "the mesh has no texture coordinates (s, t)"));
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(Soup::indexed(name, &p.positions, &p.normals, &p.uvs, &p.indices))
}

fn read_gltf(path: &Path, lenient: bool) -> Result<Soup> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| bad(path, format!("not a valid glTF 2.0 file: {e}")))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in gltf.document.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                gltf.blob.clone().ok_or_else(|| bad(path, "buffer 0 refers to a binary chunk the file does not have"))?
            }
            gltf::buffer::Source::Uri(uri) => load_uri(path, &base, uri)?,
        };
        if data.len() < buffer.length() {
            return Err(bad(
                path,
                format!(
                    "buffer {} holds {} bytes, fewer than the {} it declares (truncated?)",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    let mut soup = Soup { all_tangents: true, lenient, ..Soup::default() };
    let doc = &gltf.document;
    if lenient {
        let images = super::materials::gltf_images(path, doc, &buffers)?;
        soup.materials = doc.materials().map(|m| super::materials::gltf_material(&m, &images)).collect();
    }
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    match scene {
        Some(scene) => {
            for node in scene.nodes() {
                walk(path, &node, Mat4::IDENTITY, &buffers, &mut soup)?;
            }
        }
        None => {
            for mesh in doc.meshes() {
                let part = mesh.name().map_or_else(|| format!("mesh {}", mesh.index()), str::to_string);
                add_gltf_mesh(path, &mesh, &part, Mat4::IDENTITY, &buffers, &mut soup)?;
            }
        }
    }
    Ok(soup)
}

fn walk(path: &Path, node: &gltf::Node, parent: Mat4, buffers: &[Vec<u8>], soup: &mut Soup) -> Result<()> {
    let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(mesh) = node.mesh() {
        let part = node.name().or(mesh.name()).map_or_else(|| format!("node {}", node.index()), str::to_string);
        add_gltf_mesh(path, &mesh, &part, m, buffers, soup)?;
    }
    for child in node.children() {
        walk(path, &child, m, buffers, soup)?;
    }
    Ok(())
}

fn add_gltf_mesh(path: &Path, mesh: &gltf::Mesh, part: &str, m: Mat4, buffers: &[Vec<u8>], soup: &mut Soup) -> Result<()> {
    let name = mesh.name().map_or_else(|| format!("mesh {}", mesh.index()), |n| format!("mesh '{n}'"));
    for prim in mesh.primitives() {
        let mode = prim.mode();
        if !matches!(mode, gltf::mesh::Mode::Triangles | gltf::mesh::Mode::TriangleStrip | gltf::mesh::Mode::TriangleFan) {
            soup.skipped_primitives += 1;
            continue;
        }
        let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
        let positions: Vec<[f32; 3]> = reader.read_positions().ok_or_else(|| bad(path, format!("{name} has no POSITION")))?.collect();
        let normals: Vec<[f32; 3]> = match reader.read_normals() {
            Some(n) => n.collect(),
            None if soup.lenient => {
                soup.missing_normals = true;
                vec![[0.0; 3]; positions.len()]
            }
            None => return Err(bad(path, format!("{name} has no vertex normals (NORMAL); export the mesh with normals"))),
        };
        // A high mesh's UVs are the set its base colour reads.
        let set = if soup.lenient { super::materials::gltf_uv_set(&prim.material()) } else { 0 };
        let uvs: Vec<[f32; 2]> = match reader.read_tex_coords(set) {
            Some(t) => t.into_f32().collect(),
            None if soup.lenient => vec![[f32::NAN; 2]; positions.len()],
            None => return Err(bad(path, format!("{name} has no texture coordinates (TEXCOORD_0)"))),
        };
        let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(Iterator::collect);
        // COLOR_0 is linear (vec3 or vec4, float or normalized integers).
        let colors: Option<Vec<[f32; 4]>> = if soup.lenient { reader.read_colors(0).map(|c| c.into_rgba_f32().collect()) } else { None };
        let n = positions.len();
        if normals.len() != n || uvs.len() != n || tangents.as_ref().is_some_and(|t| t.len() != n) || colors.as_ref().is_some_and(|c| c.len() != n) {
            return Err(bad(path, format!("{name}: its attributes have different vertex counts")));
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(path, format!("{name}: index {i} is past its {n} vertices")));
        }
        let indices = triangle_list(mode, &indices);
        let base = soup.next_vertex;
        soup.next_vertex = base.checked_add(n as u32).ok_or_else(|| bad(path, "more than 2^32 vertices"))?;
        let normal_m = Mat3::from_mat4(m).inverse().transpose();
        let linear = Mat3::from_mat4(m);
        let mirror = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
        soup.all_tangents &= tangents.is_some();
        let part = soup.part(part.to_string());
        soup.triangle_parts.extend(std::iter::repeat_n(part, indices.len() / 3));
        if soup.lenient {
            let material = match prim.material().index() {
                Some(i) => i as u32,
                None => soup.default_material(),
            };
            soup.triangle_materials.extend(std::iter::repeat_n(material, indices.len() / 3));
            soup.any_colors |= colors.is_some();
        }
        for tri in indices.chunks_exact(3) {
            // A mirroring transform reverses the winding; keep the normals outward as given.
            for &i in tri {
                let i = i as usize;
                soup.vertices.push(base + i as u32);
                soup.positions.push(m.transform_point3(Vec3::from(positions[i])).to_array());
                soup.normals.push((normal_m * Vec3::from(normals[i])).to_array());
                let [u, v] = uvs[i];
                soup.uvs.push([u, 1.0 - v]);
                if soup.lenient {
                    soup.colors.push(colors.as_ref().map_or([f32::NAN; 4], |c| c[i]));
                }
                if let Some(t) = &tangents {
                    let [x, y, z, w] = t[i];
                    let t3 = linear * Vec3::new(x, y, z);
                    soup.tangents.push([t3.x, t3.y, t3.z, w * mirror]);
                }
            }
        }
    }
    Ok(())
}

/// A primitive's indices as a triangle list: strips alternate their winding, fans share the
/// first vertex.
fn triangle_list(mode: gltf::mesh::Mode, indices: &[u32]) -> Vec<u32> {
    use gltf::mesh::Mode;
    let n = indices.len();
    match mode {
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .flat_map(
                |i| if i % 2 == 0 { [indices[i], indices[i + 1], indices[i + 2]] } else { [indices[i + 1], indices[i], indices[i + 2]] },
            )
            .collect(),
        Mode::TriangleFan => (1..n.saturating_sub(1)).flat_map(|i| [indices[0], indices[i], indices[i + 1]]).collect(),
        _ => indices.to_vec(),
    }
}

fn read_obj(path: &Path, lenient: bool) -> Result<Soup> {
    let options = tobj::LoadOptions { single_index: true, triangulate: true, ignore_points: true, ignore_lines: true };
    let (models, materials) = tobj::load_obj(path, &options).map_err(|e| bad(path, format!("not a readable OBJ file: {e}")))?;
    let mut soup = Soup { lenient, ..Soup::default() };
    if lenient {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        match materials {
            Ok(m) => soup.materials = m.iter().map(|m| super::materials::obj_material(&dir, m)).collect(),
            // tobj reports a missing MTL file, and one that fails to parse, as an error.
            Err(e) if models.iter().any(|m| m.mesh.material_id.is_some()) || obj_names_mtl(path) => {
                soup.warnings.push(format!("{}: its MTL file cannot be read ({e}): its materials are white", path.display()))
            }
            Err(_) => {}
        }
    }
    for model in &models {
        let m = &model.mesh;
        let n = m.positions.len() / 3;
        if m.indices.is_empty() {
            continue;
        }
        let (has_normals, has_uvs) = (m.normals.len() == 3 * n, m.texcoords.len() == 2 * n);
        if !has_normals && !lenient {
            return Err(bad(path, format!("object '{}' has no vertex normals (vn); export the mesh with normals", model.name)));
        }
        if !has_uvs && !lenient {
            return Err(bad(path, format!("object '{}' has no texture coordinates (vt)", model.name)));
        }
        soup.missing_normals |= !has_normals;
        let part = soup.part(model.name.clone());
        soup.triangle_parts.extend(std::iter::repeat_n(part, m.indices.len() / 3));
        let has_colors = m.vertex_color.len() == 3 * n;
        if lenient {
            let material = match m.material_id {
                Some(i) if i < soup.materials.len() => i as u32,
                _ => soup.default_material(),
            };
            soup.triangle_materials.extend(std::iter::repeat_n(material, m.indices.len() / 3));
            soup.any_colors |= has_colors;
        }
        if let Some(&i) = m.indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(path, format!("object '{}': index {i} is past its {n} vertices", model.name)));
        }
        for &i in &m.indices {
            let i = i as usize;
            soup.vertices.push(soup.next_vertex + i as u32);
            soup.positions.push([m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]]);
            soup.normals.push(if has_normals { [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]] } else { [0.0; 3] });
            let missing = if lenient { f32::NAN } else { 0.0 };
            soup.uvs.push(if has_uvs { [m.texcoords[2 * i], m.texcoords[2 * i + 1]] } else { [missing; 2] });
            if lenient {
                // OBJ's `v x y z r g b` colours are sRGB, as ZBrush, MeshLab and Meshroom write them.
                let c = |k: usize| srgb_to_linear(m.vertex_color[3 * i + k]);
                soup.colors.push(if has_colors { [c(0), c(1), c(2), 1.0] } else { [f32::NAN; 4] });
            }
        }
        soup.next_vertex = soup.next_vertex.checked_add(n as u32).ok_or_else(|| bad(path, "more than 2^32 vertices"))?;
    }
    Ok(soup)
}

/// Whether an OBJ file has an `mtllib` line.
fn obj_names_mtl(path: &Path) -> bool {
    std::fs::read_to_string(path).is_ok_and(|t| t.lines().any(|l| l.trim_start().starts_with("mtllib")))
}

/// Checks the corners, drops degenerate triangles, and generates tangents where needed.
pub(super) fn finish(path: &Path, soup: Soup) -> Result<LoadedMesh> {
    if soup.positions.len() < 3 {
        return Err(bad(path, "the mesh has no triangles"));
    }
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    for (i, ((p, n), uv)) in soup.positions.iter().zip(&soup.normals).zip(&soup.uvs).enumerate() {
        let what = if !finite(p) {
            "position"
        } else if !finite(n) {
            "normal"
        } else if !finite(uv) {
            "texture coordinate"
        } else {
            continue;
        };
        return Err(bad(path, format!("triangle {} has a NaN or infinite {what}", i / 3)));
    }
    let with_tangents = soup.all_tangents && soup.tangents.len() == soup.positions.len();
    if with_tangents {
        if let Some(i) = soup.tangents.iter().position(|t| !finite(t) || Vec3::new(t[0], t[1], t[2]).length_squared() == 0.0) {
            return Err(bad(path, format!("triangle {} has a NaN, infinite or zero tangent", i / 3)));
        }
    }
    let mut mesh = Mesh::default();
    let mut degenerate = 0;
    let mut triangle_parts = Vec::new();
    for t in 0..soup.positions.len() / 3 {
        let c = 3 * t..3 * t + 3;
        let p: Vec<Vec3> = soup.positions[c.clone()].iter().map(|&p| Vec3::from(p)).collect();
        let uv: Vec<glam::Vec2> = soup.uvs[c.clone()].iter().map(|&p| glam::Vec2::from(p)).collect();
        let area = (p[1] - p[0]).cross(p[2] - p[0]).length();
        let uv_area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        if !(area > 0.0 && area.is_finite()) || uv_area == 0.0 {
            degenerate += 1;
            continue;
        }
        triangle_parts.push(soup.triangle_parts.get(t).copied().unwrap_or(0));
        for k in c.clone() {
            let n = Vec3::from(soup.normals[k]);
            if n.length_squared() == 0.0 {
                return Err(bad(path, format!("triangle {t} has a zero-length normal")));
            }
            mesh.vertices.push(soup.vertices[k]);
            mesh.positions.push(soup.positions[k]);
            mesh.normals.push(n.normalize().to_array());
            mesh.uvs.push(soup.uvs[k]);
            if with_tangents {
                let q = soup.tangents[k];
                let t3 = Vec3::new(q[0], q[1], q[2]).normalize();
                mesh.tangents.push([t3.x, t3.y, t3.z, if q[3] < 0.0 { -1.0 } else { 1.0 }]);
            }
        }
    }
    if mesh.triangles() == 0 {
        return Err(bad(path, format!("all {degenerate} triangles are degenerate (no area in space or in UV space)")));
    }
    if !with_tangents {
        generate_tangents(&mut mesh).map_err(|e| e.reading(path))?;
    }
    let parts = if soup.parts.is_empty() { vec![String::new()] } else { soup.parts };
    Ok(LoadedMesh { mesh, degenerate, generated_tangents: !with_tangents, skipped_primitives: soup.skipped_primitives, parts, triangle_parts })
}
