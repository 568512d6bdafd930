/* The task watchdog (esp_task_wdt.h) after ESP-IDF 5.x's components/esp_system/task_wdt/task_wdt.c
 * and its timer-group implementation: a list of subscribed tasks and users (newest first), each with
 * a has_reset flag; when every entry has reset, the timer is fed (restarted from now, flags
 * cleared). The timer runs while the list is not empty; when it reaches timeout_ms the watchdog's
 * interrupt logs the entries that did not reset, "Tasks currently running:", calls the app's
 * esp_task_wdt_isr_user_handler, and either prints the backtrace line and goes on (its interrupt
 * feeds the timer, so it fires again timeout_ms later while they still have not) or, with
 * trigger_panic, logs "Aborting." and aborts. At start-up it is initialised as ESP-IDF's
 * CONFIG_ESP_TASK_WDT_INIT does (CONFIG_ESP_TASK_WDT_TIMEOUT_S, CONFIG_ESP_TASK_WDT_PANIC).
 *
 * On the host: one core (FREERTOS_UNICORE), so every entry is "(CPU 0)"; no idle task, so
 * idle_core_mask is accepted and nothing is watched for it; the interrupt is a task of the highest
 * priority ("task_wdt", made by the first subscription), which on the virtual clock runs at the
 * timeout's instant exactly, when the CPU was idle ("CPU 0: IDLE"); on the real clock it cannot
 * preempt a task that computes without blocking (see the README's limitations). */
#include <stdio.h>
#include <stdlib.h>
#include "hil_kernel.h"
#include "esp_log.h"
#include "esp_task_wdt.h"

static const char *TAG = "task_wdt";

struct twdt_entry {
    TaskHandle_t task;     /* NULL for a user */
    const char *user_name; /* NULL for a task */
    bool has_reset;
    struct twdt_entry *next;
};

static struct {
    bool initialized;
    uint32_t timeout_ms;
    bool panic;
    bool waiting_for_task; /* start the timer when an entry is added */
    bool running;
    uint64_t deadline_ns;
    struct twdt_entry *entries;
} wdt;

static TaskHandle_t wdt_task;

static void timer_restart_locked(void) {
    wdt.running = true;
    wdt.deadline_ns = hil_now_ns() + (uint64_t)wdt.timeout_ms * 1000000ull;
    hil_wake_locked(&wdt);
}

static void timer_stop_locked(void) {
    wdt.running = false;
    hil_wake_locked(&wdt);
}

/* task_wdt_timer_feed: the timer restarts and every entry must reset again. */
static void timer_feed_locked(void) {
    wdt.deadline_ns = hil_now_ns() + (uint64_t)wdt.timeout_ms * 1000000ull;
    hil_wake_locked(&wdt);
    for (struct twdt_entry *e = wdt.entries; e; e = e->next) e->has_reset = false;
}

/* Whether every entry but `except` has reset. */
static bool others_reset_locked(const struct twdt_entry *except) {
    for (struct twdt_entry *e = wdt.entries; e; e = e->next)
        if (e != except && !e->has_reset) return false;
    return true;
}

static struct twdt_entry *entry_of_task_locked(TaskHandle_t task) {
    for (struct twdt_entry *e = wdt.entries; e; e = e->next)
        if (e->task == task) return e;
    return NULL;
}

static bool listed_locked(const struct twdt_entry *entry) {
    for (struct twdt_entry *e = wdt.entries; e; e = e->next)
        if (e == entry) return true;
    return false;
}

esp_err_t esp_task_wdt_print_triggered_tasks(task_wdt_msg_handler msg_handler, void *opaque, int *cpus_fail) {
    if (!wdt.entries) return ESP_FAIL;
    const char *caption = "Task watchdog got triggered. The following tasks/users did not reset the watchdog in time:";
    if (msg_handler) msg_handler(opaque, caption);
    else ESP_LOGE(TAG, "%s", caption);
    for (struct twdt_entry *e = wdt.entries; e; e = e->next) {
        if (e->has_reset) continue;
        const char *name = e->task ? pcTaskGetName(e->task) : e->user_name;
        if (cpus_fail) *cpus_fail |= 1;
        if (msg_handler) {
            msg_handler(opaque, "\n - ");
            msg_handler(opaque, name);
            msg_handler(opaque, " (CPU 0)");
        } else {
            ESP_LOGE(TAG, " - %s (CPU 0)", name);
        }
    }
    return ESP_OK;
}

