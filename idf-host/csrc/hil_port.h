/* The port layer, the runtime's bottom: the scheduler's lock and CPU token, the run-time clock,
 * which clock the app runs on (hil_virtual), the runtime's log, the libc calls behind the
 * --wrap'ed blocking ones, and the hooks through which the layers above reach down instead of
 * being called up: the virtual link's idle exchange and sender (vlink.c), the UART's pending
 * interrupt (uart_rx.c) and the handlers of the rig's messages (uart_rx.c, vnet_rx.c).
 *
 * Layers, bottom to top (idf-host/README.md, "Layers"): port (hil_port.h, hil_task.h) < kernel
 * objects (hil_kernel.h) < drivers (hil_drivers.h, ...) < select < vlink (hil_vlink.h) < start-up;
 * a file includes its own layer's headers and lower ones only (tests/c_layers.rs). Not seen by
 * apps. */
#pragma once
#include <poll.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>
#include <time.h>
#include "freertos/FreeRTOS.h"

/* Whether the app runs on the rig's virtual clock (set by hil_port_use_virtual_clock). */
extern bool hil_virtual;

/* No timeout. */
#define HIL_FOREVER UINT64_MAX

/* ---- the clock (port.c) ---- */

/* Nanoseconds of run time: monotonic since start-up, or the rig's virtual clock. */
uint64_t hil_now_ns(void);
/* The current tick count. */
TickType_t hil_tick_now(void);
/* The run time at which tick count `tick` (which may have wrapped) begins. */
uint64_t hil_tick_start_ns(TickType_t tick);
/* Run time at which a timeout of `ticks` ticks from the current tick ends; HIL_FOREVER for
 * portMAX_DELAY. */
uint64_t hil_ticks_deadline_ns(TickType_t ticks);

/* ---- the CPU token (port.c) ---- */

/* A blocking OS call is about to happen: the calling task gives up the CPU token.
 * Returns whether the token was released (false outside tasks). */
bool hil_os_enter(void);
/* The same, naming what the call waits for (at most HIL_OS_FDS descriptors are kept): on the real
 * clock, a task whose descriptor is already ready counts as woken, so a lower-priority task is not
 * given the CPU ahead of it (same-tick priority order, as on one core). */
#define HIL_OS_FDS 8
bool hil_os_enter_waiting(const struct pollfd *fds, size_t n);
/* The OS call returned: wait for the CPU token again, by priority. */
void hil_os_leave(bool released);
/* Returns what `call` returns, run with the CPU token given up, keeping its errno. */
#define OFF_CPU(type, call)                 \
    do {                                    \
        bool released_ = hil_os_enter();    \
        type result_ = (call);              \
        int errno_ = errno;                 \
        hil_os_leave(released_);            \
        errno = errno_;                     \
        return result_;                     \
    } while (0)
/* The calling task's OS wait is over (its descriptor was ready): from now on dispatches count it
 * as ready, before its thread takes the lock. hil_os_leave does this too. */
void hil_os_returned(void);

/* The scheduler's lock, for the layers above (the kernel objects', the drivers' state lives under
 * it). */
void hil_lock(void);
void hil_unlock(void);
/* With the lock held, in a task: blocks until hil_wake_locked(object) or `deadline_ns`
 * (HIL_FOREVER: none); false on timeout (and at once outside tasks on the virtual clock). */
bool hil_wait_locked(const void *object, uint64_t deadline_ns);
/* With the lock held: readies the tasks waiting on `object`, and gives the CPU to one of higher
 * priority than the caller (FreeRTOS's preemption). */
void hil_wake_locked(const void *object);
/* The same without giving up the CPU (the caller yields later, as an ISR's portYIELD_FROM_ISR). */
void hil_ready_waiters_locked(const void *object);
/* With the lock held: gives the CPU to a ready task of higher priority than the running one
 * (FreeRTOS's preemption on readying; not while the scheduler is suspended). */
void hil_preempt_locked(void);
/* Real clock, in a thread that is no task (an "interrupt" such as the UART RX line thread), with
 * the lock held, after waking tasks: gives the CPU to the best ready task if none holds it. */
void hil_isr_exit_locked(void);

/* Real clock: registered by the UART driver — whether an interrupt is on its way (a line thread
 * holds bytes it has not delivered yet); a dispatch then waits for it like for a task whose
 * descriptor is ready. Called with the lock held. */
