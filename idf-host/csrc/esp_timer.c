/* esp_timer's timers (esp_timer.h) after ESP-IDF 5.x's components/esp_timer/src/esp_timer.c: armed
 * timers sorted by alarm (µs since start-up); the "esp_timer" task (priority 22, ESP-IDF's
 * ESP_TASK_TIMER_PRIO) calls back every timer whose alarm has come, in alarm order. A periodic
 * timer's next alarm is its last alarm + period (drift-free; with skip_unhandled_events, more than
 * one period late: now + period); periods below 50 µs are raised to 50 (the ESP32's minimum);
 * start of an armed timer, stop/restart of an unarmed one and delete of an armed one are
 * ESP_ERR_INVALID_STATE. Only the task dispatch method exists (ESP-IDF's default). The absolute
 * starts of ESP-IDF 6.1 (esp_timer_start_once_at, _start_periodic_at, _restart_at) are linked as
 * hil_esp_timer_*_at, the symbols esp_timer.h gives those names from 6.1 on: an app of an older
 * version that calls them fails to link, as on that ESP-IDF.
 *
 * The task waits for the first alarm on the clock the app runs on; on the virtual clock that wait
 * is an exact deadline in µs, not a tick boundary, which the scheduler's idle exchange hands to the
 * rig like any other timeout. The list lives under the scheduler's lock. The task is made by the
 * first esp_timer_create (ESP-IDF makes it at start-up), so apps without timers have no extra task. */
#include <stdio.h>
#include <stdlib.h>
#include "hil_kernel.h"
#include "esp_timer.h"

esp_err_t hil_esp_timer_start_once_at(esp_timer_handle_t t, uint64_t alarm_us);
esp_err_t hil_esp_timer_start_periodic_at(esp_timer_handle_t t, uint64_t period_us, uint64_t first_alarm_us);
esp_err_t hil_esp_timer_restart_at(esp_timer_handle_t t, uint64_t period_us, uint64_t first_alarm_us);

#ifndef CONFIG_ESP_TIMER_TASK_STACK_SIZE
#define CONFIG_ESP_TIMER_TASK_STACK_SIZE 3584
#endif
/* ESP_TASK_TIMER_PRIO of ESP-IDF's esp_task.h: ESP_TASK_PRIO_MAX - 3 */
#define ESP_TIMER_TASK_PRIORITY 22
/* esp_timer_impl_get_min_period_us() on the ESP32 */
#define MIN_PERIOD_US 50

struct esp_timer {
    uint64_t alarm; /* µs; 0: not armed */
    uint64_t period;
    esp_timer_cb_t callback;
    void *arg;
    const char *name;
    bool skip_unhandled_events;
    struct esp_timer *next;
};

static struct esp_timer *armed; /* by alarm, equal alarms in arming order */
static TaskHandle_t timer_task;

static uint64_t now_us(void) { return hil_now_ns() / 1000ull; }

static void unlink_locked(struct esp_timer *t) {
    for (struct esp_timer **p = &armed; *p; p = &(*p)->next) {
        if (*p == t) {
            *p = t->next;
            return;
        }
    }
}

/* Arms `t` at `alarm`; wakes the task when the first alarm changed. */
static void insert_locked(struct esp_timer *t, uint64_t alarm, bool wake) {
    t->alarm = alarm ? alarm : 1;
    struct esp_timer **p = &armed;
    while (*p && (*p)->alarm <= t->alarm) p = &(*p)->next;
    t->next = *p;
    *p = t;
    if (wake && armed == t) hil_wake_locked(&armed);
}

static void timer_task_main(void *arg) {
    (void)arg;
    hil_lock();
    for (;;) {
        struct esp_timer *t = armed;
        uint64_t now = now_us();
        if (!t || t->alarm > now) {
            hil_wait_locked(&armed, t ? t->alarm * 1000ull : HIL_FOREVER);
            continue;
        }
        armed = t->next;
        if (t->period > 0) {
            uint64_t skipped = (now - t->alarm) / t->period;
            insert_locked(t, t->skip_unhandled_events && skipped > 1 ? now + t->period : t->alarm + t->period, false);
        } else {
            t->alarm = 0;
        }
        esp_timer_cb_t callback = t->callback;
        void *cb_arg = t->arg;
        hil_unlock();
        callback(cb_arg);
        hil_lock();
    }
}

esp_err_t esp_timer_early_init(void) { return ESP_OK; }
esp_err_t esp_timer_init(void) { return ESP_OK; }
esp_err_t esp_timer_deinit(void) { return ESP_OK; }

esp_err_t esp_timer_create(const esp_timer_create_args_t *args, esp_timer_handle_t *out) {
    if (!args || !args->callback || !out || (int)args->dispatch_method < 0 || args->dispatch_method >= ESP_TIMER_MAX)
        return ESP_ERR_INVALID_ARG;
    if (!timer_task && xTaskCreatePinnedToCore(timer_task_main, "esp_timer", CONFIG_ESP_TIMER_TASK_STACK_SIZE, NULL,
                                               ESP_TIMER_TASK_PRIORITY, &timer_task, 0) != pdPASS)
        return ESP_ERR_NO_MEM;
    struct esp_timer *t = calloc(1, sizeof *t);
    if (!t) return ESP_ERR_NO_MEM;
    t->callback = args->callback;
    t->arg = args->arg;
    t->name = args->name;
    t->skip_unhandled_events = args->skip_unhandled_events;
    *out = t;
    return ESP_OK;
}

