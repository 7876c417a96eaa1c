//! Shared by the integration tests: a baker on the real Vulkan path with validation on, and the
//! angle metric.
#![allow(dead_code)]

use bumpbake::{Baker, BakerOptions, Error};

/// A validating baker, or `None` (with a loud notice) where this machine has no Vulkan device.
/// Under CI (`CI` set) a missing device or validation layer fails the test instead.
pub fn baker_with(tile: Option<u32>) -> Option<Baker> {
    match Baker::new(&BakerOptions { validation: true, device: None, tile }) {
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

/// [`baker_with`] with tiles sized by the device.
pub fn baker() -> Option<Baker> {
    baker_with(None)
}

/// Fails the test if the validation layer said anything.
pub fn assert_no_validation_messages(baker: &Baker) {
    let messages = baker.validation_messages();
    assert!(messages.is_empty(), "validation layer reported {} message(s):\n{}", messages.len(), messages.join("\n"));
}

/// The angle between two vectors, in degrees (exact for tiny angles: atan2 of |a×b| and a·b).
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let cross = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let c = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    c.atan2(d).to_degrees()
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
