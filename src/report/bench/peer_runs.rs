//! The processes `bench --transfer` times: a command's wall time and output, and Blender's bake
//! by `bench/blender_transfer.py`, with where the bench's scripts and examples are.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The bundled examples, from the repository root or the crate's folder.
pub(super) fn examples() -> PathBuf {
    let here = Path::new("examples");
    if here.join("sphere.obj").exists() {
        here.to_path_buf()
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
    }
}

/// Where the bench's scripts are (`bench/`).
pub(super) fn scripts() -> PathBuf {
    examples().parent().unwrap_or(Path::new(".")).join("bench")
}

/// Blender's bake of `low` from `high` into `out` by `bench/blender_transfer.py` with `args`
/// after the three paths: its bake call's seconds.
pub(super) fn blender_bake(low: &Path, high: &Path, out: &Path, args: &[String]) -> Result<f64> {
    let mut cmd = Command::new("blender");
    cmd.args(["-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "-P"]).arg(scripts().join("blender_transfer.py")).arg("--");
    let (_, stdout, _) = run_timed(cmd.arg(low).arg(high).arg(out).args(args), "blender")?;
    let line = stdout.lines().find_map(|l| l.strip_prefix("BENCH ")).ok_or_else(|| Error::Internal("blender printed no BENCH line".into()))?;
    let v: serde_json::Value = serde_json::from_str(line).map_err(|e| Error::Internal(format!("blender's BENCH line: {e}")))?;
    Ok(v["bake_s"].as_f64().unwrap_or(f64::NAN))
}

/// Runs `cmd`, failing with its last stderr line where it fails: its wall time, stdout and stderr.
pub(super) fn run_timed(cmd: &mut Command, what: &str) -> Result<(f64, String, String)> {
    let t = Instant::now();
    let out = cmd.output().map_err(|e| Error::Internal(format!("cannot run {what}: {e}")))?;
    let wall = t.elapsed().as_secs_f64();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned());
    if !out.status.success() {
        return Err(Error::Internal(format!("{what} failed ({}): {}", out.status, stderr.lines().last().unwrap_or(""))));
    }
    Ok((wall, stdout, stderr))
}
