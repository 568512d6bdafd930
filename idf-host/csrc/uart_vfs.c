/* The UART VFS, after ESP-IDF 5.2's components/vfs/vfs_uart.c (5.3+: esp_driver_uart/src/
 * uart_vfs.c) and vfs.c's esp_vfs_select: open("/dev/uart/N") gives a descriptor (held on
 * /dev/null, so its number is the app's own) that read, write, fcntl, close, select and poll act on.
 *
 * Per port, as ESP-IDF keeps it (not per descriptor): non-blocking or not (O_NONBLOCK at open,
 * fcntl), the driver's functions or the plain ones (uart_vfs_dev_use_driver / _use_nonblocking:
 * the plain ones, the default, read the RX FIFO without waiting and write straight to the line),
 * line endings (CONFIG_NEWLIB_STDOUT/STDIN_LINE_ENDING: LF sent as CRLF, CR received as LF). A
 * read takes characters one at a time until the count, a newline, or none comes (-1 EWOULDBLOCK
 * when it got nothing); with the driver and blocking, each character waits as long as it takes.
 *
 * select(): esp_vfs_select's rules. A UART is readable if its ring buffer holds bytes when select
 * starts, or when the driver's ISR notifies it (a UART_DATA chunk: not a pattern's); in errorfds on
 * an RX FIFO overflow; writable only when a write through a TX ring buffer (tx_buffer_size > 0)
 * completes. With sockets (or host descriptors) in the sets too, lwIP's select waits, with its
 * timeout, and a UART notification ends it; with UARTs only, the wait is ceil(ms / tick) + 1 ticks.
 * A UART whose driver is not installed makes select fail with EINTR. poll() is ESP-IDF's newlib
 * poll on top of select. On the virtual clock every wait is the scheduler's (block_on with a
 * deadline); on the real clock a select that includes host descriptors polls them together with an
 * eventfd the UART notifications write. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/param.h>
#include <unistd.h>
#include "hil_internal.h"
#include "vnet.h"
#include "driver/uart.h"
#include "driver/uart_vfs.h"
#include "esp_vfs.h"
#include "esp_vfs_dev.h"

#define MAX_FD 1024
#define NONE (-1)

#if CONFIG_NEWLIB_STDOUT_LINE_ENDING_LF
#define DEFAULT_TX_MODE ESP_LINE_ENDINGS_LF
#elif CONFIG_NEWLIB_STDOUT_LINE_ENDING_CR
#define DEFAULT_TX_MODE ESP_LINE_ENDINGS_CR
#else
#define DEFAULT_TX_MODE ESP_LINE_ENDINGS_CRLF
#endif
#if CONFIG_NEWLIB_STDIN_LINE_ENDING_LF
#define DEFAULT_RX_MODE ESP_LINE_ENDINGS_LF
#elif CONFIG_NEWLIB_STDIN_LINE_ENDING_CRLF
#define DEFAULT_RX_MODE ESP_LINE_ENDINGS_CRLF
#else
#define DEFAULT_RX_MODE ESP_LINE_ENDINGS_CR
#endif

struct vfs_port {
    bool non_blocking, use_driver;
    int peek; /* one character pushed back by the CRLF look-ahead, or NONE */
    esp_line_endings_t tx_mode, rx_mode;
};

#define PORT_DEFAULTS {.peek = NONE, .tx_mode = DEFAULT_TX_MODE, .rx_mode = DEFAULT_RX_MODE}
static struct vfs_port ports[UART_NUM_MAX] = {PORT_DEFAULTS, PORT_DEFAULTS, PORT_DEFAULTS};

/* port + 1 of each /dev/uart descriptor (atomic), 0 for the others */
static signed char fd_port[MAX_FD];

int __real_open(const char *path, int flags, ...);
int __real_open64(const char *path, int flags, ...);
ssize_t __real_write(int fd, const void *buf, size_t n);

static bool valid_port(int port) { return port >= 0 && port < UART_NUM_MAX; }

int hil_uart_vfs_port(int fd) {
    if (fd < 0 || fd >= MAX_FD) return -1;
    return __atomic_load_n(&fd_port[fd], __ATOMIC_ACQUIRE) - 1;
}

/* "/dev/uart" or below it: the VFS's mount point. */
static bool uart_path(const char *path) {
    return path && strncmp(path, "/dev/uart", 9) == 0 && (path[9] == '\0' || path[9] == '/');
}

int hil_uart_vfs_open(const char *path, int flags) {
    int port = -1;
    for (int n = 0; n < UART_NUM_MAX; n++)
        if (path[9] == '/' && path[10] == (char)('0' + n) && path[11] == '\0') port = n;
    if (port < 0) {
        errno = ENOENT;
        return -1;
    }
    int fd = __real_open("/dev/null", O_RDWR | O_CLOEXEC);
    if (fd < 0) return -1;
    if (fd >= MAX_FD) {
        __real_close(fd);
        errno = ENFILE;
        return -1;
    }
    hil_lock();
    ports[port].non_blocking = (flags & O_NONBLOCK) == O_NONBLOCK;
    hil_unlock();
    __atomic_store_n(&fd_port[fd], (signed char)(port + 1), __ATOMIC_RELEASE);
    return fd;
}

