//! The command line: one file per command, each parsing its flags and calling the library; this
//! file holds the command list, the signal exit and the exit codes.
//!
//! Exit codes: 0 success, 1 runtime or I/O error, 2 usage error, 3 no Vulkan loader or device,
//! 128 + the signal when interrupted.

mod args;
mod bake;
mod batch;
#[cfg(feature = "bench")]
mod bench;
mod chart;
mod devices;
mod height;
mod preview;
mod provenance;
mod report;
mod transfer;

use crate::io::AtomicFile;
use crate::{Baker, Error};
use clap::{Parser, Subcommand};
use std::path::Path;
use std::process::ExitCode;

/// Bakes bump (height) maps into normal maps with Vulkan compute shaders.
#[derive(Debug, Parser)]
#[command(name = "bumpbake", version, about, long_about = None,
    after_help = "Exit codes: 0 success, 1 runtime or I/O error (or a failed batch job), 2 usage error, \
3 no Vulkan loader or device, 130/143 interrupted by SIGINT/SIGTERM.")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Bake a height map into a normal map (tangent space, or object space on a sphere or a mesh).
    Bake(Box<bake::BakeArgs>),
    /// List the Vulkan devices (the index is what --device takes).
    Devices,
    /// Integrate a tangent-space normal map back into the height whose bake is closest to it.
    Height(Box<height::HeightArgs>),
    /// Render a lit preview of a normal map (EXR or PNG) on a plane or a sphere.
    Preview(preview::PreviewArgs),
    /// Bake a high-poly mesh's normals into a low-poly mesh's UV layout (ray queries).
    Transfer(Box<transfer::TransferArgs>),
    /// Bake a scene's jobs (a TOML file), skipping what is up to date.
    Batch(batch::BatchArgs),
    /// Measure error against run time for every kernel and precision, or (--stress) check
    /// numerical stability on stiff and extreme inputs.
    Report(report::ReportArgs),
    #[cfg(feature = "bench")]
    /// Benchmark: per-stage times and throughput by size, a roofline probe, compression levels,
    /// start-up, and other bakers on the same input (writes DIR/results.json and results.md).
    Bench(bench::BenchArgs),
}

impl Command {
    fn name(&self) -> &'static str {
        match self {
            Command::Bake(_) => "bake",
            Command::Devices => "devices",
            Command::Height(_) => "height",
            Command::Preview(_) => "preview",
            Command::Transfer(_) => "transfer",
            Command::Batch(_) => "batch",
            Command::Report(_) => "report",
            #[cfg(feature = "bench")]
            Command::Bench(_) => "bench",
        }
    }
}

/// On SIGINT or SIGTERM: remove this process's temporary files and exit at once with
/// 128 + the signal, leaving every finished output as it is.
///
/// The exit is `_exit`, not `std::process::exit`: the latter runs the C and C++ exit handlers
/// (the driver's and LLVM's static destructors) while the bake's threads and the driver's own
/// workers may still be using what they tear down, which crashed one interrupted batch in
/// fifteen with SIGSEGV instead of exiting 128 + the signal.
fn handle_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            crate::io::remove_live_temporaries_then(|removed| {
                eprintln!("bumpbake: interrupted by signal {signal}; removed {removed} temporary file(s); finished outputs are intact");
                // SAFETY: `_exit` ends the process at once and touches no Rust or C state, so
                // it cannot race the threads still running.
                unsafe { libc::_exit(128 + signal) }
            });
        }
    });
}

/// Runs the command line, returning the process exit code.
pub fn main() -> ExitCode {
    handle_signals();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(e.exit_code() as u8);
        }
    };
    let name = cli.command.name();
    let result = match cli.command {
        Command::Bake(args) => bake::run(*args),
        Command::Devices => devices::run(),
        Command::Height(args) => height::run(*args),
        Command::Report(args) => report::run(args),
        Command::Preview(args) => preview::run(args),
        Command::Transfer(args) => transfer::run(*args),
        Command::Batch(args) => batch::run(args),
        #[cfg(feature = "bench")]
        Command::Bench(args) => bench::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bumpbake: error: {e}");
            // A flag or key at fault points at the flags; an input at fault (`Error::Input`)
            // is the one line.
            if e.exit_code() == 2 && !matches!(e, Error::Input(_)) {
                eprintln!("For more information, try 'bumpbake {name} --help'.");
            }
            ExitCode::from(e.exit_code())
        }
    }
}

/// Writes `contents` to `path` atomically.
fn write_file(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let mut file = AtomicFile::create(path)?;
    std::io::Write::write_all(&mut file, contents).map_err(|e| Error::Io { path: path.to_path_buf(), source: e })?;
    file.commit()
}

/// `value` as pretty JSON, written to `path` atomically.
fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), Error> {
    let json = serde_json::to_string_pretty(value).map_err(|e| Error::Internal(format!("cannot serialize {}: {e}", path.display())))?;
    write_file(path, json.as_bytes())
}

/// Fails (exit 1) if the validation layer said anything, printing each message.
fn check_validation(baker: &Baker) -> Result<(), Error> {
    fail_on_validation(&baker.validation_messages())
}

fn fail_on_validation(messages: &[String]) -> Result<(), Error> {
    for m in messages {
        eprintln!("bumpbake: validation: {m}");
    }
    if messages.is_empty() {
        Ok(())
    } else {
        Err(Error::Validation { count: messages.len() })
    }
}
