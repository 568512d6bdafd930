/* FreeRTOS on pthreads: every task is a thread, and a single CPU token makes them run one at a
 * time like on one core. The highest-priority ready task holds the token; a task gives it up only
 * at a blocking point (delays, queue/semaphore/event-group waits, UART reads, blocking socket
 * calls) or when it readies a task of higher priority. One global lock guards all of it.
 *
 * Two clocks. On the real clock, time is CLOCK_MONOTONIC and each blocked thread waits out its own
 * timeout. On the virtual clock (HIL_VCLOCK_FD, see vlink.c) time is the rig's: it stands still
 * while any task is ready, and when every task is blocked the scheduler hands the rig the earliest
 * timeout, lets it deliver what happens next (UART bytes, socket data) and move the clock, then
 * readies everything due at the new instant at once, so the highest-priority task runs first. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hil_internal.h"
#include "freertos/event_groups.h"
#include "freertos/queue.h"
#include "freertos/semphr.h"

enum task_state { TASK_READY, TASK_RUNNING, TASK_BLOCKED, TASK_IN_OS, TASK_DEAD };

struct tskTaskControlBlock {
    char name[configMAX_TASK_NAME_LEN];
    UBaseType_t priority;
    TaskFunction_t code;
    void *param;
    enum task_state state;
    uint64_t ready_seq; /* FIFO among ready tasks of equal priority */
    pthread_cond_t wake;
    const void *waiting_on; /* object a BLOCKED task waits on (NULL: a delay) */
    uint64_t deadline_ns;   /* when a BLOCKED task times out (run time), if has_deadline */
    uint64_t block_seq;     /* order of blocking: FIFO among equal timeouts */
    bool has_deadline, timed_out;
    bool deleted;           /* vTaskDelete from another task: exit at the next blocking point */
    /* event-group wait, satisfied atomically by the setter like in FreeRTOS */
    EventBits_t wait_bits;
    bool wait_all, wait_clear, wait_satisfied;
    EventBits_t wait_result;
    /* direct-to-task notification */
    uint32_t notify_value;
    bool notify_pending;
    /* real clock, TASK_IN_OS: the descriptors its OS call waits for */
    struct pollfd os_waits[HIL_OS_FDS];
    size_t os_nwaits;
    bool os_returned; /* its OS call has returned; the thread is on its way to the lock (atomic) */
    UBaseType_t number;          /* xTaskNumber: creation order, from 1 */
    uint64_t run_ns, run_since;  /* run-time counter: time holding the CPU token (the app's clock) */
    struct tskTaskControlBlock *next;
};

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t all_done = PTHREAD_COND_INITIALIZER;
static struct tskTaskControlBlock *tasks;   /* every task ever created */
static struct tskTaskControlBlock *running; /* holder of the CPU token */
static uint64_t ready_counter, block_counter;
static int live_tasks;
static int suspend_depth;
static uint64_t start_ns;
static uint64_t virtual_now_ns; /* the rig's clock; moves only while no task runs */
static bool in_idle;            /* the virtual clock's idle exchange is under way */
static __thread struct tskTaskControlBlock *self;

int __real_clock_gettime(clockid_t clock, struct timespec *ts);

static uint64_t mono_ns(void) {
    struct timespec ts;
    __real_clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000000ull + (uint64_t)ts.tv_nsec;
}

uint64_t hil_now_ns(void) {
    if (hil_virtual) return __atomic_load_n(&virtual_now_ns, __ATOMIC_ACQUIRE);
    return mono_ns() - start_ns;
}

#define TICK_NS (1000000000ull / configTICK_RATE_HZ)
/* Real clock: how long a dispatch waits, at most, for woken higher-priority threads to come back
 * (past it the CPU goes to the best ready task anyway: a host so loaded that a thread takes this
 * long to run is late by that much whatever we do). */
#define SETTLE_LIMIT_NS (20ull * 1000000ull)

static TickType_t tick_now(void) { return (TickType_t)(hil_now_ns() / TICK_NS); }

static void ns_to_timespec(uint64_t ns, struct timespec *ts) {
    ts->tv_sec = (time_t)(ns / 1000000000ull);
    ts->tv_nsec = (long)(ns % 1000000000ull);
}

/* The run time at which tick count `tick` (which may have wrapped) begins. */
static uint64_t tick_start_ns(TickType_t tick) {
    uint64_t now_ticks = hil_now_ns() / TICK_NS;
    uint64_t base = now_ticks & ~0xffffffffull;
    uint64_t abs_tick = base | tick;
    if (abs_tick + 0x80000000ull < now_ticks) abs_tick += 0x100000000ull;
    return abs_tick * TICK_NS;
}

