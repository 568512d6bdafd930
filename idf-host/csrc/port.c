/* The port: FreeRTOS's tasks on pthreads. Every task is a thread, and a single CPU token makes them
 * run one at a time like on one core. The highest-priority ready task holds the token; a task
 * gives it up only at a blocking point (delays, queue/semaphore/event-group waits, UART reads,
 * blocking socket calls) or when it readies a task of higher priority. One global lock guards all
 * of it, and the kernel objects and drivers above keep their state under it too.
 *
 * Two clocks. On the real clock, time is CLOCK_MONOTONIC and each blocked thread waits out its own
 * timeout. On the virtual clock (HIL_VCLOCK_FD, see vlink.c) time is the rig's: it stands still
 * while any task is ready, and when every task is blocked the scheduler hands the rig the earliest
 * timeout through the idle exchange the virtual link registered, lets it deliver what happens next
 * (UART bytes, socket data) and move the clock, then readies everything due at the new instant at
 * once, so the highest-priority task runs first.
 *
 * On the virtual clock the tasks can share one thread (hil_sched_init's one_thread): each is a
 * coroutine with its own stack, and handing the token over is a switch of contexts in the process
 * instead of a wake-up of another thread through the kernel, the way the chip switches tasks. The
 * choices are the same (dispatch decides either way); the one thread carries the running task's
 * name, so the rig still names a task that never blocks. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include "hil_task.h"

bool hil_virtual;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t all_done = PTHREAD_COND_INITIALIZER;
struct tskTaskControlBlock *hil_tasks;
struct tskTaskControlBlock *hil_running;
static uint64_t ready_counter, block_counter;
int hil_live_tasks;
int hil_suspend_depth;
static uint64_t start_ns;
static uint64_t virtual_now_ns; /* the rig's clock; moves only while no task runs */
static bool in_idle;            /* the virtual clock's idle exchange is under way */
__thread struct tskTaskControlBlock *hil_self;
static bool one_thread;         /* virtual clock: the tasks are coroutines on the main thread */

/* The registrations of the layers above. */
static const struct hil_virtual_link *virtual_link;
static bool (*irq_pending)(void);
static hil_link_handler link_handlers[256];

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

TickType_t hil_tick_now(void) { return (TickType_t)(hil_now_ns() / TICK_NS); }

static void ns_to_timespec(uint64_t ns, struct timespec *ts) {
    ts->tv_sec = (time_t)(ns / 1000000000ull);
    ts->tv_nsec = (long)(ns % 1000000000ull);
}

uint64_t hil_tick_start_ns(TickType_t tick) {
    uint64_t now_ticks = hil_now_ns() / TICK_NS;
    uint64_t base = now_ticks & ~0xffffffffull;
    uint64_t abs_tick = base | tick;
    if (abs_tick + 0x80000000ull < now_ticks) abs_tick += 0x100000000ull;
    return abs_tick * TICK_NS;
}

uint64_t hil_ticks_deadline_ns(TickType_t ticks) {
    if (ticks == portMAX_DELAY) return HIL_FOREVER;
    return hil_tick_start_ns(hil_tick_now() + ticks);
}

static void cond_init_monotonic(pthread_cond_t *cond) {
    pthread_condattr_t attr;
    pthread_condattr_init(&attr);
    pthread_condattr_setclock(&attr, CLOCK_MONOTONIC);
    pthread_cond_init(cond, &attr);
    pthread_condattr_destroy(&attr);
}

/* ---- the registrations of the layers above ---- */

void hil_port_use_virtual_clock(const struct hil_virtual_link *link) {
    virtual_link = link;
    hil_virtual = true;
}

void hil_link_send_locked(uint8_t type, const void *head, size_t head_len, const void *body, size_t body_len) {
    virtual_link->send_locked(type, head, head_len, body, body_len);
}

void hil_link_on(uint8_t type, hil_link_handler handler) { link_handlers[type] = handler; }

hil_link_handler hil_link_handler_of(uint8_t type) { return link_handlers[type]; }

void hil_port_set_irq_pending(bool (*pending)(void)) { irq_pending = pending; }

