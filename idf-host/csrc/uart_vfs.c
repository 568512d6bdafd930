/* The UART VFS, after ESP-IDF 5.2's components/vfs/vfs_uart.c (5.3+: esp_driver_uart/src/
 * uart_vfs.c): open("/dev/uart/N") gives a descriptor (held on /dev/null, so its number is the
 * app's own) that read, write, fcntl, close, select and poll act on.
 *
 * Per port, as ESP-IDF keeps it (not per descriptor): non-blocking or not (O_NONBLOCK at open,
 * fcntl), the driver's functions or the plain ones (uart_vfs_dev_use_driver / _use_nonblocking:
 * the plain ones, the default, read the RX FIFO without waiting and write straight to the line),
 * line endings (CONFIG_NEWLIB_STDOUT/STDIN_LINE_ENDING: LF sent as CRLF, CR received as LF). A
 * read takes characters one at a time until the count, a newline, or none comes (-1 EWOULDBLOCK
 * when it got nothing); with the driver and blocking, each character waits as long as it takes.
 *
 * select(): the VFS's hooks, as vfs_uart.c's uart_start_select and uart_end_select — a select
 * registers for its ports, and the driver's ISR notifies it through the callback installed with
 * uart_set_select_notif_callback (driver/uart_select.h); the select itself is select.c's.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "hil_drivers.h"
#include "driver/uart.h"
#include "driver/uart_select.h"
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

static bool valid_port(int port) { return port >= 0 && port < UART_NUM_MAX; }

int hil_uart_vfs_port(int fd) {
    if (fd < 0 || fd >= MAX_FD) return -1;
    return __atomic_load_n(&fd_port[fd], __ATOMIC_ACQUIRE) - 1;
}

/* "/dev/uart" or below it: the VFS's mount point. */
static bool uart_path(const char *path) {
    return path && strncmp(path, "/dev/uart", 9) == 0 && (path[9] == '\0' || path[9] == '/');
}

static int open_uart(const char *path, int flags) {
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
    if (uart_path(path)) return open_uart(path, flags);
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

/* ---- select's hooks ---- */

static struct hil_uart_select *selects;

/* esp_vfs_select_triggered: the select ends (its semaphore is given). */
static void trigger(struct hil_uart_select *s) {
    if (s->triggered) return;
    s->triggered = true;
    if (s->wake_fd >= 0) {
        uint64_t one = 1;
        ssize_t r = __real_write(s->wake_fd, &one, sizeof one);
        (void)r;
    } else {
        hil_ready_waiters_locked(s->wake_object);
    }
}

/* The driver's ISR tells the selects waiting on `port`. */
static void select_notif_callback_isr(uart_port_t port, uart_select_notif_t notif, BaseType_t *task_woken) {
    (void)task_woken;
    uint8_t note = (uint8_t)(1u << notif);
    for (struct hil_uart_select *s = selects; s; s = s->next) {
        if (!(s->want[port] & note)) continue;
        s->got[port] |= note;
        trigger(s);
    }
}

int hil_uart_vfs_start_select_locked(struct hil_uart_select *s) {
    for (int port = 0; port < UART_NUM_MAX; port++)
        if (s->want[port] && !uart_is_driver_installed(port)) return -1; /* ESP_ERR_INVALID_STATE */
    s->next = selects;
    selects = s;
    for (int port = 0; port < UART_NUM_MAX; port++) {
        if (s->want[port]) uart_set_select_notif_callback(port, select_notif_callback_isr);
        if ((s->want[port] & HIL_UART_NOTE_READ) && hil_uart_buffered_locked(port) > 0) {
            s->got[port] |= HIL_UART_NOTE_READ; /* signalled at once when data is buffered */
            trigger(s);
        }
    }
    return 0;
}

void hil_uart_vfs_end_select_locked(struct hil_uart_select *s) {
    for (struct hil_uart_select **p = &selects; *p; p = &(*p)->next) {
        if (*p == s) {
            *p = s->next;
            break;
        }
    }
    if (!selects)
        for (int port = 0; port < UART_NUM_MAX; port++) uart_set_select_notif_callback(port, NULL);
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