uint64_t hil_ticks_deadline_ns(TickType_t ticks) {
    if (ticks == portMAX_DELAY) return HIL_FOREVER;
    return tick_start_ns(tick_now() + ticks);
}

bool hil_tick_deadline(TickType_t ticks, struct timespec *deadline) {
    if (ticks == portMAX_DELAY) return false;
    ns_to_timespec(start_ns + hil_ticks_deadline_ns(ticks), deadline);
    return true;
}

bool hil_time_left(const struct timespec *deadline, struct timespec *left) {
    uint64_t d = (uint64_t)deadline->tv_sec * 1000000000ull + (uint64_t)deadline->tv_nsec;
    uint64_t now = mono_ns();
    if (d <= now) return false;
    ns_to_timespec(d - now, left);
    return true;
}

static void cond_init_monotonic(pthread_cond_t *cond) {
    pthread_condattr_t attr;
    pthread_condattr_init(&attr);
    pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
    pthread_cond_init(cond, &attr);
    pthread_condattr_destroy(&attr);
}

/* ---- the CPU token (all with `lock` held) ---- */

static struct tskTaskControlBlock *highest_ready(void) {
    struct tskTaskControlBlock *best = NULL;
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next) {
        if (t->state != TASK_READY) continue;
        if (!best || t->priority > best->priority ||
            (t->priority == best->priority && t->ready_seq < best->ready_seq))
            best = t;
    }
    return best;
}

static void virtual_idle(void);
static void expire_timeouts(void);

/* Real clock: whether a task of priority above `priority` sits in an OS call whose descriptor is
 * ready already, i.e. it has been woken (by a UART byte, a socket reply) and its thread is on its
 * way back for the CPU. On one core it would be ready now, ahead of the lower-priority task. */
static bool woken_in_os_above(UBaseType_t priority) {
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next) {
        if (t->state != TASK_IN_OS || t->priority <= priority) continue;
        if (__atomic_load_n(&t->os_returned, __ATOMIC_ACQUIRE)) return true;
        if (t->os_nwaits == 0) continue;
        struct pollfd look[HIL_OS_FDS];
        memcpy(look, t->os_waits, t->os_nwaits * sizeof look[0]);
        if (__real_poll(look, t->os_nwaits, 0) <= 0) continue;
        for (size_t i = 0; i < t->os_nwaits; i++)
            if (look[i].revents & look[i].events) return true;
    }
    return false;
}

/* Real clock: whether a UART line thread is about to deliver bytes (an interrupt on its way) that
 * may wake a task of priority above `priority` blocked in the driver. */
static bool interrupt_due_above(UBaseType_t priority) {
    if (!self) return false; /* the caller is the line thread itself, after its interrupt */
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->priority > priority) return hil_uart_rx_pending();
    return false;
}

static pthread_cond_t settled; /* broadcast whenever a task becomes ready (real clock) */
static bool settled_ready;

static void dispatch(void) {
    uint64_t settle_until = 0;
    while (!running) {
        /* like the tick interrupt, and before any choice: timeouts that are due count as woken,
         * even when their own thread has not run yet */
        if (!hil_virtual) expire_timeouts();
        struct tskTaskControlBlock *t = highest_ready();
        if (t && !hil_virtual && (woken_in_os_above(t->priority) || interrupt_due_above(t->priority))) {
            /* a thread on its way into the OS leaves the choice to the woken ones: each of them
             * dispatches when it comes back (and it may be one of them itself), as the line thread
             * does after its interrupt */
            if (self && self->state == TASK_IN_OS) return;
            uint64_t now = mono_ns();
            if (!settle_until) settle_until = now + SETTLE_LIMIT_NS;
            if (now < settle_until) {
                if (!settled_ready) {
                    cond_init_monotonic(&settled);
                    settled_ready = true;
                }
                uint64_t until = now + 1000000ull < settle_until ? now + 1000000ull : settle_until;
                struct timespec ts;
                ns_to_timespec(until, &ts);
                pthread_cond_timedwait(&settled, &lock, &ts);
                continue;
            }
        }
        if (t) {
            t->state = TASK_RUNNING;
            running = t;
            t->run_since = hil_now_ns();
            pthread_cond_signal(&t->wake);
            return;
        }
        /* one core with nothing to run: on the virtual clock, time moves on */
        if (!hil_virtual || in_idle || live_tasks == 0) return;
        virtual_idle();
    }
}

