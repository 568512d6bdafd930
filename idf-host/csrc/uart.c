/* The UART driver's API after ESP-IDF 5.2's components/driver/uart/uart.c: configuration, install
 * and delete, reads from the RX ring buffer (uart_read_bytes), writes, flushes and pattern
 * detection; the RX path under it is uart_rx.c.
 *
 * UARTs 1 and 2 are wires to the rig on the virtual clock (HIL_VCLOCK_FD): writes are messages to
 * it. On the real clock UART_NUM_n is the device in env HIL_UART_<n> (HIL_SERIAL also names UART 2;
 * UART 0 without a path is the console, stdin/stdout) in raw mode at the configured baud; writes go
 * straight out to it. A UART without a device is an unconnected line: the driver installs, reads
 * time out with no data, writes go nowhere. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <unistd.h>
#include "uart_state.h"

/* ESP-IDF's uart.c: the pattern queue's default length. */
#define PATTERN_QUEUE_DEFAULT 10
/* The ESP32's AT_CMD register fields (UART_RX_GAP_TOUT_V, UART_PRE/POST_IDLE_NUM_V). */
#define PATTERN_FIELD_MAX 0xffffff

/* UART 0 stays the console; the others are wired to the rig on the virtual clock. */
static bool on_rig(uart_port_t n) { return hil_virtual && n != UART_NUM_0; }

struct uart hil_uarts[UART_NUM_MAX] = {{.rfd = -1, .wfd = -1}, {.rfd = -1, .wfd = -1}, {.rfd = -1, .wfd = -1}};

static bool valid(uart_port_t n) { return n >= 0 && n < UART_NUM_MAX; }

static speed_t baud_constant(int baud) {
    static const struct {
        int baud;
        speed_t constant;
    } table[] = {{1200, B1200}, {2400, B2400}, {4800, B4800}, {9600, B9600}, {19200, B19200}, {38400, B38400},
                 {57600, B57600}, {115200, B115200}, {230400, B230400}, {460800, B460800}, {500000, B500000},
                 {921600, B921600}, {1000000, B1000000}, {2000000, B2000000}};
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (table[i].baud == baud) return table[i].constant;
    return 0;
}

static void apply_termios(uart_port_t n) {
    struct uart *u = &hil_uarts[n];
    if (u->rfd < 0 || !isatty(u->rfd) || !u->configured) return;
    struct termios tio;
    if (tcgetattr(u->rfd, &tio) != 0) return;
    cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    tio.c_cflag &= ~(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
    static const tcflag_t sizes[] = {CS5, CS6, CS7, CS8};
    tio.c_cflag |= u->config.data_bits < UART_DATA_BITS_MAX ? sizes[u->config.data_bits] : CS8;
    if (u->config.parity == UART_PARITY_EVEN) tio.c_cflag |= PARENB;
    if (u->config.parity == UART_PARITY_ODD) tio.c_cflag |= PARENB | PARODD;
    if (u->config.stop_bits == UART_STOP_BITS_2) tio.c_cflag |= CSTOPB;
    if (u->config.flow_ctrl != UART_HW_FLOWCTRL_DISABLE) tio.c_cflag |= CRTSCTS;
    tio.c_cc[VMIN] = 0;
    tio.c_cc[VTIME] = 0;
    speed_t speed = baud_constant(u->config.baud_rate);
    if (speed) cfsetspeed(&tio, speed);
    else hil_log('W', "uart", "UART%d: baud %d has no host equivalent; keeping the device's", n, u->config.baud_rate);
    tcsetattr(u->rfd, TCSANOW, &tio);
}

/* Opens the port's device on first use. */
static esp_err_t ensure_open(uart_port_t n) {
    struct uart *u = &hil_uarts[n];
    if (u->rfd >= 0 || on_rig(n)) return ESP_OK;
    char var[16];
    snprintf(var, sizeof var, "HIL_UART_%d", n);
    const char *path = getenv(var);
    if ((!path || !*path) && n == UART_NUM_2) path = getenv("HIL_SERIAL");
    if (!path || !*path) {
        if (n == UART_NUM_0) {
            u->rfd = STDIN_FILENO;
            u->wfd = STDOUT_FILENO;
            return ESP_OK;
        }
        /* on the chip a UART always exists: without a device it is a line nobody drives */
        if (!u->unconnected)
            hil_log('W', "uart",
                    "UART%d has no device (%s is unset): an unconnected line, reads time out, writes go nowhere", n,
                    var);
        u->unconnected = true;
        return ESP_OK;
    }
    int fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        hil_log('E', "uart", "UART%d: cannot open %s (%s=%s): %s", n, path, var, path, strerror(errno));
        return ESP_FAIL;
    }
    u->rfd = u->wfd = fd;
    apply_termios(n);
    return ESP_OK;
}

