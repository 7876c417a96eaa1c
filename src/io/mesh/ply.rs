//! Stanford PLY (binary little- and big-endian, and ASCII): the vertex element's positions
//! (`x y z`), normals (`nx ny nz`) and texture coordinates (`s t`, `u v` or `texture_u
//! texture_v`) where present, and the face element's vertex lists, polygons split into fans.
//! Every defect (a header's counts or types, a file cut short, an index past the vertices) is
//! one [`Error::Decode`] naming the file. A binary file of float vertices and `uchar`-counted
//! `int` lists is read at memory speed: one pass, no per-value dispatch.

use crate::error::{Error, Result};
use std::path::Path;

/// A PLY mesh as indexed triangles.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlyMesh {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals, where the file has them (else empty).
    pub normals: Vec<[f32; 3]>,
    /// Vertex texture coordinates (v up), where the file has them (else empty).
    pub uvs: Vec<[f32; 2]>,
    /// Vertex colours as stored (sRGB codes over [0, 1]; alpha 1 where the file has none),
    /// where the file has `red green blue` (else empty).
    pub colors: Vec<[f32; 4]>,
    /// Three vertex indices a triangle.
    pub indices: Vec<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "char" | "int8" => Ty::I8,
            "uchar" | "uint8" => Ty::U8,
            "short" | "int16" => Ty::I16,
            "ushort" | "uint16" => Ty::U16,
            "int" | "int32" => Ty::I32,
            "uint" | "uint32" => Ty::U32,
            "float" | "float32" => Ty::F32,
            "double" | "float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Ty::F32 | Ty::F64)
    }

    /// The value at the start of `b` (at least `size()` bytes).
    fn read(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().expect("size checked");
                (if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
            }};
        }
        match self {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 => b[0] as f64,
            Ty::I16 => get!(i16, 2),
            Ty::U16 => get!(u16, 2),
            Ty::I32 => get!(i32, 4),
            Ty::U32 => get!(u32, 4),
            Ty::F32 => get!(f32, 4),
            Ty::F64 => get!(f64, 8),
        }
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar(String, Ty),
    List(String, Ty, Ty),
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Decode { path: path.to_path_buf(), message: message.into() }
}

/// Reads `path` as PLY.
pub fn read(path: &Path) -> Result<PlyMesh> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes).map_err(|m| bad(path, m))
}

/// Where the header ends, its format and elements.
fn header(bytes: &[u8]) -> std::result::Result<(usize, Format, Vec<Element>), String> {
    if !bytes.starts_with(b"ply") {
        return Err("not a PLY file (it does not start with 'ply')".into());
    }
    let end = bytes.windows(10).position(|w| w == b"end_header").ok_or("the PLY header has no end_header line")?;
    let mut body = end + 10;
    // The line ends with \n or \r\n.
    while body < bytes.len() && bytes[body] != b'\n' {
        body += 1;
    }
    body += 1;
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| "the PLY header is not text")?;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let line_no = n + 1;
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    other => return Err(format!("header line {line_no}: unknown PLY format '{other}'")),
                })
            }
            ["element", name, count] => {
                let count = count.parse().map_err(|_| format!("header line {line_no}: element '{name}' has count '{count}', not a number"))?;
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
            }
            ["property", "list", count, item, name] => {
                let e = elements.last_mut().ok_or(format!("header line {line_no}: a property before any element"))?;
                let (c, i) = (Ty::parse(count), Ty::parse(item));
                match (c, i) {
                    (Some(c), Some(i)) if !c.is_float() => e.properties.push(Property::List(name.to_string(), c, i)),
                    _ => return Err(format!("header line {line_no}: list property '{name}' has types '{count} {item}' (its count must be an integer type)")),
                }
            }
            ["property", ty, name] => {
                let e = elements.last_mut().ok_or(format!("header line {line_no}: a property before any element"))?;
                let ty = Ty::parse(ty).ok_or(format!("header line {line_no}: property '{name}' has unknown type '{ty}'"))?;
                e.properties.push(Property::Scalar(name.to_string(), ty));
            }
            _ => return Err(format!("header line {line_no}: cannot read '{}'", line.trim())),
        }
    }
    let format = format.ok_or("the PLY header has no format line")?;
    Ok((body.min(bytes.len()), format, elements))
}

/// Where the vertex element's wanted properties are: their index among its properties.
struct VertexLayout {
    position: [usize; 3],
    normal: Option<[usize; 3]>,
    uv: Option<[usize; 2]>,
    /// red, green, blue, alpha (alpha absent: 1), and the scale making a value a code in [0, 1].
    color: Option<([usize; 3], Option<usize>, f32)>,
}

