//! The transfer pass on the device: the acceleration structures, the band loop of
//! `glsl/transfer.comp`, the padding rounds.

use super::carried::{CarriedReader, CarriedWords};
use super::maps::ray_maps;
use super::{Carried, RayNormals, TangentFrame, TransferJob, Transferred, TransferTimes};
use crate::math::mesh::frames::averaged_normals;
use crate::math::mesh::transfer::spatial_order;
use crate::bake::device::passes::Shader;
use crate::bake::device::Gpu;
use crate::bake::mesh::{linear_groups, oct_unpack, pad_rounds, rings, spans_in};
use crate::error::{Error, Result};
use crate::math::mesh::{background, texel_corners, Mesh};
use crate::math::mesh::transfer::{samples_side, HighMesh};
use crate::shaders::{mesh_raster, transfer};
use crate::vk::accel::{build_instances, build_triangles, AddressedData, BuildStats, IDENTITY};
use crate::vk::{BufferSpec, MemoryUse};
use crate::vocab::{Green, NormalMap, Wrap};
use std::time::{Duration, Instant};


/// Texels a band's outputs hold at most (16 bytes each in two buffers): 4 Mi, 64 MiB a buffer.
const BAND_TEXELS: u64 = 1 << 22;

/// Samples a band's raster holds at most (4 bytes each in two buffers): 8 Mi, 32 MiB a buffer.
const BAND_SAMPLES: u64 = 1 << 23;

/// The vertices `indices` use, and the indices renumbered into them.
fn part_vertices(positions: &[[f32; 3]], indices: &[u32]) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut map = std::collections::HashMap::new();
    let mut out = Vec::new();
    let local = indices
        .iter()
        .map(|&i| {
            *map.entry(i).or_insert_with(|| {
                out.push(positions[i as usize]);
                out.len() as u32 - 1
            })
        })
        .collect();
    (out, local)
}

/// The transfer pass.
pub(in crate::bake) struct TransferPass<'a> {
    /// The device and what it keeps.
    pub(in crate::bake) gpu: &'a mut Gpu,
}

