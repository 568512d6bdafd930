/* UART driver after ESP-IDF 5.2's components/driver/uart/uart.c, with the hardware under it: the
 * RX line, the 128-byte RX FIFO, the pattern (AT_CMD) detector and the interrupts they raise. One
 * place takes every byte in — rx_arrive() — and turns it into what the chip's ISR makes of it:
 * chunks in the RX ring buffer, the events of the queue uart_driver_install returns, pattern
 * positions and select() notifications.
 *
 * Where bytes come from. Virtual clock (HIL_VCLOCK_FD): UARTs 1 and 2 are wires to the rig
 * (vlink.c) and each UART_RX message is one burst, at the instant the rig delivers it. Real clock:
 * UART_NUM_n is the device in env HIL_UART_<n> (HIL_SERIAL also names UART 2; UART 0 without a
 * path is the console, stdin/stdout) in raw mode at the configured baud, and from
 * uart_driver_install on a line thread per port (an interrupt, not a task) reads it: what one
 * wake-up of the thread reads is one burst. Everything below runs under the scheduler lock.
 * Writes go straight out (a message to the rig, or the device). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>
#include "hil_internal.h"
#include "driver/uart.h"

/* ESP-IDF's uart.c: the RX FIFO-full threshold, the RX timeout (symbols) and the pattern queue's
 * default length. */
#define UART_FULL_THRESH 120
#define UART_TOUT_THRESH 10
#define PATTERN_QUEUE_DEFAULT 10
/* The ESP32's AT_CMD register fields (UART_RX_GAP_TOUT_V, UART_PRE/POST_IDLE_NUM_V). */
#define PATTERN_FIELD_MAX 0xffffff

/* An idle line before the first byte. */
#define LONG_IDLE UINT64_MAX

struct uart {
    int rfd, wfd; /* -1 until opened */
    bool installed;
    uart_config_t config;
    bool configured;
    /* the driver (rx_buffered_len is ring_len): the ring buffer, the chunk held back while it is
     * full (rx_buffer_full_flg, RX interrupts off), the event queue */
    uint8_t *ring;
    size_t ring_cap, ring_head, ring_len;
    uint8_t stash[UART_FIFO_LEN];
    size_t stash_len;
    bool rx_held;
    QueueHandle_t events;
    int tx_buffer_size;
    /* pattern positions: ESP-IDF's uart_pat_rb_t, a ring of `len` ints that holds len - 1 */
    int *pat_pos;
    int pat_len, pat_rd, pat_wr;
    bool pat_flag; /* a pattern was detected while held: the next chunk is the pattern's */
    /* the hardware: RX FIFO, pattern detector, when the last burst came */
    uint8_t fifo[UART_FIFO_LEN];
    size_t fifo_len;
    bool pat_enabled;
    uint8_t pat_chr, pat_num;
    uint32_t pat_gap_bits, pat_post_bits, pat_pre_bits;
    unsigned pat_run;        /* pattern characters in a row, each within the gap of the last */
    uint64_t pat_gaps[256];  /* the idle before each of them (bit times), by run index % 256 */
    bool pat_at_end;         /* a pattern ends the burst and waits for its post-idle */
    uint64_t last_burst_ns;
    bool seen_burst;
    /* loss, for the log */
    uint64_t overflowed, buffer_full_events, fifo_overflows;
    /* real clock: the line thread (started, ended: atomic), whether it holds bytes it has not
     * delivered yet (atomic) */
    bool line_thread;
    int line_ended, line_busy;
};

/* UART 0 stays the console; the others are wired to the rig on the virtual clock. */
static bool on_rig(uart_port_t n) { return hil_virtual && n != UART_NUM_0; }

static struct uart uarts[UART_NUM_MAX] = {{.rfd = -1, .wfd = -1}, {.rfd = -1, .wfd = -1}, {.rfd = -1, .wfd = -1}};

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
    struct uart *u = &uarts[n];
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
    struct uart *u = &uarts[n];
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
        hil_log('E', "uart", "UART%d has no device: set %s to a device path (e.g. the fake-3pi pty)", n, var);
        return ESP_ERR_NOT_FOUND;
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

