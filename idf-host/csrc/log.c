/* The log: ESP-IDF's esp_log_* (levels per tag, the line as the app formats it, on stdout) and the
 * runtime's own lines in ESP-IDF's format (hil_log). */
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "hil_port.h"
#include "esp_log.h"

#define MAX_TAG_LEVELS 32
static pthread_mutex_t log_lock = PTHREAD_MUTEX_INITIALIZER;
static esp_log_level_t default_level = (esp_log_level_t)CONFIG_LOG_DEFAULT_LEVEL;
static struct {
    char tag[32];
    esp_log_level_t level;
} tag_levels[MAX_TAG_LEVELS];
static int tag_level_count;

void esp_log_level_set(const char *tag, esp_log_level_t level) {
    pthread_mutex_lock(&log_lock);
    if (strcmp(tag, "*") == 0) {
        default_level = level;
        tag_level_count = 0;
    } else {
        int i;
        for (i = 0; i < tag_level_count && strcmp(tag_levels[i].tag, tag) != 0; i++) {
        }
        if (i == tag_level_count && i < MAX_TAG_LEVELS) {
            snprintf(tag_levels[i].tag, sizeof tag_levels[i].tag, "%s", tag);
            tag_level_count++;
        }
        if (i < MAX_TAG_LEVELS) tag_levels[i].level = level;
    }
    pthread_mutex_unlock(&log_lock);
}

esp_log_level_t esp_log_level_get(const char *tag) {
    pthread_mutex_lock(&log_lock);
    esp_log_level_t level = default_level;
    for (int i = 0; i < tag_level_count; i++)
        if (strcmp(tag_levels[i].tag, tag) == 0) level = tag_levels[i].level;
    pthread_mutex_unlock(&log_lock);
    return level;
}

uint32_t esp_log_timestamp(void) { return (uint32_t)(hil_now_ns() / 1000000ull); }
uint32_t esp_log_early_timestamp(void) { return esp_log_timestamp(); }

void esp_log_writev(esp_log_level_t level, const char *tag, const char *format, va_list args) {
    if (level > esp_log_level_get(tag)) return;
    char line[1024];
    vsnprintf(line, sizeof line, format, args);
    fputs(line, stdout);
}

void esp_log_write(esp_log_level_t level, const char *tag, const char *format, ...) {
    va_list args;
    va_start(args, format);
    esp_log_writev(level, tag, format, args);
    va_end(args);
}

void hil_log(char level, const char *tag, const char *fmt, ...) {
    esp_log_level_t l = level == 'E' ? ESP_LOG_ERROR : level == 'W' ? ESP_LOG_WARN : level == 'I' ? ESP_LOG_INFO
                                                                                                  : ESP_LOG_DEBUG;
    char msg[768];
    va_list args;
    va_start(args, fmt);
    vsnprintf(msg, sizeof msg, fmt, args);
    va_end(args);
    esp_log_write(l, tag, "%c (%u) %s: %s\n", level, (unsigned)esp_log_timestamp(), tag, msg);
}
