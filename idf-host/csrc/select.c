/* select() and poll() of an app, the layer above the drivers: the mixed UART+socket select of
 * ESP-IDF 5.2's vfs.c (esp_vfs_select) over the UART VFS's hooks and lwIP's select, and the
 * wrappers (-Wl,--wrap) that pick it, the rig's sockets' select (virtual clock) or the host's.
 *
 * select(): esp_vfs_select's rules. A UART is readable if its ring buffer holds bytes when select
 * starts, or when the driver's ISR notifies it (a UART_DATA chunk: not a pattern's); in errorfds on
 * an RX FIFO overflow; writable only when a write through a TX ring buffer (tx_buffer_size > 0)
 * completes. With sockets (or host descriptors) in the sets too, lwIP's select waits, with its
 * timeout, and a UART notification ends it; with UARTs only, the wait is ceil(ms / tick) + 1 ticks.
 * A UART whose driver is not installed makes select fail with EINTR. poll() is ESP-IDF's newlib
 * poll on top of select. On the virtual clock every wait is the scheduler's (hil_wait_locked with a
 * deadline); on the real clock a select that includes host descriptors polls them together with an
 * eventfd the UART notifications write. */
#define _GNU_SOURCE
#include <errno.h>
#include <sys/eventfd.h>
#include <sys/param.h>
#include <unistd.h>
#include "hil_drivers.h"
#include "vnet.h"
#include "esp_vfs.h"

int __real_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout);

static bool set_has(const fd_set *s, int fd) { return s && FD_ISSET(fd, s); }

/* Real clock: the host descriptors of the sets, polled together with the waiter's eventfd, with
 * select's timeout. */
static int host_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout, int wake_fd) {
    struct pollfd fds[FD_SETSIZE + 1];
    nfds_t n = 0;
    for (int fd = 0; fd < nfds; fd++) {
        short events = (short)((set_has(r, fd) ? POLLIN : 0) | (set_has(w, fd) ? POLLOUT : 0) |
                               (set_has(e, fd) ? POLLPRI : 0));
        if (events) fds[n++] = (struct pollfd){.fd = fd, .events = events};
    }
    fds[n++] = (struct pollfd){.fd = wake_fd, .events = POLLIN};
    struct timespec ts, *wait = NULL;
    if (timeout) {
        ts.tv_sec = timeout->tv_sec;
        ts.tv_nsec = timeout->tv_usec * 1000L;
        wait = &ts;
    }
    bool released = hil_os_enter_waiting(fds, n);
    int rc = ppoll(fds, n, wait, NULL);
    int err = errno;
    hil_os_leave(released);
    if (rc < 0) {
        errno = err;
        return -1;
    }
    int ready = 0;
    for (nfds_t i = 0; i + 1 < n; i++) {
        if (fds[i].revents & POLLNVAL) {
            errno = EBADF;
            return -1;
        }
    }
    if (r) FD_ZERO(r);
    if (w) FD_ZERO(w);
    if (e) FD_ZERO(e);
    for (nfds_t i = 0; i + 1 < n; i++) {
        int fd = fds[i].fd;
        short got = fds[i].revents;
        if ((fds[i].events & POLLIN) && (got & (POLLIN | POLLHUP | POLLERR))) FD_SET(fd, r), ready++;
        if ((fds[i].events & POLLOUT) && (got & (POLLOUT | POLLERR))) FD_SET(fd, w), ready++;
        if ((fds[i].events & POLLPRI) && (got & POLLPRI)) FD_SET(fd, e), ready++;
    }
    return ready;
}

static int mixed_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout) {
    if (nfds < 0 || nfds > FD_SETSIZE) {
        errno = EINVAL;
        return -1;
    }
    /* the UART descriptors leave the sets; the rest is for the sockets' select */
    fd_set ur, uw, ue;
    FD_ZERO(&ur);
    FD_ZERO(&uw);
    FD_ZERO(&ue);
    struct hil_uart_select me = {.wake_fd = -1};
    bool others = false;
    for (int fd = 0; fd < nfds; fd++) {
        bool in_r = set_has(r, fd), in_w = set_has(w, fd), in_e = set_has(e, fd);
        if (!in_r && !in_w && !in_e) continue;
        int port = hil_uart_vfs_port(fd);
        if (port < 0) {
            others = true;
            continue;
        }
        if (in_r) FD_SET(fd, &ur), FD_CLR(fd, r), me.want[port] |= HIL_UART_NOTE_READ;
        if (in_w) FD_SET(fd, &uw), FD_CLR(fd, w), me.want[port] |= HIL_UART_NOTE_WRITE;
        if (in_e) FD_SET(fd, &ue), FD_CLR(fd, e), me.want[port] |= HIL_UART_NOTE_ERROR;
    }
    if (others && !hil_virtual) {
        me.wake_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
        if (me.wake_fd < 0) return -1;
    }
    me.wake_object = others ? hil_vnet_event() : (const void *)&me;
    hil_lock();
    if (hil_uart_vfs_start_select_locked(&me) < 0) {
        hil_unlock();
        if (me.wake_fd >= 0) __real_close(me.wake_fd);
        errno = EINTR;
        return -1;
    }
    hil_unlock();

    int ready = 0;
    if (others && hil_virtual) {
        ready = hil_vnet_select(nfds, r, w, e, timeout, &me.triggered);
    } else if (others) {
        ready = host_select(nfds, r, w, e, timeout, me.wake_fd);
    } else {
        if (r) FD_ZERO(r);
        if (w) FD_ZERO(w);
        if (e) FD_ZERO(e);
        TickType_t ticks = portMAX_DELAY;
        if (timeout) {
            uint32_t ms = (uint32_t)(timeout->tv_sec * 1000 + timeout->tv_usec / 1000);
            ticks = (ms + portTICK_PERIOD_MS - 1) / portTICK_PERIOD_MS + 1; /* at least the timeout */
        }
        hil_lock();
        uint64_t deadline = hil_ticks_deadline_ns(ticks);
        while (!me.triggered && hil_wait_locked(&me, deadline)) {
        }
        hil_unlock();
    }

    hil_lock();
    hil_uart_vfs_end_select_locked(&me);
    hil_unlock();
    if (me.wake_fd >= 0) __real_close(me.wake_fd);
    if (ready < 0) return -1;
    for (int fd = 0; fd < nfds; fd++) {
        int port = hil_uart_vfs_port(fd);
        if (port < 0) continue;
        if (FD_ISSET(fd, &ur) && (me.got[port] & HIL_UART_NOTE_READ)) FD_SET(fd, r), ready++;
        if (FD_ISSET(fd, &uw) && (me.got[port] & HIL_UART_NOTE_WRITE)) FD_SET(fd, w), ready++;
        if (FD_ISSET(fd, &ue) && (me.got[port] & HIL_UART_NOTE_ERROR)) FD_SET(fd, e), ready++;
    }
    return ready;
}