/* ---- the driver's API ---- */

esp_err_t uart_param_config(uart_port_t n, const uart_config_t *config) {
    if (!valid(n) || !config) return ESP_ERR_INVALID_ARG;
    hil_uarts[n].config = *config;
    hil_uarts[n].configured = true;
    hil_lock();
    hil_uarts[n].fifo_len = 0; /* uart_hal_rxfifo_rst */
    hil_unlock();
    esp_err_t err = ensure_open(n);
    if (err == ESP_OK) apply_termios(n);
    return err;
}

esp_err_t uart_driver_install(uart_port_t n, int rx_buffer_size, int tx_buffer_size, int queue_size,
                              QueueHandle_t *uart_queue, int intr_alloc_flags) {
    (void)intr_alloc_flags;
    /* ESP-IDF's checks and codes: rx > SOC_UART_FIFO_LEN, tx 0 or > SOC_UART_FIFO_LEN, else ESP_FAIL */
    if (!valid(n)) return ESP_FAIL;
    if (rx_buffer_size <= UART_FIFO_LEN) {
        hil_log('E', "uart", "uart_driver_install(UART%d): uart rx buffer length error (%d <= %d)", n, rx_buffer_size,
                UART_FIFO_LEN);
        return ESP_FAIL;
    }
    if (tx_buffer_size != 0 && tx_buffer_size <= UART_FIFO_LEN) {
        hil_log('E', "uart", "uart_driver_install(UART%d): uart tx buffer length error (%d)", n, tx_buffer_size);
        return ESP_FAIL;
    }
    if (hil_uarts[n].installed) {
        hil_log('E', "uart", "UART driver already installed");
        return ESP_FAIL;
    }
    esp_err_t err = ensure_open(n);
    if (err != ESP_OK) return err;
    uint8_t *ring = calloc(1, (size_t)rx_buffer_size);
    int *positions = calloc(PATTERN_QUEUE_DEFAULT, sizeof(int));
    QueueHandle_t events = queue_size > 0 ? xQueueCreate((UBaseType_t)queue_size, sizeof(uart_event_t)) : NULL;
    if (!ring || !positions || (queue_size > 0 && !events)) {
        free(ring);
        free(positions);
        vQueueDelete(events);
        hil_log('E', "uart", "UART driver malloc error");
        return ESP_FAIL;
    }
    hil_lock();
    struct uart *u = &hil_uarts[n];
    u->ring = ring;
    u->ring_cap = (size_t)rx_buffer_size;
    u->ring_head = u->ring_len = 0;
    u->stash_len = 0;
    u->rx_held = false;
    u->events = events;
    u->tx_buffer_size = tx_buffer_size;
    u->pat_pos = positions;
    u->pat_len = PATTERN_QUEUE_DEFAULT;
    u->pat_rd = u->pat_wr = 0;
    u->pat_flag = false;
    u->installed = true;
    hil_unlock();
    if (uart_queue) {
        *uart_queue = events;
        if (events) hil_log('I', "uart", "queue free spaces: %d", (int)uxQueueSpacesAvailable(events));
    }
    hil_uart_start_line(n);
    return ESP_OK;
}

