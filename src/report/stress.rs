//! The numerical stability suite: stiff and extreme inputs, every kernel, wrap mode and a ladder
//! of strengths from 0 to f32::MAX. `bumpbake report --stress` prints it; `tests/stress.rs`
//! checks the same requirements on its own.

use super::accuracy::angle_deg;
use crate::bake::Baker;
use crate::error::{Error, Result};
use crate::io::{decode_normals, encode_normals, EncodeOptions, ExrDepth, OutputFormat, PngBits};
use crate::math::reference;
use crate::vocab::{BakeSettings, Green, Outputs, Scale};
use crate::vocab::{HeightField, SampleDepth};
use crate::vocab::{Kernel, Wrap};

/// The strengths every stress field is baked with, in increasing order.
pub const STRENGTHS: [f64; 7] = [0.0, 1e-30, 1e-6, 1.0, 1e6, 1e30, f32::MAX as f64];

/// Largest allowed deviation from unit length: f32 output, f16 EXR and 16-bit PNG read back,
/// and 8-bit PNG read back (half a code per component: √3 · 0.5/127.5).
pub const UNIT_TOLERANCE: [(&str, f64); 4] = [("f32", 1e-6), ("exr-f16", 1e-3), ("png16", 1e-3), ("png8", 7e-3)];

/// The encodings read back for the unit-length check, after f32: EXR f16, PNG 16, PNG 8.
const REREAD: [(OutputFormat, PngBits); 3] =
    [(OutputFormat::Exr, PngBits::Sixteen), (OutputFormat::Png, PngBits::Sixteen), (OutputFormat::Png, PngBits::Eight)];

