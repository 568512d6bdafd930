/* ESP_LOG_BUFFER_HEX / _CHAR / _HEXDUMP: a buffer logged 16 bytes a line, each line an ordinary
 * log line ("I (ms) tag: …"), in the formats of ESP-IDF 5.x's components/log/log_buffers.c. */
#include <ctype.h>
#include <stdio.h>
#include "esp_log.h"

#define BYTES_PER_LINE 16

typedef void (*format_line_fn)(char *out, size_t cap, const unsigned char *line, int n);

static void log_lines(const char *tag, const void *buffer, uint16_t len, esp_log_level_t level,
                      format_line_fn format, size_t cap) {
    const unsigned char *p = buffer;
    char text[160];
    if (cap > sizeof text) cap = sizeof text;
    while (len > 0) {
        int n = len > BYTES_PER_LINE ? BYTES_PER_LINE : len;
        format(text, cap, p, n);
        ESP_LOG_LEVEL(level, tag, "%s", text);
        p += n;
        len = (uint16_t)(len - n);
    }
}

/* "01 02 03 " (each byte followed by a space) */
static void hex_line(char *out, size_t cap, const unsigned char *line, int n) {
    size_t at = 0;
    out[0] = '\0';
    for (int i = 0; i < n && at < cap; i++) at += (size_t)snprintf(out + at, cap - at, "%02x ", line[i]);
}

/* the bytes as they are (a NUL ends the line's text early, as in ESP-IDF) */
static void char_line(char *out, size_t cap, const unsigned char *line, int n) {
    int i;
    for (i = 0; i < n && (size_t)i + 1 < cap; i++) out[i] = (char)line[i];
    out[i] = '\0';
}

/* "0x7ffd…   41 42 …  |AB..|": address, two groups of eight, printable bytes */
static void hexdump_line(char *out, size_t cap, const unsigned char *line, int n) {
    size_t at = (size_t)snprintf(out, cap, "%p ", (const void *)line);
    for (int i = 0; i < BYTES_PER_LINE && at < cap; i++) {
        if ((i & 7) == 0) at += (size_t)snprintf(out + at, cap - at, " ");
        if (at >= cap) break;
        if (i < n)
            at += (size_t)snprintf(out + at, cap - at, " %02x", line[i]);
        else
            at += (size_t)snprintf(out + at, cap - at, "   ");
    }
    if (at < cap) at += (size_t)snprintf(out + at, cap - at, "  |");
    for (int i = 0; i < n && at + 1 < cap; i++) out[at++] = isprint(line[i]) ? (char)line[i] : '.';
    if (at + 1 < cap) out[at++] = '|';
    out[at < cap ? at : cap - 1] = '\0';
}

void esp_log_buffer_hex_internal(const char *tag, const void *buffer, uint16_t buff_len, esp_log_level_t level) {
    log_lines(tag, buffer, buff_len, level, hex_line, 3 * BYTES_PER_LINE + 1);
}

void esp_log_buffer_char_internal(const char *tag, const void *buffer, uint16_t buff_len, esp_log_level_t level) {
    log_lines(tag, buffer, buff_len, level, char_line, BYTES_PER_LINE + 1);
}

void esp_log_buffer_hexdump_internal(const char *tag, const void *buffer, uint16_t buff_len,
                                     esp_log_level_t level) {
    log_lines(tag, buffer, buff_len, level, hexdump_line, 160);
}