/* The watchdog's interrupt (task_wdt_isr), with the lock held. */
static void timeout_locked(void) {
    /* esp_task_wdt_impl_timeout_triggered: wdt_hal_handle_intr feeds the hardware timer (the
     * entries' flags stay: only a feed by the tasks clears them) */
    wdt.deadline_ns = hil_now_ns() + (uint64_t)wdt.timeout_ms * 1000000ull;
    int cpus_fail = 0;
    if (esp_task_wdt_print_triggered_tasks(NULL, NULL, &cpus_fail) != ESP_OK) return;
    ESP_LOGE(TAG, "Tasks currently running:");
    ESP_LOGE(TAG, "CPU 0: IDLE");
    bool panic = wdt.panic;
    hil_unlock();
    if (esp_task_wdt_isr_user_handler) esp_task_wdt_isr_user_handler();
    if (panic) {
        ESP_LOGE(TAG, "Aborting.");
        fflush(stdout);
        abort();
    }
    ESP_LOGE(TAG, "Print CPU 0 (current core) backtrace");
    printf("\n\nBacktrace: (not available in the host build: gdb -p PID)\n\n");
    fflush(stdout);
    hil_lock();
}

static void wdt_task_main(void *arg) {
    (void)arg;
    hil_lock();
    for (;;) {
        if (!wdt.running) hil_wait_locked(&wdt, HIL_FOREVER);
        else if (hil_now_ns() < wdt.deadline_ns) hil_wait_locked(&wdt, wdt.deadline_ns);
        else timeout_locked();
    }
}

