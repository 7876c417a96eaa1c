//! Mesh bakes on the GPU: the core bake's per-texel derivatives, then the mesh passes
//! (`glsl/mesh_raster.comp`, `mesh_shade.comp`, `mesh_pad.comp`): UV-space rasterization and
//! Blinn's normal on the mesh's frames per covered texel in one submission; the losers of
//! overlapping islands in a second, only where some texel is covered twice; then the padding
//! rounds, over the rings the host finds from the coverage. The definitions and the f64
//! reference are in `math::mesh`.

use crate::bake::device::Gpu;
use crate::bake::device::passes::Shader;
use crate::bake::plan::WORKGROUP;
use crate::error::{Error, Result};
use crate::math::mesh::{background, corner_factors, texel_corners, Mesh, MeshScale, MAX_SPAN};
use crate::shaders::{mesh_pad, mesh_raster, mesh_shade};
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::Wrap;
use crate::vocab::{BakeSettings, Green, Outputs, Scale};
use crate::vocab::{HeightField, NormalMap};
use std::time::{Duration, Instant};

/// `glsl/mesh_raster.comp`'s `PASS`: claim texels (the lowest covering triangle wins), then mark
/// the triangles that lost one.
const CLAIM: u32 = 0;
const LOSERS: u32 = 1;

/// What a mesh bake does beyond the core bake's settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeshJob {
    /// How heights become B_u, B_v (object space; tangent space uses the settings' scale).
    pub scale: MeshScale,
    /// Rounds of edge padding.
    pub padding: u32,
    /// Object-space normals (else the tangent-space core bake, masked and padded).
    pub object_space: bool,
}

impl MeshJob {
    /// The scale of the core bake under the mesh passes: the plain gradients (strength 1) for
    /// object space, whose passes apply [`MeshJob::scale`] themselves; the strength for tangent
    /// space, which keeps the core bake's normals.
    pub fn core_scale(&self) -> Scale {
        match (self.object_space, self.scale) {
            (false, MeshScale::Strength(s)) => Scale::strength(s),
            _ => Scale::strength(1.0),
        }
    }

    /// A layer's slope scale `s` (its strength, or on a mesh its height range) in the core bake's
    /// units: as given in tangent space, where the core bake has the job's strength; relative
    /// to the job's own scale in object space, whose passes multiply every slope by it. `None`
    /// where the job's scale is 0 (nothing to be relative to).
    pub fn layer_scale(&self, s: [f64; 2]) -> Option<[f64; 2]> {
        let base = match (self.object_space, self.scale) {
            (false, _) => return Some(s),
            (true, MeshScale::Strength(v) | MeshScale::HeightRange(v)) => v,
        };
        (base != 0.0).then(|| s.map(|v| v / base))
    }

    /// What the core bake writes: the gradients, and the normals in tangent space.
    pub fn core_outputs(&self) -> Outputs {
        Outputs { normals: !self.object_space, derivatives: true }
    }
}

/// The result of a mesh bake.
#[derive(Debug, Clone)]
pub struct MeshBaked {
    /// The normal map.
    pub normals: NormalMap,
    /// Per texel, the triangle that covers it (`Coverage::NONE` for none).
    pub ids: Vec<u32>,
    /// Texels covered by some triangle.
    pub covered: u64,
    /// Texels covered by more than one triangle (overlapping UV islands).
    pub overlap_texels: u64,
    /// Triangles that lost texels to an earlier triangle.
    pub overlapping_triangles: u64,
    /// Texels filled by padding.
    pub padded: u64,
    /// Stage times.
    pub times: MeshTimes,
}

/// Where a mesh bake's time went.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeshTimes {
    /// The core bake (gradients, and tangent-space normals where asked for).
    pub core: Duration,
    /// The mesh passes, wall time: uploads, both submissions, the rings, readback, decoding.
    pub passes: Duration,
    /// GPU time of rasterization and shading (timestamps; `None` without them).
    pub raster_gpu: Option<Duration>,
    /// Finding the padding rings on the host.
    pub rings: Duration,
    /// GPU time of the padding rounds.
    pub padding_gpu: Option<Duration>,
}

/// The packed value of a texel with no normal (never produced by [`oct_pack`]).
pub(crate) const EMPTY: u32 = 0x8000_8000;

/// The inverse of the shaders' `oct_pack`.
pub fn oct_unpack(u: u32) -> [f32; 3] {
    let snorm = |b: u16| ((b as i16) as f32 / 32767.0).clamp(-1.0, 1.0);
    let (x, y) = (snorm(u as u16), snorm((u >> 16) as u16));
    let z = 1.0 - x.abs() - y.abs();
    let t = (-z).max(0.0);
    let n = [x + if x >= 0.0 { -t } else { t }, y + if y >= 0.0 { -t } else { t }, z];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    n.map(|v| v / l)
}