/* ---- the RX path: line, FIFO, pattern detector, ISR, ring buffer ----
 *
 * As ESP-IDF 5.2's uart_rx_intr_handler_default and uart_read_bytes do it (see the README's "UART
 * semantics"): bytes land in the 128-byte RX FIFO; the ISR moves the whole FIFO into the RX ring
 * buffer (a byte buffer of exactly the size given to uart_driver_install) as one chunk when the
 * FIFO holds UART_FULL_THRESH bytes, when the line has been idle for the RX timeout, or when the
 * pattern detector fires. A chunk goes in whole or not at all: one that does not fit is held back
 * (the driver's "stash"), the RX interrupts go off and further bytes wait in the FIFO; a byte
 * arriving at a full FIFO raises RXFIFO_OVF and the ISR resets the FIFO (its bytes lost too).
 * After every chunk a reader takes, the stash is pushed if it now fits (else the reader waits one
 * tick, as the driver's xRingbufferSend(…, 1) does), and the FIFO's bytes follow as the next
 * interrupt's chunk. Events go to the queue as the ISR posts them: UART_DATA (the chunk's size,
 * timeout_flag for the idle timeout), UART_PATTERN_DET (instead of UART_DATA for a pattern's
 * chunk), UART_BUFFER_FULL (instead of either when the chunk is held back), UART_FIFO_OVF.
 *
 * The line: the bytes of one burst are back to back; a burst's end counts as idle for as long as
 * any interrupt needs (the RX timeout and a pattern's post-idle come at once, the shorter first);
 * the idle before a burst is the time since the last one, in bit times at the configured baud. */

enum irq { IRQ_FULL, IRQ_TOUT, IRQ_PATTERN };

static size_t ring_free(const struct uart *u) { return u->ring_cap - u->ring_len; }

static void ring_put(struct uart *u, const uint8_t *bytes, size_t n) {
    for (size_t i = 0; i < n; i++) u->ring[(u->ring_head + u->ring_len + i) % u->ring_cap] = bytes[i];
    u->ring_len += n;
}

/* The contiguous run at the ring's read end, as xRingbufferReceiveUpTo gives a byte buffer's data. */
static size_t ring_take(struct uart *u, uint8_t *buf, size_t max) {
    if (u->ring_len == 0) return 0;
    size_t run = u->ring_cap - u->ring_head;
    size_t n = u->ring_len < run ? u->ring_len : run;
    if (n > max) n = max;
    memcpy(buf, u->ring + u->ring_head, n);
    u->ring_head = (u->ring_head + n) % u->ring_cap;
    u->ring_len -= n;
    return n;
}

static bool rate_limited(uint64_t count) { return count > 10 && count % 1000 != 0; }

/* uart_pattern_enqueue: a full queue drops the position (with ESP-IDF's warning). */
static void pattern_enqueue(struct uart *u, int pos) {
    if (!u->pat_pos) return;
    int next = u->pat_wr + 1;
    if (next >= u->pat_len) next = 0;
    if (next == u->pat_rd) {
        hil_log('W', "uart", "Fail to enqueue pattern position, pattern queue is full.");
        return;
    }
    u->pat_pos[u->pat_wr] = pos;
    u->pat_wr = next;
}

/* uart_pattern_queue_update: `taken` bytes left the ring buffer; positions before them go. */
static void pattern_taken(struct uart *u, size_t taken) {
    if (!u->pat_pos) return;
    int rd = u->pat_rd;
    while (rd != u->pat_wr) {
        u->pat_pos[rd] -= (int)taken;
        int was = rd;
        if (++rd >= u->pat_len) rd = 0;
        if (u->pat_pos[was] < 0) u->pat_rd = rd;
    }
}

