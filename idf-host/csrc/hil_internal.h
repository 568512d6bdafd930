/* Internals shared by the host runtime's C files: the scheduler's CPU token, time, logging,
 * the real libc calls behind the --wrap'ed blocking ones. Not seen by apps. */
#pragma once
#include <stdbool.h>
#include <stdint.h>
#include <time.h>
#include <poll.h>
#include <sys/select.h>
#include <sys/socket.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "freertos/queue.h"

/* Whether the app runs on the rig's virtual clock (HIL_VCLOCK_FD set; see vlink.c). */
extern bool hil_virtual;

/* No timeout. */
#define HIL_FOREVER UINT64_MAX

/* Nanoseconds of run time: monotonic since start-up, or the rig's virtual clock. */
uint64_t hil_now_ns(void);
/* Run time at which a timeout of `ticks` ticks from the current tick ends; HIL_FOREVER for
 * portMAX_DELAY. */
uint64_t hil_ticks_deadline_ns(TickType_t ticks);
/* Absolute CLOCK_MONOTONIC deadline `ticks` ticks after the current tick boundary;
 * false when ticks is portMAX_DELAY (wait forever). */
bool hil_tick_deadline(TickType_t ticks, struct timespec *deadline);
/* Time left until `deadline` into `*left`; false once it has passed. */
bool hil_time_left(const struct timespec *deadline, struct timespec *left);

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
/* Real clock, off the CPU: waits until `fd` is readable as a blocking read-type call would (none
 * with MSG_DONTWAIT in `flags` or O_NONBLOCK, else up to the socket's SO_RCVTIMEO); false (errno
 * EAGAIN) when that timeout ran out. Then hil_os_returned(), so that the data is still unread
 * while a dispatch may look at it. */
bool hil_os_await_readable(int fd, int flags);
/* OFF_CPU for a call that waits for `fd` to become readable (recv, accept, read): the wait is a
 * poll the scheduler can see, the call itself then does not block. */
#define OFF_CPU_READING(fd, flags, type, call)                             \
    do {                                                                   \
        struct pollfd waits_[1] = {{.fd = (fd), .events = POLLIN}};        \
        bool released_ = hil_os_enter_waiting(waits_, 1);                  \
        if (released_ && !hil_os_await_readable((fd), (flags))) {          \
            hil_os_leave(released_);                                       \
            errno = EAGAIN;                                                \
            return (type)-1;                                               \
        }                                                                  \
        type result_ = (call);                                             \
        int errno_ = errno;                                                \
        hil_os_leave(released_);                                           \
        errno = errno_;                                                    \
        return result_;                                                    \
    } while (0)


/* The scheduler's lock, for the I/O layers of the virtual clock (vuart/vnet state lives under it). */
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

/* Real clock, in a thread that is no task (an "interrupt" such as the UART RX line thread), with
 * the lock held, after waking tasks: gives the CPU to the best ready task if none holds it. */
void hil_isr_exit_locked(void);
/* Waits until `q` holds an item (left in the queue) or `deadline_ns` passes; pdFALSE on timeout. */
BaseType_t hil_queue_wait_until(QueueHandle_t q, uint64_t deadline_ns);
/* With the lock held, never waiting (an ISR's xQueueSendFromISR): false when `q` is full. */
bool hil_queue_send_locked(QueueHandle_t q, const void *item);

/* ---- UART (uart.c) and its VFS (uart_vfs.c) ---- */

/* Real clock: whether a UART line thread has bytes it has not delivered yet (an interrupt on its
 * way: a dispatch waits for it like for a task whose descriptor is ready). */
bool hil_uart_rx_pending(void);
/* With the lock held: the bytes in the port's RX ring buffer (uart_get_buffered_data_len). */
size_t hil_uart_buffered_locked(int port);
/* The next byte of the port's RX FIFO, or -1 (the VFS's reads without the driver). */
int hil_uart_fifo_pop(int port);
/* Bytes straight to the port's TX line (the VFS's writes without the driver). */
void hil_uart_tx_raw(int port, const void *bytes, size_t n);
/* What the driver's ISR tells select() (uart_select_notif_t), with the lock held. */
enum { HIL_UART_NOTE_READ = 1, HIL_UART_NOTE_WRITE = 2, HIL_UART_NOTE_ERROR = 4 };
void hil_uart_select_notify_locked(int port, int note);
/* The port of a /dev/uart/N descriptor, or -1. */
int hil_uart_vfs_port(int fd);
/* open/read/write/fcntl/close of /dev/uart/N descriptors (net.c's wrappers hand them over). */
int hil_uart_vfs_open(const char *path, int flags);
ssize_t hil_uart_vfs_read(int fd, void *buf, size_t n);
ssize_t hil_uart_vfs_write(int fd, const void *buf, size_t n);
int hil_uart_vfs_fcntl(int fd, int cmd, long arg);
int hil_uart_vfs_close(int fd);
/* Whether a select()/poll() set names a /dev/uart/N descriptor; then esp_vfs_select's rules
 * apply (uart_vfs.c). */
bool hil_uart_vfs_in_sets(int nfds, const fd_set *r, const fd_set *w, const fd_set *e);
bool hil_uart_vfs_in_pollfds(const struct pollfd *fds, nfds_t nfds);
int hil_uart_vfs_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout);
int hil_uart_vfs_poll(struct pollfd *fds, nfds_t nfds, int timeout_ms);

/* ---- the virtual clock's control channel (vlink.c) ---- */

/* HIL_VCLOCK_FD's descriptor, or -1 when the app runs on the real clock; exits 2 on a bad value. */
int hil_vlink_fd_from_env(void);
/* Starts the channel on `fd` and switches the runtime to the virtual clock. */
void hil_vlink_init(int fd);
/* With the lock held: queues one message to the rig (`head` then `body` after its type byte). */
void hil_vlink_send_locked(uint8_t type, const void *head, size_t head_len, const void *body, size_t body_len);
/* With the lock held, every task blocked: tells the rig the next timeout (HIL_FOREVER: none),
 * applies what it delivers and returns the new run time. */
uint64_t hil_vlink_idle_locked(uint64_t next_timeout_ns);

/* Deliveries from the rig at run time `at_ns`, with the lock held (vuart in uart.c, vnet in
 * vnet.c). */
void hil_vuart_deliver_locked(int port, const uint8_t *bytes, size_t len, uint64_t at_ns);
void hil_vnet_deliver_locked(uint8_t type, const uint8_t *payload, size_t len);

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
};
#define HIL_VLINK_VERSION 1u

/* Scheduler start-up for the process's main thread, which becomes the "main" task. */
void hil_sched_init(void);
/* app_main returned: the main task ends; the process lives while other tasks do. Never returns. */
void hil_main_task_done(void) __attribute__((noreturn));
/* Name of the task running on this thread, or "?" (async-signal-safe). */
const char *hil_current_task_name(void);

/* Runtime log line in the ESP-IDF format ("I (1234) tag: message"), at level letter `level`. */
void hil_log(char level, const char *tag, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

/* Network map (HIL_NET_MAP) parsed at start-up; false with a message on bad input. */
bool hil_net_init(void);
/* Real clock: one byte in a datagram to the rig's loopback address in environment variable `var`,
 * if set (net.c). */
void hil_net_tell_rig(const char *var, uint8_t byte);

/* The libc functions behind the runtime's --wrap'ed blocking calls. */
ssize_t __real_read(int fd, void *buf, size_t count);
int __real_poll(struct pollfd *fds, nfds_t nfds, int timeout);
int __real_nanosleep(const struct timespec *req, struct timespec *rem);
int __real_close(int fd);