fn vertex_layout(e: &Element) -> std::result::Result<VertexLayout, String> {
    let find = |names: &[&str]| {
        e.properties.iter().position(|p| matches!(p, Property::Scalar(n, _) if names.contains(&n.as_str())))
    };
    if let Some(Property::List(name, ..)) = e.properties.iter().find(|p| matches!(p, Property::List(..))) {
        return Err(format!("the vertex element has a list property '{name}'"));
    }
    let position = match (find(&["x"]), find(&["y"]), find(&["z"])) {
        (Some(x), Some(y), Some(z)) => [x, y, z],
        _ => return Err("the vertex element has no x, y and z properties".into()),
    };
    let normal = match (find(&["nx"]), find(&["ny"]), find(&["nz"])) {
        (Some(x), Some(y), Some(z)) => Some([x, y, z]),
        _ => None,
    };
    let uv = match (find(&["s", "u", "texture_u", "texture_s"]), find(&["t", "v", "texture_v", "texture_t"])) {
        (Some(u), Some(v)) => Some([u, v]),
        _ => None,
    };
    let color = match (find(&["red", "r", "diffuse_red"]), find(&["green", "g", "diffuse_green"]), find(&["blue", "b", "diffuse_blue"])) {
        (Some(r), Some(g), Some(b)) => {
            let alpha = find(&["alpha", "a", "diffuse_alpha"]);
            let mut scale = None;
            for k in [Some(r), Some(g), Some(b), alpha].into_iter().flatten() {
                let Property::Scalar(name, ty) = &e.properties[k] else { unreachable!("found as a scalar") };
                let s = match ty {
                    Ty::U8 => 1.0 / 255.0,
                    Ty::U16 => 1.0 / 65535.0,
                    Ty::F32 | Ty::F64 => 1.0,
                    other => return Err(format!("the colour property '{name}' is of type {other:?}: use uchar, ushort or float")),
                };
                if scale.is_some_and(|v| v != s) {
                    return Err("the colour properties have different types".into());
                }
                scale = Some(s);
            }
            Some(([r, g, b], alpha, scale.unwrap_or(1.0)))
        }
        _ => None,
    };
    Ok(VertexLayout { position, normal, uv, color })
}

fn parse(bytes: &[u8]) -> std::result::Result<PlyMesh, String> {
    let (body, format, elements) = header(bytes)?;
    let vi = elements.iter().position(|e| e.name == "vertex").ok_or("the PLY file has no vertex element")?;
    let fi = elements.iter().position(|e| e.name == "face").ok_or("the PLY file has no face element")?;
    let layout = vertex_layout(&elements[vi])?;
    let face_list = elements[fi]
        .properties
        .iter()
        .position(|p| matches!(p, Property::List(n, ..) if n == "vertex_indices" || n == "vertex_index"))
        .ok_or("the face element has no vertex_indices list")?;
    if let Some(Property::List(_, _, item)) = elements[fi].properties.get(face_list) {
        if item.is_float() {
            return Err(format!("the face element's vertex_indices are of type {item:?}, not an integer type"));
        }
    }
    let nv = elements[vi].count;
    let mut mesh = PlyMesh {
        positions: Vec::with_capacity(nv.min(1 << 28)),
        normals: Vec::new(),
        uvs: Vec::new(),
        colors: Vec::new(),
        indices: Vec::with_capacity(elements[fi].count.min(1 << 28) * 3),
    };
    let mut reader: Box<dyn Values> = match format {
        Format::Ascii => Box::new(Ascii::new(&bytes[body..])),
        Format::Little | Format::Big => Box::new(Binary { b: &bytes[body..], at: 0, big: format == Format::Big }),
    };
    for (k, e) in elements.iter().enumerate() {
        if k == vi {
            read_vertices(reader.as_mut(), e, &layout, &mut mesh)?;
        } else if k == fi {
            read_faces(reader.as_mut(), e, face_list, nv, &mut mesh)?;
        } else {
            for _ in 0..e.count {
                for p in &e.properties {
                    skip(reader.as_mut(), p, &e.name)?;
                }
            }
        }
    }
    Ok(mesh)
}

/// The body's values in order, as the header types them.
trait Values {
    /// The next value of type `ty`; `None` past the end or where it is not a number.
    fn next(&mut self, ty: Ty) -> Option<f64>;
    /// Where a binary body can be read in bulk: the rest of it, and a way to move on.
    fn bulk(&mut self) -> Option<(&[u8], &mut usize, bool)>;
}