/* uart_find_pattern_from_last: where the last run of `num` pattern characters in buf[0..last]
 * starts, or -1. */
static int find_pattern_from_last(const uint8_t *buf, int last, uint8_t chr, uint8_t num) {
    int count = 0;
    int i = last;
    while (i >= 0) {
        count = buf[i] == chr ? count + 1 : 0;
        if (count >= num) break;
        i--;
    }
    return i;
}

/* Nobody waits on it: waking it only gives the CPU to a higher-priority task an event readied. */
static const char isr_yield;

static void post_event(struct uart *u, uart_event_type_t type, size_t size, bool timeout_flag) {
    if (!u->events) return;
    uart_event_t ev = {.type = type, .size = size, .timeout_flag = timeout_flag};
    hil_queue_send_locked(u->events, &ev); /* a full queue drops it, as xQueueSendFromISR */
}

/* One pass of the ISR's RX branch (RXFIFO_FULL, RXFIFO_TOUT or CMD_CHAR_DET). */
static void rx_interrupt(int port, struct uart *u, enum irq kind) {
    if (!u->installed) return;
    if (u->rx_held) {
        /* the RX interrupts are off; a pattern still interrupts: its event goes out now and the next
         * chunk counts as the pattern's (pat_flg) */
        if (kind == IRQ_PATTERN) {
            u->pat_flag = true;
            post_event(u, UART_PATTERN_DET, 0, false);
            hil_wake_locked(&isr_yield);
        }
        return;
    }
    if (u->pat_flag) {
        kind = IRQ_PATTERN;
        u->pat_flag = false;
    }
    size_t n = u->fifo_len;
    memcpy(u->stash, u->fifo, n);
    u->stash_len = n;
    u->fifo_len = 0;
    int pat_idx = -1;
    uart_event_type_t type = UART_DATA;
    if (kind == IRQ_PATTERN) {
        type = UART_PATTERN_DET;
        pat_idx = find_pattern_from_last(u->stash, (int)n - 1, u->pat_chr, u->pat_num);
    } else {
        hil_uart_select_notify_locked(port, HIL_UART_NOTE_READ);
    }
    int buffered = (int)u->ring_len;
    bool few = (int)n < u->pat_num; /* some of the pattern went out with the last chunk */
    if (n <= ring_free(u)) {
        if (kind == IRQ_PATTERN) {
            if (few) pattern_enqueue(u, buffered - (u->pat_num - (int)n));
            else if (pat_idx >= 0) pattern_enqueue(u, buffered + pat_idx);
        }
        ring_put(u, u->stash, n);
        u->stash_len = 0;
        post_event(u, type, n, kind == IRQ_TOUT);
        hil_wake_locked(u); /* the readers, and a yield to whoever the ISR woke (portYIELD_FROM_ISR) */
        return;
    }
    u->rx_held = true;
    if (kind == IRQ_PATTERN) {
        int pos = few ? buffered - (u->pat_num - (int)n) : pat_idx < 0 ? buffered + (int)n : buffered + pat_idx;
        pattern_enqueue(u, pos);
        post_event(u, UART_PATTERN_DET, n, false);
    }
    post_event(u, UART_BUFFER_FULL, n, kind == IRQ_TOUT);
    u->buffer_full_events++;
    if (!rate_limited(u->buffer_full_events))
        hil_log('W', "uart", "UART%d: RX ring buffer full (%u bytes): UART_BUFFER_FULL, %u bytes held back (%llu times)",
                port, (unsigned)u->ring_cap, (unsigned)n, (unsigned long long)u->buffer_full_events);
    hil_wake_locked(&isr_yield);
}

