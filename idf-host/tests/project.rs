//! ESP-IDF project structure, built by the real CMake: main/CMakeLists.txt's and components'
//! idf_component_register calls decide what is compiled (a stray .c that would not compile stays
//! out), components bring their include dirs and Kconfig, CMake logic (set, if, foreach,
//! functions, build properties, ${COMPONENT_LIB}, EMBED_FILES, project_include.cmake,
//! EXTRA_COMPONENT_DIRS) works as on ESP-IDF, idf_component.yml dependencies resolve locally,
//! PlatformIO projects build, and CMake's, the requirement check's and the manifest's errors name
//! the file.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use idf_host::{build, build_with, BuildOptions, IdfError};
use test_support::TempDir;

/// The app's output without the runtime's main_task lines (checked by `common::app_output`).
fn run(exe: &Path) -> String {
    let out = std::process::Command::new(exe).output().unwrap();
    assert!(out.status.success(), "{out:?}");
    common::app_output(&String::from_utf8(out.stdout).unwrap())
}

/// A scratch app with main/app.c in the temp dir, fresh for each call, removed when the test
/// ends however it ends.
fn scratch(tag: &str) -> (TempDir, PathBuf) {
    let dir = test_support::temp_dir(&format!("idf-host-project-{tag}-"));
    let app = dir.path().to_path_buf();
    fs::create_dir_all(app.join("main")).unwrap();
    fs::write(app.join("main/app.c"), "void app_main(void) {}\n").unwrap();
    (dir, app)
}

