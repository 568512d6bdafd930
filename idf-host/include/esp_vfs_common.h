/* esp_vfs_common.h for the host build: the line-ending modes of the UART VFS (ESP-IDF 5.2). */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ESP_LINE_ENDINGS_CRLF, /* CR + LF */
    ESP_LINE_ENDINGS_CR,   /* CR */
    ESP_LINE_ENDINGS_LF,   /* LF */
} esp_line_endings_t;

#ifdef __cplusplus
}
#endif
