/* esp_timer_dump with CONFIG_ESP_TIMER_PROFILING (sdkconfig.defaults): a periodic timer, one that
 * skips unhandled events, a one-shot whose callback waits a tick (holding the esp_timer task, so
 * the others fall behind) and one never armed; dumped at tick 2, then after a stop, a restart, a
 * second periodic start and a delete, again at tick 3; a dump to no stream prints nothing. */
#include <stdio.h>
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void nothing(void *arg) { (void)arg; }

static void slow(void *arg) {
    (void)arg;
    vTaskDelay(1);
}

static esp_timer_handle_t make(const char *name, esp_timer_cb_t callback, bool skip) {
    esp_timer_create_args_t args = {.callback = callback, .name = name, .skip_unhandled_events = skip};
    esp_timer_handle_t t;
    ESP_ERROR_CHECK(esp_timer_create(&args, &t));
    return t;
}

void app_main(void) {
    esp_timer_handle_t periodic = make("periodic", nothing, false);
    esp_timer_handle_t skipper = make("skipper", nothing, true);
    esp_timer_handle_t once = make("slow", slow, false);
    esp_timer_handle_t never = make("never", nothing, false);
    ESP_ERROR_CHECK(esp_timer_start_periodic(periodic, 7000));
    ESP_ERROR_CHECK(esp_timer_start_periodic(skipper, 3000));
    ESP_ERROR_CHECK(esp_timer_start_once(once, 1000));
    vTaskDelay(2);
    printf("dump at %lld\n", (long long)esp_timer_get_time());
    esp_timer_dump(stdout);

    ESP_ERROR_CHECK(esp_timer_stop(periodic));
    ESP_ERROR_CHECK(esp_timer_restart(skipper, 5000));
    ESP_ERROR_CHECK(esp_timer_start_periodic(periodic, 7000));
    ESP_ERROR_CHECK(esp_timer_delete(never));
    vTaskDelay(1);
    printf("dump at %lld\n", (long long)esp_timer_get_time());
    esp_timer_dump(stdout);
    ESP_ERROR_CHECK(esp_timer_stop(periodic));
    ESP_ERROR_CHECK(esp_timer_stop(skipper));
    printf("dump to NULL: %s\n", esp_err_to_name(esp_timer_dump(NULL)));
    printf("done\n");
    fflush(stdout);
}
