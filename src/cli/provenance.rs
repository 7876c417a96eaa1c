//! Where a table's numbers came from: the command that made them, the commit of the source
//! tree it ran from, the machine and device, and the day. `bench` and `report` write it into
//! their JSON and at the head of their Markdown, which `docs/` includes as it is.

use serde::Serialize;

/// The command, commit, machine, device and date of one measurement.
#[derive(Debug, Clone, Serialize)]
pub struct Provenance {
    /// The command line as typed, `bumpbake` first.
    pub command: String,
    /// `git rev-parse --short HEAD` of the checkout the binary was built in, `-dirty` where
    /// what it is built from (`src/`, `glsl/`, the build script, the manifests) has uncommitted
    /// changes, or `unknown` outside a git checkout.
    pub commit: String,
    /// The CPU model and its threads.
    pub machine: String,
    /// The Vulkan device the numbers were measured on (empty where the results do not say).
    pub device: String,
    /// The day, UTC, as YYYY-MM-DD.
    pub date: String,
}

impl Provenance {
    /// This process's command line, the source tree's commit and today, for `device`.
    pub fn now(device: &str) -> Self {
        let args: Vec<String> = std::env::args().skip(1).map(|a| quote(&a)).collect();
        Provenance {
            command: format!("bumpbake {}", args.join(" ")),
            commit: commit(),
            machine: crate::report::machine(),
            device: device.to_string(),
            date: today(),
        }
    }

    /// The line a Markdown table's page starts with.
    pub fn line(&self) -> String {
        let device = if self.device.is_empty() { String::new() } else { format!(", device {}", self.device) };
        format!("Made by `{}` at commit `{}` on {} ({}{device}).\n\n", self.command, self.commit, self.date, self.machine)
    }

    /// `value` with this provenance under `"provenance"` (an object gains the key; any other
    /// value is wrapped as `{"provenance", "results"}`).
    pub fn stamp(&self, mut value: serde_json::Value) -> serde_json::Value {
        let me = serde_json::json!(self);
        match value.as_object_mut() {
            Some(map) => {
                map.insert("provenance".into(), me);
                value
            }
            None => serde_json::json!({ "provenance": me, "results": value }),
        }
    }
}

/// `value` as a JSON value, or the error naming what could not be serialized.
pub fn to_json(what: &str, value: &impl Serialize) -> Result<serde_json::Value, crate::Error> {
    serde_json::to_value(value).map_err(|e| crate::Error::Internal(format!("cannot serialize {what}: {e}")))
}

/// A shell word as the user would type it.
fn quote(arg: &str) -> String {
    if !arg.is_empty() && arg.chars().all(|c| c.is_ascii_alphanumeric() || "-_=.,/:+@%".contains(c)) {
        arg.to_string()
    } else {
        format!("'{}'", arg.replace('\'', "'\\''"))
    }
}

/// The commit of the checkout this binary was built in (its manifest's directory).
fn commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short", "HEAD"]) {
        Some(head) if !head.is_empty() => {
            // Only what the binary is built from counts: pages and results change around it.
            let inputs = ["src", "glsl", "build", "build.rs", "crates", "Cargo.toml", "Cargo.lock"];
            let mut args = vec!["status", "--porcelain", "--untracked-files=no", "--"];
            args.extend(inputs);
            let dirty = git(&args).is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{head}-dirty")
            } else {
                head
            }
        }
        _ => "unknown".into(),
    }
}

/// Today in UTC, from the days since 1970 (Howard Hinnant's civil-from-days).
fn today() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}