#[test]
fn only_listed_sources_are_compiled_and_components_bring_their_kconfig() {
    let exe = common::build("component");
    // 358 ticks per rev on both wheels at 32 mm diameter: one revolution, 100.5 mm
    assert_eq!(
        run(&exe),
        "wheel_base_mm=96\ndistance_mm=100.5\nsmoothed=12.50\n"
    );
    let with = build_with(
        &common::app_dir("component"),
        &BuildOptions {
            config: vec![("CONFIG_ODOMETRY_WHEEL_BASE_MM".into(), "85".into())],
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(run(&with).starts_with("wheel_base_mm=85\n"));
}

#[test]
fn cmake_logic_build_properties_component_lib_and_embedded_files_work() {
    let exe = common::build("cmake_project");
    assert_eq!(
        run(&exe),
        "target: esp32\n\
         parts: alpha beta\n\
         sources: 4, component: main, idf: v5.2-hil\n\
         build property: 7\n\
         blob: 5 bytes, first 0x01, last 0xfe\n\
         hello: 23 bytes + NUL, length 23: hello from a text file\n\
         gauge: 130\n"
    );
    // a CONFIG_ value seen by the component's CMakeLists.txt (if(CONFIG_GAUGE_SCALE GREATER 5))
    let big = build_with(
        &common::app_dir("cmake_project"),
        &BuildOptions {
            config: vec![("CONFIG_GAUGE_SCALE".into(), "6".into())],
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(run(&big).ends_with("gauge: 161\n"), "{}", run(&big));
}

#[test]
fn manifest_dependencies_env_caps_and_rules_resolve_locally() {
    let app = common::app_dir("manifest");
    let exe = common::build("manifest");
    assert_eq!(
        run(&exe),
        "gpio range: 0..39 (out 33)\nled gpio: 25\nblinker: 500\nexample_connect: wifi\n"
    );
    // env_caps' range applies: 34 is past ENV_GPIO_OUT_RANGE_MAX
    let err = build_with(
        &app,
        &BuildOptions {
            config: vec![("CONFIG_APP_LED_GPIO".into(), "34".into())],
        },
    )
    .unwrap_err();
    assert!(matches!(err, IdfError::Config { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("CONFIG_APP_LED_GPIO=34 not applied"),
        "{err}"
    );
}

#[test]
fn a_platformio_project_builds_its_src_lib_and_include() {
    let exe = common::build("platformio");
    // a ring of 4 after pushing 1..6 holds 5 6 3 4
    assert_eq!(run(&exe), "agent 3 of robotat: ring sum 18\n");
}

#[test]
fn a_platformio_glob_main_component_builds() {
    // PlatformIO's espidf template: src/CMakeLists.txt globbing the sources
    let dir = test_support::temp_dir("idf-host-project-glob-");
    let app = dir.path().to_path_buf();
    fs::create_dir_all(app.join("src")).unwrap();
    fs::write(
        app.join("CMakeLists.txt"),
        "cmake_minimum_required(VERSION 3.16.0)\ninclude($ENV{IDF_PATH}/tools/cmake/project.cmake)\nproject(glob)\n",
    )
    .unwrap();
    fs::write(
        app.join("src/CMakeLists.txt"),
        "FILE(GLOB_RECURSE app_sources ${CMAKE_SOURCE_DIR}/src/*.*)\nidf_component_register(SRCS ${app_sources})\n",
    )
    .unwrap();
    fs::write(
        app.join("src/main.c"),
        "#include <stdio.h>\nint twice(int);\nvoid app_main(void) { printf(\"%d\\n\", twice(21)); }\n",
    )
    .unwrap();
    fs::write(
        app.join("src/twice.c"),
        "int twice(int x) { return 2 * x; }\n",
    )
    .unwrap();
    let exe = build(&app).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&exe), "42\n");
}

#[test]
fn cmake_errors_unknown_requirements_and_registry_dependencies_are_named() {
    let (_dir, app) = scratch("errors");
    // CMake's own message, with file:line
    fs::write(
        app.join("main/CMakeLists.txt"),
        "set(srcs \"app.c\")\nif(srcs\nidf_component_register(SRCS ${srcs})\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    assert!(matches!(err, IdfError::Cmake { .. }), "{err}");
    let text = err.to_string();
    assert!(
        text.contains("main/CMakeLists.txt:2") && text.contains("Parse error"),
        "{text}"
    );

    // a requirement that is neither the app's nor ESP-IDF's
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\"\n                       PRIV_REQUIRES esp_timer nonesuch)\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, IdfError::Cmake { .. }), "{text}");
    assert!(
        text.contains("main/CMakeLists.txt: component `main` requires `nonesuch`, which is neither a component of this app (main) nor one of ESP-IDF's")
            && text.contains("main/CMakeLists.txt:1 (idf_component_register)"),
        "{text}"
    );

    // a component for other chips
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\" REQUIRED_IDF_TARGETS esp32c3 esp32s3)\n",
    )
    .unwrap();
    let text = build(&app).unwrap_err().to_string();
    assert!(
        text.contains("main/CMakeLists.txt: component `main` supports only esp32c3, esp32s3; the host build is esp32"),
        "{text}"
    );

    // a source file that is not there: CMake says so
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\" \"missing.c\")\n",
    )
    .unwrap();
    let text = build(&app).unwrap_err().to_string();
    assert!(text.contains("missing.c"), "{text}");

    // a registry dependency the host tree has no copy of cannot be fetched: the error says how
    // to use a local copy (led_strip's host copy: tests/led_strip.rs)
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\" PRIV_REQUIRES led_strip)\n",
    )
    .unwrap();
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  espressif/esp_hosted: \"~2\"\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    assert!(matches!(err, IdfError::Manifest { .. }), "{err}");
    assert!(
        err.to_string().starts_with(
            "main/idf_component.yml: dependency `espressif/esp_hosted` comes from the ESP Component Registry, which the host build cannot fetch"
        ) && err.to_string().contains("override_path"),
        "{err}"
    );
    // ... and led_strip with override_path to a local copy builds the local copy
    fs::create_dir_all(app.join("components/led_strip")).unwrap();
    fs::write(
        app.join("components/led_strip/CMakeLists.txt"),
        "idf_component_register(SRCS \"led_strip.c\")\n",
    )
    .unwrap();
    fs::write(
        app.join("components/led_strip/led_strip.c"),
        "int led_strip_count(void) { return 8; }\n",
    )
    .unwrap();
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  espressif/led_strip:\n    version: \"^2.4.1\"\n    override_path: \"../components/led_strip\"\n",
    )
    .unwrap();
    build(&app).unwrap_or_else(|e| panic!("{e}"));

    // an idf: constraint no version the host layer follows meets
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  idf: \">=7.0\"\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    assert_eq!(
        err.to_string(),
        "main/idf_component.yml: `idf: >=7.0`: no ESP-IDF version the host layer follows satisfies it (5.0, 5.1, 5.2, 5.3, 5.4, 5.5, 6.0, 6.1)"
    );
    // main's constraint picks the version; a component's is checked against it
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  idf: \">=6.0\"\n",
    )
    .unwrap();
    fs::write(
        app.join("components/led_strip/idf_component.yml"),
        "dependencies:\n  idf: \"<6\"\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    assert_eq!(
        err.to_string(),
        "components/led_strip/idf_component.yml: `idf: <6`: the build follows ESP-IDF 6.0 (CONFIG_HIL_IDF_VERSION)"
    );
}

