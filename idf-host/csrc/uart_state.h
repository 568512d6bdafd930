/* The UART driver's state, shared by its two files: the driver's API (uart.c) and the RX path under
 * it, the line, FIFO, pattern detector and ISR (uart_rx.c). Everything here is under the
 * scheduler's lock. */
#pragma once
#include "hil_drivers.h"
#include "driver/uart_select.h"

/* ESP-IDF's uart.c: the RX FIFO-full threshold, the RX timeout (symbols). */
#define UART_FULL_THRESH 120
#define UART_TOUT_THRESH 10

struct uart {
    int rfd, wfd; /* -1 until opened, and on an unconnected line */
    bool unconnected; /* no device: a quiet line (reads time out, writes go nowhere) */
    bool loop_back;   /* uart_set_loop_back: TX wired to the port's own RX */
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
    /* what the ISR tells select() (uart_set_select_notif_callback; the VFS sets it) */
    uart_select_notif_callback_t select_notify;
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

extern struct uart hil_uarts[UART_NUM_MAX];

/* Nobody waits on it: waking it only gives the CPU to a higher-priority task an event readied. */
extern const char hil_uart_isr_yield;

/* The contiguous run at the ring's read end, as xRingbufferReceiveUpTo gives a byte buffer's data. */
size_t hil_uart_ring_take(struct uart *u, uint8_t *buf, size_t max);
/* uart_pattern_queue_update: `taken` bytes left the ring buffer; positions before them go. */
void hil_uart_pattern_taken(struct uart *u, size_t taken);
/* uart_check_buf_full: pushes the stash if it fits now; the RX interrupts come back on and the
 * FIFO's bytes follow as their chunk. False when a stash is held and still does not fit. */
bool hil_uart_rx_release(int port, struct uart *u);
/* Empties the ring buffer, the held-back chunk and the FIFO. */
void hil_uart_rx_reset(struct uart *u);
/* The ISR's notification of select(), through the VFS's callback. */
void hil_uart_select_notify(int port, struct uart *u, uart_select_notif_t notif);
/* uart_set_loop_back: bytes written arrive at the port's own RX now, as one burst. */
void hil_uart_rx_loop_back(int port, const uint8_t *bytes, size_t len);
/* Real clock: starts the port's RX line thread (from uart_driver_install on). */
void hil_uart_start_line(uart_port_t n);
