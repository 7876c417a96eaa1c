//! Measurements users can read: error against run time (`bumpbake report`) and the numerical
//! stability suite (`bumpbake report --stress`).

pub mod accuracy;
pub mod chart;
pub mod fields;
pub mod stress;

pub use accuracy::{AccuracyReport, AngleStats, Precision, ReportOptions, SummaryRow};
