/* The small ESP-IDF services: error names and ESP_ERROR_CHECK, esp_timer_get_time, esp_system,
 * NVS and GPIO stand-ins. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hil_port.h"
#include "esp_err.h"
#include "esp_log.h"
#include "esp_system.h"
#include "esp_timer.h"
#include "nvs_flash.h"
#include "driver/gpio.h"
#include "esp_wifi.h"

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

void esp_fill_random(void *buf, size_t len) {
    uint8_t *p = buf;
    while (len > 0) {
        uint32_t word = esp_random();
        size_t n = len < 4 ? len : 4;
        memcpy(p, &word, n);
        p += n;
        len -= n;
    }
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
