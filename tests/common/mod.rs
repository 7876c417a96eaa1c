//! Shared by the integration tests: a baker on the real Vulkan path with validation on, and the
//! angle metric.
#![allow(dead_code)]

pub mod meshes;

use bumpbake::{Baker, BakerOptions, Error};

/// `m` as the low mesh bumpbake reads: written as OBJ without tangents into `dir`, read back,
/// so its frames are MikkTSpace's as in a real bake.
pub fn low_mesh(m: &meshes::TestMesh, dir: &std::path::Path) -> bumpbake::math::mesh::Mesh {
    let path = dir.join("low.obj");
    meshes::write_obj(m, &path, meshes::Write { tangents: false, ..meshes::Write::default() });
    bumpbake::io::load_mesh(&path).unwrap().mesh
}

/// `m` as a high mesh of one part, its normals as given.
pub fn high_mesh(m: &meshes::TestMesh) -> bumpbake::math::mesh::transfer::HighMesh {
    let parts = vec![("high".to_string(), 0..(m.indices.len() / 3) as u32)];
    bumpbake::math::mesh::transfer::HighMesh {
        positions: m.positions.clone(),
        normals: m.normals.clone(),
        indices: m.indices.clone(),
        generated_normals: false,
        parts,
        ..Default::default()
    }
}

/// A validating baker, or `None` (with a loud notice) where this machine has no Vulkan device.
/// Under CI (`CI` set) a missing device or validation layer fails the test instead.
pub fn baker_with(tile: Option<u32>) -> Option<Baker> {
    match Baker::new(&BakerOptions { validation: true, tile, ..Default::default() }) {
        Ok(b) => {
            assert!(b.validation_enabled());
            Some(b)
        }
        Err(e @ (Error::NoLoader(_) | Error::NoDevice(_))) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: no Vulkan device here ({e}).\n*** Install libvulkan1 mesa-vulkan-drivers vulkan-validationlayers (make deps); under CI this fails.\n");
            None
        }
        Err(e) => panic!("cannot open a validating Vulkan device: {e}"),
    }
}

/// A validating baker whose shader bakes `texels` texels per invocation, or reads a shared-memory
/// tile where `shared`.
pub fn baker_shape(tile: Option<u32>, texels: u32, rows: u32, shared: bool) -> Option<Baker> {
    let options = BakerOptions {
        validation: true,
        tile,
        texels_per_invocation: Some(texels),
        texel_rows: Some(rows),
        shared_memory: Some(shared),
        ..Default::default()
    };
    let b = Baker::new(&options);
    match b {
        Ok(b) => Some(b),
        Err(_) => baker_with(tile).map(|_| unreachable!("the device opened without the option")),
    }
}

/// [`baker_with`] with tiles sized by the device.
pub fn baker() -> Option<Baker> {
    baker_with(None)
}

/// A validating baker on a device with ray queries; `None` (loudly) where there is none outside
/// CI. Under CI the test device must have them: `make deps` installs lavapipe from
/// bookworm-backports.
pub fn ray_baker() -> Option<Baker> {
    let baker = baker()?;
    if !baker.device().ray_queries {
        if std::env::var_os("CI").is_some() {
            panic!("{} has no ray queries; under CI the test device must (make deps installs Mesa 24.1+)", baker.device().label());
        }
        eprintln!(
            "\n*** SKIPPED: {} has no ray queries (VK_KHR_ray_query); make deps installs lavapipe with them.\n",
            baker.device().label()
        );
        return None;
    }
    Some(baker)
}

/// Fails the test if the validation layer said anything.
pub fn assert_no_validation_messages(baker: &Baker) {
    let messages = baker.validation_messages();
    assert!(messages.is_empty(), "validation layer reported {} message(s):\n{}", messages.len(), messages.join("\n"));
}

pub use bumpbake::math::normal::angle_deg;

/// Fails unless every normal of `got` is within 0.01° of the f64 reference bake of `field`.
pub fn assert_matches_reference(got: &bumpbake::NormalMap, field: &bumpbake::HeightField, s: &bumpbake::BakeSettings, what: &str) {
    let want = bumpbake::math::reference::bake(field, s);
    for (i, (g, r)) in got.texels.iter().zip(&want.normals).enumerate() {
        let a = angle_deg(widen(*g), *r);
        assert!(a < 0.01, "{what}: texel {i} is {a}° from the reference");
    }
}

/// f32 normal as f64.
pub fn widen(n: [f32; 3]) -> [f64; 3] {
    [n[0] as f64, n[1] as f64, n[2] as f64]
}

/// A small deterministic pseudo-random generator (xorshift), so tests need no crate.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Writes a PNG with raw sample bytes (16-bit samples big-endian).
pub fn write_png(path: &std::path::Path, w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(color);
    enc.set_depth(depth);
    enc.write_header().unwrap().write_image_data(data).unwrap();
}

/// Writes a 16-bit gray PNG.
pub fn write_gray16(path: &std::path::Path, w: u32, h: u32, samples: &[u16]) {
    let bytes: Vec<u8> = samples.iter().flat_map(|v| v.to_be_bytes()).collect();
    write_png(path, w, h, png::ColorType::Grayscale, png::BitDepth::Sixteen, &bytes);
}

/// Reads a 8/16-bit RGB PNG's codes.
pub fn read_png_codes(path: &std::path::Path) -> (u32, u32, Vec<u16>) {
    read_png_of(path, png::ColorType::Rgb)
}

/// Reads a 8/16-bit PNG's codes, its colour type `color`.
pub fn read_png_of(path: &std::path::Path, color: png::ColorType) -> (u32, u32, Vec<u16>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().expect("a small image")];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, color);
    let codes = match info.bit_depth {
        png::BitDepth::Eight => buf[..info.buffer_size()].iter().map(|&b| b as u16).collect(),
        png::BitDepth::Sixteen => buf[..info.buffer_size()].chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])).collect(),
        d => panic!("unexpected depth {d:?}"),
    };
    (info.width, info.height, codes)
}

/// The CLI binary, with validation on, or `None` (loudly) where no Vulkan device exists outside CI.
pub fn cli() -> Option<std::process::Command> {
    let probe = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake")).arg("devices").output().unwrap();
    if probe.status.code() == Some(3) && std::env::var_os("CI").is_none() {
        eprintln!("\n*** SKIPPED: no Vulkan device here ({}).\n*** Install libvulkan1 mesa-vulkan-drivers vulkan-validationlayers (make deps); under CI this fails.\n", String::from_utf8_lossy(&probe.stderr).trim());
        return None;
    }
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_bumpbake"));
    cmd.env("BUMPBAKE_VALIDATION", "1");
    Some(cmd)
}

/// A program's output, or `None` (loudly) where it is not installed outside CI; under CI its
/// absence fails the test. `package` is the Debian package that has it.
pub fn tool(program: &str, args: &[&str], package: &str) -> Option<std::process::Output> {
    match std::process::Command::new(program).args(args).output() {
        Ok(o) => Some(o),
        Err(_) if std::env::var_os("CI").is_none() => {
            eprintln!("\n*** SKIPPED: {program} is not installed (apt-get install {package}; make deps). Under CI this fails.\n");
            None
        }
        Err(e) => panic!("{program} is required under CI: {e}"),
    }
}
