//! The ray maps (AO, bent normals, thickness) from the pass's per-texel sums, padded as the
//! normals are.

use super::TransferJob;
use crate::math::mesh::background;

/// The ray maps from the pass's per-texel sums (`sums`: bent-normal sum, unoccluded rays,
/// thickness sum, escaped rays, AO rays, thickness rays), each padded as the normals are
/// (`rings`): AO (1 where no ray was cast), bent normals (the map's background where none was
/// unoccluded) and thickness; with the escaped and cast ray counts.
#[allow(clippy::type_complexity)]
pub(super) fn ray_maps(
    job: &TransferJob,
    sums: &[[f32; 8]],
    ids: &[u32],
    hit: &[bool],
    (w, h): (u32, u32),
    rings: (&[u32], &[u32], &[u32]),
) -> (Vec<f32>, Vec<[f32; 3]>, Vec<f32>, u64, u64) {
    let Some(m) = job.maps else { return (Vec::new(), Vec::new(), Vec::new(), 0, 0) };
    let n = sums.len();
    let bg = background(job.object_space).map(|v| v as f32);
    let (mut ao, mut bent, mut thickness) = (vec![1f32; n], vec![bg; n], vec![0f32; n]);
    let (mut escaped, mut cast) = (0u64, 0u64);
    for i in 0..n {
        if ids[i] == u32::MAX || !hit[i] {
            continue;
        }
        let [bx, by, bz, open, thick, out, ao_cast, thick_cast] = sums[i];
        cast += ao_cast.max(thick_cast) as u64;
        escaped += out as u64;
        if ao_cast > 0.0 {
            ao[i] = open / ao_cast;
            let l = (bx * bx + by * by + bz * bz).sqrt();
            if l > 0.0 {
                bent[i] = [bx / l, by / l, bz / l];
            }
        }
        if thick_cast > 0.0 {
            thickness[i] = thick / thick_cast;
        }
    }
    let (dist, order, starts) = rings;
    crate::math::mesh::transfer::pad(&mut ao, w, h, dist, order, starts);
    crate::math::mesh::transfer::pad(&mut thickness, w, h, dist, order, starts);
    crate::math::mesh::transfer::pad_unit(&mut bent, w, h, dist, order, starts);
    if !m.ao {
        (ao, bent) = (Vec::new(), Vec::new());
    }
    if !m.thickness {
        thickness = Vec::new();
    }
    (ao, bent, thickness, escaped, cast)
}
