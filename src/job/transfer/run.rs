//! Running a transfer ([`run_transfer`]: read the meshes, bake, write) and its files: the misses,
//! height, positions and ray maps here, the normal maps, roughness, preview and packs through
//! the mesh bake's writer.

use crate::job::run::BakedJob;
use crate::job::transfer::{append, transfer_loaded, TransferPlan, TransferRun};

use crate::error::{Error, Result};
use crate::io::{self, AtomicFile, ExrDepth, OutputFormat, PngBits};
use crate::math::mesh::transfer::HighMesh;
use crate::Baker;
use std::time::Instant;

/// Reads the meshes, bakes, and writes every output (each atomically; nothing is written when
/// any step fails before the writes).
pub fn run_transfer(baker: &mut Baker, plan: &TransferPlan) -> Result<TransferRun> {
    let t = Instant::now();
    let loaded = io::load_mesh(&plan.low)?;
    let mut high = HighMesh::default();
    for path in &plan.high {
        append(&mut high, io::load_high_mesh(path)?);
    }
    let [w, h] = plan.size;
    let pack_files = crate::job::pack::load_pack_files(&plan.files, w, h)?;
    let read = t.elapsed();
    let (mut run, low, high) = transfer_loaded(baker, plan, loaded, high)?;
    run.read += read;
    let files = &plan.files;
    let mips = match crate::job::mips::mip_plan(files, w, h) {
        Some(chain) => Some((chain.clone(), baker.mips_of_map(&run.baked.normals, chain, None)?)),
        None => None,
    };
    let preview = match (&files.preview, &files.mesh) {
        (Some(settings), Some(m)) => {
            // The surface in its baked colour where the transfer made one: the albedo, else the
            // vertex colours.
            let c = &run.baked.carried;
            let albedo = plan.carried.slots.iter().position(|(s, _)| *s == "base_color").map(|k| &c.slots[k]).or((!c.color.is_empty()).then_some(&c.color));
            match albedo {
                Some(a) => Some(baker.preview_mesh_coloured(&low, &run.baked.normals, a, run.job.object_space, &files.settings, settings, &m.view)?),
                None => Some(baker.preview_mesh(&low, &run.baked.normals, run.job.object_space, &files.settings, settings, &m.view)?),
            }
        }
        _ => None,
    };
    let t = Instant::now();
    write_outputs(plan, &mut run, &high, preview, mips, &pack_files)?;
    run.write = t.elapsed();
    Ok(run)
}

/// Every output, each to a temporary file first; the renames come after every encode, so a
/// failed encode leaves no file of this transfer behind. The normal maps, the roughness and the
/// preview are written by the mesh bake's writer ([`BakedJob::finish`]).
fn write_outputs(
    plan: &TransferPlan,
    run: &mut TransferRun,
    high: &HighMesh,
    preview: Option<crate::bake::Preview>,
    mips: Option<(crate::bake::MipPlan, Vec<crate::bake::MipPiece>)>,
    pack_files: &[Vec<Option<crate::vocab::HeightField>>],
) -> Result<()> {
    let [w, h] = plan.size;
    let encode = &plan.files.encode;
    let mut files = crate::job::transfer::carried::write_carried(&plan.carried, &run.baked, high, (w, h), encode, run.curvature_range)?;
    let (job, b) = (&run.job, &mut run.baked);
    if let Some(path) = &plan.misses {
        let mut f = AtomicFile::create(path)?;
        io::write_height_png(&mut f, w, h, &b.misses, 1.0, PngBits::Eight)?;
        files.push(f);
    }
    if let Some(path) = &plan.height {
        let mut f = AtomicFile::create(path)?;
        match OutputFormat::from_path(path) {
            Some(OutputFormat::Exr) => io::write_height_exr(&mut f, w, h, &b.heights, ExrDepth::F32)?,
            _ => {
                // [-B, F] over [0, 1]; texels without a hit at the middle, 0.
                let span = (job.front + job.back) as f64;
                let shifted: Vec<f32> = b.heights.iter().zip(&b.hit).map(|(&d, &hit)| if hit { d + job.back } else { job.back }).collect();
                io::write_height_png(&mut f, w, h, &shifted, span, encode.bits)?;
            }
        }
        files.push(f);
    }
    if let Some(path) = &plan.position {
        let mut f = AtomicFile::create(path)?;
        io::write_positions_exr(&mut f, w, h, &b.positions, encode.compression)?;
        files.push(f);
    }
    if let Some(path) = &plan.ao {
        let mut f = AtomicFile::create(path)?;
        let content = if OutputFormat::from_path(path) == Some(OutputFormat::Exr) { io::Content::AoExr } else { io::Content::AoPng };
        let map = crate::vocab::GrayMap { width: w, height: h, texels: std::mem::take(&mut b.ao) };
        io::write_gray(&mut f, &map, content, encode.compression, encode.bits)?;
        b.ao = map.texels;
        files.push(f);
    }
    if let (Some(path), Some(m)) = (&plan.thickness, job.maps) {
        let mut f = AtomicFile::create(path)?;
        match OutputFormat::from_path(path) {
            Some(OutputFormat::Exr) => io::write_height_exr(&mut f, w, h, &b.thickness, ExrDepth::F32)?,
            _ => io::write_height_png(&mut f, w, h, &b.thickness, m.thickness_distance as f64, encode.bits)?,
        }
        files.push(f);
    }
    if let Some(path) = &plan.bent_normals {
        let mut f = AtomicFile::create(path)?;
        let format = OutputFormat::from_path(path).ok_or_else(|| Error::Internal(format!("{}: no format (resolve checks it)", path.display())))?;
        let map = crate::vocab::NormalMap { width: w, height: h, texels: std::mem::take(&mut b.bent) };
        io::write_normals(&mut f, &map, format, encode)?;
        b.bent = map.texels;
        files.push(f);
    }
    // The normals move into the writer: a 4096² map is 192 MiB of floats.
    let normals = std::mem::replace(&mut b.normals, crate::vocab::NormalMap { width: w, height: h, texels: Vec::new() });
    let mut held = BakedJob::held(&plan.files, normals, preview, mips);
    if !plan.files.packs.is_empty() {
        // A pack's thickness is over [0, D], as the PNG's.
        let d = job.maps.map_or(1.0, |m| m.thickness_distance);
        let gray = |texels: Vec<f32>| crate::vocab::GrayMap { width: w, height: h, texels };
        let (ao, thickness) = (gray(std::mem::take(&mut b.ao)), gray(b.thickness.iter().map(|t| (t / d).clamp(0.0, 1.0)).collect()));
        let curvature = run.curvature_range.map(|k| gray(crate::job::transfer::carried::curvature_unit(b, k)));
        let maps = crate::job::pack::PackInputs {
            size: (w, h),
            heights: None,
            thickness: Some(&thickness),
            ao: Some(&ao),
            curvature: curvature.as_ref(),
            roughness: None,
        };
        held.pack_held(maps, pack_files)?;
        b.ao = ao.texels;
    }
    held.finish()?;
    for f in files {
        f.commit()?;
    }
    Ok(())
}
