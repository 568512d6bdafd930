/* An app of ESP-IDF 6.1 (main/idf_component.yml: idf >=6.1): the version macros, IDF_VER, 6.0's
 * uart_set_pin with 5 or 7 arguments, and 6.1's absolute esp_timer starts, each line stamped with
 * esp_timer_get_time(). */
#include <stdio.h>
#include "driver/uart.h"
#include "esp_err.h"
#include "esp_idf_version.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void say(const char *what, long long value) {
    printf("%lld %s %lld\n", (long long)esp_timer_get_time(), what, value);
    fflush(stdout);
}

static esp_timer_handle_t periodic, restarted;
static int periodic_calls, restarted_calls;

static void once_cb(void *arg) { say((const char *)arg, 0); }

static void periodic_cb(void *arg) {
    (void)arg;
    say("periodic_at call", ++periodic_calls);
    if (periodic_calls == 3) esp_timer_stop(periodic);
}

static void restarted_cb(void *arg) {
    (void)arg;
    say("restarted_at call", ++restarted_calls);
    if (restarted_calls == 2) esp_timer_stop(restarted);
}

static esp_timer_handle_t make(esp_timer_cb_t cb, void *arg) {
    esp_timer_handle_t t;
    const esp_timer_create_args_t args = {.callback = cb, .arg = arg, .name = "t"};
    ESP_ERROR_CHECK(esp_timer_create(&args, &t));
    return t;
}

void app_main(void) {
    printf("ESP_IDF_VERSION %d.%d.%d, at least 6.1: %d, esp_get_idf_version %s, IDF_VER %s (%d.%d)\n",
           ESP_IDF_VERSION_MAJOR, ESP_IDF_VERSION_MINOR, ESP_IDF_VERSION_PATCH,
           ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(6, 1, 0), esp_get_idf_version(), CMAKE_IDF_VER, CMAKE_IDF_MAJOR,
           CMAKE_IDF_MINOR);
    printf("uart_set_pin: 5 args %s, 7 args %s\n", esp_err_to_name(uart_set_pin(UART_NUM_1, 4, 5, -1, -1)),
           esp_err_to_name(uart_set_pin(UART_NUM_1, 4, 5, -1, -1, 18, 19)));
    printf("uart_set_pin: 6 args %s\n", esp_err_to_name(uart_set_pin(UART_NUM_1, 4, 5, -1, -1, 18)));
    fflush(stdout);
    vTaskDelay(10);
    uint64_t t0 = (uint64_t)esp_timer_get_time();
    say("t0", (long long)t0);
    esp_timer_handle_t once = make(once_cb, "once_at fired"), late = make(once_cb, "late fired");
    say("once_at 51 us ago", esp_timer_start_once_at(late, t0 - 51));
    say("once_at 50 us ago", esp_timer_start_once_at(late, t0 - 50));
    say("once_at t0+23450", esp_timer_start_once_at(once, t0 + 23450));
    say("once_at again", esp_timer_start_once_at(once, t0 + 30000));
    periodic = make(periodic_cb, NULL);
    say("periodic_at 10000 from t0+50000", esp_timer_start_periodic_at(periodic, 10000, t0 + 50000));
    restarted = make(restarted_cb, NULL);
    say("restart_at unarmed", esp_timer_restart_at(restarted, 20000, t0 + 100000));
    ESP_ERROR_CHECK(esp_timer_start_periodic(restarted, 100000));
    say("restart_at in the past", esp_timer_restart_at(restarted, 20000, t0 - 100));
    say("restart_at 20000 from t0+100000", esp_timer_restart_at(restarted, 20000, t0 + 100000));
    vTaskDelay(20);
    say("done", 0);
}
