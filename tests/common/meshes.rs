//! Meshes the tests build, and writers for glTF (.gltf + .bin, .glb) and OBJ.
#![allow(dead_code)]

use std::f64::consts::PI;
use std::path::Path;

/// An indexed mesh; UVs with v up (OBJ's convention; flipped when written as glTF).
#[derive(Debug, Clone, Default)]
pub struct TestMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub tangents: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
}

/// What to leave out of a written file.
#[derive(Debug, Clone, Copy)]
pub struct Write {
    pub normals: bool,
    pub uvs: bool,
    pub tangents: bool,
    /// The node's column-major matrix.
    pub matrix: Option<[f32; 16]>,
}

impl Default for Write {
    fn default() -> Self {
        Self { normals: true, uvs: true, tangents: false, matrix: None }
    }
}

/// The analytic sphere's point at (long, lat): r (cos lat sin long, sin lat, cos lat cos long).
pub fn sphere_point(long: f64, lat: f64) -> [f64; 3] {
    [lat.cos() * long.sin(), lat.sin(), lat.cos() * long.cos()]
}

/// A UV sphere of radius 1 whose UVs are the lat/long map's: u = (long + π)/2π, v = (lat + π/2)/π;
/// the seam is duplicated, and the pole triangles that would be degenerate are left out.
/// Tangents are the analytic ∂P/∂long directions with w = +1.
pub fn uv_sphere(segments: u32, rings: u32) -> TestMesh {
    let mut m = TestMesh::default();
    for i in 0..=rings {
        let lat = PI / 2.0 - PI * i as f64 / rings as f64;
        for j in 0..=segments {
            let long = -PI + 2.0 * PI * j as f64 / segments as f64;
            let p = sphere_point(long, lat);
            m.positions.push(p.map(|v| v as f32));
            m.normals.push(p.map(|v| v as f32));
            m.uvs.push([((long + PI) / (2.0 * PI)) as f32, ((lat + PI / 2.0) / PI) as f32]);
            m.tangents.push([long.cos() as f32, 0.0, -long.sin() as f32, 1.0]);
        }
    }
    let at = |i: u32, j: u32| i * (segments + 1) + j;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            // Counter-clockwise seen from outside: north-west, south-west, south-east, north-east.
            if i != 0 {
                m.indices.extend([a, b, d]);
            }
            if i != rings - 1 {
                m.indices.extend([d, b, c]);
            }
        }
    }
    m
}

