//! `bumpbake bench`'s start-up as a build system sees it: whole processes of `bumpbake devices`
//! (the loader, the instance, the device list) against a 256² bake, alternated.

use crate::report::spread::Spread;
use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// Start-up as a build system sees it: whole processes.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StartupProcesses {
    /// `bumpbake devices`, s.
    pub devices: Spread,
    /// A 256² `bumpbake bake`, s.
    pub bake: Spread,
    /// bake / devices (medians): the start-up target is 1.5 or less.
    pub ratio: f64,
}

/// `bumpbake devices` and a bake of `input` (256²) into `out` as whole processes, alternated so
/// both see the same machine, three times `repeats` runs each (they are short).
pub fn run(out: &Path, repeats: usize, input: &Path) -> Result<StartupProcesses> {
    let me = std::env::current_exe().map_err(|e| Error::io(Path::new("bumpbake"), e))?;
    let run = |args: &[&std::ffi::OsStr]| -> Result<f64> {
        let mut cmd = std::process::Command::new(&me);
        cmd.args(args).env_remove("BUMPBAKE_VALIDATION");
        crate::report::bench::peers::time(&mut cmd).map(|d| d.as_secs_f64()).map_err(|e| Error::Internal(format!("bench's start-up run: {e}")))
    };
    let output = out.join("startup.png");
    let bake: [&std::ffi::OsStr; 4] = ["bake".as_ref(), input.as_os_str(), "-o".as_ref(), output.as_os_str()];
    // One of each first, not counted: the page cache and Mesa's shader cache warm up.
    run(&["devices".as_ref()])?;
    run(&bake)?;
    let (mut devices, mut bakes) = (Vec::new(), Vec::new());
    for _ in 0..3 * repeats {
        devices.push(run(&["devices".as_ref()])?);
        bakes.push(run(&bake)?);
    }
    let (devices, bake) = (Spread::of(devices), Spread::of(bakes));
    Ok(StartupProcesses { devices, bake, ratio: bake.median / devices.median })
}
