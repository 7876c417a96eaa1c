//! The pages are part of the product: README.md and docs/*.md.
//!
//! - every `console` block runs through `trycmd` (exit code, and the output the page shows),
//!   in a temporary folder holding a copy of `examples/`, with validation on;
//! - a `bumpbake` command in any other kind of block fails, so no shown command goes untested;
//! - every flag table matches `bumpbake CMD --help`, both ways;
//! - the generated blocks equal what `make docs` (docs/tables.py) writes;
//! - every relative link and picture names a file that exists.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// README.md and every page of docs/.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![Path::new(ROOT).join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

fn name(page: &Path) -> String {
    page.strip_prefix(ROOT).unwrap().display().to_string()
}

/// The fenced blocks of a page: (the fence's info string, its first line number, its lines).
fn blocks(text: &str) -> Vec<(String, usize, Vec<String>)> {
    let mut out = Vec::new();
    let mut open: Option<(String, usize, Vec<String>)> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match &mut open {
            None if fence => open = Some((line.trim_start().trim_start_matches('`').trim().to_string(), i + 1, Vec::new())),
            Some(_) if fence => out.push(open.take().unwrap()),
            Some((_, _, lines)) => lines.push(line.to_string()),
            None => {}
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// trycmd drops the newline that ends a shown output (so a page can show output without one),
/// and every output bumpbake prints ends in one: in the copy trycmd reads, an output shown to
/// its last line gets an empty line after it, before the next command or the closing fence.
/// A `...` or a command without output is left as it is.
fn with_final_newlines(text: &str) -> String {
    let mut out = String::new();
    let mut console = false;
    let mut previous_is_output = false;
    for line in text.lines() {
        let fence = line.trim_start().starts_with("```");
        if console && (fence || line.starts_with("$ ")) && previous_is_output {
            out.push('\n');
        }
        if fence {
            console = !console && line.trim_start().trim_start_matches('`').trim() == "console";
        }
        previous_is_output =
            console && !fence && !line.starts_with("$ ") && !line.starts_with("> ") && !line.starts_with("? ") && line != "...";
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// Every console block of every page, run by trycmd in a folder of its own per page.
#[test]
fn shown_commands_run() {
    // The examples bake on the device; where there is none, say so (under CI this fails).
    if common::baker().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cases = trycmd::TestCases::new();
    cases.register_bin("bumpbake", PathBuf::from(env!("CARGO_BIN_EXE_bumpbake")));
    cases.env("BUMPBAKE_VALIDATION", "1");
    cases.env("XDG_CACHE_HOME", dir.path().join("cache").display().to_string());
    // The pages show lavapipe's output; a machine with a GPU runs them there too.
    let lavapipe = Path::new("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json");
    if lavapipe.exists() {
        cases.env("VK_DRIVER_FILES", lavapipe.display().to_string());
        cases.env("VK_ICD_FILENAMES", lavapipe.display().to_string());
    }
    let mut any = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        if !blocks(&text).iter().any(|(info, _, _)| info == "console") {
            continue;
        }
        // trycmd runs FILE.md in FILE.in/ when that folder exists: the page's own sandbox.
        let stem = name(&page).replace(['/', '.'], "_");
        let copy = dir.path().join(format!("{stem}.md"));
        std::fs::write(&copy, with_final_newlines(&text)).unwrap();
        let sandbox = dir.path().join(format!("{stem}.in"));
        copy_dir(&Path::new(ROOT).join("examples"), &sandbox.join("examples"));
        std::fs::create_dir_all(sandbox.join("out")).unwrap();
        eprintln!("docs: {} runs as {} (an empty line after each output shown to its end)", name(&page), copy.display());
        cases.case(&copy);
        any += 1;
    }
    assert!(any >= 10, "only {any} pages have console examples");
    cases.run();
}

/// A `bumpbake` command anywhere but a console block would go untested.
#[test]
fn every_shown_command_is_a_console_block() {
    let mut bad = Vec::new();
    for page in pages() {
        for (info, first, lines) in blocks(&std::fs::read_to_string(&page).unwrap()) {
            if info == "console" {
                continue;
            }
            for (k, line) in lines.iter().enumerate() {
                let l = line.trim_start().trim_start_matches("$ ");
                if l.starts_with("bumpbake ") || l.starts_with("./target/release/bumpbake ") {
                    bad.push(format!("{}:{}: {line}", name(&page), first + 1 + k));
                }
            }
        }
    }
    assert!(bad.is_empty(), "bumpbake commands outside console blocks (make them ```console, so they are tested):\n{}", bad.join("\n"));
}

/// The long flags of `bumpbake CMD --help`, without --help and --version.
fn help_flags(command: &str) -> BTreeSet<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_bumpbake")).args([command, "--help"]).output().unwrap();
    assert!(out.status.success(), "bumpbake {command} --help failed");
    let text = String::from_utf8(out.stdout).unwrap();
    text.lines()
        .filter_map(|l| {
            // A flag's own line: two spaces, an optional short form, then the long one.
            let l = l.strip_prefix("  ")?;
            let l = if l.starts_with('-') && l.as_bytes().get(1) != Some(&b'-') { l.get(4..)? } else { l.strip_prefix("    ")? };
            let flag: String = l.strip_prefix("--")?.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
            (!flag.is_empty()).then(|| format!("--{flag}"))
        })
        .filter(|f| f != "--help" && f != "--version")
        .collect()
}

/// The subcommands `bumpbake --help` lists (without `help`).
fn commands() -> Vec<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_bumpbake")).arg("--help").output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let list = text.split("Commands:").nth(1).unwrap().split("\n\n").next().unwrap();
    list.lines()
        .filter_map(|l| l.strip_prefix("  ").filter(|l| !l.starts_with(' ')))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

/// The long flags in backticks in a cell.
fn flags_in(cell: &str) -> Vec<String> {
    let mut out = Vec::new();
    for code in cell.split('`').skip(1).step_by(2) {
        for word in code.split([' ', ',', '/', '|']) {
            if let Some(rest) = word.strip_prefix("--") {
                let flag: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '-').collect();
                if !flag.is_empty() {
                    out.push(format!("--{flag}"));
                }
            }
        }
    }
    out
}

/// Every flag table: a header whose first cell names commands in backticks and ends in `flag`.
/// Returns, per command, each documented flag with where its row is.
fn documented_flags(known: &[String]) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut out: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let mut table: Option<Vec<String>> = None;
        for (i, line) in text.lines().enumerate() {
            if !line.starts_with('|') {
                table = None;
                continue;
            }
            let first = line.trim_matches('|').split('|').next().unwrap_or("").trim().to_string();
            match &table {
                None => {
                    if first.ends_with(" flag") && first.contains('`') {
                        let cmds: Vec<String> =
                            first.split('`').skip(1).step_by(2).map(|c| c.trim_start_matches("bumpbake ").to_string()).collect();
                        for c in &cmds {
                            assert!(known.contains(c), "{}:{}: a flag table for `{c}`, which is not a command", name(&page), i + 1);
                        }
                        table = Some(cmds);
                    } else {
                        table = Some(Vec::new());
                    }
                }
                Some(cmds) => {
                    for flag in flags_in(&first) {
                        for c in cmds {
                            out.entry(c.clone()).or_default().entry(flag.clone()).or_insert_with(|| format!("{}:{}", name(&page), i + 1));
                        }
                    }
                }
            }
        }
    }
    out
}