/* ---- the CPU token (all with `lock` held) ---- */

static struct tskTaskControlBlock *highest_ready(void) {
    struct tskTaskControlBlock *best = NULL;
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next) {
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
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next) {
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

/* Real clock: whether an interrupt is on its way (the UART driver's hook: a line thread about to
 * deliver bytes) that may wake a task of priority above `priority` blocked in the driver. */
static bool interrupt_due_above(UBaseType_t priority) {
    if (!hil_self || !irq_pending) return false; /* no task: the caller is the line thread itself */
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->priority > priority) return irq_pending();
    return false;
}

static pthread_cond_t settled; /* broadcast whenever a task becomes ready (real clock) */
static bool settled_ready;

static void dispatch(void) {
    uint64_t settle_until = 0;
    while (!hil_running) {
        /* like the tick interrupt, and before any choice: timeouts that are due count as woken,
         * even when their own thread has not run yet */
        if (!hil_virtual) expire_timeouts();
        struct tskTaskControlBlock *t = highest_ready();
        if (t && !hil_virtual && (woken_in_os_above(t->priority) || interrupt_due_above(t->priority))) {
            /* a thread on its way into the OS leaves the choice to the woken ones: each of them
             * dispatches when it comes back (and it may be one of them itself), as the line thread
             * does after its interrupt */
            if (hil_self && hil_self->state == TASK_IN_OS) return;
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
            hil_running = t;
            t->run_since = hil_now_ns();
            pthread_cond_signal(&t->wake);
            return;
        }
        /* one core with nothing to run: on the virtual clock, time moves on */
        if (!hil_virtual || in_idle || hil_live_tasks == 0) return;
        virtual_idle();
    }
}

void hil_task_ready_locked(struct tskTaskControlBlock *t) {
    t->state = TASK_READY;
    t->waiting_on = NULL;
    t->os_nwaits = 0;
    t->ready_seq = ++ready_counter;
    if (settled_ready) pthread_cond_broadcast(&settled);
}

/* ---- one thread: the tasks as coroutines (all with `lock` held, by the one thread) ---- */

#define TASK_STACK_BYTES (1024 * 1024)

static struct tskTaskControlBlock *thread_named; /* whose name the thread carries */
static struct tskTaskControlBlock *stack_to_free; /* a task that ended on its own stack */

/* Frees the stack of the task that ended last, now that the thread runs on another one. */
static void free_ended_stack(void) {
    if (!stack_to_free) return;
    munmap(stack_to_free->stack, TASK_STACK_BYTES);
    stack_to_free->stack = NULL;
    stack_to_free = NULL;
}

/* Leaves task `from` (NULL: it ended, never to come back) for the holder of the token; returns
 * when a dispatch hands the token back to `from` and some task switches to it. */
static void switch_to_running(struct tskTaskControlBlock *from) {
    struct tskTaskControlBlock *to = hil_running;
    if (!to) {
        hil_log('E', "hil", "no task to switch to: the scheduler lost the CPU token");
        abort();
    }
    hil_self = to;
    if (thread_named != to) {
        prctl(PR_SET_NAME, to->name);
        thread_named = to;
    }
    if (!from) setcontext(&to->ctx);
    int saved_errno = errno; /* errno is the thread's: each task keeps its own across a switch */
    swapcontext(&from->ctx, &to->ctx);
    errno = saved_errno;
    free_ended_stack();
}

static void coroutine_entry(void) {
    struct tskTaskControlBlock *t = hil_self; /* set by the switch that started it */
    free_ended_stack();
    if (t->deleted) hil_task_exit_locked(t);
    pthread_mutex_unlock(&lock);
    t->code(t->param);
    hil_log('E', "FreeRTOS", "FreeRTOS Task \"%s\" should not return, Aborting now!", t->name);
    abort();
}