/* One byte into the RX FIFO. A full FIFO loses it: with the driver, RXFIFO_OVF resets the FIFO. */
static void fifo_in(int port, struct uart *u, uint8_t byte) {
    if (u->fifo_len < UART_FIFO_LEN) {
        u->fifo[u->fifo_len++] = byte;
        return;
    }
    if (!u->installed) { /* nobody resets it: the byte is dropped */
        u->overflowed++;
        return;
    }
    u->overflowed += u->fifo_len + 1;
    u->fifo_len = 0;
    u->fifo_overflows++;
    hil_uart_select_notify_locked(port, HIL_UART_NOTE_ERROR);
    post_event(u, UART_FIFO_OVF, 0, false);
    if (!rate_limited(u->fifo_overflows))
        hil_log('W', "uart", "UART%d: RX FIFO overflow: UART_FIFO_OVF, %llu bytes lost in all", port,
                (unsigned long long)u->overflowed);
    hil_wake_locked(&isr_yield);
}

/* The AT_CMD detector, fed one byte after `gap` idle bit times. True when a pattern is complete
 * at this byte and its post-idle is none; a pattern at the burst's last byte with a post-idle
 * sets pat_at_end instead (the idle after a burst satisfies it). */
static bool pattern_step(struct uart *u, uint8_t byte, uint64_t gap, bool last_of_burst) {
    if (!u->pat_enabled || u->pat_num == 0) return false;
    if (byte != u->pat_chr) {
        u->pat_run = 0;
        return false;
    }
    if (u->pat_run > 0 && gap > u->pat_gap_bits) u->pat_run = 0; /* too long after the last one */
    u->pat_gaps[u->pat_run % 256] = gap;
    u->pat_run++;
    if (u->pat_run < u->pat_num) return false;
    if (u->pat_gaps[(u->pat_run - u->pat_num) % 256] < u->pat_pre_bits) return false;
    if (u->pat_post_bits > 0 && !last_of_burst) return false; /* the next byte follows at once */
    u->pat_run = 0;
    if (u->pat_post_bits > 0) {
        u->pat_at_end = true;
        return false;
    }
    return true;
}

static uint64_t baud_of(const struct uart *u) {
    return u->config.baud_rate > 0 ? (uint64_t)u->config.baud_rate : 115200;
}

/* Bit times of the RX timeout: UART_TOUT_THRESH symbols (start, data, parity, stop bits). */
static uint64_t rx_timeout_bits(const struct uart *u) {
    uint64_t data = u->config.data_bits < UART_DATA_BITS_MAX ? 5u + (unsigned)u->config.data_bits : 8u;
    uint64_t parity = u->config.parity == UART_PARITY_DISABLE ? 0 : 1;
    uint64_t stop = u->config.stop_bits == UART_STOP_BITS_1 || u->config.stop_bits == 0 ? 1 : 2;
    return UART_TOUT_THRESH * (1 + data + parity + stop);
}

/* A burst of bytes on the line at `at_ns` (run time). */
static void rx_arrive(int port, struct uart *u, const uint8_t *bytes, size_t len, uint64_t at_ns) {
    uint64_t gap = LONG_IDLE;
    if (u->seen_burst) gap = (uint64_t)((unsigned __int128)(at_ns - u->last_burst_ns) * baud_of(u) / 1000000000u);
    u->seen_burst = true;
    u->last_burst_ns = at_ns;
    for (size_t i = 0; i < len; i++) {
        bool pattern = pattern_step(u, bytes[i], i == 0 ? gap : 0, i + 1 == len);
        fifo_in(port, u, bytes[i]);
        if (pattern) rx_interrupt(port, u, IRQ_PATTERN);
        else if (u->fifo_len >= UART_FULL_THRESH) rx_interrupt(port, u, IRQ_FULL);
    }
    bool pattern_first = u->pat_at_end && u->pat_post_bits <= rx_timeout_bits(u);
    if (pattern_first) rx_interrupt(port, u, IRQ_PATTERN);
    if (u->fifo_len > 0) rx_interrupt(port, u, IRQ_TOUT);
    if (u->pat_at_end && !pattern_first) rx_interrupt(port, u, IRQ_PATTERN);
    u->pat_at_end = false;
}

