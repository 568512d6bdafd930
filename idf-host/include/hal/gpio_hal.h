/* The GPIO HAL's routing calls (ESP-IDF's hal/gpio_hal.h) as far as apps use them beside
 * esp_rom_gpio.h: recorded on the host, routing nothing (see esp_rom_gpio.h). */
#pragma once

#include <stdint.h>
#include "esp_rom_gpio.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    void *dev; /* the GPIO peripheral's registers: none on the host */
} gpio_hal_context_t;

#define GPIO_HAL_GET_HW(num) ((void *)0)

/* The GPIO an input signal is routed from through the matrix, or -1 (not routed; the IO_MUX). */
int hil_gpio_in_signal_io(uint32_t in_sig_idx);
/* Host only: the signal driving a GPIO's output through the matrix (SIG_GPIO_OUT_IDX: the GPIO's
 * own level, gpio_set_level's). */
uint32_t hil_gpio_out_signal(uint32_t gpio_num);

#define gpio_hal_get_in_signal_connected_io(hal, in_sig_idx) hil_gpio_in_signal_io(in_sig_idx)
/* IO_MUX function selection: nothing to select on the host */
#define gpio_hal_func_sel(hal, gpio_num, func) ((void)(gpio_num), (void)(func))
#define gpio_hal_matrix_out_default(hal, gpio_num) esp_rom_gpio_connect_out_signal((gpio_num), SIG_GPIO_OUT_IDX, false, false)
/* ESP-IDF 5.x: an IO_MUX register name (PERIPHS_IO_MUX_…) and a function; nothing to select here. */
#define gpio_hal_iomux_func_sel(pin_name, func) ((void)(pin_name), (void)(func))

#ifdef __cplusplus
}
#endif
