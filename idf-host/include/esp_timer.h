/* esp_timer.h for the host build: esp_timer_get_time (microseconds since start-up) and esp_timer's
 * one-shot and periodic timers, called back from the "esp_timer" task (priority 22) as ESP-IDF
 * 5.2's components/esp_timer does (6.1's absolute starts when CONFIG_HIL_IDF_VERSION is 6.1), on the clock the app runs on (real or virtual). */
#pragma once
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include "esp_err.h"
#include "esp_idf_version.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct esp_timer *esp_timer_handle_t;
typedef void (*esp_timer_cb_t)(void *arg);

typedef enum {
    ESP_TIMER_TASK, /* callbacks run in the esp_timer task */
#ifdef CONFIG_ESP_TIMER_SUPPORTS_ISR_DISPATCH_METHOD
    ESP_TIMER_ISR,
#endif
    ESP_TIMER_MAX,
} esp_timer_dispatch_t;

typedef struct {
    esp_timer_cb_t callback;
    void *arg;
    esp_timer_dispatch_t dispatch_method;
    const char *name;
    bool skip_unhandled_events;
} esp_timer_create_args_t;

int64_t esp_timer_get_time(void);
esp_err_t esp_timer_early_init(void);
esp_err_t esp_timer_init(void);
esp_err_t esp_timer_deinit(void);
esp_err_t esp_timer_create(const esp_timer_create_args_t *create_args, esp_timer_handle_t *out_handle);
esp_err_t esp_timer_start_once(esp_timer_handle_t timer, uint64_t timeout_us);
esp_err_t esp_timer_start_periodic(esp_timer_handle_t timer, uint64_t period);
esp_err_t esp_timer_restart(esp_timer_handle_t timer, uint64_t timeout_us);
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(6, 1, 0)
/* ESP-IDF 6.1: absolute alarms (µs of esp_timer_get_time); one more than 50 µs in the past is
 * ESP_ERR_INVALID_ARG. Linked as hil_esp_timer_*_at, so an older version's app cannot call them. */
esp_err_t esp_timer_start_once_at(esp_timer_handle_t timer, uint64_t alarm_us) __asm__("hil_esp_timer_start_once_at");
esp_err_t esp_timer_start_periodic_at(esp_timer_handle_t timer, uint64_t period_us, uint64_t first_alarm_us)
    __asm__("hil_esp_timer_start_periodic_at");
esp_err_t esp_timer_restart_at(esp_timer_handle_t timer, uint64_t period_us, uint64_t first_alarm_us)
    __asm__("hil_esp_timer_restart_at");
#endif
esp_err_t esp_timer_stop(esp_timer_handle_t timer);
esp_err_t esp_timer_delete(esp_timer_handle_t timer);
bool esp_timer_is_active(esp_timer_handle_t timer);
esp_err_t esp_timer_get_period(esp_timer_handle_t timer, uint64_t *period);
esp_err_t esp_timer_get_expiry_time(esp_timer_handle_t timer, uint64_t *expiry);
int64_t esp_timer_get_next_alarm(void);
int64_t esp_timer_get_next_alarm_for_wake_up(void);
esp_err_t esp_timer_dump(FILE *stream);

#ifdef __cplusplus
}
#endif