/// Appends a quad (two triangles) of the 4 corners given, with their UVs, normal and tangent.
pub fn push_quad(m: &mut TestMesh, p: [[f32; 3]; 4], uv: [[f32; 2]; 4], n: [f32; 3], t: [f32; 4]) {
    let base = m.positions.len() as u32;
    for k in 0..4 {
        m.positions.push(p[k]);
        m.normals.push(n);
        m.uvs.push(uv[k]);
        m.tangents.push(t);
    }
    m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// A unit cube centred at the origin, each face in its own cell of a 3×2 atlas (with margins),
/// the +X face's UVs mirrored along u. Tangents are left for MikkTSpace.
pub fn atlas_cube() -> TestMesh {
    let mut m = TestMesh::default();
    // (normal, u axis, v axis) per face; corners p = n + (±1) u + (±1) v, halved.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ];
    for (f, (n, u, v)) in faces.iter().enumerate() {
        let p = |su: f32, sv: f32| [0, 1, 2].map(|k| 0.5 * (n[k] + su * u[k] + sv * v[k]));
        let (cx, cy) = ((f % 3) as f32 / 3.0, (f / 3) as f32 / 2.0);
        let (u0, u1, v0, v1) = (cx + 0.0213, cx + 1.0 / 3.0 - 0.0187, cy + 0.0311, cy + 0.5 - 0.0277);
        let (ua, ub) = if f == 0 { (u1, u0) } else { (u0, u1) };
        push_quad(
            &mut m,
            [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
            [[ua, v0], [ub, v0], [ub, v1], [ua, v1]],
            *n,
            [u[0], u[1], u[2], 1.0],
        );
    }
    m
}

/// An N×N grid on the XY plane (z = 0, normal +Z) whose UVs run over `uv0`…`uv1`, the cells'
/// diagonals alternating.
pub fn grid_plane(n: u32, uv0: [f32; 2], uv1: [f32; 2]) -> TestMesh {
    let mut m = TestMesh::default();
    for i in 0..=n {
        for j in 0..=n {
            let (s, t) = (j as f32 / n as f32, i as f32 / n as f32);
            m.positions.push([s * 2.0 - 1.0, t * 2.0 - 1.0, 0.0]);
            m.normals.push([0.0, 0.0, 1.0]);
            m.uvs.push([uv0[0] + s * (uv1[0] - uv0[0]), uv0[1] + t * (uv1[1] - uv0[1])]);
            m.tangents.push([1.0, 0.0, 0.0, 1.0]);
        }
    }
    for i in 0..n {
        for j in 0..n {
            let a = i * (n + 1) + j;
            let (b, c, d) = (a + 1, a + n + 2, a + n + 1);
            // Alternate the diagonal so both directions of shared edges occur.
            if (i + j) % 2 == 0 {
                m.indices.extend([a, b, c, a, c, d]);
            } else {
                m.indices.extend([a, b, d, b, c, d]);
            }
        }
    }
    m
}

fn bounds(v: &[[f32; 3]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::MAX; 3];
    let mut hi = vec![f32::MIN; 3];
    for p in v {
        for k in 0..3 {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    (lo, hi)
}

/// One mesh of a written glTF file: its own node (with `write.matrix`) and one primitive of
/// `mode` (4 triangles, 5 strip, 6 fan, 1 lines).
pub struct Part<'a> {
    pub mesh: &'a TestMesh,
    pub write: Write,
    pub mode: u32,
}

/// Writes `m` as glTF: `.glb` (one file) or `.gltf` with a `.bin` beside it.
pub fn write_gltf(m: &TestMesh, path: &Path, w: Write) {
    write_gltf_parts(&[Part { mesh: m, write: w, mode: 4 }], path);
}

/// Writes several meshes, each with its node, as one glTF file.
pub fn write_gltf_parts(parts: &[Part], path: &Path) {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push = |bin: &mut Vec<u8>,
                    bytes: Vec<u8>,
                    count: usize,
                    kind: &str,
                    component: u32,
                    target: u32,
                    minmax: Option<(Vec<f32>, Vec<f32>)>|
     -> usize {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target}));
        bin.extend(bytes);
        let mut a = serde_json::json!({"bufferView": views.len() - 1, "componentType": component, "count": count, "type": kind});
        if let Some((lo, hi)) = minmax {
            a["min"] = serde_json::json!(lo);
            a["max"] = serde_json::json!(hi);
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    for part in parts {
        let (m, w) = (part.mesh, part.write);
        let mut attributes = serde_json::Map::new();
        let n = m.positions.len();
        let pos = push(&mut bin, f32s(m.positions.as_flattened()), n, "VEC3", 5126, 34962, Some(bounds(&m.positions)));
        attributes.insert("POSITION".into(), pos.into());
        if w.normals {
            let i = push(&mut bin, f32s(m.normals.as_flattened()), n, "VEC3", 5126, 34962, None);
            attributes.insert("NORMAL".into(), i.into());
        }
        if w.uvs {
            let flipped: Vec<[f32; 2]> = m.uvs.iter().map(|&[u, v]| [u, 1.0 - v]).collect();
            let i = push(&mut bin, f32s(flipped.as_flattened()), n, "VEC2", 5126, 34962, None);
            attributes.insert("TEXCOORD_0".into(), i.into());
        }
        if w.tangents {
            let i = push(&mut bin, f32s(m.tangents.as_flattened()), n, "VEC4", 5126, 34962, None);
            attributes.insert("TANGENT".into(), i.into());
        }
        let idx: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = push(&mut bin, idx, m.indices.len(), "SCALAR", 5125, 34963, None);
        meshes.push(serde_json::json!({"primitives": [{"attributes": attributes, "indices": indices, "mode": part.mode}]}));
        let mut node = serde_json::json!({"mesh": meshes.len() - 1});
        if let Some(matrix) = w.matrix {
            node["matrix"] = serde_json::json!(matrix);
        }
        nodes.push(node);
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let glb = path.extension().is_some_and(|e| e == "glb");
    let mut buffer = serde_json::json!({"byteLength": bin.len()});
    if !glb {
        let bin_name = path.with_extension("bin");
        std::fs::write(&bin_name, &bin).unwrap();
        buffer["uri"] = bin_name.file_name().unwrap().to_str().unwrap().into();
    }
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": (0..nodes.len()).collect::<Vec<_>>()}],
        "nodes": nodes,
        "meshes": meshes,
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    });
    let mut json = serde_json::to_vec(&doc).unwrap();
    if !glb {
        std::fs::write(path, json).unwrap();
        return;
    }
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((json.len() as u32).to_le_bytes());
    out.extend(0x4E4F534Au32.to_le_bytes());
    out.extend(&json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E4942u32.to_le_bytes());
    out.extend(&bin);
    std::fs::write(path, out).unwrap();
}

/// Writes `m` as OBJ (v, vt, vn with one index per corner).
pub fn write_obj(m: &TestMesh, path: &Path, w: Write) {
    let mut s = String::new();
    for p in &m.positions {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    if w.uvs {
        for t in &m.uvs {
            s += &format!("vt {} {}\n", t[0], t[1]);
        }
    }
    if w.normals {
        for n in &m.normals {
            s += &format!("vn {} {} {}\n", n[0], n[1], n[2]);
        }
    }
    for f in m.indices.chunks_exact(3) {
        let c = |i: u32| match (w.uvs, w.normals) {
            (true, true) => format!("{0}/{0}/{0}", i + 1),
            (true, false) => format!("{0}/{0}", i + 1),
            (false, true) => format!("{0}//{0}", i + 1),
            (false, false) => format!("{}", i + 1),
        };
        s += &format!("f {} {} {}\n", c(f[0]), c(f[1]), c(f[2]));
    }
    std::fs::write(path, s).unwrap();
}

/// An N×N grid over [lo, hi]² displaced to z = f(x, y), with its exact normals
/// (−∂f/∂x, −∂f/∂y, 1) normalized: a high mesh whose true surface is known.
pub fn displaced_grid(n: u32, lo: f64, hi: f64, f: impl Fn(f64, f64) -> (f64, [f64; 3])) -> TestMesh {
    let mut m = TestMesh::default();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (lo + (hi - lo) * j as f64 / n as f64, lo + (hi - lo) * i as f64 / n as f64);
            let (z, normal) = f(x, y);
            m.positions.push([x as f32, y as f32, z as f32]);
            m.normals.push(normal.map(|v| v as f32));
        }
    }
    for i in 0..n {
        for j in 0..n {
            let a = i * (n + 1) + j;
            m.indices.extend([a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]);
        }
    }
    m
}

