//! The source tree's shape: one concept per file (none over 500 lines), and no import cycle of
//! any length between files (layers point one way). Read from `src/` as text: a path is followed
//! through the `pub use` re-exports of the modules it passes (`crate::math::Wrap` is the file
//! that defines `Wrap`, not `math/mod.rs`).

use std::collections::{BTreeMap, BTreeSet, HashMap};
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

/// The `pub use` (and `pub(crate) use`) re-exports of a module: each name it exports, with the
/// full path it stands for. `self::`, `super::`, `crate::` and a child module's name are
/// resolved; a path into another crate is left out.
fn reexports(module: &[String], code: &str, modules: &BTreeMap<Vec<String>, PathBuf>) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    for prefix in ["pub use ", "pub(crate) use "] {
        for (start, _) in code.match_indices(prefix) {
            let stmt = &code[start + prefix.len()..];
            let stmt = &stmt[..stmt.find(';').unwrap_or(stmt.len())];
            let stmt: String = stmt.split_whitespace().collect::<Vec<_>>().join(" ");
            let (base, items) = match stmt.find('{') {
                Some(open) => (stmt[..open].trim_end_matches("::").to_string(), stmt[open + 1..].trim_end_matches('}').to_string()),
                None => match stmt.rfind("::") {
                    Some(sep) => (stmt[..sep].to_string(), stmt[sep + 2..].to_string()),
                    None => continue,
                },
            };
            let mut segments: Vec<&str> = base.split("::").collect();
            let mut full: Vec<String> = match segments.first().copied() {
                Some("crate") => {
                    segments.remove(0);
                    Vec::new()
                }
                Some("super") => {
                    segments.remove(0);
                    module[..module.len().saturating_sub(1)].to_vec()
                }
                Some("self") => {
                    segments.remove(0);
                    module.to_vec()
                }
                Some(first) => {
                    let mut child = module.to_vec();
                    child.push(first.to_string());
                    if !modules.contains_key(&child) {
                        continue; // another crate
                    }
                    module.to_vec()
                }
                None => continue,
            };
            full.extend(segments.iter().map(|s| s.to_string()));
            for item in items.split(',') {
                let item = item.trim();
                if item.is_empty() || item == "self" {
                    continue;
                }
                let (path, name) = match item.split_once(" as ") {
                    Some((p, n)) => (p.trim(), n.trim()),
                    None => (item, item.rsplit("::").next().unwrap_or(item)),
                };
                let mut target = full.clone();
                target.extend(path.split("::").map(String::from));
                out.push((name.to_string(), target));
            }
        }
    }
    out
}

/// The file a path refers to: the longest prefix that is a file, followed on through that
/// file's re-export of the next name, if it has one.
fn file_of(
    path: &[String],
    modules: &BTreeMap<Vec<String>, PathBuf>,
    exports: &HashMap<(Vec<String>, String), Vec<String>>,
) -> Option<Vec<String>> {
    let mut path = path.to_vec();
    for _ in 0..16 {
        let file = (0..=path.len()).rev().map(|n| path[..n].to_vec()).find(|p| modules.contains_key(p))?;
        match path.get(file.len()).and_then(|name| exports.get(&(file.clone(), name.clone()))) {
            Some(target) => {
                let mut next = target.clone();
                next.extend(path[file.len() + 1..].iter().cloned());
                path = next;
            }
            None => return Some(file),
        }
    }
    None
}