/* uart_check_buf_full: pushes the stash if it fits now; the RX interrupts come back on and the
 * FIFO's bytes follow as their chunk. False when a stash is held and still does not fit. */
static bool rx_release(int port, struct uart *u) {
    if (!u->rx_held) return true;
    if (u->stash_len > ring_free(u)) return false;
    ring_put(u, u->stash, u->stash_len);
    u->rx_held = false;
    u->stash_len = 0;
    hil_wake_locked(u);
    if (u->fifo_len > 0) rx_interrupt(port, u, u->fifo_len >= UART_FULL_THRESH ? IRQ_FULL : IRQ_TOUT);
    return true;
}

static void rx_reset(struct uart *u) {
    u->ring_head = u->ring_len = 0;
    u->stash_len = u->fifo_len = 0;
    u->rx_held = false;
}

void hil_vuart_deliver_locked(int port, const uint8_t *bytes, size_t len, uint64_t at_ns) {
    if (port < 0 || port >= UART_NUM_MAX) return;
    rx_arrive(port, &uarts[port], bytes, len, at_ns);
}

/* ---- real clock: the line thread ---- */

/* Reads the device as the UART's receiver does: each wake-up's bytes are one burst. Runs from the
 * first uart_driver_install on; ends at the end of a device that has one (stdin on /dev/null). */
static void *line_main(void *arg) {
    int port = (int)(intptr_t)arg;
    struct uart *u = &uarts[port];
    char name[16];
    snprintf(name, sizeof name, "uart%d_rx", port);
    pthread_setname_np(pthread_self(), name);
    static uint8_t batches[UART_NUM_MAX][16384];
    uint8_t *batch = batches[port];
    for (;;) {
        struct pollfd pfd = {.fd = u->rfd, .events = POLLIN};
        int r = __real_poll(&pfd, 1, -1);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) {
            __atomic_store_n(&u->line_ended, 1, __ATOMIC_RELEASE);
            break;
        }
        if (!(pfd.revents & POLLIN)) {
            /* no peer on the device (a pty nobody holds): nothing can arrive for now */
            struct timespec pause = {.tv_sec = 0, .tv_nsec = 10 * 1000000L};
            __real_nanosleep(&pause, NULL);
            continue;
        }
        __atomic_store_n(&u->line_busy, 1, __ATOMIC_RELEASE);
        size_t n = 0;
        bool ended = false;
        while (n < sizeof batches[0]) {
            ssize_t got = __real_read(u->rfd, batch + n, sizeof batches[0] - n);
            if (got < 0 && errno == EINTR) continue;
            if (got == 0 && !isatty(u->rfd)) ended = true;
            if (got <= 0) break;
            n += (size_t)got;
            struct pollfd more = {.fd = u->rfd, .events = POLLIN};
            if (__real_poll(&more, 1, 0) <= 0 || !(more.revents & POLLIN)) break;
        }
        hil_lock();
        if (n > 0) rx_arrive(port, u, batch, n, hil_now_ns());
        __atomic_store_n(&u->line_busy, 0, __ATOMIC_RELEASE);
        hil_isr_exit_locked();
        hil_unlock();
        if (ended) {
            __atomic_store_n(&u->line_ended, 1, __ATOMIC_RELEASE);
            break;
        }
        if (n == 0) { /* readable without data (EIO on a pty whose peer left) */
            struct timespec pause = {.tv_sec = 0, .tv_nsec = 10 * 1000000L};
            __real_nanosleep(&pause, NULL);
        }
    }
    return NULL;
}

static void start_line(uart_port_t n) {
    struct uart *u = &uarts[n];
    if (hil_virtual || u->line_thread || u->rfd < 0) return;
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    pthread_t thread;
    hil_lock(); /* dispatches look at line_thread */
    u->line_thread = pthread_create(&thread, &attr, line_main, (void *)(intptr_t)n) == 0;
    hil_unlock();
    if (!u->line_thread) hil_log('E', "uart", "UART%d: cannot start the RX line thread", n);
    pthread_attr_destroy(&attr);
}