struct Binary<'a> {
    b: &'a [u8],
    at: usize,
    big: bool,
}

impl Values for Binary<'_> {
    fn next(&mut self, ty: Ty) -> Option<f64> {
        let n = ty.size();
        let v = self.b.get(self.at..self.at + n).map(|s| ty.read(s, self.big))?;
        self.at += n;
        Some(v)
    }

    fn bulk(&mut self) -> Option<(&[u8], &mut usize, bool)> {
        Some((self.b, &mut self.at, self.big))
    }
}

struct Ascii<'a> {
    words: std::str::SplitAsciiWhitespace<'a>,
}

impl<'a> Ascii<'a> {
    fn new(b: &'a [u8]) -> Self {
        // A body that is not UTF-8 has no numbers to read past its first bad byte.
        let text = match std::str::from_utf8(b) {
            Ok(t) => t,
            Err(e) => std::str::from_utf8(&b[..e.valid_up_to()]).unwrap_or(""),
        };
        Self { words: text.split_ascii_whitespace() }
    }
}

impl Values for Ascii<'_> {
    fn next(&mut self, ty: Ty) -> Option<f64> {
        let w = self.words.next()?;
        if ty.is_float() {
            w.parse::<f64>().ok()
        } else {
            w.parse::<i64>().ok().map(|v| v as f64)
        }
    }

    fn bulk(&mut self) -> Option<(&[u8], &mut usize, bool)> {
        None
    }
}

fn short(what: &str, i: usize, count: usize) -> String {
    format!("the file ends (or a value is not a number) at {what} {i} of {count}: truncated or malformed")
}

fn read_vertices(r: &mut dyn Values, e: &Element, layout: &VertexLayout, mesh: &mut PlyMesh) -> std::result::Result<(), String> {
    let types: Vec<Ty> = e.properties.iter().map(|p| if let Property::Scalar(_, t) = p { *t } else { Ty::U8 }).collect();
    let (want_n, want_uv) = (layout.normal.is_some(), layout.uv.is_some());
    if want_n {
        mesh.normals.reserve(e.count.min(1 << 28));
    }
    if want_uv {
        mesh.uvs.reserve(e.count.min(1 << 28));
    }
    // All-f32 binary vertices: fixed offsets, one slice a vertex.
    if types.iter().all(|&t| t == Ty::F32) {
        let stride = 4 * types.len();
        if let Some((b, at, big)) = r.bulk() {
            let need = e.count.checked_mul(stride).ok_or("the vertex count overflows")?;
            let rest = &b[(*at).min(b.len())..];
            if rest.len() < need {
                return Err(short("vertex", rest.len() / stride.max(1), e.count));
            }
            let f = |v: &[u8], k: usize| {
                let a: [u8; 4] = v[4 * k..4 * k + 4].try_into().expect("in the stride");
                if big {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }
            };
            for v in rest[..need].chunks_exact(stride) {
                let p = layout.position;
                mesh.positions.push([f(v, p[0]), f(v, p[1]), f(v, p[2])]);
                if let Some(n) = layout.normal {
                    mesh.normals.push([f(v, n[0]), f(v, n[1]), f(v, n[2])]);
                }
                if let Some(t) = layout.uv {
                    mesh.uvs.push([f(v, t[0]), f(v, t[1])]);
                }
                if let Some((c, a, s)) = layout.color {
                    mesh.colors.push([f(v, c[0]) * s, f(v, c[1]) * s, f(v, c[2]) * s, a.map_or(1.0, |a| f(v, a) * s)]);
                }
            }
            *at += need;
            return Ok(());
        }
    }
    let mut values = vec![0f64; types.len()];
    for i in 0..e.count {
        for (k, &t) in types.iter().enumerate() {
            values[k] = r.next(t).ok_or_else(|| short("vertex", i, e.count))?;
        }
        let g = |k: usize| values[k] as f32;
        let p = layout.position;
        mesh.positions.push([g(p[0]), g(p[1]), g(p[2])]);
        if let Some(n) = layout.normal {
            mesh.normals.push([g(n[0]), g(n[1]), g(n[2])]);
        }
        if let Some(t) = layout.uv {
            mesh.uvs.push([g(t[0]), g(t[1])]);
        }
        if let Some((c, a, s)) = layout.color {
            mesh.colors.push([g(c[0]) * s, g(c[1]) * s, g(c[2]) * s, a.map_or(1.0, |a| g(a) * s)]);
        }
    }
    Ok(())
}

