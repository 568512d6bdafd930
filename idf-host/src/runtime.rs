//! The host runtime (C headers under `include/`, implementation under `csrc/`, the third-party C
//! libraries ESP-IDF ships under `vendor/` — argtable3 and linenoise, unmodified —, the Kconfig
//! tree under `kconfig/`) and the host's ESP-IDF tree (`idf/`: `tools/cmake/project.cmake` and
//! `examples/common_components/`), embedded in the crate and unpacked into the cache, so a
//! build needs nothing but the compiler, CMake and Ninja; and the flags apps are compiled with.

use std::fs;
use std::path::PathBuf;

use crate::{cache, IdfError};

/// Every runtime file, by path relative to the crate: (path, contents).
pub const FILES: &[(&str, &str)] = &[
    (
        "csrc/cbor_encoder.c",
        include_str!("../csrc/cbor_encoder.c"),
    ),
    ("csrc/cbor_parser.c", include_str!("../csrc/cbor_parser.c")),
    ("csrc/chip.c", include_str!("../csrc/chip.c")),
    ("csrc/clock.c", include_str!("../csrc/clock.c")),
    ("csrc/console.c", include_str!("../csrc/console.c")),
    ("csrc/esp.c", include_str!("../csrc/esp.c")),
    ("csrc/esp_timer.c", include_str!("../csrc/esp_timer.c")),
    (
        "csrc/event_groups.c",
        include_str!("../csrc/event_groups.c"),
    ),
    ("csrc/event_loop.c", include_str!("../csrc/event_loop.c")),
    (
        "csrc/examples_common.c",
        include_str!("../csrc/examples_common.c"),
    ),
    ("csrc/fork_server.c", include_str!("../csrc/fork_server.c")),
    ("csrc/gpio_matrix.c", include_str!("../csrc/gpio_matrix.c")),
    ("csrc/hil_drivers.h", include_str!("../csrc/hil_drivers.h")),
    (
        "csrc/hil_fork_server.h",
        include_str!("../csrc/hil_fork_server.h"),
    ),
    ("csrc/hil_kernel.h", include_str!("../csrc/hil_kernel.h")),
    ("csrc/hil_port.h", include_str!("../csrc/hil_port.h")),
    ("csrc/hil_task.h", include_str!("../csrc/hil_task.h")),
    ("csrc/hil_vlink.h", include_str!("../csrc/hil_vlink.h")),
    ("csrc/leds.c", include_str!("../csrc/leds.c")),
    ("csrc/log.c", include_str!("../csrc/log.c")),
    ("csrc/log_buffer.c", include_str!("../csrc/log_buffer.c")),
    ("csrc/main.c", include_str!("../csrc/main.c")),
    ("csrc/net.c", include_str!("../csrc/net.c")),
    ("csrc/port.c", include_str!("../csrc/port.c")),
    ("csrc/queue.c", include_str!("../csrc/queue.c")),
    ("csrc/select.c", include_str!("../csrc/select.c")),
    ("csrc/task_wdt.c", include_str!("../csrc/task_wdt.c")),
    ("csrc/tasks.c", include_str!("../csrc/tasks.c")),
    ("csrc/timers.c", include_str!("../csrc/timers.c")),
    ("csrc/uart.c", include_str!("../csrc/uart.c")),
    ("csrc/uart_rx.c", include_str!("../csrc/uart_rx.c")),
    ("csrc/uart_state.h", include_str!("../csrc/uart_state.h")),
    ("csrc/uart_vfs.c", include_str!("../csrc/uart_vfs.c")),
    ("csrc/vlink.c", include_str!("../csrc/vlink.c")),
    ("csrc/vnet.c", include_str!("../csrc/vnet.c")),
    ("csrc/vnet.h", include_str!("../csrc/vnet.h")),
    ("csrc/vnet_rx.c", include_str!("../csrc/vnet_rx.c")),
    ("csrc/vnet_sock.h", include_str!("../csrc/vnet_sock.h")),
    ("csrc/wifi.c", include_str!("../csrc/wifi.c")),
    (
        "idf/examples/common_components/env_caps/esp32/Kconfig.env_caps",
        include_str!("../idf/examples/common_components/env_caps/esp32/Kconfig.env_caps"),
    ),
    (
        "idf/examples/common_components/protocol_examples_common/CMakeLists.txt",
        include_str!("../idf/examples/common_components/protocol_examples_common/CMakeLists.txt"),
    ),
    (
        "idf/registry/espressif/led_strip/CMakeLists.txt",
        include_str!("../idf/registry/espressif/led_strip/CMakeLists.txt"),
    ),
    (
        "idf/registry/espressif/led_strip/include/led_strip.h",
        include_str!("../idf/registry/espressif/led_strip/include/led_strip.h"),
    ),
    (
        "idf/registry/espressif/led_strip/include/led_strip_rmt.h",
        include_str!("../idf/registry/espressif/led_strip/include/led_strip_rmt.h"),
    ),
    (
        "idf/registry/espressif/led_strip/include/led_strip_spi.h",
        include_str!("../idf/registry/espressif/led_strip/include/led_strip_spi.h"),
    ),
    (
        "idf/registry/espressif/led_strip/include/led_strip_types.h",
        include_str!("../idf/registry/espressif/led_strip/include/led_strip_types.h"),
    ),
    (
        "idf/registry/espressif/led_strip/src/led_strip_host.c",
        include_str!("../idf/registry/espressif/led_strip/src/led_strip_host.c"),
    ),
    (
        "idf/tools/cmake/build.cmake",
        include_str!("../idf/tools/cmake/build.cmake"),
    ),
    (
        "idf/tools/cmake/component.cmake",
        include_str!("../idf/tools/cmake/component.cmake"),
    ),
    (
        "idf/tools/cmake/project.cmake",
        include_str!("../idf/tools/cmake/project.cmake"),
    ),
    ("include/cbor.h", include_str!("../include/cbor.h")),
    (
        "include/driver/gpio.h",
        include_str!("../include/driver/gpio.h"),
    ),
    (
        "include/driver/rmt_types.h",
        include_str!("../include/driver/rmt_types.h"),
    ),
    (
        "include/driver/spi_master.h",
        include_str!("../include/driver/spi_master.h"),
    ),
    (
        "include/driver/uart.h",
        include_str!("../include/driver/uart.h"),
    ),
    (
        "include/driver/uart_select.h",
        include_str!("../include/driver/uart_select.h"),
    ),
    (
        "include/driver/uart_vfs.h",
        include_str!("../include/driver/uart_vfs.h"),
    ),
    (
        "include/esp_chip_info.h",
        include_str!("../include/esp_chip_info.h"),
    ),
    (
        "include/esp_console.h",
        include_str!("../include/esp_console.h"),
    ),
    ("include/esp_err.h", include_str!("../include/esp_err.h")),
    (
        "include/esp_event.h",
        include_str!("../include/esp_event.h"),
    ),
    (
        "include/esp_event_base.h",
        include_str!("../include/esp_event_base.h"),
    ),
    (
        "include/esp_flash.h",
        include_str!("../include/esp_flash.h"),
    ),
    (
        "include/esp_idf_version.h",
        include_str!("../include/esp_idf_version.h"),
    ),
    ("include/esp_log.h", include_str!("../include/esp_log.h")),
    ("include/esp_mac.h", include_str!("../include/esp_mac.h")),
    (
        "include/esp_netif.h",
        include_str!("../include/esp_netif.h"),
    ),
    (
        "include/esp_random.h",
        include_str!("../include/esp_random.h"),
    ),
    (
        "include/esp_rom_gpio.h",
        include_str!("../include/esp_rom_gpio.h"),
    ),
    (
        "include/esp_spi_flash.h",
        include_str!("../include/esp_spi_flash.h"),
    ),
    (
        "include/esp_system.h",
        include_str!("../include/esp_system.h"),
    ),
    (
        "include/esp_task_wdt.h",
        include_str!("../include/esp_task_wdt.h"),
    ),
    (
        "include/esp_timer.h",
        include_str!("../include/esp_timer.h"),
    ),
    (
        "include/esp_types.h",
        include_str!("../include/esp_types.h"),
    ),
    ("include/esp_vfs.h", include_str!("../include/esp_vfs.h")),
    (
        "include/esp_vfs_common.h",
        include_str!("../include/esp_vfs_common.h"),
    ),
    (
        "include/esp_vfs_dev.h",
        include_str!("../include/esp_vfs_dev.h"),
    ),
    ("include/esp_wifi.h", include_str!("../include/esp_wifi.h")),
    (
        "include/freertos/FreeRTOS.h",
        include_str!("../include/freertos/FreeRTOS.h"),
    ),
    (
        "include/freertos/event_groups.h",
        include_str!("../include/freertos/event_groups.h"),
    ),
    (
        "include/freertos/queue.h",
        include_str!("../include/freertos/queue.h"),
    ),
    (
        "include/freertos/semphr.h",
        include_str!("../include/freertos/semphr.h"),
    ),
    (
        "include/freertos/task.h",
        include_str!("../include/freertos/task.h"),
    ),
    (
        "include/freertos/timers.h",
        include_str!("../include/freertos/timers.h"),
    ),
    (
        "include/hal/gpio_hal.h",
        include_str!("../include/hal/gpio_hal.h"),
    ),
    (
        "include/hal/uart_periph.h",
        include_str!("../include/hal/uart_periph.h"),
    ),
    ("include/lwip/err.h", include_str!("../include/lwip/err.h")),
    (
        "include/lwip/inet.h",
        include_str!("../include/lwip/inet.h"),
    ),
    (
        "include/lwip/netdb.h",
        include_str!("../include/lwip/netdb.h"),
    ),
    (
        "include/lwip/sockets.h",
        include_str!("../include/lwip/sockets.h"),
    ),
    ("include/lwip/sys.h", include_str!("../include/lwip/sys.h")),
    ("include/netdb.h", include_str!("../include/netdb.h")),
    (
        "include/nvs_flash.h",
        include_str!("../include/nvs_flash.h"),
    ),
    (
        "include/protocol_examples_common.h",
        include_str!("../include/protocol_examples_common.h"),
    ),
    (
        "include/soc/uart_periph.h",
        include_str!("../include/soc/uart_periph.h"),
    ),
    (
        "include/spi_flash_mmap.h",
        include_str!("../include/spi_flash_mmap.h"),
    ),
    (
        "include/sys/socket.h",
        include_str!("../include/sys/socket.h"),
    ),
    ("kconfig/Kconfig", include_str!("../kconfig/Kconfig")),
    (
        "kconfig/Kconfig.examples",
        include_str!("../kconfig/Kconfig.examples"),
    ),
    (
        "kconfig/genconfig.py",
        include_str!("../kconfig/genconfig.py"),
    ),
    (
        "vendor/argtable3/LICENSE",
        include_str!("../vendor/argtable3/LICENSE"),
    ),
    (
        "vendor/argtable3/arg_cmd.c",
        include_str!("../vendor/argtable3/arg_cmd.c"),
    ),
    (
        "vendor/argtable3/arg_date.c",
        include_str!("../vendor/argtable3/arg_date.c"),
    ),
    (
        "vendor/argtable3/arg_dbl.c",
        include_str!("../vendor/argtable3/arg_dbl.c"),
    ),
    (
        "vendor/argtable3/arg_dstr.c",
        include_str!("../vendor/argtable3/arg_dstr.c"),
    ),
    (
        "vendor/argtable3/arg_end.c",
        include_str!("../vendor/argtable3/arg_end.c"),
    ),
    (
        "vendor/argtable3/arg_file.c",
        include_str!("../vendor/argtable3/arg_file.c"),
    ),
    (
        "vendor/argtable3/arg_hashtable.c",
        include_str!("../vendor/argtable3/arg_hashtable.c"),
    ),
    (
        "vendor/argtable3/arg_int.c",
        include_str!("../vendor/argtable3/arg_int.c"),
    ),
    (
        "vendor/argtable3/arg_lit.c",
        include_str!("../vendor/argtable3/arg_lit.c"),
    ),
    (
        "vendor/argtable3/arg_rem.c",
        include_str!("../vendor/argtable3/arg_rem.c"),
    ),
    (
        "vendor/argtable3/arg_rex.c",
        include_str!("../vendor/argtable3/arg_rex.c"),
    ),
    (
        "vendor/argtable3/arg_str.c",
        include_str!("../vendor/argtable3/arg_str.c"),
    ),
    (
        "vendor/argtable3/arg_utils.c",
        include_str!("../vendor/argtable3/arg_utils.c"),
    ),
    (
        "vendor/argtable3/argtable3.c",
        include_str!("../vendor/argtable3/argtable3.c"),
    ),
    (
        "vendor/argtable3/argtable3.h",
        include_str!("../vendor/argtable3/argtable3.h"),
    ),
    (
        "vendor/argtable3/argtable3_private.h",
        include_str!("../vendor/argtable3/argtable3_private.h"),
    ),
    (
        "vendor/argtable3/sbom.yml",
        include_str!("../vendor/argtable3/sbom.yml"),
    ),
    (
        "vendor/linenoise/LICENSE",
        include_str!("../vendor/linenoise/LICENSE"),
    ),
    (
        "vendor/linenoise/linenoise.c",
        include_str!("../vendor/linenoise/linenoise.c"),
    ),
    (
        "vendor/linenoise/linenoise.h",
        include_str!("../vendor/linenoise/linenoise.h"),
    ),
];