/// Texel centres per span: one invocation's loop (lavapipe caps the loop iterations of an
/// invocation at 65535, and long loops idle a GPU's other lanes anyway).
pub(crate) const SPAN: i64 = 256;

/// The rasterizers' work: per triangle, per row of its bounding box (one texel wider on every
/// side than its float corners say, so rounding never drops a centre), runs of at most
/// [`SPAN`] columns, as (triangle, row, first column, last column): the bits of the shaders'
/// `ivec4`, rows and columns possibly negative. Off a non-repeating axis of `n` texels the box
/// is clipped; spans are at most [`MAX_SPAN`] long either way, as `math::mesh::rasterize`'s.
pub(crate) fn spans(corners: &[[f32; 2]], w: u32, h: u32, repeat_u: bool, repeat_v: bool) -> Vec<[u32; 4]> {
    spans_in(corners, w, h, repeat_u, repeat_v, i64::MIN..i64::MAX, MAX_SPAN)
}

/// [`spans`] of the rows in `rows` only (a band of them), a box at most `longest` long before
/// it is clipped: a transfer's sample grid may be up to 8 times a map's side, and no triangle
/// of its UV layout may lose the part past [`MAX_SPAN`].
pub(crate) fn spans_in(
    corners: &[[f32; 2]],
    w: u32,
    h: u32,
    repeat_u: bool,
    repeat_v: bool,
    rows: std::ops::Range<i64>,
    longest: i64,
) -> Vec<[u32; 4]> {
    let mut out = Vec::new();
    let range = |a: f32, b: f32, c: f32, n: u32, repeat: bool| {
        let lo = (a.min(b).min(c) as f64 - 0.5).ceil() as i64 - 1;
        let hi = ((a.max(b).max(c) as f64 - 0.5).floor() as i64 + 1).min(lo.saturating_add(longest));
        if repeat {
            (lo, hi)
        } else {
            (lo.max(0), hi.min(n as i64 - 1))
        }
    };
    for (t, v) in corners.chunks_exact(3).enumerate() {
        let (c0, c1) = range(v[0][0], v[1][0], v[2][0], w, repeat_u);
        let (r0, r1) = range(v[0][1], v[1][1], v[2][1], h, repeat_v);
        for r in r0.max(rows.start)..=r1.min(rows.end - 1) {
            let mut c = c0;
            while c <= c1 {
                out.push([t as u32, r as i32 as u32, c as i32 as u32, (c + SPAN - 1).min(c1) as i32 as u32]);
                c += SPAN;
            }
        }
    }
    out
}

/// The texels padding fills, by round: the 8-neighbour (Chebyshev) distance of each texel from
/// the covered ones (0 covered, `u32::MAX` beyond `padding`), and the texels at distance
/// 1, 2, …, `padding` in that order with where each round starts (`starts[k - 1]`, and one
/// past the end last). Repeating axes wrap.
pub(crate) fn rings(ids: &[u32], w: u32, h: u32, wraps: (Wrap, Wrap), padding: u32) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
    use crate::math::mesh::wrap_index;
    let mut dist: Vec<u32> = ids.iter().map(|&i| if i == u32::MAX { u32::MAX } else { 0 }).collect();
    let mut order: Vec<u32> = Vec::new();
    let mut starts = Vec::new();
    // Ring k + 1 is the unreached neighbours of ring k; ring 1, the uncovered texels next to a
    // covered one, is found from the uncovered side, which is usually the smaller.
    let neighbours = |i: u32, f: &mut dyn FnMut(u32)| {
        let (c, r) = ((i % w) as i64, (i / w) as i64);
        for dr in -1..=1 {
            let Some(rr) = wrap_index(r + dr, h, wraps.1) else { continue };
            for dc in -1..=1 {
                if let Some(cc) = wrap_index(c + dc, w, wraps.0) {
                    f(rr * w + cc);
                }
            }
        }
    };
    let mut frontier: Vec<u32> = Vec::new();
    if padding > 0 {
        for i in (0..ids.len() as u32).filter(|&i| ids[i as usize] == u32::MAX) {
            let mut near = false;
            neighbours(i, &mut |j| near |= ids[j as usize] != u32::MAX);
            if near {
                frontier.push(i);
            }
        }
        for &i in &frontier {
            dist[i as usize] = 1;
        }
    }
    for k in 1..=padding {
        starts.push(order.len() as u32);
        if frontier.is_empty() {
            break;
        }
        order.extend_from_slice(&frontier);
        let mut next = Vec::new();
        for &i in &frontier {
            neighbours(i, &mut |j| {
                if dist[j as usize] == u32::MAX {
                    dist[j as usize] = k + 1;
                    next.push(j);
                }
            });
        }
        next.sort_unstable();
        frontier = next;
    }
    // Texels first reached after the last round stay unpadded.
    for d in dist.iter_mut().filter(|d| **d != u32::MAX && **d > padding) {
        *d = u32::MAX;
    }
    starts.resize(padding as usize, order.len() as u32);
    starts.push(order.len() as u32);
    (dist, order, starts)
}