#[test]
fn a_component_outside_the_app_is_part_of_the_cache() {
    let dir = test_support::temp_dir("idf-host-project-outside-");
    let root = dir.path().to_path_buf();
    let app = root.join("app");
    fs::create_dir_all(app.join("main")).unwrap();
    fs::create_dir_all(root.join("shared/value")).unwrap();
    fs::write(
        app.join("CMakeLists.txt"),
        "cmake_minimum_required(VERSION 3.16)\nset(EXTRA_COMPONENT_DIRS ../shared)\ninclude($ENV{IDF_PATH}/tools/cmake/project.cmake)\nproject(outside)\n",
    )
    .unwrap();
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\" PRIV_REQUIRES value)\n",
    )
    .unwrap();
    fs::write(
        app.join("main/app.c"),
        "#include <stdio.h>\nint value(void);\nvoid app_main(void) { printf(\"%d\\n\", value()); }\n",
    )
    .unwrap();
    fs::write(
        root.join("shared/value/CMakeLists.txt"),
        "idf_component_register(SRCS \"value.c\")\n",
    )
    .unwrap();
    fs::write(
        root.join("shared/value/value.c"),
        "int value(void) { return 1; }\n",
    )
    .unwrap();
    let first = build(&app).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&first), "1\n");
    let built = fs::metadata(&first).unwrap().modified().unwrap();
    let again = build(&app).unwrap();
    assert_eq!(again, first);
    assert_eq!(
        fs::metadata(&again).unwrap().modified().unwrap(),
        built,
        "unchanged: not rebuilt"
    );
    // the app's tree is unchanged, the component outside it is not: rebuilt
    fs::write(
        root.join("shared/value/value.c"),
        "int value(void) { return 2; }\n",
    )
    .unwrap();
    let changed = build(&app).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&changed), "2\n");
}

#[test]
fn whole_archive_links_every_object_and_an_unreferenced_one_stays_out() {
    let (_dir, app) = scratch("whole");
    fs::write(
        app.join("main/app.c"),
        "#include <stdio.h>\nvoid app_main(void) { printf(\"main\\n\"); }\n",
    )
    .unwrap();
    fs::write(
        app.join("main/CMakeLists.txt"),
        "idf_component_register(SRCS \"app.c\")\n",
    )
    .unwrap();
    for (name, whole) in [("hook", " WHOLE_ARCHIVE"), ("unused", "")] {
        let dir = app.join("components").join(name);
        fs::create_dir_all(&dir).unwrap();
        fs::write(
            dir.join("CMakeLists.txt"),
            format!("idf_component_register(SRCS \"{name}.c\"{whole})\n"),
        )
        .unwrap();
        // nothing calls into either: only a constructor says whether the object was linked
        fs::write(
            dir.join(format!("{name}.c")),
            format!("#include <stdio.h>\n__attribute__((constructor)) static void linked(void) {{ printf(\"{name} linked\\n\"); }}\n"),
        )
        .unwrap();
    }
    let exe = build(&app).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&exe), "hook linked\nmain\n");
}