/// The runtime's C sources, compiled with every app.
pub const SOURCES: &[&str] = &[
    "csrc/cbor_encoder.c",
    "csrc/cbor_parser.c",
    "csrc/chip.c",
    "csrc/clock.c",
    "csrc/console.c",
    "csrc/esp.c",
    "csrc/esp_timer.c",
    "csrc/event_groups.c",
    "csrc/event_loop.c",
    "csrc/examples_common.c",
    "csrc/fork_server.c",
    "csrc/gpio_matrix.c",
    "csrc/leds.c",
    "csrc/log.c",
    "csrc/log_buffer.c",
    "csrc/main.c",
    "csrc/net.c",
    "csrc/port.c",
    "csrc/queue.c",
    "csrc/select.c",
    "csrc/task_wdt.c",
    "csrc/tasks.c",
    "csrc/timers.c",
    "csrc/uart.c",
    "csrc/uart_rx.c",
    "csrc/uart_vfs.c",
    "csrc/vlink.c",
    "csrc/vnet.c",
    "csrc/vnet_rx.c",
    "csrc/wifi.c",
    "vendor/argtable3/arg_cmd.c",
    "vendor/argtable3/arg_date.c",
    "vendor/argtable3/arg_dbl.c",
    "vendor/argtable3/arg_dstr.c",
    "vendor/argtable3/arg_end.c",
    "vendor/argtable3/arg_file.c",
    "vendor/argtable3/arg_hashtable.c",
    "vendor/argtable3/arg_int.c",
    "vendor/argtable3/arg_lit.c",
    "vendor/argtable3/arg_rem.c",
    "vendor/argtable3/arg_rex.c",
    "vendor/argtable3/arg_str.c",
    "vendor/argtable3/arg_utils.c",
    "vendor/argtable3/argtable3.c",
    "vendor/linenoise/linenoise.c",
];