/// The 2D dispatch of `n` invocations in groups of 64: (groups along x, along y), and the
/// invocations per row.
pub(crate) fn linear_groups(n: u64) -> ([u32; 3], u32) {
    let x = n.div_ceil(64).clamp(1, 65535) as u32;
    ([x, n.div_ceil(64 * x as u64).max(1) as u32, 1], x * 64)
}

/// Fills the padding rings of the packed normals in `normals` (a `w`×`h` map) on the device:
/// round k of `mesh_pad.comp` over the texels `order[starts[k − 1]..starts[k]]` at distance k
/// ([`rings`]), the map's edge rules `repeat` (u, v) applied. GPU time, where timestamps are.
pub(in crate::bake) fn pad_rounds(
    gpu: &mut Gpu,
    normals: &crate::vk::Buffer,
    (w, h): (u32, u32),
    (ru, rv): (u32, u32),
    dist: &[u32],
    order: &[u32],
    starts: &[u32],
) -> Result<Option<Duration>> {
    if order.is_empty() {
        return Ok(Some(Duration::ZERO));
    }
    let specs = [
        BufferSpec { size: dist.len() as u64 * 4, usage: MemoryUse::Upload, name: "mesh padding distances" },
        BufferSpec { size: order.len() as u64 * 4, usage: MemoryUse::Upload, name: "mesh padding rings" },
    ];
    let [mut dist_buf, mut ring_buf] = gpu.checked_group(&specs, &format!("the padding of a {w}x{h} mesh bake"))?;
    dist_buf.as_u32_mut().copy_from_slice(dist);
    ring_buf.as_u32_mut().copy_from_slice(order);
    dist_buf.flush()?;
    ring_buf.flush()?;
    let pad = gpu.passes.ensure(&gpu.ctx, Shader::MeshPad, &[(mesh_pad::REPEAT_U, ru), (mesh_pad::REPEAT_V, rv)])?;
    let pad = gpu.passes.get(&pad)?;
    pad.bind(&[normals, &dist_buf, &ring_buf]);
    gpu.submitter.submit(|rec| {
        for k in 1..starts.len() as u32 {
            let (first, end) = (starts[k as usize - 1], starts[k as usize]);
            if first == end {
                break;
            }
            let (groups, stride) = linear_groups((end - first) as u64);
            let push = mesh_pad::Push { width: w, height: h, round_k: k, first, count: end - first, row_stride: stride };
            rec.dispatch(pad, &push.words(), groups);
            rec.barrier();
        }
    })
}

