//! The layers of hil-runner, as a test: every module under `src/` sits in a layer — `error` <
//! `model` < `io` | `out` < `drive` < `cli` — and imports only its own layer and those below;
//! `io` and `out` never import each other; nothing inside a layer goes through the crate
//! root's re-exports (the facade `lib.rs` keeps for the library's users). The model keeps its
//! promise: no files, sockets, processes, threads or OS time.
//!
//! The checker reads the source as text: comments and string literals are blanked, then every
//! `crate::…` path (in `use` trees too) and every `super::…` that leaves its layer is checked.
//! A fixture tree with planted violations shows that it catches each kind.

use std::path::{Path, PathBuf};

/// The layers, bottom first; `io` and `out` share a rank and must not meet.
const LAYERS: &[(&str, u8)] = &[
    ("error", 0),
    ("model", 1),
    ("io", 2),
    ("out", 2),
    ("drive", 3),
    ("cli", 4),
];

/// What the model must not touch: the OS's files, network, processes, threads and clock.
const IMPURE: &[&str] = &[
    "std::fs",
    "std::net",
    "std::process",
    "std::thread",
    "std::os",
    "Instant::now",
    "SystemTime",
    "tokio",
    "libc::",
    "nix::",
    "serialport",
];

#[derive(Debug, PartialEq)]
struct Violation {
    /// Relative to `src/`.
    file: String,
    line: usize,
    what: String,
}

fn rank(layer: &str) -> Option<u8> {
    LAYERS.iter().find(|(l, _)| *l == layer).map(|(_, r)| *r)
}

/// The source with comments and the contents of string and char literals replaced by spaces
/// (newlines kept, so lines stay where they were).
fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |c: char| if c == '\n' { '\n' } else { ' ' };
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(b[i]));
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // raw string r"…" or r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            out.push_str(&" ".repeat(j + 1 - i));
            i = j + 1;
            while i < b.len() {
                if b[i] == '"' && (0..hashes).all(|k| b.get(i + 1 + k) == Some(&'#')) {
                    out.push_str(&" ".repeat(1 + hashes));
                    i += 1 + hashes;
                    break;
                }
                out.push(blank(b[i]));
                i += 1;
            }
        } else if c == '"' {
            out.push(' ');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' && i + 1 < b.len() {
                    out.push(' ');
                    i += 1;
                }
                out.push(blank(b[i]));
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else if c == '\'' && is_char_literal(&b, i) {
            // 'x' ends two on; '\n', '\\', '\'', '\u{1b}' at the first quote after the escape
            let end = if next == Some('\\') {
                (i + 3..b.len())
                    .find(|&j| b[j] == '\'')
                    .unwrap_or(b.len() - 1)
            } else {
                i + 2
            };
            for _ in i..=end {
                out.push(' ');
            }
            i = end + 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// `'x'`, `'\n'`, `'\u{1b}'` — not a lifetime `'a`.
fn is_char_literal(b: &[char], i: usize) -> bool {
    matches!(
        (b.get(i + 1), b.get(i + 2)),
        (Some('\\'), _) | (Some(_), Some('\''))
    )
}

/// The module path of a file under `src/`: `model/scenario/mod.rs` → `[model, scenario]`.
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" && stem != "main" {
        parts.push(stem.to_string());
    }
    parts
}

/// Every path the code names from the crate, with its line: the first segment after
/// `crate::` (a layer, or a name of the crate root's facade) — for each leaf of a
/// `crate::{a::b, c}` tree too — and, for `super::` paths that climb to the crate root, the
/// segment after them (a `super::` that stays below the root stays in its layer).
fn crate_roots(code: &str, module: &[String]) -> Vec<(usize, String)> {
    let line_at = |offset: usize| code[..offset].matches('\n').count() + 1;
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut found = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        if code[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue; // `my_crate::`
        }
        let after = &code[at + "crate::".len()..];
        match after.strip_prefix('{') {
            Some(tree) => {
                let end = tree.find(';').unwrap_or(tree.len());
                for item in top_level_items(&tree[..end]) {
                    found.push((line_at(at), item));
                }
            }
            None => found.push((line_at(at), ident(after))),
        }
    }
    let mut from = 0;
    while let Some(i) = code[from..].find("super::") {
        let at = from + i;
        let mut up = 0;
        let mut tail = &code[at..];
        while let Some(t) = tail.strip_prefix("super::") {
            up += 1;
            tail = t;
        }
        // `super` is the parent of the file's module; past the layer it is the crate root
        let name = ident(tail);
        if up >= module.len() && !name.is_empty() {
            found.push((line_at(at), name));
        }
        from = at + up * "super::".len();
    }
    found
}

