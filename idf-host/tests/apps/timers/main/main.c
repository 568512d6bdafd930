/* Timer checks, run on the virtual clock by tests/timers.rs (the test plays the rig) and on the real
 * clock as a smoke test. Every line starts with the time it was printed at, in µs of the app's
 * clock; the lines of one part come from one task or from callbacks at distinct instants.
 *   FreeRTOS software timers (ticks of 10 ms): an auto-reload timer from tick 0 that stops itself
 *   after 3 expiries; xTimerIsTimerActive before and after the service task saw the start; a
 *   one-shot; a reset that pushes the expiry; xTimerChangePeriod of a dormant timer starts it;
 *   timer IDs; a pended function call; delete.
 *   esp_timer (µs): a periodic 1500 µs timer stopped from its 4th callback; a one-shot of 333 µs;
 *   restart (50 ms, restarted after 2 ms for 5 ms); the error codes; a callback and a priority-10 task due at one instant (the esp_timer
 *   task, priority 22, runs first); 100 periods of 10 ms, drift-free. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "esp_err.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "freertos/timers.h"

static void say(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#include <stdarg.h>
static void say(const char *fmt, ...) {
    char line[200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    printf("%" PRId64 " %s\n", esp_timer_get_time(), line);
    fflush(stdout);
}

static void until_tick(TickType_t tick) {
    TickType_t now = xTaskGetTickCount();
    if (tick > now) vTaskDelay(tick - now);
}

/* ---- FreeRTOS software timers ---- */

static void blink(TimerHandle_t t) {
    int n = (int)(intptr_t)pvTimerGetTimerID(t) + 1;
    vTimerSetTimerID(t, (void *)(intptr_t)n);
    say("blink %d in %s", n, pcTaskGetName(NULL));
    if (n == 3) xTimerStop(t, 0);
}

static void once(TimerHandle_t t) { say("%s expired", pcTimerGetName(t)); }

static void pended(void *p1, uint32_t p2) { say("pended %s %u in %s", (const char *)p1, (unsigned)p2, pcTaskGetName(NULL)); }

static void freertos_timers(void) {
    TimerHandle_t blinker = xTimerCreate("blink", 10, pdTRUE, (void *)0, blink);
    xTimerStart(blinker, 0);
    say("blink started, active %d", (int)xTimerIsTimerActive(blinker));
    vTaskDelay(1);
    say("after the service task ran: active %d", (int)xTimerIsTimerActive(blinker));
    until_tick(5);
    static StaticTimer_t once_buffer;
    TimerHandle_t one = xTimerCreateStatic("once", 25, pdFALSE, NULL, once, &once_buffer);
    xTimerStart(one, 0);
    until_tick(35);
    say("blink ran %d times, active %d; once active %d", (int)(intptr_t)pvTimerGetTimerID(blinker),
        (int)xTimerIsTimerActive(blinker), (int)xTimerIsTimerActive(one));
    until_tick(40);
    TimerHandle_t pushed = xTimerCreate("pushed", 20, pdFALSE, NULL, once);
    xTimerStart(pushed, 0);
    until_tick(50);
    xTimerReset(pushed, 0); /* 50 + 20 */
    until_tick(75);
    TimerHandle_t changed = xTimerCreate("changed", 100, pdFALSE, NULL, once);
    xTimerChangePeriod(changed, 5, 0); /* a dormant timer: starts it, 75 + 5 */
    xTimerPendFunctionCall(pended, "call", 7, 0);
    until_tick(90);
    say("periods: changed %u, expiry tick %u", (unsigned)xTimerGetPeriod(changed), (unsigned)xTimerGetExpiryTime(changed));
    xTimerDelete(pushed, 0);
    xTimerDelete(changed, 0);
    xTimerDelete(blinker, 0);
    xTimerDelete(one, 0);
    vTaskDelay(1);
    say("freertos timers done");
}

/* ---- esp_timer ---- */

static esp_timer_handle_t periodic, one_shot, restarted, racer, steady;
static int periodic_calls;

static void periodic_cb(void *arg) {
    (void)arg;
    periodic_calls++;
    say("periodic %d", periodic_calls);
    if (periodic_calls == 4) say("stop from callback: %s", esp_err_to_name(esp_timer_stop(periodic)));
}

static void named_cb(void *arg) { say("%s fired in %s", (const char *)arg, pcTaskGetName(NULL)); }

static void prio10(void *arg) {
    (void)arg;
    TickType_t wake = 0;
    vTaskDelayUntil(&wake, 300);
    say("priority-10 task at tick %u", (unsigned)xTaskGetTickCount());
    vTaskDelete(NULL);
}

