//! The house the README draws: every file of `src/` sits on one layer of the README's
//! Architecture table (read from the README itself, so the table and this test cannot part),
//! imports only from its own layer or those below, and no files import each other in a circle.
//!
//! Imports are read from the source text: `use` trees (braces expanded) and paths in the code
//! that start with `crate::`, `super::`, `self::`, `hydrogas::` or a child module's name. Each
//! path goes to the file of the longest module prefix it names (`crate::study::plan::Plan` →
//! `src/study/plan.rs`); `crate::NAME!` goes to the file that defines `macro_rules! NAME`.
//! Comments and string literals are blanked first; `$crate::` paths inside a macro are the
//! expansion site's, not the defining file's.
//!
//! `cargo test --test layers -- --nocapture` prints the picture: files, arrows, arrows per
//! layer pair, and each file's layer.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One row of the README's table: its name and the `src/` paths it claims (a path ending in
/// `/` claims a folder).
struct Layer {
    name: String,
    places: Vec<String>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Architecture table of the README, bottom layer first.
fn readme_layers(readme: &str) -> Vec<Layer> {
    let section = readme
        .split("\n## Architecture")
        .nth(1)
        .expect("the README has an `## Architecture` section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let mut layers = Vec::new();
    let mut in_table = false;
    for line in section.lines() {
        let line = line.trim();
        if !line.starts_with('|') {
            if in_table {
                break;
            }
            continue;
        }
        in_table = true;
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() < 2 || cells[0] == "layer" || cells[0].starts_with("---") {
            continue;
        }
        let places: Vec<String> = cells[1]
            .split('`')
            .skip(1)
            .step_by(2)
            .filter(|p| p.starts_with("src/"))
            .map(|p| p.trim_start_matches("src/").to_string())
            .collect();
        assert!(
            !places.is_empty(),
            "README Architecture: layer `{}` names no `src/` path",
            cells[0]
        );
        layers.push(Layer {
            name: cells[0].to_string(),
            places,
        });
    }
    assert!(
        layers.len() >= 2,
        "README Architecture: expected a table of layers, found {} rows",
        layers.len()
    );
    layers
}

/// Every `.rs` file under `src/`, relative to it, with `/` separators.
fn source_files() -> Vec<String> {
    fn walk(dir: &Path, base: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).expect("src/ is readable") {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                walk(&path, base, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(base).expect("under src/");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let src = root().join("src");
    let mut out = Vec::new();
    walk(&src, &src, &mut out);
    out.sort();
    out
}

/// Whether a place of the table (`model/` a folder, `run.rs` a file) claims `file`.
fn claims(place: &str, file: &str) -> bool {
    if place.ends_with('/') {
        file.starts_with(place)
    } else {
        file == place
    }
}

/// The layer of `file`: the most specific place of the table that claims it.
fn layer_of(layers: &[Layer], file: &str) -> Option<usize> {
    let mut best: Option<(usize, usize)> = None;
    for (i, l) in layers.iter().enumerate() {
        for p in &l.places {
            if claims(p, file) && best.is_none_or(|(len, _)| p.len() > len) {
                best = Some((p.len(), i));
            }
        }
    }
    best.map(|(_, i)| i)
}

/// Which crate a file belongs to: the binary (`main.rs` and `cli/`) or the library.
fn in_binary(file: &str) -> bool {
    file == "main.rs" || file.starts_with("cli/")
}

/// The module path of a file within its crate: `study/plan.rs` → [study, plan].
fn module_of(file: &str) -> Vec<String> {
    let stem = file.trim_end_matches(".rs");
    let mut parts: Vec<String> = stem.split('/').map(str::to_string).collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The source with comments, string and character literals blanked (newlines kept).
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !is_ident(c[i - 1]))
        {
            // A raw string r"…" or r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|k| c.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                blank(&mut out, c[j]);
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c[i] == '\'' {
            // A character literal ('x', '\n', '\''), or a lifetime ('a), left as it is.
            if next == Some('\\') {
                let mut j = i + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                out.push_str("' '");
                i = j + 1;
            } else if c.get(i + 2) == Some(&'\'') {
                out.push_str("' '");
                i += 3;
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// Expands a `use` tree (`a::{b, c::{d, e as f}}`) into its paths (`a::b`, `a::c::d`,
/// `a::c::e`).
fn expand_use(tree: &str) -> Vec<String> {
    // Words joined by one space (`e as f`), none around `::`, braces and commas.
    let mut tree = tree.split_whitespace().collect::<Vec<_>>().join(" ");
    for punct in ["::", "{", "}", ","] {
        tree = tree
            .replace(&format!(" {punct}"), punct)
            .replace(&format!("{punct} "), punct);
    }
    let Some(open) = tree.find('{') else {
        return vec![tree.split(" as ").next().unwrap_or(&tree).to_string()];
    };
    let prefix = &tree[..open];
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.is_empty())
        .flat_map(|p| expand_use(p).into_iter().map(|e| format!("{prefix}{e}")))
        .collect()
}

/// The child modules a file declares (`mod name;`).
fn children_of(code: &str) -> BTreeSet<String> {
    code.split(';')
        .filter_map(|s| {
            let words: Vec<&str> = s.split_whitespace().collect();
            let k = words.iter().rposition(|w| *w == "mod")?;
            (k + 2 == words.len()).then(|| words[k + 1].to_string())
        })
        .collect()
}

/// A path as the code writes it, with the module it is written in.
struct Written {
    path: Vec<String>,
    module: Vec<String>,
}

/// The paths a file writes: `use` trees and paths in code, each with its enclosing module
/// (inline `mod name { … }` blocks extend the file's module path).
fn written_paths(file: &str, code: &str) -> Vec<Written> {
    let base = module_of(file);
    let children = children_of(code);
    let chars: Vec<(usize, char)> = code.char_indices().collect();
    // The module at each byte: inline `mod name {` blocks, by brace depth.
    let mut stack: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut module_at = vec![0usize; code.len() + 1];
    let mut modules: Vec<Vec<String>> = vec![base.clone()];
    let mut pending_mod: Option<String> = None;
    let mut k = 0;
    while k < chars.len() {
        let (at, ch) = chars[k];
        if is_ident(ch) && (k == 0 || !is_ident(chars[k - 1].1)) {
            let mut e = k;
            while e < chars.len() && is_ident(chars[e].1) {
                e += 1;
            }
            let word = &code[at..chars.get(e).map_or(code.len(), |c| c.0)];
            if word == "mod" {
                let rest = &code[chars.get(e).map_or(code.len(), |c| c.0)..];
                let name: String = rest
                    .trim_start()
                    .chars()
                    .take_while(|c| is_ident(*c))
                    .collect();
                let after = rest.trim_start()[name.len()..].trim_start();
                if after.starts_with('{') {
                    pending_mod = Some(name);
                }
            }
            for m in module_at
                .iter_mut()
                .take(chars.get(e).map_or(code.len(), |c| c.0))
                .skip(at)
            {
                *m = modules.len() - 1;
            }
            k = e;
            continue;
        }
        if ch == '{' {
            depth += 1;
            if let Some(name) = pending_mod.take() {
                stack.push((name, depth));
                let mut m = base.clone();
                m.extend(stack.iter().map(|(n, _)| n.clone()));
                modules.push(m);
            }
        } else if ch == '}' {
            if stack.last().is_some_and(|(_, d)| *d == depth) {
                stack.pop();
                let mut m = base.clone();
                m.extend(stack.iter().map(|(n, _)| n.clone()));
                modules.push(m);
            }
            depth = depth.saturating_sub(1);
        }
        module_at[at] = modules.len() - 1;
        k += 1;
    }
    let module = |at: usize| modules[module_at[at]].clone();
    // What a path of this crate starts with (a child module's name, for paths relative to it);
    // other paths (`std::`, `serde::`) are not read.
    let heads: BTreeSet<&str> = ["crate", "super", "self", "hydrogas"]
        .into_iter()
        .chain(children.iter().map(String::as_str))
        .collect();

    let mut out = Vec::new();
    // `use` trees.
    let mut from = 0;
    while let Some(pos) = code[from..].find("use ") {
        let at = from + pos;
        from = at + 4;
        let before = code[..at].chars().next_back();
        if before.is_some_and(is_ident) {
            continue;
        }
        let Some(end) = code[at..].find(';') else {
            break;
        };
        let tree = &code[at + 4..at + end];
        for p in expand_use(tree) {
            if !heads.contains(p.split("::").next().unwrap_or_default()) {
                continue;
            }
            out.push(Written {
                path: p.split("::").map(str::to_string).collect(),
                module: module(at),
            });
        }
    }
    // Paths in code.
    let mut k = 0;
    while k < chars.len() {
        let (at, ch) = chars[k];
        let starts = is_ident(ch)
            && (k == 0
                || !(is_ident(chars[k - 1].1) || chars[k - 1].1 == ':' || chars[k - 1].1 == '$'));
        if !starts {
            k += 1;
            continue;
        }
        let mut e = k;
        let mut segments = Vec::new();
        loop {
            let s = e;
            while e < chars.len() && is_ident(chars[e].1) {
                e += 1;
            }
            let a = chars[s].0;
            let b = chars.get(e).map_or(code.len(), |c| c.0);
            segments.push(code[a..b].to_string());
            let rest = &code[b..];
            if rest.starts_with("::") && rest[2..].chars().next().is_some_and(is_ident) {
                e += 2;
            } else {
                break;
            }
        }
        if segments.len() >= 2 && heads.contains(segments[0].as_str()) {
            out.push(Written {
                path: segments,
                module: module(at),
            });
        }
        k = e.max(k + 1);
    }
    out
}

/// The files of `src/` each file imports from (itself left out), with the names used.
fn imports(files: &[String]) -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let src = root().join("src");
    let codes: BTreeMap<&String, String> = files
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(src.join(f)).expect("a source file");
            (f, code_only(&text))
        })
        .collect();
    let mut lib_modules: BTreeMap<Vec<String>, &String> = BTreeMap::new();
    let mut bin_modules: BTreeMap<Vec<String>, &String> = BTreeMap::new();
    let mut macros: BTreeMap<String, &String> = BTreeMap::new();
    for f in files {
        if in_binary(f) {
            bin_modules.insert(module_of(f), f);
        } else {
            lib_modules.insert(module_of(f), f);
        }
        let code = &codes[f];
        for (k, _) in code.match_indices("macro_rules!") {
            let name: String = code[k + 12..]
                .trim_start()
                .chars()
                .take_while(|c| is_ident(*c))
                .collect();
            macros.insert(name, f);
        }
    }
    let mut out: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for f in files {
        let code = &codes[f];
        for w in written_paths(f, code) {
            let mut segs = w.path.clone();
            let (mut full, crate_modules) = match segs[0].as_str() {
                "crate" => {
                    segs.remove(0);
                    let m = if in_binary(f) {
                        &bin_modules
                    } else {
                        &lib_modules
                    };
                    if segs.len() == 1 && !in_binary(f) {
                        if let Some(&def) = macros.get(&segs[0]) {
                            if def != f {
                                out.entry(f.clone())
                                    .or_default()
                                    .entry(def.clone())
                                    .or_default()
                                    .insert(format!("{}!", segs[0]));
                            }
                            continue;
                        }
                    }
                    (Vec::new(), m)
                }
                "hydrogas" => {
                    segs.remove(0);
                    (Vec::new(), &lib_modules)
                }
                "super" | "self" => {
                    let mut m = w.module.clone();
                    while segs.first().is_some_and(|s| s == "super" || s == "self") {
                        if segs.remove(0) == "super" {
                            m.pop();
                        }
                    }
                    (
                        m,
                        if in_binary(f) {
                            &bin_modules
                        } else {
                            &lib_modules
                        },
                    )
                }
                // A child module's path (the only other heads `written_paths` keeps).
                _ if w.module == module_of(f) => (
                    w.module.clone(),
                    if in_binary(f) {
                        &bin_modules
                    } else {
                        &lib_modules
                    },
                ),
                _ => continue,
            };
            full.extend(segs);
            let target = (0..=full.len())
                .rev()
                .find_map(|n| crate_modules.get(&full[..n]).copied());
            if let Some(t) = target {
                if t != f {
                    out.entry(f.clone())
                        .or_default()
                        .entry(t.clone())
                        .or_default()
                        .insert(full.last().cloned().unwrap_or_default());
                }
            }
        }
    }
    out
}

/// The circles of the import graph: its strongly connected components of two files or more
/// (Tarjan's algorithm).
fn circles(
    nodes: &[String],
    edges: &BTreeMap<String, BTreeMap<String, BTreeSet<String>>>,
) -> Vec<Vec<String>> {
    struct Tarjan<'a> {
        edges: &'a BTreeMap<String, BTreeMap<String, BTreeSet<String>>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a str) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            self.on.insert(v);
            if let Some(ws) = self.edges.get(v) {
                for w in ws.keys() {
                    if !self.index.contains_key(w.as_str()) {
                        self.visit(w);
                        let lw = self.low[w.as_str()];
                        let lv = self.low.get_mut(v).expect("visited");
                        *lv = (*lv).min(lw);
                    } else if self.on.contains(w.as_str()) {
                        let iw = self.index[w.as_str()];
                        let lv = self.low.get_mut(v).expect("visited");
                        *lv = (*lv).min(iw);
                    }
                }
            }
            if self.low[v] == self.index[v] {
                let mut comp = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on.remove(w);
                    comp.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if comp.len() > 1 {
                    comp.sort();
                    self.out.push(comp);
                }
            }
        }
    }
    let mut t = Tarjan {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in nodes {
        if !t.index.contains_key(v.as_str()) {
            t.visit(v);
        }
    }
    t.out
}

struct House {
    layers: Vec<Layer>,
    files: Vec<String>,
    layer: BTreeMap<String, usize>,
    edges: BTreeMap<String, BTreeMap<String, BTreeSet<String>>>,
}

fn house() -> House {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let layers = readme_layers(&readme);
    let files = source_files();
    let layer = files
        .iter()
        .filter_map(|f| layer_of(&layers, f).map(|l| (f.clone(), l)))
        .collect();
    let edges = imports(&files);
    House {
        layers,
        files,
        layer,
        edges,
    }
}

/// What breaks the house: files no layer claims, places that claim no file, imports from a
/// higher layer, circles.
fn faults(h: &House) -> Vec<String> {
    let mut out = Vec::new();
    for f in &h.files {
        if !h.layer.contains_key(f) {
            out.push(format!(
                "src/{f} is on no layer of the README's Architecture table; add it to the row it belongs to"
            ));
        }
    }
    for l in &h.layers {
        for p in &l.places {
            if !h.files.iter().any(|f| claims(p, f)) {
                out.push(format!(
                    "the README's layer `{}` names src/{p}, which holds no source file",
                    l.name
                ));
            }
        }
    }
    for (f, targets) in &h.edges {
        let Some(&lf) = h.layer.get(f) else { continue };
        for (t, names) in targets {
            let Some(&lt) = h.layer.get(t) else { continue };
            if lt > lf {
                out.push(format!(
                    "src/{f} ({}) imports from src/{t} ({}, a higher layer): {}",
                    h.layers[lf].name,
                    h.layers[lt].name,
                    names.iter().cloned().collect::<Vec<_>>().join(", ")
                ));
            }
        }
    }
    for c in circles(&h.files, &h.edges) {
        let arrows: Vec<String> = c
            .iter()
            .flat_map(|f| {
                h.edges
                    .get(f)
                    .into_iter()
                    .flat_map(|t| t.keys())
                    .filter(|t| c.contains(t))
                    .map(move |t| format!("{f} → {t}"))
            })
            .collect();
        out.push(format!(
            "a circle of {} files imports each other: {}",
            c.len(),
            arrows.join(", ")
        ));
    }
    out
}

#[test]
fn every_file_imports_only_from_its_layer_or_below_and_no_files_import_in_a_circle() {
    let h = house();
    let arrows: usize = h.edges.values().map(|t| t.len()).sum();
    println!(
        "{} layers, {} files, {} arrows between files",
        h.layers.len(),
        h.files.len(),
        arrows
    );
    for (i, l) in h.layers.iter().enumerate() {
        let files: Vec<&String> = h
            .files
            .iter()
            .filter(|f| h.layer.get(*f) == Some(&i))
            .collect();
        let from: usize = files
            .iter()
            .filter_map(|f| h.edges.get(*f))
            .map(|t| t.len())
            .sum();
        println!(
            "{i:2} {:<14} {:3} files, {:3} arrows out",
            l.name,
            files.len(),
            from
        );
    }
    let faults = faults(&h);
    assert!(
        faults.is_empty(),
        "{} faults:\n{}",
        faults.len(),
        faults.join("\n")
    );
}

/// The reader of the source sees what the compiler sees: each form of import once, and
/// nothing in comments or strings.
#[test]
fn imports_are_read_from_use_trees_and_paths_and_not_from_comments_or_strings() {
    let code = code_only(
        "use crate::a::{b, c::{d, e as f}};\nuse crate::dataset::sha;\n// use crate::x::y;\nlet s = \"crate::z::w\";\nlet c = '\"'; let l: &'static str = r#\"crate::q::r\"#;\nfn g() { super::h::i(); }\nmod tests { use super::*; }\n",
    );
    let written = written_paths("m/n.rs", &code);
    let paths: Vec<(String, String)> = written
        .iter()
        .map(|w| (w.path.join("::"), w.module.join("::")))
        .collect();
    for (p, m) in [
        ("crate::a::b", "m::n"),
        ("crate::a::c::d", "m::n"),
        ("crate::a::c::e", "m::n"),
        ("crate::dataset::sha", "m::n"),
        ("super::h::i", "m::n"),
        ("super::*", "m::n::tests"),
    ] {
        assert!(
            paths.contains(&(p.to_string(), m.to_string())),
            "{p} in {m} not read: {paths:?}"
        );
    }
    assert!(
        !paths
            .iter()
            .any(|(p, _)| p.contains("x::y") || p.contains("z::w") || p.contains("q::r")),
        "read from a comment or string: {paths:?}"
    );
}

/// A file put on a layer below one it imports from, and a circle, are faults that name both
/// files.
#[test]
fn an_import_from_a_higher_layer_and_a_circle_are_caught() {
    let layers = vec![
        Layer {
            name: "low".into(),
            places: vec!["low.rs".into()],
        },
        Layer {
            name: "high".into(),
            places: vec!["high/".into()],
        },
    ];
    let files: Vec<String> = ["low.rs", "high/a.rs", "high/b.rs"]
        .map(String::from)
        .to_vec();
    let mut edges: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (f, t) in [
        ("low.rs", "high/a.rs"),
        ("high/a.rs", "high/b.rs"),
        ("high/b.rs", "high/a.rs"),
    ] {
        edges
            .entry(f.into())
            .or_default()
            .entry(t.into())
            .or_default()
            .insert("Item".into());
    }
    let layer = files
        .iter()
        .map(|f| (f.clone(), layer_of(&layers, f).expect("claimed")))
        .collect();
    let h = House {
        layers,
        files,
        layer,
        edges,
    };
    let found = faults(&h);
    assert!(
        found
            .iter()
            .any(|f| f.contains("src/low.rs (low) imports from src/high/a.rs (high")),
        "{found:?}"
    );
    assert!(
        found
            .iter()
            .any(|f| f.contains("circle of 2 files") && f.contains("high/a.rs → high/b.rs")),
        "{found:?}"
    );
}
