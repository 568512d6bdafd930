/* FreeRTOS software timers (freertos/timers.h) as FreeRTOS 10.5.1's timers.c, the kernel of ESP-IDF
 * 5.2, runs them: every API call is a command sent to the timer service task ("Tmr Svc", priority
 * CONFIG_FREERTOS_TIMER_TASK_PRIORITY) through a queue of CONFIG_FREERTOS_TIMER_QUEUE_LENGTH
 * commands; the task keeps the active timers in expiry order, blocks on the queue until the first
 * one expires, processes one expired timer per turn and then every queued command. So a timer
 * started at tick T with period P expires at T + P, the tick of the call (not of the processing);
 * an auto-reload timer's next expiry is its last expiry + P (drift-free, missed periods are called
 * back at once); xTimerIsTimerActive says what the service task has processed so far.
 *
 * Ticks are counted in 64 bits here, so FreeRTOS's two lists for the tick count's overflow are one.
 * The service task and the queue are made by the first timer (FreeRTOS makes the task when the
 * scheduler starts), so apps without timers have no extra task. Waits use the clock the app runs
 * on: the virtual clock's timeouts end exactly at the tick boundary. */
#include <stdio.h>
#include <stdlib.h>
#include "hil_kernel.h"
#include "freertos/queue.h"
#include "freertos/timers.h"

#ifndef CONFIG_FREERTOS_TIMER_TASK_PRIORITY
#define CONFIG_FREERTOS_TIMER_TASK_PRIORITY 1
#endif
#ifndef CONFIG_FREERTOS_TIMER_QUEUE_LENGTH
#define CONFIG_FREERTOS_TIMER_QUEUE_LENGTH 10
#endif
#ifndef CONFIG_FREERTOS_TIMER_SERVICE_TASK_NAME
#define CONFIG_FREERTOS_TIMER_SERVICE_TASK_NAME "Tmr Svc"
#endif
#ifndef CONFIG_FREERTOS_TIMER_TASK_STACK_DEPTH
#define CONFIG_FREERTOS_TIMER_TASK_STACK_DEPTH 2048
#endif

#define TICK_NS (1000000000ull / configTICK_RATE_HZ)

struct tmrTimerControl {
    const char *name;
    TickType_t period;
    void *id;
    TimerCallbackFunction_t callback;
    bool active, auto_reload, is_static;
    bool listed;     /* in the active list */
    uint64_t expiry; /* absolute tick, while listed */
    struct tmrTimerControl *next;
};
_Static_assert(sizeof(struct tmrTimerControl) <= sizeof(StaticTimer_t), "StaticTimer_t too small");

/* A command to the service task (FreeRTOS's DaemonTaskMessage_t). */
struct command {
    BaseType_t id;
    TickType_t value;
    TimerHandle_t timer;
    PendedFunction_t function;
    void *param1;
    uint32_t param2;
};

static QueueHandle_t commands;
static TaskHandle_t service_task;
static struct tmrTimerControl *active; /* by expiry, equal expiries in insertion order */

static uint64_t now_ticks(void) { return hil_now_ns() / TICK_NS; }

/* A command's 32-bit tick as an absolute tick at or before now. */
static uint64_t absolute_tick(TickType_t tick) {
    uint64_t now = now_ticks();
    return now - (TickType_t)((TickType_t)now - tick);
}

static void list_remove(struct tmrTimerControl *t) {
    if (!t->listed) return;
    for (struct tmrTimerControl **p = &active; *p; p = &(*p)->next) {
        if (*p == t) {
            *p = t->next;
            break;
        }
    }
    t->listed = false;
}

static void list_insert(struct tmrTimerControl *t, uint64_t expiry) {
    t->expiry = expiry;
    struct tmrTimerControl **p = &active;
    while (*p && (*p)->expiry <= expiry) p = &(*p)->next;
    t->next = *p;
    *p = t;
    t->listed = true;
}

