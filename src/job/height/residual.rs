//! The residual of a height solve: its heights baked back band by band and compared, texel by
//! texel, with the normal map they came from; and the angles' statistics.

use crate::job::height::input::HeightInput;
use crate::error::{Error, Result};
use crate::math::normal::angle_deg;
use crate::vocab::{BakeSettings, Outputs};
use crate::Baker;

/// The residual's statistics over the texels integrated, in degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ResidualStats {
    /// Mean.
    pub mean: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

/// Bakes `field` with `settings` band by band (the streamed bake: a few bands in memory, never
/// the whole normal map) and writes each texel's angle to the input's normal into `angles`
/// (0 outside the mask's `islands`).
pub(super) fn rebake_angles(
    baker: &mut Baker,
    field: &crate::HeightField,
    settings: &BakeSettings,
    input: &HeightInput,
    islands: &[Option<u32>],
    angles: &mut [f32],
) -> Result<()> {
    let request = crate::bake::Request::new(field, *settings, Outputs::NORMALS);
    let plan = baker.plan(&request)?;
    let w = field.width() as usize;
    let sink: crate::bake::BandSink<'_> = Box::new(move |bands: &mut dyn Iterator<Item = std::sync::Arc<crate::bake::Band>>| {
        let mut normals = vec![[0.0f32; 3]; w];
        let wide = |n: [f32; 3]| n.map(|v| v as f64);
        for band in bands {
            let baked = band.normals.as_deref().ok_or_else(|| Error::Internal("the re-bake made no normals".into()))?;
            for (k, again) in baked.chunks_exact(3 * w).enumerate() {
                let r = band.y as usize + k;
                input.normal_row(r as u32, &mut normals);
                for (c, (n, b)) in normals.iter().zip(again.chunks_exact(3)).enumerate() {
                    let i = r * w + c;
                    let inside = islands.is_empty() || islands[i].is_some();
                    angles[i] = if inside { angle_deg(wide(*n), wide([b[0], b[1], b[2]])) as f32 } else { 0.0 };
                }
            }
        }
        Ok(())
    });
    baker.stream(&mut crate::io::FieldRows::new(std::borrow::Cow::Borrowed(field)), &plan, request, vec![sink])?;
    Ok(())
}

/// The mean, p99 and max of `angles` over the texels integrated (all of them where `islands` is
/// empty).
pub(super) fn residual_stats(angles: Vec<f32>, islands: &[Option<u32>]) -> ResidualStats {
    let mut counted = if islands.is_empty() {
        angles
    } else {
        angles.iter().zip(islands).filter(|(_, i)| i.is_some()).map(|(a, _)| *a).collect()
    };
    let k = counted.len();
    if k == 0 {
        return ResidualStats { mean: 0.0, p99: 0.0, max: 0.0 };
    }
    let mean = counted.iter().map(|&a| a as f64).sum::<f64>() / k as f64;
    let at = ((k - 1) as f64 * 0.99).round() as usize;
    let (_, p99, above) = counted.select_nth_unstable_by(at, f32::total_cmp);
    let p99 = *p99 as f64;
    let max = above.iter().copied().fold(p99 as f32, f32::max) as f64;
    ResidualStats { mean, p99, max }
}
