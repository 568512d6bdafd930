/* driver/uart.h for the host build (ESP-IDF 5.2): UART_NUM_n is the device at env HIL_UART_<n>
 * (HIL_SERIAL also names UART 2) in raw mode at the configured baud, or the rig's wire on the
 * virtual clock. Receiving follows ESP-IDF's driver: ring buffer, event queue, pattern detection
 * (csrc/uart.c, csrc/uart_rx.c); writes go straight out. */
#pragma once
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "esp_err.h"
#include "esp_idf_version.h"
#include "esp_log.h"
#include "freertos/FreeRTOS.h"
#include "freertos/queue.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int uart_port_t;
#define UART_NUM_0 (0)
#define UART_NUM_1 (1)
#define UART_NUM_2 (2)
#define UART_NUM_MAX (3)
#define UART_PIN_NO_CHANGE (-1)
#define UART_FIFO_LEN (128)

typedef enum { UART_DATA_5_BITS = 0, UART_DATA_6_BITS, UART_DATA_7_BITS, UART_DATA_8_BITS, UART_DATA_BITS_MAX } uart_word_length_t;
typedef enum { UART_STOP_BITS_1 = 1, UART_STOP_BITS_1_5 = 2, UART_STOP_BITS_2 = 3, UART_STOP_BITS_MAX } uart_stop_bits_t;
typedef enum { UART_PARITY_DISABLE = 0, UART_PARITY_EVEN = 2, UART_PARITY_ODD = 3 } uart_parity_t;
typedef enum {
    UART_HW_FLOWCTRL_DISABLE = 0,
    UART_HW_FLOWCTRL_RTS,
    UART_HW_FLOWCTRL_CTS,
    UART_HW_FLOWCTRL_CTS_RTS,
    UART_HW_FLOWCTRL_MAX
} uart_hw_flowcontrol_t;
typedef enum { UART_SCLK_APB = 4, UART_SCLK_REF_TICK = 8, UART_SCLK_DEFAULT = 4 } uart_sclk_t;
typedef enum { UART_MODE_UART = 0, UART_MODE_RS485_HALF_DUPLEX = 1 } uart_mode_t;
/* The events of the queue uart_driver_install returns (the ESP32 has no UART_WAKEUP). */
typedef enum {
    UART_DATA,        /* a chunk went into the RX ring buffer: size, timeout_flag (the RX idle timeout) */
    UART_BREAK,
    UART_BUFFER_FULL, /* the ring buffer had no room for the chunk: it is held back, RX stops */
    UART_FIFO_OVF,    /* the RX FIFO overflowed: its bytes are lost */
    UART_FRAME_ERR,
    UART_PARITY_ERR,
    UART_DATA_BREAK,
    UART_PATTERN_DET, /* a chunk ending in the pattern went in (uart_pattern_pop_pos) */
    UART_EVENT_MAX
} uart_event_type_t;
typedef struct {
    uart_event_type_t type;
    size_t size;
    bool timeout_flag;
} uart_event_t;

typedef struct {
    int baud_rate;
    uart_word_length_t data_bits;
    uart_parity_t parity;
    uart_stop_bits_t stop_bits;
    uart_hw_flowcontrol_t flow_ctrl;
    uint8_t rx_flow_ctrl_thresh;
    union {
        uart_sclk_t source_clk;
        bool use_ref_tick;
    };
    struct {
        uint32_t backup_before_sleep : 1;
    } flags;
} uart_config_t;

esp_err_t uart_driver_install(uart_port_t uart_num, int rx_buffer_size, int tx_buffer_size, int queue_size,
                              QueueHandle_t *uart_queue, int intr_alloc_flags);
esp_err_t uart_driver_delete(uart_port_t uart_num);
bool uart_is_driver_installed(uart_port_t uart_num);
esp_err_t uart_param_config(uart_port_t uart_num, const uart_config_t *uart_config);
esp_err_t uart_set_baudrate(uart_port_t uart_num, uint32_t baudrate);
esp_err_t uart_get_baudrate(uart_port_t uart_num, uint32_t *baudrate);
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(6, 0, 0)
/* ESP-IDF 6.0: uart_set_pin takes 5 arguments or 7 (with DTR and DSR), chosen by their count as
 * ESP-IDF's macro does; any other count fails with ESP_FAIL. */
esp_err_t _uart_set_pin6(uart_port_t uart_num, int tx_io_num, int rx_io_num, int rts_io_num, int cts_io_num,
                         int dtr_io_num, int dsr_io_num);
static inline esp_err_t _uart_set_pin4(uart_port_t uart_num, int tx_io_num, int rx_io_num, int rts_io_num,
                                       int cts_io_num) {
    return _uart_set_pin6(uart_num, tx_io_num, rx_io_num, rts_io_num, cts_io_num, -1, -1);
}
static inline esp_err_t __uart_set_pin_invalid_args__(int dummy, ...) {
    (void)dummy;
    ESP_LOGE("uart", "%s(%d): Invalid number of arguments to uart_set_pin(). Expected 5 or 7 arguments.",
             __FUNCTION__, __LINE__);
    return ESP_FAIL;
}
#define _GET_UART_SET_PIN_FUNC_NAME(_1, _2, _3, _4, _5, _6, _7, _FUNC_NAME, ...) _FUNC_NAME
#define uart_set_pin(...)                                                                                  \
    _GET_UART_SET_PIN_FUNC_NAME(__VA_ARGS__, _uart_set_pin6, __uart_set_pin_invalid_args__, _uart_set_pin4, \
                                __uart_set_pin_invalid_args__, __uart_set_pin_invalid_args__,               \
                                __uart_set_pin_invalid_args__)(__VA_ARGS__)
#else
esp_err_t uart_set_pin(uart_port_t uart_num, int tx_io_num, int rx_io_num, int rts_io_num, int cts_io_num);
#endif
esp_err_t uart_set_mode(uart_port_t uart_num, uart_mode_t mode);
/* TX wired to the port's own RX (the bytes do not go out on the wire while it is on). */
esp_err_t uart_set_loop_back(uart_port_t uart_num, bool loop_back_en);
int uart_write_bytes(uart_port_t uart_num, const void *src, size_t size);
int uart_tx_chars(uart_port_t uart_num, const char *buffer, uint32_t len);
int uart_read_bytes(uart_port_t uart_num, void *buf, uint32_t length, TickType_t ticks_to_wait);
esp_err_t uart_flush(uart_port_t uart_num);
esp_err_t uart_flush_input(uart_port_t uart_num);
esp_err_t uart_get_buffered_data_len(uart_port_t uart_num, size_t *size);
esp_err_t uart_wait_tx_done(uart_port_t uart_num, TickType_t ticks_to_wait);
/* Pattern detection: chr_num times pattern_chr, at most chr_tout bit times apart, after pre_idle
 * and before post_idle bit times of an idle line (each 0 … 0xffffff). */
esp_err_t uart_enable_pattern_det_baud_intr(uart_port_t uart_num, char pattern_chr, uint8_t chr_num, int chr_tout,
                                            int post_idle, int pre_idle);
esp_err_t uart_disable_pattern_det_intr(uart_port_t uart_num);
/* Room for queue_length - 1 pattern positions (10 at install), the old ones dropped. */
esp_err_t uart_pattern_queue_reset(uart_port_t uart_num, int queue_length);
/* The oldest pattern position (bytes from the ring buffer's read end), dequeued or not; -1: none. */
int uart_pattern_pop_pos(uart_port_t uart_num);
int uart_pattern_get_pos(uart_port_t uart_num);

#ifdef __cplusplus
}
#endif