static void make_ready(struct tskTaskControlBlock *t) {
    t->state = TASK_READY;
    t->waiting_on = NULL;
    t->os_nwaits = 0;
    t->ready_seq = ++ready_counter;
    if (settled_ready) pthread_cond_broadcast(&settled);
}

static void release_token(struct tskTaskControlBlock *t) {
    if (running == t) {
        t->run_ns += hil_now_ns() - t->run_since;
        running = NULL;
    }
    dispatch();
}

static void task_exit_locked(struct tskTaskControlBlock *t) __attribute__((noreturn));

/* Waits (as READY) until the token is handed to `t`. On the real clock the wait looks again every
 * SETTLE_LIMIT_NS, in case a dispatch left the choice to a woken thread that never came back. */
static void wait_for_token(struct tskTaskControlBlock *t) {
    dispatch();
    while (running != t) {
        if (hil_virtual) {
            pthread_cond_wait(&t->wake, &lock);
            continue;
        }
        struct timespec ts;
        ns_to_timespec(mono_ns() + SETTLE_LIMIT_NS, &ts);
        if (pthread_cond_timedwait(&t->wake, &lock, &ts) == ETIMEDOUT && !running) dispatch();
    }
    if (t->deleted) task_exit_locked(t);
}

static void acquire_token(struct tskTaskControlBlock *t) {
    make_ready(t);
    wait_for_token(t);
}

/* Gives the token to a ready task of higher priority, FreeRTOS's preemption on readying. */
static void preempt_if_higher_ready(void) {
    struct tskTaskControlBlock *t = highest_ready();
    if (self && running == self && t && t->priority > self->priority && suspend_depth == 0) {
        release_token(self);
        acquire_token(self);
    }
}

/* The blocked task with a timeout due by `now` that timed out first (then blocked first). */
static struct tskTaskControlBlock *first_expired(uint64_t now) {
    struct tskTaskControlBlock *best = NULL;
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next) {
        if (t->state != TASK_BLOCKED || !t->has_deadline || t->deadline_ns > now) continue;
        if (!best || t->deadline_ns < best->deadline_ns ||
            (t->deadline_ns == best->deadline_ns && t->block_seq < best->block_seq))
            best = t;
    }
    return best;
}

/* Like the tick interrupt: every blocked task whose timeout has come becomes ready at once (in
 * the order of their timeouts), so the highest-priority one runs first whichever thread woke first. */
static void expire_timeouts(void) {
    uint64_t now = hil_now_ns();
    struct tskTaskControlBlock *t;
    while ((t = first_expired(now))) {
        make_ready(t);
        t->timed_out = true;
    }
}

/* The earliest timeout of a blocked task, or HIL_FOREVER. */
static uint64_t next_timeout(void) {
    uint64_t next = HIL_FOREVER;
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->has_deadline && t->deadline_ns < next) next = t->deadline_ns;
    return next;
}

/* Every task is blocked: the rig delivers what happens up to the next instant and moves the clock
 * there (vlink.c); then the timeouts due by then expire. */
static void virtual_idle(void) {
    in_idle = true;
    uint64_t now = hil_vlink_idle_locked(next_timeout());
    if (now > virtual_now_ns) __atomic_store_n(&virtual_now_ns, now, __ATOMIC_RELEASE);
    expire_timeouts();
    in_idle = false;
}

/* Blocks the running task on `object` (NULL: pure delay) until woken or `deadline_ns` (run time;
 * HIL_FOREVER: no timeout). Returns false on timeout. The token is held again on return. */
static bool block_on(const void *object, uint64_t deadline_ns) {
    struct tskTaskControlBlock *t = self;
    bool finite = deadline_ns != HIL_FOREVER;
    struct timespec deadline;
    if (finite) ns_to_timespec(start_ns + deadline_ns, &deadline);
    if (!t) { /* a thread the app made itself: no token to give up, just wait out the time */
        if (hil_virtual) return false; /* it cannot wait on the rig's clock */
        pthread_mutex_unlock(&lock);
        if (finite) clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, NULL);
        pthread_mutex_lock(&lock);
        return false;
    }
    t->state = TASK_BLOCKED;
    t->waiting_on = object;
    t->has_deadline = finite;
    t->timed_out = false;
    t->deadline_ns = deadline_ns;
    t->block_seq = ++block_counter;
    release_token(t);
    while (t->state == TASK_BLOCKED) {
        /* on the virtual clock, timeouts expire in virtual_idle(), never on the host's clock */
        int rc = finite && !hil_virtual ? pthread_cond_timedwait(&t->wake, &lock, &deadline)
                                        : pthread_cond_wait(&t->wake, &lock);
        if (rc == ETIMEDOUT && t->state == TASK_BLOCKED) expire_timeouts();
    }
    wait_for_token(t);
    return !t->timed_out;
}