/// Where Debian's libcjson-dev puts `cJSON.h`.
pub const CJSON_INCLUDE: &str = "/usr/include/cjson";

/// Compiler flags of every build: debug info for gdb, no fortify (it would bypass the wrappers).
pub const CFLAGS: &[&str] = &[
    "-std=gnu11",
    "-g",
    "-O1",
    "-pthread",
    "-U_FORTIFY_SOURCE",
    "-D_FORTIFY_SOURCE=0",
    "-DESP_PLATFORM=1",
    "-DHIL_HOST=1",
];

/// Libraries every app links.
pub const LIBS: &[&str] = &["-lcjson", "-lm", "-pthread"];

/// libc calls routed to the runtime's wrappers (csrc/net.c, csrc/select.c, csrc/clock.c,
/// csrc/uart_vfs.c): on the real clock the blocking ones give up the FreeRTOS CPU token; on the
/// virtual clock sockets live in the rig and every clock is the rig's; `/dev/uart/N` descriptors
/// are the UART VFS's.
const WRAPPED: &[&str] = &[
    "open",
    "open64",
    "socket",
    "close",
    "connect",
    "bind",
    "listen",
    "shutdown",
    "setsockopt",
    "getsockopt",
    "getsockname",
    "getpeername",
    "fcntl",
    "ioctl",
    "sendto",
    "accept",
    "accept4",
    "recv",
    "recvfrom",
    "send",
    "read",
    "write",
    "select",
    "poll",
    "sleep",
    "usleep",
    "nanosleep",
    "clock_gettime",
    "gettimeofday",
    "time",
];