esp_err_t esp_task_wdt_init(const esp_task_wdt_config_t *config) {
    if (!config || config->idle_core_mask >= (1u << portNUM_PROCESSORS)) {
        ESP_LOGE(TAG, "%s(%d): Invalid arguments", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    hil_lock();
    if (wdt.initialized) {
        hil_unlock();
        ESP_LOGE(TAG, "%s(%d): TWDT already initialized", __func__, __LINE__);
        return ESP_ERR_INVALID_STATE;
    }
    wdt.initialized = true;
    wdt.timeout_ms = config->timeout_ms;
    wdt.panic = config->trigger_panic;
    wdt.running = false;
    wdt.waiting_for_task = true;
    hil_unlock();
    return ESP_OK;
}

esp_err_t esp_task_wdt_reconfigure(const esp_task_wdt_config_t *config) {
    if (!config || config->idle_core_mask >= (1u << portNUM_PROCESSORS)) {
        ESP_LOGE(TAG, "%s(%d): Invalid arguments", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    hil_lock();
    if (!wdt.initialized) {
        hil_unlock();
        ESP_LOGE(TAG, "%s(%d): TWDT not initialized yet", __func__, __LINE__);
        return ESP_ERR_INVALID_STATE;
    }
    timer_stop_locked();
    wdt.panic = config->trigger_panic;
    wdt.timeout_ms = config->timeout_ms;
    if (wdt.entries) timer_restart_locked();
    hil_unlock();
    return ESP_OK;
}

esp_err_t esp_task_wdt_deinit(void) {
    hil_lock();
    esp_err_t err = ESP_OK;
    if (!wdt.initialized) err = ESP_ERR_INVALID_STATE;
    else if (wdt.entries) err = ESP_FAIL;
    else {
        timer_stop_locked();
        wdt.initialized = false;
    }
    hil_unlock();
    if (err == ESP_ERR_INVALID_STATE) ESP_LOGE(TAG, "%s(%d): TWDT was never initialized", __func__, __LINE__);
    if (err == ESP_FAIL) {
        ESP_LOGE(TAG, "%s(%d): Tasks/users still subscribed", __func__, __LINE__);
        err = ESP_ERR_INVALID_STATE;
    }
    return err;
}

/* add_entry: a task (or user) joins the list; the timer starts with the first entry, and is fed
 * when every other entry has reset. */
static esp_err_t add_entry(TaskHandle_t task, const char *user_name, struct twdt_entry **out) {
    /* the interrupt's task, before the lock (a higher-priority task runs as it is made) */
    if (!wdt_task && xTaskCreatePinnedToCore(wdt_task_main, "task_wdt", 2048, NULL, configMAX_PRIORITIES - 1,
                                             &wdt_task, 0) != pdPASS)
        return ESP_ERR_NO_MEM;
    struct twdt_entry *entry = calloc(1, sizeof *entry);
    if (!entry) return ESP_ERR_NO_MEM;
    entry->task = task;
    entry->user_name = user_name;
    hil_lock();
    const char *refused = NULL;
    esp_err_t err = ESP_OK;
    if (!wdt.initialized) {
        refused = "task watchdog was never initialized";
        err = ESP_ERR_INVALID_STATE;
    } else if (task && entry_of_task_locked(task)) {
        refused = "task is already subscribed";
        err = ESP_ERR_INVALID_ARG;
    }
    if (!refused) {
        bool all_reset = others_reset_locked(NULL);
        entry->next = wdt.entries;
        wdt.entries = entry;
        if (wdt.waiting_for_task) {
            timer_restart_locked();
            wdt.waiting_for_task = false;
        }
        if (all_reset) timer_feed_locked();
    }
    hil_unlock();
    if (refused) {
        ESP_LOGE(TAG, "add_entry(%d): %s", __LINE__, refused);
        free(entry);
        return err;
    }
    *out = entry;
    return ESP_OK;
}

/* delete_entry: the timer stops with the last entry; else it is fed when the others have reset. */
static esp_err_t delete_entry(struct twdt_entry *entry, const char *not_found) {
    hil_lock();
    if (!entry || !listed_locked(entry)) {
        hil_unlock();
        ESP_LOGE(TAG, "delete_entry(%d): %s", __LINE__, not_found);
        return ESP_ERR_NOT_FOUND;
    }
    bool all_reset = others_reset_locked(entry);
    for (struct twdt_entry **p = &wdt.entries; *p; p = &(*p)->next) {
        if (*p == entry) {
            *p = entry->next;
            break;
        }
    }
    if (!wdt.entries) {
        wdt.waiting_for_task = true;
        timer_stop_locked();
    } else {
        wdt.waiting_for_task = false;
        if (all_reset) timer_feed_locked();
    }
    hil_unlock();
    free(entry);
    return ESP_OK;
}

/* ESP_RETURN_ON_FALSE(p_twdt_obj != NULL, ...) of the calls on entries. */
static bool initialized(const char *call) {
    hil_lock();
    bool yes = wdt.initialized;
    hil_unlock();
    if (!yes) ESP_LOGE(TAG, "%s: TWDT was never initialized", call);
    return yes;
}

esp_err_t esp_task_wdt_add(TaskHandle_t task_handle) {
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    struct twdt_entry *entry;
    return add_entry(task_handle ? task_handle : xTaskGetCurrentTaskHandle(), NULL, &entry);
}

esp_err_t esp_task_wdt_add_user(const char *user_name, esp_task_wdt_user_handle_t *user_handle_ret) {
    if (!user_name || !user_handle_ret) {
        ESP_LOGE(TAG, "%s(%d): Invalid arguments", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    struct twdt_entry *entry;
    esp_err_t err = add_entry(NULL, user_name, &entry);
    if (err == ESP_OK) *user_handle_ret = (esp_task_wdt_user_handle_t)entry;
    return err;
}

/* The entry has reset; the timer is fed when every other has too. */
static void reset_locked(struct twdt_entry *entry) {
    entry->has_reset = true;
    if (others_reset_locked(entry)) timer_feed_locked();
}

esp_err_t esp_task_wdt_reset(void) {
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    hil_lock();
    struct twdt_entry *entry = entry_of_task_locked(xTaskGetCurrentTaskHandle());
    if (entry) reset_locked(entry);
    hil_unlock();
    if (!entry) {
        ESP_LOGE(TAG, "%s(%d): task not found", __func__, __LINE__);
        return ESP_ERR_NOT_FOUND;
    }
    return ESP_OK;
}

esp_err_t esp_task_wdt_reset_user(esp_task_wdt_user_handle_t user_handle) {
    if (!user_handle) {
        ESP_LOGE(TAG, "%s(%d): Invalid arguments", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    struct twdt_entry *entry = (struct twdt_entry *)user_handle;
    hil_lock();
    bool found = listed_locked(entry);
    if (found) reset_locked(entry);
    hil_unlock();
    if (!found) {
        ESP_LOGE(TAG, "%s(%d): user handle not found", __func__, __LINE__);
        return ESP_ERR_NOT_FOUND;
    }
    return ESP_OK;
}

esp_err_t esp_task_wdt_delete(TaskHandle_t task_handle) {
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    hil_lock();
    struct twdt_entry *entry = entry_of_task_locked(task_handle ? task_handle : xTaskGetCurrentTaskHandle());
    hil_unlock();
    return delete_entry(entry, "task not found");
}

esp_err_t esp_task_wdt_delete_user(esp_task_wdt_user_handle_t user_handle) {
    if (!user_handle) {
        ESP_LOGE(TAG, "%s(%d): Invalid arguments", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    return delete_entry((struct twdt_entry *)user_handle, "user not found");
}

esp_err_t esp_task_wdt_status(TaskHandle_t task_handle) {
    if (!initialized(__func__)) return ESP_ERR_INVALID_STATE;
    hil_lock();
    bool found = entry_of_task_locked(task_handle ? task_handle : xTaskGetCurrentTaskHandle()) != NULL;
    hil_unlock();
    return found ? ESP_OK : ESP_ERR_NOT_FOUND;
}

/* CONFIG_ESP_TASK_WDT_INIT: ESP-IDF's start-up initialises the watchdog before app_main. */
void hil_task_wdt_startup(void) {
#if CONFIG_ESP_TASK_WDT_INIT
    const esp_task_wdt_config_t config = {
        .timeout_ms = CONFIG_ESP_TASK_WDT_TIMEOUT_S * 1000,
        .idle_core_mask = 0,
#if CONFIG_ESP_TASK_WDT_PANIC
        .trigger_panic = true,
#endif
    };
    esp_task_wdt_init(&config);
#endif
}
