//! Measurements users can read: error against run time (`bumpbake report`) and the numerical
//! stability suite (`bumpbake report --stress`), and the benchmark (`bumpbake bench`, its own
//! room `bench/`, with the peer runner and the synthetic terrain, behind the `bench` feature).

pub mod accuracy;
pub mod bc;
#[cfg(feature = "bench")]
pub mod bench;
pub mod fields;
pub mod integration;
pub mod markdown;
pub mod spread;
pub mod stress;
pub mod surface_maps;
pub mod textures;
pub mod transfer_pair;

pub use accuracy::{AccuracyReport, Precision, ReportOptions, SummaryRow};

/// The machine a measurement ran on, as its tables name it: the CPU model and its threads.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{cpu}, {cores} threads")
}