/// CONFIG_HIL_IDF_VERSION: 5.2 by default; a --set-config value, sdkconfig.defaults, main's
/// `idf:` constraint or platformio.ini's exact platform version select another; the version
/// macros, esp_get_idf_version() and CMake's IDF_VER follow it; 6.1's calls link only from 6.1 on.
#[test]
fn the_idf_version_is_chosen_by_config_manifest_or_platformio() {
    let (_dir, app) = scratch("version");
    fs::write(
        app.join("main/app.c"),
        "#include <stdio.h>\n#include \"esp_idf_version.h\"\nvoid app_main(void) {\n\
         printf(\"%s %d.%d.%d\\n\", esp_get_idf_version(), ESP_IDF_VERSION_MAJOR,\n\
         ESP_IDF_VERSION_MINOR, ESP_IDF_VERSION_PATCH);\n}\n",
    )
    .unwrap();
    let with = |value: &str| BuildOptions {
        config: vec![("CONFIG_HIL_IDF_VERSION".into(), value.into())],
    };
    let first_line = |exe: &Path| {
        let out = run(exe);
        let first = out.lines().find(|l| !common::is_main_task_line(l));
        first.unwrap_or_default().to_string()
    };
    assert_eq!(first_line(&build(&app).unwrap()), "v5.2-hil 5.2.0");
    let v5_4 = build_with(&app, &with("5.4")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(first_line(&v5_4), "v5.4-hil 5.4.0");
    // ESP-IDF 5.0 logs nothing around app_main (5.1 added the main_task lines)
    let v5_0 = build_with(&app, &with("5.0")).unwrap_or_else(|e| panic!("{e}"));
    let out = std::process::Command::new(&v5_0).output().unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout), "v5.0-hil 5.0.0\n");
    let err = build_with(&app, &with("4.4")).unwrap_err();
    assert!(matches!(err, IdfError::Config { .. }), "{err}");
    assert!(
        err.to_string().ends_with(
            "--set-config CONFIG_HIL_IDF_VERSION=4.4: ESP-IDF 4.4 is not a version the host layer \
             follows (5.0, 5.1, 5.2, 5.3, 5.4, 5.5, 6.0, 6.1)"
        ),
        "{err}"
    );
    fs::write(
        app.join("sdkconfig.defaults"),
        "CONFIG_HIL_IDF_VERSION=\"6.0\"\n",
    )
    .unwrap();
    assert_eq!(first_line(&build(&app).unwrap()), "v6.0-hil 6.0.0");
    // an option set wins over the manifest
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  idf: \">=5.0\"\n",
    )
    .unwrap();
    assert_eq!(first_line(&build(&app).unwrap()), "v6.0-hil 6.0.0");
    fs::remove_file(app.join("sdkconfig.defaults")).unwrap();
    assert_eq!(first_line(&build(&app).unwrap()), "v5.2-hil 5.2.0");
    fs::write(
        app.join("main/idf_component.yml"),
        "dependencies:\n  idf: \"<5.2\"\n",
    )
    .unwrap();
    assert_eq!(first_line(&build(&app).unwrap()), "v5.1-hil 5.1.0");
    fs::remove_file(app.join("main/idf_component.yml")).unwrap();

    // ESP-IDF 6.1's esp_timer_start_once_at is not there for a 5.2 app (a link error, as there)
    fs::write(
        app.join("main/app.c"),
        "#include \"esp_timer.h\"\nvoid app_main(void) { esp_timer_start_once_at(NULL, 0); }\n",
    )
    .unwrap();
    let err = build(&app).unwrap_err();
    assert!(matches!(err, IdfError::Compile { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("undefined reference to `esp_timer_start_once_at'"),
        "{err}"
    );
    build_with(&app, &with("6.1")).unwrap_or_else(|e| panic!("{e}"));
    let _ = fs::remove_dir_all(&app);

    // PlatformIO: platform-espressif32 6.6.0 ships ESP-IDF 5.2.1
    let (_pio_dir, pio) = scratch("version-pio");
    fs::rename(pio.join("main"), pio.join("src")).unwrap();
    fs::write(
        pio.join("src/app.c"),
        "#include <stdio.h>\n#include \"esp_idf_version.h\"\nvoid app_main(void) { printf(\"%s\\n\", esp_get_idf_version()); }\n",
    )
    .unwrap();
    fs::write(
        pio.join("platformio.ini"),
        "[env:esp32dev]\nplatform = espressif32@6.6.0\nboard = esp32dev\nframework = espidf\n",
    )
    .unwrap();
    assert_eq!(first_line(&build(&pio).unwrap()), "v5.2.1-hil");
    let _ = fs::remove_dir_all(&pio);
}