impl TransferPass<'_> {
    /// Bakes `high` into `low`'s UV layout at `w`×`h`, rays from `cage` where given (only its
    /// corner positions are read, the low mesh's triangles in the same order). With
    /// `sees`, low triangle t's rays see only the high part `sees[t]` (an index into
    /// `high.parts`, each part one range of triangles); else the whole high mesh. `carried`
    /// says what is read off the high mesh at the hits besides the normal.
    #[allow(clippy::too_many_arguments)]
    pub(in crate::bake) fn run(
        &mut self,
        w: u32,
        h: u32,
        low: &Mesh,
        cage: Option<&Mesh>,
        high: &HighMesh,
        sees: Option<&[u32]>,
        job: &TransferJob,
        carried: &Carried,
    ) -> Result<Transferred> {
        let side = samples_side(job.samples).ok_or_else(|| Error::Usage(format!("--samples {}: use 1, 4, 9, 16 or 64", job.samples)))?;
        let ctx = &self.gpu.ctx;
        let started = Instant::now();
        let tris = low.triangles();
        if tris >= 1 << 24 {
            return Err(Error::Usage(format!("the low mesh has {tris} triangles; a transfer takes fewer than 2^24")));
        }
        // One bottom level for the whole high mesh, or one a part (its own vertices), each under a
        // top level of its own whose instance's custom index is the part's first triangle.
        let ranges: Vec<std::ops::Range<u32>> = match sees {
            Some(_) => high.parts.iter().map(|(_, r)| r.clone()).collect(),
            None => std::iter::once(0..high.triangles() as u32).collect(),
        };
        // Each range's triangles in space order (`spatial_order`): the structures are built,
        // and the shader looks the triangles up, in that order; a hit's vertices, and so its
        // normal, are the same, and what it carries per triangle goes in the same order.
        let mut sorted = high.indices.clone();
        let mut order: Vec<u32> = (0..high.triangles() as u32).collect();
        for range in &ranges {
            let span = 3 * range.start as usize..3 * range.end as usize;
            let local = spatial_order(&high.positions, &high.indices[span.clone()]);
            for (k, &t) in local.iter().enumerate() {
                let t = (range.start + t) as usize;
                order[range.start as usize + k] = t as u32;
                sorted[span.start + 3 * k..span.start + 3 * k + 3].copy_from_slice(&high.indices[3 * t..3 * t + 3]);
            }
        }
        let mut high_build = BuildStats::default();
        let mut levels = Vec::new();
        for (k, range) in ranges.iter().enumerate() {
            let name = format!("transfer high part {k}");
            let indices = &sorted[3 * range.start as usize..3 * range.end as usize];
            let (blas, stats) = if ranges.len() == 1 && range.start == 0 {
                build_triangles(ctx, &high.positions, indices, &name)?
            } else {
                let (positions, local) = part_vertices(&high.positions, indices);
                build_triangles(ctx, &positions, &local, &name)?
            };
            high_build.built_bytes += stats.built_bytes;
            high_build.compacted_bytes += stats.compacted_bytes;
            high_build.scratch_bytes = high_build.scratch_bytes.max(stats.scratch_bytes);
            let tlas = build_instances(ctx, &[(&blas, IDENTITY, range.start)], &format!("{name} top level"))?;
            levels.push((blas, tlas));
        }
        // AO's rays over every part under name matching: one top level of all the parts' bottom
        // levels.
        let all_parts = match job.maps {
            Some(m) if m.ao && m.all_parts && levels.len() > 1 => {
                let instances: Vec<_> = levels.iter().zip(&ranges).map(|((b, _), r)| (b, IDENTITY, r.start)).collect();
                Some(build_instances(ctx, &instances, "transfer high parts' top level")?)
            }
            _ => None,
        };
        let t_build = started.elapsed();

        let started = Instant::now();
        // The rays' own directions where the mesh splits its normals (else its normals are
        // the rays', and the pipeline has no such buffer).
        let averaged = match job.ray_normals {
            RayNormals::Averaged if cage.is_none() => averaged_normals(low),
            _ => None,
        };
        let ray_normal_fallbacks = averaged.as_ref().map_or(0, |(_, v)| *v);
        let n = w as u64 * h as u64;
        // The samples' raster: the mesh bake's fill rule over the grid `side` times finer, whose
        // texel centres are the samples, its spans made once and dispatched band by band.
        let (sw, sh) = (w * side, h * side);
        let fine_xy = texel_corners(low, sw, sh);
        // What the hits carry: CARRIED uvec4s a texel (colour, slots, curvature and IDs).
        let channels = if carried.any() { carried.color as u64 + carried.slots as u64 + (!carried.curvature.is_empty() || carried.ids) as u64 } else { 0 };
        let mut words = if carried.any() { Some(CarriedWords::new(high, carried, &order)?) } else { None };
        let texture_data = match &mut words {
            Some(words) if words.texel_words > 0 => {
                let bytes = words.texel_words * 4;
                if bytes > self.gpu.limits.memory_budget {
                    let reason = format!("the bake may use {} bytes of device memory", self.gpu.limits.memory_budget);
                    return Err(Error::DeviceMemory { what: "the high mesh's textures", bytes, reason });
                }
                let parts: Vec<&[u32]> = carried.textures.iter().map(|t| t.texels.as_slice()).collect();
                let data = AddressedData::filled(ctx, &parts, "transfer high textures")?;
                words.address(data.address());
                Some(data)
            }
            _ => None,
        };
        let band_rows = (BAND_TEXELS / w as u64 / channels.max(1)).min(BAND_SAMPLES / (w as u64 * side as u64 * side as u64)).clamp(1, h as u64) as u32;
        let band_texels = band_rows as u64 * w as u64;
        let band_samples = band_texels * side as u64 * side as u64;
        // Each band's spans, made when it runs (a whole 16384² map at 64 samples would be
        // 2^34 samples' worth at once); the largest band's count sizes the buffer, so each
        // band's are made twice: milliseconds for a low mesh, against a gigabyte held.
        let band_spans = |row0: u32| {
            let rows = (row0 * side) as i64..((row0 + band_rows).min(h) * side) as i64;
            spans_in(&fine_xy, sw, sh, false, false, rows, i64::MAX)
        };
        let most_spans = (0..h).step_by(band_rows as usize).map(|r| band_spans(r).len()).max().unwrap_or(0).max(1) as u64;
        let texel_xy = texel_corners(low, w, h);
        let cage_corners = cage.map_or(1, |c| c.positions.len()) as u64;
        let specs = [
            BufferSpec { size: tris as u64 * 9 * 16, usage: MemoryUse::Upload, name: "transfer low corners" },
            BufferSpec { size: cage_corners * 16, usage: MemoryUse::Upload, name: "transfer cage corners" },
            BufferSpec { size: high.indices.len() as u64 * 4, usage: MemoryUse::Upload, name: "transfer high indices" },
            BufferSpec { size: high.normals.len() as u64 * 12, usage: MemoryUse::Upload, name: "transfer high normals" },
            BufferSpec { size: band_texels * 16, usage: MemoryUse::Readback, name: "transfer normals" },
            BufferSpec { size: band_texels * 16, usage: MemoryUse::Readback, name: "transfer hits" },
            BufferSpec { size: band_texels * 4, usage: MemoryUse::Readback, name: "transfer packed normals" },
            BufferSpec { size: band_texels * 8, usage: MemoryUse::Readback, name: "transfer low triangles" },
            BufferSpec { size: tris as u64 * 8, usage: MemoryUse::Upload, name: "transfer top level per low triangle" },
            BufferSpec { size: if job.maps.is_some() { band_texels * 32 } else { 16 }, usage: MemoryUse::Readback, name: "transfer ray maps" },
            BufferSpec { size: averaged.as_ref().map_or(16, |(r, _)| r.len() as u64 * 16), usage: MemoryUse::Upload, name: "transfer ray normals" },
            BufferSpec { size: band_samples * 4, usage: MemoryUse::Upload, name: "transfer sample triangles" },
            BufferSpec { size: band_samples * 4, usage: MemoryUse::Upload, name: "transfer sample coverers" },
            BufferSpec { size: tris as u64 * 4, usage: MemoryUse::Upload, name: "transfer raster losers" },
            BufferSpec { size: most_spans * 16, usage: MemoryUse::Upload, name: "transfer sample spans" },
            BufferSpec { size: tris as u64 * 24, usage: MemoryUse::Upload, name: "transfer texel corners" },
            BufferSpec { size: tris as u64 * 24, usage: MemoryUse::Upload, name: "transfer sample corners" },
            BufferSpec { size: (band_texels * 16 * channels).max(16), usage: MemoryUse::Readback, name: "transfer carried maps" },
            BufferSpec { size: words.as_ref().map_or(16, |w| (w.colors.len() as u64 * 4).max(16)), usage: MemoryUse::Upload, name: "transfer high colours" },
            BufferSpec { size: words.as_ref().map_or(16, |w| (w.uvs.len() as u64 * 4).max(16)), usage: MemoryUse::Upload, name: "transfer high uvs" },
            BufferSpec { size: (carried.curvature.len() as u64 * 4).max(16), usage: MemoryUse::Upload, name: "transfer high curvature" },
            BufferSpec { size: words.as_ref().map_or(16, |w| (w.triangles.len() as u64 * 4).max(16)), usage: MemoryUse::Upload, name: "transfer high triangles" },
            BufferSpec { size: words.as_ref().map_or(16, |w| (w.slots.len() as u64 * 4).max(16)), usage: MemoryUse::Upload, name: "transfer slots" },
            BufferSpec { size: 1024, usage: MemoryUse::Upload, name: "transfer sRGB table" },
        ];
        let what = format!("a transfer of {w}x{h} texels from {} high triangles", high.triangles());
        let [
            mut low_buf,
            mut cage_buf,
            mut idx_buf,
            mut nrm_buf,
            mut out_n,
            mut out_hits,
            mut out_packed,
            mut out_ids,
            mut sees_buf,
            mut out_maps,
            mut rays_buf,
            mut sample_ids,
            sample_counts,
            lost,
            mut span_buf,
            mut xy_buf,
            mut fine_buf,
            mut out_carried,
            mut colors_buf,
            mut uvs_buf,
            mut curvature_buf,
            mut triangles_buf,
            mut slots_buf,
            mut srgb_buf,
        ] = self.gpu.checked_group(&specs, &what)?;
        for (k, v) in srgb_buf.as_f32_mut().iter_mut().enumerate() {
            *v = crate::math::mesh::carried::srgb_to_linear(k as f32 / 255.0);
        }
        if let Some(words) = &words {
            colors_buf.as_u32_mut()[..words.colors.len()].copy_from_slice(&words.colors);
            uvs_buf.as_f32_mut()[..words.uvs.len()].copy_from_slice(&words.uvs);
            triangles_buf.as_u32_mut()[..words.triangles.len()].copy_from_slice(&words.triangles);
            slots_buf.as_u32_mut()[..words.slots.len()].copy_from_slice(&words.slots);
        }
        curvature_buf.as_f32_mut()[..carried.curvature.len()].copy_from_slice(&carried.curvature);
        for b in [&colors_buf, &uvs_buf, &curvature_buf, &triangles_buf, &slots_buf, &srgb_buf] {
            b.flush()?;
        }
        xy_buf.as_f32_mut()[..2 * texel_xy.len()].copy_from_slice(texel_xy.as_flattened());
        fine_buf.as_f32_mut()[..2 * fine_xy.len()].copy_from_slice(fine_xy.as_flattened());
        if let Some((rays, _)) = &averaged {
            for (dst, r) in rays_buf.as_f32_mut().chunks_exact_mut(4).zip(rays) {
                dst.copy_from_slice(&[r[0], r[1], r[2], 0.0]);
            }
        }
        for (t, dst) in sees_buf.as_u32_mut().chunks_exact_mut(2).enumerate() {
            let part = sees.map_or(0, |s| s[t] as usize);
            dst.copy_from_slice(&levels[part].1.address_words());
        }
        for (t, dst) in low_buf.as_f32_mut().chunks_exact_mut(12).enumerate() {
            let (p, nm, tg) = (low.positions[t], low.normals[t], low.tangents[t]);
            dst.copy_from_slice(&[p[0], p[1], p[2], 0.0, nm[0], nm[1], nm[2], 0.0, tg[0], tg[1], tg[2], tg[3]]);
        }
        if let Some(cage) = cage {
            for (dst, p) in cage_buf.as_f32_mut().chunks_exact_mut(4).zip(&cage.positions) {
                dst.copy_from_slice(&[p[0], p[1], p[2], 0.0]);
            }
        }
        idx_buf.as_u32_mut()[..sorted.len()].copy_from_slice(&sorted);
        for (dst, v) in nrm_buf.as_f32_mut().chunks_exact_mut(3).zip(&high.normals) {
            dst.copy_from_slice(v);
        }
        for b in [&low_buf, &cage_buf, &idx_buf, &nrm_buf, &sees_buf, &rays_buf, &xy_buf, &fine_buf] {
            b.flush()?;
        }
        let spec = [
            (transfer::SPACE, job.object_space as u32),
            (transfer::GREEN_DOWN, (job.green == Green::Down) as u32),
            (transfer::CAGE, cage.is_some() as u32),
            (transfer::SIDE, side),
            (transfer::MAPS, job.maps.map_or(0, |m| m.ao as u32 | (m.thickness as u32) << 1)),
            (transfer::AO_ALL, all_parts.is_some() as u32),
            (
                transfer::FRAME,
                match job.frame {
                    TangentFrame::Orthonormal => 0,
                    TangentFrame::Mikktspace => 1,
                    TangentFrame::VertexBitangent => 2,
                },
            ),
            (transfer::RAY_NORMALS, averaged.is_some() as u32),
            (transfer::CULL, job.ignore_backfaces as u32),
            (transfer::CARRY_COLOR, (carried.any() && carried.color) as u32),
            (transfer::CARRY_SLOTS, if carried.any() { carried.slots as u32 } else { 0 }),
            (transfer::CARRY_MISC, (carried.any() && (!carried.curvature.is_empty() || carried.ids)) as u32),
        ];
        let key = self.gpu.passes.ensure(&self.gpu.ctx, Shader::Transfer, &spec)?;
        let claim = self.gpu.passes.ensure(&self.gpu.ctx, Shader::MeshRaster, &[(mesh_raster::PASS, 0), (mesh_raster::REPEAT_U, 0), (mesh_raster::REPEAT_V, 0)])?;
        let (pipeline, raster) = (self.gpu.passes.get(&key)?, self.gpu.passes.get(&claim)?);
        pipeline.bind(&[
            &low_buf,
            &cage_buf,
            &idx_buf,
            &nrm_buf,
            &out_n,
            &out_hits,
            &out_packed,
            &out_ids,
            &sees_buf,
            &out_maps,
            &rays_buf,
            &sample_ids,
            &xy_buf,
            &out_carried,
            &colors_buf,
            &uvs_buf,
            &curvature_buf,
            &triangles_buf,
            &slots_buf,
            &srgb_buf,
        ]);
        raster.bind(&[&fine_buf, &sample_ids, &sample_counts, &lost, &span_buf]);
        let [all_lo, all_hi] = all_parts.as_ref().map_or([0, 0], |t| t.address_words());
        let maps = job.maps;
        let mut maps8 = if maps.is_some() { vec![[0f32; 8]; n as usize] } else { Vec::new() };

        let mut normals4 = vec![[0f32; 4]; n as usize];
        let mut hits4 = if job.hits { vec![[0f32; 4]; n as usize] } else { Vec::new() };
        let mut packed = vec![0u32; n as usize];
        let mut ids = vec![0u32; n as usize];
        let mut counts = vec![0u32; n as usize];
        let per_texel = 4 * channels as usize;
        let mut reader = CarriedReader::new(carried, channels as usize, n as usize);
        let mut gpu_time = Some(Duration::ZERO);
        let mut row0 = 0;
        while row0 < h {
            let rows = band_rows.min(h - row0);
            let push = transfer::Push {
                width: w,
                height: h,
                row0,
                rows,
                front: if cage.is_some() { 0.0 } else { job.front },
                back: job.back,
                map_rays: maps.map_or(0, |m| m.rays),
                ao_distance: maps.map_or(0.0, |m| m.ao_distance),
                thickness_distance: maps.map_or(0.0, |m| m.thickness_distance),
                offset: maps.map_or(0.0, |m| m.offset),
                reach: maps.map_or(0.0, |m| m.reach),
                all_lo,
                all_hi,
            };
            let groups = [w.div_ceil(8), rows.div_ceil(8), 1];
            // The band's samples rasterized, then its texels cast, in one submission.
            let band = band_spans(row0);
            span_buf.as_u32_mut()[..4 * band.len()].copy_from_slice(band.as_flattened());
            sample_ids.as_u32_mut().fill(u32::MAX);
            for b in [&span_buf, &sample_ids] {
                b.flush()?;
            }
            let (span_groups, stride) = linear_groups(band.len() as u64);
            let raster_push = mesh_raster::Push { width: sw, height: sh, row_stride: stride, spans: band.len() as u32, row0: row0 * side }.words();
            let t = self.gpu.submitter.submit(|rec| {
                if !band.is_empty() {
                    rec.dispatch(raster, &raster_push, span_groups);
                    rec.barrier();
                }
                rec.dispatch(pipeline, &push.words(), groups)
            })?;
            gpu_time = gpu_time.zip(t).map(|(a, b)| a + b);
            let (a, b) = (row0 as usize * w as usize, (row0 + rows) as usize * w as usize);
            let k = b - a;
            for (dst, src) in normals4[a..b].iter_mut().zip(out_n.read_f32()?[..4 * k].chunks_exact(4)) {
                dst.copy_from_slice(src);
            }
            if job.hits {
                for (dst, src) in hits4[a..b].iter_mut().zip(out_hits.read_f32()?[..4 * k].chunks_exact(4)) {
                    dst.copy_from_slice(src);
                }
            }
            if maps.is_some() {
                for (dst, src) in maps8[a..b].iter_mut().zip(out_maps.read_f32()?[..8 * k].chunks_exact(8)) {
                    dst.copy_from_slice(src);
                }
            }
            if channels > 0 {
                reader.band(&out_carried.read_words()?[..k * per_texel]);
            }
            packed[a..b].copy_from_slice(&out_packed.read_words()?[..k]);
            for ((id, count), src) in ids[a..b].iter_mut().zip(&mut counts[a..b]).zip(out_ids.read_words()?[..2 * k].chunks_exact(2)) {
                (*id, *count) = (src[0], src[1]);
            }
            row0 += rows;
            crate::bake::progress::report(&mut self.gpu.progress, "transfer", row0 as u64, h as u64)?;
        }
        drop((low_buf, cage_buf, idx_buf, nrm_buf, out_n, out_hits, out_packed, out_ids, sees_buf, out_maps, rays_buf));
        drop((sample_ids, sample_counts, lost, span_buf, xy_buf, fine_buf));
        drop((out_carried, colors_buf, uvs_buf, curvature_buf, triangles_buf, slots_buf, srgb_buf, texture_data));
        drop((levels, all_parts));
        let t_rays = started.elapsed();

        let started = Instant::now();
        let wraps = (Wrap::Clamp, Wrap::Clamp);
        let (dist, order, starts) = rings(&ids, w, h, wraps, job.padding);
        if !order.is_empty() {
            let specs = [BufferSpec { size: n * 4, usage: MemoryUse::Upload, name: "transfer padded normals" }];
            let [mut map] = self.gpu.checked_group(&specs, &format!("the padding of a {w}x{h} transfer"))?;
            map.as_u32_mut().copy_from_slice(&packed);
            map.flush()?;
            pad_rounds(self.gpu, &map, (w, h), (0, 0), &dist, &order, &starts)?;
            packed.copy_from_slice(map.read_words()?);
        }
        let bg = background(job.object_space).map(|v| v as f32);
        let (mut covered, mut missed, mut partly_missed, mut padded, mut rays) = (0, 0, 0, 0, 0u64);
        let mut texels = Vec::with_capacity(n as usize);
        let mut misses = vec![0f32; n as usize];
        let kept = if job.hits { n as usize } else { 0 };
        let mut heights = vec![0f32; kept];
        let mut positions = vec![[0f32; 3]; kept];
        let mut hit = vec![false; n as usize];
        for i in 0..n as usize {
            if ids[i] != u32::MAX {
                let [x, y, z, fraction] = normals4[i];
                covered += 1;
                // One ray at the high mesh per covered sample.
                rays += (counts[i] & 0xffff) as u64;
                misses[i] = 1.0 - fraction;
                if fraction == 0.0 {
                    missed += 1;
                } else {
                    hit[i] = true;
                    if fraction < 1.0 {
                        partly_missed += 1;
                    }
                    if job.hits {
                        let [d, px, py, pz] = hits4[i];
                        heights[i] = d;
                        positions[i] = [px, py, pz];
                    }
                }
                texels.push([x, y, z]);
            } else if packed[i] != crate::bake::mesh::EMPTY {
                padded += 1;
                texels.push(oct_unpack(packed[i]));
            } else {
                texels.push(bg);
            }
        }
        let (ao, bent, thickness, escaped, map_rays) = ray_maps(job, &maps8, &ids, &hit, (w, h), (&dist, &order, &starts));
        let carried = reader.finish(carried, &ids, (w, h), (&dist, &order, &starts));
        if covered > 0 && missed == covered {
            return Err(Error::Usage(format!(
                "every ray missed the high mesh: no hit within --ray-front {} and --ray-back {} of the low surface (widen them, or check that the meshes overlap)",
                job.front, job.back
            )));
        }
        if covered == 0 {
            return Err(Error::Input(format!("the low mesh's UV layout covers no texel centre of the {w}x{h} map")));
        }
        Ok(Transferred {
            normals: NormalMap { width: w, height: h, texels },
            misses,
            heights,
            positions,
            hit,
            ao,
            bent,
            thickness,
            carried,
            escaped,
            map_rays,
            covered,
            missed,
            partly_missed,
            padded,
            ray_normal_fallbacks,
            rays,
            high_build,
            times: TransferTimes { build: t_build, rays: t_rays, rays_gpu: gpu_time, padding: started.elapsed() },
        })
    }
}

