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

/* Monotonic nanoseconds since the runtime started. */
uint64_t hil_now_ns(void);
/* Absolute CLOCK_MONOTONIC deadline `ticks` ticks after the current tick boundary;
 * false when ticks is portMAX_DELAY (wait forever). */
bool hil_tick_deadline(TickType_t ticks, struct timespec *deadline);
/* Time left until `deadline` into `*left`; false once it has passed. */
bool hil_time_left(const struct timespec *deadline, struct timespec *left);

/* A blocking OS call is about to happen: the calling task gives up the CPU token.
 * Returns whether the token was released (false outside tasks). */
bool hil_os_enter(void);
/* The OS call returned: wait for the CPU token again, by priority. */
void hil_os_leave(bool released);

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

/* The libc functions behind the runtime's --wrap'ed blocking calls. */
ssize_t __real_read(int fd, void *buf, size_t count);
int __real_poll(struct pollfd *fds, nfds_t nfds, int timeout);
int __real_nanosleep(const struct timespec *req, struct timespec *rem);