/// The linker flag redirecting [`WRAPPED`] calls to their `__wrap_` versions.
pub fn wrap_flags() -> String {
    let mut flag = String::from("-Wl");
    for name in WRAPPED {
        flag.push_str(",--wrap=");
        flag.push_str(name);
    }
    flag
}

/// The runtime unpacked in the cache (`<cache>/runtime/<hash of its files>`; its `idf/` is the
/// `IDF_PATH` of builds), written once: a directory made complete and then renamed into place.
pub fn unpacked() -> Result<PathBuf, IdfError> {
    let root = cache::root()
        .join("runtime")
        .join(cache::key("", &[], FILES, &[]));
    if root.is_dir() {
        return Ok(root);
    }
    static UNPACKS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = UNPACKS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = root.with_extension(format!("{}.{n}.tmp", std::process::id()));
    for (rel, text) in FILES {
        let path = tmp.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(crate::io_error(parent))?;
        }
        fs::write(&path, text).map_err(crate::io_error(&path))?;
    }
    if fs::rename(&tmp, &root).is_err() {
        // another build unpacked the same files first
        let _ = fs::remove_dir_all(&tmp);
    }
    Ok(root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn on_disk(dir: &Path, out: &mut Vec<String>) {
        for entry in fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                on_disk(&path, out);
            } else {
                let root = Path::new(env!("CARGO_MANIFEST_DIR"));
                out.push(
                    path.strip_prefix(root)
                        .unwrap()
                        .to_string_lossy()
                        .into_owned(),
                );
            }
        }
    }

    #[test]
    fn every_runtime_file_is_embedded() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = Vec::new();
        on_disk(&root.join("idf"), &mut files);
        on_disk(&root.join("kconfig"), &mut files);
        on_disk(&root.join("include"), &mut files);
        on_disk(&root.join("csrc"), &mut files);
        on_disk(&root.join("vendor"), &mut files);
        files.sort();
        let embedded: Vec<&str> = FILES.iter().map(|(p, _)| *p).collect();
        assert_eq!(files, embedded);
        let c_files: Vec<&str> = embedded
            .iter()
            .copied()
            .filter(|p| (p.starts_with("csrc/") || p.starts_with("vendor/")) && p.ends_with(".c"))
            .collect();
        assert_eq!(c_files, SOURCES);
    }
}
