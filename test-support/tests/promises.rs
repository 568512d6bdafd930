//! docs/promises.md, the promise index: every row names a test, and the test exists (a
//! function of that name in that file). A new promise without its test fails here.

use std::path::Path;

#[test]
fn every_promise_names_a_test_that_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let index = std::fs::read_to_string(root.join("docs/promises.md")).unwrap();
    let mut promises = 0;
    let mut problems = Vec::new();
    for (n, line) in index.lines().enumerate() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // a table row: | promise | stated in | test |, not the header or its rule
        if cells.len() != 5 || cells[1] == "promise" || cells[1].starts_with("---") {
            continue;
        }
        promises += 1;
        let place = format!("docs/promises.md:{}", n + 1);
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
            Ok(text) if text.contains(&format!("fn {function}(")) => {}
            Ok(_) => problems.push(format!("{place}: {file} has no fn {function}")),
            Err(e) => problems.push(format!("{place}: {file}: {e}")),
        }
    }
    assert!(promises >= 30, "only {promises} promises found");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
