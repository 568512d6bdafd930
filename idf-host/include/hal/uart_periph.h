/* The UARTs' GPIO-matrix signals (ESP-IDF master's components/esp_hal_uart/include/hal/uart_periph.h,
 * 5.x's soc/uart_periph.h) with the ESP32's values (esp32/uart_periph.c, soc/gpio_sig_map.h). On the
 * host the matrix routes nothing: esp_rom_gpio.h's calls are recorded only. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef SOC_UART_NUM
#define SOC_UART_NUM 3
#endif

#define U0RXD_IN_IDX 14
#define U0TXD_OUT_IDX 14
#define U0CTS_IN_IDX 15
#define U0RTS_OUT_IDX 15
#define U0DSR_IN_IDX 16
#define U0DTR_OUT_IDX 16
#define U1RXD_IN_IDX 17
#define U1TXD_OUT_IDX 17
#define U1CTS_IN_IDX 18
#define U1RTS_OUT_IDX 18
#define U2RXD_IN_IDX 198
#define U2TXD_OUT_IDX 198
#define U2CTS_IN_IDX 199
#define U2RTS_OUT_IDX 199

typedef enum {
    SOC_UART_PERIPH_SIGNAL_TX = 0,
    SOC_UART_PERIPH_SIGNAL_RX = 1,
    SOC_UART_PERIPH_SIGNAL_RTS = 2,
    SOC_UART_PERIPH_SIGNAL_CTS = 3,
    SOC_UART_PERIPH_SIGNAL_DTR = 4,
    SOC_UART_PERIPH_SIGNAL_DSR = 5,
    SOC_UART_PERIPH_SIGNAL_MAX,
} soc_uart_periph_signal_t;

#define UART_PERIPH_SIGNAL(IDX, PIN) (uart_periph_signal[(IDX)].pins[(PIN)].signal)

typedef struct {
    int32_t default_gpio : 15; /* the pin's IO_MUX GPIO, -1: none */
    int32_t iomux_func : 4;    /* its IO_MUX function */
    uint32_t input : 1;        /* an input pin */
    uint32_t signal : 12;      /* its signal in the GPIO matrix */
} uart_periph_sig_t;

typedef struct {
    const uart_periph_sig_t pins[SOC_UART_PERIPH_SIGNAL_MAX];
    const int irq;
} uart_signal_conn_t;

extern const uart_signal_conn_t uart_periph_signal[SOC_UART_NUM];

#ifdef __cplusplus
}
#endif