void hil_lock(void) { pthread_mutex_lock(&lock); }
void hil_unlock(void) { pthread_mutex_unlock(&lock); }
bool hil_wait_locked(const void *object, uint64_t deadline_ns) { return block_on(object, deadline_ns); }

static void wake_waiters(const void *object) {
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->waiting_on == object) make_ready(t);
}

void hil_wake_locked(const void *object) {
    wake_waiters(object);
    preempt_if_higher_ready();
}

void hil_ready_waiters_locked(const void *object) { wake_waiters(object); }

void hil_isr_exit_locked(void) {
    /* the CPU was idle: the woken task gets it now (a running task keeps it until it blocks) */
    if (!running && !hil_virtual) dispatch();
}

static void task_exit_locked(struct tskTaskControlBlock *t) {
    t->state = TASK_DEAD;
    live_tasks--;
    if (live_tasks == 0) pthread_cond_broadcast(&all_done);
    release_token(t);
    if (t->code == NULL) { /* the main task: its thread keeps the process alive */
        while (live_tasks > 0) pthread_cond_wait(&all_done, &lock);
        pthread_mutex_unlock(&lock);
        fflush(stdout);
        exit(0);
    }
    pthread_mutex_unlock(&lock);
    pthread_exit(NULL);
}

bool hil_os_enter_waiting(const struct pollfd *fds, size_t n) {
    /* on the virtual clock a host call takes no time: the task keeps the CPU */
    if (!self || hil_virtual) return false;
    if (n > 0) {
        /* what the call waits for is there already: it will not block, so the task keeps the CPU
         * (as on the chip, where a read of data at hand is no scheduling point) */
        struct pollfd look[HIL_OS_FDS];
        size_t k = n < HIL_OS_FDS ? n : HIL_OS_FDS;
        for (size_t i = 0; i < k; i++) look[i] = (struct pollfd){.fd = fds[i].fd, .events = fds[i].events};
        if (__real_poll(look, k, 0) > 0)
            for (size_t i = 0; i < k; i++)
                if (look[i].revents & look[i].events) return false;
    }
    pthread_mutex_lock(&lock);
    bool held = running == self;
    if (held) {
        self->state = TASK_IN_OS;
        __atomic_store_n(&self->os_returned, false, __ATOMIC_RELEASE);
        self->os_nwaits = n < HIL_OS_FDS ? n : HIL_OS_FDS;
        for (size_t i = 0; i < self->os_nwaits; i++)
            self->os_waits[i] = (struct pollfd){.fd = fds[i].fd, .events = fds[i].events};
        release_token(self);
    }
    pthread_mutex_unlock(&lock);
    return held;
}

bool hil_os_enter(void) { return hil_os_enter_waiting(NULL, 0); }

void hil_os_returned(void) {
    if (self) __atomic_store_n(&self->os_returned, true, __ATOMIC_RELEASE);
}

void hil_os_leave(bool released) {
    if (!released) return;
    /* seen by dispatches before this thread gets the lock: it is ready from now on */
    __atomic_store_n(&self->os_returned, true, __ATOMIC_RELEASE);
    pthread_mutex_lock(&lock);
    acquire_token(self);
    pthread_mutex_unlock(&lock);
}

const char *hil_current_task_name(void) { return self ? self->name : "?"; }

/* ---- tasks ---- */

static struct tskTaskControlBlock *new_task(const char *name, UBaseType_t priority) {
    struct tskTaskControlBlock *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    snprintf(t->name, sizeof t->name, "%s", name ? name : "");
    t->priority = priority >= configMAX_PRIORITIES ? configMAX_PRIORITIES - 1 : priority;
    cond_init_monotonic(&t->wake);
    static UBaseType_t task_counter;
    t->number = ++task_counter;
    t->next = tasks;
    tasks = t;
    live_tasks++;
    return t;
}