/// The strongly connected components of more than one file (Tarjan), each a set of files that
/// import each other around a cycle.
fn cycles(edges: &BTreeSet<(Vec<String>, Vec<String>)>) -> Vec<Vec<Vec<String>>> {
    struct Walk<'a> {
        next: BTreeMap<&'a Vec<String>, Vec<&'a Vec<String>>>,
        index: HashMap<&'a Vec<String>, usize>,
        low: HashMap<&'a Vec<String>, usize>,
        stack: Vec<&'a Vec<String>>,
        on_stack: BTreeSet<&'a Vec<String>>,
        found: Vec<Vec<Vec<String>>>,
    }
    fn visit<'a>(w: &mut Walk<'a>, v: &'a Vec<String>) {
        let i = w.index.len();
        w.index.insert(v, i);
        w.low.insert(v, i);
        w.stack.push(v);
        w.on_stack.insert(v);
        for u in w.next.get(v).cloned().unwrap_or_default() {
            if !w.index.contains_key(u) {
                visit(w, u);
                let l = w.low[u].min(w.low[v]);
                w.low.insert(v, l);
            } else if w.on_stack.contains(u) {
                let l = w.index[u].min(w.low[v]);
                w.low.insert(v, l);
            }
        }
        if w.low[v] == w.index[v] {
            let mut component = Vec::new();
            while let Some(u) = w.stack.pop() {
                w.on_stack.remove(u);
                component.push(u.clone());
                if u == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                w.found.push(component);
            }
        }
    }
    let mut w = Walk {
        next: BTreeMap::new(),
        index: HashMap::new(),
        low: HashMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    for (a, b) in edges {
        w.next.entry(a).or_default().push(b);
    }
    let starts: Vec<&Vec<String>> = w.next.keys().copied().collect();
    for v in starts {
        if !w.index.contains_key(v) {
            visit(&mut w, v);
        }
    }
    w.found
}

/// Each source file by its module path.
type Modules = BTreeMap<Vec<String>, PathBuf>;
/// Import edges, (importer, imported), between files.
type Edges = BTreeSet<(Vec<String>, Vec<String>)>;

/// Every source file's module path and the import edges between files.
fn tree() -> (Modules, Edges) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let modules: BTreeMap<Vec<String>, PathBuf> = files.iter().map(|f| (module_of(&src, f), f.clone())).collect();
    let codes: BTreeMap<&Vec<String>, String> = modules.iter().map(|(m, f)| (m, code(&std::fs::read_to_string(f).unwrap()))).collect();
    let mut exports = HashMap::new();
    for (module, code) in &codes {
        for (name, target) in reexports(module, code, &modules) {
            exports.insert(((*module).clone(), name), target);
        }
    }
    let mut edges = BTreeSet::new();
    for (module, code) in &codes {
        for path in references(module, code) {
            if let Some(target) = file_of(&path, &modules, &exports).filter(|t| t != *module && !t.is_empty()) {
                edges.insert(((*module).clone(), target));
            }
        }
    }
    (modules, edges)
}

#[test]
fn no_source_file_is_over_500_lines() {
    let (modules, _) = tree();
    let long: Vec<String> = modules
        .values()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).unwrap().lines().count();
            (lines > 500).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "over 500 lines: {long:?}");
}

#[test]
fn no_files_import_each_other_around_a_cycle_of_any_length() {
    let (_, edges) = tree();
    assert!(edges.len() > 50, "the scan found too few imports to be reading the tree: {}", edges.len());
    let found: Vec<String> = cycles(&edges).iter().map(|c| c.iter().map(|m| m.join("::")).collect::<Vec<_>>().join(" , ")).collect();
    assert!(found.is_empty(), "files in an import cycle (each group imports itself through the others): {found:#?}");
}

/// The scan itself: a re-export is followed to the file that defines the name, and a cycle of
/// three files is found where no two import each other directly.
#[test]
fn the_scan_follows_reexports_and_finds_long_cycles() {
    let m = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    let modules: BTreeMap<Vec<String>, PathBuf> = ["a", "a::x", "b"].iter().map(|s| (m(s), PathBuf::from(s))).collect();
    let exports: HashMap<_, _> = reexports(&m("a"), "pub use x::Thing;\npub use crate::b::{Other as O};", &modules)
        .into_iter()
        .map(|(n, t)| ((m("a"), n), t))
        .collect();
    assert_eq!(file_of(&m("a::Thing"), &modules, &exports), Some(m("a::x")));
    assert_eq!(file_of(&m("a::O::new"), &modules, &exports), Some(m("b")));
    assert_eq!(file_of(&m("a::Local"), &modules, &exports), Some(m("a")));
    let edges: BTreeSet<_> = [("p", "q"), ("q", "r"), ("r", "p"), ("r", "s")].iter().map(|(a, b)| (m(a), m(b))).collect();
    assert_eq!(cycles(&edges), vec![vec![m("p"), m("q"), m("r")]]);
}