esp_err_t uart_driver_delete(uart_port_t n) {
    if (!valid(n)) return ESP_FAIL;
    hil_lock();
    struct uart *u = &hil_uarts[n];
    bool was = u->installed;
    u->installed = false;
    uint8_t *ring = u->ring;
    int *positions = u->pat_pos;
    QueueHandle_t events = u->events;
    u->ring = NULL;
    u->ring_cap = u->ring_head = u->ring_len = u->stash_len = 0;
    u->rx_held = false;
    u->pat_pos = NULL;
    u->events = NULL;
    hil_unlock();
    if (!was) hil_log('I', "uart", "ALREADY NULL");
    free(ring);
    free(positions);
    vQueueDelete(events);
    return ESP_OK;
}

bool uart_is_driver_installed(uart_port_t n) { return valid(n) && hil_uarts[n].installed; }

esp_err_t uart_set_baudrate(uart_port_t n, uint32_t baudrate) {
    if (!valid(n)) return ESP_ERR_INVALID_ARG;
    hil_uarts[n].config.baud_rate = (int)baudrate;
    hil_uarts[n].configured = true;
    apply_termios(n);
    return ESP_OK;
}

esp_err_t uart_get_baudrate(uart_port_t n, uint32_t *baudrate) {
    if (!valid(n) || !baudrate) return ESP_ERR_INVALID_ARG;
    *baudrate = (uint32_t)hil_uarts[n].config.baud_rate;
    return ESP_OK;
}

/* Pins are not routed on the host. 5.x's function (parenthesised: 6.x's header makes the name a
 * macro) and 6.x's seven-argument one. */
esp_err_t(uart_set_pin)(uart_port_t n, int tx, int rx, int rts, int cts) {
    (void)tx;
    (void)rx;
    (void)rts;
    (void)cts;
    return valid(n) ? ESP_OK : ESP_ERR_INVALID_ARG;
}

esp_err_t _uart_set_pin6(uart_port_t n, int tx, int rx, int rts, int cts, int dtr, int dsr) {
    (void)dtr;
    (void)dsr;
    return (uart_set_pin)(n, tx, rx, rts, cts);
}

/* The ESP32's UART_LOOPBACK: TX wired to RX inside the chip; the bytes do not go out on the wire
 * (the rig or the device) while it is on. */
esp_err_t uart_set_loop_back(uart_port_t n, bool loop_back_en) {
    if (!valid(n)) {
        hil_log('E', "uart", "%s(%d): uart_num error", __func__, __LINE__);
        return ESP_ERR_INVALID_ARG;
    }
    hil_uarts[n].loop_back = loop_back_en;
    return ESP_OK;
}

esp_err_t uart_set_mode(uart_port_t n, uart_mode_t mode) {
    (void)mode;
    return valid(n) ? ESP_OK : ESP_ERR_INVALID_ARG;
}

/* Logs and returns false unless the driver of `n` is installed. */
static bool driver_ready(uart_port_t n, const char *call) {
    if (valid(n) && hil_uarts[n].installed) return true;
    hil_log('E', "uart", "%s on UART%d: uart driver error (not installed)", call, n);
    return false;
}

/* uart_read_bytes, after ESP-IDF 5.x: each chunk taken restarts the timeout (every
 * xRingbufferReceiveUpTo gets the whole ticks_to_wait); the read ends at the count, or when a wait
 * for the next chunk times out, returning what came; 0 ticks takes what is buffered now. */
int uart_read_bytes(uart_port_t n, void *buf, uint32_t length, TickType_t ticks) {
    if (!driver_ready(n, "uart_read_bytes") || !buf) return -1;
    struct uart *u = &hil_uarts[n];
    uint8_t *out = buf;
    uint32_t got = 0;
    bool timed_out = false;
    hil_lock();
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    while (got < length && u->installed) {
        size_t taken = hil_uart_ring_take(u, out + got, length - got);
        if (taken > 0) {
            got += (uint32_t)taken;
            hil_uart_pattern_taken(u, taken);
            if (!hil_uart_rx_release(n, u)) hil_wait_locked(&u->stash, hil_ticks_deadline_ns(1));
            deadline = hil_ticks_deadline_ns(ticks);
            timed_out = false;
            continue;
        }
        if (u->rx_held && hil_uart_rx_release(n, u)) continue;
        if (ticks == 0 || timed_out) break;
        timed_out = !hil_wait_locked(u, deadline);
    }
    hil_unlock();
    return (int)got;
}

