/* FreeRTOS's task API (task.h) on the port's tasks: creation and deletion, delays, priorities,
 * the scheduler's suspension, direct-to-task notifications, and the task statistics of FreeRTOS
 * 10.5.1 (uxTaskGetSystemState, vTaskList, vTaskGetRunTimeStats). */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include "hil_task.h"

BaseType_t xTaskCreatePinnedToCore(TaskFunction_t code, const char *name, uint32_t stack_depth, void *param,
                                   UBaseType_t priority, TaskHandle_t *created, BaseType_t core) {
    (void)stack_depth;
    (void)core;
    hil_lock();
    struct tskTaskControlBlock *t = hil_task_create_locked(name, priority, code, param);
    if (!t) {
        hil_unlock();
        return errCOULD_NOT_ALLOCATE_REQUIRED_MEMORY;
    }
    if (created) *created = t;
    hil_preempt_locked();
    hil_unlock();
    return pdPASS;
}

BaseType_t xTaskCreate(TaskFunction_t code, const char *name, uint32_t stack_depth, void *param,
                       UBaseType_t priority, TaskHandle_t *created) {
    return xTaskCreatePinnedToCore(code, name, stack_depth, param, priority, created, tskNO_AFFINITY);
}

void vTaskDelete(TaskHandle_t task) {
    hil_lock();
    if (!task || task == hil_self) hil_task_exit_locked(hil_self);
    if (task->state != TASK_DEAD) {
        task->deleted = true;
        if (task->state == TASK_BLOCKED) hil_task_ready_locked(task);
        if (task->state == TASK_READY) pthread_cond_signal(&task->wake);
    }
    hil_unlock();
}

void vTaskDelay(TickType_t ticks) {
    hil_lock();
    if (ticks == 0 && hil_self) {
        hil_yield_locked();
    } else {
        hil_wait_locked(NULL, hil_ticks_deadline_ns(ticks));
    }
    hil_unlock();
}

BaseType_t xTaskDelayUntil(TickType_t *previous_wake, TickType_t increment) {
    TickType_t now = xTaskGetTickCount();
    TickType_t wake = *previous_wake + increment;
    *previous_wake = wake;
    /* Delay only when `wake` is still ahead of now (wrap-safe, like FreeRTOS). */
    if ((TickType_t)(wake - now) == 0 || (TickType_t)(wake - now) > 0x80000000u) return pdFALSE;
    hil_lock();
    hil_wait_locked(NULL, hil_tick_start_ns(wake));
    hil_unlock();
    return pdTRUE;
}

void vTaskDelayUntil(TickType_t *previous_wake, TickType_t increment) {
    (void)xTaskDelayUntil(previous_wake, increment);
}

TickType_t xTaskGetTickCount(void) { return hil_tick_now(); }
TickType_t xTaskGetTickCountFromISR(void) { return hil_tick_now(); }
TaskHandle_t xTaskGetCurrentTaskHandle(void) { return hil_self; }
char *pcTaskGetName(TaskHandle_t task) { return (task ? task : hil_self)->name; }
UBaseType_t uxTaskGetStackHighWaterMark(TaskHandle_t task) {
    (void)task;
    return HIL_STACK_HIGH_WATER_MARK;
}
BaseType_t xPortGetCoreID(void) { return 0; }

UBaseType_t uxTaskPriorityGet(TaskHandle_t task) {
    hil_lock();
    UBaseType_t p = (task ? task : hil_self)->priority;
    hil_unlock();
    return p;
}

void vTaskPrioritySet(TaskHandle_t task, UBaseType_t priority) {
    hil_lock();
    struct tskTaskControlBlock *t = task ? task : hil_self;
    t->priority = priority >= configMAX_PRIORITIES ? configMAX_PRIORITIES - 1 : priority;
    hil_preempt_locked();
    hil_unlock();
}