void hil_sched_init(void) {
    start_ns = mono_ns();
    pthread_mutex_lock(&lock);
    self = new_task("main", 1);
    pthread_setname_np(pthread_self(), "main");
    acquire_token(self);
    pthread_mutex_unlock(&lock);
}

void hil_main_task_done(void) {
    pthread_mutex_lock(&lock);
    task_exit_locked(self);
}

static void *task_thread(void *arg) {
    struct tskTaskControlBlock *t = arg;
    self = t;
    /* the thread carries the task's name, so the rig can name a task that never blocks */
    char name[16];
    snprintf(name, sizeof name, "%s", t->name);
    pthread_setname_np(pthread_self(), name);
    pthread_mutex_lock(&lock);
    wait_for_token(t);
    pthread_mutex_unlock(&lock);
    t->code(t->param);
    hil_log('E', "FreeRTOS", "FreeRTOS Task \"%s\" should not return, Aborting now!", t->name);
    abort();
}

BaseType_t xTaskCreatePinnedToCore(TaskFunction_t code, const char *name, uint32_t stack_depth, void *param,
                                   UBaseType_t priority, TaskHandle_t *created, BaseType_t core) {
    (void)stack_depth;
    (void)core;
    pthread_mutex_lock(&lock);
    struct tskTaskControlBlock *t = new_task(name, priority);
    if (!t) {
        pthread_mutex_unlock(&lock);
        return errCOULD_NOT_ALLOCATE_REQUIRED_MEMORY;
    }
    t->code = code;
    t->param = param;
    make_ready(t);
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    pthread_attr_setstacksize(&attr, 1024 * 1024);
    pthread_t thread;
    int rc = pthread_create(&thread, &attr, task_thread, t);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        t->state = TASK_DEAD;
        live_tasks--;
        pthread_mutex_unlock(&lock);
        return errCOULD_NOT_ALLOCATE_REQUIRED_MEMORY;
    }
    if (created) *created = t;
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return pdPASS;
}

BaseType_t xTaskCreate(TaskFunction_t code, const char *name, uint32_t stack_depth, void *param,
                       UBaseType_t priority, TaskHandle_t *created) {
    return xTaskCreatePinnedToCore(code, name, stack_depth, param, priority, created, tskNO_AFFINITY);
}

void vTaskDelete(TaskHandle_t task) {
    pthread_mutex_lock(&lock);
    if (!task || task == self) task_exit_locked(self);
    if (task->state != TASK_DEAD) {
        task->deleted = true;
        if (task->state == TASK_BLOCKED) make_ready(task);
        if (task->state == TASK_READY) pthread_cond_signal(&task->wake);
    }
    pthread_mutex_unlock(&lock);
}

void vTaskDelay(TickType_t ticks) {
    pthread_mutex_lock(&lock);
    if (ticks == 0 && self) {
        release_token(self);
        acquire_token(self);
    } else {
        block_on(NULL, hil_ticks_deadline_ns(ticks));
    }
    pthread_mutex_unlock(&lock);
}

BaseType_t xTaskDelayUntil(TickType_t *previous_wake, TickType_t increment) {
    TickType_t now = xTaskGetTickCount();
    TickType_t wake = *previous_wake + increment;
    *previous_wake = wake;
    /* Delay only when `wake` is still ahead of now (wrap-safe, like FreeRTOS). */
    if ((TickType_t)(wake - now) == 0 || (TickType_t)(wake - now) > 0x80000000u) return pdFALSE;
    pthread_mutex_lock(&lock);
    block_on(NULL, tick_start_ns(wake));
    pthread_mutex_unlock(&lock);
    return pdTRUE;
}

void vTaskDelayUntil(TickType_t *previous_wake, TickType_t increment) {
    (void)xTaskDelayUntil(previous_wake, increment);
}

TickType_t xTaskGetTickCount(void) { return tick_now(); }
TickType_t xTaskGetTickCountFromISR(void) { return tick_now(); }
TaskHandle_t xTaskGetCurrentTaskHandle(void) { return self; }
char *pcTaskGetName(TaskHandle_t task) { return (task ? task : self)->name; }
UBaseType_t uxTaskGetStackHighWaterMark(TaskHandle_t task) {
    (void)task;
    return HIL_STACK_HIGH_WATER_MARK;
}
BaseType_t xPortGetCoreID(void) { return 0; }

UBaseType_t uxTaskPriorityGet(TaskHandle_t task) {
    pthread_mutex_lock(&lock);
    UBaseType_t p = (task ? task : self)->priority;
    pthread_mutex_unlock(&lock);
    return p;
}

