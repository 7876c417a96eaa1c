//! Timing runs summed up: median, fastest and slowest.

use serde::Serialize;
use std::time::Duration;

/// Median, min and max of some runs, in seconds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// Fastest.
    pub min: f64,
    /// Slowest.
    pub max: f64,
}

impl Spread {
    /// The spread of some runs (at least one).
    pub fn of_runs(runs: Vec<f64>) -> Self {
        Self::of(runs)
    }

    pub(crate) fn of(mut runs: Vec<f64>) -> Self {
        runs.sort_by(f64::total_cmp);
        Spread { median: runs[runs.len() / 2], min: runs[0], max: runs[runs.len() - 1] }
    }
}

/// Seconds of a duration.
pub fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

/// The median of some values (at least one; the upper one of an even count).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
