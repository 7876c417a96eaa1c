//! The up-to-date cache: a stamp per job under `<output root>/.bumpbake-cache/`, holding the
//! fingerprint of the job's input bytes and the job's key ([`job_key`]: settings,
//! encodings, output names, bumpbake's version and shaders). Nothing in either depends on the
//! host, the time or where the scene lies, so a stamp written on one machine is valid on another.

use super::scene::{SceneJob, Task};
use crate::error::{Error, Result};
use crate::io::AtomicFile;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Why a job must run, or that it need not.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Freshness {
    /// Every output exists and both fingerprints match.
    UpToDate,
    /// It must run, for this reason.
    Stale(String),
}

/// The fingerprint of a file's bytes (BLAKE3, hex).
pub fn file_fingerprint(path: &Path) -> Result<String> {
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut hasher = blake3::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher.finalize().to_hex().to_string())
}

/// The fingerprint of a job's input bytes: the height map, and for a mesh job the mesh file
/// with the buffers it names (a transfer's: the low mesh, each high part and the cage, each with
/// its buffers), the roughness map a job reads, and each layer's map and mask; for
/// a height job the normal map and its mask.
pub fn input_fingerprint(sj: &SceneJob) -> Result<String> {
    let mut fp = file_fingerprint(sj.input())?;
    let mut add = |file: &Path| -> Result<()> {
        fp.push('+');
        fp.push_str(&file_fingerprint(file)?);
        Ok(())
    };
    match &sj.task {
        Task::Bake(job) => {
            if let Some(rough) = &job.roughness_in {
                add(rough)?;
            }
            for layer in &job.layers {
                for file in std::iter::once(&layer.input).chain(&layer.mask) {
                    add(file)?;
                }
            }
            for source in job.packs.iter().flat_map(|p| &p.channels) {
                if let crate::job::PackSource::File(file, _, _) = source {
                    add(file)?;
                }
            }
            if let Some(mesh) = &job.mesh {
                for file in crate::io::mesh::files(&mesh.path) {
                    add(&file)?;
                }
            }
        }
        Task::Height(job) => {
            if let Some(mask) = &job.mask {
                add(mask)?;
            }
        }
        Task::Transfer(plan) => {
            // The low mesh's own buffers, then each high part's files, then the cage's.
            let low = crate::io::mesh::files(&plan.low).into_iter().skip(1);
            let rest = plan.high.iter().chain(&plan.cage).flat_map(|m| crate::io::mesh::files(m));
            for file in low.chain(rest) {
                add(&file)?;
            }
            for source in plan.files.packs.iter().flat_map(|p| &p.channels) {
                if let crate::job::PackSource::File(file, _, _) = source {
                    add(file)?;
                }
            }
        }
    }
    Ok(fp)
}

/// The job's key ([`crate::job::job_key`], or [`crate::job::height_key`] for a height job).
pub fn job_key(sj: &SceneJob) -> String {
    match &sj.task {
        Task::Bake(job) => crate::job::job_key(job),
        Task::Height(job) => crate::job::height_key(job, &sj.names()),
        Task::Transfer(plan) => crate::job::transfer_key(plan, &sj.names()),
    }
}

/// Where a job's stamp lives: named by its outputs, which no other job shares.
pub fn stamp_path(root: &Path, sj: &SceneJob) -> PathBuf {
    let mut h = blake3::Hasher::new();
    for (_, name) in &sj.files {
        h.update(name.as_bytes());
        h.update(b"\0");
    }
    root.join(super::scene::CACHE_DIR).join(format!("{}.stamp", &h.finalize().to_hex()[..32]))
}

/// Whether the job's outputs are up to date with these fingerprints.
pub fn check(root: &Path, sj: &SceneJob, input: &str, settings: &str) -> Freshness {
    if let Some((_, missing)) = sj.files.iter().find(|(p, _)| !p.is_file()) {
        return Freshness::Stale(format!("output {missing} is missing"));
    }
    let Ok(stamp) = std::fs::read_to_string(stamp_path(root, sj)) else {
        return Freshness::Stale("no record of an earlier bake".into());
    };
    let mut lines = stamp.lines();
    let (Some(i), Some(s)) = (lines.next(), lines.next()) else {
        return Freshness::Stale("the cache record is unreadable".into());
    };
    if i.strip_prefix("input ") != Some(input) {
        Freshness::Stale("the input changed".into())
    } else if s.strip_prefix("settings ") != Some(settings) {
        Freshness::Stale("the settings changed".into())
    } else {
        Freshness::UpToDate
    }
}

/// Records that the job's outputs were made from these fingerprints.
pub fn record(root: &Path, sj: &SceneJob, input: &str, settings: &str) -> Result<()> {
    let path = stamp_path(root, sj);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let mut file = AtomicFile::create(&path)?;
    writeln!(file, "input {input}\nsettings {settings}").map_err(|e| Error::io(&path, e))?;
    file.commit()
}
