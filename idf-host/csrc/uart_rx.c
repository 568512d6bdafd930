/* The UART's RX path after ESP-IDF 5.2's components/driver/uart/uart.c, with the hardware under
 * it: the RX line, the 128-byte RX FIFO, the pattern (AT_CMD) detector and the interrupts they
 * raise. One place takes every byte in — rx_arrive() — and turns it into what the chip's ISR makes
 * of it: chunks in the RX ring buffer, the events of the queue uart_driver_install returns, pattern
 * positions and select() notifications (through the callback the VFS sets).
 *
 * Where bytes come from. Virtual clock: each UART_RX message of the rig (delivered through the
 * handler hil_uart_init registers with the port) is one burst, at the instant the rig delivers
 * it. Real clock: from uart_driver_install on, a line thread per port (an interrupt, not a task)
 * reads the device; what one wake-up of the thread reads is one burst, and while it holds bytes it
 * has not delivered the port's pending-interrupt hook says so. Everything below runs under the
 * scheduler lock. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "uart_state.h"

/* An idle line before the first byte. */
#define LONG_IDLE UINT64_MAX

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
size_t hil_uart_ring_take(struct uart *u, uint8_t *buf, size_t max) {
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
void hil_uart_pattern_taken(struct uart *u, size_t taken) {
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

const char hil_uart_isr_yield;

void hil_uart_select_notify(int port, struct uart *u, uart_select_notif_t notif) {
    BaseType_t woken = pdFALSE;
    if (u->select_notify) u->select_notify(port, notif, &woken);
}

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
            hil_wake_locked(&hil_uart_isr_yield);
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
        hil_uart_select_notify(port, u, UART_SELECT_READ_NOTIF);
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
    hil_wake_locked(&hil_uart_isr_yield);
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
    hil_uart_select_notify(port, u, UART_SELECT_ERROR_NOTIF);
    post_event(u, UART_FIFO_OVF, 0, false);
    if (!rate_limited(u->fifo_overflows))
        hil_log('W', "uart", "UART%d: RX FIFO overflow: UART_FIFO_OVF, %llu bytes lost in all", port,
                (unsigned long long)u->overflowed);
    hil_wake_locked(&hil_uart_isr_yield);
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
bool hil_uart_rx_release(int port, struct uart *u) {
    if (!u->rx_held) return true;
    if (u->stash_len > ring_free(u)) return false;
    ring_put(u, u->stash, u->stash_len);
    u->rx_held = false;
    u->stash_len = 0;
    hil_wake_locked(u);
    if (u->fifo_len > 0) rx_interrupt(port, u, u->fifo_len >= UART_FULL_THRESH ? IRQ_FULL : IRQ_TOUT);
    return true;
}

void hil_uart_rx_reset(struct uart *u) {
    u->ring_head = u->ring_len = 0;
    u->stash_len = u->fifo_len = 0;
    u->rx_held = false;
}

/* Virtual clock: the rig's UART_RX, one burst (u8 port, the bytes) at `at_ns`. */
void hil_uart_rx_loop_back(int port, const uint8_t *bytes, size_t len) {
    hil_lock();
    rx_arrive(port, &hil_uarts[port], bytes, len, hil_now_ns());
    hil_wake_locked(&hil_uart_isr_yield);
    hil_unlock();
}

static void deliver_rx(uint8_t type, const uint8_t *payload, size_t len, uint64_t at_ns) {
    (void)type;
    int port = payload[0];
    if (port >= UART_NUM_MAX) return;
    rx_arrive(port, &hil_uarts[port], payload + 1, len - 1, at_ns);
}

/* ---- real clock: the line thread ---- */

/* Reads the device as the UART's receiver does: each wake-up's bytes are one burst. Runs from the
 * first uart_driver_install on; ends at the end of a device that has one (stdin on /dev/null). */
static void *line_main(void *arg) {
    int port = (int)(intptr_t)arg;
    struct uart *u = &hil_uarts[port];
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

void hil_uart_start_line(uart_port_t n) {
    struct uart *u = &hil_uarts[n];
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

/* The port's pending-interrupt hook (real clock). */
static bool rx_pending(void) {
    for (int n = 0; n < UART_NUM_MAX; n++) {
        struct uart *u = &hil_uarts[n];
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

void hil_uart_init(void) {
    hil_link_on(HIL_MSG_UART_RX, deliver_rx);
    hil_port_set_irq_pending(rx_pending);
}