UBaseType_t uxTaskGetNumberOfTasks(void) {
    hil_lock();
    UBaseType_t n = (UBaseType_t)hil_live_tasks;
    hil_unlock();
    return n;
}

static eTaskState state_of(const struct tskTaskControlBlock *t);

eTaskState eTaskGetState(TaskHandle_t task) {
    hil_lock();
    eTaskState s = state_of(task);
    hil_unlock();
    return s;
}

/* ---- task statistics (FreeRTOS 10.5.1's uxTaskGetSystemState, vTaskList, vTaskGetRunTimeStats) ---- */

static eTaskState state_of(const struct tskTaskControlBlock *t) {
    switch (t->state) {
    case TASK_RUNNING: return eRunning;
    case TASK_READY: return eReady;
    case TASK_DEAD: return eDeleted;
    default: return eBlocked;
    }
}

/* The run-time counter in µs (portGET_RUN_TIME_COUNTER_VALUE is esp_timer_get_time in ESP-IDF). */
static configRUN_TIME_COUNTER_TYPE run_time_us(const struct tskTaskControlBlock *t, uint64_t now) {
    uint64_t ns = t->run_ns + (hil_running == t ? now - t->run_since : 0);
    return (configRUN_TIME_COUNTER_TYPE)(ns / 1000u);
}

UBaseType_t uxTaskGetSystemState(TaskStatus_t *status, UBaseType_t size, configRUN_TIME_COUNTER_TYPE *total) {
    hil_lock();
    uint64_t now = hil_now_ns();
    UBaseType_t n = 0;
    if ((UBaseType_t)hil_live_tasks <= size) {
        /* in creation order: the list holds the newest first */
        for (UBaseType_t number = 1;; number++) {
            struct tskTaskControlBlock *t = hil_tasks;
            while (t && t->number != number) t = t->next;
            if (!t) break;
            if (t->state == TASK_DEAD) continue;
            status[n++] = (TaskStatus_t){
                .xHandle = t,
                .pcTaskName = t->name,
                .xTaskNumber = t->number,
                .eCurrentState = state_of(t),
                .uxCurrentPriority = t->priority,
                .uxBasePriority = t->priority,
                .ulRunTimeCounter = run_time_us(t, now),
                .pxStackBase = NULL,
                .usStackHighWaterMark = HIL_STACK_HIGH_WATER_MARK,
                .xCoreID = 0,
            };
        }
        if (total) *total = (configRUN_TIME_COUNTER_TYPE)(now / 1000u);
    }
    hil_unlock();
    return n;
}

/* The name padded with spaces to configMAX_TASK_NAME_LEN - 1, as prvWriteNameToBuffer. */
static char *write_name(char *out, const char *name) {
    int n = sprintf(out, "%s", name);
    while (n < configMAX_TASK_NAME_LEN - 1) out[n++] = ' ';
    out[n] = '\0';
    return out + n;
}

void vTaskList(char *buffer) {
    static const char state_chars[] = {[eRunning] = 'X', [eReady] = 'R', [eBlocked] = 'B', [eSuspended] = 'S', [eDeleted] = 'D'};
    UBaseType_t size = uxTaskGetNumberOfTasks() + 4;
    TaskStatus_t *all = calloc(size, sizeof *all);
    *buffer = '\0';
    if (!all) return;
    UBaseType_t n = uxTaskGetSystemState(all, size, NULL);
    for (UBaseType_t i = 0; i < n; i++) {
        buffer = write_name(buffer, all[i].pcTaskName);
        buffer += sprintf(buffer, "\t%c\t%u\t%u\t%u\t%d\r\n", state_chars[all[i].eCurrentState],
                          (unsigned)all[i].uxCurrentPriority, (unsigned)all[i].usStackHighWaterMark,
                          (unsigned)all[i].xTaskNumber, (int)all[i].xCoreID);
    }
    free(all);
}

