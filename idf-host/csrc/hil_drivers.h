/* The drivers' layer, above the kernel objects: the UART driver (uart.c, uart_rx.c), its VFS
 * (uart_vfs.c), the network boundary (net.c; the rig's sockets: vnet.h), and the small services
 * (esp.c, esp_timer.c, wifi.c, chip.c, cbor, example_connect). What one driver, the select layer
 * and the start-up use of another. Not seen by apps. */
#pragma once
#include <poll.h>
#include <sys/select.h>
#include "hil_kernel.h"
#include "driver/uart.h"

/* ---- UART (uart.c, uart_rx.c) ---- */

/* Start-up: the UART driver registers its handler of the rig's UART_RX and its pending-interrupt
 * hook with the port. */
void hil_uart_init(void);
/* With the lock held: the bytes in the port's RX ring buffer (uart_get_buffered_data_len). */
size_t hil_uart_buffered_locked(int port);
/* The next byte of the port's RX FIFO, or -1 (the VFS's reads without the driver). */
int hil_uart_fifo_pop(int port);
/* Bytes straight to the port's TX line (the VFS's writes without the driver). */
void hil_uart_tx_raw(int port, const void *bytes, size_t n);

/* ---- the UART VFS (uart_vfs.c) ---- */

/* The port of a /dev/uart/N descriptor, or -1. */
int hil_uart_vfs_port(int fd);
/* read/write/fcntl/close of /dev/uart/N descriptors (net.c's wrappers hand them over; open(2) is
 * the VFS's own wrapper). */
ssize_t hil_uart_vfs_read(int fd, void *buf, size_t n);
ssize_t hil_uart_vfs_write(int fd, const void *buf, size_t n);
int hil_uart_vfs_fcntl(int fd, int cmd, long arg);
int hil_uart_vfs_close(int fd);
/* Whether a select()/poll() set names a /dev/uart/N descriptor; then esp_vfs_select's rules
 * apply (select.c). */
bool hil_uart_vfs_in_sets(int nfds, const fd_set *r, const fd_set *w, const fd_set *e);
bool hil_uart_vfs_in_pollfds(const struct pollfd *fds, nfds_t nfds);

/* What a select() asks of the UARTs and what their ISR has told it, per port (bits). */
enum { HIL_UART_NOTE_READ = 1, HIL_UART_NOTE_WRITE = 2, HIL_UART_NOTE_ERROR = 4 };
struct hil_uart_select {
    uint8_t want[UART_NUM_MAX], got[UART_NUM_MAX];
    bool triggered;
    int wake_fd;             /* real clock with host descriptors: an eventfd their poll watches */
    const void *wake_object; /* else what the selecting task blocks on */
    struct hil_uart_select *next;
};
/* vfs_uart.c's uart_start_select, with the lock held: registers `s` for its ports' notifications
 * (triggered at once for a port whose ring buffer holds bytes); -1 when a port's driver is not
 * installed. */
int hil_uart_vfs_start_select_locked(struct hil_uart_select *s);
/* uart_end_select, with the lock held: `s` hears no more. */
void hil_uart_vfs_end_select_locked(struct hil_uart_select *s);

/* ---- the network boundary (net.c) ---- */

/* Network map (HIL_NET_MAP) parsed at start-up; false with a message on bad input. */
bool hil_net_init(void);
/* Real clock: one byte in a datagram to the rig's loopback address in environment variable `var`,
 * if set. */
void hil_net_tell_rig(const char *var, uint8_t byte);

/* ---- the task watchdog (task_wdt.c) ---- */

/* Start-up: initialises the watchdog as CONFIG_ESP_TASK_WDT_INIT says (before app_main). */
void hil_task_wdt_startup(void);

/* ---- LED strips (leds.c; called by the host tree's espressif/led_strip component) ---- */

/* A strip on `gpio` shows `pixels` colours from now on: `colors` holds each pixel's red, green,
 * blue (and white when `components` is 4), each value `bytes_per_color` bytes big-endian. Logged
 * ("I (ms) led_strip: GPIO8: #ff0000, #000000") and, on the virtual clock, told to the rig. */
void hil_led_strip_show(int gpio, unsigned components, unsigned bytes_per_color, const uint8_t *colors, size_t pixels);
