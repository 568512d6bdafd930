//! docs/promises.md, the promise index: every README of the workspace has its section, every
//! row's words are in its README (whitespace aside), and every row names a test that exists (a
//! function of that name in that file: a Rust `fn`, or a pytest `def` in a `.py` file). A new promise without its test, or a promise reworded
//! in its README and not here, fails here. A row whose test cell starts `hardware only:` is a
//! promise only the lab's hardware can check, `outside repository:` one about code that is not
//! in this repository (measured by hand): it names why instead of a test.

use std::path::Path;

/// Runs of whitespace as one space: a README wraps its sentences anywhere.
fn normalised(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The READMEs of the workspace: the root's, each member crate's and `docs/*.md` (the index
/// itself aside).
fn readmes(root: &Path) -> Vec<String> {
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let members = manifest
        .split("members = [")
        .nth(1)
        .and_then(|rest| rest.split(']').next())
        .expect("the workspace's members");
    let mut found = vec!["README.md".to_string()];
    for member in members.split(',').map(|m| m.trim().trim_matches('"')) {
        let readme = format!("{member}/README.md");
        if !member.is_empty() && root.join(&readme).is_file() {
            found.push(readme);
        }
    }
    for entry in std::fs::read_dir(root.join("docs")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") && name != "promises.md" {
            found.push(format!("docs/{name}"));
        }
    }
    found
}

/// How a test function is declared in `file`: Rust's `fn`, or Python's `def` for the pytest
/// suite of python/pytest-embedded-hil (which tests/tests/pytest_embedded.rs runs under CI).
fn test_keyword(file: &str) -> &'static str {
    if file.ends_with(".py") {
        "def"
    } else {
        "fn"
    }
}

#[test]
fn every_promise_names_a_test_that_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let index = std::fs::read_to_string(root.join("docs/promises.md")).unwrap();
    let mut promises = 0;
    let mut problems = Vec::new();
    let mut sections = Vec::new();
    let mut readme: Option<(String, String)> = None;
    for (n, line) in index.lines().enumerate() {
        let place = format!("docs/promises.md:{}", n + 1);
        if let Some(file) = line.strip_prefix("## ") {
            let file = file.trim().to_string();
            match std::fs::read_to_string(root.join(&file)) {
                Ok(text) => readme = Some((file.clone(), normalised(&text))),
                Err(e) => problems.push(format!("{place}: {file}: {e}")),
            }
            sections.push(file);
            continue;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if line.starts_with('|') && cells.len() != 5 {
            // a row that does not count would pass unseen (a `|` inside a cell splits it)
            problems.push(format!(
                "{place}: a row of {} cells, not 3 (a `|` inside a cell?)",
                cells.len().saturating_sub(2)
            ));
            continue;
        }
        // a table row: | promise | the README's words | test |, not the header or its rule
        if cells.len() != 5 || cells[1] == "promise" || cells[1].starts_with("---") {
            continue;
        }
        promises += 1;
        match &readme {
            Some((file, text)) if !text.contains(&normalised(cells[2])) => {
                problems.push(format!("{place}: {file} does not say {:?}", cells[2]))
            }
            Some(_) => {}
            None => problems.push(format!("{place}: a row before any `## FILE` section")),
        }
        let untestable = ["hardware only:", "outside repository:"]
            .into_iter()
            .find_map(|mark| Some((mark, cells[3].strip_prefix(mark)?)));
        if let Some((mark, why)) = untestable {
            if why.trim().is_empty() {
                problems.push(format!("{place}: `{mark}` says not why"));
            }
            continue;
        }
        let Some((file, function)) = cells[3]
            .strip_prefix('`')
            .and_then(|t| t.strip_suffix('`'))
            .and_then(|t| t.split_once("::"))
        else {
            problems.push(format!(
                "{place}: `{}` names no test (FILE::FUNCTION)",
                cells[1]
            ));
            continue;
        };
        match std::fs::read_to_string(root.join(file)) {
            Ok(text) if text.contains(&format!("{} {function}(", test_keyword(file))) => {}
            Ok(_) => problems.push(format!("{place}: {file} has no fn {function}")),
            Err(e) => problems.push(format!("{place}: {file}: {e}")),
        }
    }
    for file in readmes(root) {
        if !sections.contains(&file) {
            problems.push(format!("{file} has no section in docs/promises.md"));
        }
    }
    // the survey of 24 Dec 2026 found 413 (docs/promises.md says how): fewer is rows lost
    assert!(promises >= 400, "only {promises} promises found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