#define STEADY_PERIOD_US 10000
#define STEADY_PERIODS 100
static int64_t steady_start, steady_times[STEADY_PERIODS];
static int steady_calls;

static void steady_cb(void *arg) {
    (void)arg;
    if (steady_calls < STEADY_PERIODS) steady_times[steady_calls] = esp_timer_get_time();
    if (++steady_calls == STEADY_PERIODS) esp_timer_stop(steady);
}

static void esp_timers(void) {
    esp_timer_create_args_t args = {.callback = periodic_cb, .name = "periodic"};
    ESP_ERROR_CHECK(esp_timer_create(&args, &periodic));
    esp_timer_create_args_t bad = {.callback = NULL};
    esp_timer_handle_t none;
    say("create without callback: %s", esp_err_to_name(esp_timer_create(&bad, &none)));
    until_tick(100);
    ESP_ERROR_CHECK(esp_timer_start_periodic(periodic, 1500));
    say("periodic started, active %d; again: %s; delete: %s", (int)esp_timer_is_active(periodic),
        esp_err_to_name(esp_timer_start_periodic(periodic, 1500)), esp_err_to_name(esp_timer_delete(periodic)));
    esp_timer_create_args_t once_args = {.callback = named_cb, .arg = "one-shot", .name = "once"};
    ESP_ERROR_CHECK(esp_timer_create(&once_args, &one_shot));
    ESP_ERROR_CHECK(esp_timer_start_once(one_shot, 333));
    until_tick(110);
    say("after: periodic active %d, one-shot active %d, stop: %s", (int)esp_timer_is_active(periodic),
        (int)esp_timer_is_active(one_shot), esp_err_to_name(esp_timer_stop(one_shot)));
    ESP_ERROR_CHECK(esp_timer_delete(one_shot));
    ESP_ERROR_CHECK(esp_timer_delete(periodic));

    esp_timer_create_args_t restart_args = {.callback = named_cb, .arg = "restarted", .name = "restarted"};
    ESP_ERROR_CHECK(esp_timer_create(&restart_args, &restarted));
    say("restart unarmed: %s", esp_err_to_name(esp_timer_restart(restarted, 5000)));
    ESP_ERROR_CHECK(esp_timer_start_once(restarted, 50000));
    usleep(2000);
    esp_err_t restart = esp_timer_restart(restarted, 5000); /* fires 5 ms from now, not 50 ms from the start */
    if (restart != ESP_OK) say("restart: %s", esp_err_to_name(restart));
    until_tick(120);

    /* an alarm and a task due at one instant: the esp_timer task (22) outranks the task (10) */
    esp_timer_create_args_t racer_args = {.callback = named_cb, .arg = "racer", .name = "racer"};
    ESP_ERROR_CHECK(esp_timer_create(&racer_args, &racer));
    xTaskCreate(prio10, "prio10", 4096, NULL, 10, NULL);
    ESP_ERROR_CHECK(esp_timer_start_once(racer, 3000000 - (uint64_t)esp_timer_get_time()));
    until_tick(310);

    esp_timer_create_args_t steady_args = {.callback = steady_cb, .name = "steady"};
    ESP_ERROR_CHECK(esp_timer_create(&steady_args, &steady));
    steady_start = esp_timer_get_time();
    ESP_ERROR_CHECK(esp_timer_start_periodic(steady, STEADY_PERIOD_US));
    vTaskDelay(pdMS_TO_TICKS(STEADY_PERIOD_US / 1000 * STEADY_PERIODS + 100));
    int64_t worst_late = 0;
    int order_ok = 1;
    for (int i = 0; i < STEADY_PERIODS && i < steady_calls; i++) {
        int64_t due = steady_start + (int64_t)(i + 1) * STEADY_PERIOD_US;
        if (steady_times[i] < due) order_ok = 0;
        if (steady_times[i] - due > worst_late) worst_late = steady_times[i] - due;
    }
    int64_t last_due = steady_start + (int64_t)STEADY_PERIODS * STEADY_PERIOD_US;
    say("steady: %d calls, none early %d, last %" PRId64 " us after due, worst %" PRId64 " us late", steady_calls,
        order_ok, steady_calls ? steady_times[steady_calls > STEADY_PERIODS ? STEADY_PERIODS - 1 : steady_calls - 1] -
                                     last_due
                               : -1,
        worst_late);
}

void app_main(void) {
    freertos_timers();
    esp_timers();
    say("done");
}
