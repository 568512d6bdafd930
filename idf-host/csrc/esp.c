/* The small ESP-IDF services: logging, error names and ESP_ERROR_CHECK, esp_timer, esp_system,
 * NVS and GPIO stand-ins. */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <pthread.h>
#include "hil_internal.h"
#include "esp_err.h"
#include "esp_log.h"
#include "esp_system.h"
#include "esp_timer.h"
#include "nvs_flash.h"
#include "driver/gpio.h"
#include "esp_wifi.h"

/* ---- logging ---- */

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

/* ---- errors ---- */

static const struct {
    esp_err_t code;
    const char *name;
} err_names[] = {
    {ESP_OK, "ESP_OK"},
    {ESP_FAIL, "ESP_FAIL"},
    {ESP_ERR_NO_MEM, "ESP_ERR_NO_MEM"},
    {ESP_ERR_INVALID_ARG, "ESP_ERR_INVALID_ARG"},
    {ESP_ERR_INVALID_STATE, "ESP_ERR_INVALID_STATE"},
    {ESP_ERR_INVALID_SIZE, "ESP_ERR_INVALID_SIZE"},
    {ESP_ERR_NOT_FOUND, "ESP_ERR_NOT_FOUND"},
    {ESP_ERR_NOT_SUPPORTED, "ESP_ERR_NOT_SUPPORTED"},
    {ESP_ERR_TIMEOUT, "ESP_ERR_TIMEOUT"},
    {ESP_ERR_INVALID_RESPONSE, "ESP_ERR_INVALID_RESPONSE"},
    {ESP_ERR_INVALID_CRC, "ESP_ERR_INVALID_CRC"},
    {ESP_ERR_INVALID_VERSION, "ESP_ERR_INVALID_VERSION"},
    {ESP_ERR_INVALID_MAC, "ESP_ERR_INVALID_MAC"},
    {ESP_ERR_NOT_FINISHED, "ESP_ERR_NOT_FINISHED"},
    {ESP_ERR_NOT_ALLOWED, "ESP_ERR_NOT_ALLOWED"},
    {ESP_ERR_NVS_NOT_INITIALIZED, "ESP_ERR_NVS_NOT_INITIALIZED"},
    {ESP_ERR_NVS_NOT_FOUND, "ESP_ERR_NVS_NOT_FOUND"},
    {ESP_ERR_NVS_NO_FREE_PAGES, "ESP_ERR_NVS_NO_FREE_PAGES"},
    {ESP_ERR_NVS_NEW_VERSION_FOUND, "ESP_ERR_NVS_NEW_VERSION_FOUND"},
    {ESP_ERR_WIFI_NOT_INIT, "ESP_ERR_WIFI_NOT_INIT"},
    {ESP_ERR_WIFI_NOT_STARTED, "ESP_ERR_WIFI_NOT_STARTED"},
    {ESP_ERR_WIFI_NOT_STOPPED, "ESP_ERR_WIFI_NOT_STOPPED"},
    {ESP_ERR_WIFI_IF, "ESP_ERR_WIFI_IF"},
    {ESP_ERR_WIFI_MODE, "ESP_ERR_WIFI_MODE"},
    {ESP_ERR_WIFI_CONN, "ESP_ERR_WIFI_CONN"},
    {ESP_ERR_WIFI_SSID, "ESP_ERR_WIFI_SSID"},
    {ESP_ERR_WIFI_PASSWORD, "ESP_ERR_WIFI_PASSWORD"},
};

const char *esp_err_to_name(esp_err_t code) {
    for (size_t i = 0; i < sizeof err_names / sizeof err_names[0]; i++)
        if (err_names[i].code == code) return err_names[i].name;
    return "UNKNOWN ERROR";
}

const char *esp_err_to_name_r(esp_err_t code, char *buf, size_t buflen) {
    snprintf(buf, buflen, "%s", esp_err_to_name(code));
    return buf;
}

static void print_check_failure(esp_err_t rc, const char *file, int line, const char *function,
                                const char *expression) {
    fflush(stdout);
    fprintf(stderr, "ESP_ERROR_CHECK failed: esp_err_t 0x%x (%s) at %s:%d\nfile: \"%s\" line %d\nfunc: %s\nexpression: %s\n",
            (unsigned)rc, esp_err_to_name(rc), file, line, file, line, function, expression);
}

void _esp_error_check_failed(esp_err_t rc, const char *file, int line, const char *function, const char *expression) {
    print_check_failure(rc, file, line, function, expression);
    abort();
}

void _esp_error_check_failed_without_abort(esp_err_t rc, const char *file, int line, const char *function,
                                           const char *expression) {
    print_check_failure(rc, file, line, function, expression);
}

void hil_assert_failed(const char *file, int line, const char *expr) {
    fflush(stdout);
    fprintf(stderr, "assert failed: %s:%d (%s) in task \"%s\"\n", file, line, expr, hil_current_task_name());
    abort();
}

/* ---- time and system ---- */

int64_t esp_timer_get_time(void) { return (int64_t)(hil_now_ns() / 1000ull); }

void esp_restart(void) {
    hil_log('W', "hil", "esp_restart() called: the host build stops here (exit status 1)");
    fflush(stdout);
    exit(1);
}

uint32_t esp_get_free_heap_size(void) { return 200 * 1024; }
uint32_t esp_get_minimum_free_heap_size(void) { return 180 * 1024; }
esp_reset_reason_t esp_reset_reason(void) { return ESP_RST_POWERON; }

uint32_t esp_random(void) {
    static uint64_t state = 0x9e3779b97f4a7c15ull;
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return (uint32_t)(state >> 16);
}

/* ---- NVS ---- */

esp_err_t nvs_flash_init(void) { return ESP_OK; }
esp_err_t nvs_flash_erase(void) { return ESP_OK; }
esp_err_t nvs_flash_deinit(void) { return ESP_OK; }

/* ---- GPIO ---- */

static uint32_t gpio_levels[GPIO_NUM_MAX];

static bool gpio_valid(gpio_num_t gpio) { return gpio >= 0 && gpio < GPIO_NUM_MAX; }

esp_err_t gpio_config(const gpio_config_t *config) { return config ? ESP_OK : ESP_ERR_INVALID_ARG; }
esp_err_t gpio_reset_pin(gpio_num_t gpio) {
    if (!gpio_valid(gpio)) return ESP_ERR_INVALID_ARG;
    gpio_levels[gpio] = 0;
    return ESP_OK;
}
esp_err_t gpio_set_direction(gpio_num_t gpio, gpio_mode_t mode) {
    (void)mode;
    return gpio_valid(gpio) ? ESP_OK : ESP_ERR_INVALID_ARG;
}
esp_err_t gpio_set_level(gpio_num_t gpio, uint32_t level) {
    if (!gpio_valid(gpio)) return ESP_ERR_INVALID_ARG;
    gpio_levels[gpio] = level ? 1 : 0;
    return ESP_OK;
}
int gpio_get_level(gpio_num_t gpio) { return gpio_valid(gpio) ? (int)gpio_levels[gpio] : 0; }
esp_err_t gpio_set_pull_mode(gpio_num_t gpio, gpio_pull_mode_t pull) {
    (void)pull;
    return gpio_valid(gpio) ? ESP_OK : ESP_ERR_INVALID_ARG;
}