void vTaskGetRunTimeStats(char *buffer) {
    UBaseType_t size = uxTaskGetNumberOfTasks() + 4;
    TaskStatus_t *all = calloc(size, sizeof *all);
    *buffer = '\0';
    if (!all) return;
    configRUN_TIME_COUNTER_TYPE total = 0;
    UBaseType_t n = uxTaskGetSystemState(all, size, &total);
    total /= 100u; /* for percentages */
    for (UBaseType_t i = 0; total > 0 && i < n; i++) {
        configRUN_TIME_COUNTER_TYPE percent = all[i].ulRunTimeCounter / total;
        buffer = write_name(buffer, all[i].pcTaskName);
        if (percent > 0)
            buffer += sprintf(buffer, "\t%u\t\t%u%%\r\n", (unsigned)all[i].ulRunTimeCounter, (unsigned)percent);
        else
            buffer += sprintf(buffer, "\t%u\t\t<1%%\r\n", (unsigned)all[i].ulRunTimeCounter);
    }
    free(all);
}

configRUN_TIME_COUNTER_TYPE ulTaskGetIdleRunTimeCounter(void) { return 0; }

configRUN_TIME_COUNTER_TYPE ulTaskGetRunTimeCounter(TaskHandle_t task) {
    hil_lock();
    configRUN_TIME_COUNTER_TYPE v = run_time_us(task ? task : hil_self, hil_now_ns());
    hil_unlock();
    return v;
}

/* The token already excludes other tasks; suspending only defers preemption. */
void vTaskSuspendAll(void) {
    hil_lock();
    hil_suspend_depth++;
    hil_unlock();
}

BaseType_t xTaskResumeAll(void) {
    hil_lock();
    if (hil_suspend_depth > 0) hil_suspend_depth--;
    hil_preempt_locked();
    hil_unlock();
    return pdFALSE;
}

void hil_task_yield(void) {
    if (!hil_self) return;
    hil_lock();
    hil_yield_locked();
    hil_unlock();
}

/* ---- task notifications ---- */

BaseType_t xTaskGenericNotify(TaskHandle_t task, uint32_t value, eNotifyAction action, uint32_t *previous) {
    BaseType_t result = pdPASS;
    hil_lock();
    if (previous) *previous = task->notify_value;
    switch (action) {
    case eSetBits: task->notify_value |= value; break;
    case eIncrement: task->notify_value++; break;
    case eSetValueWithOverwrite: task->notify_value = value; break;
    case eSetValueWithoutOverwrite:
        if (task->notify_pending) result = pdFAIL;
        else task->notify_value = value;
        break;
    case eNoAction: break;
    }
    task->notify_pending = true;
    hil_ready_waiters_locked(&task->notify_value);
    hil_preempt_locked();
    hil_unlock();
    return result;
}

BaseType_t xTaskNotifyWait(uint32_t clear_on_entry, uint32_t clear_on_exit, uint32_t *value, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    hil_lock();
    if (!hil_self->notify_pending) hil_self->notify_value &= ~clear_on_entry;
    while (!hil_self->notify_pending && ticks != 0 && hil_wait_locked(&hil_self->notify_value, deadline)) {
    }
    BaseType_t got = hil_self->notify_pending ? pdTRUE : pdFALSE;
    if (value) *value = hil_self->notify_value;
    if (got) {
        hil_self->notify_value &= ~clear_on_exit;
        hil_self->notify_pending = false;
    }
    hil_unlock();
    return got;
}

uint32_t ulTaskNotifyTake(BaseType_t clear_on_exit, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    hil_lock();
    while (hil_self->notify_value == 0 && ticks != 0 && hil_wait_locked(&hil_self->notify_value, deadline)) {
    }
    uint32_t v = hil_self->notify_value;
    if (v != 0) hil_self->notify_value = clear_on_exit ? 0 : v - 1;
    hil_self->notify_pending = false;
    hil_unlock();
    return v;
}

