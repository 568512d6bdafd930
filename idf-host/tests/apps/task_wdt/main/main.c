/* The task watchdog (esp_task_wdt.h), ESP-IDF 5.x's rules: initialised at start-up
 * (CONFIG_ESP_TASK_WDT_INIT, so esp_task_wdt_init is refused), reconfigured to 300 ms; a task and
 * a user subscribe; while both reset it stays quiet; when the user stops, it triggers every 300 ms
 * naming it; deleting the user and the task stops it. With CONFIG_ESP_TASK_WDT_PANIC the start-up
 * configuration (5 s, panic) aborts the app when main does not reset it. Lines stamped with esp_timer_get_time(). */
#include <stdio.h>
#include "esp_err.h"
#include "esp_task_wdt.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static int triggers;

void esp_task_wdt_isr_user_handler(void) {
    triggers++;
    printf("%lld isr user handler %d\n", (long long)esp_timer_get_time(), triggers);
}

static void say(const char *what, esp_err_t err) {
    printf("%lld %s: %s\n", (long long)esp_timer_get_time(), what, esp_err_to_name(err));
    fflush(stdout);
}

void app_main(void) {
#if CONFIG_ESP_TASK_WDT_PANIC
    /* the start-up configuration: 5 s, panic; main never resets */
    say("add main", esp_task_wdt_add(NULL));
    for (;;) vTaskDelay(pdMS_TO_TICKS(1000));
#endif
    esp_task_wdt_config_t config = {.timeout_ms = 300, .idle_core_mask = 0, .trigger_panic = false};
    say("init again", esp_task_wdt_init(&config));
    say("reconfigure 300 ms", esp_task_wdt_reconfigure(&config));
    say("reset unsubscribed", esp_task_wdt_reset());
    say("add main", esp_task_wdt_add(NULL));
    say("add main twice", esp_task_wdt_add(NULL));
    say("status main", esp_task_wdt_status(NULL));
    esp_task_wdt_user_handle_t user;
    say("add user", esp_task_wdt_add_user("sensor_loop", &user));
    for (int i = 0; i < 5; i++) { /* both reset every 200 ms: no trigger */
        vTaskDelay(pdMS_TO_TICKS(200));
        esp_task_wdt_reset();
        esp_task_wdt_reset_user(user);
    }
    say("both reset for 1 s", ESP_OK);
    for (int i = 0; i < 4; i++) { /* only main resets: the user is named every 300 ms */
        vTaskDelay(pdMS_TO_TICKS(200));
        esp_task_wdt_reset();
    }
    say("user stopped for 800 ms", ESP_OK);
    say("delete user", esp_task_wdt_delete_user(user));
    say("deinit with main subscribed", esp_task_wdt_deinit());
    say("delete main", esp_task_wdt_delete(NULL));
    vTaskDelay(pdMS_TO_TICKS(1000)); /* nothing subscribed: the timer is stopped */
    say("delete main again", esp_task_wdt_delete(NULL));
    say("deinit", esp_task_wdt_deinit());
    printf("%lld triggers: %d\n", (long long)esp_timer_get_time(), triggers);
}
