//! [`Origin`]: where a job's spec came from, so that an error names the setting in its user's
//! terms (`--flag` on the command line, `file:line: key` in a scene, `key` in a program's keywords).

use crate::error::Error;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Where a spec came from, so that an error names the setting in its user's terms.
#[derive(Debug, Clone)]
pub enum Origin {
    /// The command line: errors name `--flag`.
    Flags,
    /// A program's keyword arguments (the Python module's): errors name `key`.
    Keywords,
    /// A scene's job table: errors name `file:line: key`.
    Scene {
        /// The scene file.
        path: PathBuf,
        /// The line of each key given (job or defaults).
        lines: BTreeMap<String, usize>,
        /// The line of the `[[job]]` table, for errors about the table as a whole.
        table: usize,
    },
}

impl Origin {
    /// A usage error about the setting `key` (its scene name).
    pub fn err(&self, key: &str, message: impl Into<String>) -> Error {
        let message = message.into();
        match self {
            Origin::Flags => Error::Usage(format!("--{}: {message}", key.replace('_', "-"))),
            Origin::Keywords => Error::Usage(format!("{key}: {message}")),
            Origin::Scene { path, lines, table } => {
                // Which files a scene job writes is its `outputs` list's choice.
                let key = match key {
                    k if lines.contains_key(k) => k,
                    "output" | "derivatives" | "preview" | "roughness" if lines.contains_key("outputs") => "outputs",
                    k => k,
                };
                Error::Scene { path: path.clone(), line: lines.get(key).copied().unwrap_or(*table), key: key.to_string(), message }
            }
        }
    }

    /// A usage error about the job as a whole.
    pub fn job_err(&self, message: impl Into<String>) -> Error {
        match self {
            Origin::Flags | Origin::Keywords => Error::Usage(message.into()),
            Origin::Scene { path, table, .. } => {
                Error::Scene { path: path.clone(), line: *table, key: "-".into(), message: message.into() }
            }
        }
    }
}