/// Writes `m` as binary little-endian PLY: float x y z (and nx ny nz with `normals`), uchar/int
/// face lists. Written here byte by byte, apart from bumpbake's reader.
pub fn write_ply(m: &TestMesh, path: &Path, normals: bool) {
    let mut out = format!("ply\nformat binary_little_endian 1.0\ncomment bumpbake test mesh\nelement vertex {}\n", m.positions.len());
    out += "property float x\nproperty float y\nproperty float z\n";
    if normals {
        out += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    out += &format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", m.indices.len() / 3);
    let mut bytes = out.into_bytes();
    for (i, p) in m.positions.iter().enumerate() {
        let vals = if normals { [&p[..], &m.normals[i][..]].concat() } else { p.to_vec() };
        for v in vals {
            bytes.extend(v.to_le_bytes());
        }
    }
    for t in m.indices.chunks_exact(3) {
        bytes.push(3);
        for &i in t {
            bytes.extend((i as i32).to_le_bytes());
        }
    }
    std::fs::write(path, bytes).unwrap();
}

/// A grid of `cols`×`rows` quads over (s, t) ∈ [0, 1]², each corner placed and mapped by `at`
/// (position, normal, uv), appended to `m`.
pub fn grid_patch(m: &mut TestMesh, cols: u32, rows: u32, at: impl Fn(f64, f64) -> ([f64; 3], [f64; 3], [f64; 2])) {
    let base = m.positions.len() as u32;
    for j in 0..=rows {
        for i in 0..=cols {
            let (p, n, uv) = at(i as f64 / cols as f64, j as f64 / rows as f64);
            m.positions.push(p.map(|v| v as f32));
            m.normals.push(n.map(|v| v as f32));
            m.uvs.push(uv.map(|v| v as f32));
        }
    }
    for j in 0..rows {
        for i in 0..cols {
            let a = base + j * (cols + 1) + i;
            let (b, c, d) = (a + 1, a + cols + 2, a + cols + 1);
            m.indices.extend([a, b, c, a, c, d]);
        }
    }
}

/// The box [−a, a]³ with its edges and corners rounded to radius `r`, exactly: a grid of
/// `n`×`n` quads a face, each point p pushed onto the rounded surface (its nearest point c on
/// the inner box [r − a, a − r]³, then r along p − c), with its exact normal.
pub fn rounded_box(a: f64, r: f64, n: u32) -> TestMesh {
    let mut m = TestMesh::default();
    let faces: [([f64; 3], [f64; 3], [f64; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (f, u, v) in faces {
        grid_patch(&mut m, n, n, |s, t| {
            let p: [f64; 3] = std::array::from_fn(|k| a * (f[k] + u[k] * (2.0 * s - 1.0) + v[k] * (2.0 * t - 1.0)));
            let c = p.map(|x| x.clamp(r - a, a - r));
            let d: [f64; 3] = std::array::from_fn(|k| p[k] - c[k]);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let normal = d.map(|x| x / l);
            (std::array::from_fn(|k| c[k] + r * normal[k]), normal, [s, t])
        });
    }
    m
}