/// One stress input.
#[derive(Debug, Clone)]
pub struct StressField {
    /// What it is.
    pub name: &'static str,
    /// The heights.
    pub field: HeightField,
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The stiff and extreme inputs (NaN and ±Inf are not here: they are refused, see
/// [`nonfinite_is_refused`]).
pub fn fields() -> Vec<StressField> {
    let mut rng = Lcg(0x5EED);
    let mut random =
        |w: u32, h: u32, depth: SampleDepth| HeightField::from_fn(w, h, depth, |_, _| ((rng.next() * 65535.0).round() / 65535.0) as f32);
    let f = |name, field| StressField { name, field };
    vec![
        f("constant", HeightField::from_fn(16, 16, SampleDepth::U16, |_, _| 0.5)),
        f("impulse", HeightField::from_fn(15, 15, SampleDepth::U16, |c, r| if (c, r) == (7, 7) { 1.0 } else { 0.0 })),
        f("checker (Nyquist)", HeightField::from_fn(16, 16, SampleDepth::U8, |c, r| ((c + r) % 2) as f32)),
        f("full-range step", HeightField::from_fn(16, 16, SampleDepth::U16, |c, _| if c >= 8 { 1.0 } else { 0.0 })),
        f("8-bit ramp, 1 code/1000 texels", HeightField::from_fn(3000, 3, SampleDepth::U8, |c, _| (c / 1000) as f32 / 255.0)),
        f("1x1", random(1, 1, SampleDepth::U16)),
        f("1x9", random(1, 9, SampleDepth::U16)),
        f("9x1", random(9, 1, SampleDepth::U16)),
        f("2x2", random(2, 2, SampleDepth::U16)),
        f("3x3", random(3, 3, SampleDepth::U16)),
        f("float ±1e30", {
            let mut r = Lcg(7);
            HeightField::from_fn(9, 9, SampleDepth::F32, |_, _| {
                let v = (0.5 + 0.5 * r.next()) * 1e30;
                (if r.next() < 0.5 { -v } else { v }) as f32
            })
        }),
        f("float subnormals", {
            let mut r = Lcg(9);
            HeightField::from_fn(9, 9, SampleDepth::F32, |_, _| (r.next() * 1e-39) as f32)
        }),
    ]
}

/// Bakes a field with a NaN and one with +Inf and checks both are refused naming the texel.
pub fn nonfinite_is_refused(baker: &mut Baker) -> bool {
    [f32::NAN, f32::INFINITY, f32::NEG_INFINITY].into_iter().all(|bad| {
        let field = HeightField::from_fn(5, 4, SampleDepth::F32, |c, r| if (c, r) == (3, 2) { bad } else { 0.0 });
        matches!(baker.bake(&field, &BakeSettings::default(), Outputs::ALL),
            Err(Error::NonFinite(n)) if n.row == 2 && n.column == 3)
    })
}

/// What the suite found for one field, over every kernel, wrap mode and strength.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StressRow {
    /// The field.
    pub field: &'static str,
    /// Bakes run.
    pub bakes: usize,
    /// Every normal and derivative finite.
    pub finite: bool,
    /// Largest | |n| − 1 |, per [`UNIT_TOLERANCE`] entry.
    pub unit_error: [f64; 4],
    /// Strength 0 gave exactly (0, 0, 1) everywhere.
    pub zero_exact: bool,
    /// The tilt from vertical never decreased as the strength grew.
    pub monotonic: bool,
    /// At f32::MAX: horizontal along −∇h, or (0, 0, 1) where the gradient is exactly zero.
    pub limit_ok: bool,
    /// Largest angle between GPU and f64 reference, degrees.
    pub max_angle_deg: f64,
}

impl StressRow {
    /// Whether every requirement holds (the reference angle under 0.01°).
    pub fn passed(&self) -> bool {
        self.finite
            && self.zero_exact
            && self.monotonic
            && self.limit_ok
            && self.max_angle_deg < 0.01
            && self.unit_error.iter().zip(UNIT_TOLERANCE).all(|(e, (_, tol))| *e <= tol)
    }
}

fn tilt_deg(n: [f32; 3]) -> f64 {
    ((n[0] as f64).hypot(n[1] as f64)).atan2(n[2] as f64).to_degrees()
}

fn unit_error(texels: &[[f32; 3]]) -> f64 {
    texels
        .iter()
        .map(|n| ((n[0] as f64).powi(2) + (n[1] as f64).powi(2) + (n[2] as f64).powi(2)).sqrt() - 1.0)
        .fold(0.0, |m, e| m.max(e.abs()))
}

/// Runs the suite on `baker`.
pub fn run(baker: &mut Baker, mut progress: impl FnMut(&str)) -> Result<Vec<StressRow>> {
    let mut rows = Vec::new();
    for sf in fields() {
        progress(sf.name);
        let mut row = StressRow {
            field: sf.name,
            bakes: 0,
            finite: true,
            unit_error: [0.0; 4],
            zero_exact: true,
            monotonic: true,
            limit_ok: true,
            max_angle_deg: 0.0,
        };
        for kernel in Kernel::ALL {
            for wrap in Wrap::ALL {
                let mut previous: Option<Vec<f64>> = None;
                for strength in STRENGTHS {
                    let s = BakeSettings {
                        kernel,
                        wrap_u: wrap,
                        wrap_v: wrap,
                        scale: Scale::strength(strength),
                        green: Green::Up,
                        ..Default::default()
                    };
                    let baked = baker.bake(&sf.field, &s, Outputs::ALL)?;
                    let normals = baked.normals.expect("planned");
                    let derivs = baked.derivatives.expect("planned");
                    let want = reference::bake(&sf.field, &s);
                    row.bakes += 1;
                    row.finite &= normals.texels.iter().flatten().chain(derivs.texels.iter().flatten()).all(|v| v.is_finite());
                    row.unit_error[0] = row.unit_error[0].max(unit_error(&normals.texels));
                    for (i, (format, bits)) in REREAD.into_iter().enumerate() {
                        let mut bytes = std::io::Cursor::new(Vec::new());
                        let enc = EncodeOptions { depth: ExrDepth::F16, bits, ..Default::default() };
                        encode_normals(&mut bytes, &normals, format, &enc)?;
                        let back = decode_normals(bytes.get_ref())?;
                        row.unit_error[i + 1] = row.unit_error[i + 1].max(unit_error(&back.texels));
                    }
                    if strength == 0.0 {
                        row.zero_exact &= normals.texels.iter().all(|n| *n == [0.0, 0.0, 1.0]);
                    }
                    for (g, r) in normals.texels.iter().zip(&want.normals) {
                        row.max_angle_deg = row.max_angle_deg.max(angle_deg([g[0] as f64, g[1] as f64, g[2] as f64], *r));
                    }
                    let tilts: Vec<f64> = normals.texels.iter().map(|n| tilt_deg(*n)).collect();
                    if let Some(prev) = &previous {
                        row.monotonic &= tilts.iter().zip(prev).all(|(t, p)| *t >= p - 1e-5);
                    }
                    previous = Some(tilts);
                    if strength == f32::MAX as f64 {
                        row.limit_ok &= limit_holds(&sf.field, &s, &normals.texels);
                    }
                }
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

/// At the largest strength each normal is (0, 0, 1) where the reference gradient is exactly
/// zero, and the horizontal unit vector along −∇h wherever the slope S·|∇h| exceeds 10⁷ (then
/// the exact n.z is below 10⁻⁷). Gradients so small that S·|∇h| stays moderate (subnormal
/// heights) keep a finite tilt, which the reference comparison covers.
pub fn limit_holds(field: &HeightField, s: &BakeSettings, normals: &[[f32; 3]]) -> bool {
    let w = field.width();
    normals.iter().enumerate().all(|(i, n)| {
        let (c, r) = (i as u32 % w, i as u32 / w);
        let (gx, gy) = reference::gradient(field, s, c, r);
        let slope = (s.scale.x * gx).hypot(s.scale.y * gy);
        if gx == 0.0 && gy == 0.0 {
            *n == [0.0, 0.0, 1.0]
        } else if slope > 1e7 {
            let horizontal = [-gx, -gy, 0.0];
            (n[2] as f64).abs() < 1e-6 && angle_deg([n[0] as f64, n[1] as f64, n[2] as f64], horizontal) < 0.01
        } else {
            true
        }
    })
}

/// The suite as a table.
pub fn table(rows: &[StressRow], refused: bool) -> String {
    let mut out = format!(
        "{:<32} {:>6} {:>6} {:>9} {:>9} {:>9} {:>9} {:>6} {:>6} {:>6} {:>10}  {}\n",
        "field", "bakes", "finite", "|n|-1 f32", "exr-f16", "png16", "png8", "S=0", "monot", "limit", "max ° ref", "result"
    );
    let yes = |b: bool| if b { "yes" } else { "NO" };
    for r in rows {
        out.push_str(&format!(
            "{:<32} {:>6} {:>6} {:>9.1e} {:>9.1e} {:>9.1e} {:>9.1e} {:>6} {:>6} {:>6} {:>10.2e}  {}\n",
            r.field,
            r.bakes,
            yes(r.finite),
            r.unit_error[0],
            r.unit_error[1],
            r.unit_error[2],
            r.unit_error[3],
            yes(r.zero_exact),
            yes(r.monotonic),
            yes(r.limit_ok),
            r.max_angle_deg,
            if r.passed() { "pass" } else { "FAIL" }
        ));
    }
    out.push_str(&format!("{:<32} {}\n", "NaN/±Inf input refused (row, column named)", if refused { "pass" } else { "FAIL" }));
    let tol: Vec<String> = UNIT_TOLERANCE.iter().map(|(n, t)| format!("{n} {t:.0e}")).collect();
    out.push_str(&format!(
        "strengths {:?}; every kernel and wrap mode; unit-length tolerance {}; reference angle < 0.01°\n",
        STRENGTHS,
        tol.join(", ")
    ));
    out
}
