//! build(): app layouts, the content-hash cache (same sources, same executable; any change, a
//! rebuild), compiler errors passed through, and clear errors for missing sources or compiler.

mod common;

use std::fs;
use std::path::PathBuf;

use test_support::TempDir;

/// A scratch app directory in the temp dir, fresh for each call, removed when the test ends
/// however it ends.
fn scratch(name: &str) -> (TempDir, PathBuf) {
    let dir = test_support::temp_dir(&format!("idf-host-test-{name}-"));
    let path = dir.path().to_path_buf();
    (dir, path)
}

const HELLO: &str = "#include <stdio.h>\n#include \"greeting.h\"\nvoid app_main(void) { printf(\"%s\\n\", GREETING); }\n";

#[test]
fn builds_are_cached_by_content_and_errors_are_clear() {
    // PlatformIO layout: src/ + include/, a define from platformio.ini.
    let (_app_dir, app) = scratch("pio");
    fs::create_dir_all(app.join("src")).unwrap();
    fs::create_dir_all(app.join("include")).unwrap();
    fs::write(app.join("src/main.c"), HELLO).unwrap();
    fs::write(
        app.join("include/greeting.h"),
        "#define GREETING \"hello \" WHO\n",
    )
    .unwrap();
    fs::write(
        app.join("platformio.ini"),
        "[env:esp32]\nbuild_flags = -DWHO=\\\"lab\\\"\n",
    )
    .unwrap();
    let first = idf_host::build(&app).unwrap_or_else(|e| panic!("{e}"));
    let out = std::process::Command::new(&first).output().unwrap();
    assert_eq!(
        common::app_output(&String::from_utf8_lossy(&out.stdout)),
        "hello lab\n"
    );
    let modified = fs::metadata(&first).unwrap().modified().unwrap();
    let again = idf_host::build(&app).unwrap();
    assert_eq!(again, first, "same sources, same cache entry");
    assert_eq!(
        fs::metadata(&again).unwrap().modified().unwrap(),
        modified,
        "not rebuilt"
    );

    // A header change alone rebuilds.
    fs::write(
        app.join("include/greeting.h"),
        "#define GREETING \"bye \" WHO\n",
    )
    .unwrap();
    let changed = idf_host::build(&app).unwrap();
    assert_ne!(changed, first);
    let out = std::process::Command::new(&changed).output().unwrap();
    assert_eq!(
        common::app_output(&String::from_utf8_lossy(&out.stdout)),
        "bye lab\n"
    );

    // ESP-IDF layout: main/ with a Kconfig value from sdkconfig, a component with its header.
    let (_idf_dir, idf) = scratch("idf");
    fs::create_dir_all(idf.join("main")).unwrap();
    fs::create_dir_all(idf.join("components/agent/include")).unwrap();
    fs::write(
        idf.join("components/agent/include/agent.h"),
        "int agent_id(void);\n",
    )
    .unwrap();
    fs::write(
        idf.join("components/agent/agent.c"),
        "#include \"agent.h\"\nint agent_id(void) { return CONFIG_AGENT_ID; }\n",
    )
    .unwrap();
    fs::write(
        idf.join("main/app.c"),
        "#include <stdio.h>\n#include \"agent.h\"\nvoid app_main(void) { printf(\"%d\\n\", agent_id()); }\n",
    )
    .unwrap();
    fs::write(idf.join("sdkconfig"), "CONFIG_AGENT_ID=125\n").unwrap();
    let exe = idf_host::build(&idf).unwrap_or_else(|e| panic!("{e}"));
    let out = std::process::Command::new(&exe).output().unwrap();
    assert_eq!(
        common::app_output(&String::from_utf8_lossy(&out.stdout)),
        "125\n"
    );

    // A compile error comes back with the compiler's own message.
    fs::write(
        idf.join("main/app.c"),
        "void app_main(void) { undeclared_thing = 1; }\n",
    )
    .unwrap();
    let err = idf_host::build(&idf).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, idf_host::IdfError::Compile { .. }), "{text}");
    assert!(
        text.contains("app.c:1:") && text.contains("undeclared_thing") && text.contains("error"),
        "{text}"
    );

    // No sources.
    let (_empty_dir, empty) = scratch("empty");
    let err = idf_host::build(&empty).unwrap_err();
    assert!(matches!(err, idf_host::IdfError::NoSources { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("expected .c files under src/ (PlatformIO) or main/ (ESP-IDF)"),
        "{err}"
    );

    // No compiler (CC is read per build; this is the only test in this binary that sets it).
    std::env::set_var("CC", "/nonexistent/cc");
    let err = idf_host::build(&idf).unwrap_err();
    std::env::remove_var("CC");
    assert!(
        matches!(err, idf_host::IdfError::NoCompiler { .. }),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("no C compiler: `/nonexistent/cc` could not be run"),
        "{err}"
    );
}