/// The first segments of the items of a `use` tree's braces: `a::b, c::{d, e}, f` → a, c, f.
fn top_level_items(tree: &str) -> Vec<String> {
    let mut items = Vec::new();
    let mut depth = 0;
    let mut current = String::new();
    for c in tree.chars() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        if depth == 0 {
            current.push(c);
        }
    }
    items.push(current);
    items
        .into_iter()
        .map(|i| {
            i.trim()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|i| !i.is_empty() && i != "self")
        .collect()
}

/// Checks the tree under `src`; gives every violation, sorted by file and line.
fn check(src: &Path) -> Vec<Violation> {
    let mut files = Vec::new();
    collect_rs(src, &mut files);
    let mut violations = Vec::new();
    for path in files {
        let rel = path.strip_prefix(src).unwrap().to_path_buf();
        let rel_s = rel.display().to_string();
        let module = module_of(&rel);
        let Some(layer) = module.first().cloned() else {
            continue; // lib.rs, main.rs: the crate root, above every layer
        };
        let Some(own) = rank(&layer) else {
            violations.push(Violation {
                file: rel_s,
                line: 1,
                what: format!(
                    "`{layer}` is in no layer (expected one of error, model, io, out, drive, cli)"
                ),
            });
            continue;
        };
        let text = std::fs::read_to_string(&path).unwrap();
        let code = code_only(&text);
        for (line, target) in crate_roots(&code, &module) {
            let what = match rank(&target) {
                None => Some(format!(
                    "`{layer}` imports `crate::{target}` through the crate root's re-exports; name the layer (crate::<layer>::…)"
                )),
                Some(r) if r > own => Some(format!("`{layer}` imports `{target}`, a layer above it")),
                Some(r) if r == own && target != layer => {
                    Some(format!("`{layer}` imports `{target}`, the layer beside it"))
                }
                _ => None,
            };
            if let Some(what) = what {
                violations.push(Violation {
                    file: rel_s.clone(),
                    line,
                    what,
                });
            }
        }
        if layer == "model" {
            for (n, l) in code.lines().enumerate() {
                for word in IMPURE {
                    if l.contains(word) {
                        violations.push(Violation {
                            file: rel_s.clone(),
                            line: n + 1,
                            what: format!("the model uses `{word}` (no files, sockets, processes, threads or OS time there)"),
                        });
                    }
                }
            }
        }
    }
    violations.sort_by(|a, b| (&a.file, a.line).cmp(&(&b.file, b.line)));
    violations
}

fn collect_rs(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect_rs(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

fn shown(v: &[Violation]) -> String {
    v.iter()
        .map(|v| format!("src/{}:{}: {}", v.file, v.line, v.what))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_import_points_down() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let v = check(&src);
    assert!(v.is_empty(), "imports against the layers:\n{}", shown(&v));
}

#[test]
fn every_layer_is_a_folder_with_files_in_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for (layer, _) in LAYERS {
        let dir = src.join(layer);
        assert!(
            dir.join("mod.rs").is_file(),
            "src/{layer}/mod.rs: each layer is a folder"
        );
    }
    let mut top: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".rs"))
        .collect();
    top.sort();
    assert_eq!(
        top,
        ["lib.rs", "main.rs"],
        "only the crate roots sit beside the layers"
    );
}

#[test]
fn planted_violations_are_each_caught_with_their_place() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/layers/src");
    let v = check(&src);
    let got: Vec<(String, usize)> = v.iter().map(|v| (v.file.clone(), v.line)).collect();
    let expected = [
        ("io/adapter.rs", 5),   // io → out, beside it
        ("model/mod.rs", 6),    // model → crate::scenario, the facade
        ("model/world.rs", 5),  // model → drive, above it (in a use tree)
        ("model/world.rs", 8),  // the model opens a file
        ("model/world.rs", 11), // model → io in a path, not a use
        ("model/world.rs", 14), // super::super:: out of model into the facade
        ("stray.rs", 1),        // a module in no layer
    ];
    let expected: Vec<(String, usize)> =
        expected.iter().map(|(f, l)| (f.to_string(), *l)).collect();
    assert_eq!(got, expected, "{}", shown(&v));
    // what is allowed is not reported: comments, strings, own layer, below
    assert!(!v.iter().any(|v| v.file == "drive/run.rs"), "{}", shown(&v));
}

#[test]
fn comments_and_strings_hide_no_imports_and_make_none() {
    let code = code_only("let a = \"crate::drive\"; // crate::cli\nuse crate::model::x; /* crate::io */ let c = '\"'; let r = r#\"crate::out\"#;");
    assert!(
        !code.contains("drive")
            && !code.contains("cli")
            && !code.contains("io::")
            && !code.contains("out"),
        "{code}"
    );
    assert!(code.contains("use crate::model::x;"), "{code}");
    assert_eq!(code.lines().count(), 2);
}