fn read_faces(r: &mut dyn Values, e: &Element, list: usize, nv: usize, mesh: &mut PlyMesh) -> std::result::Result<(), String> {
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    let check = |i: f64, face: usize| -> std::result::Result<u32, String> {
        if i >= 0.0 && (i as usize) < nv && i.fract() == 0.0 {
            Ok(i as u32)
        } else {
            Err(format!("face {face} has vertex index {i}, past the {nv} vertices"))
        }
    };
    // The common binary layout: one list property of uchar counts and (u)int indices.
    if let ([Property::List(_, Ty::U8, item @ (Ty::I32 | Ty::U32))], Some((b, at, big))) = (e.properties.as_slice(), r.bulk()) {
        let _ = item;
        let mut p = *at;
        for face in 0..e.count {
            let n = *b.get(p).ok_or_else(|| short("face", face, e.count))? as usize;
            p += 1;
            let s = b.get(p..p + 4 * n).ok_or_else(|| short("face", face, e.count))?;
            p += 4 * n;
            corners.clear();
            for k in 0..n {
                let a: [u8; 4] = s[4 * k..4 * k + 4].try_into().expect("in the slice");
                let v = if big { u32::from_be_bytes(a) } else { u32::from_le_bytes(a) };
                if v as usize >= nv {
                    return Err(format!("face {face} has vertex index {}, past the {nv} vertices", v as i32));
                }
                corners.push(v);
            }
            fan(&corners, face, &mut mesh.indices)?;
        }
        *at = p;
        return Ok(());
    }
    for face in 0..e.count {
        for (k, p) in e.properties.iter().enumerate() {
            match p {
                Property::List(_, count_ty, item) if k == list => {
                    let n = r.next(*count_ty).ok_or_else(|| short("face", face, e.count))?;
                    corners.clear();
                    for _ in 0..n as usize {
                        let i = r.next(*item).ok_or_else(|| short("face", face, e.count))?;
                        corners.push(check(i, face)?);
                    }
                    fan(&corners, face, &mut mesh.indices)?;
                }
                other => skip(r, other, &e.name)?,
            }
        }
    }
    Ok(())
}

/// A polygon as a fan of triangles from its first corner.
fn fan(corners: &[u32], face: usize, out: &mut Vec<u32>) -> std::result::Result<(), String> {
    if corners.len() < 3 {
        return Err(format!("face {face} has {} vertices (a face needs 3 or more)", corners.len()));
    }
    for k in 1..corners.len() - 1 {
        out.extend_from_slice(&[corners[0], corners[k], corners[k + 1]]);
    }
    Ok(())
}

fn skip(r: &mut dyn Values, p: &Property, element: &str) -> std::result::Result<(), String> {
    let cut = || format!("the file ends inside element '{element}': truncated or malformed");
    match p {
        Property::Scalar(_, t) => {
            r.next(*t).ok_or_else(cut)?;
        }
        Property::List(_, c, t) => {
            let n = r.next(*c).ok_or_else(cut)?;
            for _ in 0..n as usize {
                r.next(*t).ok_or_else(cut)?;
            }
        }
    }
    Ok(())
}

/// Writes `positions`, `normals` (where given, one per position) and the triangles `indices`
/// as binary little-endian PLY (float vertices, uchar/int faces), atomically: the high meshes
/// `make example` and `bench --transfer` make.
pub fn write(path: &Path, positions: &[[f32; 3]], normals: Option<&[[f32; 3]]>, indices: &[u32]) -> Result<()> {
    use std::io::Write as _;
    let mut head = format!("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n", positions.len());
    if normals.is_some() {
        head.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    head.push_str(&format!("element face {}\nproperty list uchar int vertex_indices\nend_header\n", indices.len() / 3));
    let mut out = Vec::with_capacity(head.len() + positions.len() * 24 + indices.len() / 3 * 13);
    out.extend_from_slice(head.as_bytes());
    for (i, p) in positions.iter().enumerate() {
        let n = normals.map(|n| n[i]);
        for v in p.iter().chain(n.iter().flatten()) {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    for t in indices.chunks_exact(3) {
        out.push(3);
        for &i in t {
            out.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    let mut file = crate::io::AtomicFile::create(path)?;
    file.writer().write_all(&out).map_err(|e| Error::io(path, e))?;
    file.commit()
}