void hil_port_set_irq_pending(bool (*pending)(void));

/* Scheduler start-up for the process's main thread, which becomes the "main" task; with
 * `tasks_share_one_thread` (the virtual clock only) every task runs on that thread, each a
 * coroutine with its own stack, else each on a thread of its own. */
void hil_sched_init(bool tasks_share_one_thread);
/* app_main returned: the main task ends; the process lives while other tasks do. Never returns. */
void hil_main_task_done(void) __attribute__((noreturn));
/* Name of the task running on this thread, or "?" (async-signal-safe). */
const char *hil_current_task_name(void);

/* ---- the rig's control channel, as the layers below vlink.c see it (port.c) ---- */

/* Message types of the control channel (idf_host::vclock spells the same). */
enum {
    HIL_MSG_HELLO = 0x01,
    HIL_MSG_IDLE = 0x02,
    HIL_MSG_UART_TX = 0x10,
    HIL_MSG_TCP_CONNECT = 0x20,
    HIL_MSG_TCP_LISTEN = 0x21,
    HIL_MSG_TCP_SEND = 0x22,
    HIL_MSG_CLOSE = 0x23,
    HIL_MSG_UDP_SEND = 0x24,
    HIL_MSG_UDP_BIND = 0x25,
    HIL_MSG_WIFI_PS = 0x30, /* u8 wifi_ps_type_t: esp_wifi_set_ps's mode */
    HIL_MSG_LED_STRIP = 0x31, /* u8 gpio, u8 components (3, 4), u8 bytes per colour (1, 2), the colours */
    HIL_MSG_RESUME = 0x81,
    HIL_MSG_STOP = 0x82,
    HIL_MSG_UART_RX = 0x90,
    HIL_MSG_TCP_CONNECTED = 0xa0,
    HIL_MSG_TCP_REFUSED = 0xa1,
    HIL_MSG_TCP_ACCEPTED = 0xa2,
    HIL_MSG_TCP_DATA = 0xa3,
    HIL_MSG_TCP_EOF = 0xa4,
    HIL_MSG_TCP_RESET = 0xa5,
    HIL_MSG_UDP_DATA = 0xa6,
    HIL_MSG_UDP_MULTICAST = 0xa7, /* group endpoint, from endpoint, the datagram */
};
#define HIL_VLINK_VERSION 1u

/* What the virtual link gives the port (vlink.c). */
struct hil_virtual_link {
    /* With the lock held, every task blocked: tells the rig the next timeout (HIL_FOREVER: none),
     * applies what it delivers and returns the new run time. */
    uint64_t (*idle_locked)(uint64_t next_timeout_ns);
    /* With the lock held: queues one message to the rig (`head` then `body` after its type byte). */
    void (*send_locked)(uint8_t type, const void *head, size_t head_len, const void *body, size_t body_len);
};
/* Switches the runtime to the virtual clock, with `link` as the rig's end (before any task runs). */
void hil_port_use_virtual_clock(const struct hil_virtual_link *link);
/* Virtual clock, with the lock held: one message to the rig, through the link. */
void hil_link_send_locked(uint8_t type, const void *head, size_t head_len, const void *body, size_t body_len);

/* A delivery from the rig of message `type` at run time `at_ns`, with the lock held. */
typedef void (*hil_link_handler)(uint8_t type, const uint8_t *payload, size_t len, uint64_t at_ns);
/* Registered by a driver at start-up: what handles the rig's messages of `type`. */
void hil_link_on(uint8_t type, hil_link_handler handler);
/* The handler registered for `type`, or NULL (vlink.c applies deliveries through it). */
hil_link_handler hil_link_handler_of(uint8_t type);

/* ---- the log (log.c) ---- */

/* Runtime log line in the ESP-IDF format ("I (1234) tag: message"), at level letter `level`. */
void hil_log(char level, const char *tag, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* ---- libc ---- */

/* The libc functions behind the runtime's --wrap'ed blocking calls. */
ssize_t __real_read(int fd, void *buf, size_t count);
ssize_t __real_write(int fd, const void *buf, size_t n);
int __real_poll(struct pollfd *fds, nfds_t nfds, int timeout);
int __real_nanosleep(const struct timespec *req, struct timespec *rem);
int __real_close(int fd);