/* A stack and a context for `t`, started by the first switch to it; false when out of memory. */
static bool make_coroutine(struct tskTaskControlBlock *t) {
    int flags = MAP_PRIVATE | MAP_ANONYMOUS | MAP_STACK | MAP_NORESERVE;
    void *stack = mmap(NULL, TASK_STACK_BYTES, PROT_READ | PROT_WRITE, flags, -1, 0);
    if (stack == MAP_FAILED) return false;
    mprotect(stack, 4096, PROT_NONE); /* a guard page: an overflow faults instead of corrupting */
    t->stack = stack;
    getcontext(&t->ctx);
    t->ctx.uc_stack.ss_sp = stack;
    t->ctx.uc_stack.ss_size = TASK_STACK_BYTES;
    t->ctx.uc_link = NULL;
    makecontext(&t->ctx, coroutine_entry, 0);
    return true;
}

static void release_token(struct tskTaskControlBlock *t) {
    if (hil_running == t) {
        t->run_ns += hil_now_ns() - t->run_since;
        hil_running = NULL;
    }
    dispatch();
}

/* Waits (as READY) until the token is handed to `t`. On the real clock the wait looks again every
 * SETTLE_LIMIT_NS, in case a dispatch left the choice to a woken thread that never came back. */
static void wait_for_token(struct tskTaskControlBlock *t) {
    dispatch();
    while (hil_running != t) {
        if (one_thread) {
            switch_to_running(t);
            continue;
        }
        if (hil_virtual) {
            pthread_cond_wait(&t->wake, &lock);
            continue;
        }
        struct timespec ts;
        ns_to_timespec(mono_ns() + SETTLE_LIMIT_NS, &ts);
        if (pthread_cond_timedwait(&t->wake, &lock, &ts) == ETIMEDOUT && !hil_running) dispatch();
    }
    if (t->deleted) hil_task_exit_locked(t);
}

static void acquire_token(struct tskTaskControlBlock *t) {
    hil_task_ready_locked(t);
    wait_for_token(t);
}

void hil_yield_locked(void) {
    release_token(hil_self);
    acquire_token(hil_self);
}

void hil_preempt_locked(void) {
    struct tskTaskControlBlock *t = highest_ready();
    if (hil_self && hil_running == hil_self && t && t->priority > hil_self->priority && hil_suspend_depth == 0)
        hil_yield_locked();
}

/* The blocked task with a timeout due by `now` that timed out first (then blocked first). */
static struct tskTaskControlBlock *first_expired(uint64_t now) {
    struct tskTaskControlBlock *best = NULL;
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next) {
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
        hil_task_ready_locked(t);
        t->timed_out = true;
    }
}

/* The earliest timeout of a blocked task, or HIL_FOREVER. */
static uint64_t next_timeout(void) {
    uint64_t next = HIL_FOREVER;
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->has_deadline && t->deadline_ns < next) next = t->deadline_ns;
    return next;
}

/* Every task is blocked: the rig delivers what happens up to the next instant and moves the clock
 * there (the virtual link's idle exchange); then the timeouts due by then expire. */
static void virtual_idle(void) {
    in_idle = true;
    uint64_t now = virtual_link->idle_locked(next_timeout());
    if (now > virtual_now_ns) __atomic_store_n(&virtual_now_ns, now, __ATOMIC_RELEASE);
    expire_timeouts();
    in_idle = false;
}

/* Blocks the running task on `object` (NULL: pure delay) until woken or `deadline_ns` (run time;
 * HIL_FOREVER: no timeout). Returns false on timeout. The token is held again on return. */