/* prvInsertTimerInActiveList with 64-bit ticks: true when `expiry` has already come (process now). */
static bool insert_active(struct tmrTimerControl *t, uint64_t expiry, uint64_t now) {
    if (expiry <= now) return true;
    list_insert(t, expiry);
    return false;
}

/* prvReloadTimer: the next expiry after `now`, calling back once for every period already past. */
static void reload(struct tmrTimerControl *t, uint64_t expired, uint64_t now) {
    while (insert_active(t, expired + t->period, now)) {
        expired += t->period;
        t->callback(t);
    }
}

/* prvProcessExpiredTimer: the head of the list has expired. */
static void process_expired(uint64_t now) {
    struct tmrTimerControl *t = active;
    list_remove(t);
    if (t->auto_reload) reload(t, t->expiry, now);
    else t->active = false;
    t->callback(t);
}

/* prvProcessReceivedCommands: every queued command, in order. */
static void process_commands(void) {
    struct command c;
    while (xQueueReceive(commands, &c, 0) == pdPASS) {
        if (c.id < 0) {
            c.function(c.param1, c.param2);
            continue;
        }
        struct tmrTimerControl *t = c.timer;
        list_remove(t);
        uint64_t now = now_ticks();
        switch (c.id) {
        case tmrCOMMAND_START:
        case tmrCOMMAND_START_FROM_ISR:
        case tmrCOMMAND_RESET:
        case tmrCOMMAND_RESET_FROM_ISR: {
            t->active = true;
            uint64_t issued = absolute_tick(c.value);
            if (insert_active(t, issued + t->period, now)) {
                /* it expired between the command and its processing */
                if (t->auto_reload) reload(t, issued + t->period, now);
                else t->active = false;
                t->callback(t);
            }
            break;
        }
        case tmrCOMMAND_STOP:
        case tmrCOMMAND_STOP_FROM_ISR: t->active = false; break;
        case tmrCOMMAND_CHANGE_PERIOD:
        case tmrCOMMAND_CHANGE_PERIOD_FROM_ISR:
            t->active = true;
            t->period = c.value;
            configASSERT(t->period > 0);
            (void)insert_active(t, now + t->period, now);
            break;
        case tmrCOMMAND_DELETE:
            if (t->is_static) t->active = false;
            else free(t);
            break;
        default: break;
        }
    }
}

static void service_task_main(void *arg) {
    (void)arg;
    for (;;) {
        uint64_t now = now_ticks();
        if (active && active->expiry <= now) process_expired(now);
        else hil_queue_wait_until(commands, active ? active->expiry * TICK_NS : HIL_FOREVER);
        process_commands();
    }
}

/* prvCheckForValidListAndQueue, and the service task FreeRTOS starts with the scheduler. */
static bool ensure_service(void) {
    if (service_task) return true;
    if (!commands) commands = xQueueCreate(CONFIG_FREERTOS_TIMER_QUEUE_LENGTH, sizeof(struct command));
    if (!commands) return false;
    return xTaskCreatePinnedToCore(service_task_main, CONFIG_FREERTOS_TIMER_SERVICE_TASK_NAME,
                                   CONFIG_FREERTOS_TIMER_TASK_STACK_DEPTH, NULL, CONFIG_FREERTOS_TIMER_TASK_PRIORITY,
                                   &service_task, 0) == pdPASS;
}

static TimerHandle_t init_timer(struct tmrTimerControl *t, const char *name, TickType_t period, BaseType_t auto_reload,
                                void *id, TimerCallbackFunction_t callback) {
    configASSERT(period > 0);
    if (!ensure_service()) return NULL;
    t->name = name;
    t->period = period;
    t->id = id;
    t->callback = callback;
    t->auto_reload = auto_reload != pdFALSE;
    return t;
}

TimerHandle_t xTimerCreate(const char *name, TickType_t period, BaseType_t auto_reload, void *id,
                           TimerCallbackFunction_t callback) {
    struct tmrTimerControl *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    if (!init_timer(t, name, period, auto_reload, id, callback)) {
        free(t);
        return NULL;
    }
    return t;
}