/* ESP-IDF's newlib poll(): select() underneath (a descriptor asked for input or output is asked
 * for errors too; the count is select's). */
static int mixed_poll(struct pollfd *fds, nfds_t nfds, int timeout_ms) {
    if (!fds) {
        errno = ENOENT;
        return -1;
    }
    struct timeval tv = {.tv_sec = timeout_ms / 1000, .tv_usec = (timeout_ms % 1000) * 1000};
    fd_set r, w, e;
    FD_ZERO(&r);
    FD_ZERO(&w);
    FD_ZERO(&e);
    int max_fd = -1, invalid = 0;
    for (nfds_t i = 0; i < nfds; i++) {
        fds[i].revents = 0;
        if (fds[i].fd < 0) continue;
        if (fds[i].fd >= FD_SETSIZE) {
            fds[i].revents |= POLLNVAL;
            invalid++;
            continue;
        }
        if (fds[i].events & (POLLIN | POLLRDNORM | POLLRDBAND | POLLPRI)) {
            FD_SET(fds[i].fd, &r);
            FD_SET(fds[i].fd, &e);
            max_fd = MAX(max_fd, fds[i].fd);
        }
        if (fds[i].events & (POLLOUT | POLLWRNORM | POLLWRBAND)) {
            FD_SET(fds[i].fd, &w);
            FD_SET(fds[i].fd, &e);
            max_fd = MAX(max_fd, fds[i].fd);
        }
    }
    int ready = mixed_select(max_fd + 1, &r, &w, &e, timeout_ms < 0 ? NULL : &tv);
    if (ready <= 0) return ready;
    for (nfds_t i = 0; i < nfds; i++) {
        if (fds[i].fd < 0 || fds[i].fd >= FD_SETSIZE) continue;
        if (FD_ISSET(fds[i].fd, &r)) fds[i].revents |= POLLIN;
        if (FD_ISSET(fds[i].fd, &w)) fds[i].revents |= POLLOUT;
        if (FD_ISSET(fds[i].fd, &e)) fds[i].revents |= POLLERR;
    }
    return invalid + ready;
}

int esp_vfs_select(int nfds, fd_set *readfds, fd_set *writefds, fd_set *errorfds, struct timeval *timeout) {
    return select(nfds, readfds, writefds, errorfds, timeout);
}

int __wrap_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout) {
    if (hil_uart_vfs_in_sets(nfds, r, w, e)) return mixed_select(nfds, r, w, e, timeout);
    if (hil_virtual) return hil_vnet_select(nfds, r, w, e, timeout, NULL);
    struct pollfd waits[HIL_OS_FDS];
    size_t n = 0;
    for (int fd = 0; fd < nfds && fd < FD_SETSIZE && n < HIL_OS_FDS; fd++) {
        short events = (short)((r && FD_ISSET(fd, r) ? POLLIN : 0) | (w && FD_ISSET(fd, w) ? POLLOUT : 0));
        if (events) waits[n++] = (struct pollfd){.fd = fd, .events = events};
    }
    bool released = hil_os_enter_waiting(waits, n);
    int result = __real_select(nfds, r, w, e, timeout);
    int err = errno;
    hil_os_leave(released);
    errno = err;
    return result;
}

int __wrap_poll(struct pollfd *fds, nfds_t nfds, int timeout) {
    if (hil_uart_vfs_in_pollfds(fds, nfds)) return mixed_poll(fds, nfds, timeout);
    if (hil_virtual) return hil_vnet_poll(fds, nfds, timeout);
    bool released = hil_os_enter_waiting(fds, nfds < HIL_OS_FDS ? nfds : HIL_OS_FDS);
    int result = __real_poll(fds, nfds, timeout);
    int err = errno;
    hil_os_leave(released);
    errno = err;
    return result;
}