bool hil_uart_rx_pending(void) {
    for (int n = 0; n < UART_NUM_MAX; n++) {
        struct uart *u = &uarts[n];
        if (!u->line_thread || __atomic_load_n(&u->line_ended, __ATOMIC_ACQUIRE)) continue;
        /* the device first (a poll of a pty also brings in bytes still on their way through the
         * kernel), then the thread: it is busy before it reads, so bytes gone from the device
         * since are seen as busy */
        struct pollfd pfd = {.fd = u->rfd, .events = POLLIN};
        if (__real_poll(&pfd, 1, 0) > 0 && (pfd.revents & POLLIN) && !(pfd.revents & (POLLHUP | POLLERR))) return true;
        if (__atomic_load_n(&u->line_busy, __ATOMIC_ACQUIRE)) return true;
    }
    return false;
}

/* ---- the driver's API ---- */

esp_err_t uart_param_config(uart_port_t n, const uart_config_t *config) {
    if (!valid(n) || !config) return ESP_ERR_INVALID_ARG;
    uarts[n].config = *config;
    uarts[n].configured = true;
    hil_lock();
    uarts[n].fifo_len = 0; /* uart_hal_rxfifo_rst */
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
    if (uarts[n].installed) {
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
    struct uart *u = &uarts[n];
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
    start_line(n);
    return ESP_OK;
}

esp_err_t uart_driver_delete(uart_port_t n) {
    if (!valid(n)) return ESP_FAIL;
    hil_lock();
    struct uart *u = &uarts[n];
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

bool uart_is_driver_installed(uart_port_t n) { return valid(n) && uarts[n].installed; }

esp_err_t uart_set_baudrate(uart_port_t n, uint32_t baudrate) {
    if (!valid(n)) return ESP_ERR_INVALID_ARG;
    uarts[n].config.baud_rate = (int)baudrate;
    uarts[n].configured = true;
    apply_termios(n);
    return ESP_OK;
}

esp_err_t uart_get_baudrate(uart_port_t n, uint32_t *baudrate) {
    if (!valid(n) || !baudrate) return ESP_ERR_INVALID_ARG;
    *baudrate = (uint32_t)uarts[n].config.baud_rate;
    return ESP_OK;
}

esp_err_t uart_set_pin(uart_port_t n, int tx, int rx, int rts, int cts) {
    (void)tx;
    (void)rx;
    (void)rts;
    (void)cts;
    return valid(n) ? ESP_OK : ESP_ERR_INVALID_ARG;
}

esp_err_t uart_set_mode(uart_port_t n, uart_mode_t mode) {
    (void)mode;
    return valid(n) ? ESP_OK : ESP_ERR_INVALID_ARG;
}

/* Logs and returns false unless the driver of `n` is installed. */
static bool driver_ready(uart_port_t n, const char *call) {
    if (valid(n) && uarts[n].installed) return true;
    hil_log('E', "uart", "%s on UART%d: uart driver error (not installed)", call, n);
    return false;
}

/* uart_read_bytes, after ESP-IDF 5.x: each chunk taken restarts the timeout (every
 * xRingbufferReceiveUpTo gets the whole ticks_to_wait); the read ends at the count, or when a wait
 * for the next chunk times out, returning what came; 0 ticks takes what is buffered now. */
int uart_read_bytes(uart_port_t n, void *buf, uint32_t length, TickType_t ticks) {
    if (!driver_ready(n, "uart_read_bytes") || !buf) return -1;
    struct uart *u = &uarts[n];
    uint8_t *out = buf;
    uint32_t got = 0;
    bool timed_out = false;
    hil_lock();
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    while (got < length && u->installed) {
        size_t taken = ring_take(u, out + got, length - got);
        if (taken > 0) {
            got += (uint32_t)taken;
            pattern_taken(u, taken);
            if (!rx_release(n, u)) hil_wait_locked(&u->stash, hil_ticks_deadline_ns(1));
            deadline = hil_ticks_deadline_ns(ticks);
            timed_out = false;
            continue;
        }
        if (u->rx_held && rx_release(n, u)) continue;
        if (ticks == 0 || timed_out) break;
        timed_out = !hil_wait_locked(u, deadline);
    }
    hil_unlock();
    return (int)got;
}

/* The bytes out on the wire: a message to the rig, or the device. */
static void tx_out(uart_port_t n, const uint8_t *p, size_t size) {
    if (on_rig(n)) {
        uint8_t port = (uint8_t)n;
        hil_lock();
        hil_vlink_send_locked(HIL_MSG_UART_TX, &port, 1, p, size);
        hil_unlock();
        return;
    }
    int fd = uarts[n].wfd;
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
    if (uarts[n].installed && uarts[n].tx_buffer_size > 0) {
        hil_uart_select_notify_locked(n, HIL_UART_NOTE_WRITE);
        hil_wake_locked(&isr_yield);
    }
    hil_unlock();
    return (int)size;
}

int uart_tx_chars(uart_port_t n, const char *buffer, uint32_t len) { return uart_write_bytes(n, buffer, len); }

/* Discards the ring buffer, the held-back chunk and the FIFO, as ESP-IDF's uart_flush_input (the
 * pattern positions move with the bytes dropped). */
esp_err_t uart_flush_input(uart_port_t n) {
    if (!driver_ready(n, "uart_flush_input")) return ESP_FAIL;
    struct uart *u = &uarts[n];
    if (!on_rig(n) && u->rfd >= 0 && u->rfd != STDIN_FILENO && isatty(u->rfd)) tcflush(u->rfd, TCIFLUSH);
    hil_lock();
    pattern_taken(u, u->ring_len + (u->rx_held ? u->stash_len : 0));
    rx_reset(u);
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_flush(uart_port_t n) { return uart_flush_input(n); }

/* The ring buffer's bytes (rx_buffered_len): a held-back chunk and the FIFO do not count yet. */
esp_err_t uart_get_buffered_data_len(uart_port_t n, size_t *size) {
    if (!driver_ready(n, "uart_get_buffered_data_len") || !size) return ESP_FAIL;
    hil_lock();
    *size = uarts[n].ring_len;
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
    struct uart *u = &uarts[n];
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
    uarts[n].pat_enabled = false;
    uarts[n].pat_run = 0;
    hil_unlock();
    return ESP_OK;
}

esp_err_t uart_pattern_queue_reset(uart_port_t n, int queue_length) {
    if (!valid(n)) return ESP_FAIL;
    if (!uarts[n].installed) return ESP_ERR_INVALID_STATE;
    int *positions = queue_length >= 0 ? malloc((size_t)queue_length * sizeof(int) + 1) : NULL;
    if (!positions) return ESP_ERR_NO_MEM;
    hil_lock();
    int *old = uarts[n].pat_pos;
    uarts[n].pat_pos = positions;
    uarts[n].pat_len = queue_length;
    uarts[n].pat_rd = uarts[n].pat_wr = 0;
    hil_unlock();
    free(old);
    return ESP_OK;
}

/* The oldest position, removed (`pop`) or left; -1 when none. */
static int pattern_head(uart_port_t n, bool pop) {
    if (!driver_ready(n, pop ? "uart_pattern_pop_pos" : "uart_pattern_get_pos")) return -1;
    hil_lock();
    struct uart *u = &uarts[n];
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

size_t hil_uart_buffered_locked(int port) { return valid(port) ? uarts[port].ring_len : 0; }

int hil_uart_fifo_pop(int port) {
    if (!valid(port)) return -1;
    struct uart *u = &uarts[port];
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