TimerHandle_t xTimerCreateStatic(const char *name, TickType_t period, BaseType_t auto_reload, void *id,
                                 TimerCallbackFunction_t callback, StaticTimer_t *buffer) {
    configASSERT(buffer);
    struct tmrTimerControl *t = (struct tmrTimerControl *)buffer;
    *t = (struct tmrTimerControl){.is_static = true};
    return init_timer(t, name, period, auto_reload, id, callback);
}

BaseType_t xTimerGenericCommand(TimerHandle_t timer, BaseType_t command, TickType_t value, BaseType_t *woken,
                                TickType_t ticks_to_wait) {
    configASSERT(timer);
    if (!commands) return pdFAIL;
    struct command c = {.id = command, .value = value, .timer = timer};
    if (command >= tmrFIRST_FROM_ISR_COMMAND) {
        if (woken) *woken = pdFALSE; /* the send below already gives the CPU to a higher-priority daemon */
        ticks_to_wait = 0;
    }
    return xQueueGenericSend(commands, &c, ticks_to_wait, queueSEND_TO_BACK);
}

BaseType_t xTimerPendFunctionCall(PendedFunction_t function, void *param1, uint32_t param2, TickType_t ticks_to_wait) {
    configASSERT(function);
    if (!ensure_service()) return pdFAIL;
    struct command c = {.id = tmrCOMMAND_EXECUTE_CALLBACK, .function = function, .param1 = param1, .param2 = param2};
    return xQueueGenericSend(commands, &c, ticks_to_wait, queueSEND_TO_BACK);
}

BaseType_t xTimerPendFunctionCallFromISR(PendedFunction_t function, void *param1, uint32_t param2, BaseType_t *woken) {
    configASSERT(function);
    if (woken) *woken = pdFALSE;
    if (!ensure_service()) return pdFAIL;
    struct command c = {
        .id = tmrCOMMAND_EXECUTE_CALLBACK_FROM_ISR, .function = function, .param1 = param1, .param2 = param2};
    return xQueueGenericSend(commands, &c, 0, queueSEND_TO_BACK);
}

BaseType_t xTimerIsTimerActive(TimerHandle_t timer) {
    configASSERT(timer);
    return timer->active ? pdTRUE : pdFALSE;
}

void *pvTimerGetTimerID(const TimerHandle_t timer) {
    configASSERT(timer);
    return timer->id;
}

void vTimerSetTimerID(TimerHandle_t timer, void *id) {
    configASSERT(timer);
    timer->id = id;
}

const char *pcTimerGetName(TimerHandle_t timer) {
    configASSERT(timer);
    return timer->name;
}

TickType_t xTimerGetPeriod(TimerHandle_t timer) {
    configASSERT(timer);
    return timer->period;
}

TickType_t xTimerGetExpiryTime(TimerHandle_t timer) {
    configASSERT(timer);
    return (TickType_t)timer->expiry;
}

void vTimerSetReloadMode(TimerHandle_t timer, BaseType_t auto_reload) {
    configASSERT(timer);
    timer->auto_reload = auto_reload != pdFALSE;
}

BaseType_t xTimerGetReloadMode(TimerHandle_t timer) {
    configASSERT(timer);
    return timer->auto_reload ? pdTRUE : pdFALSE;
}

UBaseType_t uxTimerGetReloadMode(TimerHandle_t timer) { return (UBaseType_t)xTimerGetReloadMode(timer); }

TaskHandle_t xTimerGetTimerDaemonTaskHandle(void) {
    configASSERT(service_task);
    return service_task;
}

BaseType_t xTimerGetStaticBuffer(TimerHandle_t timer, StaticTimer_t **buffer) {
    configASSERT(buffer);
    if (!timer->is_static) return pdFALSE;
    *buffer = (StaticTimer_t *)timer;
    return pdTRUE;
}