void vTaskPrioritySet(TaskHandle_t task, UBaseType_t priority) {
    pthread_mutex_lock(&lock);
    struct tskTaskControlBlock *t = task ? task : self;
    t->priority = priority >= configMAX_PRIORITIES ? configMAX_PRIORITIES - 1 : priority;
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
}

UBaseType_t uxTaskGetNumberOfTasks(void) {
    pthread_mutex_lock(&lock);
    UBaseType_t n = (UBaseType_t)live_tasks;
    pthread_mutex_unlock(&lock);
    return n;
}

static eTaskState state_of(const struct tskTaskControlBlock *t);

eTaskState eTaskGetState(TaskHandle_t task) {
    pthread_mutex_lock(&lock);
    eTaskState s = state_of(task);
    pthread_mutex_unlock(&lock);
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
    uint64_t ns = t->run_ns + (running == t ? now - t->run_since : 0);
    return (configRUN_TIME_COUNTER_TYPE)(ns / 1000u);
}

UBaseType_t uxTaskGetSystemState(TaskStatus_t *status, UBaseType_t size, configRUN_TIME_COUNTER_TYPE *total) {
    pthread_mutex_lock(&lock);
    uint64_t now = hil_now_ns();
    UBaseType_t n = 0;
    if ((UBaseType_t)live_tasks <= size) {
        /* in creation order: the list holds the newest first */
        for (UBaseType_t number = 1;; number++) {
            struct tskTaskControlBlock *t = tasks;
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
    pthread_mutex_unlock(&lock);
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
    pthread_mutex_lock(&lock);
    configRUN_TIME_COUNTER_TYPE v = run_time_us(task ? task : self, hil_now_ns());
    pthread_mutex_unlock(&lock);
    return v;
}

/* The token already excludes other tasks; suspending only defers preemption. */
void vTaskSuspendAll(void) {
    pthread_mutex_lock(&lock);
    suspend_depth++;
    pthread_mutex_unlock(&lock);
}

BaseType_t xTaskResumeAll(void) {
    pthread_mutex_lock(&lock);
    if (suspend_depth > 0) suspend_depth--;
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return pdFALSE;
}

void hil_task_yield(void) {
    if (!self) return;
    pthread_mutex_lock(&lock);
    release_token(self);
    acquire_token(self);
    pthread_mutex_unlock(&lock);
}

/* ---- task notifications ---- */

BaseType_t xTaskGenericNotify(TaskHandle_t task, uint32_t value, eNotifyAction action, uint32_t *previous) {
    BaseType_t result = pdPASS;
    pthread_mutex_lock(&lock);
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
    wake_waiters(&task->notify_value);
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return result;
}

BaseType_t xTaskNotifyWait(uint32_t clear_on_entry, uint32_t clear_on_exit, uint32_t *value, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    pthread_mutex_lock(&lock);
    if (!self->notify_pending) self->notify_value &= ~clear_on_entry;
    while (!self->notify_pending && ticks != 0 && block_on(&self->notify_value, deadline)) {
    }
    BaseType_t got = self->notify_pending ? pdTRUE : pdFALSE;
    if (value) *value = self->notify_value;
    if (got) {
        self->notify_value &= ~clear_on_exit;
        self->notify_pending = false;
    }
    pthread_mutex_unlock(&lock);
    return got;
}

uint32_t ulTaskNotifyTake(BaseType_t clear_on_exit, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    pthread_mutex_lock(&lock);
    while (self->notify_value == 0 && ticks != 0 && block_on(&self->notify_value, deadline)) {
    }
    uint32_t v = self->notify_value;
    if (v != 0) self->notify_value = clear_on_exit ? 0 : v - 1;
    self->notify_pending = false;
    pthread_mutex_unlock(&lock);
    return v;
}

/* ---- queues, semaphores, mutexes ---- */

struct QueueDefinition {
    UBaseType_t length, item_size;
    UBaseType_t count, head; /* ring of `length` items starting at `head` */
    uint8_t *storage;
    int kind; /* -1: queue; else HIL_SEM_* */
    struct tskTaskControlBlock *holder;
    UBaseType_t recursion;
    /* waiters block on &q->count (data or tokens) or &q->head (space) */
};

static QueueHandle_t queue_new(UBaseType_t length, UBaseType_t item_size, int kind) {
    struct QueueDefinition *q = calloc(1, sizeof *q);
    if (!q) return NULL;
    q->length = length;
    q->item_size = item_size;
    q->kind = kind;
    if (item_size > 0) {
        q->storage = calloc(length, item_size);
        if (!q->storage) {
            free(q);
            return NULL;
        }
    }
    return q;
}

QueueHandle_t xQueueCreate(UBaseType_t length, UBaseType_t item_size) {
    if (length == 0) return NULL;
    return queue_new(length, item_size, -1);
}

void vQueueDelete(QueueHandle_t q) {
    if (!q) return;
    free(q->storage);
    free(q);
}

static void queue_put(QueueHandle_t q, const void *item, BaseType_t position) {
    if (position == queueOVERWRITE && q->count == q->length) q->count = 0;
    if (q->item_size > 0) {
        UBaseType_t slot;
        if (position == queueSEND_TO_FRONT) {
            q->head = (q->head + q->length - 1) % q->length;
            slot = q->head;
        } else {
            slot = (q->head + q->count) % q->length;
        }
        memcpy(q->storage + (size_t)slot * q->item_size, item, q->item_size);
    }
    q->count++;
    wake_waiters(&q->count);
}

BaseType_t xQueueGenericSend(QueueHandle_t q, const void *item, TickType_t ticks, BaseType_t position) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    BaseType_t sent = pdFALSE;
    pthread_mutex_lock(&lock);
    for (;;) {
        if (q->count < q->length || position == queueOVERWRITE) {
            queue_put(q, item, position);
            sent = pdTRUE;
            break;
        }
        if (ticks == 0 || !self || !block_on(&q->head, deadline)) break;
    }
    if (sent) preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return sent;
}

/* Takes (or, without `remove`, copies) the front item, waiting until `deadline` (run time) unless
 * `wait` is false; a NULL `buffer` copies nothing. */
static BaseType_t queue_take_until(QueueHandle_t q, void *buffer, bool wait, uint64_t deadline, bool remove) {
    BaseType_t got = pdFALSE;
    pthread_mutex_lock(&lock);
    for (;;) {
        if (q->count > 0) {
            if (q->item_size > 0 && buffer) memcpy(buffer, q->storage + (size_t)q->head * q->item_size, q->item_size);
            if (remove) {
                q->head = (q->head + 1) % q->length;
                q->count--;
                wake_waiters(&q->head);
            }
            got = pdTRUE;
            break;
        }
        if (!wait || !self || !block_on(&q->count, deadline)) break;
    }
    if (got) preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return got;
}

static BaseType_t queue_take(QueueHandle_t q, void *buffer, TickType_t ticks, bool remove) {
    return queue_take_until(q, buffer, ticks != 0, hil_ticks_deadline_ns(ticks), remove);
}

BaseType_t hil_queue_wait_until(QueueHandle_t q, uint64_t deadline_ns) {
    return queue_take_until(q, NULL, true, deadline_ns, false);
}

bool hil_queue_send_locked(QueueHandle_t q, const void *item) {
    if (q->count >= q->length) return false;
    queue_put(q, item, queueSEND_TO_BACK);
    return true;
}

BaseType_t xQueueReceive(QueueHandle_t q, void *buffer, TickType_t ticks) { return queue_take(q, buffer, ticks, true); }
BaseType_t xQueuePeek(QueueHandle_t q, void *buffer, TickType_t ticks) { return queue_take(q, buffer, ticks, false); }

UBaseType_t uxQueueMessagesWaiting(QueueHandle_t q) {
    pthread_mutex_lock(&lock);
    UBaseType_t n = q->count;
    pthread_mutex_unlock(&lock);
    return n;
}

UBaseType_t uxQueueSpacesAvailable(QueueHandle_t q) {
    pthread_mutex_lock(&lock);
    UBaseType_t n = q->length - q->count;
    pthread_mutex_unlock(&lock);
    return n;
}

BaseType_t xQueueReset(QueueHandle_t q) {
    pthread_mutex_lock(&lock);
    q->count = 0;
    q->head = 0;
    wake_waiters(&q->head);
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return pdPASS;
}

QueueHandle_t hil_semaphore_create(UBaseType_t max_count, UBaseType_t initial_count, int kind) {
    if (max_count == 0 || initial_count > max_count) return NULL;
    QueueHandle_t q = queue_new(max_count, 0, kind);
    if (q) q->count = initial_count;
    return q;
}

BaseType_t hil_semaphore_take(QueueHandle_t q, TickType_t ticks, bool recursive) {
    if (recursive && q->kind == HIL_SEM_RECURSIVE_MUTEX) {
        pthread_mutex_lock(&lock);
        bool mine = q->holder == self && self;
        if (mine) q->recursion++;
        pthread_mutex_unlock(&lock);
        if (mine) return pdTRUE;
    }
    BaseType_t got = queue_take(q, NULL, ticks, true);
    if (got && q->kind != HIL_SEM_COUNTING) {
        pthread_mutex_lock(&lock);
        q->holder = self;
        q->recursion = 1;
        pthread_mutex_unlock(&lock);
    }
    return got;
}

BaseType_t hil_semaphore_give(QueueHandle_t q, bool recursive) {
    if (q->kind != HIL_SEM_COUNTING) {
        pthread_mutex_lock(&lock);
        bool mine = q->holder == self;
        bool still_held = mine && recursive && q->recursion > 1;
        if (still_held) q->recursion--;
        else if (mine) q->holder = NULL;
        pthread_mutex_unlock(&lock);
        if (!mine) return pdFALSE;
        if (still_held) return pdTRUE;
    }
    return xQueueGenericSend(q, NULL, 0, queueSEND_TO_BACK);
}

UBaseType_t hil_semaphore_count(QueueHandle_t q) { return uxQueueMessagesWaiting(q); }

TaskHandle_t hil_semaphore_holder(QueueHandle_t q) {
    pthread_mutex_lock(&lock);
    TaskHandle_t h = q->holder;
    pthread_mutex_unlock(&lock);
    return h;
}

/* ---- event groups ---- */

struct EventGroupDef_t {
    EventBits_t bits;
};

#define EVENT_BITS_MASK 0x00ffffffu

EventGroupHandle_t xEventGroupCreate(void) { return calloc(1, sizeof(struct EventGroupDef_t)); }
void vEventGroupDelete(EventGroupHandle_t g) { free(g); }

static bool bits_met(EventBits_t have, EventBits_t want, bool all) {
    return all ? (have & want) == want : (have & want) != 0;
}

EventBits_t xEventGroupSetBits(EventGroupHandle_t g, EventBits_t bits) {
    pthread_mutex_lock(&lock);
    g->bits |= bits & EVENT_BITS_MASK;
    EventBits_t to_clear = 0;
    for (struct tskTaskControlBlock *t = tasks; t; t = t->next) {
        if (t->state != TASK_BLOCKED || t->waiting_on != g) continue;
        if (!bits_met(g->bits, t->wait_bits, t->wait_all)) continue;
        t->wait_satisfied = true;
        t->wait_result = g->bits;
        if (t->wait_clear) to_clear |= t->wait_bits;
        make_ready(t);
    }
    g->bits &= ~to_clear;
    EventBits_t now = g->bits;
    preempt_if_higher_ready();
    pthread_mutex_unlock(&lock);
    return now;
}

EventBits_t xEventGroupClearBits(EventGroupHandle_t g, EventBits_t bits) {
    pthread_mutex_lock(&lock);
    EventBits_t before = g->bits;
    g->bits &= ~bits;
    pthread_mutex_unlock(&lock);
    return before;
}

EventBits_t xEventGroupGetBits(EventGroupHandle_t g) {
    pthread_mutex_lock(&lock);
    EventBits_t b = g->bits;
    pthread_mutex_unlock(&lock);
    return b;
}

EventBits_t xEventGroupWaitBits(EventGroupHandle_t g, EventBits_t bits, BaseType_t clear_on_exit,
                                BaseType_t wait_for_all, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    pthread_mutex_lock(&lock);
    EventBits_t result;
    if (bits_met(g->bits, bits, wait_for_all)) {
        result = g->bits;
        if (clear_on_exit) g->bits &= ~bits;
    } else if (ticks == 0 || !self) {
        result = g->bits;
    } else {
        self->wait_bits = bits;
        self->wait_all = wait_for_all;
        self->wait_clear = clear_on_exit;
        self->wait_satisfied = false;
        block_on(g, deadline);
        result = self->wait_satisfied ? self->wait_result : g->bits;
    }
    pthread_mutex_unlock(&lock);
    return result;
}

EventBits_t xEventGroupSync(EventGroupHandle_t g, EventBits_t set, EventBits_t wait, TickType_t ticks) {
    xEventGroupSetBits(g, set);
    return xEventGroupWaitBits(g, wait, pdTRUE, pdTRUE, ticks);
}
