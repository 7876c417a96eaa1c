//! The source tree's shape: one concept per file (none over 500 lines), and no two files that
//! import each other (layers point one way). Read from `src/` as text.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module path of a source file: `src/bake/mesh.rs` is `bake::mesh`, `src/io/mod.rs` is `io`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib" || p == "main") {
        parts.pop();
    }
    parts
}

/// The code of a file before its unit tests, without comments.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]").next().unwrap_or_default();
    body.lines().map(|l| l.split("//").next().unwrap_or_default()).collect::<Vec<_>>().join("\n")
}

/// The identifiers of a path `a::b::c` at the start of `rest`.
fn path_at(mut rest: &str) -> Vec<String> {
    let mut path = Vec::new();
    loop {
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        if name.is_empty() {
            return path;
        }
        rest = &rest[name.len()..];
        path.push(name);
        match rest.strip_prefix("::") {
            Some(r) => rest = r,
            None => return path,
        }
    }
}

/// Every `crate::…` and `super::…` path in `code` (each item of a `{…}` list too), as module
/// paths from the crate root.
fn references(module: &[String], code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for root in ["crate::", "super::"] {
        for (start, _) in code.match_indices(root) {
            if start > 0 && (code.as_bytes()[start - 1].is_ascii_alphanumeric() || code.as_bytes()[start - 1] == b'_') {
                continue;
            }
            let base: Vec<String> = if root == "crate::" { Vec::new() } else { module[..module.len().saturating_sub(1)].to_vec() };
            let rest = &code[start + root.len()..];
            let prefix = path_at(rest);
            let after = &rest[prefix.iter().map(|p| p.len() + 2).sum::<usize>().min(rest.len())..];
            let mut full = base.clone();
            full.extend(prefix.iter().cloned());
            match after.strip_prefix('{').and_then(|r| r.split('}').next()) {
                Some(items) if rest[..rest.len() - after.len()].ends_with("::") => {
                    for item in items.split(',') {
                        let mut p = full.clone();
                        p.extend(path_at(item.trim()));
                        out.push(p);
                    }
                }
                _ => out.push(full),
            }
        }
    }
    out
}

#[test]
fn no_source_file_is_over_500_lines_and_none_imports_a_file_that_imports_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let modules: BTreeMap<Vec<String>, PathBuf> = files.iter().map(|f| (module_of(&src, f), f.clone())).collect();
    let mut long = Vec::new();
    let mut edges: BTreeSet<(Vec<String>, Vec<String>)> = BTreeSet::new();
    for (module, file) in &modules {
        let text = std::fs::read_to_string(file).unwrap();
        let lines = text.lines().count();
        if lines > 500 {
            long.push(format!("{} ({lines} lines)", file.display()));
        }
        for path in references(module, &code(&text)) {
            // The longest prefix that is a file is the file referred to.
            let target = (0..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| modules.contains_key(p));
            if let Some(target) = target.filter(|t| t != module && !t.is_empty()) {
                edges.insert((module.clone(), target));
            }
        }
    }
    assert!(long.is_empty(), "over 500 lines: {long:?}");
    let mutual: Vec<String> = edges
        .iter()
        .filter(|(a, b)| a < b && edges.contains(&(b.clone(), a.clone())))
        .map(|(a, b)| format!("{} <-> {}", a.join("::"), b.join("::")))
        .collect();
    assert!(mutual.is_empty(), "files that import each other: {mutual:?}");
    assert!(edges.len() > 50, "the scan found too few imports to be reading the tree: {}", edges.len());
}
