/* esp_types.h for the host build: as ESP-IDF's (components/esp_common), the fixed-width, bool
 * and size types. */
#pragma once
#ifdef __GNUC__
#include <sys/cdefs.h>
#endif
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