/// The mesh passes: raster, shade, padding.
pub(in crate::bake) struct MeshPasses<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl MeshPasses<'_> {
    /// Bakes `field` through `mesh`'s UV layout and frames.
    pub(in crate::bake) fn bake(
        &mut self,
        field: &HeightField,
        settings: &BakeSettings,
        mesh: &Mesh,
        job: &MeshJob,
        layers: &[crate::bake::LayerInput],
    ) -> Result<MeshBaked> {
        let (w, h) = (field.width(), field.height());
        let started = Instant::now();
        let core = BakeSettings { scale: job.core_scale(), ..*settings };
        let passes = layers.iter().map(crate::bake::LayerInput::pass).collect();
        let (limits, tile, packing) = (&self.gpu.limits, self.gpu.tile, crate::bake::plan::Packing::F32);
        let plan = crate::bake::BakePlan::layered(w, h, &core, job.core_outputs(), packing, passes, limits, tile)?;
        let plan = self.gpu.key_pipelines(plan, &core);
        let baked = crate::bake::bands::BandPipeline { gpu: &mut *self.gpu }.collect(field, &plan, None, layers)?;
        let t_core = started.elapsed();
        let derivatives = baked.derivatives.expect("derivatives were asked for");
        let started = Instant::now();

        let n = w as u64 * h as u64;
        let tris = mesh.triangles() as u64;
        let texel_xy = texel_corners(mesh, w, h);
        let spans = spans(&texel_xy, w, h, settings.wrap_u == Wrap::Repeat, settings.wrap_v == Wrap::Repeat);
        if tris > u32::MAX as u64 / 8 {
            return Err(Error::Usage(format!("{tris} triangles is more than a mesh bake takes ({})", u32::MAX / 8)));
        }
        let specs = [
            BufferSpec { size: tris * 24, usage: MemoryUse::Upload, name: "mesh corners" },
            BufferSpec { size: tris * 144, usage: MemoryUse::Upload, name: "mesh frames" },
            BufferSpec { size: n * 8, usage: MemoryUse::Upload, name: "mesh gradients" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "mesh triangle ids" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "mesh coverage counts" },
            BufferSpec { size: tris * 4, usage: MemoryUse::Readback, name: "mesh overlapping triangles" },
            BufferSpec { size: n * 4, usage: MemoryUse::Readback, name: "mesh normals" },
            BufferSpec { size: spans.len().max(1) as u64 * 16, usage: MemoryUse::Upload, name: "mesh spans" },
        ];
        let [mut corners, mut frames, mut grads, mut ids, mut counts, mut lost, mut out_a, mut span_buf] =
            self.gpu.checked_group(&specs, &format!("a mesh bake of {w}x{h} texels and {tris} triangles"))?;
        span_buf.as_u32_mut()[..4 * spans.len()].copy_from_slice(spans.as_flattened());

        for (dst, c) in corners.as_f32_mut().chunks_exact_mut(2).zip(&texel_xy) {
            dst.copy_from_slice(c);
        }
        let factors = corner_factors(mesh, job.scale, w, h);
        for (i, dst) in frames.as_f32_mut().chunks_exact_mut(12).enumerate() {
            let [ku, kv, lu, lv] = factors[i];
            let (n, t) = (mesh.normals[i], mesh.tangents[i]);
            dst.copy_from_slice(&[n[0], n[1], n[2], lu as f32, t[0], t[1], t[2], lv as f32, ku as f32, kv as f32, t[3], 0.0]);
        }
        for (dst, g) in grads.as_f32_mut().chunks_exact_mut(2).zip(&derivatives.texels) {
            dst.copy_from_slice(g);
        }
        ids.as_u32_mut().fill(u32::MAX);
        counts.as_u32_mut().fill(0);
        lost.as_u32_mut().fill(0);
        for b in [&corners, &frames, &grads, &ids, &counts, &lost, &span_buf] {
            b.flush()?;
        }

        let repeat = |wrap: Wrap| (wrap == Wrap::Repeat) as u32;
        let (ru, rv) = (repeat(settings.wrap_u), repeat(settings.wrap_v));
        let texels = self.gpu.texels_per_invocation();
        let shade_spec = [
            (mesh_shade::SPACE, job.object_space as u32),
            (mesh_shade::TEXELS, texels),
            (mesh_shade::REPEAT_U, ru),
            (mesh_shade::REPEAT_V, rv),
            (mesh_shade::GREEN_DOWN, (settings.green == Green::Down) as u32),
        ];
        let shade = self.gpu.passes.ensure(&self.gpu.ctx, Shader::MeshShade, &shade_spec)?;
        let raster_spec = |pass: u32| [(mesh_raster::PASS, pass), (mesh_raster::REPEAT_U, ru), (mesh_raster::REPEAT_V, rv)];
        let claim = self.gpu.passes.ensure(&self.gpu.ctx, Shader::MeshRaster, &raster_spec(CLAIM))?;
        let (raster, shade) = (self.gpu.passes.get(&claim)?, self.gpu.passes.get(&shade)?);
        raster.bind(&[&corners, &ids, &counts, &lost, &span_buf]);
        shade.bind(&[&ids, &corners, &frames, &grads, &out_a]);

        let (span_groups, stride) = linear_groups(spans.len() as u64);
        let raster_push = mesh_raster::Push { width: w, height: h, row_stride: stride, spans: spans.len() as u32, row0: 0 }.words();
        let texel_groups = [w.div_ceil(WORKGROUP[0] * texels), h.div_ceil(WORKGROUP[1]), 1];
        let mut raster_gpu = self.gpu.submitter.submit(|rec| {
            rec.dispatch(raster, &raster_push, span_groups);
            rec.barrier();
            rec.dispatch(shade, &mesh_shade::Push { width: w, height: h }.words(), texel_groups);
        })?;
        let (mut ids_buf, mut counts_buf) = (ids, counts);
        let ids = ids_buf.read_words()?.to_vec();
        let counts = counts_buf.read_words()?.to_vec();
        let covered = counts.iter().filter(|&&c| c > 0).count() as u64;
        let overlap_texels = counts.iter().filter(|&&c| c > 1).count() as u64;
        // Which triangles lost texels is worth a second raster pass only where islands overlap.
        let mut overlapping_triangles = 0;
        if overlap_texels > 0 {
            let losers = self.gpu.passes.ensure(&self.gpu.ctx, Shader::MeshRaster, &raster_spec(LOSERS))?;
            let losers = self.gpu.passes.get(&losers)?;
            losers.bind(&[&corners, &ids_buf, &counts_buf, &lost, &span_buf]);
            let losers = self.gpu.submitter.submit(|rec| rec.dispatch(losers, &raster_push, span_groups))?;
            raster_gpu = raster_gpu.zip(losers).map(|(a, b)| a + b);
            overlapping_triangles = lost.read_words()?.iter().filter(|&&l| l != 0).count() as u64;
        }

        // Padding touches only the texels each round fills: rings found here, filled there.
        let t_rings = Instant::now();
        let (dist, order, starts) = rings(&ids, w, h, (settings.wrap_u, settings.wrap_v), job.padding);
        let t_rings = t_rings.elapsed();
        let padding_gpu = pad_rounds(self.gpu, &out_a, (w, h), (ru, rv), &dist, &order, &starts)?;
        let result = out_a.read_words()?;
        let bg = background(job.object_space).map(|v| v as f32);
        let core_normals = baked.normals.as_ref();
        let mut padded = 0;
        let texels = result
            .iter()
            .zip(&ids)
            .enumerate()
            .map(|(i, (&packed, &id))| {
                if id != u32::MAX {
                    // Tangent space keeps the core bake's own values where the mesh covers.
                    return match core_normals {
                        Some(core) => core.texels[i],
                        None if packed == EMPTY => bg,
                        None => oct_unpack(packed),
                    };
                }
                if packed == EMPTY {
                    return bg;
                }
                padded += 1;
                oct_unpack(packed)
            })
            .collect();
        Ok(MeshBaked {
            normals: NormalMap { width: w, height: h, texels },
            ids,
            covered,
            overlap_texels,
            overlapping_triangles,
            padded,
            times: MeshTimes {
                core: t_core,
                passes: started.elapsed(),
                raster_gpu,
                rings: t_rings,
                padding_gpu: padding_gpu.filter(|_| raster_gpu.is_some()),
            },
        })
    }
}

