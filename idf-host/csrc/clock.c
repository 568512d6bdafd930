/* Time as the app sees it: clock_gettime, gettimeofday, time, and the sleeps, linked with
 * -Wl,--wrap. On the real clock they are the host's (the sleeps give up the CPU token); on the
 * virtual clock every clock reads the rig's time since start-up (the epoch, like an ESP32 that
 * never synchronised its clock) and the sleeps are FreeRTOS delays, as in ESP-IDF's newlib port:
 * whole ticks, rounded up, for a tick or more; shorter ones wait exactly as long. */
#define _GNU_SOURCE
#include <errno.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>
#include "hil_port.h"

int __real_clock_gettime(clockid_t clock, struct timespec *ts);
int __real_gettimeofday(struct timeval *tv, void *tz);
time_t __real_time(time_t *t);
unsigned int __real_sleep(unsigned int seconds);
int __real_usleep(useconds_t usec);

int __wrap_clock_gettime(clockid_t clock, struct timespec *ts) {
    if (!hil_virtual || clock == CLOCK_PROCESS_CPUTIME_ID || clock == CLOCK_THREAD_CPUTIME_ID)
        return __real_clock_gettime(clock, ts);
    if (!ts) {
        errno = EFAULT;
        return -1;
    }
    uint64_t now = hil_now_ns();
    ts->tv_sec = (time_t)(now / 1000000000ull);
    ts->tv_nsec = (long)(now % 1000000000ull);
    return 0;
}

int __wrap_gettimeofday(struct timeval *tv, void *tz) {
    if (!hil_virtual) return __real_gettimeofday(tv, tz);
    if (tv) {
        uint64_t us = hil_now_ns() / 1000ull;
        tv->tv_sec = (time_t)(us / 1000000ull);
        tv->tv_usec = (suseconds_t)(us % 1000000ull);
    }
    return 0;
}

time_t __wrap_time(time_t *t) {
    if (!hil_virtual) return __real_time(t);
    time_t now = (time_t)(hil_now_ns() / 1000000000ull);
    if (t) *t = now;
    return now;
}

/* A sleep of `ns` on the virtual clock. */
static void virtual_sleep(uint64_t ns) {
    const uint64_t tick_ns = 1000000000ull / configTICK_RATE_HZ;
    hil_lock();
    uint64_t deadline = ns >= tick_ns ? hil_ticks_deadline_ns((TickType_t)((ns + tick_ns - 1) / tick_ns))
                                      : hil_now_ns() + ns;
    while (hil_wait_locked(NULL, deadline)) {
    }
    hil_unlock();
}

unsigned int __wrap_sleep(unsigned int seconds) {
    if (hil_virtual) {
        virtual_sleep((uint64_t)seconds * 1000000000ull);
        return 0;
    }
    OFF_CPU(unsigned int, __real_sleep(seconds));
}

int __wrap_usleep(useconds_t usec) {
    if (hil_virtual) {
        virtual_sleep((uint64_t)usec * 1000ull);
        return 0;
    }
    OFF_CPU(int, __real_usleep(usec));
}

int __wrap_nanosleep(const struct timespec *req, struct timespec *rem) {
    if (hil_virtual) {
        if (!req || req->tv_nsec < 0 || req->tv_nsec >= 1000000000L || req->tv_sec < 0) {
            errno = EINVAL;
            return -1;
        }
        virtual_sleep((uint64_t)req->tv_sec * 1000000000ull + (uint64_t)req->tv_nsec);
        if (rem) rem->tv_sec = rem->tv_nsec = 0;
        return 0;
    }
    OFF_CPU(int, __real_nanosleep(req, rem));
}
