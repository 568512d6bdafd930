/* esp_vfs_dev.h for the host build: ESP-IDF 5.2's names of the UART VFS calls (5.3 renamed them
 * uart_vfs_dev_*, driver/uart_vfs.h). */
#pragma once
#include "esp_vfs.h"
#include "esp_vfs_common.h"
#include "driver/uart_vfs.h"

#ifdef __cplusplus
extern "C" {
#endif

#define esp_vfs_dev_uart_register uart_vfs_dev_register
#define esp_vfs_dev_uart_port_set_rx_line_endings uart_vfs_dev_port_set_rx_line_endings
#define esp_vfs_dev_uart_port_set_tx_line_endings uart_vfs_dev_port_set_tx_line_endings
#define esp_vfs_dev_uart_use_nonblocking uart_vfs_dev_use_nonblocking
#define esp_vfs_dev_uart_use_driver uart_vfs_dev_use_driver
/* Every UART's line endings (deprecated in 5.2, as in ESP-IDF). */
void esp_vfs_dev_uart_set_rx_line_endings(esp_line_endings_t mode);
void esp_vfs_dev_uart_set_tx_line_endings(esp_line_endings_t mode);

#ifdef __cplusplus
}
#endif
