//! ESP-IDF project structure: main/CMakeLists.txt's and components' idf_component_register
//! calls decide what is compiled (a stray .c that would not compile stays out), components bring
//! their include dirs and Kconfig, and what the reader does not understand is an error naming
//! file:line.

mod common;

use std::fs;

use idf_host::{build, IdfError};

#[test]
fn only_listed_sources_are_compiled_and_components_bring_their_kconfig() {
    let exe = common::build("component");
    let out = std::process::Command::new(&exe).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    // 358 ticks per rev on both wheels at 32 mm diameter: one revolution, 100.5 mm
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "wheel_base_mm=96\ndistance_mm=100.5\nsmoothed=12.50\n"
    );
    let with = idf_host::build_with(
        &common::app_dir("component"),
        &idf_host::BuildOptions {
            config: vec![("CONFIG_ODOMETRY_WHEEL_BASE_MM".into(), "85".into())],
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let out = std::process::Command::new(&with).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("wheel_base_mm=85\n"));
}

#[test]
fn what_the_reader_does_not_understand_is_named() {
    let app = std::env::temp_dir().join(format!("idf-host-project-{}", std::process::id()));
    let _ = fs::remove_dir_all(&app);
    fs::create_dir_all(app.join("main")).unwrap();
    fs::write(app.join("main/app.c"), "void app_main(void) {}\n").unwrap();
    let cases = [
        (
            "# glob like PlatformIO's template\nFILE(GLOB_RECURSE app_sources ${CMAKE_SOURCE_DIR}/src/*.*)\nidf_component_register(SRCS ${app_sources})\n",
            "main/CMakeLists.txt:2: `FILE(…)` is not supported",
        ),
        (
            "idf_component_register(SRCS \"app.c\"\n    INCLUDE_DIRS ${extra})\n",
            "main/CMakeLists.txt:2: the CMake variable ${extra} is not supported",
        ),
        (
            "idf_component_register(SRCS \"app.c\" \"missing.c\")\n",
            "main/CMakeLists.txt:1: SRCS `missing.c`: no such file",
        ),
        (
            "idf_component_register(SRCS \"app.c\" EMBED_TXTFILES cert.pem)\n",
            "main/CMakeLists.txt:1: EMBED_TXTFILES is not supported",
        ),
    ];
    for (text, expected) in cases {
        fs::write(app.join("main/CMakeLists.txt"), text).unwrap();
        let err = build(&app).unwrap_err();
        assert!(matches!(err, IdfError::Project { .. }), "{err}");
        assert!(err.to_string().starts_with(expected), "{err}");
    }
    let _ = fs::remove_dir_all(app);
}
