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
 * first esp_timer_create (ESP-IDF makes it at start-up), so apps without timers have no extra task.
 *
 * With CONFIG_ESP_TIMER_PROFILING, as ESP-IDF's WITH_PROFILING: every timer is in the armed list or
 * in the list of unarmed ones (newest first), each counts the times it was armed (start_once,
 * start_periodic: a restart is no arming), triggered and skipped (skip_unhandled_events; reset by a
 * periodic start) and the time its callbacks ran (from the instant the task took the timer to the
 * callback's return; on the virtual clock only waits inside a callback count), and esp_timer_dump
 * prints ESP-IDF's columns for both lists. A deleted timer is gone at once (ESP-IDF frees it in the
 * task, where a dump in between still lists it). */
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
    struct esp_timer *next; /* in `armed`, or with profiling in `unarmed` */
#if CONFIG_ESP_TIMER_PROFILING
    size_t times_triggered;
    size_t times_armed;
    size_t times_skipped;
    uint64_t total_callback_run_time;
    bool deleted; /* by its own callback: freed when the callback returns */
#endif
};

static struct esp_timer *armed; /* by alarm, equal alarms in arming order */
#if CONFIG_ESP_TIMER_PROFILING
static struct esp_timer *unarmed; /* newest first (ESP-IDF's timer_insert_inactive) */
static struct esp_timer *calling; /* whose callback runs */
#endif
static TaskHandle_t timer_task;

static uint64_t now_us(void) { return hil_now_ns() / 1000ull; }

static void unlink_from(struct esp_timer **list, struct esp_timer *t) {
    for (struct esp_timer **p = list; *p; p = &(*p)->next) {
        if (*p == t) {
            *p = t->next;
            return;
        }
    }
}

static void unlink_locked(struct esp_timer *t) { unlink_from(&armed, t); }

/* `t`, just disarmed, goes to the unarmed list (with profiling). */
static void disarmed_locked(struct esp_timer *t) {
#if CONFIG_ESP_TIMER_PROFILING
    t->next = unarmed;
    unarmed = t;
#else
    (void)t;
#endif
}

/* Arms `t` at `alarm`; wakes the task when the first alarm changed. */
static void insert_locked(struct esp_timer *t, uint64_t alarm, bool wake) {
#if CONFIG_ESP_TIMER_PROFILING
    if (t->alarm == 0) unlink_from(&unarmed, t);
#endif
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
            bool skip = t->skip_unhandled_events && skipped > 1;
#if CONFIG_ESP_TIMER_PROFILING
            if (skip) t->times_skipped += skipped;
#endif
            insert_locked(t, skip ? now + t->period : t->alarm + t->period, false);
        } else {
            t->alarm = 0;
            disarmed_locked(t);
        }
        esp_timer_cb_t callback = t->callback;
        void *cb_arg = t->arg;
#if CONFIG_ESP_TIMER_PROFILING
        calling = t;
#endif
        hil_unlock();
        callback(cb_arg);
        hil_lock();
#if CONFIG_ESP_TIMER_PROFILING
        calling = NULL;
        t->times_triggered++;
        t->total_callback_run_time += now_us() - now;
        if (t->deleted) free(t);
#endif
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
    hil_lock();
    disarmed_locked(t);
    hil_unlock();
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
#if CONFIG_ESP_TIMER_PROFILING
        t->times_armed++;
        if (period_us) t->times_skipped = 0;
#endif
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
        disarmed_locked(t);
        err = ESP_OK;
    }
    hil_unlock();
    return err;
}

esp_err_t esp_timer_delete(esp_timer_handle_t t) {
    if (!t) return ESP_ERR_INVALID_ARG;
    hil_lock();
    if (t->alarm != 0) {
        hil_unlock();
        return ESP_ERR_INVALID_STATE;
    }
#if CONFIG_ESP_TIMER_PROFILING
    unlink_from(&unarmed, t);
    if (t == calling) {
        t->deleted = true;
        hil_unlock();
        return ESP_OK;
    }
#endif
    hil_unlock();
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

#if CONFIG_ESP_TIMER_PROFILING
/* One line of ESP-IDF's print_timer_info with profiling. */
static void print_timer_info(FILE *stream, const struct esp_timer *t) {
    if (t->name)
        fprintf(stream, "%-20.20s  ", t->name);
    else
        fprintf(stream, "timer@%-10p  ", (void *)t);
    fprintf(stream, "%-10lld  %-12lld  %-12d  %-12d  %-12d  %-12lld\n", (long long)t->period, (long long)t->alarm,
            (int)t->times_armed, (int)t->times_triggered, (int)t->times_skipped, (long long)t->total_callback_run_time);
}

/* ESP-IDF's esp_timer_dump with profiling: the armed timers by alarm, then the unarmed ones. */
esp_err_t esp_timer_dump(FILE *stream) {
    hil_lock();
    if (stream) {
        fprintf(stream, "Timer stats:\n");
        fprintf(stream, "%-20s  %-10s  %-12s  %-12s  %-12s  %-12s  %-12s\n", "Name", "Period", "Alarm", "Times_armed",
                "Times_trigg", "Times_skip", "Cb_exec_time");
        for (struct esp_timer *t = armed; t; t = t->next) print_timer_info(stream, t);
        for (struct esp_timer *t = unarmed; t; t = t->next) print_timer_info(stream, t);
    }
    hil_unlock();
    return ESP_OK;
}
#else
esp_err_t esp_timer_dump(FILE *stream) {
    if (!stream) return ESP_OK; /* ESP-IDF prints nothing then */
    hil_lock();
    fprintf(stream, "Timer stats:\nName                  Period      Alarm\n");
    for (struct esp_timer *t = armed; t; t = t->next)
        fprintf(stream, "%-20s  %-10llu  %-12llu\n", t->name ? t->name : "NULL", (unsigned long long)t->period,
                (unsigned long long)t->alarm);
    hil_unlock();
    return ESP_OK;
}
#endif
