//! `bumpbake bench --layers`: what each added layer costs on the device. A terrain map baked
//! in memory with no layer (the plain bake), then with height and normal-map layers of each
//! kind, in the same run; the GPU time of the bake (every pass of it, from the timestamps) as
//! medians, and each layer's cost in GPU ms per megatexel of output.

use crate::report::spread::{median, secs};
use crate::report::bench::terrain::terrain;
use crate::bake::{LayerField, LayerInput, Request};
use crate::error::{Error, Result};
use crate::math::layers::normal_slopes;
use crate::vocab::{Blend, LayerKind, LayerSettings};
use crate::vocab::{HeightField, SampleDepth};
use crate::{BakeSettings, Baker, BakerOptions, Outputs, Scale, UvTransform, Wrap};
use serde::Serialize;

/// One configuration of layers.
#[derive(Debug, Clone, Serialize)]
pub struct LayerRow {
    /// What was added.
    pub layers: String,
    /// How many layers.
    pub count: usize,
    /// GPU time of the whole bake, median ms.
    pub gpu_ms: f64,
    /// (GPU time − the plain bake's) ÷ layers ÷ megatexels, ms.
    pub ms_per_layer_per_mtexel: f64,
}

/// What `bench --layers` measured.
#[derive(Debug, Clone, Serialize)]
pub struct LayerBench {
    /// The device.
    pub device: String,
    /// The output's side.
    pub size: u32,
    /// The detail's side (tiled 8×).
    pub detail: u32,
    /// Repeats per row.
    pub repeats: usize,
    /// Per configuration, the plain bake first.
    pub rows: Vec<LayerRow>,
}

fn field(size: u32, seed: u64) -> HeightField {
    HeightField::from_fn(size, size, SampleDepth::F32, |x, y| terrain(x, y, size, seed) as f32)
}

/// Runs the table on `device` for a `size`² output, `repeats` times a row.
pub fn run(device: Option<usize>, size: u32, repeats: usize) -> Result<LayerBench> {
    let mut baker = Baker::new(&BakerOptions { device, ..Default::default() })?;
    let base = field(size, 1);
    let detail_side = (size / 8).max(16);
    let detail = field(detail_side, 2);
    let settings = BakeSettings { scale: Scale::strength(8.0), ..Default::default() };
    let normals = baker.bake(&detail, &BakeSettings { wrap_u: Wrap::Repeat, wrap_v: Wrap::Repeat, ..settings }, Outputs::NORMALS)?;
    let slopes: Vec<[f32; 2]> = normals.normals.as_ref().map(|n| n.texels.iter().map(|v| normal_slopes(*v)).collect()).unwrap_or_default();
    let mask: Vec<f32> = (0..size * size).map(|i| (i % size) as f32 / size as f32).collect();
    let tiled = LayerSettings {
        scale: [4.0, 4.0],
        uv: UvTransform { scale: [8.0, 8.0], ..UvTransform::IDENTITY },
        wrap_u: Wrap::Repeat,
        wrap_v: Wrap::Repeat,
        ..Default::default()
    };
    let height = LayerInput { settings: tiled, data: LayerField::Heights(detail.clone()), mask: None };
    let masked = LayerInput { settings: LayerSettings { masked: true, ..tiled }, data: LayerField::Heights(detail), mask: Some(mask) };
    let slope_data = LayerField::Slopes { width: detail_side, height: detail_side, slopes };
    let normal = |blend| LayerInput {
        settings: LayerSettings { kind: LayerKind::Normal, blend, scale: [1.0, 1.0], ..tiled },
        data: slope_data.clone(),
        mask: None,
    };
    let configs: Vec<(&str, Vec<LayerInput>)> = vec![
        ("none (the plain bake)", vec![]),
        ("1 height, tiled 8×", vec![height.clone()]),
        ("1 height, tiled 8×, masked", vec![masked]),
        ("1 normal map, slope", vec![normal(Blend::Slope)]),
        ("1 normal map, rnm", vec![normal(Blend::Rnm)]),
        ("2 heights", vec![height.clone(); 2]),
        ("4 heights", vec![height; 4]),
    ];
    let mtexels = size as f64 * size as f64 / 1e6;
    let mut rows: Vec<LayerRow> = Vec::new();
    for (name, layers) in configs {
        let request = || Request { layers: &layers, ..Request::new(&base, settings, Outputs::NORMALS) };
        let plan = baker.plan(&request())?;
        baker.run(&base, &plan, request())?;
        let mut times = Vec::new();
        for _ in 0..repeats {
            let baked = baker.run(&base, &plan, request())?;
            let gpu =
                baked.stats.dispatch_gpu.ok_or_else(|| Error::Usage("the device has no timestamps: bench --layers needs them".into()))?;
            times.push(secs(gpu) * 1e3);
        }
        let gpu_ms = median(times);
        let count = layers.len();
        let plain = rows.first().map_or(gpu_ms, |r| r.gpu_ms);
        let per = if count == 0 { 0.0 } else { (gpu_ms - plain) / count as f64 / mtexels };
        rows.push(LayerRow { layers: name.to_string(), count, gpu_ms, ms_per_layer_per_mtexel: per });
    }
    Ok(LayerBench { device: baker.device().name.clone(), size, detail: detail_side, repeats, rows })
}

/// The table in Markdown.
pub fn table(b: &LayerBench) -> String {
    let mut out = format!(
        "Layers on {}: a {}² terrain with details of {}² tiled 8×, normals only, median of {} (GPU time of every pass of the bake)\n\n",
        b.device, b.size, b.detail, b.repeats
    );
    out.push_str("| layers | GPU ms | ms per layer per megatexel |\n|---|---:|---:|\n");
    for r in &b.rows {
        let per = if r.count == 0 { "—".to_string() } else { format!("{:.2}", r.ms_per_layer_per_mtexel) };
        out.push_str(&format!("| {} | {:.1} | {per} |\n", r.layers, r.gpu_ms));
    }
    out
}
