//! Measurements users can read: error against run time (`bumpbake report`) and the numerical
//! stability suite (`bumpbake report --stress`), and the benchmark (`bumpbake bench`).

pub mod accuracy;
pub mod bench;
pub mod bench_mesh;
pub mod chart;
pub mod fields;
pub mod peers;
pub mod spread;
pub mod stress;
pub mod terrain;

pub use accuracy::{AccuracyReport, AngleStats, Precision, ReportOptions, SummaryRow};
