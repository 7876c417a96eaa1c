//! Measurements users can read: error against run time (`bumpbake report`) and the numerical
//! stability suite (`bumpbake report --stress`), and the benchmark (`bumpbake bench`; its
//! modules, with the peer runner and the synthetic terrain, are behind the `bench` feature).

pub mod accuracy;
pub mod bc;
#[cfg(feature = "bench")]
pub mod bench;
#[cfg(feature = "bench")]
pub mod bench_ao;
#[cfg(feature = "bench")]
pub mod bench_bc5;
#[cfg(feature = "bench")]
pub mod bench_codecs;
#[cfg(feature = "bench")]
pub mod bench_decode;
#[cfg(feature = "bench")]
pub mod bench_exr;
#[cfg(feature = "bench")]
pub mod bench_height;
#[cfg(feature = "bench")]
pub mod bench_height_exr;
#[cfg(feature = "bench")]
pub mod bench_layers;
#[cfg(feature = "bench")]
pub mod bench_mesh;
#[cfg(feature = "bench")]
pub mod bench_startup;
#[cfg(feature = "bench")]
pub mod bench_transfer;
pub mod fields;
pub mod integration;
pub mod markdown;
#[cfg(feature = "bench")]
pub mod peers;
pub mod spread;
pub mod stress;
pub mod surface_maps;
#[cfg(feature = "bench")]
pub mod terrain;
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
