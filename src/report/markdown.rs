//! The report's tables as Markdown, for `docs/report.md`: written by `bumpbake report` beside
//! its JSON from the same numbers, so the page never holds a hand-copied figure.

use super::accuracy::{AccuracyReport, Precision};
use super::textures::{TextureReport, Variant};
use crate::vocab::Kernel;

/// The field the first table shows: a smooth surface at 45°, four texels a wavelength apart
/// from both the Nyquist limit and the map's size.
pub const SINUSOID: &str = "sin λ=32 45°";

/// The fields the compressed-texture table shows (every field is in `report.json`).
const TEXTURE_FIELDS: [&str; 6] = ["sin λ=128 45°", "sin λ=32 45°", "sin λ=8 75°", "gaussian", "cone", "step"];

fn figure(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.2}")
    } else if v >= 0.1 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

/// RMS / max angle on [`SINUSOID`] for every input depth, kernel and output precision, with
/// the GPU time per megapixel.
pub fn sinusoid(report: &AccuracyReport) -> String {
    let mut s = String::from("| input | kernel | EXR f32 | EXR f16 | PNG 16 | PNG 8 | GPU ms/Mpx |\n|---|---|---|---|---|---|---|\n");
    for depth in ["16-bit", "8-bit", "float"] {
        for kernel in Kernel::ALL.map(Kernel::name) {
            let mut row = format!("| {depth} | {kernel} |");
            for precision in Precision::ALL.map(Precision::name) {
                let e = report
                    .errors
                    .iter()
                    .find(|e| e.field == SINUSOID && e.depth == depth && e.kernel == kernel && e.precision == precision);
                row += &match e {
                    Some(e) => format!(" {} / {} |", figure(e.angle.rms), figure(e.angle.max)),
                    None => " – |".into(),
                };
            }
            let gpu = report.timings.iter().find(|t| t.kernel == kernel && t.precision == "exr-f32").and_then(|t| t.gpu_ms_per_mpx);
            row += &format!(" {} |\n", gpu.map_or("–".into(), |g| format!("{g:.1}")));
            s += &row;
        }
    }
    s
}

/// Mean angle in degrees of level 0 for a selection of fields (16-bit, Sobel): the plain
/// outputs, the plain min/max BC5 encoder, bumpbake's BC5 and BC5 SNORM (average mips), the
/// encoding alone, and the levels beyond 0 against their definition; then each variant's wall
/// time per megapixel.
pub fn textures(textures: &TextureReport, report: &AccuracyReport) -> String {
    let bc5 = Variant { format: "bc5", mips: "average" };
    let snorm = Variant { format: "bc5-snorm", mips: "average" };
    let plain = textures.rows.iter().find(|r| r.variant.format.starts_with("plain")).map(|r| r.variant);
    let mut s = String::from(
        "| field (16-bit, Sobel) | EXR f32 | PNG 8 | plain BC5 | BC5 | BC5 SNORM | BC5 alone (vs bumpbake f32) | BC5 levels 1… vs their definition |\n|---|---|---|---|---|---|---|---|\n",
    );
    for field in TEXTURE_FIELDS {
        let plain_out = |precision: &str| {
            report
                .errors
                .iter()
                .find(|e| e.field == field && e.depth == "16-bit" && e.kernel == "sobel" && e.precision == precision)
                .map_or("–".into(), |e| figure(e.angle.mean))
        };
        let row = |v: Option<Variant>| textures.rows.iter().find(|r| Some(r.variant) == v && r.field == field);
        let exact = |v: Option<Variant>| row(v).map_or("–".into(), |r| figure(r.exact.mean));
        s += &format!(
            "| {field} | {} | {} | {} | {} | {} | {} | {} |\n",
            plain_out("exr-f32"),
            plain_out("png8"),
            exact(plain),
            exact(Some(bc5)),
            exact(Some(snorm)),
            row(Some(bc5)).map_or("–".into(), |r| figure(r.encoding.mean)),
            row(Some(bc5)).and_then(|r| r.mips_mean).map_or("–".into(), figure),
        );
    }
    s += "\n| variant | wall ms/Mpx (bake, chain and encode) |\n|---|---|\n";
    for t in &textures.timings {
        s += &format!("| {} {} mips | {:.0} |\n", t.variant.format, t.variant.mips, t.wall_ms_per_mpx);
    }
    for precision in ["exr-f16", "png8"] {
        if let Some(t) = report.timings.iter().find(|t| t.kernel == "sobel" && t.precision == precision) {
            s += &format!("| {precision} (no chain) | {:.0} |\n", t.wall_ms_per_mpx);
        }
    }
    s
}