/// The shaders' `oct_pack`: a unit normal as two 16-bit snorms on the octahedron.
pub fn oct_pack(n: [f32; 3]) -> u32 {
    let s = n[0].abs() + n[1].abs() + n[2].abs();
    let (x, y, z) = (n[0] / s, n[1] / s, n[2] / s);
    let sg = |v: f32| if v >= 0.0 { 1.0 } else { -1.0 };
    let (ex, ey) = if z < 0.0 { ((1.0 - y.abs()) * sg(x), (1.0 - x.abs()) * sg(y)) } else { (x, y) };
    let q = |v: f32| ((v.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    q(ex) | (q(ey) << 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedral_packing_loses_under_four_thousandths_of_a_degree() {
        let mut worst = 0f64;
        for i in 0..2000 {
            let (a, b) = (i as f32 * 0.7391, i as f32 * 0.3117);
            let n = [a.cos() * b.sin(), a.sin() * b.sin(), b.cos()];
            let (a, b) = (glam::DVec3::from_array(n.map(f64::from)), glam::DVec3::from_array(oct_unpack(oct_pack(n)).map(f64::from)));
            worst = worst.max(a.cross(b).length().atan2(a.dot(b)).to_degrees());
        }
        assert!(worst < 0.004, "worst {worst}°");
        assert_ne!(oct_pack([0.0, 0.0, -1.0]), EMPTY);
    }

    #[test]
    fn a_band_of_a_grid_wider_than_max_span_keeps_every_column_of_a_triangle() {
        // One triangle over the whole of a 65536-wide grid; the band is rows 100..102.
        let corners = [[0.0, 0.0], [65536.0, 0.0], [0.0, 400.0]];
        let band = spans_in(&corners, 65536, 400, false, false, 100..102, i64::MAX);
        let rows: std::collections::BTreeSet<u32> = band.iter().map(|s| s[1]).collect();
        assert_eq!(rows, [100, 101].into());
        assert_eq!(band.iter().filter(|s| s[1] == 100).map(|s| s[3]).max(), Some(65535));
        // The mesh bake's own spans stop at MAX_SPAN, as the reference rasterizer does.
        assert!(spans(&corners, 65536, 400, false, false).iter().all(|s| (s[3] as i64) < MAX_SPAN));
    }
}