/* The bytes out on the wire: a message to the rig, or the device. */
static void tx_out(uart_port_t n, const uint8_t *p, size_t size) {
    if (hil_uarts[n].loop_back) {
        hil_uart_rx_loop_back(n, p, size);
        return;
    }
    if (on_rig(n)) {
        uint8_t port = (uint8_t)n;
        hil_lock();
        hil_link_send_locked(HIL_MSG_UART_TX, &port, 1, p, size);
        hil_unlock();
        return;
    }
    int fd = hil_uarts[n].wfd;
    size_t done = 0;
    while (fd >= 0 && done < size) {
        ssize_t w = write(fd, p + done, size - done);
        if (w > 0) {
            done += (size_t)w;
        } else if (w < 0 && errno == EINTR) {
            continue;
        } else if (w < 0 && errno == EAGAIN) {
            /* TX buffer full: block off the CPU like the driver's TX ring buffer would */
            struct pollfd pfd = {.fd = fd, .events = POLLOUT};
            bool released = hil_os_enter();
            __real_poll(&pfd, 1, 100);
            hil_os_leave(released);
        } else {
            break; /* the other end is gone: the bytes are lost on the wire, as on a real UART */
        }
    }
}

int uart_write_bytes(uart_port_t n, const void *src, size_t size) {
    if (!driver_ready(n, "uart_write_bytes") || !src) return -1;
    tx_out(n, src, size);
    /* with a TX ring buffer the ISR notifies select() when an item has gone out */
    hil_lock();
    if (hil_uarts[n].installed && hil_uarts[n].tx_buffer_size > 0) {
        hil_uart_select_notify(n, &hil_uarts[n], UART_SELECT_WRITE_NOTIF);
        hil_wake_locked(&hil_uart_isr_yield);
    }
    hil_unlock();
    return (int)size;
}

int uart_tx_chars(uart_port_t n, const char *buffer, uint32_t len) { return uart_write_bytes(n, buffer, len); }

/* Discards the ring buffer, the held-back chunk and the FIFO, as ESP-IDF's uart_flush_input (the
 * pattern positions move with the bytes dropped). */