/// The ground floor (`vocab`) imports nothing of the crate, and `math` only the ground floor.
#[test]
fn the_ground_floor_imports_nothing_and_math_only_the_ground_floor() {
    let (_, edges) = tree();
    let under = |m: &Vec<String>, top: &str| m.first().is_some_and(|f| f == top);
    let wrong: Vec<String> = edges
        .iter()
        .filter(|(a, b)| (under(a, "vocab") && !under(b, "vocab")) || (under(a, "math") && !under(b, "math") && !under(b, "vocab")))
        .map(|(a, b)| format!("{} -> {}", a.join("::"), b.join("::")))
        .collect();
    assert!(wrong.is_empty(), "imports that run up from the ground floor or math: {wrong:?}");
}

/// A concept is a folder, so a reader finds it by its name: no folder under `src/` holds more
/// than 12 files at its top.
#[test]
fn no_folder_has_more_than_12_files_at_its_top() {
    fn walk(dir: &Path, crowded: &mut Vec<String>) {
        let entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        let files = entries.iter().filter(|p| p.is_file()).count();
        if files > 12 {
            crowded.push(format!("{} ({files} files)", dir.display()));
        }
        for sub in entries.iter().filter(|p| p.is_dir()) {
            walk(sub, crowded);
        }
    }
    let mut crowded = Vec::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), &mut crowded);
    assert!(crowded.is_empty(), "folders with more than 12 files at their top: {crowded:?}");
}

/// The lines of a file that carry code or docs: blank lines, plain comments (not `///` or
/// `//!`), lone punctuation and imports are left out, and each line is trimmed; with each
/// line's number.
fn code_lines(text: &str) -> Vec<(usize, String)> {
    let comment = |l: &str| l.starts_with("//") && !l.starts_with("///") && !l.starts_with("//!");
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim().to_string()))
        .filter(|(_, l)| !l.is_empty() && !comment(l) && !l.starts_with("use ") && l.chars().any(|c| c.is_alphanumeric()))
        .collect()
}

/// Logic written once: no run of more than 12 identical code lines stands in two places of
/// `src/` (the same file's overlapping windows aside).
#[test]
fn no_two_places_in_src_share_more_than_12_identical_lines() {
    const RUN: usize = 13;
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let mut seen: HashMap<Vec<String>, (PathBuf, usize, usize)> = HashMap::new();
    let mut twice = BTreeSet::new();
    for file in &files {
        let lines = code_lines(&std::fs::read_to_string(file).unwrap());
        for (k, window) in lines.windows(RUN).enumerate() {
            let text: Vec<String> = window.iter().map(|(_, l)| l.clone()).collect();
            match seen.get(&text) {
                Some((f, at, index)) if f != file || k >= index + RUN => {
                    let rel = |p: &Path| p.strip_prefix(&src).unwrap().display().to_string();
                    twice.insert(format!("{}:{at} ~ {}:{}", rel(f), rel(file), window[0].0));
                }
                Some(_) => {}
                None => {
                    seen.insert(text, (file.clone(), window[0].0, k));
                }
            }
        }
    }
    assert!(twice.is_empty(), "runs of {RUN} identical code lines in two places (make one piece of code serve both): {twice:#?}");
}

/// The scan itself: plain comments, blank lines, punctuation and imports are not lines of code;
/// doc comments are.
#[test]
fn the_duplicate_scan_counts_code_lines() {
    let run = |n: usize| (0..n).map(|i| format!("let x{i} = f({i});\n// a note\n\n")).collect::<String>();
    assert_eq!(code_lines(&run(13)).len(), 13);
    assert_eq!(code_lines("use a::b;\n}\n    );\nfoo(1);\n/// A doc.\n")[..], [(4, "foo(1);".to_string()), (5, "/// A doc.".to_string())]);
}
