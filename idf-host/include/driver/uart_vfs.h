/* driver/uart_vfs.h for the host build (ESP-IDF 5.3's names; 5.2 spells them esp_vfs_dev_uart_*
 * in esp_vfs_dev.h, also here): open("/dev/uart/N") descriptors for read, write, fcntl, select and
 * poll, through the UART driver or the plain FIFO functions (csrc/uart_vfs.c). */
#pragma once
#include "esp_vfs_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* /dev/uart is there from start-up, as ESP-IDF's start-up code registers it: this does nothing. */
void uart_vfs_dev_register(void);
/* Received line endings turned into '\n' (CRLF, CR) or left (LF); 0, or -1 with errno EBADF. */
int uart_vfs_dev_port_set_rx_line_endings(int uart_num, esp_line_endings_t mode);
/* What a '\n' written becomes (CRLF, CR, LF). */
int uart_vfs_dev_port_set_tx_line_endings(int uart_num, esp_line_endings_t mode);
/* Reads take the RX FIFO without waiting, writes go straight out (the default). */
void uart_vfs_dev_use_nonblocking(int uart_num);
/* Reads and writes through the installed driver (uart_read_bytes, uart_write_bytes). */
void uart_vfs_dev_use_driver(int uart_num);

#ifdef __cplusplus
}
#endif