#[test]
fn flag_tables_match_help() {
    let commands = commands();
    assert!(commands.len() >= 6, "bumpbake --help lists {commands:?}");
    let documented = documented_flags(&commands);
    let mut problems = Vec::new();
    for c in &commands {
        let help = help_flags(c);
        let rows = documented.get(c).cloned().unwrap_or_default();
        for f in help.iter().filter(|f| !rows.contains_key(*f)) {
            problems.push(format!("`bumpbake {c} {f}` exists but no flag table of `{c}` has a row for it"));
        }
        for (f, at) in rows.iter().filter(|(f, _)| !help.contains(*f)) {
            problems.push(format!("{at}: a row names `{f}`, which `bumpbake {c} --help` does not list"));
        }
    }
    assert!(problems.is_empty(), "the flag tables and --help disagree:\n{}", problems.join("\n"));
}

/// The included tables and the README's summary are what `make docs` writes from the
/// benchmark's and the report's files, never hand edits.
#[test]
fn generated_blocks_are_current() {
    let out = Command::new("python3").arg(Path::new(ROOT).join("docs/tables.py")).arg("--check").output();
    let out = out.expect("python3 runs docs/tables.py (make deps installs it)");
    assert!(
        out.status.success(),
        "docs/tables.py --check failed (run `make docs`):\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every relative link or picture of a page names a file that exists.
#[test]
fn links_resolve() {
    let mut broken = Vec::new();
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        let mut targets: Vec<String> = Vec::new();
        for part in text.split("](").skip(1) {
            targets.push(part.split(')').next().unwrap_or("").to_string());
        }
        for part in text.split("src=\"").skip(1) {
            targets.push(part.split('"').next().unwrap_or("").to_string());
        }
        for t in targets {
            let path = t.split('#').next().unwrap_or("");
            if path.is_empty() || path.contains("://") || path.contains(' ') {
                continue;
            }
            if !page.parent().unwrap().join(path).exists() {
                broken.push(format!("{}: {t}", name(&page)));
            }
        }
    }
    assert!(broken.is_empty(), "links to files that do not exist:\n{}", broken.join("\n"));
}

/// README.md is the front door: at most 250 lines.
#[test]
fn readme_is_short() {
    let lines = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap().lines().count();
    assert!(lines <= 250, "README.md has {lines} lines; move the detail to a page of docs/");
}