/* Arms `t` at `alarm` (µs since start-up) with `period_us` (0: one-shot): ESP-IDF's timer_init. */
static esp_err_t start(esp_timer_handle_t t, uint64_t alarm, uint64_t period_us) {
    if (!t) return ESP_ERR_INVALID_ARG;
    hil_lock();
    esp_err_t err = ESP_ERR_INVALID_STATE;
    if (t->alarm == 0) {
        t->period = period_us;
        insert_locked(t, alarm, true);
        err = ESP_OK;
    }
    hil_unlock();
    return err;
}

/* An absolute alarm more than the minimum period in the past is refused (ESP-IDF 6.1's *_at). */
static bool in_the_past(uint64_t alarm) { return alarm + MIN_PERIOD_US < now_us(); }

esp_err_t esp_timer_start_once(esp_timer_handle_t t, uint64_t timeout_us) {
    return start(t, now_us() + timeout_us, 0);
}

esp_err_t hil_esp_timer_start_once_at(esp_timer_handle_t t, uint64_t alarm_us) {
    if (in_the_past(alarm_us)) return ESP_ERR_INVALID_ARG;
    return start(t, alarm_us, 0);
}

esp_err_t esp_timer_start_periodic(esp_timer_handle_t t, uint64_t period_us) {
    if (period_us < MIN_PERIOD_US) period_us = MIN_PERIOD_US;
    return start(t, now_us() + period_us, period_us);
}

esp_err_t hil_esp_timer_start_periodic_at(esp_timer_handle_t t, uint64_t period_us, uint64_t first_alarm_us) {
    if (in_the_past(first_alarm_us)) return ESP_ERR_INVALID_ARG;
    if (period_us < MIN_PERIOD_US) period_us = MIN_PERIOD_US;
    return start(t, first_alarm_us, period_us);
}

/* ESP-IDF's timer_restart: a periodic timer takes `timeout_us` as its new period, a one-shot stays
 * one-shot; the next alarm is `first_alarm_us`, or (0) the timeout from now. */
static esp_err_t restart(esp_timer_handle_t t, uint64_t timeout_us, uint64_t first_alarm_us) {
    if (!t) return ESP_ERR_INVALID_ARG;
    hil_lock();
    esp_err_t err = ESP_ERR_INVALID_STATE;
    if (t->alarm != 0) {
        unlink_locked(t);
        if (t->period != 0) t->period = timeout_us < MIN_PERIOD_US ? MIN_PERIOD_US : timeout_us;
        insert_locked(t, first_alarm_us ? first_alarm_us : now_us() + (t->period ? t->period : timeout_us), true);
        err = ESP_OK;
    }
    hil_unlock();
    return err;
}

esp_err_t esp_timer_restart(esp_timer_handle_t t, uint64_t timeout_us) { return restart(t, timeout_us, 0); }

esp_err_t hil_esp_timer_restart_at(esp_timer_handle_t t, uint64_t period_us, uint64_t first_alarm_us) {
    if (in_the_past(first_alarm_us)) return ESP_ERR_INVALID_ARG;
    return restart(t, period_us, first_alarm_us);
}

esp_err_t esp_timer_stop(esp_timer_handle_t t) {
    if (!t) return ESP_ERR_INVALID_ARG;
    hil_lock();
    esp_err_t err = ESP_ERR_INVALID_STATE;
    if (t->alarm != 0) {
        unlink_locked(t);
        t->alarm = 0;
        t->period = 0;
        err = ESP_OK;
    }
    hil_unlock();
    return err;
}

esp_err_t esp_timer_delete(esp_timer_handle_t t) {
    if (!t) return ESP_ERR_INVALID_ARG;
    hil_lock();
    bool is_armed = t->alarm != 0;
    hil_unlock();
    if (is_armed) return ESP_ERR_INVALID_STATE;
    free(t);
    return ESP_OK;
}

bool esp_timer_is_active(esp_timer_handle_t t) {
    hil_lock();
    bool a = t && t->alarm != 0;
    hil_unlock();
    return a;
}

esp_err_t esp_timer_get_period(esp_timer_handle_t t, uint64_t *period) {
    if (!t || !period) return ESP_ERR_INVALID_ARG;
    hil_lock();
    *period = t->period;
    hil_unlock();
    return ESP_OK;
}

esp_err_t esp_timer_get_expiry_time(esp_timer_handle_t t, uint64_t *expiry) {
    if (!t || !expiry) return ESP_ERR_INVALID_ARG;
    hil_lock();
    bool one_shot = t->period == 0;
    *expiry = t->alarm;
    hil_unlock();
    return one_shot ? ESP_OK : ESP_ERR_NOT_SUPPORTED;
}

int64_t esp_timer_get_next_alarm(void) {
    hil_lock();
    int64_t next = armed ? (int64_t)armed->alarm : INT64_MAX;
    hil_unlock();
    return next;
}

int64_t esp_timer_get_next_alarm_for_wake_up(void) { return esp_timer_get_next_alarm(); }

esp_err_t esp_timer_dump(FILE *stream) {
    hil_lock();
    fprintf(stream, "Timer stats:\nName                  Period      Alarm\n");
    for (struct esp_timer *t = armed; t; t = t->next)
        fprintf(stream, "%-20s  %-10llu  %-12llu\n", t->name ? t->name : "NULL", (unsigned long long)t->period,
                (unsigned long long)t->alarm);
    hil_unlock();
    return ESP_OK;
}