bool hil_wait_locked(const void *object, uint64_t deadline_ns) {
    struct tskTaskControlBlock *t = hil_self;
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
    while (!one_thread && t->state == TASK_BLOCKED) {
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

void hil_ready_waiters_locked(const void *object) {
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next)
        if (t->state == TASK_BLOCKED && t->waiting_on == object) hil_task_ready_locked(t);
}

void hil_wake_locked(const void *object) {
    hil_ready_waiters_locked(object);
    hil_preempt_locked();
}

void hil_isr_exit_locked(void) {
    /* the CPU was idle: the woken task gets it now (a running task keeps it until it blocks) */
    if (!hil_running && !hil_virtual) dispatch();
}

void hil_task_exit_locked(struct tskTaskControlBlock *t) {
    t->state = TASK_DEAD;
    hil_live_tasks--;
    if (hil_live_tasks == 0) pthread_cond_broadcast(&all_done);
    release_token(t);
    if (one_thread) {
        if (hil_live_tasks == 0) {
            pthread_mutex_unlock(&lock);
            fflush(stdout);
            exit(0);
        }
        stack_to_free = t->code ? t : NULL; /* the main task runs on the process's own stack */
        switch_to_running(NULL);
    }
    if (t->code == NULL) { /* the main task: its thread keeps the process alive */
        while (hil_live_tasks > 0) pthread_cond_wait(&all_done, &lock);
        pthread_mutex_unlock(&lock);
        fflush(stdout);
        exit(0);
    }
    pthread_mutex_unlock(&lock);
    pthread_exit(NULL);
}

bool hil_os_enter_waiting(const struct pollfd *fds, size_t n) {
    /* on the virtual clock a host call takes no time: the task keeps the CPU */
    if (!hil_self || hil_virtual) return false;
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
    bool held = hil_running == hil_self;
    if (held) {
        hil_self->state = TASK_IN_OS;
        __atomic_store_n(&hil_self->os_returned, false, __ATOMIC_RELEASE);
        hil_self->os_nwaits = n < HIL_OS_FDS ? n : HIL_OS_FDS;
        for (size_t i = 0; i < hil_self->os_nwaits; i++)
            hil_self->os_waits[i] = (struct pollfd){.fd = fds[i].fd, .events = fds[i].events};
        release_token(hil_self);
    }
    pthread_mutex_unlock(&lock);
    return held;
}

bool hil_os_enter(void) { return hil_os_enter_waiting(NULL, 0); }

void hil_os_returned(void) {
    if (hil_self) __atomic_store_n(&hil_self->os_returned, true, __ATOMIC_RELEASE);
}

void hil_os_leave(bool released) {
    if (!released) return;
    /* seen by dispatches before this thread gets the lock: it is ready from now on */
    __atomic_store_n(&hil_self->os_returned, true, __ATOMIC_RELEASE);
    pthread_mutex_lock(&lock);
    acquire_token(hil_self);
    pthread_mutex_unlock(&lock);
}

const char *hil_current_task_name(void) { return hil_self ? hil_self->name : "?"; }

/* ---- task threads ---- */

static struct tskTaskControlBlock *new_task(const char *name, UBaseType_t priority) {
    struct tskTaskControlBlock *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    snprintf(t->name, sizeof t->name, "%s", name ? name : "");
    t->priority = priority >= configMAX_PRIORITIES ? configMAX_PRIORITIES - 1 : priority;
    cond_init_monotonic(&t->wake);
    static UBaseType_t task_counter;
    t->number = ++task_counter;
    t->next = hil_tasks;
    hil_tasks = t;
    hil_live_tasks++;
    return t;
}

void hil_sched_init(bool tasks_share_one_thread) {
    one_thread = tasks_share_one_thread;
    start_ns = mono_ns();
    pthread_mutex_lock(&lock);
    hil_self = new_task("main", 1);
    pthread_setname_np(pthread_self(), "main");
    acquire_token(hil_self);
    pthread_mutex_unlock(&lock);
}

void hil_main_task_done(void) {
    pthread_mutex_lock(&lock);
    hil_task_exit_locked(hil_self);
}

static void *task_thread(void *arg) {
    struct tskTaskControlBlock *t = arg;
    hil_self = t;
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

struct tskTaskControlBlock *hil_task_create_locked(const char *name, UBaseType_t priority, TaskFunction_t code,
                                                   void *param) {
    struct tskTaskControlBlock *t = new_task(name, priority);
    if (!t) return NULL;
    t->code = code;
    t->param = param;
    hil_task_ready_locked(t);
    if (one_thread) {
        if (make_coroutine(t)) return t;
        t->state = TASK_DEAD;
        hil_live_tasks--;
        return NULL;
    }
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    pthread_attr_setstacksize(&attr, 1024 * 1024);
    pthread_t thread;
    int rc = pthread_create(&thread, &attr, task_thread, t);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        t->state = TASK_DEAD;
        hil_live_tasks--;
        return NULL;
    }
    return t;
}