esp_err_t uart_flush_input(uart_port_t n) {
    if (!driver_ready(n, "uart_flush_input")) return ESP_FAIL;
    struct uart *u = &hil_uarts[n];
    if (!on_rig(n) && u->rfd >= 0 && u->rfd != STDIN_FILENO && isatty(u->rfd)) tcflush(u->rfd, TCIFLUSH);
    hil_lock();
    hil_uart_pattern_taken(u, u->ring_len + (u->rx_held ? u->stash_len : 0));
    hil_uart_rx_reset(u);
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_flush(uart_port_t n) { return uart_flush_input(n); }

/* The ring buffer's bytes (rx_buffered_len): a held-back chunk and the FIFO do not count yet. */
esp_err_t uart_get_buffered_data_len(uart_port_t n, size_t *size) {
    if (!driver_ready(n, "uart_get_buffered_data_len") || !size) return ESP_FAIL;
    hil_lock();
    *size = hil_uarts[n].ring_len;
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_wait_tx_done(uart_port_t n, TickType_t ticks_to_wait) {
    (void)ticks_to_wait;
    return driver_ready(n, "uart_wait_tx_done") ? ESP_OK : ESP_FAIL;
}

/* ---- pattern detection ---- */

esp_err_t uart_enable_pattern_det_baud_intr(uart_port_t n, char pattern_chr, uint8_t chr_num, int chr_tout,
                                            int post_idle, int pre_idle) {
    if (!valid(n)) return ESP_FAIL;
    if (chr_tout < 0 || chr_tout > PATTERN_FIELD_MAX || post_idle < 0 || post_idle > PATTERN_FIELD_MAX ||
        pre_idle < 0 || pre_idle > PATTERN_FIELD_MAX) {
        hil_log('E', "uart", "uart pattern set error");
        return ESP_FAIL;
    }
    hil_lock();
    struct uart *u = &hil_uarts[n];
    u->pat_chr = (uint8_t)pattern_chr;
    u->pat_num = chr_num;
    u->pat_gap_bits = (uint32_t)chr_tout;
    u->pat_post_bits = (uint32_t)post_idle;
    u->pat_pre_bits = (uint32_t)pre_idle;
    u->pat_run = 0;
    u->pat_enabled = true;
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_disable_pattern_det_intr(uart_port_t n) {
    if (!valid(n)) return ESP_FAIL;
    hil_lock();
    hil_uarts[n].pat_enabled = false;
    hil_uarts[n].pat_run = 0;
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_pattern_queue_reset(uart_port_t n, int queue_length) {
    if (!valid(n)) return ESP_FAIL;
    if (!hil_uarts[n].installed) return ESP_ERR_INVALID_STATE;
    int *positions = queue_length >= 0 ? malloc((size_t)queue_length * sizeof(int) + 1) : NULL;
    if (!positions) return ESP_ERR_NO_MEM;
    hil_lock();
    int *old = hil_uarts[n].pat_pos;
    hil_uarts[n].pat_pos = positions;
    hil_uarts[n].pat_len = queue_length;
    hil_uarts[n].pat_rd = hil_uarts[n].pat_wr = 0;
    hil_unlock();
    free(old);
    return ESP_OK;
}

/* The oldest position, removed (`pop`) or left; -1 when none. */
static int pattern_head(uart_port_t n, bool pop) {
    if (!driver_ready(n, pop ? "uart_pattern_pop_pos" : "uart_pattern_get_pos")) return -1;
    hil_lock();
    struct uart *u = &hil_uarts[n];
    int pos = -1;
    if (u->pat_pos && u->pat_rd != u->pat_wr) {
        pos = u->pat_pos[u->pat_rd];
        if (pop && ++u->pat_rd >= u->pat_len) u->pat_rd = 0;
    }
    hil_unlock();
    return pos;
}

int uart_pattern_pop_pos(uart_port_t n) { return pattern_head(n, true); }
int uart_pattern_get_pos(uart_port_t n) { return pattern_head(n, false); }

/* ---- for the VFS (uart_vfs.c) ---- */

void uart_set_select_notif_callback(uart_port_t n, uart_select_notif_callback_t callback) {
    if (valid(n)) hil_uarts[n].select_notify = callback;
}

size_t hil_uart_buffered_locked(int port) { return valid(port) ? hil_uarts[port].ring_len : 0; }

int hil_uart_fifo_pop(int port) {
    if (!valid(port)) return -1;
    struct uart *u = &hil_uarts[port];
    int c = -1;
    if (!hil_virtual && !u->line_thread) {
        /* no line thread yet: the device's own buffer is the FIFO */
        struct pollfd pfd = {.fd = u->rfd, .events = POLLIN};
        uint8_t b;
        if (u->rfd >= 0 && __real_poll(&pfd, 1, 0) > 0 && (pfd.revents & POLLIN) && __real_read(u->rfd, &b, 1) == 1)
            c = b;
        return c;
    }
    hil_lock();
    if (u->fifo_len > 0) {
        c = u->fifo[0];
        memmove(u->fifo, u->fifo + 1, --u->fifo_len);
    }
    hil_unlock();
    return c;
}

void hil_uart_tx_raw(int port, const void *bytes, size_t n) {
    if (!valid(port) || ensure_open(port) != ESP_OK) return;
    tx_out(port, bytes, n);
}
