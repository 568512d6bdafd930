/* The port layer's task control block, for the port (port.c) and the kernel objects that act on
 * tasks (tasks.c, event_groups.c) only: the scheduler's state of each task, the kernel's fields
 * beside it (as FreeRTOS's TCB holds the notification value and the event-list item), and the
 * port's operations on it. Everything here is under the scheduler's lock. */
#pragma once
#include <pthread.h>
#include <ucontext.h>
#include "hil_port.h"
#include "freertos/event_groups.h"
#include "freertos/task.h"

enum task_state { TASK_READY, TASK_RUNNING, TASK_BLOCKED, TASK_IN_OS, TASK_DEAD };

struct tskTaskControlBlock {
    char name[configMAX_TASK_NAME_LEN];
    UBaseType_t priority;
    TaskFunction_t code;
    void *param;
    enum task_state state;
    uint64_t ready_seq; /* FIFO among ready tasks of equal priority */
    pthread_cond_t wake;
    ucontext_t ctx; /* one thread (the virtual clock): its context while it is switched out */
    void *stack;    /* one thread: its coroutine's stack */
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

/* The task this thread runs, or NULL in a thread that is no task. */
extern __thread struct tskTaskControlBlock *hil_self;
/* Every task ever created (newest first), the holder of the CPU token, the tasks not ended. */
extern struct tskTaskControlBlock *hil_tasks, *hil_running;
extern int hil_live_tasks;
/* vTaskSuspendAll's depth: while above 0 nothing preempts the running task. */
extern int hil_suspend_depth;

/* A new task, READY, on its own thread that waits for the CPU token and then runs `code(param)`;
 * NULL when it cannot be made. */
struct tskTaskControlBlock *hil_task_create_locked(const char *name, UBaseType_t priority, TaskFunction_t code,
                                                   void *param);
/* Makes `t` ready (FIFO among its priority). */
void hil_task_ready_locked(struct tskTaskControlBlock *t);
/* The running task gives up the CPU token and waits for it again, behind the ready tasks of its
 * priority. */
void hil_yield_locked(void);
/* Ends task `t` (the calling task, or one deleted at its blocking point). Never returns. */
void hil_task_exit_locked(struct tskTaskControlBlock *t) __attribute__((noreturn));
