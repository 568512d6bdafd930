/* driver/uart_select.h for the host build (ESP-IDF 5.2): the UART driver's notifications for
 * select(), which the UART VFS registers per port (uart_vfs.c). */
#pragma once
#include "driver/uart.h"
#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    UART_SELECT_READ_NOTIF,
    UART_SELECT_WRITE_NOTIF,
    UART_SELECT_ERROR_NOTIF,
} uart_select_notif_t;

typedef void (*uart_select_notif_callback_t)(uart_port_t uart_num, uart_select_notif_t uart_select_notif,
                                             BaseType_t *task_woken);

/* Sets (NULL: clears) the function the driver's ISR calls when data arrives, a TX buffer has
 * room again or the RX FIFO overflows on `uart_num`. */
void uart_set_select_notif_callback(uart_port_t uart_num, uart_select_notif_callback_t uart_select_notif_callback);

#ifdef __cplusplus
}
#endif
