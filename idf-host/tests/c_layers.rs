//! The C runtime's layers (README.md, "Layers"): every `#include "…"` among the files of `csrc/`
//! names a file of the includer's own layer or of a lower one, so nothing in the runtime calls up.
//! A quoted include that is no file of `csrc/` must be one of `include/`, the ESP-IDF API the app
//! sees (declarations only, which every layer may use), of `vendor/` (the third-party libraries
//! ESP-IDF ships: argtable3, linenoise), or the app's generated `sdkconfig.h`;
//! every file of `csrc/` has its layer in [`LAYERS`]. The check itself is shown to fail, naming file and line, on a fixture tree with one
//! upward include (`tests/fixtures/c_layers_upward/`).

use std::fs;
use std::path::Path;

/// The layers, bottom to top, and the files of each.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "port",
        &[
            "hil_port.h",
            "hil_task.h",
            "port.c",
            "clock.c",
            "log.c",
            "log_buffer.c",
        ],
    ),
    (
        "kernel",
        &[
            "hil_kernel.h",
            "tasks.c",
            "queue.c",
            "event_groups.c",
            "timers.c",
        ],
    ),
    (
        "drivers",
        &[
            "hil_drivers.h",
            "uart_state.h",
            "uart.c",
            "uart_rx.c",
            "uart_vfs.c",
            "net.c",
            "vnet.h",
            "vnet_sock.h",
            "vnet.c",
            "vnet_rx.c",
            "wifi.c",
            "esp_timer.c",
            "task_wdt.c",
            "event_loop.c",
            "esp.c",
            "chip.c",
            "cbor_encoder.c",
            "cbor_parser.c",
            "examples_common.c",
            "leds.c",
            "console.c",
            "gpio_matrix.c",
        ],
    ),
    ("select", &["select.c"]),
    ("vlink", &["hil_vlink.h", "vlink.c"]),
    ("fork server", &["hil_fork_server.h", "fork_server.c"]),
    ("start-up", &["main.c"]),
];

/// Headers a build generates for each app, open to every layer like `include/`.
const GENERATED: &[&str] = &["sdkconfig.h"];

/// The layer of a `csrc/` file, as (index from the bottom, name).
fn layer_of(file: &str) -> Option<(usize, &'static str)> {
    LAYERS
        .iter()
        .enumerate()
        .find(|(_, (_, files))| files.contains(&file))
        .map(|(i, (name, _))| (i, *name))
}

/// The quoted include of a line (`#include "x.h"`), if it has one.
fn quoted_include(line: &str) -> Option<&str> {
    let rest = line.trim_start().strip_prefix('#')?.trim_start();
    let rest = rest.strip_prefix("include")?.trim_start();
    let rest = rest.strip_prefix('"')?;
    rest.split('"').next()
}

/// Every include in `root/csrc` that breaks the layering, as "csrc/FILE:LINE: …", in file order.
fn violations(root: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(root.join("csrc"))
        .unwrap_or_else(|e| panic!("{}: {e}", root.join("csrc").display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut found = Vec::new();
    for name in &names {
        let Some((level, layer)) = layer_of(name) else {
            found.push(format!("csrc/{name}: not in the layer table"));
            continue;
        };
        let text = fs::read_to_string(root.join("csrc").join(name)).unwrap();
        for (i, line) in text.lines().enumerate() {
            let Some(included) = quoted_include(line) else {
                continue;
            };
            let at = format!("csrc/{name}:{}", i + 1);
            if root.join("csrc").join(included).is_file() {
                match layer_of(included) {
                    Some((to, to_layer)) if to > level => found.push(format!(
                        "{at}: includes \"{included}\" of layer {to_layer}, above its own ({layer})"
                    )),
                    Some(_) => {}
                    None => found.push(format!(
                        "{at}: includes \"{included}\", which is not in the layer table"
                    )),
                }
            } else if !root.join("include").join(included).is_file()
                && !root.join("vendor").join(included).is_file()
                && !GENERATED.contains(&included)
            {
                found.push(format!(
                    "{at}: includes \"{included}\", neither a file of csrc/ nor of include/ or vendor/"
                ));
            }
        }
    }
    found
}

#[test]
fn no_runtime_file_includes_a_higher_layer() {
    let found = violations(Path::new(env!("CARGO_MANIFEST_DIR")));
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn every_file_of_the_layer_table_is_in_csrc() {
    let csrc = Path::new(env!("CARGO_MANIFEST_DIR")).join("csrc");
    for (layer, files) in LAYERS {
        for file in *files {
            assert!(
                csrc.join(file).is_file(),
                "{file} (layer {layer}) is not in csrc/"
            );
        }
    }
}

#[test]
fn a_planted_upward_include_is_named_by_file_and_line() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/c_layers_upward");
    assert_eq!(
        violations(&fixture),
        vec![
            "csrc/port.c:4: includes \"hil_vlink.h\" of layer vlink, above its own (port)"
                .to_string()
        ]
    );
}
