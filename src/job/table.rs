//! A scene's TOML table read as flags: key `wrap_u = "repeat"` is `--wrap-u=repeat`, parsed by
//! [`JobSpec`]'s own clap parser, so a scene key and its flag cannot mean different things.
//! Strings and numbers pass as their text, arrays as comma-separated lists, booleans turn a
//! switch on or leave it off.

use super::origin::Origin;
use super::spec::JobSpec;
use crate::error::Result;
use clap::{Args, Command, FromArgMatches};
use std::collections::BTreeMap;
use toml::Value;

/// The clap command that parses a [`JobSpec`], with no binary name.
pub fn spec_command() -> Command {
    JobSpec::augment_args(Command::new("job").no_binary_name(true).disable_help_flag(true))
}

/// The scene key of a flag: its long name with `_` for `-`.
pub fn key_of(long: &str) -> String {
    long.replace('-', "_")
}

/// Fills a spec from a table's keys (every one a [`JobSpec`] setting; the caller has taken the
/// scene's own keys out). Errors name the key at fault through `origin`.
pub fn spec_from_table(table: &BTreeMap<String, Value>, origin: &Origin) -> Result<JobSpec> {
    let command = spec_command();
    let mut args = Vec::new();
    for (key, value) in table {
        let long = key.replace('_', "-");
        let Some(arg) = command.get_arguments().find(|a| a.get_long() == Some(long.as_str())) else {
            return Err(origin.err(key, format!("unknown key `{key}`")));
        };
        let repeated = matches!(arg.get_action(), clap::ArgAction::Append);
        let arg_strings = if let (true, Value::Array(items)) = (repeated, value) {
            // A repeatable flag (`-o`): one flag per item.
            let texts: Option<Vec<String>> = items.iter().map(text).collect();
            let texts = texts.ok_or_else(|| origin.err(key, "expected a list of strings"))?;
            texts.into_iter().map(|t| format!("--{long}={t}")).collect()
        } else if arg.get_action().takes_values() {
            vec![format!("--{long}={}", text(value).ok_or_else(|| origin.err(key, "expected a string, a number or a list of them"))?)]
        } else {
            match value {
                Value::Boolean(true) => vec![format!("--{long}")],
                Value::Boolean(false) => Vec::new(),
                _ => return Err(origin.err(key, "expected true or false")),
            }
        };
        // Each key alone first, so that a bad value names its own key and line.
        if let Err(e) = command.clone().try_get_matches_from(&arg_strings) {
            return Err(origin.err(key, clap_message(&e)));
        }
        args.extend(arg_strings);
    }
    let matches = command.try_get_matches_from(&args).map_err(|e| origin.job_err(clap_message(&e)))?;
    JobSpec::from_arg_matches(&matches).map_err(|e| origin.job_err(clap_message(&e)))
}

/// A value as a flag's text: strings as they are, numbers in their shortest form, a list of
/// them comma-separated; `None` for booleans, tables and nested lists.
pub(crate) fn text(value: &Value) -> Option<String> {
    match value {
        Value::String(s) => Some(s.clone()),
        Value::Integer(i) => Some(i.to_string()),
        Value::Float(f) => Some(crate::vocab::shortest(*f)),
        Value::Array(items) => {
            let parts: Option<Vec<String>> = items.iter().map(|v| if matches!(v, Value::Array(_)) { None } else { text(v) }).collect();
            parts.map(|p| p.join(","))
        }
        _ => None,
    }
}

/// clap's message without its `error:` prefix, usage and hint: one line.
fn clap_message(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let first = rendered.lines().next().unwrap_or_default();
    first.strip_prefix("error: ").unwrap_or(first).to_string()
}