/* open(2) of a /dev/uart path, or the libc `real` one (with its mode argument, when the flags
 * say there is one). */
static int open_via(int (*real)(const char *, int, ...), const char *path, int flags, va_list ap) {
    if (uart_path(path)) return hil_uart_vfs_open(path, flags);
    bool has_mode = (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE;
    return real(path, flags, has_mode ? (mode_t)va_arg(ap, int) : 0);
}

int __wrap_open(const char *path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    int fd = open_via(__real_open, path, flags, ap);
    va_end(ap);
    return fd;
}

int __wrap_open64(const char *path, int flags, ...) {
    va_list ap;
    va_start(ap, flags);
    int fd = open_via(__real_open64, path, flags, ap);
    va_end(ap);
    return fd;
}

int hil_uart_vfs_close(int fd) {
    __atomic_store_n(&fd_port[fd], 0, __ATOMIC_RELEASE);
    return __real_close(fd);
}

int hil_uart_vfs_fcntl(int fd, int cmd, long arg) {
    int port = hil_uart_vfs_port(fd);
    int result = 0;
    hil_lock();
    if (cmd == F_GETFL) {
        result = O_RDWR | (ports[port].non_blocking ? O_NONBLOCK : 0);
    } else if (cmd == F_SETFL) {
        ports[port].non_blocking = (arg & O_NONBLOCK) != 0;
    } else {
        result = -1;
        errno = ENOSYS;
    }
    hil_unlock();
    return result;
}

/* The next character: the pushed-back one, else the driver's (waiting unless non-blocking) or the
 * FIFO's. */
static int read_char(int port) {
    struct vfs_port *p = &ports[port];
    if (p->peek != NONE) {
        int c = p->peek;
        p->peek = NONE;
        return c;
    }
    if (!p->use_driver) return hil_uart_fifo_pop(port);
    uint8_t c;
    int n = uart_read_bytes(port, &c, 1, p->non_blocking ? 0 : portMAX_DELAY);
    return n <= 0 ? NONE : c;
}

ssize_t hil_uart_vfs_read(int fd, void *buf, size_t size) {
    int port = hil_uart_vfs_port(fd);
    struct vfs_port *p = &ports[port];
    char *out = buf;
    size_t received = 0;
    while (received < size) {
        int c = read_char(port);
        if (c == '\r') {
            if (p->rx_mode == ESP_LINE_ENDINGS_CR) {
                c = '\n';
            } else if (p->rx_mode == ESP_LINE_ENDINGS_CRLF) {
                int next = read_char(port);
                if (next == NONE) { /* cannot look ahead: keep the CR for the next read */
                    p->peek = c;
                    break;
                }
                if (next == '\n') c = '\n';
                else p->peek = next;
            }
        } else if (c == NONE) {
            break;
        }
        out[received++] = (char)c;
        if (c == '\n') break;
    }
    if (received > 0) return (ssize_t)received;
    errno = EWOULDBLOCK;
    return -1;
}

ssize_t hil_uart_vfs_write(int fd, const void *data, size_t size) {
    int port = hil_uart_vfs_port(fd);
    const struct vfs_port *p = &ports[port];
    const char *in = data;
    char *out = malloc(size * 2 + 1);
    if (!out) {
        errno = ENOMEM;
        return -1;
    }
    size_t n = 0;
    for (size_t i = 0; i < size; i++) {
        if (in[i] == '\n' && p->tx_mode != ESP_LINE_ENDINGS_LF) {
            out[n++] = '\r';
            if (p->tx_mode == ESP_LINE_ENDINGS_CR) continue;
        }
        out[n++] = in[i];
    }
    if (p->use_driver) uart_write_bytes(port, out, n);
    else hil_uart_tx_raw(port, out, n);
    free(out);
    return (ssize_t)size;
}

/* ---- the API of driver/uart_vfs.h (5.3; esp_vfs_dev.h spells 5.2's names as macros) ---- */

void uart_vfs_dev_register(void) {} /* /dev/uart is there from start-up, as ESP-IDF registers it */

static int set_line_endings(int port, esp_line_endings_t mode, bool rx) {
    if (!valid_port(port)) {
        errno = EBADF;
        return -1;
    }
    hil_lock();
    if (rx) ports[port].rx_mode = mode;
    else ports[port].tx_mode = mode;
    hil_unlock();
    return 0;
}

int uart_vfs_dev_port_set_rx_line_endings(int uart_num, esp_line_endings_t mode) {
    return set_line_endings(uart_num, mode, true);
}
int uart_vfs_dev_port_set_tx_line_endings(int uart_num, esp_line_endings_t mode) {
    return set_line_endings(uart_num, mode, false);
}

static void use_driver(int port, bool driver) {
    if (!valid_port(port)) return;
    hil_lock();
    ports[port].use_driver = driver;
    hil_unlock();
}

void uart_vfs_dev_use_nonblocking(int uart_num) { use_driver(uart_num, false); }
void uart_vfs_dev_use_driver(int uart_num) { use_driver(uart_num, true); }

void esp_vfs_dev_uart_set_rx_line_endings(esp_line_endings_t mode) {
    for (int n = 0; n < UART_NUM_MAX; n++) set_line_endings(n, mode, true);
}
void esp_vfs_dev_uart_set_tx_line_endings(esp_line_endings_t mode) {
    for (int n = 0; n < UART_NUM_MAX; n++) set_line_endings(n, mode, false);
}

int esp_vfs_select(int nfds, fd_set *readfds, fd_set *writefds, fd_set *errorfds, struct timeval *timeout) {
    return select(nfds, readfds, writefds, errorfds, timeout);
}

/* ---- select ---- */

/* One select() waiting on UARTs: what it asks for, what the ISR has told it (per port). */
struct waiter {
    uint8_t want[UART_NUM_MAX], got[UART_NUM_MAX];
    bool triggered;
    int wake_fd;             /* real clock with host descriptors: an eventfd their poll watches */
    const void *wake_object; /* else what the selecting task blocks on */
    struct waiter *next;
};

static struct waiter *waiters;

/* esp_vfs_select_triggered: the select ends (its semaphore is given). */
static void trigger(struct waiter *w) {
    if (w->triggered) return;
    w->triggered = true;
    if (w->wake_fd >= 0) {
        uint64_t one = 1;
        ssize_t r = __real_write(w->wake_fd, &one, sizeof one);
        (void)r;
    } else {
        hil_ready_waiters_locked(w->wake_object);
    }
}

void hil_uart_select_notify_locked(int port, int note) {
    for (struct waiter *w = waiters; w; w = w->next) {
        if (!(w->want[port] & note)) continue;
        w->got[port] |= (uint8_t)note;
        trigger(w);
    }
}

static bool set_has(const fd_set *s, int fd) { return s && FD_ISSET(fd, s); }

bool hil_uart_vfs_in_sets(int nfds, const fd_set *r, const fd_set *w, const fd_set *e) {
    for (int fd = 0; fd < nfds && fd < FD_SETSIZE && fd < MAX_FD; fd++)
        if ((set_has(r, fd) || set_has(w, fd) || set_has(e, fd)) && hil_uart_vfs_port(fd) >= 0) return true;
    return false;
}

bool hil_uart_vfs_in_pollfds(const struct pollfd *fds, nfds_t nfds) {
    for (nfds_t i = 0; fds && i < nfds; i++)
        if (hil_uart_vfs_port(fds[i].fd) >= 0) return true;
    return false;
}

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

int hil_uart_vfs_select(int nfds, fd_set *r, fd_set *w, fd_set *e, struct timeval *timeout) {
    if (nfds < 0 || nfds > FD_SETSIZE) {
        errno = EINVAL;
        return -1;
    }
    /* the UART descriptors leave the sets; the rest is for the sockets' select */
    fd_set ur, uw, ue;
    FD_ZERO(&ur);
    FD_ZERO(&uw);
    FD_ZERO(&ue);
    struct waiter me = {.wake_fd = -1};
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
    for (int port = 0; port < UART_NUM_MAX; port++) {
        if (me.want[port] && !uart_is_driver_installed(port)) { /* uart_start_select's ESP_ERR_INVALID_STATE */
            hil_unlock();
            if (me.wake_fd >= 0) __real_close(me.wake_fd);
            errno = EINTR;
            return -1;
        }
    }
    me.next = waiters;
    waiters = &me;
    for (int port = 0; port < UART_NUM_MAX; port++) {
        if ((me.want[port] & HIL_UART_NOTE_READ) && hil_uart_buffered_locked(port) > 0) {
            me.got[port] |= HIL_UART_NOTE_READ; /* signalled at once when data is buffered */
            trigger(&me);
        }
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
    for (struct waiter **p = &waiters; *p; p = &(*p)->next) {
        if (*p == &me) {
            *p = me.next;
            break;
        }
    }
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
int hil_uart_vfs_poll(struct pollfd *fds, nfds_t nfds, int timeout_ms) {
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
    int ready = hil_uart_vfs_select(max_fd + 1, &r, &w, &e, timeout_ms < 0 ? NULL : &tv);
    if (ready <= 0) return ready;
    for (nfds_t i = 0; i < nfds; i++) {
        if (fds[i].fd < 0 || fds[i].fd >= FD_SETSIZE) continue;
        if (FD_ISSET(fds[i].fd, &r)) fds[i].revents |= POLLIN;
        if (FD_ISSET(fds[i].fd, &w)) fds[i].revents |= POLLOUT;
        if (FD_ISSET(fds[i].fd, &e)) fds[i].revents |= POLLERR;
    }
    return invalid + ready;
}
